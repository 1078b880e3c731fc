"""bench decide: the parts of a decision are timed without changing the episode (a tiny run)."""

from __future__ import annotations

import json

import pytest

from boxmap.bench import main as bench_main
from boxmap.benches import decide
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies import make_strategy
from boxmap.mapping import step as mapping_step
from boxmap.mapping.topo import TopoGraph

KEYS = [f"{p}_ms" for p in decide.PARTS] + ["total_ms", "total_ms_median", "total_ms_max", "updates"]


@pytest.fixture(scope="module")
def world(world_of):
    return world_of(3, 3)


def test_timing_leaves_the_episode_unchanged_and_puts_the_functions_back(world):
    timed, _ = decide.predictors(["small"])["small"]
    before = (mapping_step.refine_prediction, TopoGraph.update, decide.boxmap_base.build_nav)
    cfg = ExploreConfig(max_updates=3)
    plain = run_episode(world, make_strategy("greedy", predictor=timed), seed=0, config=cfg,
                        keep_snapshots=False)
    ups = decide.time_decisions(world, "greedy", timed, seeds=(0,), explore={"max_updates": 3})
    assert (mapping_step.refine_prediction, TopoGraph.update, decide.boxmap_base.build_nav) == before
    assert len(plain.goals) <= len(ups) <= plain.updates  # one decision per measurement (but at the cap)
    again = run_episode(world, make_strategy("greedy", predictor=timed), seed=0, config=cfg,
                        keep_snapshots=False)
    assert again.steps == plain.steps and again.poses == plain.poses
    for u in ups:
        assert all(u[p] >= 0 for p in decide.PARTS)
        assert u["network"] > 0 and u["graph_update"] > 0 and u["nav"] > 0
        assert sum(u[p] for p in decide.PARTS) == pytest.approx(u["total"])


def test_bench_decide_reports_every_part(world):
    res = decide.bench_decide({"tiny": world}, strategies=("greedy",), models=("small", "paper"),
                              seeds=(0,), warmup=False)
    assert res["tiny"]["grid"] == list(world.occupancy.shape)
    assert list(res["tiny"]["greedy"]) == ["paper", "compact", "grid"]
    for mode in ("paper", "compact", "grid"):
        for m in ("small", "paper"):
            assert list(res["tiny"]["greedy"][mode][m]) == KEYS
            assert res["tiny"]["greedy"][mode][m]["updates"] > 0


def test_cli_skips_a_missing_data_folder(tmp_path, capsys):
    assert bench_main(["decide", "--rooms", "2", "--seeds", "0", "--strategies", "greedy",
                       "--models", "small", "--data", str(tmp_path / "none")]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["real_plans"].startswith("skipped") and list(out["plans"]) == ["generated-2-rooms"]
    assert list(out["plans"]["generated-2-rooms"]["greedy"]["paper"]["small"]) == KEYS
