"""Torch files load weights-only: a malicious pickle is refused before it runs, the opt-in is the only way
past that, checkpoints of another architecture name the first mismatching tensor."""

from __future__ import annotations

import builtins
import subprocess
import sys

import pytest
import torch
from omegaconf import OmegaConf

from boxmap.configs import net_kwargs
from boxmap.errors import BoxMapError
from boxmap.model.boxmap import BoxMapNet
from boxmap.model.safe_load import UNSAFE_ENV, torch_load
from boxmap.model.weights import load_net, load_weights, state_mismatch
from boxmap.training.checkpoints import check_fits, checkpoint_of

from . import inputs


class Payload:
    """Unpickling this creates the file ``marker`` (``open(marker, "w")``): code run by a load."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        return (builtins.open, (self.marker, "w"))


def malicious_weights(path, marker):
    """A file that looks like BoxMap weights and runs code when fully unpickled."""
    torch.save({"format": "boxmap-weights", "version": 1, "net": {}, "state_dict": {}, "x": Payload(marker)},
               path)
    return path


def test_malicious_pickle_is_refused_and_runs_nothing(tmp_path, monkeypatch):
    monkeypatch.delenv(UNSAFE_ENV, raising=False)
    marker = tmp_path / "marker"
    path = malicious_weights(tmp_path / "evil.pt", marker)
    with pytest.raises(BoxMapError, match=f"{path}: refused.*{UNSAFE_ENV}=1") as e:
        load_net(path)
    assert "arbitrary code" in str(e.value) and not marker.exists()
    with pytest.raises(BoxMapError, match="refused"):
        checkpoint_of(path)
    assert not marker.exists()


def test_the_opt_in_unpickles_fully(tmp_path, monkeypatch):
    """With BOXMAP_UNSAFE_LOAD=1 the same file's code does run: the flag is the one way past the refusal."""
    marker = tmp_path / "marker"
    path = malicious_weights(tmp_path / "evil.pt", marker)
    monkeypatch.setenv(UNSAFE_ENV, "1")
    torch_load(path)
    assert marker.exists()


@pytest.mark.slow  # a subprocess importing torch: 10-25 s on 2 loaded cores
def test_predict_refuses_a_malicious_pickle_with_exit_2(tmp_path):
    marker = tmp_path / "marker"
    path = malicious_weights(tmp_path / "evil.pt", marker)
    env = {k: v for k, v in __import__("os").environ.items() if k != UNSAFE_ENV}
    p = subprocess.run([sys.executable, "-m", "boxmap.predict", "score", str(path), "--no-progress"],
                       capture_output=True, text=True, timeout=300, env=env)
    lines = p.stderr.strip().splitlines()
    assert p.returncode == 2 and len(lines) == 1 and str(path) in lines[0], p.stderr
    assert not marker.exists()


def test_shipped_weights_and_checkpoint_types_load_weights_only(tmp_path):
    net, gamma = load_net(None)  # the shipped file, weights-only
    assert gamma > 0 and net.num_queries > 0
    hp = OmegaConf.create({"net_config": dict(inputs.TINY_NET), "gamma_px": 4.0})  # OmegaConf in hparams
    state = {f"net.{k}": v for k, v in BoxMapNet(**inputs.TINY_NET).state_dict().items()}
    torch.save({"state_dict": state, "hyper_parameters": hp, "global_step": 7}, tmp_path / "a.ckpt")
    assert checkpoint_of(tmp_path / "a.ckpt")["global_step"] == 7
    assert load_net(tmp_path / "a.ckpt")[0].num_queries == inputs.TINY_NET["num_queries"]


def test_another_architecture_names_the_first_mismatching_tensor(tmp_path):
    small, paper = BoxMapNet(**net_kwargs("small")), BoxMapNet(**net_kwargs("paper"))
    problem = state_mismatch(small.state_dict(), paper.state_dict())
    name = next(k for k, v in small.state_dict().items()
                if k not in paper.state_dict() or paper.state_dict()[k].shape != v.shape)
    assert name in problem and str(tuple(small.state_dict()[name].shape)) in problem
    with pytest.raises(RuntimeError, match=name):
        load_weights(small, paper.state_dict())
    torch.save({"state_dict": {f"net.{k}": v for k, v in paper.state_dict().items()}, "global_step": 1},
               tmp_path / "paper.ckpt")
    module = torch.nn.Module()
    module.net = small
    with pytest.raises(BoxMapError, match=f"{tmp_path / 'paper.ckpt'}: .*{name}.*expected shape"):
        check_fits(tmp_path / "paper.ckpt", checkpoint_of(tmp_path / "paper.ckpt"), module)


def test_weights_with_a_wrong_state_name_the_tensor(tmp_path):
    blob = inputs.weights_blob()
    key = sorted(blob["state_dict"])[0]
    blob["state_dict"][key] = torch.zeros(3, 3)
    torch.save(blob, tmp_path / "w.pt")
    with pytest.raises(BoxMapError, match=f"w.pt: weights do not fit.*{key}.*found \\(3, 3\\)"):
        load_net(tmp_path / "w.pt")
    blob["net"]["d_model"] = 10**6
    torch.save(blob, tmp_path / "w.pt")
    with pytest.raises(BoxMapError, match="d_model=1000000 is not a plausible value"):
        load_net(tmp_path / "w.pt")
    blob["net"].update(d_model=2048, dim_feedforward=4096, num_encoder_layers=64)
    torch.save(blob, tmp_path / "w.pt")
    with pytest.raises(BoxMapError, match="asks for about .* parameters"):  # refused before allocating
        load_net(tmp_path / "w.pt")
