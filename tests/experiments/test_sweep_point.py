"""One run of a sweep: the row's resolved parameters and metrics, a failure recorded."""

import pytest

from swarmsearch.experiments.spec import point_key
from swarmsearch.experiments.sweep_point import METRICS, run_point


def test_run_point_resolves_team_sensors_and_network():
    point = {
        "scenario": "tiny",
        "speed_mps": 5.0,
        "aircraft": 2,
        "sensors": "camera,laser",
        "network": "serial-900mhz",
        "loss": 0.1,
        "max_time": 4,
        "fugitive_emerges": "any",
        "search.standoff_m": 7.0,
        "seed": 1,
    }
    row = run_point(point)
    assert row["error"] == "", row["error"]
    assert row["key"] == point_key(point)
    assert (row["aircraft"], row["sensor"], row["network"]) == (2, "camera,laser", "serial-900mhz")
    assert row["speed_fts"] == pytest.approx(5.0 / 0.3048) and row["speed_mps"] == 5.0
    assert row["max_time"] == 4.0 and row["fugitive_emerges"] == "any"
    assert row["outcome"] == "TIMEOUT" and row["sim_time_s"] == pytest.approx(4.0)
    assert row["mapping_time_s"] is None and row["separation_min_m"] > 0
    assert row["search.standoff_m"] == 7.0 and set(METRICS) <= set(row)
    assert "result" not in row
    full = run_point(point, full=True)
    assert full["result"]["aircraft"] == 2
    assert full["result"]["parameters"]["overrides"] == {"search.standoff_m": 7.0}


def test_run_point_records_an_error_instead_of_raising():
    row = run_point({"scenario": "tiny", "speed_fts": 20, "seed": 0, "sim.dt_s": 0.03}, full=True)
    assert row["error"].startswith("ParameterError: laser scan period")
    assert row["outcome"] == "" and row["mapping_time_s"] is None and "\n" not in row["error"]
    assert "Traceback" in row["traceback"]
    assert row["speed_mps"] == pytest.approx(20 * 0.3048)
