"""Stopping a training run by signal: a checkpoint, then a non-zero exit that says how to resume.

SIGTERM (a cluster scheduler's stop): Lightning's own handler (its signal connector) lets the current batch
finish and raises ``SIGTERMException``. SIGINT (Ctrl+C): :class:`InterruptCheckpoint` installs a handler
that does the same, at the end of the current training batch (a second Ctrl+C stops at once, without a new
checkpoint). Either way the callback saves ``<dirpath>/last.ckpt`` from ``on_exception`` (the model,
optimiser, loops and the data stream's position: :mod:`boxmap.data.datamodule`), and
:func:`boxmap.training.run.train` raises :class:`TrainingInterrupted`, which ``python -m boxmap.train``
turns into one line naming the checkpoint and the command that resumes it, and exit code 143 (SIGTERM) or
130 (SIGINT), the shell's 128 + signal number.
"""

from __future__ import annotations

import signal
import threading
from pathlib import Path

import lightning.pytorch as pl
from lightning.pytorch.utilities.exceptions import SIGTERMException

EXIT_CODES = {"SIGTERM": 128 + int(signal.SIGTERM), "SIGINT": 128 + int(signal.SIGINT)}


class StopOnSignal(BaseException):
    """Raised by :class:`InterruptCheckpoint` at the end of the batch during which SIGINT came."""


class TrainingInterrupted(Exception):
    """A run stopped by ``signal_name``; ``checkpoint``: where it can resume (None: nothing saved)."""

    def __init__(self, signal_name: str, checkpoint: Path | None, step: int, rank: int = 0):
        self.signal_name = signal_name
        self.checkpoint = checkpoint
        self.step = int(step)
        self.rank = int(rank)
        self.exit_code = EXIT_CODES[signal_name]
        super().__init__(f"{signal_name} at step {step}")


class InterruptCheckpoint(pl.Callback):
    """Save ``dirpath/last.ckpt`` when SIGTERM or SIGINT stops the fit (see the module docstring).

    After the fit, :attr:`stopped` is ``None`` or ``(signal name, checkpoint path or None)``.
    """

    def __init__(self, dirpath: str):
        self.dirpath = Path(dirpath)
        self.stopped: tuple[str, Path | None] | None = None
        self._sigint = False
        self._previous = None

    def on_train_start(self, trainer, pl_module) -> None:
        self.stopped, self._sigint = None, False
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGINT, self._on_sigint)

    def _on_sigint(self, signum, frame) -> None:
        if self._sigint:  # the second Ctrl+C: stop now
            raise KeyboardInterrupt
        self._sigint = True
        print("\nSIGINT: stopping after this batch (Ctrl+C again to stop at once)", flush=True)

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if self._sigint:
            raise StopOnSignal("SIGINT")

    def _restore_handler(self) -> None:
        if self._previous is not None and threading.current_thread() is threading.main_thread():
            signal.signal(signal.SIGINT, self._previous)
        self._previous = None

    def on_train_end(self, trainer, pl_module) -> None:
        self._restore_handler()

    def on_exception(self, trainer, pl_module, exception: BaseException) -> None:
        self._restore_handler()
        if isinstance(exception, SIGTERMException):
            name, at_batch_end = "SIGTERM", True
        elif isinstance(exception, StopOnSignal):
            name, at_batch_end = "SIGINT", True
        elif isinstance(exception, KeyboardInterrupt):  # mid-step: keep the last periodic checkpoint
            name, at_batch_end = "SIGINT", False
        else:
            return
        path = (self.dirpath / "last.ckpt").resolve()
        if at_batch_end:
            trainer.save_checkpoint(path)
        self.stopped = (name, path if path.is_file() else None)
