"""Data benchmark: does one streaming worker out-produce training? (``python -m boxmap.bench data``)

Three rates, measured side by side in one process (these machines are shared; compare ratios):

* ``stream_samples_per_s_per_worker``: :class:`~boxmap.data.stream.ExplorationCrops` in one process on
  generated train-split plans (plan generation, rasterising, distance field and the frontier episode
  included), timed from the end of a warm-up plan to the end of the last whole plan after ``seconds``.
* ``shard_samples_per_s``: :class:`~boxmap.data.shards.ShardDataset` reading (decompressing, decoding)
  shards of those samples written into a temporary folder, whole passes for about ``seconds / 2``.
* ``train_samples_per_s_small``: samples per second that ``model=small`` consumes in training: optimizer
  steps (forward, matched criterion, backward, AdamW) at batch ``batch`` on ``threads`` torch threads,
  on real streamed samples; median of ``train_steps`` steps after one warm-up step.

``stream_over_train`` > 1 means one data worker keeps up with training.
"""

from __future__ import annotations

import statistics
import tempfile
import time

import torch

from boxmap.benches.model import net_and_criterion
from boxmap.data.shards import ShardDataset, ShardWriter
from boxmap.data.stream import ExplorationCrops, collate
from boxmap.geometry.conventions import GAMMA_PX
from boxmap.training.module import BoxMapLitModule
from boxmap.world.plans import SPLITS, PlanSource


def _stream_rate(seconds: float, n_rooms, max_updates: int, keep: int, seed: int) -> tuple[dict, list[dict]]:

    ds = ExplorationCrops(
        PlanSource(n_plans=100_000, seed_start=SPLITS["train"][0], n_rooms=tuple(n_rooms)),
        explore={"max_updates": int(max_updates)}, seed=seed, epochs=1,
    )
    kept: list[dict] = []
    t0 = t_end = last_t = current = None
    counted = plans = in_plan = 0
    for sample in ds:
        now = time.perf_counter()
        if sample["plan_id"] != current:  # plan `current` is complete: its last sample came at last_t
            if current is not None:
                if t0 is None:
                    t0 = last_t  # the warm-up plan (numba compilation, first imports) is not timed
                else:
                    counted, plans, t_end = counted + in_plan, plans + 1, last_t
                    if t_end - t0 >= seconds:
                        break
            current, in_plan = sample["plan_id"], 0
        in_plan += 1
        last_t = now
        if len(kept) < keep:
            kept.append(sample)
    elapsed = (t_end - t0) if t_end is not None else float("nan")
    return {
        "stream_samples_per_s_per_worker": counted / elapsed if counted else 0.0,
        "stream_samples": counted, "stream_plans": plans, "stream_seconds": elapsed,
        "samples_per_plan": counted / plans if plans else 0.0,
    }, kept


def _shard_rate(samples: list[dict], seconds: float, shard_size: int, gamma_px: float) -> dict:

    with tempfile.TemporaryDirectory(prefix="boxmap-bench-shards-") as tmp:
        w = ShardWriter(tmp, shard_size=shard_size, gamma_px=gamma_px)
        w.extend(samples)
        m = w.close(split="train")
        ds = ShardDataset(tmp)
        n, t = 0, time.perf_counter()
        while True:
            for _ in ds:
                n += 1
            el = time.perf_counter() - t
            if el >= seconds:
                break
        nbytes = sum(s["bytes"] for s in m["shards"])
    return {"shard_samples_per_s": n / el, "shard_bytes_per_sample": nbytes / len(samples),
            "shard_samples": len(samples), "shard_files": len(m["shards"])}


def _train_rate(samples: list[dict], batch: int, threads: int, steps: int, model: str) -> dict:

    while len(samples) < batch:  # too few streamed: reuse them
        samples = samples + samples
    threads0 = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        net, crit = net_and_criterion(model)
        net.train()
        opt = torch.optim.AdamW(net.parameters(), lr=1e-4)
        b = collate(samples[:batch])
        targets = BoxMapLitModule.targets_of(b)
        times = []
        for k in range(steps + 1):
            t = time.perf_counter()
            loss = crit(net(b["input"]), targets)["loss/total"]
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            if k:  # the first step warms up
                times.append(time.perf_counter() - t)
    finally:
        torch.set_num_threads(threads0)
    step = statistics.median(times)
    return {f"train_samples_per_s_{model}": batch / step, "train_step_s": step, "train_batch": batch,
            "train_threads": threads}


def bench_data(
    seconds: float = 3.0,
    batch: int = 16,
    threads: int = 2,
    train_steps: int = 3,
    n_rooms=(3, 6),
    max_updates: int = 30,
    shard_size: int = 64,
    keep: int = 256,
    seed: int = 0,
    model: str = "small",
) -> dict:
    """The three rates and ``stream_over_train`` (see the module docstring)."""
    stream, kept = _stream_rate(seconds, n_rooms, max_updates, max(keep, batch), seed)
    shards = _shard_rate(kept, seconds / 2, shard_size, GAMMA_PX)
    train = _train_rate(kept, batch, threads, train_steps, model)
    tr = train[f"train_samples_per_s_{model}"]
    headline = ("stream_samples_per_s_per_worker", "shard_samples_per_s", f"train_samples_per_s_{model}")
    return {
        "stream_samples_per_s_per_worker": stream["stream_samples_per_s_per_worker"],
        "shard_samples_per_s": shards["shard_samples_per_s"],
        f"train_samples_per_s_{model}": tr,
        "stream_over_train": stream["stream_samples_per_s_per_worker"] / tr,
        "shard_over_train": shards["shard_samples_per_s"] / tr,
        "n_rooms": list(n_rooms), "max_updates": int(max_updates),
        **{k: v for k, v in {**stream, **shards, **train}.items() if k not in headline},
        "torch": torch.__version__,
    }
