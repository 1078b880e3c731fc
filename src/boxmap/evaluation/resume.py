"""An evaluation folder remembers what its episodes were run with, so a rerun into it can reuse them.

``python -m boxmap.evaluate ... out=DIR`` writes every finished episode to ``DIR/episodes/`` as it ends
(:mod:`boxmap.explore.batch`); run again into the same ``DIR`` it runs only the missing ones and writes the
same ``summary.json`` as an uninterrupted run. ``DIR/run_config.json`` holds the configuration the
episodes depend on: ``eval`` without the keys that only choose which episodes run or how
(:data:`SCOPE_KEYS`), and the sha256 of the weights file. A rerun whose configuration differs is refused
(:class:`~boxmap.errors.BoxMapError`, exit 2) naming the first differing key: its episodes would be mixed
with the old ones. (A folder of episodes written before this file existed is reused, with a
warning.)
"""

from __future__ import annotations

import hashlib
import json
import os
import warnings
from pathlib import Path

from omegaconf import OmegaConf

from boxmap.errors import BoxMapError
from boxmap.model.weights import weights_path_of

RUN_CONFIG = "run_config.json"
SCOPE_KEYS = ("n_plans", "n_starts", "strategies", "workers", "torch_threads", "progress", "figures",
              "pareto", "pareto_thresholds")
"""``eval`` keys that choose which episodes run and how fast, not what an episode does."""


def _sha256(path: Path) -> str | None:
    if not path.is_file():
        return None
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def episode_config(cfg) -> dict:
    """What the episodes of ``cfg`` depend on (JSON-ready)."""
    e = OmegaConf.to_container(cfg.eval, resolve=True)
    conf = {k: v for k, v in e.items() if k not in SCOPE_KEYS}
    needs_weights = e.get("predictor", "model") == "model"
    conf["weights_sha256"] = _sha256(weights_path_of(e.get("weights"))) if needs_weights else None
    return json.loads(json.dumps(conf))


def _first_difference(old, new, key: str = "eval") -> str | None:
    if isinstance(old, dict) and isinstance(new, dict):
        for k in sorted(set(old) | set(new), key=str):
            d = _first_difference(old.get(k), new.get(k), f"{key}.{k}")
            if d:
                return d
        return None
    return None if old == new else f"{key}: {json.dumps(old)} before, {json.dumps(new)} now"


def check_run_config(out: Path, cfg) -> None:
    """Write ``out/run_config.json``, or check the one there against ``cfg``; a difference ->
    :class:`BoxMapError` naming the file and the first differing key."""
    out = Path(out)
    path = out / RUN_CONFIG
    new = episode_config(cfg)
    if path.is_file():
        try:
            old = json.loads(path.read_text())
        except ValueError as e:
            raise BoxMapError(f"{path}: not valid JSON ({e}); delete it or use another out=") from None
        diff = _first_difference(old, new)
        if diff:
            raise BoxMapError(f"{path}: out= holds episodes of another configuration ({diff}); "
                              "use another out= or delete that folder")
        return
    if (out / "episodes").is_dir() and any((out / "episodes").iterdir()):
        warnings.warn(f"{out}/episodes: episodes of a run without {RUN_CONFIG}, reused as if of this "
                      "configuration", UserWarning, stacklevel=2)
    out.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".tmp")
    tmp.write_text(json.dumps(new, indent=1, sort_keys=True) + "\n")
    os.replace(tmp, path)
