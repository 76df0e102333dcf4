"""The separation rule's inputs: dead-reckoned positions and the stopping clearance.

(The climb rule and :func:`separation_velocity` itself are tested with the guidance,
in ``test_guidance.py``.)
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from swarmsearch.planning.avoidance import (
    DEAD_RECKONING_HORIZON_S,
    dead_reckon,
    stopping_clearance,
)


def test_dead_reckon_moves_reports_on_up_to_the_horizon():
    p = [[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]]
    w = [[1.0, 0.0], [0.0, -1.0], [2.0, 2.0]]
    # 0.5 s old, 5 s old (held at the horizon), and from the future (not moved back)
    got = dead_reckon(p, w, [9.5, 5.0, 11.0], 10.0)
    h = DEAD_RECKONING_HORIZON_S
    np.testing.assert_allclose(got, [[0.5, 0.0], [10.0, -h], [0.0, 10.0]])
    np.testing.assert_allclose(dead_reckon(p, w, [0.0] * 3, 10.0, horizon_s=0.0), p)


def test_dead_reckon_of_nobody_and_of_mismatched_inputs():
    assert dead_reckon(np.zeros((0, 2)), np.zeros((0, 2)), [], 3.0).shape == (0, 2)
    with pytest.raises(ValueError, match="as many"):
        dead_reckon([[0.0, 0.0]], [[0.0, 0.0], [1.0, 1.0]], [0.0], 1.0)


def test_clearance_uses_the_closing_speed_or_the_own_speed_whichever_is_larger():
    kw = {"separation_m": 20.0, "response_time_s": 1.0, "braking_accel_mps2": 1.0}
    others = [[30.0, 0.0], [-30.0, 0.0], [0.0, 30.0]]
    # Own 2 m/s east; the first comes head-on at 2 m/s (closing 4), the second follows
    # at 1 m/s (receding from it: own speed counts), the third is abeam and still.
    got = stopping_clearance([0, 0], [2.0, 0.0], others, [[-2, 0], [1, 0], [0, 0]], **kw)
    np.testing.assert_allclose(got, [20 + 4 + 8, 20 + 2 + 2, 20 + 2 + 2])
    # Hovering among still aircraft: the commanded separation itself.
    got = stopping_clearance([0, 0], [0, 0], others, np.zeros((3, 2)), **kw)
    np.testing.assert_allclose(got, [20.0, 20.0, 20.0])


@given(v=st.floats(0.0, 15.0), lag=st.floats(0.0, 1.5), a=st.floats(0.5, 3.0))
def test_braking_from_the_clearance_stops_outside_the_separation(v, lag, a):
    # Toward a still aircraft: keep speed for the lag, then brake at ``a``: the distance
    # flown is exactly what the clearance adds to the separation.
    sep = 22.86
    (clear,) = stopping_clearance(
        [0, 0],
        [v, 0.0],
        [[1e3, 0.0]],
        [[0.0, 0.0]],
        separation_m=sep,
        response_time_s=lag,
        braking_accel_mps2=a,
    )
    flown = v * lag + v * v / (2 * a)
    assert clear - flown == pytest.approx(sep, abs=1e-9)
    assert clear >= sep
