"""The command-line conventions of :mod:`boxmap.cli` shared by every ``python -m boxmap.*`` command."""

from __future__ import annotations

import argparse
import subprocess
import sys

import pytest

from boxmap import cli


def test_a_reader_that_leaves_early_is_not_an_error(tmp_path):
    """``python -m boxmap.world info PLAN | head -c 10``: exit 0 and nothing on stderr, not a traceback."""
    plan = tmp_path / "p.json"
    subprocess.run([sys.executable, "-m", "boxmap.world", "generate", "--seed", "0", "--rooms", "12",
                    "--out", str(plan)], check=True, capture_output=True)
    proc = subprocess.Popen([sys.executable, "-m", "boxmap.world", "info", str(plan)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.read(10)
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=60) == 0 and "Traceback" not in err and "BrokenPipe" not in err


def test_help_names_a_default_once_and_only_where_there_is_one():
    p = cli.parser("prog", "test")
    p.add_argument("--a", type=int, default=3, help="plain")
    p.add_argument("--b", default=None, help="the shipped weights (default: boxmap_small.pt)")
    p.add_argument("--c", default=0, help="a count")
    p.add_argument("--d", action="store_true", help="a flag")
    text = p.format_help()
    assert "plain (default: 3)" in " ".join(text.split())
    assert text.count("default:") == 3  # --a, --b's own, --c; not a second one for --b, none for --d
    assert "(default: None)" not in text and "(default: False)" not in text


@pytest.mark.parametrize("text", ["0", "-2", "x"])
def test_positive_int_refuses_what_is_not_a_count(text):
    with pytest.raises(argparse.ArgumentTypeError):
        cli.positive_int(text)
