"""places: the give-up bookkeeping every goal-chasing planner shares (PlaceBook).

Driven directly, as a subclass drives it: take a target, run its clock, expire set-asides.
"""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning.aimpoint import AimpointParams
from swarmsearch.planning.places import PlaceBook, PlaceStatus

GRID = GridSpec((0.0, 0.0), 3.0, (20, 20))
PARAMS = AimpointParams(
    view_range_m=0.0, give_up_s=10.0, set_aside_s=20.0, set_aside_radius_m=6.0, max_attempts=2
)
HERE = np.array([0.0, 0.0])


def book() -> PlaceBook:
    return PlaceBook(GRID, PARAMS, AimpointParams)


def xy(x: float, y: float) -> np.ndarray:
    return np.array([x, y], dtype=float)


def test_a_target_founds_a_place_and_nearby_targets_join_it():
    b = book()
    asked = []
    b._take(xy(30, 30), HERE, lambda: asked.append(1) or 50)
    assert b.current_place == 0 and asked == [1]
    # Within the radius of the anchor: the same place (the region size is not asked).
    b._take(xy(34, 30), HERE, lambda: pytest.fail("not a new place"))
    assert b.current_place == 0 and len(b.places) == 1
    assert b.places[0] == PlaceStatus((30.0, 30.0), 0, None, False)  # the anchor stays
    # The current target is the one in the disc nearest the last aim.
    targets = np.array([[10.0, 10.0], [31.0, 30.0], [35.0, 30.0]])
    assert b._current_target(targets) == 2
    # Out of range: a new place, and the old one is no longer current.
    b._take(xy(50, 30), HERE, lambda: 40)
    assert b.current_place == 1 and len(b.places) == 2
    assert b.current_attempts == 0


def test_a_mapped_place_stops_being_current():
    b = book()
    b._take(xy(30, 30), HERE, lambda: 50)
    assert b._current_target(np.array([[60.0, 60.0]])) is None
    assert b.current_place is None


def test_no_progress_sets_a_place_aside_then_abandons_it():
    b = book()
    b._take(xy(30, 30), xy(0, 30), lambda: 50)
    assert not b._advance_clock(5.0, 5.0, 50, xy(0, 30))
    assert b._advance_clock(10.0, 5.0, 50, xy(0, 30))  # 10 s without progress
    assert b.current_place is None
    assert b.places[0] == PlaceStatus((30.0, 30.0), 1, 30.0, False)
    assert b._anchors(abandoned=False).tolist() == [[30.0, 30.0]]
    # While set aside it is blocked: a target there founds no new place ...
    assert b._matching_place(xy(30, 30)) is None
    assert b._first_back(np.array([-1, 0])) == 0
    # ... until it expires, at its time and not before.
    assert not b._expire(29.9) and b._expire(30.0) and b.places[0].set_aside_until_s is None
    b._take(xy(30, 30), xy(0, 30), lambda: 50)
    assert b.current_attempts == 1
    assert b._advance_clock(40.0, 10.0, 50, xy(0, 30))  # the second give-up: abandoned
    assert b.places[0] == PlaceStatus((30.0, 30.0), 2, None, True)
    assert b._anchors(abandoned=True).tolist() == [[30.0, 30.0]]
    assert b._first_back(np.array([0])) is None


def test_progress_restarts_the_clock_by_region_or_by_approach():
    b = book()
    b._take(xy(30, 30), xy(-30, 30), lambda: 50)
    clock = 0.0
    for step in range(20):  # the region shrinks by a cell each call
        clock += 9.0
        assert not b._advance_clock(clock, 9.0, 49 - step, xy(-30, 30))
    for step in range(20):  # the aircraft closes in by a cell (3 m) each call
        clock += 9.0
        assert not b._advance_clock(clock, 9.0, 30, xy(-30 + 3 * (step + 1), 30))
    # Over the target now: no closer approach is possible, so the clock runs out.
    assert not b._advance_clock(clock + 9.0, 9.0, 30, xy(31, 30))
    assert b._advance_clock(clock + 18.0, 9.0, 30, xy(31.5, 30))


def test_abandon_set_aside_gives_up_only_the_unviewable_places_set_aside():
    b = book()
    for i, x in enumerate((20.0, 40.0, 60.0)):
        b._take(xy(x, 30), HERE, lambda: 50)
        if i < 2:
            b._advance_clock(10.0, 10.0, 50, HERE)  # set aside
    assert b.abandon_set_aside(lambda aim: aim[0] < 50.0) == 2
    assert [p.abandoned for p in b.places] == [True, True, False]
    assert b.abandon_set_aside(lambda aim: True) == 0  # the open one is not set aside


def test_the_record_carries_the_places_set_aside_and_abandoned():
    b = book()
    b._take(xy(20, 30), HERE, lambda: 50)
    b._advance_clock(10.0, 10.0, 50, HERE)
    plan = b._record(
        None,
        False,
        "waiting",
        distance=np.zeros(GRID.shape, np.int32),
        nodes_xy=np.zeros((0, 2)),
        values_m=np.zeros(0),
        scores=np.zeros(0),
        coverage=0.5,
    )
    assert plan.set_aside_xy.tolist() == [[20.0, 30.0]] and plan.abandoned_xy.shape == (0, 2)
    assert not plan.set_aside_xy.flags.writeable
