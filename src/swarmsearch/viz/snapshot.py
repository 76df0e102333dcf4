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
    "BuildingBox",
    "MapLayers",
    "agent_map",
    "building_boxes",
    "laser_scans",
    "pair_distances",
    "pairwise_distances",
    "quaternion_xyzw",
    "scan_returns",
    "sightings",
    "yaw_quaternion",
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


@dataclass(frozen=True)
class BuildingBox:
    """One detected building as the recorders draw it.

    Attributes
    ----------
    id : int
    center_xy : ndarray of shape (2,)
        Rectangle centre, world ENU m.
    length_m, width_m : float
        Sides, m, the length along ``heading_rad`` (rad, counterclockwise from east).
    height_m : float
        Height above ground, m.
    corners : ndarray of shape (4, 2)
        The rectangle's corners, m, counterclockwise.
    """

    id: int
    center_xy: NDArray[np.float64]
    length_m: float
    width_m: float
    heading_rad: float
    height_m: float
    corners: NDArray[np.float64]


def building_boxes(buildings: Any) -> list[BuildingBox]:
    """The :class:`BuildingBox` of each detected building (empty: none)."""
    return [
        BuildingBox(
            id=int(b.id),
            center_xy=np.asarray(b.center_xy, dtype=np.float64),
            length_m=float(b.length_m),
            width_m=float(b.width_m),
            heading_rad=float(b.heading_rad),
            height_m=float(b.height_m),
            corners=np.asarray(b.corners(), dtype=np.float64),
        )
        for b in buildings or ()
    ]


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    """A rotation by ``yaw`` rad about z as a unit quaternion ``(x, y, z, w)``."""
    return (0.0, 0.0, math.sin(0.5 * yaw), math.cos(0.5 * yaw))


def pair_distances(
    states: list[State],
) -> tuple[list[tuple[int, int]], NDArray[np.float64], NDArray[np.float64]]:
    """Every pair ``(a, b)``, ``a < b``, and its horizontal and 3D distances (P,), m."""
    n = len(states)
    p = np.array([s.position for s in states], dtype=np.float64).reshape(n, 3)
    a, b = np.triu_indices(n, 1)
    d = p[a] - p[b]
    horiz = np.sqrt((d[:, :2] ** 2).sum(-1))
    full = np.sqrt((d**2).sum(-1))
    return list(zip(a.tolist(), b.tolist(), strict=True)), horiz, full


def pairwise_distances(states: list[State]) -> tuple[float, float]:
    """The team's closest pair now: ``(horizontal m, 3D m)``; ``(inf, inf)`` for one."""
    _, horiz, full = pair_distances(states)
    if not horiz.size:
        return float("inf"), float("inf")
    return float(horiz.min()), float(full.min())
