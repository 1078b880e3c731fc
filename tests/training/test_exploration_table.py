"""The table the main job prints (:func:`boxmap.training.run.exploration_table`): every strategy with its
``conf/strategy`` settings, the graph strategies in the configured mode."""

import json
from types import SimpleNamespace

from omegaconf import OmegaConf

from boxmap.explore.settings import conf_settings
from boxmap.model.weights import load_net
from boxmap.training import run


def test_the_table_runs_the_configured_mode_with_the_conf_settings(tmp_path, one_thread, monkeypatch):
    seen = {}
    real = run.evaluate_plans

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args, **kwargs)

    monkeypatch.setattr(run, "evaluate_plans", spy)
    net, gamma = load_net()
    tcfg = OmegaConf.create({"n_plans": 1, "n_rooms": 3, "n_starts": 1, "strategies": ["greedy", "frontier"],
                             "mode": "paper"})
    table = run.exploration_table(SimpleNamespace(net=net, gamma_px=gamma), tcfg, tmp_path)
    assert "BoxMap Greedy (paper)" in table
    assert json.loads((tmp_path / "summary.json").read_text())["mode"] == "paper"
    assert seen["strategy_kwargs"]["greedy"] == conf_settings("greedy", mode="paper")
    assert seen["strategy_kwargs"]["frontier"] == conf_settings("frontier")
