"""BoxMap Receding Horizon (C2): the exact shortest tour over every unvisited room on Ĝ^nav (Held-Karp
dynamic programming, :func:`.tours.held_karp`); its first room is the next goal (see :mod:`.boxmap_base`)."""

from __future__ import annotations

from dataclasses import dataclass

from boxmap.explore.strategies.boxmap_base import TopoStrategy
from boxmap.explore.strategies.tours import greedy_tour, held_karp, tour_cost

__all__ = ["RHStrategy", "greedy_tour", "held_karp", "tour_cost"]


@dataclass
class RHStrategy(TopoStrategy):
    planner: str = "rh"
    input_mode: str = "graph"
    name: str = "rh"
