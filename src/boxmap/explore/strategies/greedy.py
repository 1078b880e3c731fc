"""BoxMap Greedy (C1): go to the nearest unvisited room on Ĝ^nav (see :mod:`.boxmap_base`)."""

from __future__ import annotations

from dataclasses import dataclass

from boxmap.explore.strategies.boxmap_base import TopoStrategy


@dataclass
class GreedyStrategy(TopoStrategy):
    planner: str = "greedy"
    input_mode: str = "graph"
    name: str = "greedy"
