"""``mapping.terrain_relative``: the mapping height held above the ground the own map shows."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.paper import MAPPING_ALTITUDE_M
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec


def fly(terrain_relative: bool) -> tuple[float, float, float]:
    """(true altitude over the second half of MAP, m; the estimate's median vertical
    error, m; the mapping time, s) for one gps aircraft on tiny, seed 3 (whose first
    vertical error is about -6 m: it believes itself lower than it is)."""
    spec = RunSpec(scenario="tiny", aircraft=1, nav="gps", seed=3, until="mapped")
    spec = spec.with_overrides(
        {"mapping.nav_aware": True, "mapping.terrain_relative": terrain_relative}
    )
    sim = build_simulation(spec)
    z, err = [], []
    while not sim.done():
        sim.step()
        z.append(float(sim.states[0].position[2]))
        err.append(float(sim.agents[0].estimate.position[2]) - z[-1])
    half = np.asarray(z[len(z) // 2 :])
    return float(np.median(half)), float(np.median(err)), sim.t


def test_the_aircraft_maps_at_its_height_above_the_ground_despite_the_vertical_error():
    z_on, err_on, t_on = fly(True)
    z_off, err_off, t_off = fly(False)
    assert err_on < -3.0 and err_off < -3.0  # the same error, both ways
    # Holding its altitude in the estimate's frame, it flies as much too high ...
    assert z_off - MAPPING_ALTITUDE_M > 3.0
    # ... and holding its height above the ground its own laser sees, it does not.
    assert z_on == pytest.approx(MAPPING_ALTITUDE_M, abs=1.5)
    assert t_on < t_off


def test_the_options_are_checked():
    from swarmsearch.errors import InputError, ParameterError

    with pytest.raises(InputError, match=r"mapping\.terrain_relative: expected true or false"):
        build_simulation(RunSpec(scenario="tiny").with_overrides({"mapping.terrain_relative": 1}))
    with pytest.raises(ParameterError, match="terrain_window_m"):
        build_simulation(RunSpec(scenario="tiny").with_overrides({"mapping.terrain_window_m": 0.0}))
