"""A debug record of the training stream: which samples every training step saw, on every rank.

:class:`SampleLog` gathers the batch's ``sample_id`` rows (``(epoch, plan index, start index, sample index)``,
:mod:`boxmap.data.stream`) over the DDP ranks with Lightning's ``all_gather`` and appends one JSON line per
step on global rank 0, flushed at once (a killed run keeps every line of the steps it finished)::

    {"step": 12, "ids": [[[e, k, s, i], ...]]}      # ids[rank][sample]

Off unless ``path`` is set: ``callbacks.sample_log.path=/tmp/ids.jsonl``. :func:`effective_steps` reads a
record back: the last line of every step, as a resumed run repeats the steps after its checkpoint.
"""

from __future__ import annotations

import json
from pathlib import Path

import lightning.pytorch as pl


class SampleLog(pl.Callback):
    def __init__(self, path: str | None = None):
        self.path = Path(path) if path else None

    def on_train_batch_end(self, trainer, pl_module, outputs, batch, batch_idx) -> None:
        if self.path is None or "sample_id" not in batch:
            return
        ids = pl_module.all_gather(batch["sample_id"])
        if trainer.world_size == 1:
            ids = ids.unsqueeze(0)
        if trainer.is_global_zero:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            with open(self.path, "a") as f:
                f.write(json.dumps({"step": int(trainer.global_step), "ids": ids.tolist()}) + "\n")
                f.flush()


def effective_steps(path: str | Path) -> dict[int, list]:
    """``{step: ids[rank][sample]}``, the last record of each step (a torn last line is left out)."""
    steps: dict[int, list] = {}
    for line in Path(path).read_text().splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        steps[int(rec["step"])] = rec["ids"]
    return steps
