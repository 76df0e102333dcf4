"""strategies: the contract every registered mapping strategy keeps, and the factory."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import AimpointParams, MappingPlan, MappingPlanner
from swarmsearch.planning.coordinated import PartitionPlanner, SweepPartitionPlanner
from swarmsearch.planning.frontier import FrontierPlanner
from swarmsearch.planning.lawnmower import LawnmowerPlanner
from swarmsearch.planning.strategies import STRATEGIES, MappingStrategy, make_mapping_planner

from .conftest import AREA, SHADOW, WORDS, fly, open_mission, planner_for

# -- the contract, for every registered strategy (PettingZoo style) --------------------


def test_registry_names_the_papers_rule_first():
    assert STRATEGIES == ("voronoi", "lawnmower", "frontier", "partition", "sweep")
    kinds = {s: type(planner_for(s)) for s in STRATEGIES}
    assert kinds == {
        "voronoi": MappingPlanner,
        "lawnmower": LawnmowerPlanner,
        "frontier": FrontierPlanner,
        "partition": PartitionPlanner,
        "sweep": SweepPartitionPlanner,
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
        min_node_value_m=9.0,
        coverage_goal=0.9,
    )
    for strategy in STRATEGIES:
        planner = make_mapping_planner(strategy, AREA, aimpoint_params=shared, swath_m=50.0)
        for name in ("view_range_m", "give_up_s", "set_aside_s", "min_node_value_m"):
            assert getattr(planner.params, name) == getattr(shared, name), (strategy, name)
    mower = make_mapping_planner(
        "lawnmower", AREA, aimpoint_params=shared, aircraft_index=1, n_aircraft=3, swath_m=50.0
    )
    assert mower.params.lane_spacing_m == 50.0 and (mower.aircraft_index, mower.n_aircraft) == (
        1,
        3,
    )
    assert mower.params.help_params().avoid_radius_m == 30.0
