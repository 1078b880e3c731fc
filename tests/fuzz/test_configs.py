"""Configs: a misspelled key fails at composition naming it, in one line; fuzzed overrides fail only with
the Hydra errors the entry points turn into exit code 2; adding a key with ``+`` keeps working."""

from __future__ import annotations

import pytest
from hydra.errors import HydraException
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from boxmap.cli import composition_error, hydra_problem
from boxmap.configs import compose


@pytest.mark.parametrize("config, override, key", [
    ("config", "traner.max_steps=2", "traner"),
    ("config", "trainer.max_stepz=2", "trainer.max_stepz"),
    ("evaluate", "eval.n_plannns=2", "eval.n_plannns"),
    ("evaluate", "evall.n_plans=2", "evall"),
])
def test_misspelled_key_fails_at_composition_naming_it(config, override, key):
    with pytest.raises(HydraException) as e:
        compose(config, [override])
    line = hydra_problem(e.value)
    assert "\n" not in line and f"unknown key '{key}'" in line


def test_unknown_group_option_lists_the_options():
    with pytest.raises(HydraException) as e:
        compose("config", ["model=smal"])
    line = hydra_problem(e.value)
    assert "\n" not in line and "model/smal" in line and "small" in line and "paper" in line


def test_adding_a_key_with_plus_still_composes():
    cfg = compose("evaluate", ["+eval.explore.odom_noise=0.03"])
    assert cfg.eval.explore.odom_noise == 0.03


KEYS = ["seed", "trainer.max_steps", "model.net.d_model", "data.batch_size", "traner.max_steps", "model",
        "loss", "experiment", "+x", "~trainer", "ckpt_path", "hydra.run.dir", "trainer"]
"""Override keys: real ones, misspelled ones, groups, additions and deletions."""
VALUES = ["2", "abc", "[1", "{a: 1}", "null", "${oops}", "${trainer.max_steps}", "1e999", "'x'", "",
          "smoke", "nan", "[1,2]", "9" * 5000]


@settings(max_examples=12, deadline=None, database=None, derandomize=True,
          suppress_health_check=list(HealthCheck))
@given(st.lists(st.tuples(st.sampled_from(KEYS), st.sampled_from(VALUES) | st.text(max_size=6)), max_size=3))
def test_fuzzed_overrides_fail_only_with_hydra_errors(pairs):
    """Composition succeeds or fails with an error ``cli.run_hydra`` reports in one line with exit 2."""
    try:
        compose("config", [f"{k}={v}" for k, v in pairs])
    except Exception as e:  # noqa: BLE001 - what is raised is the point
        line = composition_error(e)
        assert line is not None and "\n" not in line, f"{type(e).__name__}: {e}"
