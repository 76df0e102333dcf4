"""Mapping strategies: the shared contract, the lawnmower and frontier baselines, the factory."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import AimpointParams, MappingPlan, MappingPlanner, viewing_pose
from swarmsearch.planning.frontier import (
    FrontierParams,
    FrontierPlanner,
    frontier_cells,
    frontier_clusters,
    score_frontiers,
)
from swarmsearch.planning.lawnmower import (
    LawnmowerParams,
    LawnmowerPlanner,
    strip_cells,
    strip_lanes,
)
from swarmsearch.planning.strategies import STRATEGIES, MappingStrategy, make_mapping_planner

AREA = GridSpec.covering((0.0, 0.0), paper.SEARCH_AREA_M, paper.MAP_RESOLUTION_M)  # 53 x 48
VIEW_M = 40.0  # the toy sensor's look-ahead
DISC_M = 15.0  # ... and the radius it sees there
SWATH_M = 2 * DISC_M
PARAMS = AimpointParams(view_range_m=VIEW_M)
WORDS = {"mapping", "sharing", "waiting", "complete", "coverage", "abandoned"}


def planner_for(strategy: str, *, index: int = 0, n: int = 1, grid: GridSpec = AREA, **kw):
    params = dataclasses.replace(PARAMS, **kw)
    return make_mapping_planner(
        strategy, grid, aimpoint_params=params, aircraft_index=index, n_aircraft=n, swath_m=SWATH_M
    )


# -- the toy closed loop ----------------------------------------------------------------


@dataclass
class Mission:
    planners: list
    plans: list[list[tuple[float, MappingPlan]]]  # per aircraft: (t, plan) at every call
    observed: np.ndarray
    t_done: float | None = None
    t95: float | None = None
    masks: list[np.ndarray] = field(default_factory=list)


def fly(
    strategy: str,
    *,
    n: int = 1,
    shadow: np.ndarray | None = None,
    max_s: int = 600,
    starts=((-30.0, -30.0), (-30.0, 190.0)),
    **kw,
) -> Mission:
    """Plans at 1 Hz, 10 Hz point-mass kinematics at 6 m/s (no braking) and a yaw rate
    of 0.5 rad/s towards the aimpoint (the agent faces its aimpoint while it flies to the
    stand-off; the GTMax model's limit is 30 deg/s). The toy sensor marks a disc of
    15 m radius 40 m ahead of the nose, so its swath is 30 m. The team shares one map
    (perfect data sharing); each aircraft avoids the others' current aimpoints. Cells
    in ``shadow`` are never observed."""
    x, y = AREA.cell_centers()
    observed = np.zeros(AREA.shape, bool)
    planners = [planner_for(strategy, index=i, n=n, **kw) for i in range(n)]
    pos = [np.array(s, float) for s in starts[:n]]
    yaw = [0.0] * n
    last: list[MappingPlan | None] = [None] * n
    m = Mission(planners, [[] for _ in range(n)], observed)
    speed, turn = 6.0, 0.05  # m/s; rad per 0.1 s step
    for t in range(max_s):
        for i in range(n):
            if last[i] is not None and last[i].done:
                continue
            others = [
                p.aimpoint_xy
                for j, p in enumerate(last)
                if j != i and p is not None and p.aimpoint_xy is not None
            ]
            last[i] = planners[i].plan(float(t), observed, pos[i], yaw[i], avoid_xy=others)
            m.plans[i].append((float(t), last[i]))
        if all(p.done for p in last):
            m.t_done = float(t)
            return m
        for _ in range(10):
            for i in range(n):
                if last[i].aimpoint_xy is None:
                    continue
                goal, face = viewing_pose(last[i].aimpoint_xy, pos[i], yaw[i], view_range_m=VIEW_M)
                delta = goal - pos[i]
                dist = float(np.hypot(*delta))
                if dist > 1e-9:
                    pos[i] = pos[i] + delta / dist * min(dist, speed * 0.1)
                yaw[i] += float(
                    np.clip((face - yaw[i] + math.pi) % (2 * math.pi) - math.pi, -turn, turn)
                )
                seen = pos[i] + VIEW_M * np.array([math.cos(yaw[i]), math.sin(yaw[i])])
                view = (x - seen[0]) ** 2 + (y - seen[1]) ** 2 <= DISC_M**2
                observed |= view if shadow is None else view & ~shadow
        if m.t95 is None and observed.mean() >= 0.95:
            m.t95 = float(t + 1)
    raise AssertionError(f"{strategy}: mission not done after {max_s} s: {last[0].reason}")


_OPEN: dict[tuple[str, int], Mission] = {}


def open_mission(strategy: str, n: int = 1) -> Mission:
    """The open-area mission, flown once per strategy and team size and shared by tests."""
    if (strategy, n) not in _OPEN:
        _OPEN[strategy, n] = fly(strategy, n=n)
    return _OPEN[strategy, n]


SHADOW = AREA.mask_of_box((60.0, 70.0), (80.0, 90.0))  # a 7 x 7 cell blind spot


# -- the contract, for every registered strategy (PettingZoo style) --------------------


def test_registry_names_the_papers_rule_first():
    assert STRATEGIES == ("voronoi", "lawnmower", "frontier")
    kinds = {s: type(planner_for(s)) for s in STRATEGIES}
    assert kinds == {
        "voronoi": MappingPlanner,
        "lawnmower": LawnmowerPlanner,
        "frontier": FrontierPlanner,
    }


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_closed_loop_maps_the_open_area_in_bounded_time(strategy):
    m = open_mission(strategy)
    final = m.plans[0][-1][1]
    assert final.done and final.reason.split(":")[0] == "complete"
    assert final.coverage >= 0.95 and m.observed.mean() >= 0.95
    assert m.t95 is not None and m.t_done < 250  # sweep bound: 23600 m^2 / (30 m * 6 m/s) = 131 s


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_every_plan_keeps_the_contract(strategy):
    m = open_mission(strategy, n=2)
    lo, hi = AREA.xy_min, AREA.xy_max
    for plans in m.plans:
        assert plans[-1][1].done
        seen_done = False
        for _, plan in plans:
            assert isinstance(plan, MappingPlan)
            assert plan.reason.split(":")[0] in WORDS
            assert (plan.aimpoint_xy is None) == plan.done
            seen_done |= plan.done
            assert plan.done == seen_done  # once done, done
            if plan.aimpoint_xy is not None:
                assert plan.aimpoint_xy.shape == (2,)
                assert np.all(plan.aimpoint_xy >= lo) and np.all(plan.aimpoint_xy <= hi)
            assert plan.distance.shape == AREA.shape and plan.distance.dtype == np.int32
            assert plan.nodes_xy.shape[1:] == (2,)
            assert plan.node_values_m.shape == plan.scores.shape == plan.nodes_xy.shape[:1]
            assert 0.0 <= plan.coverage <= 1.0
            for arr in (plan.distance, plan.nodes_xy, plan.scores, plan.set_aside_xy):
                assert not arr.flags.writeable


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_done_stays_done_as_the_map_keeps_growing(strategy):
    m = open_mission(strategy)
    planner, (t, _) = m.planners[0], m.plans[0][-1]
    rng = np.random.default_rng(3)
    observed = m.observed.copy()
    for k in range(1, 6):
        observed |= rng.random(AREA.shape) < 0.1
        plan = planner.plan(t + k, observed, rng.uniform(0, 150, 2), 0.0)
        assert plan.done and plan.aimpoint_xy is None


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_an_unobservable_patch_is_given_up_in_bounded_time(strategy):
    m = fly(strategy, shadow=SHADOW, max_s=1200)
    final = m.plans[0][-1][1]
    assert final.done and final.reason.startswith("abandoned")
    assert final.coverage > 0.94
    assert len(final.abandoned_xy) >= 1
    # What was given up lies at the blind spot, not elsewhere.
    near = AREA.mask_of_box((50.0, 60.0), (90.0, 100.0))
    assert np.all(near[AREA.world_to_cell(final.abandoned_xy)])


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_same_inputs_give_identical_plans(strategy):
    def run():
        rng = np.random.default_rng(11)
        planner = planner_for(strategy, give_up_s=5.0, set_aside_s=5.0)
        observed = np.zeros(AREA.shape, bool)
        out = []
        for t in range(40):
            observed |= rng.random(AREA.shape) < 0.02
            out.append(planner.plan(float(t), observed, rng.uniform(0, 150, 2), rng.uniform(-3, 3)))
        return out

    for a, b in zip(run(), run(), strict=True):
        assert (a.reason, a.done, a.coverage) == (b.reason, b.done, b.coverage)
        for name in ("aimpoint_xy", "nodes_xy", "node_values_m", "scores", "set_aside_xy"):
            np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_degenerate_maps(strategy):
    full = planner_for(strategy).plan(0.0, np.ones(AREA.shape, bool), (0.0, 0.0), 0.0)
    assert full.done and full.reason.startswith("complete") and full.coverage == 1.0
    empty = planner_for(strategy).plan(0.0, np.zeros(AREA.shape, bool), (-30.0, -30.0), 0.0)
    assert not empty.done and empty.reason.startswith("mapping") and empty.coverage == 0.0
    assert AREA.contains_point(empty.aimpoint_xy)
    one = GridSpec((0.0, 0.0), 3.0, (1, 1))  # a single cell holds no node of value 2
    assert planner_for(strategy, grid=one).plan(0.0, np.zeros((1, 1), bool), (0, 0), 0.0).done
    lowered = planner_for(strategy, coverage_goal=0.5)
    half = np.zeros(AREA.shape, bool)
    half[:, :30] = True
    assert lowered.plan(0.0, half, (0.0, 0.0), 0.0).reason.startswith("coverage")


@pytest.mark.parametrize("strategy", STRATEGIES)
@pytest.mark.parametrize(
    ("args", "kwargs", "match"),
    [
        ((0.0, np.zeros((3, 3), bool), (0.0, 0.0), 0.0), {}, "observed"),
        ((0.0, np.zeros(AREA.shape, int), (0.0, 0.0), 0.0), {}, "observed"),
        ((0.0, np.zeros(AREA.shape, bool), (0.0,), 0.0), {}, "position_xy"),
        ((0.0, np.zeros(AREA.shape, bool), (0.0, 0.0), math.nan), {}, "heading_rad"),
        ((math.inf, np.zeros(AREA.shape, bool), (0.0, 0.0), 0.0), {}, "t must"),
        ((0.0, np.zeros(AREA.shape, bool), (0.0, 0.0), 0.0), {"avoid_xy": [1.0, 2.0]}, "avoid"),
    ],
)
def test_plan_rejects_bad_input(strategy, args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        planner_for(strategy).plan(*args, **kwargs)


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_time_must_not_run_backwards_and_due_follows_the_plan_rate(strategy):
    planner = planner_for(strategy)
    assert isinstance(planner, MappingStrategy)
    assert planner.due(0.0)
    planner.plan(5.0, np.zeros(AREA.shape, bool), (0.0, 0.0), 0.0)
    assert not planner.due(5.5) and planner.due(6.0)
    with pytest.raises(ValueError, match="decrease"):
        planner.plan(4.0, np.zeros(AREA.shape, bool), (0.0, 0.0), 0.0)


# -- the factory ------------------------------------------------------------------------


def test_factory_rejects_unknown_names_and_impossible_teams():
    with pytest.raises(ValueError, match=r"'voronoi', 'lawnmower', 'frontier'.*'spiral'"):
        make_mapping_planner("spiral", AREA)
    with pytest.raises(ValueError, match="swath_m"):
        make_mapping_planner("lawnmower", AREA)
    with pytest.raises(ValueError, match="aircraft_index"):
        make_mapping_planner("voronoi", AREA, aircraft_index=2, n_aircraft=2)
    with pytest.raises(ValueError, match="n_aircraft"):
        make_mapping_planner("frontier", AREA, n_aircraft=0)
    with pytest.raises(ValueError, match="aimpoint_params"):
        make_mapping_planner("voronoi", AREA, aimpoint_params={"view_range_m": 40.0})
    with pytest.raises(ValueError, match="GridSpec"):
        make_mapping_planner("frontier", (53, 48))
    with pytest.raises(ValueError, match="lane_spacing_m"):
        make_mapping_planner("lawnmower", AREA, swath_m=0.0)


def test_factory_hands_the_shared_fields_to_every_strategy():
    shared = AimpointParams(
        view_range_m=41.0,
        give_up_s=20.0,
        set_aside_s=10.0,
        max_attempts=2,
        avoid_radius_m=30.0,
        min_node_value_cells=3,
        coverage_goal=0.9,
    )
    for strategy in STRATEGIES:
        planner = make_mapping_planner(strategy, AREA, aimpoint_params=shared, swath_m=50.0)
        for name in ("view_range_m", "give_up_s", "set_aside_s", "min_node_value_cells"):
            assert getattr(planner.params, name) == getattr(shared, name), (strategy, name)
    mower = make_mapping_planner(
        "lawnmower", AREA, aimpoint_params=shared, aircraft_index=1, n_aircraft=3, swath_m=50.0
    )
    assert mower.params.lane_spacing_m == 50.0 and (mower.aircraft_index, mower.n_aircraft) == (
        1,
        3,
    )
    assert mower.params.help_params().avoid_radius_m == 30.0


# -- frontier ---------------------------------------------------------------------------


def test_frontier_cells_are_unobserved_cells_next_to_observed_ones():
    assert not frontier_cells(np.zeros((4, 5), bool)).any()
    assert not frontier_cells(np.ones((4, 5), bool)).any()
    observed = np.zeros((5, 5), bool)
    observed[2, 2] = True
    f = frontier_cells(observed)
    assert f.sum() == 4 and not f[2, 2] and not f[1, 1]  # 4-adjacency, not diagonal
    with pytest.raises(ValueError, match="observed"):
        frontier_cells(np.zeros((3, 3), int))


def test_frontier_clusters_join_diagonal_neighbours_and_goal_on_the_frontier():
    f = np.zeros((8, 8), bool)
    f[1, 1] = f[2, 2] = f[3, 3] = True  # a diagonal: one 8-connected cluster
    f[0, 6:8] = f[1, 7] = True  # an L in the corner
    rows, cols, sizes, labels = frontier_clusters(f)
    assert sizes.tolist() == [3, 3]
    assert (rows.tolist(), cols.tolist()) == ([0, 2], [7, 2])
    assert labels.max() == 2 and np.array_equal(labels > 0, f)
    ring = np.zeros((7, 7), bool)
    ring[1, 1:6] = ring[5, 1:6] = ring[1:6, 1] = ring[1:6, 5] = True
    r, c, s, _ = frontier_clusters(ring)
    assert s.tolist() == [16] and ring[r[0], c[0]]  # centroid (3, 3) is off the ring
    empty = frontier_clusters(np.zeros((3, 3), bool))
    assert [a.size for a in empty[:3]] == [0, 0, 0]


def test_score_frontiers_trades_a_cell_of_frontier_for_a_metre_of_flight():
    s = score_frontiers(
        [[60.0, 0.0], [0.0, 60.0], [-100.0, 0.0]],
        [10, 20, 20],
        [0.0, 0.0],
        view_range_m=40.0,
        potential_scale=1.0,
        gain_scale=1.0,
    )
    np.testing.assert_allclose(s, [10 - 20, 20 - 20, 20 - 60])
    with pytest.raises(ValueError, match="sizes"):
        score_frontiers(
            [[0.0, 0.0]], [1, 2], [0, 0], view_range_m=1, potential_scale=1, gain_scale=1
        )


def two_blocks(size_a: int, size_b: int) -> tuple[np.ndarray, slice, slice, slice]:
    """Observed everywhere but two square blocks A (west) and B (east), same rows."""
    observed = np.ones(AREA.shape, bool)
    rows = slice(20, 20 + max(size_a, size_b))
    a_cols, b_cols = slice(5, 5 + size_a), slice(40 - size_b, 40)
    observed[20 : 20 + size_a, a_cols] = False
    observed[20 : 20 + size_b, b_cols] = False
    return observed, a_cols, b_cols, rows


def in_cols(xy, cols: slice) -> bool:
    c = int(AREA.world_to_cell(np.asarray(xy))[1])
    return cols.start <= c < cols.stop


def test_frontier_picks_the_nearer_of_two_equal_frontiers():
    observed, a_cols, b_cols, _ = two_blocks(6, 6)
    west, east = (-20.0, 70.0), (170.0, 70.0)
    assert in_cols(FrontierPlanner(AREA).plan(0, observed, west, 0.0).aimpoint_xy, a_cols)
    assert in_cols(FrontierPlanner(AREA).plan(0, observed, east, 0.0).aimpoint_xy, b_cols)


def test_frontier_picks_the_larger_of_two_equally_near_frontiers():
    observed, a_cols, b_cols, _ = two_blocks(5, 9)
    plan = FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0)
    (ga, gb), (sa, sb) = plan.nodes_xy, plan.node_values_m
    assert in_cols(ga, a_cols) and in_cols(gb, b_cols) and sb > sa
    # Stand where both goals are equally far (on their perpendicular bisector).
    mid, d = 0.5 * (ga + gb), gb - ga
    position = mid + 80.0 * np.array([-d[1], d[0]]) / np.hypot(*d)
    plan = FrontierPlanner(AREA).plan(0.0, observed, position, 0.0)
    assert plan.scores[1] - plan.scores[0] == pytest.approx((sb - sa) / AREA.resolution)
    np.testing.assert_array_equal(plan.aimpoint_xy, gb)


def test_frontier_skips_a_goal_another_aircraft_announced_and_shares_when_all_are():
    observed, a_cols, b_cols, _ = two_blocks(6, 6)
    west = (-20.0, 70.0)
    free = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0)
    claimed = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0, avoid_xy=[free.aimpoint_xy])
    assert claimed.reason == "mapping" and in_cols(claimed.aimpoint_xy, b_cols)
    assert claimed.scores[0] == -np.inf
    both = [free.aimpoint_xy, claimed.aimpoint_xy]
    shared = FrontierPlanner(AREA).plan(0.0, observed, west, 0.0, avoid_xy=both)
    assert shared.reason.startswith("sharing") and in_cols(shared.aimpoint_xy, a_cols)


def test_frontier_enters_the_area_where_the_aircraft_is_nearest():
    border = np.zeros(AREA.shape, bool)
    border[[0, -1], :] = border[:, [0, -1]] = True
    xy = AREA.cell_to_world(*np.nonzero(border))
    for start in [(-60.0, -60.0), (220.0, 80.0), (70.0, 240.0)]:  # all > view range away
        plan = FrontierPlanner(AREA).plan(0.0, np.zeros(AREA.shape, bool), start, 0.0)
        assert len(plan.nodes_xy) == len(xy)
        nearest = xy[np.argmin(np.hypot(*(xy - start).T))]
        np.testing.assert_array_equal(plan.aimpoint_xy, nearest)


def test_frontier_ignores_slivers_the_end_rule_ignores():
    observed = np.ones(AREA.shape, bool)
    observed[10, 5:40] = False  # a one-cell-wide sliver: depth 1
    observed[30:40, 10:20] = False  # a real region
    plan = FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0)
    rows = AREA.world_to_cell(plan.nodes_xy)[0]
    assert len(plan.nodes_xy) == 1 and 30 <= rows[0] < 40
    observed[30:40, 10:20] = True
    assert FrontierPlanner(AREA).plan(0.0, observed, (0.0, 0.0), 0.0).done


def test_frontier_blacklisting_is_bounded_and_keeps_the_rest_of_the_frontier_open():
    # One L-shaped unobserved region: a static map, an aircraft that stays put.
    observed = np.ones(AREA.shape, bool)
    observed[5:45, 5:12] = False
    observed[38:45, 5:40] = False
    params = FrontierParams(view_range_m=VIEW_M, give_up_s=5.0, set_aside_s=20.0, max_attempts=2)
    planner = FrontierPlanner(AREA, params)
    plans, t = [], 0.0
    while True:
        plans.append(planner.plan(t, observed, (-40.0, 80.0), 0.0))
        if plans[-1].done:
            break
        t += 1.0
        assert t < 2000, "blacklisting never ended"
    first = plans[0].aimpoint_xy
    after = next(p for p in plans if p.set_aside_xy.shape[0] == 1)
    # The frontier the first goal belonged to keeps other goals, outside the set-aside disc.
    assert after.reason == "mapping"
    assert np.hypot(*(after.aimpoint_xy - first)) > params.set_aside_radius_m
    assert plans[-1].reason.startswith("abandoned")
    assert all(p.abandoned and p.attempts == 2 for p in planner.places)
    # Waiting happens, and it is waiting for a place that is set aside.
    assert any(p.reason.startswith("waiting") for p in plans)
    anchors = np.array([p.anchor_xy for p in planner.places])
    gaps = np.hypot(*(anchors[:, None, :] - anchors[None, :, :]).transpose(2, 0, 1))
    assert np.all(gaps[np.triu_indices(len(anchors), 1)] > params.set_aside_radius_m)


def test_frontier_progress_restarts_the_clock():
    # A frontier being mapped (from elsewhere) one column per second is never given up.
    observed = np.ones(AREA.shape, bool)
    observed[5:45, 5:45] = False
    planner = FrontierPlanner(AREA, FrontierParams(view_range_m=VIEW_M, give_up_s=3.0))
    for step in range(30):
        observed[5:45, 5 + step] = True
        planner.plan(float(step), observed, (-100.0, 75.0), 0.0)
    assert all(p.attempts == 0 for p in planner.places)


@pytest.mark.parametrize(
    ("field_", "value"),
    [
        ("view_range_m", -1.0),
        ("potential_scale", math.nan),
        ("gain_scale", -1.0),
        ("give_up_s", 0.0),
        ("set_aside_s", -1.0),
        ("set_aside_radius_m", 0.0),
        ("max_attempts", 0),
        ("avoid_radius_m", -1.0),
        ("min_node_value_cells", 1.5),
        ("coverage_goal", 1.5),
        ("replan_interval_s", 0.0),
        ("gain_scale", True),
    ],
)
def test_frontier_params_reject_impossible_values(field_, value):
    with pytest.raises(ValueError, match=f"FrontierParams.{field_}"):
        FrontierParams(**{field_: value})


def test_frontier_defaults_follow_explore_lite_where_it_has_numbers():
    p = FrontierParams()
    assert p.give_up_s == 30.0  # explore_lite's progress_timeout
    assert p.avoid_radius_m == paper.SEPARATION_M
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.gain_scale = 2.0  # type: ignore[misc]


# -- lawnmower ---------------------------------------------------------------------------


@settings(max_examples=60, deadline=None)
@given(rows=st.integers(1, 40), cols=st.integers(1, 40), n=st.integers(1, 5))
def test_strips_partition_the_area_across_its_longer_side(rows, cols, n):
    grid = GridSpec((0.0, 0.0), 3.0, (rows, cols))
    cover = np.zeros((rows, cols), int)
    for i in range(n):
        r, c = strip_cells(grid, n_strips=n, index=i)
        cover[r, c] += 1
        if rows >= cols:  # cut across the rows; each strip spans every column
            assert c == slice(0, cols)
            length = r.stop - r.start
        else:
            assert r == slice(0, rows)
            length = c.stop - c.start
        assert abs(length - max(rows, cols) / n) < 1.0  # as equal as whole cells allow
    assert np.all(cover == 1)


@settings(max_examples=60, deadline=None)
@given(
    rows=st.integers(1, 40),
    cols=st.integers(1, 40),
    spacing=st.floats(2.0, 80.0),
    res=st.sampled_from([1.0, 3.048]),
)
def test_lanes_partition_a_strip_and_put_every_cell_within_half_a_spacing(rows, cols, spacing, res):
    grid = GridSpec((10.0, -5.0), res, (rows, cols))
    strip = strip_cells(grid, n_strips=1, index=0)
    lanes = strip_lanes(grid, strip, lane_spacing_m=spacing)
    cover = np.zeros(grid.shape, int)
    x, y = grid.cell_centers()
    for lane in lanes:
        cover[lane.cells] += 1
        (x0, y0), (x1, y1) = lane.endpoints_xy(grid)
        across = y - y0 if lane.along == "x" else x - x0
        assert (y0 == y1) if lane.along == "x" else (x0 == x1)
        assert lane.width_m(grid) <= spacing + res + 1e-9
        # Every cell centre lies within half a spacing of its lane's centre line ...
        assert np.all(np.abs(across[lane.cells]) <= 0.5 * spacing + 1e-9)
    assert np.all(cover == 1)
    # ... and one lane fewer could not do it (unless there is one per cell already).
    n, n_cross = len(lanes), min(rows, cols)
    if 1 < n < n_cross:
        assert (n_cross - 1) * res > (n - 1) * spacing - 1e-6


def test_lanes_run_along_the_strips_longer_side():
    one = strip_lanes(AREA, strip_cells(AREA, n_strips=1, index=0), lane_spacing_m=SWATH_M)
    two = strip_lanes(AREA, strip_cells(AREA, n_strips=2, index=0), lane_spacing_m=SWATH_M)
    assert {lane.along for lane in one} == {"y"} and len(one) == 5  # 146 m / 30 m
    assert {lane.along for lane in two} == {"x"} and len(two) == 3  # 82 m / 30 m
    assert strip_lanes(AREA, (slice(5, 5), slice(0, 48)), lane_spacing_m=30.0) == ()
    with pytest.raises(ValueError, match="lane_spacing_m"):
        strip_lanes(AREA, (slice(0, 5), slice(0, 5)), lane_spacing_m=-1.0)
    with pytest.raises(ValueError, match="n_strips"):
        strip_cells(AREA, n_strips=0, index=0)


def lane_phase(plans):
    return [(t, p) for t, p in plans if p.reason.startswith("mapping: lane")]


def test_two_lawnmowers_sweep_their_own_strips_first():
    m = open_mission("lawnmower", n=2)
    for i, plans in enumerate(m.plans):
        rows, _ = strip_cells(AREA, n_strips=2, index=i)
        sweeping = lane_phase(plans)
        assert len(sweeping) > 0.6 * len(plans)  # mostly lanes, then help
        for _, plan in sweeping:
            assert rows.start <= AREA.world_to_cell(plan.aimpoint_xy)[0] < rows.stop
        assert m.planners[i].lane_status.count("swept") >= 2
    final = [p[-1][1] for p in m.plans]
    assert all(p.done for p in final) and final[0].coverage >= 0.95


def test_the_lawnmower_sweeps_lane_by_lane_turning_at_the_ends():
    m = open_mission("lawnmower")
    planner = m.planners[0]
    assert planner.lane_order == (0, 1, 2, 3, 4)  # from the west: it starts south-west
    by_lane: dict[int, list[np.ndarray]] = {}
    for _, plan in lane_phase(m.plans[0]):
        k = int(plan.reason.split("lane ")[1].split(" ")[0])
        by_lane.setdefault(k, []).append(plan.aimpoint_xy)
    assert sorted(by_lane) == [1, 2, 3, 4, 5]
    directions = []
    for k, aims in sorted(by_lane.items()):
        aims = np.array(aims)
        lane = planner.lanes[k - 1]
        assert lane.along == "y"
        xs = AREA.world_to_cell(aims)[1]
        assert np.all((lane.band[0] <= xs) & (xs < lane.band[1]))  # on its own lane
        directions.append(np.sign(aims[-1, 1] - aims[0, 1]))
    assert directions == [1, -1, 1, -1, 1]  # boustrophedon: north, south, north, ...
    assert planner.phase == "help"  # the mop-up after the strip


def test_the_lawnmower_skips_lanes_already_observed_and_helps_when_its_strip_is_done():
    observed = np.zeros(AREA.shape, bool)
    lanes = strip_lanes(AREA, strip_cells(AREA, n_strips=1, index=0), lane_spacing_m=SWATH_M)
    observed[lanes[0].cells] = True  # mapped by someone else
    planner = planner_for("lawnmower")
    plan = planner.plan(0.0, observed, (-30.0, -30.0), 0.0)
    assert planner.lane_status[:2] == ("skipped", "active")
    assert lanes[1].band[0] <= AREA.world_to_cell(plan.aimpoint_xy)[1] < lanes[1].band[1]
    # Aircraft 1 of 2 whose strip (the northern half) is all observed: it helps south.
    observed = np.zeros(AREA.shape, bool)
    observed[27:, :] = True
    observed[:27, 24] = True  # a wall: two unobserved regions in the south
    planner = planner_for("lawnmower", index=1, n=2)
    plan = planner.plan(0.0, observed, (70.0, 120.0), 0.0)
    assert planner.phase == "help" and set(planner.lane_status) == {"skipped"}
    assert plan.reason.startswith("mapping: strip swept")
    assert AREA.world_to_cell(plan.aimpoint_xy)[0] < 27
    # In the help phase, aimpoints other aircraft announced are avoided.
    other = planner_for("lawnmower", index=1, n=2)
    other.plan(0.0, observed, (70.0, 120.0), 0.0)
    dodged = other.plan(1.0, observed, (70.0, 120.0), 0.0, avoid_xy=[plan.aimpoint_xy])
    assert np.hypot(*(dodged.aimpoint_xy - plan.aimpoint_xy)) > PARAMS.avoid_radius_m


def test_a_stuck_lawnmower_leaves_its_lanes_and_ends_in_bounded_time():
    observed = np.zeros(AREA.shape, bool)  # a static map: nothing is ever seen
    planner = planner_for("lawnmower", give_up_s=5.0, set_aside_s=5.0, max_attempts=2)
    plans = []
    for t in range(3000):
        plans.append(planner.plan(float(t), observed, (70.0, -200.0), math.pi))
        if plans[-1].done:
            break
    assert plans[-1].done and plans[-1].reason.startswith("abandoned")
    assert set(planner.lane_status) == {"left"}
    left_at = next(t for t, p in enumerate(plans) if p.reason.startswith("mapping: strip swept"))
    assert left_at <= 5 * (5 + 1) + 1  # five lanes, each left after give_up_s
    assert plans[left_at - 1].set_aside_xy.shape == (4, 2)


def test_a_blind_spot_does_not_stop_the_sweep():
    m = fly("lawnmower", shadow=SHADOW, max_s=1200)
    assert "left" not in m.planners[0].lane_status  # every lane swept past the blind spot
    assert m.plans[0][-1][1].reason.startswith("abandoned")


def test_the_front_moves_on_where_the_sensor_sees_all_it_can():
    # Lane 0's western column is never observed, so every cross-section of the lane
    # keeps an unobserved cell; a block in lane 4 keeps mapping going. An aircraft
    # that always stands exactly at the viewing pose of its aimpoint must still get
    # through lane 0 (the front passes what the sensor has looked at) long before
    # give_up_s would leave it.
    observed = np.ones(AREA.shape, bool)
    observed[:, 0] = False
    observed[20:30, 40:47] = False
    planner = planner_for("lawnmower", give_up_s=10.0)
    position, heading = np.array([60.0, -10.0]), 0.0  # beside the lane's south end
    for t in range(60):
        plan = planner.plan(float(t), observed, position, heading)
        if planner.lane_status[0] != "active":
            break
        position, heading = viewing_pose(plan.aimpoint_xy, position, heading, view_range_m=VIEW_M)
    assert planner.lane_status[0] == "swept" and t < 40


def test_an_aircraft_without_a_strip_helps_from_the_start():
    grid = GridSpec((0.0, 0.0), 3.0, (5, 4))  # five rows for six strips: the last is empty
    planner = make_mapping_planner(
        "lawnmower", grid, aircraft_index=5, n_aircraft=6, swath_m=SWATH_M
    )
    assert planner.lanes == ()
    planner.plan(0.0, np.zeros(grid.shape, bool), (0.0, 0.0), 0.0)
    assert planner.phase == "help"


@pytest.mark.parametrize(
    ("field_", "value"),
    [
        ("lane_spacing_m", 0.0),
        ("view_range_m", -1.0),
        ("lookahead_m", math.inf),
        ("give_up_s", 0.0),
        ("help_distance_weight", -1.0),
        ("max_attempts", 0),
        ("coverage_goal", 0.0),
        ("min_node_value_cells", 0),
    ],
)
def test_lawnmower_params_reject_impossible_values(field_, value):
    kwargs = {"lane_spacing_m": 30.0, field_: value}
    with pytest.raises(ValueError, match=f"LawnmowerParams.{field_}"):
        LawnmowerParams(**kwargs)


def test_lawnmower_planner_checks_its_arguments():
    params = LawnmowerParams(lane_spacing_m=30.0)
    with pytest.raises(ValueError, match="aircraft_index"):
        LawnmowerPlanner(AREA, params, aircraft_index=-1, n_aircraft=2)
    with pytest.raises(ValueError, match="params"):
        LawnmowerPlanner(AREA, PARAMS, aircraft_index=0, n_aircraft=1)  # type: ignore[arg-type]
    with pytest.raises(TypeError):
        LawnmowerParams()  # type: ignore[call-arg]  # the spacing is the caller's swath
