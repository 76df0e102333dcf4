"""Vehicles: the rotorcraft's state, its command and its closed-loop point-mass dynamics.

Pure functions and frozen records only; this package never imports the world, the
simulator or the agent (see the import contract in ``pyproject.toml``).
"""

from swarmsearch.vehicles.rotorcraft import RotorcraftParams, hover_state, step
from swarmsearch.vehicles.state import Command, State

__all__ = ["Command", "RotorcraftParams", "State", "hover_state", "step"]
