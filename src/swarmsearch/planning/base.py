"""What every mapping planner is built on: its inputs, its end rule, its places, its record.

The three mapping strategies (:mod:`~swarmsearch.planning.strategies`) differ only in
how they choose the next aimpoint. Everything else lives here, once:

- :func:`check_plan_inputs`: the checks on one call's arguments (time, the observed
  mask, the aircraft's state, other aircraft's aimpoints), with the messages the
  strategy contract promises;
- :func:`end_rule`: the paper planner's end rule on one mask, which every strategy
  applies so that mapping times compare ("complete", "coverage");
- :class:`MappingPlan`: the answer of every planner, made read-only by
  :func:`make_plan`;
- :class:`Planner`: the base class, whose :meth:`Planner.plan` reads *check -> end
  rule -> choose*; a planner implements only the choice, :meth:`Planner._choose`;
- :data:`SHARED_FIELDS` and :func:`check_shared`: the parameters every strategy
  shares and their validation (:class:`~swarmsearch.errors.ParameterError`).

Nothing here reads the world or the simulator.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.incremental import IncrementalEnd
from swarmsearch.planning.voronoi import unobserved_distance, voronoi_nodes
from swarmsearch.validate import fail, flag, nonnegative, positive, whole

__all__ = [
    "SHARED_FIELDS",
    "EndCheck",
    "MappingPlan",
    "PlanInputs",
    "Planner",
    "as_angle",
    "as_floats",
    "as_number",
    "as_points",
    "as_xy",
    "check_plan_inputs",
    "check_shared",
    "end_rule",
    "make_plan",
    "readonly",
    "shared_fields",
    "team_position",
]

# -- argument checks (a wrong argument is a bug in the caller: plain ValueError) -------


def as_xy(name: str, xy: ArrayLike) -> NDArray[np.float64]:
    """``xy`` as a finite (2,) float array, or ValueError naming ``name``."""
    p = np.asarray(xy, dtype=float)
    if p.shape != (2,) or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be a finite (x, y) pair in metres, got {xy!r}")
    return p


def as_points(name: str, xy: ArrayLike) -> NDArray[np.float64]:
    """``xy`` as finite points (M, 2) float (``(0, 2)`` when empty), or ValueError."""
    p = np.asarray(xy, dtype=float)
    if p.size == 0:
        return np.zeros((0, 2))
    if p.ndim != 2 or p.shape[1] != 2 or not np.all(np.isfinite(p)):
        raise ValueError(f"{name} must be finite points of shape (M, 2), got shape {p.shape}")
    return p


def as_angle(name: str, value: float) -> float:
    """``value`` as a finite float (radians), or ValueError naming ``name``."""
    v = float(value)
    if not math.isfinite(v):
        raise ValueError(f"{name} must be a finite angle in radians, got {value!r}")
    return v


def as_number(name: str, value: float, *, strict: bool = False) -> float:
    """``value`` as a finite float >= 0 (> 0 when ``strict``), or ValueError naming it."""
    ok = isinstance(value, int | float | np.integer | np.floating) and not isinstance(value, bool)
    if ok:
        value = float(value)
        ok = math.isfinite(value) and (value > 0 if strict else value >= 0)
    if not ok:
        rel = ">" if strict else ">="
        raise ValueError(f"{name} must be a finite number {rel} 0, got {value!r}")
    return value


def team_position(
    index: int, count: int, *, names: tuple[str, str] = ("aircraft_index", "n_aircraft")
) -> tuple[int, int]:
    """``0 <= index < count`` as ints, or ValueError naming the arguments."""

    def is_int(v: object) -> bool:
        return isinstance(v, int | np.integer) and not isinstance(v, bool)

    if not is_int(count) or count < 1:
        raise ValueError(f"{names[1]} must be an int >= 1, got {count!r}")
    if not is_int(index) or not 0 <= index < count:
        raise ValueError(f"{names[0]} must be an int in [0, {count - 1}], got {index!r}")
    return int(index), int(count)


@dataclass(frozen=True)
class PlanInputs:
    """One call's arguments, checked (see :func:`check_plan_inputs`).

    Attributes
    ----------
    t : float
        Time, s.
    mask : ndarray of shape (R, C), dtype bool
        The aircraft's observed mask over the area grid.
    position : ndarray of shape (2,), float64
        The aircraft's (x, y), m.
    heading : float
        Its yaw, rad, counterclockwise from east.
    avoid : ndarray of shape (M, 2), float64
        Aimpoints announced by other aircraft, m.
    """

    t: float
    mask: NDArray[np.bool_]
    position: NDArray[np.float64]
    heading: float
    avoid: NDArray[np.float64]


def check_plan_inputs(
    grid: GridSpec,
    last_t: float | None,
    t: float,
    observed: ArrayLike,
    position_xy: ArrayLike,
    heading_rad: float,
    avoid_xy: ArrayLike,
) -> PlanInputs:
    """The checks every planner's :meth:`~Planner.plan` makes, as :class:`PlanInputs`.

    ``t`` must be finite and not below ``last_t`` (the previous plan's time, None
    before the first); ``observed`` a bool array of ``grid``'s shape. Each failure is
    a ValueError naming the argument.
    """
    t = float(t)
    if not math.isfinite(t):
        raise ValueError(f"t must be a finite time in seconds, got {t!r}")
    if last_t is not None and t < last_t:
        raise ValueError(f"t must not decrease: got {t} after {last_t}")
    mask = np.asarray(observed)
    if mask.shape != grid.shape or mask.dtype != np.bool_:
        raise ValueError(
            f"observed must be a bool array of the area grid's shape {grid.shape}, "
            f"got {mask.dtype} {mask.shape}"
        )
    return PlanInputs(
        t,
        mask,
        as_xy("position_xy", position_xy),
        as_angle("heading_rad", heading_rad),
        as_points("avoid_xy", avoid_xy),
    )


# -- the end rule ----------------------------------------------------------------------


def depth_cells(depth_m: float, resolution_m: float) -> int:
    """The end rule's node depth ``depth_m`` in whole cells of a map of ``resolution_m``.

    The distance transform counts whole cells, so the depth is taken as the nearest
    whole number of cells (halves up, at least one): the default 6.096 m is two cells
    of the paper's 10 ft, four of 5 ft, and still two of a 3 m test grid.

    >>> depth_cells(6.096, 3.048), depth_cells(6.096, 1.524), depth_cells(6.096, 3.0)
    (2, 4, 2)
    >>> depth_cells(6.096, 2.0), depth_cells(1.0, 3.048)
    (3, 1)
    """
    return max(1, math.floor(depth_m / resolution_m + 0.5))


@dataclass(frozen=True)
class EndCheck:
    """The paper planner's end rule on one mask, with what it computed on the way.

    Attributes
    ----------
    distance : ndarray of shape (R, C), int32
        :func:`~swarmsearch.planning.voronoi.unobserved_distance` of the mask, cells.
    rows, cols : ndarray of shape (K,), int64
        Cells of the Voronoi nodes of value >= ``min_node_value_cells``, deepest first.
    nodes_xy : ndarray of shape (K, 2), float64
        Their centres, m.
    values_m : ndarray of shape (K,), float64
        Their values, m (cells times the resolution).
    coverage : float
        Observed fraction of the area grid, in [0, 1].
    reason : str or None
        Why mapping is over ("complete: ..." or "coverage: ..."); None while it is not.
    """

    distance: NDArray[np.int32]
    rows: NDArray[np.int64]
    cols: NDArray[np.int64]
    nodes_xy: NDArray[np.float64]
    values_m: NDArray[np.float64]
    coverage: float
    reason: str | None


def end_rule(
    grid: GridSpec,
    mask: NDArray[np.bool_],
    *,
    min_node_value_cells: int,
    coverage_goal: float,
    state: IncrementalEnd | None = None,
) -> EndCheck:
    """Whether mapping is over on ``mask`` (R, C) bool: the rule every strategy ends by.

    Over, "complete", when no unobserved region holds a Voronoi node of value >=
    ``min_node_value_cells``; else over, "coverage", when the observed fraction
    reaches ``coverage_goal``. "complete" is checked first.

    With ``state`` (a planner's own :class:`~swarmsearch.planning.incremental.
    IncrementalEnd` for ``min_node_value_cells``), the distance and nodes are
    updated from the previous call's mask instead of recomputed: the same result,
    much faster when the mask only gained a few cells.

    >>> grid = GridSpec((0.0, 0.0), 3.0, (4, 4))
    >>> end_rule(grid, np.ones((4, 4), bool), min_node_value_cells=2, coverage_goal=1.0).reason
    'complete: no unobserved region of value >= 2 cells remains'
    """
    if state is None:
        distance = unobserved_distance(mask)
        rows, cols, values = voronoi_nodes(distance, min_value=min_node_value_cells)
        observed = np.count_nonzero(mask)
    else:
        if state.min_value != min_node_value_cells:
            raise ValueError(
                f"state is for min_node_value_cells={state.min_value}, got {min_node_value_cells}"
            )
        distance, rows, cols, values, observed = state.update(mask)
    nodes_xy = grid.cell_to_world(rows, cols).reshape(-1, 2)
    values_m = values.astype(float) * grid.resolution
    coverage = float(observed) / mask.size
    reason = None
    if nodes_xy.shape[0] == 0:
        reason = f"complete: no unobserved region of value >= {min_node_value_cells} cells remains"
    elif coverage >= coverage_goal:
        reason = f"coverage: {coverage:.1%} observed >= goal {coverage_goal:.1%}"
    return EndCheck(distance, rows, cols, nodes_xy, values_m, coverage, reason)


# -- the record ------------------------------------------------------------------------


def readonly(a: ArrayLike) -> NDArray:
    """``a`` as an array frozen in place (the plan's arrays are fresh, or views of fresh
    ones: freezing keeps the record immutable without copying a (R, C) grid each plan)."""
    a = np.asarray(a)
    a.setflags(write=False)
    return a


@dataclass(frozen=True)
class MappingPlan:
    """One mapping decision: where to aim, or why not.

    Attributes
    ----------
    aimpoint_xy : ndarray of shape (2,), float64, or None
        The point the sensor should view next, world (x, y), m. None when done.
        While waiting (see :class:`~swarmsearch.planning.voronoi_planner.MappingPlanner`)
        it is the best node of the place whose set-aside expires first.
    done : bool
        Mapping is over (reason says which end rule fired).
    reason : str
        Starts with one word: "mapping", "sharing" (every open node is claimed by
        another aircraft, so this one shares), "waiting", "complete", "coverage" or
        "abandoned"; the rest is for people.
    distance : ndarray of shape (R, C), int32
        :func:`~swarmsearch.planning.voronoi.unobserved_distance` of the observed
        mask, cells.
    nodes_xy : ndarray of shape (K, 2), float64
        Candidate aimpoints, m (for the paper planner the nodes of value >=
        ``min_node_value_cells`` in :func:`~swarmsearch.planning.voronoi.voronoi_nodes`
        order; each planner's docstring says what its candidates are).
    node_values_m : ndarray of shape (K,), float64
        Their values, m (cells times the resolution).
    scores : ndarray of shape (K,), float64
        The candidates' scores, with -inf for those not eligible now (set aside,
        abandoned, or claimed by another aircraft while others are open). When
        mapping or sharing, ``aimpoint_xy`` is the candidate of the first maximum.
    set_aside_xy : ndarray of shape (M, 2), float64
        Anchors of the places set aside now, m.
    abandoned_xy : ndarray of shape (N, 2), float64
        Anchors of the places abandoned for good, m.
    coverage : float
        Observed fraction of the area grid, in [0, 1].
    """

    aimpoint_xy: NDArray[np.float64] | None
    done: bool
    reason: str
    distance: NDArray[np.int32]
    nodes_xy: NDArray[np.float64]
    node_values_m: NDArray[np.float64]
    scores: NDArray[np.float64]
    set_aside_xy: NDArray[np.float64]
    abandoned_xy: NDArray[np.float64]
    coverage: float


def make_plan(
    aim: ArrayLike | None,
    done: bool,
    reason: str,
    *,
    distance: NDArray[np.int32],
    nodes_xy: NDArray[np.float64],
    node_values_m: NDArray[np.float64],
    scores: NDArray[np.float64],
    set_aside_xy: NDArray[np.float64],
    abandoned_xy: NDArray[np.float64],
    coverage: float,
) -> MappingPlan:
    """A :class:`MappingPlan` with every array read-only (the aimpoint copied)."""
    return MappingPlan(
        aimpoint_xy=None if aim is None else readonly(np.array(aim, dtype=float)),
        done=done,
        reason=reason,
        distance=readonly(distance),
        nodes_xy=readonly(nodes_xy),
        node_values_m=readonly(node_values_m),
        scores=readonly(scores),
        set_aside_xy=readonly(set_aside_xy),
        abandoned_xy=readonly(abandoned_xy),
        coverage=coverage,
    )


# -- the base class --------------------------------------------------------------------


class Planner:
    """The base of every mapping planner: one :meth:`plan` that reads check, end, choose.

    A subclass calls ``Planner.__init__`` and implements :meth:`_choose`; its
    ``params`` has ``min_node_value_m``, ``coverage_goal`` and
    ``replan_interval_s`` (:data:`SHARED_FIELDS`). The end rule's depth in cells of
    ``area_grid`` is :attr:`min_node_value_cells` (:func:`depth_cells`).

    Parameters
    ----------
    area_grid : GridSpec
        The search area's grid; the ``observed`` masks passed to :meth:`plan` cover it.
    params : object
        The planner's parameter record, an instance of ``params_type``.
    params_type : type
        The record's class (checked, so a wrong record fails at construction).
    """

    grid: GridSpec
    params: Any
    _last_t: float | None

    def __init__(self, area_grid: GridSpec, params: object, params_type: type) -> None:
        if not isinstance(area_grid, GridSpec):
            raise ValueError(f"area_grid must be a GridSpec, got {type(area_grid).__name__}")
        if not isinstance(params, params_type):
            raise ValueError(
                f"params must be a {params_type.__name__}, got {type(params).__name__}"
            )
        self.grid = area_grid
        self.params = params
        depth_m = params.min_node_value_m  # type: ignore[attr-defined]
        self.min_node_value_cells = depth_cells(depth_m, area_grid.resolution)
        self._last_t = None
        # This planner's own incremental end rule state (its aircraft's map history).
        self._end_state: IncrementalEnd | None = None

    def due(self, t: float) -> bool:
        """Whether a new plan is allowed at time ``t`` (s) under the plan rate limit."""
        return self._last_t is None or t - self._last_t >= self.params.replan_interval_s - 1e-9

    def plan(
        self,
        t: float,
        observed: ArrayLike,
        position_xy: ArrayLike,
        heading_rad: float,
        *,
        avoid_xy: ArrayLike = (),
    ) -> MappingPlan:
        """Choose the next aimpoint from the aircraft's own observed mask and state.

        Parameters
        ----------
        t : float
            Time, s; must not decrease between calls.
        observed : ndarray of shape (R, C), dtype bool
            The aircraft's map over ``area_grid``: True where observed. It may lose
            observed cells between calls. The planner keeps the previous call's
            distance transform and nodes and updates them where the mask gained
            cells (:class:`~swarmsearch.planning.incremental.IncrementalEnd`); a
            lost cell means a full recomputation. Either way the result is the
            stateless :func:`end_rule`'s.
        position_xy : ndarray of shape (2,), float
            The aircraft's (x, y), m.
        heading_rad : float
            The aircraft's yaw, rad, counterclockwise from east.
        avoid_xy : array_like of shape (M, 2), keyword-only
            Aimpoints announced by other aircraft, m.

        Returns
        -------
        MappingPlan
            What its candidates, values and scores are, each planner's docstring says.
        """
        query = check_plan_inputs(
            self.grid, self._last_t, t, observed, position_xy, heading_rad, avoid_xy
        )
        prm = self.params
        if self._end_state is None:
            self._end_state = IncrementalEnd(self.min_node_value_cells)
        end = end_rule(
            self.grid,
            query.mask,
            min_node_value_cells=self.min_node_value_cells,
            coverage_goal=prm.coverage_goal,
            state=self._end_state,
        )
        return self.plan_checked(query, end)

    def plan_checked(self, query: PlanInputs, end: EndCheck) -> MappingPlan:
        """:meth:`plan` on inputs already checked and the end rule already applied.

        For a planner that hands its call on (the lawnmower's help phase): it runs
        this planner's own clock (the time since *its* last plan) and choice."""
        dt = 0.0 if self._last_t is None else query.t - self._last_t
        self._last_t = query.t
        return self._choose(query, dt, end)

    def _choose(self, query: PlanInputs, dt: float, end: EndCheck) -> MappingPlan:
        """The planner's own rule: the plan for ``query``, ``dt`` s after its last plan."""
        raise NotImplementedError


# -- the parameters every strategy shares ----------------------------------------------

SHARED_FIELDS: tuple[str, ...] = (
    "view_range_m",
    "give_up_s",
    "set_aside_s",
    "set_aside_radius_m",
    "max_attempts",
    "early_return",
    "avoid_radius_m",
    "min_node_value_m",
    "coverage_goal",
    "replan_interval_s",
)
"""Fields of :class:`~swarmsearch.planning.aimpoint.AimpointParams` that every
strategy's parameters have, with the same meaning and the same validation
(:func:`check_shared`): one give-up and end rule for all, so that mapping times
compare."""

_INTEGERS = ("max_attempts",)
_FLAGS = ("early_return",)


def shared_fields(params: object, *extra: str) -> dict[str, Any]:
    """The :data:`SHARED_FIELDS` (and ``extra`` ones) of ``params``, by name."""
    return {name: getattr(params, name) for name in (*SHARED_FIELDS, *extra)}


def check_shared(record: object) -> None:
    """Validate a record's :data:`SHARED_FIELDS`, or raise :class:`ParameterError`.

    ``view_range_m``, ``set_aside_s`` and ``avoid_radius_m`` >= 0; ``give_up_s``,
    ``set_aside_radius_m``, ``min_node_value_m`` and ``replan_interval_s`` > 0;
    ``max_attempts`` a whole number >= 1; ``early_return`` true or false;
    ``coverage_goal`` in (0, 1].
    """
    nonnegative(record, "view_range_m", "set_aside_s", "avoid_radius_m")
    positive(record, "give_up_s", "set_aside_radius_m", "min_node_value_m", "replan_interval_s")
    for name in _INTEGERS:
        whole(record, name, minimum=1)
    flag(record, *_FLAGS)
    positive(record, "coverage_goal")
    goal = record.coverage_goal  # type: ignore[attr-defined]
    if goal > 1.0:
        fail(record, "coverage_goal", "a share in (0, 1]", goal)
    as_floats(record, *(n for n in SHARED_FIELDS if n not in (*_INTEGERS, *_FLAGS)))


def as_floats(record: object, *names: str) -> None:
    """Store each named (validated) field of a frozen record as a plain float, so that
    an int given for a length reads, and is written to results, as the float it is."""
    for name in names:
        object.__setattr__(record, name, float(getattr(record, name)))
