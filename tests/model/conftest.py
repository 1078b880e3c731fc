"""Fixtures of the model tests: tiny synthetic floorplans rasterised onto a 128 x 128 crop as BoxMap
targets (``synthetic_batch``)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import GridSpec, occupancy_to_channel
from boxmap.world.raster import rasterize

RES = 0.14
SIZE = 128


def _box(u0, v0, u1, v1) -> Box:
    return Box(u0 * RES, v0 * RES, u1 * RES, v1 * RES)


def make_plan(rng: np.random.Generator, three_rooms: bool = True) -> Floorplan:
    """Rooms A | B side by side (1-px... 2-px wall gap), optionally C below both; a 6-px door per wall."""
    gap, door = 2, 6
    a0, s, b1 = rng.integers(8, 20), rng.integers(50, 70), rng.integers(100, 120)
    y0, y1, y2 = rng.integers(8, 20), rng.integers(55, 70), rng.integers(100, 120)
    rooms = [Room((_box(a0, y0, s, y1),)), Room((_box(s + gap, y0, b1, y1),))]
    dy = rng.integers(y0 + 2, y1 - door - 2)
    doors = [Door(_box(s + gap / 2 - door / 2, dy, s + gap / 2 + door / 2, dy + door), (0, 1))]
    if three_rooms:
        rooms.append(Room((_box(a0, y1 + gap, b1, y2),)))
        dx = rng.integers(a0 + 2, s - door - 2)
        doors.append(Door(_box(dx, y1 + gap / 2 - door / 2, dx + door, y1 + gap / 2 + door / 2), (0, 2)))
    return Floorplan(tuple(rooms), tuple(doors))


def plan_target(plan: Floorplan, gamma_px: float = 4.0) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """Network input ``[2, 128, 128]`` and the target dict of :mod:`boxmap.objectives.losses`."""
    r = rasterize(plan, GridSpec((SIZE, SIZE), RES, (0.0, 0.0)))
    chan = torch.from_numpy(occupancy_to_channel(r.occupancy))
    x = torch.stack([chan, chan])
    return x, {
        "tsdf": torch.from_numpy(r.tsdf(gamma_px)),
        "input": x,
        "room_boxes": torch.from_numpy(r.room_boxes / SIZE).float(),
        "room_ids": torch.from_numpy(r.room_box_room),
        "door_boxes": torch.from_numpy(r.door_boxes / SIZE).float(),
        "door_rooms": torch.from_numpy(r.door_rooms),
    }


def make_batch(n: int = 4, seed: int = 0, gamma_px: float = 4.0):
    """``(x [n, 2, 128, 128], targets list)``: alternating three- and two-room plans."""
    rng = np.random.default_rng(seed)
    xs, ts = [], []
    for k in range(n):
        x, t = plan_target(make_plan(rng, three_rooms=k % 2 == 0), gamma_px)
        xs.append(x)
        ts.append(t)
    return torch.stack(xs), ts


@pytest.fixture
def synthetic_batch():
    """:func:`make_batch`: ``synthetic_batch(n, seed, gamma_px) -> (x, targets)``."""
    return make_batch


def _overfit(net, x, targets, crit, steps: int, lr: float = 3e-3):
    """Train ``net`` on the one batch ``(x, targets)`` for ``steps`` AdamW steps (one-cycle lr), then
    return its outputs in eval mode."""
    opt = torch.optim.AdamW(net.parameters(), lr=lr, weight_decay=0.0)
    sched = torch.optim.lr_scheduler.OneCycleLR(opt, max_lr=lr, total_steps=steps, pct_start=0.15)
    for _ in range(steps):
        loss = crit(net(x), targets)["loss/total"]
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    net.eval()
    with torch.no_grad():
        return net(x)


@pytest.fixture
def overfit():
    """:func:`_overfit`: ``overfit(net, x, targets, criterion, steps) -> outputs`` (one batch)."""
    return _overfit


@pytest.fixture
def assert_same_outputs():
    """``check(got, want, atol)``: two nets' output dicts hold the same keys, float tensors within ``atol``
    of each other and the others equal."""

    def check(got: dict, want: dict, atol: float) -> None:
        assert set(got) == set(want)
        for k, v in want.items():
            if v.is_floating_point():
                torch.testing.assert_close(got[k], v, atol=atol, rtol=0)
            else:
                assert torch.equal(got[k], v), k

    return check
