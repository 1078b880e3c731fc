"""Every command-line tool turns bad input into exit code 2 and ONE line on stderr naming the file (or the
key) and the problem: one subprocess per tool and input, run side by side."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor

import pytest
import torch

from boxmap.configs import net_kwargs
from boxmap.model.boxmap import BoxMapNet
from boxmap.model.safe_load import UNSAFE_ENV
from boxmap.world.formats import write_plan
from boxmap.world.generate import generate

from . import inputs
from .test_safe_load import malicious_weights


def run_all(cases: dict[str, tuple[list[str], str]], cwd, env) -> dict[str, tuple[int, str]]:
    """``{name: (returncode, stderr)}`` of ``python -m ARGS`` for every case, four at a time."""
    def one(args):
        p = subprocess.run([sys.executable, "-m", *args], capture_output=True, text=True, timeout=500,
                           cwd=cwd, env=env)
        return p.returncode, p.stderr

    with ThreadPoolExecutor(4) as pool:
        results = pool.map(one, [args for args, _ in cases.values()])
    return dict(zip(cases, results, strict=True))


def bad_files(tmp_path) -> dict:
    """One damaged or hostile file of each kind the tools read."""
    (tmp_path / "bad.json").write_text('{"verts": [[0,0],[1')
    (tmp_path / "bad.png").write_bytes(inputs.png_bytes(inputs.rplan_image())[:100])
    (tmp_path / "bad.txt").write_text("0\t0\tnan\t0\twall\n")
    (tmp_path / "bad.pt").write_bytes(inputs.torch_bytes(inputs.weights_blob())[:500])
    write_plan(generate(0, 5), tmp_path / "p.json")
    shards = tmp_path / "shards"
    shards.mkdir()
    (shards / "manifest.json").write_text(json.dumps({**inputs.manifest_dict(), "counts": 3}))
    paper = BoxMapNet(**net_kwargs("paper"))
    torch.save({"format": "boxmap-weights", "version": 1, "net": net_kwargs("paper"), "gamma_px": 4.0,
                "state_dict": paper.state_dict()}, tmp_path / "paper.pt")
    return {"evil": malicious_weights(tmp_path / "evil.pt", tmp_path / "marker"), "shards": shards}


@pytest.mark.slow
def test_every_cli_exits_2_with_one_line_naming_the_file(tmp_path):
    files = bad_files(tmp_path)
    t = tmp_path
    smoke = ["boxmap.train", "experiment=smoke", "trainer.max_steps=1", "logger=none"]
    evaluate = ["boxmap.evaluate", "eval.n_plans=1", "eval.n_starts=1", "eval.strategies=[greedy]",
                f"out={t}/e"]
    cases = {
        "world render": (["boxmap.world", "render", f"{t}/bad.json", "--out", f"{t}/x.png"], f"{t}/bad.json"),
        "world convert": (["boxmap.world", "convert", f"{t}/bad.png", f"{t}/y.json"], f"{t}/bad.png"),
        "world generate": (["boxmap.world", "generate", "--out", f"{t}/no/such/dir/g.json"], "g.json"),
        "explore start": (["boxmap.explore", "--plan", f"{t}/p.json", "--strategy", "frontier", "--start",
                           "999,999", "--out", f"{t}/r"], f"{t}/p.json"),
        "explore weights": (["boxmap.explore", "--strategy", "greedy", "--weights", str(files["evil"]),
                             "--out", f"{t}/r"], str(files["evil"])),
        "predict info": (["boxmap.predict", "info", f"{t}/bad.pt"], f"{t}/bad.pt"),
        "predict export": (["boxmap.predict", "export", str(files["evil"]), "--out", f"{t}/w.pt"],
                           str(files["evil"])),
        "evaluate weights": ([*evaluate, f"eval.weights={files['evil']}"], str(files["evil"])),
        "evaluate key": ([*evaluate, "eval.n_plannns=2"], "n_plannns"),
        "train pretrained": ([*smoke, f"model.pretrained={files['evil']}"], str(files["evil"])),
        "train architecture": ([*smoke, f"model.pretrained={t}/paper.pt"], f"{t}/paper.pt"),
        "train resume": ([*smoke, f"ckpt_path={t}/bad.pt"], f"{t}/bad.pt"),
        "train value": ([*smoke, "loss=paper", "loss.wall_region=outside"], "wall_region"),
        "bench sim": (["boxmap.bench", "sim", "--plan", f"{t}/bad.txt"], f"{t}/bad.txt"),
        "data stats": (["data_pipeline.stats", str(files["shards"])], str(files["shards"])),
        "data build": (["data_pipeline.build", "--split", "val", "--plans", "1", "--out", f"{t}/p.json"],
                       f"{t}/p.json"),
    }
    env = {k: v for k, v in os.environ.items() if k != UNSAFE_ENV} | {"BOXMAP_RUNS": str(t / "runs")}
    results = run_all(cases, tmp_path, env)
    for name, (rc, err) in results.items():
        lines = err.strip().splitlines()
        assert rc == 2 and len(lines) == 1, f"{name}: exit {rc}, stderr:\n{err[-3000:]}"
        assert cases[name][1] in lines[0] and lines[0].startswith("error: "), f"{name}: {lines[0]}"
    arch = results["train architecture"][1]
    assert "tensor" in arch and "expected shape" in arch
    assert not (tmp_path / "marker").exists()


@pytest.mark.slow
def test_the_issue_commands_exit_as_written(tmp_path):
    """The commands of issue 14, exactly: a truncated JSON, an out-of-map start, a misspelled key."""
    (tmp_path / "bad.json").write_text('{"verts": [[0,0],[1')
    write_plan(generate(0, 5), tmp_path / "p.json")
    cases = {
        "render": (["boxmap.world", "render", f"{tmp_path}/bad.json", "--out", f"{tmp_path}/x.png"],
                   "bad.json"),
        "start": (["boxmap.explore", "--plan", f"{tmp_path}/p.json", "--strategy", "frontier", "--seed", "0",
                   "--start", "999,999", "--out", f"{tmp_path}/r"], "p.json"),
        "train": (["boxmap.train", "experiment=smoke", "traner.max_steps=2"], "traner"),
    }
    results = run_all(cases, tmp_path, os.environ | {"BOXMAP_RUNS": str(tmp_path / "runs")})
    for name, (rc, err) in results.items():
        assert rc == 2 and len(err.strip().splitlines()) == 1 and cases[name][1] in err, (name, rc, err)
