"""The paper's exploration evaluation (Table I, Figs. 4, 6) from a Hydra config (``conf/evaluate.yaml``)."""

from __future__ import annotations

from pathlib import Path

import torch
from omegaconf import OmegaConf

from boxmap.errors import BoxMapError
from boxmap.evaluation.pareto import PARETO_THRESHOLDS, pareto_sweep
from boxmap.evaluation.resume import check_run_config
from boxmap.explore.batch import evaluate_plans, make_predictor
from boxmap.explore.settings import strategy_settings
from boxmap.explore.strategies import NEEDS_MODEL, STRATEGIES
from boxmap.world.plans import load_plans


def _container(node) -> dict:
    return OmegaConf.to_container(node, resolve=True) if node is not None else {}


def plans_of(e) -> list:
    """The plans an ``eval`` config names (:func:`boxmap.world.plans.load_plans`): its folder or its
    generated split, rooms and generator."""
    return load_plans(e.get("plans"), e.get("n_plans"), int(e.get("n_rooms", 5)), str(e.get("split", "test")),
                      str(e.get("plans_split", "all")), str(e.get("generator", "home")))


def strategy_kwargs_of(e, strategies) -> dict[str, dict]:
    """Per strategy, its keywords (:func:`boxmap.explore.settings.strategy_settings`) from
    ``eval.strategies_cfg``, ``eval.mapping``, ``eval.refine``, ``eval.mode`` and ``eval.strategy_kwargs``;
    every strategy named in ``eval.strategy_kwargs`` is checked, run or not."""
    groups, mapping, refine = (_container(e.get(k)) for k in ("strategies_cfg", "mapping", "refine"))
    overrides = _container(e.get("strategy_kwargs"))
    names = list(dict.fromkeys([*strategies, *overrides]))
    mode, size = e.get("mode"), e.get("min_frontier")
    return {s: strategy_settings(s, groups, mapping, refine, overrides.get(s), mode, size) for s in names}


def evaluate(cfg) -> dict:
    """Run the evaluation described by the Hydra config ``cfg`` (see ``conf/evaluate.yaml``)."""
    e = cfg.eval
    strategies = list(e.strategies)
    bad = [s for s in strategies if s not in STRATEGIES]
    if bad:
        raise BoxMapError(f"unknown strategies {bad} (known: {', '.join(STRATEGIES)})")
    skw = strategy_kwargs_of(e, strategies)
    needs = any(s in NEEDS_MODEL for s in strategies)
    kind = str(e.get("predictor", "model"))
    workers = int(e.get("workers", 1) or 1)
    if needs and kind == "model":
        torch.set_num_threads(int(e.get("torch_threads", 1) or 1))  # batch-1 inference: threads only contend
    # loaded here even with workers (they load their own): a missing weights file fails at once
    views = e.get("views", 1)  # checked by make_predictor
    predictor = make_predictor(e.get("weights"), float(e.threshold), kind, needed=needs, views=views)
    plans = plans_of(e)
    explore = OmegaConf.to_container(e.explore, resolve=True) if e.get("explore") is not None else None
    out = Path(cfg.out)
    check_run_config(out, cfg)  # a rerun into out reuses its episodes: only those of this configuration
    rows, summary, _ = evaluate_plans(
        plans, strategies, int(e.n_starts), predictor, out=out, explore=explore, strategy_kwargs=skw,
        base_seed=int(e.get("seed", 0)), workers=workers, weights=e.get("weights"),
        threshold=float(e.threshold), kind=kind, progress=bool(e.get("progress", True)),
        figures=bool(e.get("figures", True)), mode=str(e.get("mode", "grid")), views=views,
    )
    print((out / "table.md").read_text())
    print(f"wrote {out}/summary.json, episodes.csv, table.md, violin.png, progression_*.png")
    if e.get("pareto", False):  # greedy: network (threshold sweep), no boxes, ground-truth boxes
        thresholds = [float(t) for t in e.get("pareto_thresholds", PARETO_THRESHOLDS)]
        pareto_sweep(plans, int(e.n_starts), out, thresholds, weights=e.get("weights"),
                     progress=bool(e.get("progress", True)), mode=str(e.get("mode", "grid")), explore=explore,
                     strategy_kwargs=strategy_kwargs_of(e, ["greedy"]), base_seed=int(e.get("seed", 0)),
                     workers=workers, views=views)
        print(f"wrote {out}/pareto.json, pareto.png")
    return summary
