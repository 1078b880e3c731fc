import json

import numpy as np
import pytest

from boxmap.explore.__main__ import main as explore_main
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies.frontier import FrontierStrategy
from boxmap.world.generate import generate


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(3, 5)


def test_frontier_episode_explores_the_plan(world):
    res = run_episode(world, FrontierStrategy(), seed=1)
    assert res.stop_reason in ("done", "exhausted")
    assert res.coverage > 0.95
    # measurements only at the start and at reached goals
    assert res.updates == len(res.poses) == len(res.goals) + 1
    assert [tuple(p) for p in res.poses[1:]] == [tuple(g) for g in res.goals]
    # steps are the moves of the followed paths
    assert res.steps == sum(len(s.path) - 1 for s in res.snapshots if s.path is not None)
    assert res.distance_m >= res.steps * world.spec.resolution - 1e-9


def test_same_seed_same_episode(world):
    a = run_episode(world, FrontierStrategy(), seed=5, keep_snapshots=False)
    b = run_episode(world, FrontierStrategy(), seed=5, keep_snapshots=False)
    assert a.to_json() | {"wall_s": 0} == b.to_json() | {"wall_s": 0}


def test_caps_stop_with_their_reason(world):
    res = run_episode(world, FrontierStrategy(), seed=1, config=ExploreConfig(max_updates=2))
    assert (res.stop_reason, res.updates) == ("max_updates", 2)
    res = run_episode(world, FrontierStrategy(), seed=1, config=ExploreConfig(max_steps=3))
    assert res.stop_reason == "max_steps" and res.steps <= 3


def test_on_measurement_sees_the_map_before_each_scan(world):
    seen = []
    run_episode(
        world,
        FrontierStrategy(),
        seed=2,
        keep_snapshots=False,
        on_measurement=lambda prev, local, pose: seen.append((prev.copy(), local, pose)),
    )
    assert (seen[0][0] == 0).all()  # nothing known before the first scan
    assert (seen[1][0] != 0).any()


def test_cli_writes_json_and_png(tmp_path):
    plan = tmp_path / "p.json"
    from boxmap.world.formats import write_plan

    write_plan(generate(0, 4), plan)
    assert (
        explore_main(
            ["--plan", str(plan), "--strategy", "frontier", "--seed", "0", "--out", str(tmp_path / "run")]
        )
        == 0
    )
    ep = json.loads((tmp_path / "run" / "episode.json").read_text())
    assert {"steps", "updates", "stop_reason", "coverage"} <= set(ep)
    assert (tmp_path / "run" / "progression.png").stat().st_size > 10_000
    assert np.isfinite(ep["coverage"])


def test_cli_bad_plan_is_one_line_exit_2(tmp_path, capsys):
    from boxmap.cli import run

    bad = tmp_path / "bad.json"
    bad.write_text("{not json")
    assert run(explore_main, ["--plan", str(bad), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "bad.json" in err[0]
    assert run(explore_main, ["--plan", str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")]) == 2


def test_cli_takes_the_strategy_group_and_rejects_a_misspelled_setting(tmp_path, capsys):
    from boxmap.cli import run

    args = ["--strategy", "frontier", "--plan-seed", "0", "--rooms", "3", "--max-updates", "2"]
    assert run(explore_main, [*args, "--set", "lam=0.2", "--out", str(tmp_path / "a")]) == 0
    assert run(explore_main, [*args, "--set", "lamm=0.2", "--out", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "lamm" in err[0]


def test_cli_mode_reaches_the_graph_strategy(tmp_path):
    args = ["--strategy", "greedy_gt", "--plan-seed", "0", "--rooms", "4", "--seed", "0"]
    assert explore_main([*args, "--mode", "paper", "--out", str(tmp_path / "paper")]) == 0
    assert explore_main([*args, "--mode", "grid", "--out", str(tmp_path / "grid")]) == 0
    paper = json.loads((tmp_path / "paper" / "episode.json").read_text())
    grid = json.loads((tmp_path / "grid" / "episode.json").read_text())
    # the graph alone against the graph and the accumulated grid it keeps
    assert paper["memory_bytes"] < grid["memory_bytes"]
    with pytest.raises(SystemExit):
        explore_main([*args, "--mode", "papr", "--out", str(tmp_path / "bad")])


def test_the_command_line_explores_a_generated_office(tmp_path):
    """``--generator office --plan-seed S --rooms N``: the episode runs on that office and names it."""
    from boxmap.world.office import random_office

    assert explore_main(["--generator", "office", "--plan-seed", "5", "--rooms", "10", "--max-updates", "3",
                         "--out", str(tmp_path)]) == 0
    episode = json.loads((tmp_path / "episode.json").read_text())
    assert episode["plan"] == random_office(5, 10).name and episode["updates"] == 3
