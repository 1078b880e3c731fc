"""The three modes of the graph strategies (:mod:`boxmap.explore.strategies.views`): each runs to the end,
``paper`` and ``compact`` decide without the accumulated map, ``compact`` keeps nothing of the map's size,
``grid`` is the strategies' default behaviour."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from boxmap.errors import BoxMapError
from boxmap.explore.episode import free_prefix, run_episode
from boxmap.explore.settings import conf_settings
from boxmap.explore.strategies import TopoStrategy, make_strategy
from boxmap.explore.strategies.views import MODES, merged
from boxmap.mapping.predictors import NullPredictor
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

STOPS = {"done", "exhausted", "unreachable"}


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(1_000_003, 5)


def rooms_measured(world, res) -> set:
    return {int(world.room_id[r, c]) for r, c in res.poses} - {-1}


class Wrapped:
    """A strategy that hands the episode's hooks to ``self.inner`` (the wrappers below change ``decide``)."""

    def reset(self, spec, rng, start=None):
        self.inner.reset(spec, rng, start)

    @property
    def uses_ground_truth(self):
        return self.inner.uses_ground_truth

    def see_ground_truth(self, world, true_pose=None):
        self.inner.see_ground_truth(world, true_pose)


class Blindfolded(Wrapped):
    """Runs ``inner`` on a state whose accumulated map is all OCCUPIED; with ``real_reach`` its path lengths
    (``_reach``: the A* planning of ``paper`` mode) still come from the real map, and nothing else does."""

    def __init__(self, inner: TopoStrategy, real_reach: bool):
        self.inner, self.real_reach, self.name = inner, real_reach, inner.name

    def memory_bytes(self):
        return self.inner.memory_bytes()

    def decide(self, state):
        poison = np.full(state.map.grid.shape, OCCUPIED, np.uint8)
        blind = dataclasses.replace(state, map=SimpleNamespace(grid=poison, n_updates=state.map.n_updates))
        if self.real_reach:
            self.inner._reach = lambda _st, plan_map: TopoStrategy._reach(self.inner, state, plan_map)
        return self.inner.decide(blind)


@pytest.mark.parametrize("mode", MODES)
@pytest.mark.parametrize("name", ["greedy_gt", "rh_gt"])
def test_each_mode_explores_a_plan_to_the_end(world, mode, name):
    res = run_episode(world, make_strategy(name, mode=mode), seed=1, keep_snapshots=False)
    assert res.stop_reason in STOPS
    assert rooms_measured(world, res) == set(world.room_box_room.tolist())  # ground-truth boxes: every room
    assert res.updates == len(res.goals) + 1


@pytest.mark.parametrize("mode", MODES)
def test_each_mode_ends_without_network_boxes(world, mode):
    res = run_episode(world, make_strategy("greedy", predictor=NullPredictor(), mode=mode), seed=2,
                      keep_snapshots=False)
    assert res.stop_reason in STOPS and res.updates >= 1


@pytest.mark.parametrize("mode, name", [("paper", "greedy_gt"), ("paper", "rh_gt"), ("compact", "greedy_gt"),
                                        ("compact", "rh_gt")])
def test_paper_and_compact_decide_without_the_accumulated_map(world, mode, name):
    plain = run_episode(world, make_strategy(name, mode=mode), seed=4, keep_snapshots=False)
    blind_strategy = Blindfolded(make_strategy(name, mode=mode), real_reach=mode == "paper")
    blind = run_episode(world, blind_strategy, seed=4, keep_snapshots=False)
    assert plain.steps > 0
    assert (blind.poses, blind.goals, blind.steps, blind.stop_reason) == \
        (plain.poses, plain.goals, plain.steps, plain.stop_reason)
    assert blind.memory_bytes == plain.memory_bytes


def test_the_blindfold_bites_in_grid_mode(world):
    """The same poison changes what ``grid`` mode does: the test above could fail."""
    plain = run_episode(world, make_strategy("greedy_gt", mode="grid"), seed=4, keep_snapshots=False)
    blind = run_episode(world, Blindfolded(make_strategy("greedy_gt", mode="grid"), real_reach=True), seed=4,
                        keep_snapshots=False)
    assert (blind.poses, blind.steps) != (plain.poses, plain.steps)


def _big_arrays(obj, size: int, seen=None, where="strategy") -> list[str]:
    """Paths of the numpy arrays of at least ``size`` cells reachable from ``obj``'s attributes."""
    seen = set() if seen is None else seen
    if id(obj) in seen:
        return []
    seen.add(id(obj))
    if isinstance(obj, np.ndarray):
        return [where] if obj.size >= size else []
    if isinstance(obj, dict):
        items = obj.items()
    elif isinstance(obj, (list, tuple, set)):
        items = enumerate(obj)
    elif hasattr(obj, "__dict__"):
        items = vars(obj).items()
    else:
        return []
    return [p for k, v in items for p in _big_arrays(v, size, seen, f"{where}.{k}")]


class Recorder(Wrapped):
    """``inner`` that records, after each decision, the map-sized arrays it keeps (its predictor aside:
    the ground-truth stand-in for the network holds the world)."""

    def __init__(self, inner):
        self.inner, self.name, self.kept = inner, inner.name, []

    def decide(self, state):
        d = self.inner.decide(state)
        own = {k: v for k, v in vars(self.inner).items() if k not in ("predictor", "_pred")}
        self.kept.append(_big_arrays(own, state.map.grid.size))
        return d


@pytest.mark.parametrize("mode, name, keeps", [("compact", "greedy_gt", False), ("compact", "rh_gt", False),
                                               ("paper", "greedy_gt", False), ("grid", "greedy_gt", True),
                                               ("compact", "hybrid", True)])
def test_what_keeps_a_map_sized_array_between_steps(world, mode, name, keeps):
    kw = {"predictor": NullPredictor()} if name == "hybrid" else {}
    rec = Recorder(make_strategy(name, mode=mode, **kw))
    run_episode(world, rec, seed=5, keep_snapshots=False)
    assert rec.kept and all(bool(k) == keeps for k in rec.kept), rec.kept
    assert rec.inner.keeps_grid() == keeps


@pytest.mark.parametrize("mode", MODES)
def test_memory_and_final_map_by_mode(world, mode):
    s = make_strategy("greedy_gt", mode=mode)
    run_episode(world, s, seed=6, keep_snapshots=False)
    if mode == "grid":  # consolidated on the accumulated map, which M1 counts too
        assert s.memory_bytes() == s.topo.memory_bytes + world.occupancy.size
        assert s.final_graph() is not s.topo
    else:  # the graph as it stands is the map and the memory
        assert s.memory_bytes() == s.topo.memory_bytes < world.occupancy.size / 10
        assert s.final_graph() is s.topo


def test_grid_mode_is_the_default_strategy(world):
    """``eval.mode=grid`` from the config groups runs what the strategies do by default."""
    for name in ("greedy", "rh", "hybrid"):
        assert conf_settings(name, mode="grid") == conf_settings(name)
        assert make_strategy(name).mode == "grid"
    a = run_episode(world, make_strategy("greedy_gt", **conf_settings("greedy_gt", mode="grid")), seed=7,
                    keep_snapshots=False)
    b = run_episode(world, make_strategy("greedy_gt"), seed=7, keep_snapshots=False)
    assert (a.poses, a.goals, a.steps, a.memory_bytes) == (b.poses, b.goals, b.steps, b.memory_bytes)


def test_eval_mode_reaches_the_graph_strategies_only():
    assert conf_settings("greedy", mode="paper")["mode"] == "paper"
    assert conf_settings("hybrid", mode="compact")["mode"] == "compact"
    assert "mode" not in conf_settings("frontier", mode="paper")
    with pytest.raises(BoxMapError, match="papr"):
        conf_settings("greedy", mode="papr")
    with pytest.raises(ValueError, match="mode"):
        make_strategy("greedy_gt", mode="papr")


def test_merged_writes_the_scan_over_the_rendering():
    base = np.array([[FREE, OCCUPIED, UNKNOWN]], np.uint8)
    scan = np.array([[UNKNOWN, FREE, OCCUPIED]], np.uint8)
    assert merged(base, scan).tolist() == [[FREE, FREE, OCCUPIED]]
    assert base.tolist() == [[FREE, OCCUPIED, UNKNOWN]]


def test_a_given_path_is_followed_up_to_the_first_wall():
    occ = np.full((3, 5), FREE, np.uint8)
    occ[1, 3] = OCCUPIED
    path = np.array([[1, 0], [1, 1], [1, 2], [1, 3], [1, 4]])
    assert free_prefix(path, occ).tolist() == [[1, 0], [1, 1], [1, 2]]
    assert free_prefix(path[:3], occ).tolist() == path[:3].tolist()
    occ = np.full((2, 2), FREE, np.uint8)
    occ[0, 1] = occ[1, 0] = OCCUPIED  # a diagonal squeeze between two walls
    assert free_prefix(np.array([[0, 0], [1, 1]]), occ).tolist() == [[0, 0]]
