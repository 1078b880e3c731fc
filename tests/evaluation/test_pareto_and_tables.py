"""The evaluation's new columns (room recall and precision, coverage, free coverage, mode) and the
``eval.pareto`` sweep (pareto.json, pareto.png)."""

import csv
import json

import numpy as np

from boxmap.configs import compose
from boxmap.evaluation.pareto import SERIES_LABELS, _label_offsets, draw_pareto, sweep_runs
from boxmap.evaluation.run import evaluate
from boxmap.explore.summary import row_label, summarize, table_markdown

POINT = {"knob", "value", "steps", "room_recall", "room_precision", "ssim", "hamming", "coverage", "episodes"}


def cfg(out, *extra):
    return compose("evaluate", [
        "eval.n_plans=1", "eval.n_starts=1", "eval.predictor=oracle", "eval.progress=false",
        "eval.figures=false", "eval.explore.max_updates=4", f"out={out}", *extra])


def test_rows_carry_room_scores_coverage_free_coverage_and_mode(tmp_path):
    out = tmp_path / "ev"
    s = evaluate(cfg(out, "eval.strategies=[greedy_gt,frontier,oracle]"))
    assert s["mode"] == "grid"
    st = s["strategies"]
    assert st["frontier"]["room_recall"] is None and st["frontier"]["room_precision"] is None
    assert st["oracle"]["room_recall"] == st["oracle"]["room_precision"] == 1.0  # its map is the ground truth
    assert 0.0 <= st["greedy_gt"]["room_recall"] <= 1.0 and 0.0 <= st["greedy_gt"]["coverage"] <= 1.0
    rows = list(csv.DictReader(open(out / "episodes.csv")))
    assert {"mode", "room_recall", "room_precision", "coverage", "free_coverage"} <= set(rows[0])
    assert "success" not in rows[0]
    by = {r["strategy"]: r for r in rows}
    assert by["frontier"]["room_recall"] == "" and by["greedy_gt"]["mode"] == "grid"
    for r in rows:
        assert 0.0 <= float(r["coverage"]) <= 1.0 and 0.0 <= float(r["free_coverage"]) <= 1.0
    table = (out / "table.md").read_text()
    assert "BoxMap Greedy, GT boxes (grid)" in table and "| Occ. Standard (C3, frontier) |" in table
    assert "mode grid" in table


def test_summary_means_skip_undefined_values_and_the_labels_name_the_mode():
    rows = [{"strategy": "greedy", "steps": 10, "updates": 2, "memory_bytes": 100, "ssim": 0.9,
             "hamming": 0.1, "room_recall": r, "room_precision": 1.0, "coverage": 0.5} for r in (0.5, 1.0)]
    rows.append({"strategy": "frontier", "steps": 4, "updates": 1, "memory_bytes": 9, "ssim": 1.0,
                 "hamming": 0.0, "room_recall": None, "room_precision": None, "coverage": 1.0})
    s = summarize(rows, ["greedy", "frontier"], 1, 2, mode="paper")
    assert s["mode"] == "paper" and s["strategies"]["greedy"]["room_recall"] == 0.75
    assert s["strategies"]["frontier"]["room_recall"] is None
    table = table_markdown(s)
    assert "| BoxMap Greedy (paper) | 10.0 |" in table and "| – | – | 1.000 | 1 |" in table
    assert row_label("hybrid", "compact") == "Occ. RH / Hybrid (C5, compact)"
    assert row_label("frontier", "paper") == "Occ. Standard (C3, frontier)"


def test_pareto_writes_every_predictor_and_a_two_panel_figure(tmp_path):
    out = tmp_path / "ev"
    evaluate(cfg(out, "eval.strategies=[frontier]", "eval.pareto=true", "eval.pareto_thresholds=[0.5,0.9]",
                 "eval.explore.max_updates=3"))
    p = json.loads((out / "pareto.json").read_text())
    assert set(p) == {"network", "none", "oracle"}
    assert [(q["knob"], q["value"]) for q in p["network"]] == [("threshold", 0.5), ("threshold", 0.9)]
    assert len(p["none"]) == len(p["oracle"]) == 1 and p["none"][0]["knob"] is None
    for q in (*p["network"], *p["none"], *p["oracle"]):
        assert set(q) == POINT and q["episodes"] == 1 and q["steps"] >= 0
        assert 0.0 <= q["room_recall"] <= 1.0 and 0.0 <= q["room_precision"] <= 1.0
    assert (out / "pareto.png").stat().st_size > 10_000
    assert (out / "pareto" / "network_t0.9" / "summary.json").is_file()
    fig, plt = draw_pareto(p, "grid")
    try:
        assert len(fig.axes) == 2
        for ax in fig.axes:
            assert ax.get_title() and "steps" in ax.get_xlabel() and ax.get_ylabel()
        assert len(fig.legends) == 1  # one legend for both panels, naming every series
        assert {t.get_text() for t in fig.legends[0].get_texts()} == set(SERIES_LABELS.values())
        thr = {t.get_text() for t in fig.axes[0].texts}
        assert thr == {"thr 0.5", "thr 0.9"}  # the network's points carry their threshold
    finally:
        plt.close(fig)


def test_the_sweep_runs_the_network_per_threshold_and_the_others_once():
    assert sweep_runs([0.3, 0.7]) == [("network", 0.3), ("network", 0.7), ("none", None), ("oracle", None)]


def test_threshold_labels_of_close_points_point_apart():
    offs = _label_offsets([130.0, 131.0, 132.0], [0.95, 0.96, 0.95])
    assert offs[0][0] < 0 < offs[2][0]  # the leftmost label goes left, the rightmost right
    assert offs[1][1] > 0  # the top one up
    assert all(abs(np.hypot(*o) - 9.0) < 1e-9 for o in offs)
