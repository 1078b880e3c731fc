"""python -m boxmap.training.curves reads the TensorBoard scalars of runs and draws them."""

import json

from torch.utils.tensorboard import SummaryWriter

from boxmap.training.curves import main, read_scalars


def _write(folder, points, tag="val/room_f1"):
    w = SummaryWriter(str(folder))
    for step, value in points:
        w.add_scalar(tag, value, step)
    w.close()


def test_scalars_of_a_resumed_run_merge_by_step(tmp_path):
    _write(tmp_path / "run" / "tb" / "version_0", [(250, 0.1), (500, 0.2)])
    _write(tmp_path / "run" / "tb" / "version_1", [(750, 0.3), (1000, 0.4)])
    s = read_scalars(tmp_path / "run", ["val/room_f1", "val/door_f1"])
    assert list(s) == ["val/room_f1"]  # a tag never logged is left out
    assert [p[0] for p in s["val/room_f1"]] == [250, 500, 750, 1000]
    assert abs(s["val/room_f1"][-1][1] - 0.4) < 1e-6


def test_the_command_draws_and_writes_every_point(tmp_path, capsys):
    _write(tmp_path / "a", [(0, 0.5), (10, 0.25)], tag="train/gate_mean")
    _write(tmp_path / "b", [(0, 0.5), (10, 0.01)], tag="train/gate_mean")
    out, js = tmp_path / "c.png", tmp_path / "c.json"
    rc = main([str(tmp_path / "a"), str(tmp_path / "b"), "--labels", "w 0.1", "w 1", "--tags",
               "train/gate_mean", "--out", str(out), "--json", str(js)])
    assert rc == 0 and out.stat().st_size > 5000
    data = json.loads(js.read_text())
    assert data["w 1"]["train/gate_mean"][-1][1] < data["w 0.1"]["train/gate_mean"][-1][1]
    assert '"run": "w 1"' in capsys.readouterr().out


def test_a_folder_without_events_is_one_line_and_exit_2(tmp_path, capsys):
    from boxmap import cli

    (tmp_path / "empty").mkdir()
    assert cli.run(main, [str(tmp_path / "empty"), "--out", str(tmp_path / "x.png")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "empty" in err and "no TensorBoard event files" in err
    assert cli.run(main, [str(tmp_path / "a"), str(tmp_path / "b"), "--labels", "one",
                          "--out", str(tmp_path / "x.png")]) == 2


def test_help_explains_the_command(capsys):
    import pytest

    with pytest.raises(SystemExit) as e:
        main(["--help"])
    assert e.value.code == 0 and "TensorBoard" in capsys.readouterr().out


def test_the_legend_names_runs_that_logged_different_tags(tmp_path, monkeypatch):
    from boxmap.explore import plots
    from boxmap.training import curves

    seen, real = {}, plots.save_figure

    def keep(fig, plt, out, rect):
        seen["labels"] = [t.get_text() for t in fig.legends[0].get_texts()]
        return real(fig, plt, out, rect)

    monkeypatch.setattr(plots, "save_figure", keep)  # what save_with_legend saves with
    curves.curves_figure({"a": {"x": [(0, 1.0)]}, "b": {"y": [(0, 2.0)]}}, ["x", "y"], tmp_path / "l.png")
    assert seen["labels"] == ["a", "b"]
