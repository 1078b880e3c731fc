"""``python -m boxmap.evaluation.by_step``: a run's checkpoints evaluated step by step, a figure, and clear
errors for a missing checkpoint or a bad reference."""

import json

import pytest

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.evaluation.by_step import main
from boxmap.training.run import train

EVAL = ["eval.mode=paper", "eval.split=val", "eval.n_plans=1", "eval.n_starts=1", "eval.strategies=[greedy]",
        "eval.explore.max_updates=3", "eval.figures=false", "eval.progress=false"]


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("bystep")
    train(compose("config", [
        f"paths.output_dir={tmp}", "experiment=smoke", "trainer.max_steps=2", "trainer.val_check_interval=2",
        "callbacks.model_checkpoint.every_n_train_steps=1", "callbacks.exploration_eval.every_n_val=100",
        "logger=none", "data.val.length=2", "data.explore.max_updates=3",
        "model.net.num_encoder_layers=1", "model.net.num_decoder_layers=1",
    ]))
    return tmp / "train" / "smoke"


def test_steps_are_evaluated_and_drawn(run, tmp_path, one_thread):
    out = tmp_path / "bs"
    ref = tmp_path / "ref.json"
    ref.write_text(json.dumps({"strategies": {"greedy": {"steps": 50.0, "room_recall": 1.0, "ssim": 0.9,
                                                         "hamming": 0.01}}}))
    assert main([str(run), "--steps", "1", "last", "--out", str(out), "--reference", f"fixed={ref}",
                 "--set", *EVAL]) == 0
    got = json.loads((out / "by_step.json").read_text())
    assert set(got["steps"]) == {"1", "2"}  # last.ckpt is the step it saved
    for metrics in got["steps"].values():
        g = metrics["greedy"]
        assert g["episodes"] == 1 and g["steps"] > 0 and 0.0 <= g["coverage"] <= 1.0
    assert got["references"]["fixed"]["greedy"]["steps"] == 50.0
    assert (out / "by_step.png").stat().st_size > 10_000
    assert (out / "step1" / "summary.json").is_file() and (out / "steplast" / "summary.json").is_file()
    # a second call reads the episodes back: the same numbers
    assert main([str(run), "--steps", "1", "--out", str(out), "--set", *EVAL]) == 0
    again = json.loads((out / "by_step.json").read_text())
    assert again["steps"]["1"] == got["steps"]["1"]


def test_a_missing_checkpoint_names_the_file_and_what_there_is(run, tmp_path):
    with pytest.raises(BoxMapError, match=r"step000007\.ckpt: no such checkpoint .*step000001\.ckpt"):
        main([str(run), "--steps", "1", "7", "--out", str(tmp_path / "x")])
    assert not (tmp_path / "x").exists()  # checked before anything runs
    with pytest.raises(BoxMapError, match="--steps 'latest': expected a training step"):
        main([str(run), "--steps", "latest", "--out", str(tmp_path / "x")])


def test_a_bad_reference_is_a_clear_error(run, tmp_path):
    bad = tmp_path / "summary.json"
    bad.write_text("{not json")
    with pytest.raises(BoxMapError, match="summary.json: not an evaluation summary.json"):
        main([str(run), "--steps", "1", "--out", str(tmp_path / "y"), "--reference", f"r={bad}"])
    with pytest.raises(BoxMapError, match="LABEL=SUMMARY_JSON"):
        main([str(run), "--steps", "1", "--out", str(tmp_path / "y"), "--reference", "nolabel"])
