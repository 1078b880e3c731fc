"""``python -m boxmap.evaluate``: outputs, the summary schema, skipping finished episodes, clear errors."""

import csv
import json
import subprocess
import sys

import pytest

import boxmap.explore.batch as batch
from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.evaluation.run import evaluate
from boxmap.world.plans import load_plans


def cfg(out, *extra):
    return compose("evaluate", [
        "eval.n_plans=1", "eval.n_starts=1", "eval.strategies=[greedy,frontier]", "eval.predictor=oracle",
        "eval.progress=false", f"out={out}", *extra])


def test_writes_every_output_and_a_rerun_skips_finished_episodes(tmp_path, monkeypatch):
    out = tmp_path / "ev"
    summary = evaluate(cfg(out))
    for name in ("summary.json", "episodes.csv", "table.md", "violin.png", "details.json",
                 "progression_greedy.png", "progression_frontier.png"):
        assert (out / name).is_file(), name
    s = json.loads((out / "summary.json").read_text())
    assert s == summary and set(s) == {"strategies", "plans", "n_starts", "mode"}
    assert s["mode"] == "grid"
    assert (s["plans"], s["n_starts"]) == (1, 1)
    for name in ("greedy", "frontier"):
        assert set(s["strategies"][name]) == {"steps", "updates", "memory_bytes", "ssim", "hamming",
                                              "room_recall", "room_precision", "coverage", "episodes"}
        assert s["strategies"][name]["episodes"] == 1
    # grid mode keeps the accumulated grid and the graph: charged more than the frontier's grid alone
    assert s["strategies"]["greedy"]["memory_bytes"] > s["strategies"]["frontier"]["memory_bytes"]
    rows = list(csv.DictReader(open(out / "episodes.csv")))
    assert [r["strategy"] for r in rows] == ["greedy", "frontier"]
    table = (out / "table.md").read_text()
    assert "BoxMap Greedy (grid)" in table and "Occ. Standard (C3, frontier)" in table

    calls = []
    monkeypatch.setattr(batch, "run_one", lambda *a, **k: calls.append(a))
    assert evaluate(cfg(out)) == summary
    assert calls == []


def test_missing_weights_is_one_line_exit_2(tmp_path):
    missing = tmp_path / "nope.pt"
    p = subprocess.run([sys.executable, "-m", "boxmap.evaluate", f"eval.weights={missing}", "eval.n_plans=1",
                        "eval.n_starts=1", "eval.strategies=[greedy]", f"out={tmp_path / 'o'}"],
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    err = p.stderr.strip().splitlines()
    assert len(err) == 1 and "nope.pt" in err[0] and "not found" in err[0]


def test_exploration_callback_logs_table_and_figures(tmp_path):
    from types import SimpleNamespace

    from lightning.pytorch.loggers import TensorBoardLogger

    from boxmap.model import BoxMapNet
    from boxmap.training.callbacks import ExplorationEvalCallback

    net = BoxMapNet(backbone_channels=(8, 16, 32, 64), d_model=32, nhead=4, num_encoder_layers=1,
                    num_decoder_layers=1, dim_feedforward=64, num_queries=4, decoder="detr",
                    query_init="spread")
    logger = TensorBoardLogger(tmp_path, name="tb")
    trainer = SimpleNamespace(sanity_checking=False, is_global_zero=True, global_step=7, current_epoch=0,
                              log_dir=str(tmp_path), default_root_dir=str(tmp_path), loggers=[logger])
    module = SimpleNamespace(net=net, gamma_px=4.0)
    cb = ExplorationEvalCallback(every_n_val=2, n_plans=1, n_starts=1, strategies=["greedy", "frontier"],
                                 max_updates=4)
    cb.on_validation_end(trainer, module)
    assert cb.last_summary is None  # first validation: not due
    cb.on_validation_end(trainer, module)
    assert cb.last_summary["strategies"]["frontier"]["episodes"] == 1
    assert "Occ. Standard (C3, frontier)" in cb.last_table
    logger.experiment.flush()
    assert list((tmp_path / "tb").rglob("events.out.tfevents.*"))
    assert (tmp_path / "exploration" / "step000007" / "progression_greedy.png").is_file()
    trainer.loggers = []  # no logger: still runs
    cb.run(trainer, module)


def test_generated_plans_come_from_the_split_asked_for():
    import pytest

    from boxmap.errors import BoxMapError

    test = load_plans(None, 2)
    val = load_plans(None, 2, split="val")
    assert [n for n, _ in test] == ["gen-1100000-5", "gen-1100001-5"]
    assert [n for n, _ in val] == ["gen-1000000-5", "gen-1000001-5"]
    with pytest.raises(BoxMapError, match="eval.split"):
        load_plans(None, 2, split="tset")


def test_predictor_kinds_and_a_bad_one():
    import numpy as np
    import pytest

    from boxmap.errors import BoxMapError

    none = batch.make_predictor(kind="none")
    pred = none.predict(np.zeros((2, 128, 128), np.float32), (64, 64))
    assert len(pred.room_boxes) == 0 and len(pred.door_boxes) == 0
    assert batch.make_predictor(kind="oracle") == "oracle"
    with pytest.raises(BoxMapError, match="eval.predictor"):
        batch.make_predictor(kind="orcale")


def test_strategy_settings_come_from_the_groups_and_overrides(tmp_path):
    from boxmap.evaluation.run import strategy_kwargs_of

    e = cfg(tmp_path, "+eval.strategy_kwargs.greedy.final_refine=false", "eval.strategies_cfg.rh.alpha=0.6",
            "eval.mapping.iou_match=0.4").eval
    kw = strategy_kwargs_of(e, ["greedy", "rh", "frontier"])
    assert kw["greedy"]["final_refine"] is False and kw["rh"]["final_refine"] is True  # the README's form
    assert (kw["greedy"]["alpha"], kw["rh"]["alpha"]) == (0.8, 0.6)
    assert kw["greedy"]["topo_kwargs"]["iou_match"] == kw["rh"]["topo_kwargs"]["iou_match"] == 0.4
    from dataclasses import fields

    from boxmap.explore.strategies.frontier import FrontierStrategy

    defaults = {f.name: f.default for f in fields(FrontierStrategy) if f.name != "name"}
    assert kw["frontier"] == defaults  # no override: the group, which equals the code defaults


def test_a_misspelled_strategy_key_fails_before_any_episode(tmp_path, monkeypatch):
    monkeypatch.setattr(batch, "run_one", lambda *a, **k: pytest.fail("an episode ran"))
    for extra, named in (("+eval.strategy_kwargs.greedy.alhpa=0.6", "alhpa"),
                         ("+eval.strategy_kwargs.gredy.alpha=0.6", "gredy")):
        with pytest.raises(BoxMapError, match=named):
            evaluate(cfg(tmp_path / "o", extra))


def test_eval_mode_sets_every_graph_strategy_and_a_bad_one_fails(tmp_path, monkeypatch):
    from boxmap.evaluation.run import strategy_kwargs_of

    kw = strategy_kwargs_of(cfg(tmp_path, "eval.mode=paper").eval, ["greedy", "rh", "hybrid", "frontier"])
    assert kw["greedy"]["mode"] == kw["rh"]["mode"] == kw["hybrid"]["mode"] == "paper"
    assert "mode" not in kw["frontier"]
    assert strategy_kwargs_of(cfg(tmp_path).eval, ["greedy"])["greedy"]["mode"] == "grid"
    monkeypatch.setattr(batch, "run_one", lambda *a, **k: pytest.fail("an episode ran"))
    with pytest.raises(BoxMapError, match="compakt"):
        evaluate(cfg(tmp_path / "o", "eval.mode=compakt"))


def test_memory_by_mode_graph_alone_or_with_the_grid(tmp_path):
    paper = evaluate(cfg(tmp_path / "p", "eval.mode=paper", "eval.figures=false"))["strategies"]
    grid = evaluate(cfg(tmp_path / "g", "eval.mode=grid", "eval.figures=false"))["strategies"]
    assert paper["greedy"]["memory_bytes"] < paper["frontier"]["memory_bytes"] / 10  # the graph
    assert grid["greedy"]["memory_bytes"] > grid["frontier"]["memory_bytes"]  # the grid and the graph
