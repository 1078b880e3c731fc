"""Hybrid (C5): the topological RH strategy, but the network's channel 0 is the full accumulated geometric
map (before the current scan) instead of the rendering of Ĝ_{t-1}: the pre-training input. It must keep
that map, so its memory (M1) is the grid's, ``O(N^2)``; its final map (M2, M3) is the rendering of Ĝ^topo.
"""

from __future__ import annotations

from dataclasses import dataclass

from boxmap.explore.strategies.boxmap_base import TopoStrategy


@dataclass
class HybridStrategy(TopoStrategy):
    planner: str = "rh"
    input_mode: str = "occupancy"
    memory: str = "grid"
    name: str = "hybrid"
