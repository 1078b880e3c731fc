"""Where the Hydra configs live (``conf/`` at the repository root), and composing them outside
``@hydra.main``."""

from __future__ import annotations

from pathlib import Path

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")
"""The ``conf/`` folder of the source checkout (the package is installed editable, as the README says)."""


def compose(config_name: str = "config", overrides: list[str] | None = None):
    """The composed config ``config_name`` with ``overrides`` (Hydra's compose API, no working-dir change);
    inside a ``@hydra.main`` app (``train``, ``evaluate``, whose search path is :data:`CONF_DIR`) Hydra is
    already initialised and composes from there."""
    from hydra import compose as hydra_compose
    from hydra import initialize_config_dir  # deferred: Hydra is only needed by config users
    from hydra.core.global_hydra import GlobalHydra

    if GlobalHydra.instance().is_initialized():
        return hydra_compose(config_name, overrides=list(overrides or []))
    with initialize_config_dir(CONF_DIR, version_base="1.3"):
        return hydra_compose(config_name, overrides=list(overrides or []))


def net_kwargs(model: str = "small") -> dict:
    """The :class:`boxmap.model.BoxMapNet` keyword arguments of ``conf/model/<model>.yaml`` (its sizes: the
    one place they are written), resolved, without ``_target_``."""
    from omegaconf import OmegaConf  # deferred: Hydra is only needed by config users

    net = OmegaConf.to_container(compose("config", overrides=[f"model={model}"]).model.net, resolve=True)
    return {k: v for k, v in net.items() if k != "_target_"}


def eval_views() -> int:
    """``eval.views`` of ``conf/evaluate.yaml``: the mirror images each crop is predicted in when exploring
    (:mod:`boxmap.model.tta`), for exploration runs outside ``python -m boxmap.evaluate``."""
    return int(compose("evaluate").eval.views)
