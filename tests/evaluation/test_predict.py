"""Weights export and loading: a checkpoint's net rebuilds and predicts what the module predicts."""
import json

import numpy as np
import pytest
import torch

from boxmap.configs import compose
from boxmap.errors import BoxMapError
from boxmap.model.weights import Predictor, export_weights, load_net
from boxmap.training.run import train


@pytest.fixture(scope="module")
def ckpt(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("pred")
    over = [
        f"paths.output_dir={tmp}",
        "experiment=smoke",
        "trainer.max_steps=2",
        "trainer.val_check_interval=2",
        "callbacks.model_checkpoint.every_n_train_steps=2",
        "logger=none",
        "data.val.length=2",
        "data.explore.max_updates=3",
        "model.net.num_encoder_layers=1",
        "model.net.num_decoder_layers=1",
    ]
    train(compose("config", over))
    return tmp / "train" / "smoke" / "checkpoints" / "last.ckpt"


def test_checkpoint_and_exported_weights_agree(ckpt, tmp_path):
    net_a, gamma = load_net(ckpt)
    out = export_weights(ckpt, tmp_path / "w.pt", card={"note": "test"})
    blob = torch.load(out, weights_only=True)  # weights-only: no pickled code
    assert blob["format"] == "boxmap-weights" and blob["card"]["note"] == "test"
    net_b, gamma_b = load_net(out)
    x = torch.randint(-1, 2, (2, 2, 128, 128)).float()
    with torch.no_grad():
        a, b = net_a(x), net_b(x)
    torch.testing.assert_close(a["pred_boxes"], b["pred_boxes"])
    assert gamma == gamma_b
    preds = Predictor(net_b, threshold=0.0).predict(x.numpy())
    assert len(preds) == 2 and preds[0].room_boxes.shape == (net_b.num_queries, 4)
    assert (preds[0].door_rooms < len(preds[0].room_boxes)).all()


def test_bad_weights_are_clear_errors(tmp_path):
    with pytest.raises(BoxMapError, match="not found"):
        load_net(tmp_path / "missing.pt")
    bad = tmp_path / "bad.pt"
    bad.write_bytes(b"garbage")
    with pytest.raises(BoxMapError, match="bad.pt"):
        load_net(bad)


def test_predictor_rejects_bad_input(ckpt):
    p = Predictor.load(ckpt)
    with pytest.raises(BoxMapError, match="NaN"):
        p.predict(np.full((2, 128, 128), np.nan, np.float32))
    with pytest.raises(BoxMapError, match="input must be"):
        p.predict(np.zeros((3, 128, 128), np.float32))


def test_score_counts_raw_and_refined_on_the_same_labels(tmp_path, capsys):
    from boxmap.predict import main, score

    res = score(None, n_plans=2, n_crops=6, progress=False)
    assert res["crops"] == 6
    for kind in ("room", "door"):
        raw, ref = res[kind], res[kind + "_refined"]
        assert raw["ground_truth"] == ref["ground_truth"] > 0
        for r in (raw, ref):
            assert 0 <= r["f1"] <= 1 and r["tp"] <= min(r["predicted"], r["ground_truth"])
    # the shipped network's doors miss at IoU 0.5; the measured openings find them
    assert res["door_refined"]["tp"] > res["door"]["tp"]
    out = str(tmp_path / "s.json")
    assert main(["score", "--plans", "2", "--crops", "2", "--no-progress", "--out", out]) == 0
    assert '"room_refined"' in (tmp_path / "s.json").read_text()
    with pytest.raises(BoxMapError, match="split"):
        score(None, split="nope")


def test_exploration_inputs_carry_the_models_graph_not_the_measurements():
    from boxmap.evaluation.held_out import held_out_crops

    pre = list(held_out_crops(n_plans=1, n_crops=4))
    exp = list(held_out_crops(n_plans=1, n_crops=4, inputs="exploration"))
    # the same episodes: the same scans (channel 1) and labels; channel 0 is the model's rendered graph
    for a, b in zip(pre, exp, strict=True):
        np.testing.assert_array_equal(a["input"][1], b["input"][1])
        np.testing.assert_array_equal(a["room_boxes"], b["room_boxes"])
    assert any(not np.array_equal(a["input"][0], b["input"][0]) for a, b in zip(pre, exp, strict=True))
    with pytest.raises(ValueError, match="inputs"):
        held_out_crops(inputs="nope")


def test_score_reports_the_input_kind(capsys):
    from boxmap.predict import main

    assert main(["score", "--plans", "1", "--crops", "3", "--no-progress", "--inputs", "exploration"]) == 0
    assert '"inputs": "exploration"' in capsys.readouterr().out


def test_score_on_the_val_part_of_a_plan_folder(tmp_path, capsys):
    from boxmap.predict import main
    from boxmap.world.formats import write_plan
    from boxmap.world.generate import generate
    from boxmap.world.plans import plan_files

    for k in range(30):
        write_plan(generate(50 + k, 3), tmp_path / f"p{k:02d}.json")
    assert plan_files(tmp_path, "val")  # 30 files: some fall in the val part
    out = tmp_path / "s.json"
    args = ["score", "--plans-dir", str(tmp_path), "--plans", "1", "--crops", "2", "--no-progress"]
    assert main([*args, "--out", str(out)]) == 0
    assert json.loads(out.read_text())["crops"] == 2
    png = tmp_path / "show.png"  # show and calibration take the same folder argument
    assert main(["show", "--plans-dir", str(tmp_path), "--crops", "1", "--out", str(png)]) == 0
    assert png.stat().st_size > 10_000
