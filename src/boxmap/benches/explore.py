"""Exploration cost against world size: milliseconds per update and per step of whole episodes.

Each world is explored at least ``repeats`` times per strategy, and again until the runs add up to
``min_seconds`` (a short episode is timed many times), the median run reported (after a short warm-up
episode on it: numba compiles, torch allocates), with the settings of ``conf/``
(:func:`boxmap.explore.settings.conf_settings`), the evaluation's caps (scaled with the world's size,
:meth:`~boxmap.explore.episode.ExploreConfig.for_world`) and one torch
thread. Per episode: ``ms_per_update`` (the episode's wall time over its measurement updates: laser, graph
update, decision and path), ``ms_per_step`` (over its steps), ``decide_ms_per_update`` (the strategy's
decision alone), and for the graph strategies the decision's parts (:data:`boxmap.benches.decide.PARTS`).
Worlds are described by their size: grid cells, free area in m², ground-truth rooms.
"""

from __future__ import annotations

import time

import numpy as np
import torch
from omegaconf import OmegaConf

from boxmap.benches.decide import PARTS, _Clock, _TimedPredictor, _wrapped, summarize_ms
from boxmap.configs import compose, eval_views
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.settings import conf_settings
from boxmap.explore.strategies import CLASSES, NEEDS_MODEL, TopoStrategy, make_strategy
from boxmap.mapping.predictors import ModelPredictor, load_predictor
from boxmap.world.grid import FREE

FIELDS = ("ms_per_update", "ms_per_step", "decide_ms_per_update", "updates", "steps", "stop_reason",
          "free_coverage", "wall_s")
"""What each episode reports (with ``parts`` for the graph strategies)."""


def world_size(world) -> dict:
    """Grid shape, free area (m²) and ground-truth rooms of a world."""
    rid = np.asarray(world.room_id)
    return {"grid": list(world.occupancy.shape),
            "free_area_m2": float(np.count_nonzero(world.occupancy == FREE) * world.spec.resolution ** 2),
            "rooms": int(len(np.unique(rid[rid >= 0])))}


def _episode(world, name: str, predictor, mode: str | None, seed: int, explore: dict) -> dict:
    """One timed episode of strategy ``name``: :data:`FIELDS` (and ``parts``)."""
    clock = _Clock()
    graph = issubclass(CLASSES[name], TopoStrategy)
    kw = conf_settings(name, None, mode if graph else None)
    pred = _TimedPredictor(clock, predictor) if predictor is not None else None
    strat = make_strategy(name, predictor=pred, **kw)
    strat.decide = clock.decide(strat.decide)
    if graph:
        strat.model_input = clock.wrap("input", strat.model_input)
    t = time.perf_counter()
    with _wrapped(clock):
        res = run_episode(world, strat, seed=seed, config=ExploreConfig(**explore), keep_snapshots=False)
    wall = time.perf_counter() - t
    ups = clock.updates
    out = {"ms_per_update": 1e3 * wall / max(res.updates, 1), "ms_per_step": 1e3 * wall / max(res.steps, 1),
           "decide_ms_per_update": 1e3 * float(np.mean([u["total"] for u in ups])) if ups else 0.0,
           "updates": int(res.updates), "steps": int(res.steps), "stop_reason": res.stop_reason,
           "free_coverage": float(res.coverage), "wall_s": wall}
    if graph:
        s = summarize_ms(ups)
        out["parts"] = {f"{p}_ms": s.get(f"{p}_ms", 0.0) for p in PARTS}
    return out


def bench_explore(worlds: dict, strategies=("greedy", "frontier"), mode: str = "paper", seed: int = 0,
                  weights=None, explore: dict | None = None, repeats: int = 3, min_seconds: float = 2.0,
                  max_runs: int = 50) -> dict:
    """``{world: {**world_size, strategy: {FIELDS...}}}`` and, per strategy, ``ratio_ms_per_update``: each
    world's ms per update over the first world's (the reference, timed in the same run). Each episode (the
    same one each time: it is deterministic) runs at least ``repeats`` times and until its runs add up to
    ``min_seconds`` (at most ``max_runs``); the run of median ``ms_per_update`` is reported, with every
    run's in ``ms_per_update_runs``."""
    if repeats < 1:
        raise ValueError(f"repeats must be >= 1, got {repeats!r}")
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    explore = dict(explore or OmegaConf.to_container(compose("evaluate").eval.explore, resolve=True))
    try:
        needs = any(s in NEEDS_MODEL for s in strategies)
        predictor = ModelPredictor(load_predictor(weights, views=eval_views())) if needs else None
        out: dict = {}
        for wname, world in worlds.items():
            row = world_size(world)
            for s in strategies:
                p = predictor if s in NEEDS_MODEL else None
                warm = {**explore, "max_updates": 2, "scale_caps": False}
                _episode(world, s, p, mode, seed, warm)  # numba compiles, torch allocates
                runs = []
                while len(runs) < repeats or (sum(r["wall_s"] for r in runs) < min_seconds
                                              and len(runs) < max_runs):
                    runs.append(_episode(world, s, p, mode, seed, explore))
                runs.sort(key=lambda r: r["ms_per_update"])
                row[s] = {**runs[len(runs) // 2], "ms_per_update_runs": [r["ms_per_update"] for r in runs]}
            out[wname] = row
        ref = next(iter(out.values()), None)
        ratios = {s: {w: r[s]["ms_per_update"] / ref[s]["ms_per_update"] for w, r in out.items()}
                  for s in strategies} if ref else {}
        return {"mode": mode, "seed": seed, "threads": 1, "repeats": repeats, "min_seconds": min_seconds,
                "worlds": out,
                "ratio_ms_per_update": ratios}
    finally:
        torch.set_num_threads(threads)
