"""The path figure of one explore run, and its bad-input line."""

from boxmap.explore.__main__ import main as explore_main
from boxmap.explore.path_figure import main
from boxmap.world.formats import write_plan
from boxmap.world.generate import generate


def test_a_run_drawn_over_its_plan(tmp_path, capsys):
    plan = tmp_path / "p.json"
    write_plan(generate(0, 3), plan)
    assert explore_main(["--plan", str(plan), "--strategy", "frontier", "--max-updates", "3",
                         "--out", str(tmp_path / "run")]) == 0
    assert main([str(plan), str(tmp_path / "run"), "--out", str(tmp_path / "f.png")]) == 0
    assert (tmp_path / "f.png").stat().st_size > 5_000
