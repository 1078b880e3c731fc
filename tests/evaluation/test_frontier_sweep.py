"""The frontier sweep: every combination runs, the chosen one is the fewest steps at the coverage target."""

from __future__ import annotations

import json

import pytest

from boxmap.errors import BoxMapError
from boxmap.evaluation import frontier_sweep as fs


def test_choose_prefers_fewest_steps_at_the_target():
    runs = ((100, 0.5, 0.0), (150, 0.99, 0.1), (140, 0.985, 0.2), (120, 0.97, 0.3))
    rows = [fs.sweep_row([{"steps": s, "updates": 1, "success": c}], "visible", lam, 3, 0.98)
            for s, c, lam in runs]
    assert fs.choose(rows)["lam"] == 0.2
    none_ok = [dict(r, meets_target=False) for r in rows]
    assert fs.choose(none_ok)["lam"] == 0.1  # the best coverage
    assert fs.coverage_of({"coverage": 0.4}) == 0.4
    assert fs.coverage_of({"success": 0.3, "coverage": 0.9}) == 0.3


def test_tiny_sweep_writes_its_table_and_json(tmp_path, capsys):
    out = tmp_path / "sweep"
    assert fs.main(["--lams", "0", "0.1", "--sizes", "3", "8", "--n-plans", "1", "--n-starts", "1",
                    "--n-rooms", "3", "--out", str(out), "--no-progress"]) == 0
    res = json.loads((out / "sweep.json").read_text())
    assert [(r["lam"], r["min_frontier"]) for r in res["rows"]] == [(0.0, 3), (0.0, 8), (0.1, 3), (0.1, 8)]
    assert all(r["episodes"] == 1 and r["gain"] == "visible" for r in res["rows"])
    assert res["chosen"] == fs.choose(res["rows"]) and res["settings"]["split"] == "val"
    md = (out / "sweep.md").read_text()
    assert md.count("visible") == 4 and md.count("**visible**") == 1
    assert "| gain | λ |" in capsys.readouterr().out


def test_the_test_split_is_refused():
    with pytest.raises(BoxMapError, match="test"):
        fs.run_sweep([0.0], [3], split="test", n_plans=1, n_starts=1)
