"""The recorder's pair distances: numpy's own arithmetic, bit for bit."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from swarmsearch.sim.recorder import Recorder, _pair_distances
from swarmsearch.vehicles.state import State

coords = st.floats(-1e4, 1e4, allow_nan=False, allow_subnormal=False)


@settings(max_examples=200, deadline=None)
@given(st.integers(2, 12).flatmap(lambda n: arrays(np.float64, (n, 3), elements=coords)))
def test_pair_distances_are_numpys_bit_for_bit(xyz) -> None:
    i, j = np.triu_indices(len(xyz), 1)
    d, d3 = _pair_distances(xyz, i, j)
    diff = xyz[i] - xyz[j]
    assert np.array_equal(d, np.hypot(diff[:, 0], diff[:, 1]))
    assert np.array_equal(d3, np.sqrt((diff * diff).sum(axis=1)))


def test_separation_counts_the_closest_pair_horizontally_and_in_3d() -> None:
    rec = Recorder(n_aircraft=3, separation_m=20.0)
    states = [
        State(position=[0.0, 0.0, 20.0]),
        State(position=[3.0, 4.0, 50.0]),  # 5 m apart horizontally, 30.4 m in 3D
        State(position=[100.0, 0.0, 20.0]),
    ]
    rec.record_separation(0.0, states, 0.04)
    assert rec.min_separation_m == 5.0
    assert rec.min_separation_3d_m == np.sqrt(25.0 + 900.0)
    assert rec.time_below_separation_s == 0.04 and rec.time_below_separation_3d_s == 0.0
    assert rec.separation_rows == [(0.0, 5.0, 100.0, np.hypot(97.0, 4.0))]
    rec.record_separation(0.04, states, 0.04, airborne=[True, False, True])
    assert rec.min_separation_m == 5.0 and rec.time_below_separation_s == 0.04
