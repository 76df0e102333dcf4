"""``search.loop = "cover"``: whole missions that search by covering each building."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

from .search_track import SearchTrack


def fly(loop: str, fugitive, **kw) -> dict:
    spec = RunSpec(scenario="tiny", seed=3, aircraft=2, fugitive=fugitive, max_time_s=900, **kw)
    return build_simulation(spec.with_overrides({"search.loop": loop})).run().to_dict()


@pytest.mark.parametrize("building", [0, 1, 2])
def test_he_is_found_in_every_building_and_never_later_than_with_the_loop(building):
    cover, loop = fly("cover", building), fly("rectangle", building)
    assert cover["outcome"] == "CORRAL" and loop["outcome"] == "CORRAL"
    assert cover["mission_time_s"] <= loop["mission_time_s"]
    assert cover["fugitive"]["found_time_s"] is not None


def test_searching_every_building_takes_less_time_and_passes_close_to_each():
    cover, loop = fly("cover", "none"), fly("rectangle", "none")
    assert cover["outcome"] == loop["outcome"] == "LOITER"
    assert cover["mapping_time_s"] == loop["mapping_time_s"]  # the same mapping
    assert cover["mission_time_s"] < 0.7 * loop["mission_time_s"]
    assert cover["parameters"]["agent"]["search"]["loop"] == "cover"
    assert cover["parameters"]["agent"]["search"]["cover_margin_m"] == pytest.approx(3.048)
    assert {b for order in cover["search_order"] for b in order} == {0, 1, 2}


def test_every_point_of_each_true_footprint_came_within_the_surrender_radius(tmp_path):
    # Whatever the detection's error, an aircraft in SEARCH passed within 15 m of every
    # cell of each truth building (the margin's purpose), read off the trajectory.
    spec = RunSpec(scenario="tiny", seed=3, aircraft=2, fugitive="none", max_time_s=900)
    sim = build_simulation(spec.with_overrides({"search.loop": "cover"}))
    track = SearchTrack()
    sim.observers.append(track)
    sim.run()
    path = track.path()
    for b in sim.world.scenario.buildings:
        fp = np.asarray(b.footprint, float)
        lo, hi = fp.min(axis=0), fp.max(axis=0)
        gx, gy = np.meshgrid(np.arange(lo[0], hi[0] + 0.5, 0.5), np.arange(lo[1], hi[1] + 0.5, 0.5))
        pts = np.column_stack([gx.ravel(), gy.ravel()])
        far = max(np.hypot(*(path - p).T).min() for p in pts)
        assert far <= 15.0, (b.name, far)
        assert math.isfinite(far)


def test_a_cover_margin_that_leaves_no_radius_is_one_line():
    with pytest.raises(ParameterError, match=r"SearchParams\.cover_margin_m: expected at most"):
        build_simulation(
            RunSpec(scenario="tiny").with_overrides(
                {"search.loop": "cover", "search.cover_margin_m": 12.0}
            )
        )


def test_waiting_aircraft_give_way_so_the_last_cover_is_flown():
    # Four aircraft, mckenna, seed 1, the paper's greedy order: two aircraft waiting in
    # SELECT_NEXT for the last building hold 45 m apart, less than two separations, and
    # the third, on its way to that building's cover, cannot pass between them: its
    # waypoints time out one by one (167 s) and the building counts as searched without
    # anyone within 15 m of most of it. With guidance.give_way_m the waiting ones move
    # out of its way and the cover is flown.
    spec = RunSpec(scenario="mckenna", aircraft=4, seed=1, fugitive=12, max_time_s=600)
    stuck = build_simulation(spec.with_overrides({"search.loop": "cover"})).run().to_dict()
    assert stuck["outcome"] == "LOITER" and stuck["fugitive"]["found_time_s"] is None
    freed = (
        build_simulation(
            spec.with_overrides({"search.loop": "cover", "guidance.give_way_m": 45.72})
        )
        .run()
        .to_dict()
    )
    assert freed["outcome"] == "CORRAL" and freed["fugitive"]["found_time_s"] < 150.0
    assert freed["separation"]["min_m"] > 22.0


def test_the_flight_to_the_path_at_the_mapping_speed_is_faster_than_at_the_loops():
    # search.approach = "mapping": the leg to a search path's first waypoint is flown at
    # the mapping speed (the default 20 ft/s, 6.1 m/s), not at the loop's 4 m/s cap.
    spec = RunSpec(scenario="tiny", seed=3, aircraft=2, fugitive="none", max_time_s=900)
    slow = build_simulation(spec.with_overrides({"search.loop": "cover"})).run().to_dict()
    quick = (
        build_simulation(
            spec.with_overrides({"search.loop": "cover", "search.approach": "mapping"})
        )
        .run()
        .to_dict()
    )
    assert slow["outcome"] == quick["outcome"] == "LOITER"
    assert quick["mapping_time_s"] == slow["mapping_time_s"]
    assert quick["mission_time_s"] < slow["mission_time_s"]
    with pytest.raises(ParameterError, match=r"SearchParams\.approach: expected one of"):
        build_simulation(spec.with_overrides({"search.approach": "warp"}))
