"""Frames, angles, units and the grid index <-> world conversions."""

from swarmsearch.geometry.frames import rotation_world_body, wrap_angle
from swarmsearch.geometry.grid import GridSpec, cell_to_world, world_to_cell

__all__ = ["GridSpec", "cell_to_world", "rotation_world_body", "world_to_cell", "wrap_angle"]
