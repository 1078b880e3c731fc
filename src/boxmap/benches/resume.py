"""Kill / resume check: a tiny smoke training stopped K times at random steps ends as the uninterrupted run.

``python -m boxmap.bench resume --steps 300 --kills 5`` trains the same tiny ``experiment=smoke`` run twice
in subprocesses of ``python -m boxmap.train``, both recording every step's sample ids
(:mod:`boxmap.training.sample_log`): once without a stop, once stopped by a signal (SIGKILL by default)
whenever its record reaches one of ``kills`` random steps and resumed each time with ``ckpt_path=last``.
Reported: the exit codes, the step each launch resumed from, whether the resumed run's record (the last
line of every step: a resumed run repeats the steps after its checkpoint) equals the uninterrupted one
step by step, and how many samples it saw twice or missed.
"""

from __future__ import annotations

import re
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from boxmap.training.sample_log import effective_steps

TINY = [
    "experiment=smoke", "logger=none", "trainer.limit_val_batches=0", "callbacks.exploration_eval=null",
    "callbacks.progress_bar=null", "data.batch_size=2", "model.net.backbone_channels=[8,8,16,16]",
    "model.net.d_model=32", "model.net.nhead=4", "model.net.num_encoder_layers=1",
    "model.net.num_decoder_layers=1", "model.net.dim_feedforward=32",
]
"""Overrides of the runs: a 34 k-parameter net, batches of 2, no validation, no logger."""


def train_command(run_dir: Path, steps: int, every: int, workers: int, extra=()) -> list[str]:
    return [sys.executable, "-m", "boxmap.train", *TINY, f"paths.output_dir={run_dir}", "run_name=run",
            f"trainer.max_steps={steps}", f"callbacks.model_checkpoint.every_n_train_steps={every}",
            f"data.num_workers={workers}", f"callbacks.sample_log.path={run_dir / 'ids.jsonl'}", *extra]


def _last_step(log: Path) -> int:
    steps = effective_steps(log) if log.is_file() else {}
    return max(steps, default=0)


def _lines(log: Path) -> int:
    return len(log.read_text().splitlines()) if log.is_file() else 0


def launch(cmd: list[str], log: Path, stop_at: int | None = None, sig: str = "SIGKILL",
           timeout: float = 3600) -> dict:
    """Run ``cmd``; with ``stop_at``, send ``sig`` once this launch has recorded a step in ``log`` and the
    record reaches ``stop_at``. Returns its exit code,
    the step it resumed from (None: a fresh start), the step reached, its stderr tail and wall time."""
    t0, lines = time.time(), _lines(log)
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    if stop_at is not None:
        while p.poll() is None and time.time() - t0 < timeout and (
                _lines(log) <= lines or _last_step(log) < stop_at):
            time.sleep(0.1)
        if p.poll() is None:
            p.send_signal(getattr(signal, sig))
    try:
        out, err = p.communicate(timeout=max(timeout - (time.time() - t0), 1))
    except subprocess.TimeoutExpired:
        p.kill()
        p.communicate()
        raise
    m = re.search(r"resuming \S+ at step (\d+)", out + err)
    return {"rc": p.returncode, "signal": sig if stop_at is not None else None, "stop_at": stop_at,
            "resumed_from": int(m.group(1)) if m else None, "reached": _last_step(log),
            "last_line": (err.strip().splitlines() or [""])[-1], "wall_s": round(time.time() - t0, 1)}


def kill_resume(out: Path, steps: int = 300, kills: int = 5, every: int = 10, workers: int = 0,
                signals=("SIGKILL",), seed: int = 0, timeout: float = 3600) -> dict:
    """The check of the module docstring in ``out`` (``ref/`` and ``killed/``); ``signals`` cycle over the
    stops. Kill steps are drawn after the first checkpoint (``every``). A reference already in ``out/ref``
    that recorded every step is reused (``reference_rc`` None)."""
    out = Path(out)
    ref, killed = out / "ref", out / "killed"
    t0 = time.time()
    base = {"rc": None}
    if _last_step(ref / "ids.jsonl") != steps:
        base = launch(train_command(ref, steps, every, workers), ref / "ids.jsonl", timeout=timeout)
    ref_s = time.time() - t0
    rng = np.random.default_rng(seed)
    at = sorted(rng.choice(np.arange(every + 1, steps), size=kills, replace=False).tolist())
    launches = []
    t1 = time.time()
    for i, stop in enumerate([*at, None]):
        extra = ["ckpt_path=last"] if i else []
        launches.append(launch(train_command(killed, steps, every, workers, extra), killed / "ids.jsonl",
                               stop, signals[i % len(signals)] if stop is not None else "SIGKILL", timeout))
    a, b = effective_steps(ref / "ids.jsonl"), effective_steps(killed / "ids.jsonl")
    seen = [tuple(x) for s in sorted(b) for rank in b[s] for x in rank]
    ref_seen = {tuple(x) for s in a for rank in a[s] for x in rank}
    return {
        "steps": steps, "kills": kills, "every": every, "workers": workers,
        "reference_rc": base["rc"], "reference_steps": max(a, default=0),
        "final_rc": launches[-1]["rc"], "final_step": max(b, default=0),
        "identical_stream": a == b, "samples": len(seen), "seen_twice": len(seen) - len(set(seen)),
        "missed": len(ref_seen - set(seen)), "launches": launches,
        "wall_s": {"reference": round(ref_s, 1), "killed_and_resumed": round(time.time() - t1, 1)},
    }


def bench_resume(steps: int, kills: int, every: int, workers: int, signals, seed: int, out: str | None):
    """:func:`kill_resume` into ``out`` (a temporary folder when None)."""
    if out:
        return kill_resume(Path(out), steps, kills, every, workers, tuple(signals), seed)
    with tempfile.TemporaryDirectory() as d:
        return kill_resume(Path(d), steps, kills, every, workers, tuple(signals), seed)
