"""Fixtures shared across the test tree: a tiny network's keywords, the configured loss weights, tiny
training overrides and a composer for them, and generated worlds by seed (cached: rasterising is the slow
part)."""

from __future__ import annotations

import functools

import pytest
from omegaconf import OmegaConf

from boxmap.configs import compose
from boxmap.world.generate import generate
from boxmap.world.raster import Raster, rasterize

TINY_NET = dict(
    backbone_channels=(8, 8, 16, 16),
    d_model=32,
    nhead=4,
    num_encoder_layers=1,
    num_decoder_layers=2,
    dim_feedforward=32,
    num_queries=5,
)
"""Keywords of a BoxMapNet small enough for a unit test (5 queries)."""

TINY_TRAIN = [
    "data.batch_size=2",
    "data.num_workers=0",
    "data.n_rooms=[3,3]",
    "data.explore.max_updates=3",
    "data.train.n_plans=2",
    "data.val.n_plans=1",
    "data.val.length=2",
    "data.test.n_plans=1",
    "data.test.length=2",
]
"""Overrides that make any training config run in seconds (2 plans, batches of 2, short episodes)."""


@pytest.fixture
def tiny_net_kwargs() -> dict:
    """A fresh copy of :data:`TINY_NET` (tests may change it)."""
    return dict(TINY_NET)


@pytest.fixture(scope="session")
def loss_weights() -> dict[str, float]:
    """The loss weights of ``conf/loss/matched.yaml``, their one source."""
    return OmegaConf.to_container(compose("config").loss.weights)


@pytest.fixture
def train_cfg(tmp_path):
    """``train_cfg(*overrides)``: the training config, outputs under ``tmp_path``, :data:`TINY_TRAIN` on."""
    def make(*overrides, output_dir=None):
        return compose("config", [f"paths.output_dir={output_dir or tmp_path}", *TINY_TRAIN, *overrides])
    return make


@functools.lru_cache(maxsize=16)
def _world(seed: int, rooms: int) -> Raster:
    return rasterize(generate(seed, rooms))


@pytest.fixture(scope="session")
def world_of():
    """``world_of(seed, rooms)``: the rasterised generated plan (cached, shared: do not modify it)."""
    return _world


@pytest.fixture
def one_thread():
    """torch on one thread for the test (small ops: more threads only contend on a shared CPU)."""
    import torch

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(n)
