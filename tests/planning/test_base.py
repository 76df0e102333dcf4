"""base: the inputs, the end rule, the plan record and the check -> end -> choose base."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.base import (
    SHARED_FIELDS,
    EndCheck,
    MappingPlan,
    PlanInputs,
    Planner,
    as_number,
    check_plan_inputs,
    check_shared,
    end_rule,
    make_plan,
    shared_fields,
    team_position,
)

GRID = GridSpec((0.0, 0.0), 3.0, (10, 12))


# -- the inputs -----------------------------------------------------------------------


def test_checked_inputs_are_floats_and_arrays_of_the_promised_shapes():
    q = check_plan_inputs(GRID, None, 2, np.zeros(GRID.shape, bool), [1, 2], 0, ())
    assert isinstance(q, PlanInputs)
    assert q.t == 2.0 and isinstance(q.t, float)
    assert q.position.dtype == np.float64 and q.position.tolist() == [1.0, 2.0]
    assert q.heading == 0.0 and q.avoid.shape == (0, 2)
    q = check_plan_inputs(GRID, 2.0, 2.0, np.zeros(GRID.shape, bool), (0, 0), 0.5, [[1, 2]])
    assert q.avoid.tolist() == [[1.0, 2.0]]  # the same time twice is allowed


@pytest.mark.parametrize(
    ("last_t", "t", "observed", "position", "heading", "avoid", "match"),
    [
        (None, math.nan, None, (0, 0), 0.0, (), "^t must be a finite time"),
        (5.0, 4.0, None, (0, 0), 0.0, (), "^t must not decrease: got 4.0 after 5.0"),
        (None, 0.0, np.zeros((3, 3), bool), (0, 0), 0.0, (), "^observed must be a bool array"),
        (None, 0.0, np.zeros(GRID.shape), (0, 0), 0.0, (), "^observed must be a bool array"),
        (None, 0.0, None, (0, 0, 0), 0.0, (), "^position_xy must be a finite"),
        (None, 0.0, None, (0, math.inf), 0.0, (), "^position_xy must be a finite"),
        (None, 0.0, None, (0, 0), math.nan, (), "^heading_rad must be a finite angle"),
        (None, 0.0, None, (0, 0), 0.0, [1, 2, 3], r"^avoid_xy must be finite points"),
    ],
)
def test_bad_inputs_are_rejected_naming_the_argument(
    last_t, t, observed, position, heading, avoid, match
):
    mask = np.zeros(GRID.shape, bool) if observed is None else observed
    with pytest.raises(ValueError, match=match):
        check_plan_inputs(GRID, last_t, t, mask, position, heading, avoid)


def test_team_position_and_as_number_name_what_is_wrong():
    assert team_position(np.int64(1), 3) == (1, 3)
    with pytest.raises(ValueError, match=r"^n_aircraft must be an int >= 1, got 0"):
        team_position(0, 0)
    with pytest.raises(ValueError, match=r"^index must be an int in \[0, 1\], got 2"):
        team_position(2, 2, names=("index", "n_strips"))
    with pytest.raises(ValueError, match=r"^aircraft_index"):
        team_position(True, 2)
    assert as_number("w", 3) == 3.0 and isinstance(as_number("w", 3), float)
    with pytest.raises(ValueError, match=r"^w must be a finite number > 0, got 0\.0"):
        as_number("w", 0.0, strict=True)


# -- the end rule ---------------------------------------------------------------------


def test_end_rule_reports_complete_then_coverage_then_nothing():
    full = np.ones(GRID.shape, bool)
    end = end_rule(GRID, full, min_node_value_cells=2, coverage_goal=0.5)
    # "complete" wins over "coverage" when both hold.
    assert end.reason == "complete: no unobserved region of value >= 2 cells remains"
    assert end.nodes_xy.shape == (0, 2) and end.coverage == 1.0

    half = np.zeros(GRID.shape, bool)
    half[:, :6] = True
    end = end_rule(GRID, half, min_node_value_cells=2, coverage_goal=0.5)
    assert end.reason == "coverage: 50.0% observed >= goal 50.0%"
    end = end_rule(GRID, half, min_node_value_cells=2, coverage_goal=1.0)
    assert end.reason is None and end.coverage == 0.5
    # The nodes are the Voronoi nodes, deepest first, with their cells and values in metres.
    assert end.rows.shape == end.cols.shape == end.values_m.shape == (end.nodes_xy.shape[0],)
    assert np.all(np.diff(end.values_m) <= 0)
    np.testing.assert_array_equal(end.nodes_xy, GRID.cell_to_world(end.rows, end.cols))
    np.testing.assert_array_equal(end.values_m, end.distance[end.rows, end.cols] * GRID.resolution)


def test_end_rule_ignores_regions_shallower_than_the_node_value():
    sliver = np.ones(GRID.shape, bool)
    sliver[4, 2:9] = False  # one cell wide: value 1
    assert end_rule(GRID, sliver, min_node_value_cells=2, coverage_goal=1.0).reason.startswith(
        "complete"
    )
    assert end_rule(GRID, sliver, min_node_value_cells=1, coverage_goal=1.0).reason is None


# -- the record -----------------------------------------------------------------------


def test_make_plan_freezes_every_array_and_copies_the_aimpoint():
    aim = np.array([1.0, 2.0])
    nodes = np.array([[1.0, 2.0]])
    plan = make_plan(
        aim,
        False,
        "mapping",
        distance=np.zeros(GRID.shape, np.int32),
        nodes_xy=nodes,
        node_values_m=np.ones(1),
        scores=np.zeros(1),
        set_aside_xy=np.zeros((0, 2)),
        abandoned_xy=np.zeros((0, 2)),
        coverage=0.0,
    )
    aim[0] = 99.0
    assert plan.aimpoint_xy.tolist() == [1.0, 2.0]
    for field in dataclasses.fields(MappingPlan):
        value = getattr(plan, field.name)
        if isinstance(value, np.ndarray):
            assert not value.flags.writeable, field.name
    with pytest.raises(dataclasses.FrozenInstanceError):
        plan.done = True  # type: ignore[misc]


# -- the base class -------------------------------------------------------------------


@dataclass(frozen=True)
class _Params:
    min_node_value_m: float = 6.0
    coverage_goal: float = 1.0
    replan_interval_s: float = 1.0


class _Recorder(Planner):
    """A planner that aims at the first node and remembers what it was handed."""

    def __init__(self, grid: GridSpec, params: object = None) -> None:
        super().__init__(grid, _Params() if params is None else params, _Params)
        self.calls: list[tuple[PlanInputs, float, EndCheck]] = []

    def _choose(self, query, dt, end):
        self.calls.append((query, dt, end))
        aim = None if end.reason else end.nodes_xy[0]
        return make_plan(
            aim,
            end.reason is not None,
            end.reason or "mapping",
            distance=end.distance,
            nodes_xy=end.nodes_xy,
            node_values_m=end.values_m,
            scores=np.zeros(end.nodes_xy.shape[0]),
            set_aside_xy=np.zeros((0, 2)),
            abandoned_xy=np.zeros((0, 2)),
            coverage=end.coverage,
        )


def test_plan_checks_applies_the_end_rule_then_hands_the_choice_on():
    planner = _Recorder(GRID)
    mask = np.zeros(GRID.shape, bool)
    assert planner.due(0.0)
    plan = planner.plan(3.0, mask, (1.0, 2.0), 0.25, avoid_xy=[[5.0, 5.0]])
    ((query, dt, end),) = planner.calls
    assert dt == 0.0 and query.t == 3.0 and query.heading == 0.25
    assert query.avoid.tolist() == [[5.0, 5.0]]
    assert end.reason is None and plan.aimpoint_xy.tolist() == end.nodes_xy[0].tolist()
    assert not planner.due(3.5) and planner.due(4.0)
    planner.plan(4.5, np.ones(GRID.shape, bool), (1.0, 2.0), 0.0)
    assert planner.calls[-1][1] == 1.5 and planner.calls[-1][2].reason.startswith("complete")
    # Bad input never reaches the choice, and does not move the clock.
    with pytest.raises(ValueError, match=r"^t must not decrease"):
        planner.plan(4.0, mask, (1.0, 2.0), 0.0)
    assert len(planner.calls) == 2 and not planner.due(5.0)


def test_plan_checked_runs_the_planners_own_clock():
    outer, inner = _Recorder(GRID), _Recorder(GRID)
    mask = np.zeros(GRID.shape, bool)
    outer.plan(0.0, mask, (0.0, 0.0), 0.0)
    query, _, end = outer.calls[-1]
    inner.plan_checked(dataclasses.replace(query, t=10.0), end)
    inner.plan_checked(dataclasses.replace(query, t=12.0), end)
    assert [dt for _, dt, _ in inner.calls] == [0.0, 2.0]
    assert outer.calls[-1][1] == 0.0 and outer.due(1.0)


def test_the_base_rejects_a_wrong_grid_or_record():
    with pytest.raises(ValueError, match=r"^area_grid must be a GridSpec, got tuple"):
        _Recorder((0, 0))  # type: ignore[arg-type]
    with pytest.raises(ValueError, match=r"^params must be a _Params, got dict"):
        _Recorder(GRID, {})
    with pytest.raises(NotImplementedError):
        Planner(GRID, _Params(), _Params).plan(0.0, np.zeros(GRID.shape, bool), (0, 0), 0.0)


# -- the shared parameters ------------------------------------------------------------


@dataclass(frozen=True)
class _Shared:
    view_range_m: float = 45
    give_up_s: float = 45.0
    set_aside_s: float = 0
    set_aside_radius_m: float = 12.0
    max_attempts: int = 3
    early_return: bool = True
    avoid_radius_m: float = 20.0
    min_node_value_m: float = 6.0
    coverage_goal: float = 1
    replan_interval_s: float = 1.0

    def __post_init__(self) -> None:
        check_shared(self)


def test_check_shared_stores_lengths_as_floats_and_keeps_counts_whole():
    p = _Shared()
    assert {f.name for f in dataclasses.fields(p)} == set(SHARED_FIELDS)
    assert isinstance(p.view_range_m, float) and isinstance(p.coverage_goal, float)
    assert isinstance(p.set_aside_s, float) and isinstance(p.max_attempts, int)
    assert p.early_return is True  # a flag stays a flag
    assert shared_fields(p) == dataclasses.asdict(p)


@pytest.mark.parametrize(
    ("field", "value", "expected"),
    [
        ("view_range_m", -1.0, "a non-negative number"),
        ("give_up_s", 0.0, "a positive number"),
        ("set_aside_radius_m", math.nan, "a positive number"),
        ("replan_interval_s", True, "a positive number"),
        ("max_attempts", 0, "a whole number >= 1"),
        ("early_return", 1, "true or false"),
        ("min_node_value_m", 0.0, "a positive number"),
        ("coverage_goal", 1.5, r"a share in \(0, 1\]"),
        ("coverage_goal", 0.0, "a positive number"),
    ],
)
def test_check_shared_rejects_impossible_values_in_one_line(field, value, expected):
    with pytest.raises(ParameterError, match=f"^_Shared.{field}: expected {expected}, got"):
        _Shared(**{field: value})


def test_the_end_rules_depth_is_in_metres_whatever_the_cell():
    # The default 6.096 m is two cells of the paper's 10 ft and four of 5 ft: a finer
    # map ends mapping at regions of the same size, not at slivers half as wide.
    from swarmsearch.planning import MappingPlanner
    from swarmsearch.planning.aimpoint import AimpointParams
    from swarmsearch.planning.base import depth_cells

    for res, cells in ((3.048, 2), (1.524, 4), (6.096, 1), (2.0, 3)):
        planner = MappingPlanner(GridSpec((0.0, 0.0), res, (8, 8)), AimpointParams())
        assert planner.min_node_value_cells == cells == depth_cells(6.096, res)
    # A region two 5 ft cells deep (3 m) is below the 6.1 m depth on a 5 ft map.
    grid = GridSpec((0.0, 0.0), 1.524, (9, 9))
    observed = np.ones(grid.shape, bool)
    observed[2:7, 2:7] = False  # a 5 x 5 hole: its centre is 3 cells from the edge
    plan = MappingPlanner(grid, AimpointParams()).plan(0.0, observed, (0.0, 0.0), 0.0)
    assert plan.done and "value >= 4 cells" in plan.reason
    shallow = MappingPlanner(grid, AimpointParams(min_node_value_m=3.048))
    assert not shallow.plan(0.0, observed, (0.0, 0.0), 0.0).done
