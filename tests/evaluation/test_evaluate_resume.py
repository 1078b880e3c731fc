"""An evaluation rerun into the same ``out=`` skips finished episodes and ends with the same summary.json;
a rerun of another configuration is refused."""

import json
import subprocess
import sys

import pytest

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.evaluation.resume import RUN_CONFIG
from boxmap.evaluation.run import evaluate


def cfg(out, *extra):
    return compose("evaluate", [
        "eval.n_plans=2", "eval.n_starts=1", "eval.n_rooms=3", "eval.strategies=[frontier]",
        "eval.explore.max_updates=6", "eval.progress=false", "eval.figures=false", f"out={out}", *extra])


def test_rerun_after_a_kill_gives_the_same_summary_bytes(tmp_path):
    whole, cut = tmp_path / "whole", tmp_path / "cut"
    evaluate(cfg(whole))
    evaluate(cfg(cut))
    episodes = sorted((cut / "episodes").glob("*.json"))
    assert len(episodes) == 2 and (cut / RUN_CONFIG).is_file()
    # as killed after its first episode: the second never written, no tables yet
    episodes[1].unlink()
    for name in ("summary.json", "episodes.csv", "details.json", "table.md"):
        (cut / name).unlink()
    kept = episodes[0].stat().st_mtime_ns
    evaluate(cfg(cut))
    assert episodes[0].stat().st_mtime_ns == kept  # reused, not run again
    assert (cut / "summary.json").read_bytes() == (whole / "summary.json").read_bytes()
    assert (cut / "episodes.csv").read_text().count("\n") == (whole / "episodes.csv").read_text().count("\n")


def test_a_torn_episode_file_is_run_again(tmp_path):
    out = tmp_path / "ev"
    first = evaluate(cfg(out))
    victim = sorted((out / "episodes").glob("*.json"))[0]
    victim.write_text(victim.read_text()[:40])
    assert evaluate(cfg(out)) == first
    assert json.loads(victim.read_text())["row"]["strategy"] == "frontier"


def test_another_configuration_into_the_same_out_is_refused(tmp_path):
    out = tmp_path / "ev"
    evaluate(cfg(out, "eval.n_plans=1"))
    evaluate(cfg(out, "eval.n_plans=2"))  # more plans, same episodes: fine
    with pytest.raises(BoxMapError, match=r"eval\.explore\.max_updates: 6 before, 7 now"):
        evaluate(cfg(out, "eval.explore.max_updates=7"))


@pytest.mark.slow
def test_cli_refuses_a_mismatch_with_one_line_exit_2(tmp_path):
    base = [sys.executable, "-m", "boxmap.evaluate", "eval.n_plans=1", "eval.n_starts=1", "eval.n_rooms=3",
            "eval.strategies=[frontier]", "eval.explore.max_updates=4", "eval.figures=false",
            f"out={tmp_path / 'o'}"]
    assert subprocess.run(base, capture_output=True, text=True, timeout=300).returncode == 0
    p = subprocess.run([*base, "eval.seed=1"], capture_output=True, text=True, timeout=300)
    err = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(err) == 1
    assert RUN_CONFIG in err[0] and "eval.seed" in err[0]
