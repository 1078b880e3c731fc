"""Reading a Lightning checkpoint before ``trainer.fit(ckpt_path=...)`` resumes from it: loaded weights-only
(:func:`~boxmap.model.safe_load.torch_load`), its structure and its tensors' shapes checked against the
module about to be trained, each problem a :class:`~boxmap.errors.BoxMapError` naming the file."""

from __future__ import annotations

from pathlib import Path

import torch

from boxmap.errors import BoxMapError
from boxmap.model.safe_load import torch_load
from boxmap.model.weights import state_mismatch


def checkpoint_of(path: str | Path) -> dict:
    """The checkpoint dict of ``path`` (weights-only load), with an integer ``global_step`` and a
    ``state_dict`` of tensors."""
    blob = torch_load(path)
    if not isinstance(blob, dict) or not isinstance(blob.get("state_dict"), dict):
        raise BoxMapError(f"{path}: not a Lightning checkpoint (no state_dict)")
    step = blob.get("global_step", 0)
    if isinstance(step, bool) or not isinstance(step, int) or step < 0:
        raise BoxMapError(f"{path}: not a Lightning checkpoint (global_step {step!r:.40})")
    if not all(isinstance(v, torch.Tensor) for v in blob["state_dict"].values()):
        raise BoxMapError(f"{path}: its state_dict holds something other than tensors")
    return blob


def check_fits(path: str | Path, blob: dict, module: torch.nn.Module) -> None:
    """A :class:`BoxMapError` naming the first tensor of the checkpoint that does not fit ``module`` (a
    checkpoint of another architecture: ``model=paper`` resumed as ``model=small``)."""
    problem = state_mismatch(module.state_dict(), blob["state_dict"])
    if problem:
        raise BoxMapError(f"{path}: checkpoint does not fit the configured model ({problem})")
