"""The gate statistics logged in training describe the room existence probabilities they are given."""

import torch

from boxmap.training.module import gate_stats


def test_gate_stats_count_open_and_undecided_gates():
    q = torch.tensor([[0.99, 0.6, 0.2, 0.01], [0.05, 0.5, 0.95, 0.3]])
    s = gate_stats(torch.logit(q))
    assert abs(float(s["gate_mean"]) - float(q.mean())) < 1e-6
    assert abs(float(s["gates_open"]) - 2.0) < 1e-6  # 0.99, 0.6 and 0.5, 0.95 (0.5 is open)
    assert abs(float(s["gates_undecided"]) - 4 / 8) < 1e-6  # 0.6, 0.2, 0.5, 0.3


def test_closed_gates_read_as_a_collapse():
    s = gate_stats(torch.full((3, 10), -8.0))
    assert float(s["gates_open"]) == 0.0 and float(s["gate_mean"]) < 1e-3
