"""Fixtures of the objectives tests: the loss weights of ``conf/loss/matched.yaml`` (their one source)."""

import pytest
from omegaconf import OmegaConf

from boxmap.configs import compose


@pytest.fixture(scope="session")
def loss_weights() -> dict[str, float]:
    return OmegaConf.to_container(compose("config").loss.weights)
