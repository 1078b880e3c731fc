"""Simulation: laser scans on occupancy grids, the local scan map, the accumulated map and the robot.

Data flows one way: :mod:`boxmap.world` -> :mod:`boxmap.sim` -> the model and exploration layers.
"""

from boxmap.sim.laser import CORNER_EPS, Laser, Scan, check_pose
from boxmap.sim.maps import GlobalMap, free_coverage
from boxmap.sim.odometry import Odometry
from boxmap.sim.reference import reference_scan
from boxmap.sim.robot import Robot, check_cell

__all__ = [
    "CORNER_EPS",
    "GlobalMap",
    "Laser",
    "Odometry",
    "Robot",
    "Scan",
    "check_cell",
    "check_pose",
    "free_coverage",
    "reference_scan",
]
