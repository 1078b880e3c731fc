"""Office-scale exploration: large worlds finish under the caps, caps scale with the world, unreachable free
space is left out of coverage, folders of worlds skip their maps' images, bench explore reports JSON."""

from __future__ import annotations

import json

import numpy as np
import pytest

from boxmap.bench import main as bench_main
from boxmap.explore.episode import HOME_AREA_M2, ExploreConfig, run_episode, sample_start
from boxmap.explore.metrics import coverage, episode_metrics
from boxmap.explore.settings import conf_settings
from boxmap.explore.strategies import make_strategy
from boxmap.world.formats import write_plan
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN
from boxmap.world.office import office_plan
from boxmap.world.raster import rasterize
from boxmap.world.worlds import largest_free_component, reachable_free, read_world, world_files


@pytest.fixture(scope="module")
def office():
    return rasterize(office_plan(0, 40))


def _free_area(world) -> float:
    return float((world.occupancy == FREE).sum()) * world.spec.resolution ** 2


def test_the_office_is_larger_than_a_home_and_its_caps_scale(office, world_of):
    assert _free_area(office) > 2 * HOME_AREA_M2
    cfg = ExploreConfig()
    big = cfg.for_world(office)
    scale = _free_area(office) / HOME_AREA_M2
    assert big.max_updates >= cfg.max_updates * scale and big.max_steps >= cfg.max_steps * scale
    home = world_of(0, 5)
    assert cfg.for_world(home) == cfg  # a home keeps the configured caps
    assert ExploreConfig(scale_caps=False).for_world(office).max_steps == cfg.max_steps


def test_frontier_explores_a_large_office_to_the_end_under_the_cap(office):
    s = make_strategy("frontier", **conf_settings("frontier"))
    res = run_episode(office, s, seed=0, keep_snapshots=False)
    cap = ExploreConfig().for_world(office)
    assert res.stop_reason == "done"
    assert res.updates < cap.max_updates and res.steps < cap.max_steps
    assert res.coverage > 0.95


@pytest.mark.slow
def test_greedy_explores_a_large_office_under_the_cap(office):
    from boxmap.mapping.predictors import ModelPredictor, load_predictor  # the network: slow to load

    s = make_strategy("greedy", predictor=ModelPredictor(load_predictor(None)),
                      **conf_settings("greedy", None, "paper"))
    res = run_episode(office, s, seed=0, keep_snapshots=False)
    cap = ExploreConfig().for_world(office)
    assert res.stop_reason not in ("max_steps", "max_updates")
    assert res.steps < cap.max_steps
    assert res.coverage > 0.9


def test_unreachable_free_space_is_not_counted(world_of):
    world = world_of(0, 5)
    occ = world.occupancy.copy()
    # a closed pocket of free space in the wall margin, reachable from nowhere
    occ[1:3, 1:3] = FREE
    start = sample_start(world, np.random.default_rng(0))
    reach = reachable_free(occ, start)
    assert not reach[1:3, 1:3].any() and reach[start]
    assert not largest_free_component(occ)[1:3, 1:3].any()
    seen = np.where(reach, FREE, UNKNOWN).astype(np.uint8)
    no_rooms = np.full(occ.shape, -1, np.int16)
    assert coverage(seen, no_rooms, reach) == 1.0  # all the reachable free space, the pocket not counted
    assert coverage(seen, no_rooms, occ == FREE) < 1.0
    half = seen.copy()
    half[: occ.shape[0] // 2] = UNKNOWN
    assert coverage(half, no_rooms, reach) < 1.0


def test_a_world_without_rooms_has_no_room_scores_and_free_space_coverage(world_of):
    world = world_of(0, 5)
    bare = type(world)(**{**world.__dict__, "room_id": np.full(world.room_id.shape, -1, np.int16)})
    s = make_strategy("frontier", **conf_settings("frontier"))
    res = run_episode(bare, s, seed=0, config=ExploreConfig(max_updates=3), keep_snapshots=False)
    m = episode_metrics(res, bare)
    assert m["room_recall"] is None and m["room_precision"] is None
    assert m["coverage"] == pytest.approx(res.coverage)  # one free component: all free space is reachable


def test_world_files_skip_the_images_a_map_names(tmp_path):
    (tmp_path / "a.yaml").write_text("image: a.pgm\nrooms: a_rooms.png\nresolution: 0.05\n")
    for name in ("a.pgm", "a_rooms.png", "b.png", "notes.md"):
        (tmp_path / name).write_bytes(b"")
    names = [p.name for p in world_files(tmp_path)]
    assert names == ["a.yaml", "b.png"]


def test_bench_explore_prints_json_with_sizes_and_timings(tmp_path, capsys):
    plan = tmp_path / "office.json"
    write_plan(office_plan(0, 12), plan)
    assert bench_main(["explore", "--plan", str(plan), "--strategies", "frontier", "--repeats", "2",
                       "--min-seconds", "0"]) == 0
    out = json.loads(capsys.readouterr().out)
    worlds = out["worlds"]
    assert list(worlds)[0] == "generated-5-rooms" and len(worlds) == 2
    big = worlds[list(worlds)[1]]
    small = worlds["generated-5-rooms"]
    assert big["free_area_m2"] > small["free_area_m2"] and big["rooms"] > small["rooms"]
    for w in worlds.values():
        row = w["frontier"]
        assert row["ms_per_update"] > 0 and row["ms_per_step"] > 0 and row["updates"] >= 1
        assert row["stop_reason"] == "done"
        assert len(row["ms_per_update_runs"]) == 2 and row["ms_per_update"] in row["ms_per_update_runs"]
    assert out["ratio_ms_per_update"]["frontier"]["generated-5-rooms"] == pytest.approx(1.0)


def test_office_plans_are_valid_and_grow_with_the_rooms_asked():
    small, big = office_plan(0, 12), office_plan(0, 60)
    assert len(big.rooms) > len(small.rooms) >= 8
    occ = rasterize(big).occupancy
    assert (occ == OCCUPIED).any() and largest_free_component(occ).sum() == (occ == FREE).sum()


def test_a_yaml_map_is_read_as_a_world_and_explored(tmp_path):
    import cv2  # the test writes its own map image

    img = np.zeros((120, 200), np.uint8)  # black: wall
    img[10:110, 10:95] = 254  # two free rooms (0.05 m/px) joined by a doorway
    img[10:110, 105:190] = 254
    img[50:70, 95:105] = 254
    img[0:5, 0:5] = 205  # unknown
    cv2.imwrite(str(tmp_path / "m.pgm"), img)
    (tmp_path / "m.yaml").write_text("image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
                                     "occupied_thresh: 0.65\nfree_thresh: 0.196\n")
    world = read_world(tmp_path / "m.yaml")
    assert world.spec.resolution == pytest.approx(0.14)
    free = world.occupancy == FREE
    assert free.sum() * 0.14**2 == pytest.approx(2 * 5.0 * 4.25, rel=0.25)
    assert largest_free_component(world.occupancy).sum() == free.sum()  # the doorway joins them
    assert [p.name for p in world_files(tmp_path)] == ["m.yaml"]
    res = run_episode(world, make_strategy("frontier", **conf_settings("frontier")), seed=0,
                      keep_snapshots=False)
    m = episode_metrics(res, world)
    assert m["room_recall"] is None and 0.9 < m["coverage"] <= 1.0


def test_a_room_beyond_the_measured_map_is_approached_as_near_as_astar_reaches():
    """Paper mode, ground-truth boxes, an office whose west end the robot has not measured when its east
    rooms are done: without ``reach_near_px`` the rooms there are out of A*'s reach and the episode ends
    ``unreachable``; with it the robot goes to the reachable cell nearest to them and finds them all."""
    from boxmap.world.office import random_office

    world = rasterize(random_office(1_000_000, 20))

    def run(**over):
        s = make_strategy("greedy_gt", **conf_settings("greedy_gt", over, "paper"))
        return run_episode(world, s, seed=0, keep_snapshots=False)

    without, with_ = run(reach_near_px=None), run(reach_near_px=8.0)
    assert without.stop_reason == "unreachable" and without.coverage < 0.9
    assert with_.stop_reason == "done" and with_.coverage > 0.99
