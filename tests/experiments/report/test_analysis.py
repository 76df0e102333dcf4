"""The analysis: series, lower bounds, and whether the scale-free time collapses curves."""

import json

import pytest

from swarmsearch.experiments.bounds import lower_bound
from swarmsearch.experiments.report import write_report
from swarmsearch.experiments.report.analysis import collapse
from swarmsearch.paper import FT_M
from swarmsearch.world import load_scenario

from .sweeps import analyse, make_rows, write_csv


def test_the_scale_free_time_collapses_curves_of_sweep_like_runs(tmp_path):
    # Runs that take exactly 4 sweep bounds on two areas and two team sizes.
    scenarios = {name: load_scenario(name) for name in ("tiny", "mckenna")}

    def t(scenario, n, v):
        b = lower_bound(scenarios[scenario], speed_mps=v * FT_M, n_aircraft=n, sensor="laser")
        return 4.0 * b.sweep_s

    rows = []
    for name in scenarios:
        rows += make_rows(strategies=("voronoi",), scenario=name, time=t, noise=0.0, seeds=2)
    folder = write_csv(tmp_path, rows)
    an = analyse(folder)
    zs = [an.scale_free(r) for r in an.runs]
    assert zs == pytest.approx([4.0] * len(zs))
    path = write_report(folder, n_boot=100)
    summary = json.loads((path.parent / "summary.json").read_text())
    assert summary["collapse"]["curves"] == 4
    assert summary["collapse"]["cv_scale_free"] < 1e-9 < summary["collapse"]["cv_raw"]
    assert "collapses them" in path.read_text()


def test_series_group_the_runs_and_the_paper_strategy_is_primary(tmp_path):
    an = analyse(write_csv(tmp_path, make_rows(seeds=2)), n_boot=50)
    assert len(an.series) == 4 and an.aircraft_counts == [1, 2]
    assert an.strategies == ["lawnmower", "voronoi"]
    assert [c[1] for c in an.primary_conditions] == ["voronoi"]
    assert [(an.label(s.condition), s.aircraft) for s in an.primary_series] == [
        ("voronoi", 1),
        ("voronoi", 2),
    ]
    s = an.primary_series[0]
    assert s.speeds == [5.0, 10.0, 15.0, 20.0, 25.0, 30.0]
    assert [n for _, n, _, _ in s.curve("mapping_time_s")] == [2] * 6
    # one curve per team size, compared at the six shared speeds
    assert collapse(an)["curves"] == 2 and collapse(an)["shared_speeds"] == 6


def test_a_scenario_that_cannot_be_loaded_gets_no_bound_and_a_note(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(1,), seeds=1, speeds=(10, 20))
    rows = [dict(r, scenario="nosuch.toml") for r in rows]
    an = analyse(write_csv(tmp_path, rows), n_boot=50)
    assert all(an.bound(r) is None and an.efficiency(r) is None for r in an.runs)
    assert len(an.notes) == 1 and "nosuch.toml" in an.notes[0]
