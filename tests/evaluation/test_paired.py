"""Paired comparison of two evaluations: intervals from a bootstrap over plans, clear errors."""

import csv
import json

import numpy as np

from boxmap.evaluation.paired import main


def _write(path, steps, strategy="greedy"):
    with path.open("w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["plan", "start_index", "strategy", "steps"])
        for (plan, start), s in steps.items():
            w.writerow([plan, start, strategy, s])
    return str(path)


def _run(capsys, *argv):
    rc = main(list(argv))
    return rc, json.loads(capsys.readouterr().out)


def test_a_clear_gap_has_an_interval_that_excludes_none_and_noise_one_that_holds_it(tmp_path, capsys):
    rng = np.random.default_rng(0)
    base = {(f"p{i}", str(s)): 100 + 20 * rng.random() for i in range(20) for s in range(3)}
    slower = {k: v + 10 for k, v in base.items()}
    noisy = {k: v + rng.normal(0, 5) for k, v in base.items()}
    a, b, c = (_write(tmp_path / f"{n}.csv", d) for n, d in (("a", slower), ("b", base), ("c", noisy)))
    _, gap = _run(capsys, a, b, "--boot", "2000")
    assert gap["episodes"] == 60 and gap["plans"] == 20
    assert abs(gap["difference"] - 10) < 1e-6 and gap["difference_ci95"][0] > 9.9
    assert gap["ratio"] > 1 and gap["ratio_ci95"][0] > 1 and gap["a_below_b"] == 0
    _, same = _run(capsys, c, b, "--boot", "2000")
    lo, hi = same["difference_ci95"]
    assert lo < 0 < hi and hi - lo < 10


def test_different_episodes_or_a_missing_column_exit_2(tmp_path, capsys):
    a = _write(tmp_path / "a.csv", {("p0", "0"): 1.0, ("p1", "0"): 2.0})
    b = _write(tmp_path / "b.csv", {("p0", "0"): 1.0})
    from boxmap import cli

    assert cli.run(main, [a, b]) == 2
    assert "different episodes" in capsys.readouterr().err
    assert cli.run(main, [a, a, "--metric", "ssim"]) == 2
    assert "no column 'ssim'" in capsys.readouterr().err
    assert cli.run(main, [a, a, "--strategy", "rh"]) == 2
    assert "no episode of strategy 'rh'" in capsys.readouterr().err
