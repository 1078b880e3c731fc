"""Many episodes: every strategy on every plan from the same seeded starts, in one process or a pool.

The start of episode ``(plan k, start j)`` is drawn from seed ``base * 1_000_000 + 1000 k + j`` for every
strategy. Finished episodes are written to ``out/episodes/`` as they end, so an interrupted run that is
started again into the same ``out`` only runs what is missing.
"""

from __future__ import annotations

import json
import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import torch
from tqdm import tqdm

from boxmap.errors import BoxMapError
from boxmap.explore.episode import ExploreConfig, run_episode
from boxmap.explore.figures import progression_fig4, violin_figure
from boxmap.explore.metrics import episode_metrics, graph_room_masks, gt_room_masks
from boxmap.explore.strategies import NEEDS_MODEL, OracleStrategy, final_map, make_strategy
from boxmap.explore.summary import details, row_labels, summarize, table_markdown, write_csv
from boxmap.mapping.predictors import ModelPredictor, NullPredictor, load_predictor
from boxmap.model.tta import VIEWS
from boxmap.world.worlds import as_world


def episode_seed(base: int, k: int, j: int) -> int:
    return int(base) * 1_000_000 + 1000 * int(k) + int(j)


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(name))


def episode_path(out: Path, plan: str, j: int, strategy: str) -> Path:
    return out / "episodes" / f"{_safe(plan)}_{j}_{strategy}.json"


def final_rooms(strategy, graph, world):
    """The room masks of the final map (:mod:`boxmap.explore.metrics`): the graph's rooms for the graph
    strategies, the ground truth's for the oracle (its map is the ground truth), None for a final map
    without rooms (the frontier methods' accumulated grid)."""
    if graph is not None:
        return graph_room_masks(graph, world.occupancy.shape)
    if isinstance(strategy, OracleStrategy):
        return gt_room_masks(world.room_id)
    return None


def final_memory_bytes(strategy, result) -> int:
    """M1 on the map the strategy keeps at the end: its ``memory_bytes()`` asked after :func:`final_map`
    (the accumulated grid's bytes for a strategy without one)."""
    return int(strategy.memory_bytes()) if hasattr(strategy, "memory_bytes") else int(result.memory_bytes)


def run_one(world, plan_name: str, k: int, j: int, strategy: str, predictor, explore: dict | None = None,
            strategy_kwargs: dict | None = None, base_seed: int = 0, keep_snapshots: bool = False):
    """One episode -> ``(row, EpisodeResult, final graph)`` (the graph: None but for graph strategies)."""
    kw = dict((strategy_kwargs or {}).get(strategy, {}) or {})
    strat = make_strategy(strategy, predictor=predictor, **kw)
    seed = episode_seed(base_seed, k, j)
    cfg = ExploreConfig(**(explore or {}))
    res = run_episode(world, strat, seed=seed, config=cfg, plan_name=plan_name, keep_snapshots=keep_snapshots)
    graph, final = final_map(strat)
    m = episode_metrics(res, world, final, final_rooms(strat, graph, world), final_memory_bytes(strat, res))
    row = {"plan": plan_name, "plan_index": k, "start_index": j, "seed": seed, "strategy": strategy, **m,
           "free_coverage": float(res.coverage), "stop_reason": res.stop_reason,
           "distance_m": float(res.distance_m),
           "wall_s": float(res.wall_s)}
    return row, res, graph


_WORKER: dict = {}


def _worker_init(weights, threshold, kind, views=1):
    torch.set_num_threads(1)
    _WORKER["predictor"] = make_predictor(weights, threshold, kind, needed=True, views=views)


def _worker_run(task):
    name, plan, k, j, strategy, explore, skw, base = task
    row, res, _ = run_one(as_world(plan), name, k, j, strategy, _WORKER.get("predictor"), explore, skw, base)
    return row, res.to_json()


PREDICTORS = ("model", "oracle", "none")


def make_predictor(weights=None, threshold: float = 0.5, kind: str = "model", needed: bool = True,
                   views: int = 1):
    """The strategies' predictor (``kind``): the model (``weights`` or the shipped file; each crop predicted
    in ``views`` mirror images, :mod:`boxmap.model.tta`), ``"oracle"`` (ground-truth boxes), ``"none"`` (no
    boxes: what measurements alone give, an ablation), or None when no strategy needs one."""
    if kind not in PREDICTORS:
        raise BoxMapError(f"eval.predictor must be one of {', '.join(PREDICTORS)}, got {kind!r}")
    if views not in VIEWS:
        raise BoxMapError(f"eval.views must be one of {', '.join(map(str, VIEWS))}, got {views!r}")
    if kind == "oracle":
        return "oracle"
    if not needed:
        return None
    if kind == "none":
        return NullPredictor()
    return ModelPredictor(load_predictor(weights, threshold=threshold, views=views))


def _finished_and_todo(plans, strategies, n_starts: int, out: Path | None) -> tuple[dict, list]:
    """``(rows found in out/episodes/ by (k, j, strategy), tasks (name, plan, k, j, strategy) left)``."""
    rows: dict[tuple, dict] = {}
    todo = []
    for k, (name, plan) in enumerate(plans):
        for j in range(n_starts):
            for s in strategies:
                p = episode_path(out, name, j, s) if out is not None else None
                if p is not None and p.is_file():
                    try:
                        rows[(k, j, s)] = json.loads(p.read_text())["row"]
                        continue
                    except (ValueError, KeyError):
                        pass
                todo.append((name, plan, k, j, s))
    return rows, todo


def _write_episode(out: Path, task, row: dict, ep_json: dict) -> None:
    name, _, _, j, s = task
    tmp = episode_path(out, name, j, s).with_suffix(".tmp")
    tmp.write_text(json.dumps({"row": row, "episode": ep_json}))
    os.replace(tmp, episode_path(out, name, j, s))


def _run_pool(todo, finish, bar, workers: int, weights, threshold: float, kind: str, explore,
              strategy_kwargs, base_seed: int, views: int = 1) -> None:
    """The tasks on ``workers`` spawned processes, each with its own predictor."""
    ctx = mp.get_context("spawn")
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_init,
                             initargs=(weights, threshold, kind, views)) as ex:
        futs = {ex.submit(_worker_run, (*t, explore, strategy_kwargs, base_seed)): t for t in todo}
        for f in as_completed(futs):
            row, ep = f.result()
            finish(futs[f], row, ep)
            bar.update(1)


def _run_serial(todo, finish, bar, predictor, explore, strategy_kwargs, base_seed: int) -> None:
    """The tasks in this process (one plan rasterised at a time)."""
    worlds = {}
    for t in todo:
        name, plan, k, j, s = t
        if k not in worlds:
            worlds = {k: as_world(plan)}
        row, res, _ = run_one(worlds[k], name, k, j, s, predictor, explore, strategy_kwargs, base_seed)
        finish(t, row, res.to_json())
        bar.set_postfix_str(f"{s} {row['steps']} steps")
        bar.update(1)


def _write_tables(out: Path, ordered: list[dict], summary: dict, strategies) -> Path:
    """``episodes.csv``, ``summary.json``, ``details.json``, ``table.md`` and the violin figure (its path)."""
    mode = summary["mode"]
    write_csv(ordered, out / "episodes.csv", mode)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    det = details(ordered, summary)
    (out / "details.json").write_text(json.dumps(det, indent=1))
    (out / "table.md").write_text(table_markdown(summary, det))
    vals = {s: {m: [r[m] for r in ordered if r["strategy"] == s] for m in ("steps", "updates")}
            for s in strategies}
    return violin_figure(vals, out / "violin.png", row_labels(strategies, mode))


def _progressions(out: Path, plan, strategies, predictor, explore, strategy_kwargs, base_seed: int,
                  weights, threshold: float, kind: str, views: int = 1) -> dict[str, Path]:
    """``progression_<strategy>.png`` of the first episode (plan 0, start 0) of each strategy, unless
    already there."""
    name, plan = plan
    world = as_world(plan)
    figs = {}
    for s in strategies:
        path = out / f"progression_{s}.png"
        if not path.is_file():
            pred = predictor if predictor is not None or s not in NEEDS_MODEL else \
                make_predictor(weights, threshold, kind, views=views)
            _, res, graph = run_one(world, name, 0, 0, s, pred, explore, strategy_kwargs, base_seed,
                                    keep_snapshots=True)
            progression_fig4(res, world, path, final_graph=graph)
        figs[f"progression_{s}"] = path
    return figs


def evaluate_plans(plans, strategies, n_starts: int, predictor, out: Path | None = None, explore=None,
                   strategy_kwargs=None, base_seed: int = 0, workers: int = 1, weights=None,
                   threshold: float = 0.5, kind: str = "model", progress: bool = True,
                   figures: bool = True, mode: str = "grid", views: int = 1) -> tuple[list[dict], dict, dict]:
    """Run (or reuse from ``out``) every episode; write the outputs when ``out`` is given. ``mode`` (the
    graph strategies' ``eval.mode``) names the table's rows and is the summary's ``mode`` field;
    ``weights``, ``threshold``, ``kind`` and ``views`` build the workers' predictors
    (:func:`make_predictor`), ``predictor`` is this process's.

    Returns ``(rows, summary, figures)`` with ``figures = {name: path}`` of the written PNGs.
    """
    strategies = list(strategies)
    if out is not None:
        out = Path(out)
        (out / "episodes").mkdir(parents=True, exist_ok=True)
    rows, todo = _finished_and_todo(plans, strategies, n_starts, out)

    def finish(task, row, ep_json):
        rows[(task[2], task[3], task[4])] = row
        if out is not None:
            _write_episode(out, task, row, ep_json)

    bar = tqdm(total=len(todo), desc="episodes", disable=not progress, dynamic_ncols=True)
    if workers > 1 and len(todo) > 1:
        _run_pool(todo, finish, bar, workers, weights, threshold, kind, explore, strategy_kwargs, base_seed,
                  views)
    else:
        _run_serial(todo, finish, bar, predictor, explore, strategy_kwargs, base_seed)
    bar.close()
    ordered = [rows[key] for key in sorted(rows, key=lambda t: (t[0], t[1], strategies.index(t[2])))]
    summary = summarize(ordered, strategies, len(plans), n_starts, mode)
    figs: dict[str, Path] = {}
    if out is not None:
        figs["violin"] = _write_tables(out, ordered, summary, strategies)
        if figures and plans:
            figs.update(_progressions(out, plans[0], strategies, predictor, explore, strategy_kwargs,
                                      base_seed, weights, threshold, kind, views))
    return ordered, summary, figs
