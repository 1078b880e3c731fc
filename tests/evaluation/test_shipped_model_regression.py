"""The shipped model explores validation plans as it should: Greedy takes fewer steps than frontier
exploration and its final map finds the rooms (floors well below what it measures; the measured values are
in docs/failure_behaviour_runs.md)."""

import pytest

from boxmap.configs import compose
from boxmap.evaluation.run import evaluate

FLOORS = {"paper": {"room_recall": 0.7, "ssim": 0.6}, "grid": {"room_recall": 0.8, "ssim": 0.8}}
"""Per mode, the least room recall and SSIM Greedy's final map may have on these plans."""


def run(out, mode, strategies):
    return evaluate(compose("evaluate", [
        "eval.split=val", "eval.n_plans=12", "eval.n_starts=1", f"eval.strategies=[{','.join(strategies)}]",
        f"eval.mode={mode}", "eval.progress=false", "eval.figures=false", f"out={out}"]))["strategies"]


@pytest.fixture(scope="module")
def frontier(tmp_path_factory):
    return run(tmp_path_factory.mktemp("frontier"), "grid", ["frontier"])["frontier"]


@pytest.mark.slow
@pytest.mark.parametrize("mode", ["paper", "grid"])
def test_greedy_beats_frontier_and_finds_the_rooms(tmp_path, frontier, mode):
    greedy = run(tmp_path, mode, ["greedy"])["greedy"]
    assert greedy["episodes"] == frontier["episodes"] == 12
    assert greedy["steps"] < frontier["steps"]
    assert greedy["room_recall"] >= FLOORS[mode]["room_recall"]
    assert greedy["ssim"] >= FLOORS[mode]["ssim"]
