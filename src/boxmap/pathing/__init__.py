"""Planning on occupancy grids: A*/Dijkstra (numba), robot-radius inflation, frontiers and information gain.

No torch and no model or exploration code here: the exploration baselines build on this module.
"""

from boxmap.pathing.astar import (
    Path,
    astar,
    astar_mask,
    dijkstra_costs,
    disk_kernel,
    inflate,
    octile_distance,
    traversable_mask,
)
from boxmap.pathing.frontiers import (
    DEFAULT_MIN_FRONTIER,
    DEFAULT_SENSOR_RADIUS_PX,
    GAINS,
    Frontier,
    find_frontiers,
    frontier_cells,
    frontier_rewards,
    information_gain,
)
from boxmap.pathing.visibility import visible_gain, visible_mask

__all__ = [
    "DEFAULT_MIN_FRONTIER",
    "DEFAULT_SENSOR_RADIUS_PX",
    "GAINS",
    "Frontier",
    "Path",
    "astar",
    "astar_mask",
    "dijkstra_costs",
    "disk_kernel",
    "find_frontiers",
    "frontier_cells",
    "frontier_rewards",
    "inflate",
    "information_gain",
    "octile_distance",
    "traversable_mask",
    "visible_gain",
    "visible_mask",
]
