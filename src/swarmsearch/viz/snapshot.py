"""What a recorder reads from a running mission, as plain arrays (for Rerun and MCAP).

The functions here only read: the truth, the agents' maps, plans and mission records,
the step's readings. Both recorders (:mod:`swarmsearch.viz.rerun_log`,
:mod:`swarmsearch.viz.mcap_log`) take their data through them, so the two show the
same thing under the same names.

Frames: world ENU metres (x east, y north, z up); grids ``array[row, col]`` with row 0
at the south edge (:class:`~swarmsearch.geometry.grid.GridSpec`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.scan_points import scan_to_world
from swarmsearch.sensors.readings import LaserScan, Sighting
from swarmsearch.vehicles.state import State

__all__ = [
    "MapLayers",
    "agent_map",
    "building_boxes",
    "laser_scans",
    "pairwise_distances",
    "quaternion_xyzw",
    "scan_returns",
    "sightings",
]


@dataclass(frozen=True)
class MapLayers:
    """One aircraft's 2.5D map as it is now.

    Attributes
    ----------
    grid : GridSpec
        Its grid (origin = south-west corner of cell (0, 0), m; resolution, m).
    height : ndarray of shape (R, C), float64
        Top-surface height, m (nan: unknown). A copy.
    observed : ndarray of shape (R, C), bool
        Cells observed (confidence reached the map's threshold). A copy.
    """

    grid: GridSpec
    height: NDArray[np.float64]
    observed: NDArray[np.bool_]


def agent_map(agent: Any) -> MapLayers | None:
    """The agent's own height map, or None when the loop does not hold it.

    In ``swarmsearch fly`` the world's loop holds a stand-in for each brain (the map is
    in the agent's process, which records it itself): then None.
    """
    hm = getattr(agent, "height_map", None)
    if hm is None:
        return None
    return MapLayers(hm.grid, np.array(hm.height), np.array(hm.observed))


def quaternion_xyzw(state: State) -> tuple[float, float, float, float]:
    """The attitude of ``state`` as a unit quaternion ``(x, y, z, w)``, body -> world.

    ``R_world_body = Rz(yaw) Ry(pitch) Rx(roll)`` (:class:`~swarmsearch.vehicles.state.
    State`), composed from the three half-angle rotations.

    >>> from swarmsearch.vehicles.state import State
    >>> [round(q, 6) for q in quaternion_xyzw(State(position=[0, 0, 0], yaw=math.pi / 2))]
    [0.0, 0.0, 0.707107, 0.707107]
    """
    cr, sr = math.cos(0.5 * state.roll), math.sin(0.5 * state.roll)
    cp, sp = math.cos(0.5 * state.pitch), math.sin(0.5 * state.pitch)
    cy, sy = math.cos(0.5 * state.yaw), math.sin(0.5 * state.yaw)
    return (
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
        cr * cp * cy + sr * sp * sy,
    )


def scan_returns(scan: LaserScan, state: State, *, every: int = 1) -> NDArray[np.float64]:
    """World points (K, 3) of a scan's returns, placed with the true state, m.

    Beams without a return are left out; ``every`` keeps one beam in ``every`` (the
    recordings decimate to stay small), counted over all beams so the kept beams are
    the same from scan to scan.
    """
    if every < 1:
        raise ValueError(f"every: expected an integer >= 1, got {every!r}")
    pts = scan_to_world(scan, state)
    keep = pts.hit.copy()
    if every > 1:
        keep[np.arange(keep.size) % every != 0] = False
    return np.ascontiguousarray(pts.endpoints[keep])


def sightings(readings: list) -> list[Sighting]:
    """The fugitive sightings among one aircraft's readings of a step."""
    return [r for r in readings if isinstance(r, Sighting)]


def laser_scans(readings: list) -> list[LaserScan]:
    """The laser scans among one aircraft's readings of a step."""
    return [r for r in readings if isinstance(r, LaserScan)]


def building_boxes(buildings: Any) -> list[tuple[int, NDArray[np.float64], float]]:
    """``(id, corners (4, 2) m, height above ground m)`` of each detected building."""
    out = []
    for b in buildings or ():
        out.append((int(b.id), np.asarray(b.corners(), dtype=np.float64), float(b.height_m)))
    return out


def pairwise_distances(states: list[State]) -> tuple[float, float]:
    """The team's closest pair now: ``(horizontal m, 3D m)``; ``(inf, inf)`` for one."""
    if len(states) < 2:
        return float("inf"), float("inf")
    p = np.array([s.position for s in states], dtype=np.float64)
    d = p[:, None, :] - p[None, :, :]
    iu = np.triu_indices(len(states), 1)
    horiz = np.sqrt((d[..., :2] ** 2).sum(-1))[iu]
    full = np.sqrt((d**2).sum(-1))[iu]
    return float(horiz.min()), float(full.min())
