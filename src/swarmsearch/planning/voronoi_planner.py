"""The paper's mapping planner: Voronoi nodes, aimpoint choice, give-up and end rules.

"Each aircraft in the network selects an aimpoint which balances the competing
objectives of maximizing new area measured with flying the minimum distance"
(Johnson et al. 2013, Mapping Strategy). :class:`MappingPlanner` does that on the
aircraft's own observed mask: the candidates are the Voronoi nodes of the unobserved
space (:mod:`~swarmsearch.planning.voronoi`), their worth is
:func:`~swarmsearch.planning.aimpoint.score_nodes`, and the bookkeeping (places,
set-asides, bounded retries) is :class:`~swarmsearch.planning.places.PlaceBook`'s.
It reads only the aircraft's own map and state: no world, no simulator.
"""

from __future__ import annotations

import numba
import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.aimpoint import AimpointParams, score_nodes
from swarmsearch.planning.base import EndCheck, MappingPlan, PlanInputs
from swarmsearch.planning.places import PlaceBook

__all__ = ["MappingPlanner"]


@numba.njit(cache=True, nogil=True)
def _flood_region(observed, row, col, seen):  # pragma: no cover
    # Cells of the 4-connected unobserved region holding (row, col), marking them in
    # ``seen``, by a scanline flood that touches only that region (much cheaper
    # than labelling the whole grid once the unobserved space has broken into
    # blobs): each seed fills its whole run along the row, and the rows above and
    # below get one seed per unfilled run, so the stack holds runs, not cells.
    if observed[row, col]:
        return 0
    rows, cols = observed.shape
    # A filled run of L cells seeds at most L + 1 runs (both rows), so the seeds ever
    # pushed number under twice the cells; the pages beyond the used ones stay
    # untouched.
    stack = np.empty(2 * rows * cols + 1, dtype=np.int64)
    stack[0] = row * cols + col
    top = 1
    n = 0
    while top > 0:
        top -= 1
        r = stack[top] // cols
        c = stack[top] - r * cols
        if seen[r, c]:
            continue
        lo = c
        while lo > 0 and not observed[r, lo - 1] and not seen[r, lo - 1]:
            lo -= 1
        hi = c
        while hi < cols - 1 and not observed[r, hi + 1] and not seen[r, hi + 1]:
            hi += 1
        for k in range(lo, hi + 1):
            seen[r, k] = True
        n += hi - lo + 1
        for rr in (r - 1, r + 1):
            if rr < 0 or rr >= rows:
                continue
            run = False
            for k in range(lo, hi + 1):
                free = not observed[rr, k] and not seen[rr, k]
                if free and not run:
                    stack[top] = rr * cols + k
                    top += 1
                run = free
    return n


def _region_size(observed: NDArray[np.bool_], row: int, col: int) -> int:
    """Cells in the 4-connected unobserved region of ``observed`` (R, C) holding
    (row, col); 0 if that cell is observed."""
    seen = np.zeros(observed.shape, dtype=np.bool_)
    return int(_flood_region(np.ascontiguousarray(observed), int(row), int(col), seen))


class _Regions:
    """Sizes of the 4-connected unobserved regions of one mask (4-connectivity: the
    fronts of the distance transform grow that way too)."""

    def __init__(self, observed: NDArray[np.bool_]) -> None:
        self._observed = np.ascontiguousarray(observed)
        self._seen: NDArray[np.bool_] | None = None  # the last region flooded
        self._last = 0

    def size_at(self, row: int, col: int) -> int:
        """Cells in the unobserved region holding (row, col); 0 if that cell is observed."""
        row, col = int(row), int(col)
        # A plan asks twice (the current target, the new choice), often in one region.
        if self._seen is not None and self._seen[row, col]:
            return self._last
        self._seen = np.zeros(self._observed.shape, dtype=np.bool_)
        self._last = int(_flood_region(self._observed, row, col, self._seen))
        return self._last


class MappingPlanner(PlaceBook):
    """The own-ship mapping planner: Voronoi nodes, aimpoint choice, give-up and end rules.

    Call :meth:`plan` at most every ``params.replan_interval_s`` (:meth:`due` says
    when) with the aircraft's own observed mask and state.

    Rules, in the order :meth:`plan` applies them:

    1. *Progress on the current target.* A target belongs to a *place*: a disc of
       radius ``set_aside_radius_m`` round the point where it was first chosen
       (fixed). The place's clock runs while it is the target and restarts on
       progress: the target's neighbourhood, the 4-connected unobserved region
       holding the place's node, has fewer cells than ever before (it is being
       mapped, from whichever side), or the aircraft's ``travel_m`` to the
       aimpoint (see :func:`score_nodes`) is at least one cell below its best so
       far (a distant or slow aircraft is on its way). After ``give_up_s``
       without progress the place is set aside for ``set_aside_s``; at its
       ``max_attempts``-th set-aside it is abandoned for good, or before that if the
       caller finds it unviewable (:meth:`~PlaceBook.abandon_set_aside`). A target
       whose disc no longer holds a node has been mapped.
    2. *Eligibility.* Nodes within a set-aside or abandoned place are excluded.
       Nodes within ``avoid_radius_m`` of an aimpoint in ``avoid_xy`` (announced by
       other aircraft) are skipped, unless every eligible node is claimed: then
       this aircraft shares a claimed region rather than idle ("sharing").
    3. *Choice.* The best :func:`score_nodes` among the eligible; a best node in
       the current target's disc keeps the target (and its clock), otherwise it
       joins the nearest open place in range or founds a new one.
    4. *End.* Done, with the reason, when the observed fraction reaches
       ``coverage_goal`` ("coverage"), when no node of value >=
       ``min_node_value_m`` remains ("complete"), or when every remaining node
       lies in an abandoned place ("abandoned"). When every remaining node lies in
       a place only *temporarily* set aside, mapping is not over: with
       ``early_return`` (the default) the place that returns first returns at once
       and rules 2-3 choose again; without it the plan says "waiting", ``done`` is
       False and the aimpoint is the best node of the place that returns first, so
       the aircraft can stand by near it until its set-aside ends.

    Termination: with the map unchanged each call that advances time advances one
    place's clock, and places are finitely many (their fixed anchors are more
    than a radius apart), so within ``places * max_attempts * (give_up_s +
    set_aside_s)`` of simulated time everything is abandoned and the plan is done
    (an early return only shortens a set-aside).
    Progress restarts are bounded whatever the map does: both measures are
    low-water marks of non-negative quantities, each restart lowering one by at
    least a cell.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid; ``observed`` masks passed to :meth:`plan` cover it.
    params : AimpointParams, optional

    Examples
    --------
    >>> grid = GridSpec((0.0, 0.0), 3.048, (10, 10))
    >>> planner = MappingPlanner(grid)
    >>> observed = np.zeros(grid.shape, dtype=bool)
    >>> plan = planner.plan(0.0, observed, (-40.0, 15.0), 0.0)
    >>> plan.reason, plan.done, plan.aimpoint_xy.round(2).tolist()
    ('mapping', False, [13.72, 13.72])
    >>> planner.plan(1.0, np.ones(grid.shape, dtype=bool), (-40.0, 15.0), 0.0).done
    True
    """

    def __init__(self, area_grid: GridSpec, params: AimpointParams | None = None) -> None:
        super().__init__(area_grid, AimpointParams() if params is None else params, AimpointParams)

    def _blocked_by(self, nodes_xy: NDArray[np.float64]) -> NDArray[np.int64]:
        """For each node (K, 2) m, the index of the first set-aside or abandoned place
        whose disc excludes it, -1 where none does (rule 2)."""
        blocked_by = np.full(nodes_xy.shape[0], -1)
        for i, place in enumerate(self._places):
            if place.blocked():
                inside = np.hypot(*(nodes_xy - place.anchor).T) <= self.params.set_aside_radius_m
                blocked_by[inside & (blocked_by < 0)] = i
        return blocked_by

    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        """Rules 1-4 (the class docstring) on one checked call, ``dt`` s after the last."""
        prm = self.params
        t, nodes_xy = query.t, end.nodes_xy
        regions = _Regions(query.mask)
        # Rule 1 runs before the end is reported, so a plan that ends still shows the
        # places as the last clock tick left them.
        j = self._current_target(nodes_xy)
        if j is not None:
            self._advance_clock(t, dt, regions.size_at(end.rows[j], end.cols[j]), query.position)
        self._expire(t)
        k = nodes_xy.shape[0]
        blank = np.full(k, -np.inf)

        def record(aim, done, reason, scores):
            return self._record(
                aim,
                done,
                reason,
                distance=end.distance,
                nodes_xy=nodes_xy,
                values_m=end.values_m,
                scores=scores,
                coverage=end.coverage,
            )

        if end.reason is not None:
            self._current = None
            return record(None, True, end.reason, blank)

        # Rule 2: eligibility.
        raw = score_nodes(nodes_xy, end.values_m, query.position, query.heading, params=prm)
        blocked_by = self._blocked_by(nodes_xy)
        eligible = blocked_by < 0
        if not np.any(eligible) and prm.early_return:
            # Nothing else to do: the place that returns first returns now.
            if self._return_early(np.unique(blocked_by), t):
                blocked_by = self._blocked_by(nodes_xy)
                eligible = blocked_by < 0
        if not np.any(eligible):
            self._current = None
            holders = np.unique(blocked_by)
            first = self._first_back(holders)
            if first is None:
                return record(
                    None,
                    True,
                    f"abandoned: the {k} remaining nodes lie in {holders.size} places given up "
                    f"after {prm.max_attempts} attempts each",
                    blank,
                )
            members = np.flatnonzero(blocked_by == first)
            pick = members[np.argmax(raw[members])]
            until = self._places[first].set_aside_until_s
            return record(
                nodes_xy[pick],
                False,
                f"waiting: every remaining node is set aside; the first place returns "
                f"at t={until:.1f} s",
                blank,
            )
        claimed = np.zeros(k, dtype=bool)
        for a in query.avoid:
            claimed |= np.hypot(*(nodes_xy - a).T) <= prm.avoid_radius_m

        # Rule 3: choice.
        pool = eligible & ~claimed
        reason = "mapping"
        if not np.any(pool):
            pool = eligible
            reason = "sharing: every open node is claimed by another aircraft"
        scores = np.where(pool, raw, -np.inf)
        best = int(np.argmax(scores))
        cell = (int(end.rows[best]), int(end.cols[best]))
        self._take(nodes_xy[best], query.position, lambda: regions.size_at(*cell))
        return record(nodes_xy[best], False, reason, scores)
