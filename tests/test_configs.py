"""configs.compose: on its own, and inside a running Hydra app (data workers of a fine-tuning run)."""

from hydra import initialize_config_dir
from hydra.core.global_hydra import GlobalHydra

from boxmap.configs import CONF_DIR, compose


def test_compose_alone_and_inside_an_initialised_hydra():
    alone = compose("evaluate", ["eval.n_plans=3"])
    assert alone.eval.n_plans == 3 and not GlobalHydra.instance().is_initialized()
    with initialize_config_dir(CONF_DIR, version_base="1.3"):  # as inside @hydra.main
        inside = compose("evaluate", ["eval.n_plans=3"])
        assert GlobalHydra.instance().is_initialized()
    assert inside == alone
