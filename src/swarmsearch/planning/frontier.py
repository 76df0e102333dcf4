"""Nearest-frontier exploration (Yamauchi 1997; ROS explore_lite), a mapping baseline.

A *frontier* is the boundary between known and unknown space; Yamauchi's robot
drives to the nearest one until none is left. ROS explore_lite (m-explore) clusters
frontier cells, scores each cluster ``potential_scale * distance - gain_scale *
size`` (lower is better), drives to the best, and blacklists a goal on which it
made no progress for ``progress_timeout`` (30 s). This module is that loop on the
aircraft's observed mask:

- :func:`frontier_cells`: unobserved cells 4-adjacent to an observed cell (an
  explore_lite frontier cell is an unknown cell with a free 4-neighbour);
- :func:`frontier_clusters`: their 8-connected clusters (explore_lite grows
  frontiers over the 8-neighbourhood), each with a goal cell: the cluster's cell
  nearest its centroid, so the goal lies on the frontier (explore_lite's centroid
  may fall in known space, inside a curved frontier);
- :func:`score_frontiers`: the explore_lite score, negated so that higher is
  better as in :func:`~swarmsearch.planning.aimpoint.score_nodes`;
- :class:`FrontierPlanner`: the stateful loop with bounded blacklisting and the
  paper planner's end rule.

Choices where an aircraft with a forward sensor differs from a ground robot:

- *Distance* is the flight to the point from which the sensor views the goal,
  ``| |goal - p| - view_range_m |`` in metres (a goal right below the aircraft is
  not free: it must back off), not explore_lite's distance to the nearest
  frontier cell.
- *Size* is the cluster's cell count. explore_lite's code defaults (1e-3 per
  metre, 1.0 per metre of frontier) make distance irrelevant; its shipped
  launch files use 3.0 and 1.0, i.e. a metre of flight against a metre of frontier
  times three, about one 3.048 m cell (Table 1). Our defaults, 1.0 per metre and
  1.0 per cell, are that ratio in our units: near and large frontiers win, and one
  more cell of frontier is worth one more metre of flight.
- *Where the frontier is at the start.* Yamauchi's robot starts inside its map; an
  aircraft usually starts outside the search area with nothing observed, so there
  is no frontier. Then the area's border cells are the frontier, each a candidate
  of size 1, scored as any goal: an aircraft more than ``view_range_m`` away
  enters the area where it is nearest (outside the area is "known" in the sense
  that nothing there needs mapping, the view the Voronoi distance takes of the
  border). Clustering the border ring instead would send the aircraft to the
  middle of a long side, wherever it starts.
- *Frontiers that cannot matter* are dropped: those of unobserved regions (4-
  connected) whose deepest cell is shallower than ``min_node_value_m``, the
  slivers the end rule ignores. explore_lite's ``min_frontier_size`` (0.5 m)
  is below one cell here, so no size filter is needed.
- *Blacklisting is bounded both ways.* explore_lite blacklists for good, and users
  report it quitting with goals left (REFERENCE.md, m-explore #6); here a goal's
  place is set aside for ``set_aside_s`` and only abandoned at its
  ``max_attempts``-th give-up, as in
  :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`.
- *Several aircraft* (explore_lite has no sharing, m-explore-ros2 #39): clusters
  whose goal lies within ``avoid_radius_m`` of an aimpoint announced by another
  aircraft are skipped while others are open.

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.paper import MAP_RESOLUTION_M, PLAN_RATE_HZ, SEPARATION_M
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.base import (
    EndCheck,
    MappingPlan,
    PlanInputs,
    as_floats,
    as_points,
    as_xy,
    check_shared,
    shared_fields,
)
from swarmsearch.planning.places import PlaceBook
from swarmsearch.validate import nonnegative

__all__ = [
    "FrontierParams",
    "FrontierPlanner",
    "frontier_cells",
    "frontier_clusters",
    "score_frontiers",
]

_EIGHT = np.ones((3, 3), dtype=bool)


@dataclass(frozen=True)
class FrontierParams:
    """Tuning of nearest-frontier exploration.

    Attributes
    ----------
    view_range_m : float
        Horizontal distance ahead at which the sensor sees the ground, m (>= 0);
        as :attr:`AimpointParams.view_range_m` (the caller passes its sensor's).
    potential_scale : float
        Cost of one metre of flight to a goal's viewing point (>= 0). Default 1.0
        (see the module docstring: explore_lite's launch-file ratio in our units).
    gain_scale : float
        Worth of one frontier cell of the goal's cluster (>= 0). Default 1.0.
    give_up_s : float
        A goal chased this long without progress is set aside, s (> 0): explore_lite's
        ``progress_timeout``, default 30 s as there. Progress is the unobserved
        region holding the goal shrinking to a new low, or the aircraft getting a
        cell closer to the goal's viewing distance than ever.
    set_aside_s : float
        How long a set-aside place is excluded, s (>= 0). Default 120 s, as the
        paper planner.
    set_aside_radius_m : float
        Radius of a goal's *place*, m (> 0): goals this close to its anchor are the
        same goal (a frontier moves as it is mapped), and a set-aside place
        excludes them. Default 4 map cells = 12.19 m, as the paper planner.
    max_attempts : int
        Set-asides of one place before it is abandoned for good (>= 1). Default 3.
    early_return : bool
        With all the frontier set aside, the place that returns first returns at
        once, as :attr:`AimpointParams.early_return`. Default True.
    avoid_radius_m : float
        Clusters whose goal lies within this distance of an aimpoint announced by
        another aircraft are skipped, m (>= 0). Default the commanded separation,
        22.86 m (Table 1).
    min_node_value_m : float
        The end rule's depth, m (> 0), as :attr:`AimpointParams.min_node_value_m`;
        also the depth below which a region's frontiers are dropped. Default 6.096 m
        (two 10 ft cells).
    coverage_goal : float
        Mapping ends once this fraction of the area is observed, in (0, 1]. Default 1.0.
    replan_interval_s : float
        Shortest interval between plans, s (> 0). Default 1 s (Table 1: <= 1 Hz).
    """

    view_range_m: float = 45.0
    potential_scale: float = 1.0
    gain_scale: float = 1.0
    give_up_s: float = 30.0
    set_aside_s: float = 120.0
    set_aside_radius_m: float = 4 * MAP_RESOLUTION_M
    max_attempts: int = 3
    early_return: bool = True
    avoid_radius_m: float = SEPARATION_M
    min_node_value_m: float = 2 * MAP_RESOLUTION_M
    coverage_goal: float = 1.0
    replan_interval_s: float = 1.0 / PLAN_RATE_HZ

    def __post_init__(self) -> None:
        check_shared(self)
        nonnegative(self, "potential_scale", "gain_scale")
        as_floats(self, "potential_scale", "gain_scale")

    @classmethod
    def from_aimpoint(cls, params: AimpointParams, **overrides: float) -> FrontierParams:
        """The fields every strategy shares taken from the paper planner's parameters.

        >>> FrontierParams.from_aimpoint(AimpointParams(view_range_m=41.0)).view_range_m
        41.0
        """
        return cls(**{**shared_fields(params), **overrides})


def _as_mask(observed: ArrayLike) -> NDArray[np.bool_]:
    mask = np.asarray(observed)
    if mask.ndim != 2 or mask.dtype != np.bool_:
        raise ValueError(f"observed must be a 2D bool array, got {mask.dtype} {mask.shape}")
    return mask


def frontier_cells(observed: ArrayLike) -> NDArray[np.bool_]:
    """Frontier cells: unobserved cells with an observed cell among their 4 neighbours.

    Parameters
    ----------
    observed : ndarray of shape (R, C), dtype bool
        True where the cell has been observed.

    Returns
    -------
    frontier : ndarray of shape (R, C), dtype bool
        Empty when nothing (or everything) is observed; the outside of the array
        is not observed.

    Examples
    --------
    >>> observed = np.zeros((3, 4), dtype=bool)
    >>> observed[1, 1] = True
    >>> frontier_cells(observed).astype(int)
    array([[0, 1, 0, 0],
           [1, 0, 1, 0],
           [0, 1, 0, 0]])
    """
    mask = _as_mask(observed)
    p = np.pad(mask, 1, mode="constant", constant_values=False)
    touches = p[:-2, 1:-1] | p[2:, 1:-1] | p[1:-1, :-2] | p[1:-1, 2:]
    return touches & ~mask


def frontier_clusters(
    frontier: ArrayLike,
) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int32]]:
    """8-connected clusters of frontier cells, each with its goal cell and size.

    The goal is the cluster's cell nearest the cluster's centroid (ties to the
    lower row, then column), so it lies on the frontier even when the frontier
    curves round known space.

    Parameters
    ----------
    frontier : ndarray of shape (R, C), dtype bool
        Frontier cells, as from :func:`frontier_cells`.

    Returns
    -------
    rows, cols : ndarray of shape (K,), dtype int64
        Goal cell of each cluster, in label order (raster order of each
        cluster's first cell).
    sizes : ndarray of shape (K,), dtype int64
        Cells in each cluster.
    labels : ndarray of shape (R, C), dtype int32
        0 off the frontier, ``k + 1`` on cluster ``k``.

    Examples
    --------
    Two clusters: an L of four cells and a lone cell.

    >>> f = np.zeros((4, 5), dtype=bool)
    >>> f[0, 0:3] = True; f[1, 0] = True; f[3, 4] = True
    >>> rows, cols, sizes, labels = frontier_clusters(f)
    >>> rows.tolist(), cols.tolist(), sizes.tolist()
    ([0, 3], [1, 4], [4, 1])
    """
    f = _as_mask(frontier)
    labels, n = ndimage.label(f, structure=_EIGHT)
    labels = labels.astype(np.int32, copy=False)
    empty = np.zeros(0, dtype=np.int64)
    if n == 0:
        return empty, empty.copy(), empty.copy(), labels
    r, c = np.nonzero(labels)
    lab = labels[r, c].astype(np.int64)
    sizes = np.bincount(lab, minlength=n + 1)[1:]
    mean_r = np.bincount(lab, weights=r, minlength=n + 1)[1:] / sizes
    mean_c = np.bincount(lab, weights=c, minlength=n + 1)[1:] / sizes
    d2 = (r - mean_r[lab - 1]) ** 2 + (c - mean_c[lab - 1]) ** 2
    order = np.lexsort((c, r, d2, lab))
    first = order[np.r_[True, lab[order][1:] != lab[order][:-1]]]
    return r[first].astype(np.int64), c[first].astype(np.int64), sizes.astype(np.int64), labels


def score_frontiers(
    goals_xy: ArrayLike,
    sizes: ArrayLike,
    position_xy: ArrayLike,
    *,
    view_range_m: float,
    potential_scale: float,
    gain_scale: float,
) -> NDArray[np.float64]:
    """explore_lite's frontier score, negated so that higher is better.

    ``score = gain_scale * size - potential_scale * | |goal - p| - view_range_m |``:
    the second term is the flight to the nearest point from which the forward
    sensor views the goal (see the module docstring).

    Parameters
    ----------
    goals_xy : ndarray of shape (K, 2), float
        Goal of each cluster, world (x, y), m.
    sizes : ndarray of shape (K,)
        Cells in each cluster.
    position_xy : ndarray of shape (2,), float
        The aircraft's (x, y), m.
    view_range_m, potential_scale, gain_scale : float, keyword-only
        See :class:`FrontierParams`.

    Returns
    -------
    scores : ndarray of shape (K,), float64

    Examples
    --------
    Equal sizes: the goal at the viewing distance beats the one 100 m farther.

    >>> score_frontiers([[45.0, 0.0], [145.0, 0.0]], [10, 10], [0.0, 0.0],
    ...                 view_range_m=45.0, potential_scale=1.0, gain_scale=1.0)
    array([ 10., -90.])
    """
    goals = as_points("goals_xy", goals_xy)
    size = np.asarray(sizes, dtype=float).reshape(-1)
    if size.shape[0] != goals.shape[0]:
        raise ValueError(
            f"sizes must have one value per goal: {size.shape[0]} sizes, {goals.shape[0]} goals"
        )
    p = as_xy("position_xy", position_xy)
    travel = np.abs(np.hypot(*(goals - p).T) - view_range_m)
    return gain_scale * size - potential_scale * travel


class FrontierPlanner(PlaceBook):
    """Nearest-frontier exploration with bounded blacklisting and the paper's end rule.

    Each :meth:`plan`:

    1. *End.* Done when no unobserved region holds a Voronoi node of value >=
       ``min_node_value_m`` ("complete") or the observed fraction reaches
       ``coverage_goal`` ("coverage"): the rule of
       :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`.
    2. *Candidates.* The frontier cells of regions at least ``min_node_value_m``
       deep (with nothing observed, the area's border cells: module docstring),
       less those within a set-aside or abandoned place, clustered
       (:func:`frontier_clusters`); each cluster's goal is a candidate. Removing
       blocked cells *before* clustering matters: a goal explore_lite cannot
       reach blacklists its whole frontier with it (users see it stop with the
       map half done, m-explore #33, #36), while here the rest of that frontier
       gets goals of its own. Every region that keeps mapping from ending has a
       frontier, so candidates run out only when all of it is blocked.
    3. *Progress on the current goal* (explore_lite's progress timeout): the goal
       belongs to a place (a disc of radius ``set_aside_radius_m`` round where it
       was first chosen). Its clock restarts when the 4-connected unobserved region
       holding the goal reaches a new low, or the aircraft a new closest approach
       (by a cell) to the goal's viewing distance; after ``give_up_s`` without
       either the place is set aside for ``set_aside_s``, and at the
       ``max_attempts``-th time abandoned. A place whose disc holds no goal any
       more has been mapped.
    4. *Choice.* The best :func:`score_frontiers` among the candidates away from
       other aircraft's announced aimpoints; if all are claimed, the best claimed
       one ("sharing"). With no candidate the set-aside place that returns first
       returns at once (``early_return``, the default) and is chosen from again;
       without ``early_return`` the plan is "waiting" for it (aimpoint: its
       frontier cell nearest its anchor). When every blocked place is abandoned,
       mapping is over ("abandoned").

    Termination: as for :class:`MappingPlanner`, places are finitely many (fixed
    anchors more than a radius apart), each is given up at most ``max_attempts``
    times, and progress restarts lower a non-negative low-water mark by at least a
    cell each, so a map that stops changing ends within
    ``places * max_attempts * (give_up_s + set_aside_s)`` of simulated time.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid; the ``observed`` masks passed to :meth:`plan` cover it.
    params : FrontierParams, optional

    Examples
    --------
    The west half observed: one frontier, the column east of it; the goal is its
    middle cell (of the two middle ones, the lower row).

    >>> grid = GridSpec((0.0, 0.0), 3.0, (10, 10))
    >>> observed = np.zeros(grid.shape, dtype=bool); observed[:, :5] = True
    >>> plan = FrontierPlanner(grid).plan(0.0, observed, (-30.0, 15.0), 0.0)
    >>> plan.reason, plan.aimpoint_xy.tolist(), plan.node_values_m.tolist()
    ('mapping', [16.5, 13.5], [30.0])
    """

    def __init__(self, area_grid: GridSpec, params: FrontierParams | None = None) -> None:
        super().__init__(area_grid, FrontierParams() if params is None else params, FrontierParams)
        self._border = np.zeros(area_grid.shape, dtype=bool)
        self._border[[0, -1], :] = True
        self._border[:, [0, -1]] = True
        self._x, self._y = area_grid.cell_centers()

    # -- helpers ---------------------------------------------------------------
    def _frontier(
        self, mask: NDArray[np.bool_], distance: NDArray[np.int32]
    ) -> tuple[NDArray[np.bool_], bool, NDArray[np.int32], NDArray[np.int64]]:
        """Rule 2's frontier cells, whether they are single candidates (the border
        case), and the 4-connected unobserved regions with their sizes (cells)."""
        regions, n = ndimage.label(~mask)  # default structure: 4-connectivity
        region_cells = np.bincount(regions.ravel(), minlength=n + 1).astype(np.int64)
        if not np.any(mask):
            return self._border, True, regions, region_cells
        deepest = ndimage.maximum(distance, regions, index=np.arange(1, n + 1))
        keep = np.r_[False, np.asarray(deepest) >= self.min_node_value_cells]
        return frontier_cells(mask) & keep[regions], False, regions, region_cells

    def _blocked(self) -> NDArray[np.int64]:
        """Per cell, the first set-aside or abandoned place whose disc holds its centre, or -1."""
        out = np.full(self.grid.shape, -1, dtype=np.int64)
        r2 = self.params.set_aside_radius_m**2
        for i, place in enumerate(self._places):
            if place.blocked():
                inside = (self._x - place.anchor[0]) ** 2 + (self._y - place.anchor[1]) ** 2 <= r2
                out[inside & (out < 0)] = i
        return out

    def _goals(
        self,
        frontier: NDArray[np.bool_],
        single: bool,
        regions: NDArray[np.int32],
        region_cells: NDArray[np.int64],
    ) -> tuple[NDArray[np.float64], NDArray[np.int64], NDArray[np.int64], NDArray[np.int64]]:
        """Goals (K, 2) m of the frontier outside blocked places, cluster sizes (cells),
        the size of each goal's unobserved region (cells), and the blocked-place map."""
        blocked = self._blocked()
        open_ = frontier & (blocked < 0)
        if single:
            rows, cols = np.nonzero(open_)
            sizes = np.ones(rows.shape[0], dtype=np.int64)
        else:
            rows, cols, sizes, _ = frontier_clusters(open_)
        goals_xy = self.grid.cell_to_world(rows, cols).reshape(-1, 2)
        return goals_xy, sizes, region_cells[regions[rows, cols]], blocked

    # -- the choice -----------------------------------------------------------------
    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        """Rules 1-4 (the class docstring) on one checked call, ``dt`` s after the last.

        The plan's ``nodes_xy`` are the cluster goals, ``node_values_m`` the clusters'
        sizes in metres (cells times the resolution), ``scores`` their
        :func:`score_frontiers` (-inf for goals claimed by another aircraft while
        others are open); ``aimpoint_xy`` is the goal of the first maximum. The
        heading is checked but unused (explore_lite's default ``orientation_scale``
        is 0).
        """
        prm = self.params
        t, position = query.t, query.position

        def record(aim, done, reason, goals_xy, sizes, scores):
            return self._record(
                aim,
                done,
                reason,
                distance=end.distance,
                nodes_xy=goals_xy,
                values_m=sizes.astype(float) * self.grid.resolution,
                scores=scores,
                coverage=end.coverage,
            )

        if end.reason is not None:  # rule 1
            self._current = None
            no_goals = np.zeros((0, 2)), np.zeros(0, dtype=np.int64)
            return record(None, True, end.reason, *no_goals, np.zeros(0))

        # Rules 2 and 3: candidates, then the current goal's clock.
        frontier, single, regions, region_cells = self._frontier(query.mask, end.distance)
        goals_xy, sizes, goal_regions, blocked = self._goals(
            frontier, single, regions, region_cells
        )
        j = self._current_target(goals_xy)
        changed = j is not None and self._advance_clock(t, dt, int(goal_regions[j]), position)
        changed = self._expire(t) or changed
        if changed:  # the blocked discs moved: the open frontier and its clusters too
            goals_xy, sizes, goal_regions, blocked = self._goals(
                frontier, single, regions, region_cells
            )
        k = goals_xy.shape[0]
        if k == 0 and prm.early_return:
            # Nothing else to do: the place that returns first returns now.
            if self._return_early(np.unique(blocked[frontier]), t):
                goals_xy, sizes, goal_regions, blocked = self._goals(
                    frontier, single, regions, region_cells
                )
                k = goals_xy.shape[0]

        if k == 0:
            # Every frontier cell lies in a blocked place (rule 4).
            self._current = None
            holders = np.unique(blocked[frontier])
            first = self._first_back(holders)
            if first is None:
                return record(
                    None,
                    True,
                    f"abandoned: the remaining frontier lies in {holders.size} places given up "
                    f"after {prm.max_attempts} attempts each",
                    goals_xy,
                    sizes,
                    np.zeros(0),
                )
            place = self._places[first]
            rows, cols = np.nonzero(frontier & (blocked == first))
            cells = self.grid.cell_to_world(rows, cols).reshape(-1, 2)
            pick = cells[np.argmin(np.hypot(*(cells - place.anchor).T))]
            return record(
                pick,
                False,
                f"waiting: all the frontier is set aside; the first place returns "
                f"at t={place.set_aside_until_s:.1f} s",
                goals_xy,
                sizes,
                np.zeros(0),
            )

        # Rule 4: choice.
        raw = score_frontiers(
            goals_xy,
            sizes,
            position,
            view_range_m=prm.view_range_m,
            potential_scale=prm.potential_scale,
            gain_scale=prm.gain_scale,
        )
        claimed = np.zeros(k, dtype=bool)
        for a in query.avoid:
            claimed |= np.hypot(*(goals_xy - a).T) <= prm.avoid_radius_m
        pool = ~claimed
        reason = "mapping"
        if not np.any(pool):
            pool = np.ones(k, dtype=bool)
            reason = "sharing: every frontier is claimed by another aircraft"
        scores = np.where(pool, raw, -np.inf)
        best = int(np.argmax(scores))
        self._take(goals_xy[best], position, lambda: int(goal_regions[best]))
        return record(goals_xy[best], False, reason, goals_xy, sizes, scores)
