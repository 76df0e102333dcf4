"""Choosing where to map next: the paper's aimpoint selection over the Voronoi nodes.

"Each aircraft in the network selects an aimpoint which balances the competing
objectives of maximizing new area measured with flying the minimum distance. The
aircraft flies toward this point until the mapping algorithm selects another
aimpoint" (Johnson et al. 2013, Mapping Strategy). The paper gives no formula; this
module's choice is :func:`score_nodes`:

    score = value_m - distance_weight * travel_m - heading_weight_m_per_rad * |turn_rad|

where ``value_m`` is the node's 1-norm distance to the nearest edge in metres (the
paper's measure of the unobserved mass), ``travel_m = | |node - p| - view_range_m |``
is how far the aircraft must fly to the nearest point from which its forward-looking
sensor views the node (a node too close makes it back off), and ``turn_rad`` is the
yaw change needed to point the nose at the node. Every term is in metres of node
value, so ``distance_weight`` reads "one metre of extra flight costs this many
metres of node value".

:class:`~swarmsearch.planning.voronoi_planner.MappingPlanner` wraps these pure
functions with the bookkeeping a real aircraft needs (keeping a target while its
blob shrinks, setting aside and abandoning places, the end rule). Nothing here reads
the world or the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.frames import wrap_angle
from swarmsearch.paper import MAP_RESOLUTION_M, PLAN_RATE_HZ, SEPARATION_M
from swarmsearch.planning.base import (
    MappingPlan,
    as_angle,
    as_floats,
    as_number,
    as_points,
    as_xy,
    check_shared,
)
from swarmsearch.validate import nonnegative

# MappingPlan is defined in planning.base; it is re-exported here, where the agent
# and the recorder have always imported it from.
__all__ = ["AimpointParams", "MappingPlan", "score_nodes", "viewing_pose"]


@dataclass(frozen=True)
class AimpointParams:
    """Tuning of aimpoint selection and of the planner's give-up and end rules.

    The paper (Mapping Strategy) fixes the rule but none of these numbers except
    the plan rate (Table 1); the others are this package's choices, argued below,
    and meant to be swept by experiments.

    Attributes
    ----------
    view_range_m : float
        Horizontal distance ahead of the aircraft at which its sensor sees the
        ground, m. The caller passes its sensor's figure. Default 45 m: the
        nose-mounted laser's fan, pitched down from 22.86 m altitude (Table 1),
        meets the ground about 45-60 m ahead; the horizontal reach at the full
        60.96 m range (Table 1) is sqrt(60.96^2 - 22.86^2) = 56.5 m, and 45 m keeps a
        margin for attitude changes.
    distance_weight : float
        Metres of node value that one metre of extra flight is worth (>= 0). 0 is
        "biggest region first", large values "nearest region first". Default 0.5:
        a region twice as deep (value) is worth a detour of twice its value.
    heading_weight_m_per_rad : float
        Metres of node value that one radian of turn costs (>= 0): a nose-mounted
        sensor sees nothing new while the aircraft turns round. Default 2 m/rad
        (a half turn costs about 6 m, two map cells); it mostly breaks near-ties.
    min_node_value_m : float
        Smallest node value worth a trip, m (> 0): the depth of an unobserved region
        (its deepest cell's distance to the observed area), counted in whole cells of
        the map (:func:`~swarmsearch.planning.base.depth_cells`). Default 6.096 m,
        two of the paper's 10 ft cells: a region of value one cell is a sliver one
        cell wide or a lone cell, every cell of it next to an observed one, too small
        to hide a building (Table 1). In metres so that a finer map ends mapping at
        the same regions: four cells of 5 ft, not two.
    give_up_s : float
        A target chased this long without progress is set aside, s (> 0).
        Progress is the unobserved region holding the target shrinking to a new
        low or the aircraft reaching a new closest approach to its viewing
        distance (by at least one cell), so a slow or distant aircraft is not
        penalised (:class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`,
        rule 1). Default 45 s (ROS explore_lite uses 30 s).
    set_aside_s : float
        How long a set-aside place is excluded, s (>= 0). Default 120 s.
    set_aside_radius_m : float
        Radius of a *place*, m (> 0): nodes this close to a target's anchor are the
        same target (an unobserved blob shrinks and its centre moves), and a
        set-aside place excludes nodes this close.
        Default 4 map cells = 12.19 m.
    max_attempts : int
        Set-asides of one place before it is abandoned for good and counted as
        unobservable (>= 1). Default 3.
    early_return : bool
        When every remaining target lies in a place set aside (nothing else to do),
        the place that returns first returns at once instead of after its
        ``set_aside_s`` (its attempt still counts, so the retry views it as bare
        ground, and ``max_attempts`` still bounds it). Default True; False stands by
        near it until then, the rule before 2026-12-25 (on ``osm-helsinki`` two
        aircraft stood by 120 s beside a pocket their retry mapped in 12 s).
    avoid_radius_m : float
        Nodes within this distance of an aimpoint announced by another aircraft are
        skipped, m (>= 0). Default the commanded separation, 22.86 m (Table 1): two
        aircraft aiming closer than that would crowd each other.
    coverage_goal : float
        Mapping ends once this fraction of the area is observed, in (0, 1].
        Default 1.0: this clause never fires before the node rule does.
    replan_interval_s : float
        Shortest interval between plans, s (> 0), read by the planner's ``due``,
        which MAP asks before each plan. Default 1 / PLAN_RATE_HZ = 1 s (Table 1:
        plan update rate at most 1 Hz). The agent's FSM plans once per
        ``1 / AgentConfig.plan_rate_hz`` (also 1 s), so an interval shorter than that
        is refused (``AgentConfig``); a longer one spaces MAP's plans out.
    """

    view_range_m: float = 45.0
    distance_weight: float = 0.5
    heading_weight_m_per_rad: float = 2.0
    min_node_value_m: float = 2 * MAP_RESOLUTION_M
    give_up_s: float = 45.0
    set_aside_s: float = 120.0
    set_aside_radius_m: float = 4 * MAP_RESOLUTION_M
    max_attempts: int = 3
    early_return: bool = True
    avoid_radius_m: float = SEPARATION_M
    coverage_goal: float = 1.0
    replan_interval_s: float = 1.0 / PLAN_RATE_HZ

    def __post_init__(self) -> None:
        check_shared(self)
        nonnegative(self, "distance_weight", "heading_weight_m_per_rad")
        as_floats(self, "distance_weight", "heading_weight_m_per_rad")


def score_nodes(
    nodes_xy: ArrayLike,
    values_m: ArrayLike,
    position_xy: ArrayLike,
    heading_rad: float,
    *,
    params: AimpointParams,
) -> NDArray[np.float64]:
    """How much each candidate aimpoint is worth to this aircraft now, metres of value.

    ``score = value_m - distance_weight * travel_m - heading_weight_m_per_rad * |turn|``
    with ``travel_m = | |node - position| - view_range_m |``, the flight to the
    nearest point from which the forward sensor views the node (backing off when
    the node is too close), and ``turn`` the yaw change that points the nose at the
    node (0 for a node straight below). Higher is better; the caller breaks ties
    by taking the first maximum, so nodes in :func:`voronoi_nodes` order (deepest
    first) give a deterministic choice.

    Parameters
    ----------
    nodes_xy : ndarray of shape (K, 2), float
        Candidate aimpoints, world (x, y), m.
    values_m : ndarray of shape (K,), float
        Their values, m (node value in cells times the map resolution).
    position_xy : ndarray of shape (2,), float
        The aircraft's (x, y), m.
    heading_rad : float
        The aircraft's yaw, rad, counterclockwise from east.
    params : AimpointParams, keyword-only

    Returns
    -------
    scores : ndarray of shape (K,), float64

    Examples
    --------
    Equal values: the node at the viewing distance beats the one twice as far.

    >>> p = AimpointParams(view_range_m=45.0, distance_weight=0.5, heading_weight_m_per_rad=0.0)
    >>> score_nodes([[45.0, 0.0], [90.0, 0.0]], [9.0, 9.0], [0.0, 0.0], 0.0, params=p)
    array([  9. , -13.5])
    """
    nodes = as_points("nodes_xy", nodes_xy)
    values = np.asarray(values_m, dtype=float).reshape(-1)
    if values.shape[0] != nodes.shape[0]:
        raise ValueError(
            f"values_m must have one value per node: {values.shape[0]} values, "
            f"{nodes.shape[0]} nodes"
        )
    p = as_xy("position_xy", position_xy)
    heading = as_angle("heading_rad", heading_rad)
    delta = nodes - p
    dist = np.hypot(delta[:, 0], delta[:, 1])
    travel = np.abs(dist - params.view_range_m)
    bearing = np.arctan2(delta[:, 1], delta[:, 0])
    turn = np.where(dist > 1e-9, np.abs(wrap_angle(bearing - heading)), 0.0)
    return values - params.distance_weight * travel - params.heading_weight_m_per_rad * turn


def viewing_pose(
    aim_xy: ArrayLike, position_xy: ArrayLike, heading_rad: float, *, view_range_m: float
) -> tuple[NDArray[np.float64], float]:
    """Where to stand, and which way to face, for the forward sensor to see an aimpoint.

    The point ``view_range_m`` short of the aimpoint on the line from the aircraft
    (the nearest such point), facing the aimpoint. An aircraft exactly over the
    aimpoint keeps its heading and backs off along it.

    Parameters
    ----------
    aim_xy, position_xy : ndarray of shape (2,), float
        Aimpoint and aircraft (x, y), m.
    heading_rad : float
        The aircraft's yaw, rad (used only when it is over the aimpoint).
    view_range_m : float, keyword-only
        The sensor's look-ahead on the ground, m (>= 0).

    Returns
    -------
    xy : ndarray of shape (2,), float64
        Viewing position, m.
    yaw_rad : float
        Heading that points the nose at the aimpoint, rad.

    Examples
    --------
    >>> xy, yaw = viewing_pose([100.0, 0.0], [0.0, 0.0], 0.0, view_range_m=45.0)
    >>> xy.tolist(), yaw
    ([55.0, 0.0], 0.0)
    """
    aim = as_xy("aim_xy", aim_xy)
    p = as_xy("position_xy", position_xy)
    heading = as_angle("heading_rad", heading_rad)
    view_range_m = as_number("view_range_m", view_range_m)
    delta = aim - p
    dist = float(np.hypot(*delta))
    if dist > 1e-9:
        u = delta / dist
        yaw = math.atan2(u[1], u[0])
    else:
        u = np.array([math.cos(heading), math.sin(heading)])
        yaw = heading
    return aim - view_range_m * u, yaw
