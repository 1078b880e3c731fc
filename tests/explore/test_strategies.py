"""Graph strategies with the ground-truth ("oracle") predictor, tours, the oracle bound, C4 and C5."""

import itertools

import numpy as np
import pytest

from boxmap.explore.episode import run_episode
from boxmap.explore.strategies import make_strategy
from boxmap.explore.strategies.oracle import gtsp_tour
from boxmap.explore.strategies.tours import greedy_tour, held_karp, tour_cost
from boxmap.mapping import build_nav
from boxmap.mapping.predictors import NullPredictor, OraclePredictor
from boxmap.mapping.topo import TopoGraph
from boxmap.world.generate import generate


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(1_100_001, 5)


def rooms_measured(world, res) -> set:
    return {int(world.room_id[r, c]) for r, c in res.poses} - {-1}


@pytest.fixture(scope="module")
def runs(world):
    return {s: run_episode(world, make_strategy(s), seed=3, keep_snapshots=False)
            for s in ("greedy_gt", "rh_gt", "oracle")}


@pytest.mark.parametrize("name", ["greedy_gt", "rh_gt", "oracle"])
def test_visits_every_room(world, runs, name):
    res = runs[name]
    assert res.stop_reason == "done"
    assert rooms_measured(world, res) == set(world.room_box_room.tolist())
    assert res.updates == len(res.goals) + 1


def test_oracle_is_a_lower_bound(runs):
    assert runs["oracle"].steps <= runs["greedy_gt"].steps
    assert runs["oracle"].steps <= runs["rh_gt"].steps


def test_graph_memory_is_the_graph_and_the_grid_it_keeps(world, runs):
    graph = runs["greedy_gt"].memory_bytes - world.occupancy.size  # grid mode keeps the accumulated map
    assert 0 < graph < world.occupancy.size / 10


def test_rh_tour_is_no_longer_than_greedy_on_the_same_graph(world):
    t = TopoGraph(world.occupancy.shape)
    pose = (40, 50)
    t.update(OraclePredictor(world).predict(None, pose), pose, check_map=world.occupancy)
    nav = build_nav(t, (pose[1] + 0.5, pose[0] + 0.5))
    targets = [nav.group_target(g)[0] for g in range(len(nav.groups))]
    d = np.zeros((len(targets) + 1,) * 2)
    dist = nav.dist_from_robot()
    d[0, 1:] = [dist[("box", k)] for k in targets]
    d[1:, 0] = d[0, 1:]
    d[1:, 1:] = nav.distance_matrix(targets)
    (_, c_greedy), (order, c_rh) = greedy_tour(d), held_karp(d)
    assert c_rh <= c_greedy + 1e-9
    assert np.isclose(tour_cost(d, order), c_rh)


def test_held_karp_and_gtsp_are_exact():
    rng = np.random.default_rng(0)
    for n in (1, 3, 6):
        pts = rng.uniform(0, 10, (n + 1, 2))
        d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
        brute = min(tour_cost(d, p) for p in itertools.permutations(range(1, n + 1)))
        order, cost = held_karp(d)
        assert np.isclose(cost, brute) and sorted(order) == list(range(1, n + 1))
    # generalised: 3 groups of 2 candidates
    pts = rng.uniform(0, 10, (6, 2))
    labels = np.array([0, 0, 1, 1, 2, 2])
    d = np.hypot(*(pts[:, None] - pts[None]).transpose(2, 0, 1))
    d0 = np.hypot(*(pts - 5.0).T)
    brute = min(
        d0[p[0]] + sum(d[a, b] for a, b in zip(p, p[1:], strict=False))
        for perm in itertools.permutations(range(3))
        for pick in itertools.product((0, 1), repeat=3)
        for p in [[2 * g + pick[g] for g in perm]]
    )
    order, cost = gtsp_tour(d0, d, labels, 3)
    assert np.isclose(cost, brute) and sorted(labels[order].tolist()) == [0, 1, 2]


class BogusPredictor(OraclePredictor):
    """Ground truth plus a room in the wall margin, which no free cell reaches."""

    def predict(self, inputs, pose_rc):
        p = super().predict(inputs, pose_rc)
        from boxmap.world.grid import world_to_crop

        extra = np.clip(world_to_crop(np.array([[0.0, 0.0, 3.0, 3.0]]), pose_rc), 0, 1).astype(np.float32)
        p.room_boxes = np.concatenate([p.room_boxes, extra])
        p.room_scores = np.ones(len(p.room_boxes), np.float32)
        return p


def test_an_unreachable_predicted_room_does_not_trap_the_robot(world):
    strat = make_strategy("greedy", refine=False)  # refine would drop the unseen box itself
    strat.predictor = BogusPredictor(world)
    res = run_episode(world, strat, seed=3, keep_snapshots=False)
    assert res.stop_reason in ("unreachable", "exhausted")
    assert rooms_measured(world, res) == set(world.room_box_room.tolist())
    assert res.updates < 15


@pytest.mark.parametrize("name", ["frontier_nn", "hybrid"])
def test_baselines_with_ground_truth_boxes_explore(world, name):
    res = run_episode(world, make_strategy(name, predictor="oracle"), seed=3, keep_snapshots=True)
    assert res.stop_reason in ("done", "exhausted")
    assert res.coverage > 0.9
    assert res.snapshots[0].info["inputs"].shape == (2, 128, 128)
    if name == "hybrid":
        assert 0 < res.memory_bytes - world.occupancy.size < world.occupancy.size / 10  # map and graph


def test_same_seed_same_episode(world):
    a = run_episode(world, make_strategy("rh_gt"), seed=5, keep_snapshots=False)
    b = run_episode(world, make_strategy("rh_gt"), seed=5, keep_snapshots=False)
    assert a.to_json() | {"wall_s": 0} == b.to_json() | {"wall_s": 0}


def test_cli_graph_strategy_and_missing_weights(tmp_path, capsys):
    import json

    from boxmap.cli import run
    from boxmap.explore.__main__ import main
    from boxmap.world.formats import write_plan

    plan = tmp_path / "p.json"
    write_plan(generate(0, 5), plan)
    out = str(tmp_path / "r")
    assert main(["--plan", str(plan), "--strategy", "greedy_gt", "--seed", "0", "--out", out]) == 0
    ep = json.loads((tmp_path / "r" / "episode.json").read_text())
    assert ep["strategy"] == "greedy_gt" and ep["stop_reason"] == "done"
    assert (tmp_path / "r" / "progression.png").is_file()
    rc = run(main, ["--plan", str(plan), "--strategy", "greedy", "--weights", str(tmp_path / "none.pt"),
                    "--out", str(tmp_path / "r2")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and "none.pt" in err[0]


def test_with_no_room_left_in_the_graph_the_robot_finishes_on_frontiers(world):
    stuck = run_episode(world, make_strategy("greedy", predictor=NullPredictor(), finish_frontiers=False),
                        seed=3, keep_snapshots=False)
    assert stuck.stop_reason == "done" and stuck.updates == 1 and stuck.coverage < 0.6
    res = run_episode(world, make_strategy("greedy", predictor=NullPredictor()), seed=3,
                      keep_snapshots=False)
    assert res.coverage > 0.8 and res.updates > 1  # it looked until no doorway-sized frontier was left


def test_the_final_map_is_the_graph_checked_on_the_whole_map(world):
    from boxmap.explore.metrics import hamming

    strat = make_strategy("greedy", predictor=NullPredictor(), refine=False)
    res = run_episode(world, strat, seed=3, keep_snapshots=False)
    assert not strat.topo.rooms  # the network never predicted a room, nor refined one in ...
    assert hamming(strat.topo.render(), world.occupancy) > 0.5
    # ... but the robot saw them: the final graph has every room it measured whole
    assert hamming(strat.map_estimate(), world.occupancy) < 1.0 - res.coverage + 0.05
    strat.final_refine = False
    assert (strat.map_estimate() == strat.topo.render()).all()


def test_open_frontiers_are_the_ones_the_graph_does_not_explain():
    from boxmap.explore.strategies.greedy import GreedyStrategy
    from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN

    grid = np.full((40, 70), OCCUPIED, np.uint8)
    grid[5:35, 5:35] = FREE  # a room 30 x 30 ...
    grid[15:19, 12:16] = UNKNOWN  # ... with a shadow in it (a frontier of 12 cells)
    grid[5:35, 36:65] = FREE
    grid[5:35, 50:65] = UNKNOWN  # a second room half seen: a frontier along its unseen half
    s = GreedyStrategy(predictor="oracle")
    s.topo = TopoGraph(grid.shape)

    def goals(**kw):
        return sorted(int(f.goal[1]) for f in s.open_frontiers(grid, **kw))

    assert len(goals()) == 2  # no rooms in the graph: both frontiers are open
    a = s.topo.add_room([5, 5, 35, 35])  # 98% of it known: the shadow is a shadow
    assert goals() == [49]
    s.topo.rooms[a].box = np.array([5.0, 5, 45, 35])  # a box drawn over unseen space hides nothing
    s.topo.rooms[a].exact = False
    grid2 = grid.copy()
    grid2[5:35, 35:45] = UNKNOWN
    assert len(s.open_frontiers(grid2)) >= 2
    s.topo.rooms[a].box = np.array([5.0, 5, 35, 35])
    s.topo.rooms[a].exact = True
    assert goals() == [49]  # a room measured whole hides its shadows
    assert goals(unvisited=[np.array([36.0, 5, 65, 35])]) == []  # visiting that room will show the rest


def test_a_frontier_at_the_laser_range_stays_open_under_a_box():
    from boxmap.explore.strategies.greedy import GreedyStrategy
    from boxmap.world.grid import FREE, UNKNOWN

    grid = np.full((80, 80), UNKNOWN, np.uint8)
    grid[10:70, 10:70] = FREE  # open space seen from (40, 40) as far as a 30 px laser reaches
    s = GreedyStrategy(predictor="oracle")
    s.topo = TopoGraph(grid.shape)
    s.topo.add_room([10, 10, 71, 71])  # a box 97% known: its frontiers look like shadows ...
    assert s.open_frontiers(grid) == []
    assert s.open_frontiers(grid, poses=[(40, 40)], range_px=60.0) == []  # (seen from near: shadows)
    assert len(s.open_frontiers(grid, poses=[(40, 40)], range_px=30.0)) == 1  # ... the laser ran out
