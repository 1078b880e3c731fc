"""Decision latency of the graph strategies: milliseconds from a scan to the chosen goal, per update.

Each episode runs unchanged; the timing wraps, from outside, the steps of
:meth:`~boxmap.explore.strategies.boxmap_base.TopoStrategy.decide`: the network (the predictor object),
the network input (``model_input``: the rendered graph and the scan), refinement
(:func:`boxmap.mapping.refine.refine_prediction` as :mod:`boxmap.mapping.step` calls it), the graph
update (:meth:`boxmap.mapping.topo.TopoGraph.update`), the planning graph Ĝ^nav
(:func:`boxmap.mapping.nav.build_nav` as the strategy calls it), and the rest of ``decide`` (rooms left,
tour and goal choice). The wrapped attributes are put back when the episode ends.

``model="paper"`` is an untrained net of ``conf/model/paper.yaml`` (timing only): it runs on every input
and its time is the network's, but the decision goes on with the shipped model's prediction, so the rest
of the pipeline sees realistic graphs.
"""

from __future__ import annotations

import contextlib
import statistics
import time
from collections import defaultdict

import numpy as np
import torch
from omegaconf import OmegaConf

from boxmap.configs import compose, net_kwargs
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.strategies import boxmap_base, make_strategy
from boxmap.mapping import step as mapping_step
from boxmap.mapping.predictors import ModelPredictor, load_predictor
from boxmap.mapping.topo import TopoGraph
from boxmap.model.boxmap import BoxMapNet
from boxmap.model.weights import Predictor

PARTS = ("network", "input", "refine", "graph_update", "nav", "goal")
"""The parts of one decision; ``goal`` is what ``decide`` spends besides the others."""


class _Clock:
    """Per-update seconds of each part; :meth:`wrap` times a callable into a part."""

    def __init__(self):
        self.current: dict = defaultdict(float)
        self.updates: list[dict] = []

    def wrap(self, part: str, fn):
        def timed(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                self.current[part] += time.perf_counter() - t

        return timed

    def decide(self, fn):
        def timed(state):
            self.current = defaultdict(float)
            t = time.perf_counter()
            out = fn(state)
            total = time.perf_counter() - t - self.current["excluded"]
            row = {p: self.current[p] for p in PARTS if p != "goal"}
            row["goal"] = total - sum(row.values())
            row["total"] = total
            self.updates.append(row)
            return out

        return timed


class _TimedPredictor:
    """``predict(inputs, pose_rc)``: ``timed``'s time is the network's; the prediction is ``source``'s
    (its time excluded from the decision's)."""

    def __init__(self, clock: _Clock, timed, source=None):
        self.clock, self.timed, self.source = clock, timed, source

    def predict(self, inputs, pose_rc):
        pred = self.clock.wrap("network", self.timed.predict)(inputs, pose_rc)
        if self.source is None:
            return pred
        return self.clock.wrap("excluded", self.source.predict)(inputs, pose_rc)  # not the decision's time


@contextlib.contextmanager
def _wrapped(clock: _Clock):
    """The module attributes the strategy calls, timed; put back on leaving."""
    saved = [(mapping_step, "refine_prediction"), (boxmap_base, "build_nav"), (TopoGraph, "update")]
    old = [getattr(o, n) for o, n in saved]
    parts = ("refine", "nav", "graph_update")
    try:
        for (o, n), f, p in zip(saved, old, parts, strict=True):
            setattr(o, n, clock.wrap(p, f))
        yield
    finally:
        for (o, n), f in zip(saved, old, strict=True):
            setattr(o, n, f)


def predictors(models, weights=None, threshold: float = 0.5) -> dict:
    """``{model: (timed predictor, source or None)}``: ``small`` the shipped weights, any other name an
    untrained net of ``conf/model/<name>.yaml`` whose predictions are replaced by the shipped model's;
    ``NAME@V`` predicts each crop in ``V`` mirror images (:mod:`boxmap.model.tta`). Each runs what a
    loaded model runs (the frozen trace for one view, :class:`~boxmap.model.weights.Predictor`), built
    before the timing starts."""
    shipped = ModelPredictor(load_predictor(weights, threshold=threshold))
    out = {}
    for m in models:
        name, _, views = m.partition("@")
        views = int(views or 1)
        if name == "small":
            out[m] = (shipped if views == 1 else
                      ModelPredictor(load_predictor(weights, threshold=threshold, views=views)), None)
        else:
            torch.manual_seed(0)
            net = Predictor(BoxMapNet(**net_kwargs(name)), threshold=threshold, traced=True, views=views)
            out[m] = (ModelPredictor(net), shipped)
    blank = np.zeros((2, 128, 128), np.float32)
    for timed in {shipped, *(t for t, _ in out.values())}:
        timed.predictor.predict(blank)  # the trace is made on the first call, not in an update
    return out


def time_decisions(world, strategy: str, timed, source=None, seeds=(0, 1), strategy_kwargs=None,
                   explore=None) -> list[dict]:
    """Per-update seconds of each part (:data:`PARTS` and ``total``) over episodes from ``seeds``."""
    clock = _Clock()
    cfg = ExploreConfig(**(explore or {}))
    for seed in seeds:
        strat = make_strategy(strategy, predictor=_TimedPredictor(clock, timed, source),
                              **(strategy_kwargs or {}))
        strat.decide = clock.decide(strat.decide)
        strat.model_input = clock.wrap("input", strat.model_input)
        with _wrapped(clock):
            run_episode(world, strat, seed=int(seed), config=cfg, keep_snapshots=False)
    return clock.updates


def summarize_ms(updates: list[dict]) -> dict:
    """Mean milliseconds of each part, and the median and maximum of the total, over the updates."""
    if not updates:
        return {"updates": 0}
    out = {f"{p}_ms": 1e3 * float(np.mean([u[p] for u in updates])) for p in PARTS}
    tot = [1e3 * u["total"] for u in updates]
    out.update(total_ms=float(np.mean(tot)), total_ms_median=float(statistics.median(tot)),
               total_ms_max=float(max(tot)), updates=len(updates))
    return out


def bench_decide(worlds: dict, strategies=("greedy", "rh"), models=("small", "paper"), seeds=(0, 1),
                 strategy_kwargs=None, weights=None, warmup: bool = True,
                 modes=("paper", "compact", "grid")) -> dict:
    """``{plan: {"grid": [H, W], strategy: {mode: {model: summarize_ms(...)}}}}`` with one torch thread.

    ``worlds``: ``{name: Raster}``. ``warmup`` runs one short episode first (numba compiles, torch
    allocates) and drops its times."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    explore = OmegaConf.to_container(compose("evaluate").eval.explore, resolve=True)
    try:
        preds = predictors(models, weights)
        out: dict = {}
        short = {**explore, "max_updates": 2}
        for name, world in worlds.items():
            res: dict = {"grid": list(world.occupancy.shape)}
            for s in strategies:
                res[s] = {mode: {} for mode in modes}
                for mode in modes:
                    kw = {"mode": mode, **(strategy_kwargs or {})}
                    for m, (timed, source) in preds.items():
                        if warmup:
                            time_decisions(world, s, timed, source, seeds[:1], kw, short)
                        ups = time_decisions(world, s, timed, source, seeds, kw, explore)
                        res[s][mode][m] = summarize_ms(ups)
            out[name] = res
        return out
    finally:
        torch.set_num_threads(threads)
