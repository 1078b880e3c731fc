"""SIGTERM and SIGINT during a fit: last.ckpt at the step it stopped (with the stream's position), then
:class:`TrainingInterrupted` carrying exit code 143 / 130; a run resumed from it goes on at that step."""

import os
import signal
import threading
import time

import pytest
import torch

from boxmap.benches.resume import TINY
from boxmap.training.interrupts import TrainingInterrupted
from boxmap.training.run import train
from boxmap.training.sample_log import effective_steps


def signal_at_step(log, step: int, signum) -> threading.Thread:
    """Send ``signum`` to this process once ``log`` records ``step``."""
    def watch():
        t0 = time.time()
        while time.time() - t0 < 120:
            if log.is_file() and max(effective_steps(log), default=0) >= step:
                os.kill(os.getpid(), signum)
                return
            time.sleep(0.02)
    t = threading.Thread(target=watch, daemon=True)
    t.start()
    return t


@pytest.mark.parametrize(("signum", "code"), [
    pytest.param(signal.SIGTERM, 143, marks=pytest.mark.slow), (signal.SIGINT, 130)])
def test_a_signal_saves_last_ckpt_and_exits_with_its_code(tmp_path, train_cfg, signum, code):
    log = tmp_path / "ids.jsonl"
    over = [*TINY, "callbacks.model_checkpoint.every_n_train_steps=100", f"callbacks.sample_log.path={log}"]
    watcher = signal_at_step(log, 2, signum)
    with pytest.raises(TrainingInterrupted) as info:
        train(train_cfg(*over, "trainer.max_steps=50"))
    watcher.join()
    e = info.value
    assert e.exit_code == code and e.signal_name == signal.Signals(signum).name
    assert e.checkpoint == (tmp_path / "train" / "smoke" / "checkpoints" / "last.ckpt").resolve()
    ck = torch.load(e.checkpoint, map_location="cpu", weights_only=True)
    assert ck["global_step"] == e.step == max(effective_steps(log)) >= 2
    stream = ck["BoxMapDataModule"]["stream"]
    assert stream["batches"] == e.step and list(stream["positions"]) == [0]
    assert stream["positions"][0] == effective_steps(log)[e.step][0][-1]  # the last sample trained on
    # resumed: the global step goes on from there, and so does the stream
    m = train(train_cfg(*over, f"trainer.max_steps={e.step + 2}", "ckpt_path=last"))
    assert m["global_step"] == e.step + 2
    # the periodic checkpoints' last.ckpt replaces the interrupt's, never a last-v1.ckpt beside it
    # (which a later ckpt_path=last would miss)
    assert sorted(p.name for p in e.checkpoint.parent.glob("last*.ckpt")) == ["last.ckpt"]
    last = torch.load(e.checkpoint, map_location="cpu", weights_only=True)
    assert last["global_step"] == e.step + 2
    steps = effective_steps(log)
    ids = [tuple(x) for s in sorted(steps) for x in steps[s][0]]
    assert ids == sorted(set(ids))
