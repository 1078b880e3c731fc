"""The periodic checkpoints, and one at the last step of every fit.

Lightning 2.6's ``ModelCheckpoint`` with ``every_n_train_steps`` saves at train end only when it has saved
nothing before, so a run whose ``max_steps`` is not a multiple of the period ends with ``last.ckpt`` at the
last multiple: the main job's 400 steps at ``every_n_train_steps: 250`` left step 250 in ``last.ckpt``, and
``ckpt_path=last`` would have trained steps 251-400 again. :class:`StepCheckpoint` saves the last step too
(its step file and ``last.ckpt``), once, when the periodic saves did not fall on it.
"""

from __future__ import annotations

from lightning.pytorch.callbacks import ModelCheckpoint


class StepCheckpoint(ModelCheckpoint):
    """``ModelCheckpoint`` (every argument is Lightning's), and at the end of a fit the step it ended on."""

    def on_train_end(self, trainer, pl_module) -> None:
        if not self._should_skip_saving_checkpoint(trainer):  # skips a step already saved
            candidates = self._monitor_candidates(trainer)
            self._save_topk_checkpoint(trainer, candidates)
            self._save_last_checkpoint(trainer, candidates)
        super().on_train_end(trainer, pl_module)
