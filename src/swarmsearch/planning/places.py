"""The places a planner has targeted: their clocks, set-asides and bounded retries.

A planner that chases goals (the paper's Voronoi nodes, frontier goals) can get stuck
on one it cannot make progress on. :class:`PlaceBook`, a
:class:`~swarmsearch.planning.base.Planner`, holds the one rule both strategies give
up by, so that neither chases a goal forever (REFERENCE.md: explore_lite quitting
with goals left, or RACER livelocking, are what to avoid).

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.base import MappingPlan, Planner, make_plan, readonly

__all__ = ["PlaceBook", "PlaceStatus"]


@dataclass(frozen=True)
class PlaceStatus:
    """A snapshot of one place the planner has targeted (read-only, for logs and plots).

    Attributes
    ----------
    anchor_xy : tuple of float
        Where the place was first targeted, world (x, y), m; fixed for its life.
    attempts : int
        Times it has been set aside.
    set_aside_until_s : float or None
        When its current set-aside expires, s; None when it is not set aside.
    abandoned : bool
        Given up for good (``attempts == max_attempts``, or at once when the agent
        finds that no stand-off can see it), counted as unobservable.
    """

    anchor_xy: tuple[float, float]
    attempts: int
    set_aside_until_s: float | None
    abandoned: bool


@dataclass
class _Place:
    # Mutable bookkeeping behind PlaceStatus, for every planner built on PlaceBook.
    # The anchor never moves, so places are more than one radius apart at creation:
    # a packing bound on their number.
    anchor: NDArray[np.float64]
    aim: NDArray[np.float64]  # the last aimpoint chosen in this place
    region_low_cells: int  # smallest size seen of the unobserved region holding it
    travel_best_m: float  # closest approach to the viewing distance
    stalled_s: float = 0.0
    attempts: int = 0
    set_aside_until_s: float | None = None
    set_aside_at_s: float = -math.inf  # when it was last set aside
    abandoned: bool = False

    def blocked(self) -> bool:
        return self.abandoned or self.set_aside_until_s is not None


class PlaceBook(Planner):
    """A planner that keeps the places it has targeted, their clocks and set-asides.

    The base of :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner` and
    :class:`~swarmsearch.planning.frontier.FrontierPlanner`, which differ in what they
    aim at (Voronoi nodes, frontier goals) but not in how they give up on a place.
    Their ``params`` have ``view_range_m``, ``set_aside_radius_m``, ``give_up_s``,
    ``set_aside_s`` and ``max_attempts`` (:data:`~swarmsearch.planning.base.SHARED_FIELDS`).

    The rules (each planner's docstring states them for its targets): a place is a
    disc of radius ``set_aside_radius_m`` round the point where it was first chosen.
    Its clock runs while it is the target and restarts on progress, a new low of the
    unobserved region holding its target or a closer approach (by a cell) to the
    target's viewing distance; after ``give_up_s`` without progress it is set aside
    for ``set_aside_s``, and abandoned for good at the ``max_attempts``-th time.
    """

    def __init__(self, area_grid: GridSpec, params: object, params_type: type) -> None:
        super().__init__(area_grid, params, params_type)
        self._places: list[_Place] = []
        self._current: int | None = None

    # -- read-only views -----------------------------------------------------------
    @property
    def places(self) -> tuple[PlaceStatus, ...]:
        """Every place targeted so far, in the order they were founded."""
        return tuple(
            PlaceStatus(
                (float(p.anchor[0]), float(p.anchor[1])),
                p.attempts,
                p.set_aside_until_s,
                p.abandoned,
            )
            for p in self._places
        )

    @property
    def current_place(self) -> int | None:
        """Index into :attr:`places` of the current target, or None."""
        return self._current

    @property
    def current_attempts(self) -> int:
        """How often the current target's place was set aside before (0 for a fresh
        place, and when there is no current target)."""
        return 0 if self._current is None else self._places[self._current].attempts

    def abandon_set_aside(self, unviewable: Callable[[NDArray[np.float64]], bool]) -> int:
        """Abandon for good each place now set aside whose last aimpoint is unviewable.

        ``unviewable(aim_xy)`` (world metres, shape (2,)) says whether no stand-off can
        see that point; the caller has the map for it. Such a place would only come back
        to fail again. Returns the number abandoned."""
        n = 0
        for place in self._places:
            if place.set_aside_until_s is not None and unviewable(place.aim):
                place.abandoned = True
                place.set_aside_until_s = None
                n += 1
        return n

    # -- for the subclasses --------------------------------------------------------
    def _record(
        self,
        aim: NDArray[np.float64] | None,
        done: bool,
        reason: str,
        *,
        distance: NDArray[np.int32],
        nodes_xy: NDArray[np.float64],
        values_m: NDArray[np.float64],
        scores: NDArray[np.float64],
        coverage: float,
    ) -> MappingPlan:
        """The plan, with the places set aside now and those abandoned."""
        return make_plan(
            aim,
            done,
            reason,
            distance=distance,
            nodes_xy=nodes_xy,
            node_values_m=values_m,
            scores=scores,
            set_aside_xy=self._anchors(abandoned=False),
            abandoned_xy=self._anchors(abandoned=True),
            coverage=coverage,
        )

    def _anchors(self, *, abandoned: bool) -> NDArray[np.float64]:
        """Anchors (K, 2) of the abandoned places, or of those set aside now."""
        if abandoned:
            pts = [p.anchor for p in self._places if p.abandoned]
        else:
            pts = [p.anchor for p in self._places if p.set_aside_until_s is not None]
        return readonly(np.array(pts, dtype=float).reshape(-1, 2))

    def _expire(self, t: float) -> bool:
        """End the set-asides due by ``t`` (s); returns whether any ended."""
        changed = False
        for place in self._places:
            if place.set_aside_until_s is not None and place.set_aside_until_s <= t:
                place.set_aside_until_s = None
                changed = True
        return changed

    def _return_early(self, holders: NDArray[np.int64], t: float) -> bool:
        """``early_return``: nothing else is eligible, so of the places indexed by
        ``holders`` (-1 for none) the set-aside one that returns first returns now.

        Only a place set aside before ``t`` (s): one set aside by this very plan first
        meets the caller's unviewable check (:meth:`abandon_set_aside`, run before the
        next plan), so a place no stand-off can see is abandoned, not chased again.
        Its attempts stand, so ``max_attempts`` still bounds the retries (termination
        holds with ``set_aside_s`` taken as 0 in the bound). Returns whether one did."""
        ready = [int(i) for i in holders if i >= 0 and self._places[i].set_aside_at_s < t]
        first = self._first_back(np.array(ready, dtype=np.int64))
        if first is None:
            return False
        self._places[first].set_aside_until_s = None
        return True

    def _first_back(self, holders: NDArray[np.int64]) -> int | None:
        """Of the places indexed by ``holders`` (-1 for none), the set-aside one that
        returns first (ties to the lower index); None when all are abandoned."""
        waiting = [int(i) for i in holders if i >= 0 and not self._places[i].abandoned]
        if not waiting:
            return None
        return min(waiting, key=lambda i: (self._places[i].set_aside_until_s, i))

    def _travel(self, aim: NDArray[np.float64], position: NDArray[np.float64]) -> float:
        """Flight from ``position`` to the viewing distance of ``aim``, m."""
        return abs(float(np.hypot(*(aim - position))) - self.params.view_range_m)

    def _current_target(self, targets_xy: NDArray[np.float64]) -> int | None:
        """Index of the target (row of ``targets_xy``, (K, 2) m) the current place chases
        now: the one in its disc nearest to where it was last aimed. None when there is
        no current place, or its disc holds no target any more (it has been mapped, and
        it stops being current)."""
        if self._current is None:
            return None
        place = self._places[self._current]
        radius = self.params.set_aside_radius_m
        near = np.flatnonzero(np.hypot(*(targets_xy - place.anchor).T) <= radius)
        if near.size == 0:
            self._current = None
            return None
        return int(near[np.argmin(np.hypot(*(targets_xy[near] - place.aim).T))])

    def _advance_clock(
        self, t: float, dt: float, region_cells: int, position: NDArray[np.float64]
    ) -> bool:
        """Run the current place's clock by ``dt`` (s), restarting it on progress.

        ``region_cells`` is the size of the unobserved region holding its target now.
        Returns whether the place was set aside or abandoned just now (it then stops
        being current)."""
        assert self._current is not None
        prm = self.params
        place = self._places[self._current]
        travel = self._travel(place.aim, position)
        progressed = False
        # Both measures are low-water marks, so progress restarts are finitely many.
        if region_cells < place.region_low_cells:
            place.region_low_cells = region_cells
            progressed = True
        if travel <= place.travel_best_m - self.grid.resolution:
            place.travel_best_m = travel
            progressed = True
        place.stalled_s = 0.0 if progressed else place.stalled_s + dt
        if place.stalled_s < prm.give_up_s:
            return False
        place.attempts += 1
        place.stalled_s = 0.0
        if place.attempts >= prm.max_attempts:
            place.abandoned = True
            place.set_aside_until_s = None
        else:
            place.set_aside_until_s = t + prm.set_aside_s
            place.set_aside_at_s = t
        self._current = None
        return True

    def _take(
        self,
        xy: NDArray[np.float64],
        position: NDArray[np.float64],
        region_cells: Callable[[], int],
    ) -> None:
        """Make the target chosen at ``xy`` (m) current: in the current place if its disc
        holds it, else in the nearest open place in range, else in a new place anchored
        there. ``region_cells()`` is the size of the unobserved region holding it (asked
        only for a new place)."""
        i = self._matching_place(xy)
        if i is None:
            self._places.append(
                _Place(
                    anchor=xy.copy(),
                    aim=xy.copy(),
                    region_low_cells=region_cells(),
                    travel_best_m=self._travel(xy, position),
                )
            )
            i = len(self._places) - 1
        self._current = i
        self._places[i].aim = xy.copy()

    def _matching_place(self, xy: NDArray[np.float64]) -> int | None:
        """The place a chosen target at ``xy`` (m) belongs to: the current one if its
        disc holds it, else the nearest open place in range; None if there is none."""
        radius = self.params.set_aside_radius_m
        if self._current is not None:
            if np.hypot(*(xy - self._places[self._current].anchor)) <= radius:
                return self._current
        best, best_d = None, math.inf
        for i, place in enumerate(self._places):
            if place.blocked():
                continue
            d = float(np.hypot(*(xy - place.anchor)))
            if d <= radius and d < best_d:
                best, best_d = i, d
        return best
