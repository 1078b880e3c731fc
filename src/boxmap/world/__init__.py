"""The world: floorplans in metres, their generator, readers and writers, and their rasters."""

from boxmap.world.floorplan import Box, Door, Floorplan, Room
from boxmap.world.grid import FREE, OCCUPIED, UNKNOWN, GridSpec

__all__ = ["Box", "Door", "Floorplan", "Room", "GridSpec", "FREE", "OCCUPIED", "UNKNOWN"]
