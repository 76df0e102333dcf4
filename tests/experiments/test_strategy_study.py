"""The strategy study's sweep: its spec keys, its CSV columns and its built-in specs."""

import csv

import pytest

from swarmsearch.errors import InputError
from swarmsearch.experiments.spec import PARAMETER_KEYS, SpecError, load_spec, parse_spec
from swarmsearch.experiments.sweep_point import METRICS, MOTION_METRICS, run_point
from swarmsearch.experiments.sweep_table import results_columns, write_results_csv
from swarmsearch.planning.strategies import STRATEGIES
from swarmsearch.sim.build import build_simulation
from swarmsearch.sim.runspec import RunSpec

HEAD = 'scenario = "tiny"\nseeds = 1\n[fixed]\nspeed_fts = 20\n'


def test_fugitive_speed_and_rate_are_spec_keys_of_a_moving_fugitive():
    assert {"fugitive_speed", "fugitive_rate", "loss"} <= set(PARAMETER_KEYS)
    spec = parse_spec(
        HEAD + "fugitive_moves = true\nfugitive_rate = 0.05\n[grid]\nfugitive_speed = [0.5, 3]"
    )
    assert [(p["fugitive_speed"], p["fugitive_rate"]) for p in spec.points()] == [
        (0.5, 0.05),
        (3, 0.05),
    ]
    run = RunSpec.from_point(spec.points()[1])
    assert (run.fugitive_speed_mps, run.fugitive_rate_per_s) == (3, 0.05)
    assert run.to_dict()["fugitive_speed_mps"] == 3 and RunSpec.from_dict(run.to_dict()) == run
    # the scenario's [fugitive] table takes them: the truth and the team's belief
    sim = build_simulation(run)
    f = sim.world.scenario.fugitive
    assert (f.speed_mps, f.move_rate_per_s) == (3.0, 0.05)
    assert sim.fugitive.motion.speed_mps == 3.0 and sim.fugitive.motion.rate_per_s == 0.05


def test_a_paper_run_document_has_no_motion_fields():
    doc = RunSpec().to_dict()
    assert "fugitive_speed_mps" not in doc and "fugitive_rate_per_s" not in doc


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("fugitive_speed = 2", "fixed.fugitive_speed: applies only to a fugitive who moves"),
        ("[grid]\nfugitive_rate = [0.1]", "grid.fugitive_rate: applies only to a fugitive"),
        ("fugitive_moves = true\nfugitive_speed = 0", "fixed.fugitive_speed: expected a positive"),
        ("fugitive_moves = true\nfugitive_rate = -1", "fixed.fugitive_rate: expected a number"),
    ],
)  # fmt: skip
def test_bad_motion_keys_are_one_line_errors(table, message):
    with pytest.raises(SpecError, match=message):
        parse_spec(HEAD + table, filename="s.toml")


def test_runspec_refuses_a_speed_without_motion():
    with pytest.raises(InputError, match="fugitive_speed: applies only"):
        RunSpec(fugitive_speed_mps=2.0)
    with pytest.raises(InputError, match="fugitive_rate: expected"):
        RunSpec(fugitive_moves=True, fugitive_rate_per_s=-0.1)


def test_a_moving_fugitive_run_has_the_motion_columns(tmp_path):
    point = {"scenario": "tiny", "speed_fts": 20, "seed": 0, "max_time": 4,
             "fugitive_moves": True, "fugitive_speed": 2.5}  # fmt: skip
    moving = run_point(point)
    assert moving["error"] == "", moving["error"]
    assert set(MOTION_METRICS) <= set(moving)
    assert moving["fugitive_speed_mps"] == 2.5
    assert moving["fugitive_move_rate_per_s"] == pytest.approx(1 / 120, rel=1e-3)
    assert moving["fugitive_move_count"] == 0 and moving["fugitive_found"] is False
    assert moving["fugitive_reopened_places"] == 0
    still = run_point({"scenario": "tiny", "speed_fts": 20, "seed": 0, "max_time": 4})
    assert not set(MOTION_METRICS) & set(still)  # the paper's runs keep their columns
    rows = [still, moving]
    columns = results_columns(rows, params=["fugitive_moves", "fugitive_speed"])
    metrics = [c for c in columns if c in (*METRICS, *MOTION_METRICS)]
    assert metrics == [*[m for m in METRICS if m in columns], *MOTION_METRICS]
    path = write_results_csv(rows, tmp_path / "results.csv", params=["fugitive_moves"])
    with open(path) as f:
        got = list(csv.DictReader(f))
    assert got[0]["fugitive_found"] == "" and got[1]["fugitive_found"] == "false"
    assert got[1]["fugitive_moves"] == "true" and got[1]["fugitive_speed"] == "2.5"
    assert got[1]["fugitive_found_how"] == ""


def test_the_baselines_study_flies_every_built_in_strategy():
    # a strategy added to the package must be added to the baselines study (issue 15 item 5)
    baselines = load_spec("baselines")
    assert set(baselines.grid["strategy"]) == set(STRATEGIES)
    assert baselines.size == 90


def test_the_strategy_studies_hold_the_claims_data():
    strategies = load_spec("strategies")
    assert set(strategies.grid["strategy"]) == set(STRATEGIES)
    assert strategies.grid["aircraft"] == (2, 4, 8) and 0.5 in strategies.grid["loss"]
    assert strategies.fixed["speed_fts"] == 20 and strategies.size == 90
    moving = load_spec("moving-fugitive")
    assert set(moving.grid["strategy"]) == set(STRATEGIES)
    assert moving.fixed["fugitive_moves"] is True and 1.5 in moving.grid["fugitive_speed"]
    assert moving.size == 60


def test_run_takes_his_speed_and_rate_on_the_command_line(tmp_path, capsys):
    import json

    from swarmsearch.cli.main import main

    base = ["run", "--scenario", "tiny", "--max-time", "5", "--no-figures", "--quiet"]
    out = tmp_path / "run"
    argv = [*base, "--fugitive-moves", "--fugitive-speed", "2.5", "--fugitive-rate", "0.1"]
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["fugitive"]["moving"]["speed_mps"] == 2.5
    assert doc["fugitive"]["moving"]["move_rate_per_s"] == 0.1
    assert doc["run_spec"]["fugitive_speed_mps"] == 2.5
    assert main([*base, "--fugitive-speed", "2", "--out", str(tmp_path / "bad")]) == 2
    assert "--fugitive-speed: applies only to a fugitive who moves" in capsys.readouterr().err
