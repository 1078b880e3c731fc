"""Model benchmark: parameters, CPU inference latency (batch 1, one thread), training-step time."""

from __future__ import annotations

import statistics
import time

import hydra
import torch

from boxmap.configs import compose
from boxmap.model.boxmap import count_parameters
from boxmap.model.weights import frozen_trace
from boxmap.objectives.losses import BoxMapCriterion


def net_and_criterion(name: str) -> tuple[torch.nn.Module, BoxMapCriterion]:
    """The net of ``conf/model/<name>.yaml`` and the training criterion of the default ``loss`` config
    (matched), without the logging-only terms. ``name`` may carry overrides after commas, e.g.
    ``small,model.net.door_map=false`` (a variant timed beside its config)."""
    model, *extra = name.split(",")
    cfg = compose("config", overrides=[f"model={model}", *extra])
    return hydra.utils.instantiate(cfg.model.net), hydra.utils.instantiate(cfg.loss, log_all=False)


def _synthetic_batch(batch: int, size: int = 128, seed: int = 0):
    """Random inputs and plausible targets (two boxes and a door per sample) for timing only."""
    g = torch.Generator().manual_seed(seed)
    x = torch.randint(-1, 2, (batch, 2, size, size), generator=g).float()
    tsdf = torch.rand(batch, size, size, generator=g) * 2 - 1
    targets = [
        {
            "room_boxes": torch.tensor([[0.1, 0.1, 0.5, 0.6], [0.52, 0.1, 0.9, 0.6]]),
            "room_ids": torch.tensor([0, 1]),
            "door_boxes": torch.tensor([[0.48, 0.3, 0.54, 0.36]]),
            "door_rooms": torch.tensor([[0, 1]]),
            "tsdf": tsdf[b],
            "input": x[b],
        }
        for b in range(batch)
    ]
    return x, targets


def _median_ms(f, x, repeats: int) -> float:
    """Median ms of ``f(x)`` without gradients, after 3 warm-up calls."""
    with torch.inference_mode():
        for _ in range(3):
            f(x)
        times = []
        for _ in range(repeats):
            t = time.perf_counter()
            f(x)
            times.append(time.perf_counter() - t)
    return 1000 * statistics.median(times)


PRECISIONS = ("32-true", "bf16-mixed")


def _train_step_s(net, crit, batch: int, precision: str, repeats: int) -> float:
    """Median seconds of one AdamW training step (forward, matched loss, backward, update) at
    ``precision``: ``32-true``, or ``bf16-mixed`` (CPU autocast to bfloat16, as Lightning's)."""
    net.train()
    opt = torch.optim.AdamW(net.parameters(), lr=1e-4)
    xb, tb = _synthetic_batch(batch)
    times = []
    for k in range(repeats + 1):
        t = time.perf_counter()
        with torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16-mixed"):
            loss = crit(net(xb), tb)["loss/total"]
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()
        if k:  # the first step warms up
            times.append(time.perf_counter() - t)
    return statistics.median(times)


def bench_model(
    names=("small", "paper"), train_batch: int = 32, repeats: int = 20, train_repeats: int = 5,
    precisions=PRECISIONS,
) -> dict:

    out: dict = {}
    threads0 = torch.get_num_threads()
    for name in names:
        net, crit = net_and_criterion(name)
        res = {"parameters": count_parameters(net)}
        # inference: batch 1, one thread
        torch.set_num_threads(1)
        net.eval()
        x1, _ = _synthetic_batch(1)
        res["latency_ms_b1_1thread"] = _median_ms(net, x1, repeats)
        res["latency_ms_b1_1thread_traced"] = _median_ms(frozen_trace(net, x1), x1, repeats)  # as loaded
        res["traced_over_eager"] = res["latency_ms_b1_1thread_traced"] / res["latency_ms_b1_1thread"]
        # training step: batch train_batch, two threads, matched loss, each precision
        torch.set_num_threads(2)
        for precision in precisions:
            res[f"train_step_s_b{train_batch}_2threads_{precision}"] = _train_step_s(
                net, crit, train_batch, precision, train_repeats)
        if set(PRECISIONS) <= set(precisions):
            res["bf16_over_fp32"] = (res[f"train_step_s_b{train_batch}_2threads_bf16-mixed"]
                                     / res[f"train_step_s_b{train_batch}_2threads_32-true"])
        out[name] = res
    torch.set_num_threads(threads0)
    return {"models": out, "torch": torch.__version__}
