"""``python -m data_pipeline.build``: explore a split's plans and write the samples as compressed shards.

Example::

    python -m data_pipeline.build --split val --plans 4 --out /tmp/shards

Plan ``k`` is generated from seed ``SPLITS[split][0] + k`` with ``lo + seed % (hi - lo + 1)`` rooms
(``--rooms LO HI``), exactly as :class:`boxmap.data.stream.PlanSource` does, and explored by
:func:`boxmap.data.stream.episode_samples` with the draws ``ExplorationCrops(seed=--seed)`` makes in its
first epoch, so the shards hold, in order, what ``ExplorationCrops`` streams in one pass over those plans
without augmentation (the manifest's ``stream`` entry holds its arguments). The data module streams split
``s`` with seed ``data.seed + {train: 0, val: 1, test: 2}[s]``: pass that ``--seed`` to reproduce it.

Output: ``DIR/shard-NNNNN.npz`` (``--shard-size`` samples each; format in :mod:`boxmap.data.shards`) and,
last, ``DIR/manifest.json``. A DIR that already holds shards or a manifest is refused unless
``--overwrite``, which deletes the old ``manifest.json`` and ``shard-*.npz`` (and nothing else) first.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import shlex
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from datetime import UTC, datetime
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path

import numpy as np
from tqdm import tqdm

import boxmap
from boxmap import cli
from boxmap.data.shard_manifest import MANIFEST
from boxmap.data.shards import SHARD_GLOB, ShardWriter
from boxmap.data.stream import episode_samples
from boxmap.errors import BoxMapError
from boxmap.explore.episode import ExploreConfig
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.world.plans import SPLITS, PlanSource, split_start

_STATE: dict = {}


def _init(cfg: dict) -> None:
    """Per-process state of the plan workers: the configuration and the plan source."""
    _STATE["cfg"] = cfg
    _STATE["source"] = PlanSource(n_plans=cfg["plans"], seed_start=cfg["seed_start"], n_rooms=cfg["n_rooms"])


def _explore_plan(k: int) -> tuple[dict, list[dict]]:
    """All samples of plan ``k`` (every start), as ``ExplorationCrops`` draws them in epoch 0."""
    cfg, source = _STATE["cfg"], _STATE["source"]
    plan = source.get(k)
    samples: list[dict] = []
    for s in range(cfg["starts_per_plan"]):
        rng = np.random.default_rng([cfg["seed"], 0, k, s])  # ExplorationCrops: (seed, epoch, plan, start)
        samples.extend(episode_samples(plan, k, rng, cfg["gamma_px"], cfg["explore"], cfg["labels"]))
    info = {
        "plan_id": k, "seed": cfg["seed_start"] + k, "name": plan.name,
        "rooms": len(plan.rooms), "doors": len(plan.doors), "samples": len(samples),
    }
    return info, samples


def package_version() -> str:
    """The installed boxmap version (``boxmap.__version__`` when the package metadata is missing)."""
    try:
        return version("boxmap")
    except PackageNotFoundError:
        return str(getattr(boxmap, "__version__", "unknown"))


def prepare_out(out: Path, overwrite: bool) -> None:
    """Refuse a folder holding shards unless ``overwrite``; then delete only the old shards."""
    if out.exists() and not out.is_dir():
        raise BoxMapError(f"{out}: exists and is not a folder")
    old = sorted(out.glob(SHARD_GLOB)) if out.is_dir() else []
    manifest = out / MANIFEST
    if manifest.exists() or old:
        if not overwrite:
            raise BoxMapError(
                f"{out}: already holds shards ({MANIFEST} or {SHARD_GLOB}); pass --overwrite to replace them"
            )
        manifest.unlink(missing_ok=True)  # first: a half-replaced folder must not look finished
        for p in old:
            p.unlink()
    out.mkdir(parents=True, exist_ok=True)


def build(
    out: str | Path,
    split: str = "train",
    plans: int = 400,
    n_rooms: tuple[int, int] = (3, 6),
    starts_per_plan: int = 1,
    gamma_px: float = GAMMA_PX,
    max_updates: int = 30,
    min_observed: float = 0.05,
    min_observed_door: float = 0.25,
    shard_size: int = 256,
    seed: int = 0,
    workers: int = 1,
    overwrite: bool = False,
    progress: bool = True,
    command: str | None = None,
) -> dict:
    """Build a shard folder: check, explore the plans into shards, write the manifest; return the manifest."""
    first = split_start(split, "--split")
    lo, hi = (int(v) for v in n_rooms)
    _check(
        split, plans, lo, hi, starts_per_plan, gamma_px, max_updates, shard_size, workers, seed,
        min_observed, min_observed_door,
    )
    out = Path(out)
    prepare_out(out, overwrite)
    explore = {"max_updates": int(max_updates)}
    labels = {"min_observed": float(min_observed), "min_observed_door": float(min_observed_door)}
    cfg = {
        "plans": int(plans), "seed_start": first, "n_rooms": (lo, hi),
        "starts_per_plan": int(starts_per_plan), "gamma_px": float(gamma_px), "explore": explore,
        "seed": int(seed), "labels": labels,
    }
    t0 = time.perf_counter()
    writer = ShardWriter(out, shard_size=shard_size, gamma_px=gamma_px)
    infos = _explore_all(cfg, writer, workers, progress, f"build {split}")
    seconds = time.perf_counter() - t0
    return writer.close(
        split=split,
        counts={
            "plans": len(infos),
            "rooms": sum(i["rooms"] for i in infos),
            "doors": sum(i["doors"] for i in infos),
        },
        seeds={
            "plan_seeds": [first, first + plans - 1],  # inclusive: the generator seeds used
            "split_range": list(SPLITS[split]),
            "seed": int(seed),
        },
        generator={"n_rooms": [lo, hi], "gamma_px": float(gamma_px), "starts_per_plan": int(starts_per_plan),
                   "explore": asdict(ExploreConfig(**explore)), "labels": labels},
        gamma_px=float(gamma_px),
        stream=_stream_args(cfg),
        plans=infos,
        command=command,
        version=package_version(),
        created=datetime.now(UTC).isoformat(timespec="seconds"),
        build_seconds=round(seconds, 3),
        workers=int(workers),
    )


def _check(split, plans, lo, hi, starts_per_plan, gamma_px, max_updates, shard_size, workers, seed,
           min_observed, min_observed_door) -> None:
    """:class:`BoxMapError` naming the first bad argument (the split itself is known)."""
    checks = [
        (plans > 0, f"--plans must be positive, got {plans}"),
        (1 <= lo <= hi, f"--rooms needs 1 <= LO <= HI, got {lo} {hi}"),
        (starts_per_plan > 0, f"--starts-per-plan must be positive, got {starts_per_plan}"),
        (0 < gamma_px <= 64, f"--gamma-px must be in (0, 64], got {gamma_px}"),
        (max_updates > 0, f"--max-updates must be positive, got {max_updates}"),
        (shard_size > 0, f"--shard-size must be positive, got {shard_size}"),
        (workers > 0, f"--workers must be positive, got {workers}"),
        (seed >= 0, f"--seed must be >= 0, got {seed}"),
        (0 <= min_observed <= 1, f"--min-observed must be in [0, 1], got {min_observed}"),
        (0 <= min_observed_door <= 1, f"--min-observed-door must be in [0, 1], got {min_observed_door}"),
    ]
    for ok, msg in checks:
        if not ok:
            raise BoxMapError(msg)
    first, end = SPLITS[split]
    if plans > end - first:
        raise BoxMapError(f"--plans {plans}: split {split} has only {end - first} plan seeds")


def _explore_all(cfg: dict, writer: ShardWriter, workers: int, progress: bool, desc: str) -> list[dict]:
    """Explore plans ``0..cfg["plans"]-1`` in plan order (in ``workers`` processes), their samples into
    ``writer``; returns the plans' infos."""
    plans = cfg["plans"]
    infos: list[dict] = []
    bar = tqdm(total=plans, unit="plan", desc=desc, disable=not progress, file=sys.stderr)
    pool = None
    try:
        if workers == 1:
            _init(cfg)
            results = map(_explore_plan, range(plans))
        else:
            pool = mp.get_context("fork").Pool(min(workers, plans), initializer=_init, initargs=(cfg,))
            results = pool.imap(_explore_plan, range(plans), chunksize=1)  # in plan order
        for info, samples in results:
            writer.extend(samples)
            infos.append(info)
            bar.update(1)
            bar.set_postfix(samples=writer.samples, shards=len(writer.shards) + bool(writer.pending))
    finally:
        bar.close()
        if pool is not None:
            pool.terminate()
            pool.join()
    return infos


def _stream_args(cfg: dict) -> dict:
    """``ExplorationCrops(PlanSource(**source), ..., epochs=1)`` yields the shards' samples in this order."""
    lo, hi = cfg["n_rooms"]
    return {
        "source": {"n_plans": cfg["plans"], "seed_start": cfg["seed_start"], "n_rooms": [lo, hi]},
        "starts_per_plan": cfg["starts_per_plan"], "gamma_px": cfg["gamma_px"], "seed": cfg["seed"],
        "explore": cfg["explore"], "labels": cfg["labels"], "augment": False, "epochs": 1,
    }


def parser():
    p = cli.parser("python -m data_pipeline.build", __doc__.split("\n", 1)[0].split(": ", 1)[1])
    p.add_argument("--split", choices=["train", "val", "test"], default="train",
                   help="plan seed range (boxmap.data.stream.SPLITS)")
    p.add_argument("--plans", type=int, default=400, help="number of plans (seeds from the split's start)")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--rooms", type=int, nargs=2, default=[3, 6], metavar=("LO", "HI"),
                   help="rooms per plan, inclusive range (conf/data/stream.yaml n_rooms)")
    p.add_argument("--starts-per-plan", type=int, default=1, help="episodes per plan, each from a new start")
    p.add_argument("--gamma-px", type=float, default=GAMMA_PX,
                   help="TSDF truncation recorded for the targets")
    p.add_argument("--max-updates", type=int, default=30, help="map updates per episode (ExploreConfig)")
    p.add_argument("--min-observed", type=float, default=0.05,
                   help="room boxes are labels when this share of their pixels is measured (data.labels)")
    p.add_argument("--min-observed-door", type=float, default=0.25, help="the same for door boxes")
    p.add_argument("--shard-size", type=int, default=256, help="samples per shard file")
    p.add_argument("--seed", type=int, default=0, help="ExplorationCrops seed of the start draws")
    p.add_argument("--workers", type=int, default=1, help="processes exploring plans in parallel")
    p.add_argument("--overwrite", action="store_true", help="replace the shards already in --out")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    args = parser().parse_args(argv)
    os.environ.setdefault("NUMBA_NUM_THREADS", "1")
    command = "python -m data_pipeline.build " + shlex.join(sys.argv[1:] if argv is None else list(argv))
    m = build(
        args.out, split=args.split, plans=args.plans, n_rooms=tuple(args.rooms),
        starts_per_plan=args.starts_per_plan, gamma_px=args.gamma_px, max_updates=args.max_updates,
        min_observed=args.min_observed, min_observed_door=args.min_observed_door,
        shard_size=args.shard_size, seed=args.seed, workers=args.workers, overwrite=args.overwrite,
        progress=not args.no_progress, command=command,
    )
    c = m["counts"]
    print(
        f"wrote {c['samples']} samples of {c['plans']} {m['split']} plans in {c['shards']} "
        f"shard{'s' * (c['shards'] != 1)} to {args.out} ({m['build_seconds']:.1f} s)"
    )
    return 0


if __name__ == "__main__":
    sys.exit(cli.run(main))
