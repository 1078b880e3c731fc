"""The noise knobs compose from the evaluation's command line: ``+eval.explore.odom_noise=0.03`` (the
issue's command, exactly) and the laser's, and reach :class:`~boxmap.explore.episode.ExploreConfig`."""

import dataclasses

from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.explore.episode import ExploreConfig

COMMAND = ["eval.n_plans=2", "eval.n_starts=1", "+eval.explore.odom_noise=0.03", "out=/tmp/e-odo"]


def explore_config(overrides) -> ExploreConfig:
    return ExploreConfig(**OmegaConf.to_container(compose("evaluate", overrides).eval.explore, resolve=True))


def test_the_issue_command_composes_to_three_percent_drift():
    cfg = explore_config(COMMAND)
    assert cfg.odom_noise == 0.03
    assert dataclasses.replace(cfg, odom_noise=0.0) == explore_config([])


def test_laser_noise_and_missed_returns_compose():
    cfg = explore_config(["+eval.explore.noise_std=0.03", "+eval.explore.miss_prob=0.1"])
    assert (cfg.noise_std, cfg.miss_prob, cfg.odom_noise) == (0.03, 0.1, 0.0)
