"""Real training subprocesses stopped by SIGTERM, SIGINT and SIGKILL resume exactly; 2-process DDP on CPU
(``trainer=ddp_cpu``) gives the ranks disjoint plans and resumes both ranks' streams."""

import subprocess

import pytest

from boxmap.benches.resume import kill_resume, train_command
from boxmap.training.sample_log import effective_steps


@pytest.mark.slow
def test_stopped_three_ways_and_resumed_the_run_matches_the_uninterrupted_one(tmp_path):
    r = kill_resume(tmp_path, steps=24, kills=3, every=4, workers=2,
                    signals=("SIGTERM", "SIGINT", "SIGKILL"), seed=1)
    codes = [launch["rc"] for launch in r["launches"]]
    assert codes == [143, 130, -9, 0], r["launches"]
    for launch in r["launches"][:2]:  # one line: where it saved and the command that resumes
        line = launch["last_line"]
        assert f"interrupted by {launch['signal']}" in line
        assert "resume: python -m boxmap.train" in line and "ckpt_path=" in line and "last.ckpt" in line
    for before, after in zip(r["launches"], r["launches"][1:], strict=False):
        assert after["resumed_from"] is not None and after["resumed_from"] <= before["reached"]
    # SIGTERM and SIGINT save at the step they stopped; SIGKILL falls back to the last periodic checkpoint
    assert [r["launches"][i]["resumed_from"] for i in (1, 2)] == [r["launches"][i]["reached"] for i in (0, 1)]
    assert r["reference_steps"] == r["final_step"] == 24
    assert r["identical_stream"] and r["seen_twice"] == 0 and r["missed"] == 0


def run(cmd):
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:]
    return p.stdout + p.stderr


@pytest.mark.slow
def test_ddp_cpu_ranks_see_disjoint_plans_and_both_resume(tmp_path):
    run(train_command(tmp_path, 4, 4, 0, ["trainer=ddp_cpu"]))
    out = run(train_command(tmp_path, 8, 4, 0, ["trainer=ddp_cpu", "ckpt_path=last"]))
    assert "at step 4 of 8" in out
    steps = effective_steps(tmp_path / "ids.jsonl")  # gathered over the ranks by Lightning's all_gather
    assert sorted(steps) == list(range(1, 9)) and all(len(ids) == 2 for ids in steps.values())
    per_rank = [[tuple(x) for s in sorted(steps) for x in steps[s][rank]] for rank in (0, 1)]
    plans = [{i[1] for i in ids} for ids in per_rank]
    assert plans[0] and plans[1] and not plans[0] & plans[1]
    for rank, ids in enumerate(per_rank):
        assert ids == sorted(set(ids))  # each rank's stream goes on across the resume: nothing twice
        assert {k % 2 for k in plans[rank]} == {rank}
