"""``python -m boxmap.evaluate [key=value ...]``: the paper's exploration evaluation (Table I, Figs. 4, 6).

Every requested strategy runs on every plan from ``eval.n_starts`` random starts (the same starts for
every strategy: the start of episode ``(plan k, start j)`` is drawn from seed
``eval.seed * 1_000_000 + 1000 k + j``). Plans are the generated test split (generator seeds
``1_100_000 + k``, :data:`boxmap.data.stream.SPLITS`, ``eval.n_rooms`` rooms) or the files of the folder
``eval.plans`` (any supported format, sorted, the first ``eval.n_plans``). Metrics:
:mod:`boxmap.explore.metrics`. Examples::

    python -m boxmap.evaluate eval.n_plans=3 eval.n_starts=1 out=/tmp/eval_small
    python -m boxmap.evaluate eval.plans=../shared/data/rplan/houseganpp_json eval.n_starts=1 \\
        out=/tmp/eval_rplan
    python -m boxmap.evaluate eval.strategies=[greedy,frontier] eval.workers=2 eval.weights=PATH out=DIR

Writes into ``out``:

* ``episodes/<plan>_<start>_<strategy>.json``: one file per finished episode (metrics and trajectory); a
  rerun into the same ``out`` skips the episodes found there (delete the folder to recompute, e.g. after
  changing the weights);
* ``episodes.csv``: one row per episode of this configuration;
* ``summary.json``: ``{"strategies": {name: {"steps", "updates", "memory_bytes", "ssim", "hamming",
  "success", "episodes"}}, "plans", "n_starts"}`` (means over the episodes);
* ``details.json``: ratios (greedy / frontier, each / oracle), standard deviations, stop reasons, the config;
* ``table.md``: Table I's layout; ``violin.png``: steps and updates (Fig. 6);
* ``progression_<strategy>.png``: the first episode of each strategy, Fig. 4-like.
"""

from __future__ import annotations

import csv
import json
import os
import sys
from pathlib import Path

import numpy as np

from boxmap.errors import BoxMapError

CONF_DIR = str(Path(__file__).resolve().parents[2] / "conf")
METRICS = ("steps", "updates", "memory_bytes", "ssim", "hamming", "success")
CSV_FIELDS = ("plan", "plan_index", "start_index", "seed", "strategy", *METRICS, "coverage", "stop_reason",
              "distance_m", "wall_s")


# --------------------------------------------------------------------------------------------------------
# plans and episodes
# --------------------------------------------------------------------------------------------------------
def load_plans(plans: str | None, n_plans: int | None, n_rooms: int = 5,
               split: str = "test") -> list[tuple[str, object]]:
    """``[(name, Floorplan)]``: generated plans of ``split`` (``test``; ``val`` to tune strategy settings
    without touching the test plans), or the readable plan files of a folder."""
    from boxmap.data.stream import SPLITS
    from boxmap.world.formats import PLAN_SUFFIXES, read_plan
    from boxmap.world.generate import generate

    if plans:
        folder = Path(plans)
        if not folder.is_dir():
            raise BoxMapError(f"{folder}: eval.plans is not a folder")
        files = sorted(p for p in folder.iterdir() if p.suffix.lower() in PLAN_SUFFIXES)
        if n_plans:
            files = files[: int(n_plans)]
        out = []
        for f in files:
            try:
                out.append((f.stem, read_plan(f)))
            except BoxMapError as e:
                print(f"skipping {f}: {e}", file=sys.stderr)
        if not out:
            raise BoxMapError(f"{folder}: no readable plan files")
        return out
    if split not in SPLITS:
        raise BoxMapError(f"eval.split must be one of {sorted(SPLITS)}, got {split!r}")
    seed0 = SPLITS[split][0]
    return [(f"gen-{seed0 + k}-{n_rooms}", generate(seed0 + k, n_rooms)) for k in range(int(n_plans or 41))]


def episode_seed(base: int, k: int, j: int) -> int:
    return int(base) * 1_000_000 + 1000 * int(k) + int(j)


def _safe(name: str) -> str:
    return "".join(ch if ch.isalnum() or ch in "-_." else "_" for ch in str(name))


def episode_path(out: Path, plan: str, j: int, strategy: str) -> Path:
    return out / "episodes" / f"{_safe(plan)}_{j}_{strategy}.json"


def run_one(world, plan_name: str, k: int, j: int, strategy: str, predictor, explore: dict | None = None,
            strategy_kwargs: dict | None = None, base_seed: int = 0, keep_snapshots: bool = False):
    """One episode -> ``(row, EpisodeResult, final graph)`` (the graph: None but for graph strategies)."""
    from boxmap.explore.episode import ExploreConfig, run_episode
    from boxmap.explore.metrics import episode_metrics
    from boxmap.explore.strategies import final_map, make_strategy

    kw = dict((strategy_kwargs or {}).get(strategy, {}) or {})
    strat = make_strategy(strategy, predictor=predictor, **kw)
    seed = episode_seed(base_seed, k, j)
    cfg = ExploreConfig(**(explore or {}))
    res = run_episode(world, strat, seed=seed, config=cfg, plan_name=plan_name, keep_snapshots=keep_snapshots)
    graph, final = final_map(strat)
    m = episode_metrics(res, world, final)
    row = {"plan": plan_name, "plan_index": k, "start_index": j, "seed": seed, "strategy": strategy, **m,
           "coverage": float(res.coverage), "stop_reason": res.stop_reason,
           "distance_m": float(res.distance_m),
           "wall_s": float(res.wall_s)}
    return row, res, graph


_WORKER: dict = {}


def _worker_init(weights, threshold, kind):
    import torch

    torch.set_num_threads(1)
    _WORKER["predictor"] = make_predictor(weights, threshold, kind, needed=True)


def _worker_run(task):
    name, plan, k, j, strategy, explore, skw, base = task
    from boxmap.world.raster import rasterize

    row, res, _ = run_one(rasterize(plan), name, k, j, strategy, _WORKER.get("predictor"), explore, skw, base)
    return row, res.to_json()


PREDICTORS = ("model", "oracle", "none")


def make_predictor(weights=None, threshold: float = 0.5, kind: str = "model", needed: bool = True):
    """The strategies' predictor (``kind``): the model (``weights`` or the shipped file), ``"oracle"``
    (ground-truth boxes), ``"none"`` (no boxes: what measurements alone give, an ablation), or None when
    no strategy needs one."""
    if kind not in PREDICTORS:
        raise BoxMapError(f"eval.predictor must be one of {', '.join(PREDICTORS)}, got {kind!r}")
    if kind == "oracle":
        return "oracle"
    if not needed:
        return None
    from boxmap.graph.predictors import ModelPredictor, NullPredictor, load_predictor

    if kind == "none":
        return NullPredictor()

    return ModelPredictor(load_predictor(weights, threshold=threshold))


# --------------------------------------------------------------------------------------------------------
# summaries
# --------------------------------------------------------------------------------------------------------
def summarize(rows: list[dict], strategies, n_plans: int, n_starts: int) -> dict:
    """The ``summary.json`` object: per-strategy means over ``rows``."""
    out = {}
    for s in strategies:
        rs = [r for r in rows if r["strategy"] == s]
        entry = {m: (float(np.mean([float(r[m]) for r in rs])) if rs else None) for m in METRICS}
        entry["episodes"] = len(rs)
        out[s] = entry
    return {"strategies": out, "plans": int(n_plans), "n_starts": int(n_starts)}


def details(rows: list[dict], summary: dict) -> dict:
    st = summary["strategies"]

    def ratio(a, b, key="steps"):
        if a in st and b in st and st[a][key] and st[b][key]:
            return st[a][key] / st[b][key]
        return None

    out = {"ratios": {}, "std": {}, "stop_reasons": {}}
    for s in st:
        for ref in ("frontier", "oracle"):
            if s != ref and ratio(s, ref) is not None:
                out["ratios"][f"{s}/{ref}"] = ratio(s, ref)
        rs = [r for r in rows if r["strategy"] == s]
        out["std"][s] = {m: float(np.std([float(r[m]) for r in rs])) if rs else None for m in METRICS}
        reasons: dict[str, int] = {}
        for r in rs:
            reasons[r["stop_reason"]] = reasons.get(r["stop_reason"], 0) + 1
        out["stop_reasons"][s] = reasons
    return out


def table_markdown(summary: dict, det: dict | None = None) -> str:
    """Table I's layout: one row per strategy, R1, R2, M1, M2, M3 (and success)."""
    from boxmap.explore.strategies import LABELS, MEMORY_CLASS

    lines = [
        f"Exploration on {summary['plans']} plans x {summary['n_starts']} starts "
        "(means; down arrows: smaller is better).",
        "",
        "| | R1 steps ↓ | R2 updates ↓ | M1 memory ↓ | M2 SSIM ↑ | M3 Hamming ↓ | success ↑ | episodes |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for s, v in summary["strategies"].items():
        if not v["episodes"]:
            lines.append(f"| {LABELS.get(s, s)} | – | – | {MEMORY_CLASS.get(s, '')} | – | – | – | 0 |")
            continue
        lines.append(
            f"| {LABELS.get(s, s)} | {v['steps']:.1f} | {v['updates']:.2f} | "
            f"{MEMORY_CLASS.get(s, '')} ({v['memory_bytes']:.0f} B) | {v['ssim']:.3f} | "
            f"{100 * v['hamming']:.1f}% | {v['success']:.3f} | {v['episodes']} |"
        )
    if det and det.get("ratios"):
        lines += ["", "Step ratios: " + ", ".join(f"{k} = {v:.3f}" for k, v in det["ratios"].items())]
    lines += ["", "M = room boxes, N = map side in pixels. M2: SSIM of the final TSDF (γ = 4 px, 7x7 window, "
              "data range 2) against the ground truth; M3: free/not-free pixel disagreement inside the "
              "plan's free-space bounding box; success: share of room area observed."]
    return "\n".join(lines) + "\n"


def write_csv(rows: list[dict], path: Path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_FIELDS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow(r)


# --------------------------------------------------------------------------------------------------------
# the job
# --------------------------------------------------------------------------------------------------------
def evaluate_plans(plans, strategies, n_starts: int, predictor, out: Path | None = None, explore=None,
                   strategy_kwargs=None, base_seed: int = 0, workers: int = 1, weights=None,
                   threshold: float = 0.5, kind: str = "model", progress: bool = True,
                   figures: bool = True) -> tuple[list[dict], dict, dict]:
    """Run (or reuse from ``out``) every episode; write the outputs when ``out`` is given.

    Returns ``(rows, summary, figures)`` with ``figures = {name: path}`` of the written PNGs.
    """
    from tqdm import tqdm

    from boxmap.explore.figures import progression_fig4, violin_figure
    from boxmap.explore.strategies import LABELS
    from boxmap.world.raster import rasterize

    strategies = list(strategies)
    if out is not None:
        out = Path(out)
        (out / "episodes").mkdir(parents=True, exist_ok=True)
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

    def finish(task, row, ep_json):
        name, _, k, j, s = task
        rows[(k, j, s)] = row
        if out is not None:
            tmp = episode_path(out, name, j, s).with_suffix(".tmp")
            tmp.write_text(json.dumps({"row": row, "episode": ep_json}))
            os.replace(tmp, episode_path(out, name, j, s))

    bar = tqdm(total=len(todo), desc="episodes", disable=not progress, dynamic_ncols=True)
    if workers > 1 and len(todo) > 1:
        import multiprocessing as mp
        from concurrent.futures import ProcessPoolExecutor

        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(workers, mp_context=ctx, initializer=_worker_init,
                                 initargs=(weights, threshold, kind)) as ex:
            futs = {ex.submit(_worker_run, (*t, explore, strategy_kwargs, base_seed)): t for t in todo}
            from concurrent.futures import as_completed

            for f in as_completed(futs):
                row, ep = f.result()
                finish(futs[f], row, ep)
                bar.update(1)
    else:
        worlds = {}
        for t in todo:
            name, plan, k, j, s = t
            if k not in worlds:
                worlds = {k: rasterize(plan)}
            row, res, _ = run_one(worlds[k], name, k, j, s, predictor, explore, strategy_kwargs, base_seed)
            finish(t, row, res.to_json())
            bar.set_postfix_str(f"{s} {row['steps']} steps")
            bar.update(1)
    bar.close()
    ordered = [rows[key] for key in sorted(rows, key=lambda t: (t[0], t[1], strategies.index(t[2])))]
    summary = summarize(ordered, strategies, len(plans), n_starts)
    figs: dict[str, Path] = {}
    if out is not None:
        write_csv(ordered, out / "episodes.csv")
        (out / "summary.json").write_text(json.dumps(summary, indent=1))
        det = details(ordered, summary)
        (out / "details.json").write_text(json.dumps(det, indent=1))
        (out / "table.md").write_text(table_markdown(summary, det))
        vals = {s: {m: [r[m] for r in ordered if r["strategy"] == s] for m in ("steps", "updates")}
                for s in strategies}
        figs["violin"] = violin_figure(vals, out / "violin.png", LABELS)
        if figures and plans:
            name, plan = plans[0]
            world = rasterize(plan)
            for s in strategies:
                path = out / f"progression_{s}.png"
                if not path.is_file():
                    pred = predictor if predictor is not None or s not in _model_strategies() else \
                        make_predictor(weights, threshold, kind)
                    _, res, graph = run_one(world, name, 0, 0, s, pred, explore, strategy_kwargs, base_seed,
                                            keep_snapshots=True)
                    progression_fig4(res, world, path, final_graph=graph)
                figs[f"progression_{s}"] = path
    return ordered, summary, figs


def _model_strategies():
    from boxmap.explore.strategies import NEEDS_MODEL

    return NEEDS_MODEL


def evaluate(cfg) -> dict:
    """Run the evaluation described by the Hydra config ``cfg`` (see ``conf/evaluate.yaml``)."""
    from omegaconf import OmegaConf

    from boxmap.explore.strategies import NEEDS_MODEL, STRATEGIES

    e = cfg.eval
    strategies = list(e.strategies)
    bad = [s for s in strategies if s not in STRATEGIES]
    if bad:
        raise BoxMapError(f"unknown strategies {bad} (known: {', '.join(STRATEGIES)})")
    needs = any(s in NEEDS_MODEL for s in strategies)
    kind = str(e.get("predictor", "model"))
    workers = int(e.get("workers", 1) or 1)
    if needs and kind == "model":
        import torch

        torch.set_num_threads(int(e.get("torch_threads", 1) or 1))  # batch-1 inference: threads only contend
    # loaded here even with workers (they load their own): a missing weights file fails at once
    predictor = make_predictor(e.get("weights"), float(e.threshold), kind, needed=needs)
    plans = load_plans(e.get("plans"), e.get("n_plans"), int(e.get("n_rooms", 5)),
                       str(e.get("split", "test")))
    explore = OmegaConf.to_container(e.explore, resolve=True) if e.get("explore") is not None else None
    skw = OmegaConf.to_container(e.strategy_kwargs, resolve=True) if e.get("strategy_kwargs") else None
    out = Path(cfg.out)
    rows, summary, _ = evaluate_plans(
        plans, strategies, int(e.n_starts), predictor, out=out, explore=explore, strategy_kwargs=skw,
        base_seed=int(e.get("seed", 0)), workers=workers, weights=e.get("weights"),
        threshold=float(e.threshold), kind=kind, progress=bool(e.get("progress", True)),
        figures=bool(e.get("figures", True)),
    )
    print((out / "table.md").read_text())
    print(f"wrote {out}/summary.json, episodes.csv, table.md, violin.png, progression_*.png")
    return summary


def _hydra_main():
    import hydra

    @hydra.main(version_base="1.3", config_path=CONF_DIR, config_name="evaluate")
    def main(cfg):
        try:
            evaluate(cfg)
        except BoxMapError as err:
            print(f"error: {err}", file=sys.stderr)
            sys.exit(2)
        except FileNotFoundError as err:
            print(f"error: {err.filename}: {err.strerror}", file=sys.stderr)
            sys.exit(2)

    main()


if __name__ == "__main__":
    _hydra_main()
