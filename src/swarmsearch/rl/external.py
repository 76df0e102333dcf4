"""A mapping strategy whose aimpoint is set from outside: what the RL environment drives.

:class:`ExternalStrategy` is a :class:`~swarmsearch.planning.base.Planner` like the
built-in strategies (the same input checks and the same end rule, so that mapping ends
when the built-ins' would), but it does not choose: it aims at :attr:`target`, set by
the caller before each plan tick. It imports nothing of the simulation.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.base import EndCheck, MappingPlan, PlanInputs, Planner, make_plan

__all__ = ["ExternalStrategy"]


class ExternalStrategy(Planner):
    """Aim where the caller says; end by the shared end rule.

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid.
    params : AimpointParams
        The shared parameters (the end rule and the plan interval).

    Attributes
    ----------
    target : ndarray of shape (2,) or None
        The next aimpoint, world (x, y), m; clipped into the area at the plan. None
        (before the first :meth:`set_target`): the point below the aircraft.
    plans : int
        How many plans were made (the env's tests count them).
    """

    def __init__(self, area_grid: GridSpec, params: AimpointParams) -> None:
        super().__init__(area_grid, params, AimpointParams)
        self.target: NDArray[np.float64] | None = None
        self.plans = 0
        # The area's cell centres bound the aimpoint (the contract: inside the grid).
        lo = np.asarray(area_grid.origin, dtype=float) + 0.5 * area_grid.resolution
        self._lo = lo
        self._hi = lo + (np.asarray(area_grid.shape[::-1], dtype=float) - 1) * area_grid.resolution

    @property
    def current_attempts(self) -> int:
        """Always 0: the caller's targets are never retried places."""
        return 0

    def abandon_set_aside(self, unviewable: Callable[[NDArray[np.float64]], bool]) -> int:
        """Nothing is set aside: 0."""
        return 0

    def set_target(self, xy: ArrayLike) -> None:
        """Aim at ``xy`` (2,), m, from the next plan on (outside the area: clipped)."""
        p = np.asarray(xy, dtype=float).reshape(-1)
        if p.shape != (2,) or not np.all(np.isfinite(p)):
            raise ValueError(f"target must be a finite (x, y) pair in metres, got {xy!r}")
        self.target = p

    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        self.plans += 1
        n = len(end.values_m)
        common = {
            "distance": end.distance,
            "nodes_xy": end.nodes_xy,
            "node_values_m": end.values_m,
            "scores": np.zeros(n),
            "set_aside_xy": np.zeros((0, 2)),
            "abandoned_xy": np.zeros((0, 2)),
            "coverage": end.coverage,
        }
        if end.reason is not None:
            return make_plan(None, True, end.reason, **common)
        aim = query.position if self.target is None else self.target
        aim = np.clip(aim, self._lo, self._hi)
        return make_plan(aim, False, "mapping: aimpoint set from outside", **common)
