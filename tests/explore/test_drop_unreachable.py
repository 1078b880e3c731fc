"""``drop_unreachable``: a room the planner proves out of reach when the episode stops leaves the final map
(paper mode), and nothing else changes."""

import dataclasses

import numpy as np
import pytest
from scipy import ndimage

from boxmap.explore.episode import run_episode
from boxmap.explore.metrics import tsdf_ssim
from boxmap.explore.strategies import final_map, make_strategy
from boxmap.mapping.predictors import OraclePredictor
from boxmap.world.grid import FREE, crop_boxes

PLAN = 1_000_026  # a validation plan whose outline has a notch: outside space inside its bounding box


def outside_box(world) -> np.ndarray:
    """A square box (x0, y0, x1, y1, world pixels) in the largest patch of non-free cells, 2 px or more
    from any free cell: space beyond the outer wall."""
    free = world.occupancy == FREE
    dist = ndimage.distance_transform_edt(~free)
    r, c = np.unravel_index(int(np.argmax(dist)), dist.shape)
    half = (dist[r, c] - 2) / np.sqrt(2)
    assert half >= 5, "the plan has no outside patch large enough"
    return np.array([c - half, r - half, c + half, r + half])


class PhantomOracle(OraclePredictor):
    """The ground-truth boxes of each crop plus one room box beyond the outer wall."""

    def __init__(self, world, phantom):
        super().__init__(world)
        self.phantom = phantom

    def predict(self, inputs, pose_rc):
        p = super().predict(inputs, pose_rc)
        b, keep = crop_boxes(self.phantom[None], pose_rc, self.size, self.min_visible)
        if not keep[0]:
            return p
        return dataclasses.replace(p, room_boxes=np.vstack([p.room_boxes, b[:1].astype(np.float32)]),
                                   room_scores=np.append(p.room_scores, np.float32(1.0)))


def overlaps(graph, box) -> bool:
    return any(min(r.box[2], box[2]) - max(r.box[0], box[0]) > 1 and
               min(r.box[3], box[3]) - max(r.box[1], box[1]) > 1 for r in graph.rooms.values())


@pytest.fixture(scope="module")
def runs(world_of):
    world = world_of(PLAN, 5)
    phantom = outside_box(world)
    out = {}
    for drop in (False, True):
        strat = make_strategy("greedy", predictor=PhantomOracle(world, phantom), mode="paper", refine=False,
                              drop_unreachable=drop)
        res = run_episode(world, strat, seed=3, keep_snapshots=False)
        out[drop] = (res, *final_map(strat))
    return world, phantom, out


def test_the_phantom_room_stays_without_the_rule(runs):
    world, phantom, out = runs
    res, graph, _ = out[False]
    assert res.stop_reason == "unreachable"
    assert overlaps(graph, phantom)


def test_the_rule_drops_only_the_room_out_of_reach(runs):
    world, phantom, out = runs
    (res0, g0, map0), (res1, g1, map1) = out[False], out[True]
    assert not overlaps(g1, phantom)
    assert (res1.steps, res1.updates) == (res0.steps, res0.updates)  # the episode itself is the same
    assert len(g1.rooms) == len(g0.rooms) - 1 and set(g1.rooms) < set(g0.rooms)
    assert all(set(d.rooms) <= set(g1.rooms) for d in g1.doors.values())
    assert tsdf_ssim(map1, world.occupancy) > tsdf_ssim(map0, world.occupancy)


@pytest.mark.parametrize("mode", ["grid", "compact"])
def test_the_rule_is_paper_modes_only(world_of, mode):
    world = world_of(PLAN, 5)
    strat = make_strategy("greedy", predictor=PhantomOracle(world, outside_box(world)), mode=mode,
                          refine=False, drop_unreachable=True, final_refine=False)
    run_episode(world, strat, seed=3, keep_snapshots=False)
    assert strat.final_graph() is strat.topo
