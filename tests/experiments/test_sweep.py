"""Sweeps on a real Dask LocalCluster of 2 worker processes (one cluster per module)."""

import argparse
import csv
import json
import logging
import shutil

import pytest
from dask import distributed

from swarmsearch.cli import sweep as cli_sweep
from swarmsearch.experiments import sweep as sweep_mod
from swarmsearch.experiments.spec import load_spec, parse_spec, point_key
from swarmsearch.experiments.sweep import (
    METRICS,
    RESOLVED_PARAMETERS,
    SweepError,
    SweepInterrupted,
    collect_rows,
    run_sweep,
    sweep_status,
)

# A point that passes spec validation (dt_s is a positive number) but fails at run time:
# the laser's 0.08 s scan period is not a whole number of 0.03 s steps.
FAILING = """
name = "half-broken"
scenario = "tiny"
seeds = [0]
[grid]
speed_fts = [20]
"sim.dt_s" = [0.04, 0.03]
[fixed]
max_time = 30
"""


@pytest.fixture(scope="module")
def client():
    with (
        distributed.LocalCluster(
            n_workers=2,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            silence_logs=logging.ERROR,
        ) as cluster,
        distributed.Client(cluster) as c,
    ):
        yield c


@pytest.fixture(scope="module")
def tiny_sweep(client, tmp_path_factory):
    """The built-in tiny spec swept once, uninterrupted."""
    out = tmp_path_factory.mktemp("sweep") / "tiny"
    spec = load_spec("tiny")
    summary = run_sweep(spec, out, client=client, progress=False)
    return spec, out, summary


def read_csv(path):
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def test_tiny_sweep_end_to_end(tiny_sweep):
    spec, out, summary = tiny_sweep
    assert (summary.points, summary.done, summary.failed, summary.remaining) == (2, 2, 0, 0)
    assert summary.ran == 2 and summary.skipped == 0 and not summary.interrupted
    assert summary.workers == 2
    keys = [point_key(p) for p in spec.points()]
    assert sorted(p.stem for p in (out / "runs").glob("*.json")) == sorted(keys)
    for key in keys:
        doc = json.loads((out / "runs" / f"{key}.json").read_text())
        assert doc["key"] == key and doc["error"] == ""
        assert doc["result"]["scenario"] == "tiny" and doc["result"]["seed"] == doc["seed"]
        assert doc["mapping_time_s"] == doc["result"]["mapping_time_s"] > 0
    rows = read_csv(out / "results.csv")
    assert [r["key"] for r in rows] == keys  # the spec's point order
    assert [r["seed"] for r in rows] == ["0", "1"]
    header = list(rows[0])
    assert header[0] == "key" and header[-1] == "error"
    assert set(METRICS) | set(RESOLVED_PARAMETERS) <= set(header)
    params = header[1 : header.index("outcome")]
    assert params == sorted(params) and "max_time" in params and "speed_fts" in params
    for r in rows:
        assert r["outcome"] in ("CORRAL", "LOITER", "TIMEOUT") and r["error"] == ""
        assert r["scenario"] == "tiny" and r["aircraft"] == "1" and r["sensor"] == "laser"
        assert r["network"] == "ethernet-11mbps" and r["strategy"] == "voronoi"
        assert float(r["speed_mps"]) == pytest.approx(20 * 0.3048)
        assert float(r["recall"]) == 1.0 and float(r["sim_time_s"]) <= 120
        assert r["separation_min_m"] == ""  # one aircraft: no separation
    assert (out / "spec.toml").read_text() == spec.text
    info = json.loads((out / "sweep.json").read_text())
    assert info["name"] == "tiny" and info["spec_digest"] == spec.digest()
    assert info["done"] == 2 and info["workers"] == 2 and info["versions"]["dask"]


def test_resume_after_a_simulated_kill_runs_only_the_missing_point(tiny_sweep, client, tmp_path):
    spec, full, _ = tiny_sweep
    out = tmp_path / "killed"
    shutil.copytree(full, out)
    (out / "results.csv").unlink()
    keys = [point_key(p) for p in spec.points()]
    lost = out / "runs" / f"{keys[1]}.json"
    kept = out / "runs" / f"{keys[0]}.json"
    lost.unlink()  # the kill came before this run's file was written
    kept_stat, kept_text = kept.stat().st_mtime_ns, kept.read_text()

    summary = run_sweep(spec, out, client=client, progress=False)
    assert (summary.ran, summary.skipped, summary.done) == (1, 1, 2)
    assert kept.stat().st_mtime_ns == kept_stat and kept.read_text() == kept_text
    assert lost.exists()

    def without_wall_time(path):
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in read_csv(path)]

    assert without_wall_time(out / "results.csv") == without_wall_time(full / "results.csv")
    # and the runs themselves are bit-for-bit the same apart from the wall time
    a = json.loads(lost.read_text())
    b = json.loads((full / "runs" / lost.name).read_text())
    for d in (a, b):
        d.pop("wall_time_s")
        d["result"].pop("wall_time_s")
    assert a == b


def test_a_finished_sweep_reruns_nothing_and_starts_no_cluster(tiny_sweep, tmp_path, monkeypatch):
    spec, full, _ = tiny_sweep
    out = tmp_path / "again"
    shutil.copytree(full, out)

    def no_cluster(*args, **kwargs):
        raise AssertionError("a finished sweep must not start a cluster")

    monkeypatch.setattr(sweep_mod, "_client", no_cluster)
    summary = run_sweep(spec, out, progress=False)
    assert (summary.ran, summary.skipped, summary.workers) == (0, 2, 0)
    assert sweep_status(spec, out) == {"done": 2, "failed": 0, "missing": 0}


def test_a_corrupt_run_file_is_run_again(tiny_sweep, client, tmp_path):
    spec, full, _ = tiny_sweep
    out = tmp_path / "corrupt"
    shutil.copytree(full, out)
    key = point_key(spec.points()[0])
    (out / "runs" / f"{key}.json").write_text('{"key": "')  # a torn hand-edit
    assert sweep_status(spec, out) == {"done": 1, "failed": 0, "missing": 1}
    summary = run_sweep(spec, out, client=client, progress=False)
    assert summary.ran == 1 and summary.done == 2
    assert json.loads((out / "runs" / f"{key}.json").read_text())["error"] == ""


def test_a_failing_point_is_recorded_and_the_others_finish(client, tmp_path):
    spec = parse_spec(FAILING)  # valid: the failure only shows when the run is built
    out = tmp_path / "half"
    summary = run_sweep(spec, out, client=client, progress=False)
    assert (summary.done, summary.failed, summary.remaining) == (1, 1, 0)
    rows = read_csv(out / "results.csv")
    ok, bad = rows
    assert ok["error"] == "" and ok["outcome"] and ok["sim.dt_s"] == "0.04"
    assert bad["error"].startswith("ParameterError: laser scan period 0.08 s is not a whole number")
    assert bad["outcome"] == "" and bad["mapping_time_s"] == "" and bad["sim.dt_s"] == "0.03"
    doc = json.loads((out / "runs" / f"{bad['key']}.json").read_text())
    assert "Traceback" in doc["traceback"] and "result" not in doc
    # Failed points are retried by default, kept with retry_failed=False.
    kept = run_sweep(spec, out, client=client, progress=False, retry_failed=False)
    assert (kept.ran, kept.skipped, kept.failed) == (0, 2, 1)
    again = run_sweep(spec, out, client=client, progress=False)
    assert (again.ran, again.skipped, again.failed) == (1, 1, 1)


def test_interrupt_writes_what_finished(tiny_sweep, client, tmp_path, monkeypatch):
    spec, full, _ = tiny_sweep
    out = tmp_path / "ctrl-c"
    shutil.copytree(full, out)
    (out / "results.csv").unlink()
    (out / "runs" / f"{point_key(spec.points()[1])}.json").unlink()

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(sweep_mod, "_run_all", interrupted)
    with pytest.raises(SweepInterrupted) as err:
        run_sweep(spec, out, client=client, progress=False)
    assert isinstance(err.value, KeyboardInterrupt)
    s = err.value.summary
    assert s.interrupted and (s.done, s.remaining) == (1, 1)
    assert len(read_csv(out / "results.csv")) == 1
    assert json.loads((out / "sweep.json").read_text())["interrupted"] is True


def test_an_unreachable_scheduler_is_a_sweep_error(tmp_path):
    with pytest.raises(SweepError, match=r"^cannot reach the Dask scheduler at tcp://127.0.0.1:9"):
        run_sweep(
            load_spec("tiny"),
            tmp_path / "x",
            scheduler="tcp://127.0.0.1:9",
            connect_timeout_s=1,
            progress=False,
        )


# -- the table of a real sweep (run_point: test_sweep_point.py; columns: test_sweep_table.py)


def test_collect_rows_ignores_other_specs_runs(tiny_sweep):
    spec, out, _ = tiny_sweep
    other = parse_spec('scenario = "tiny"\nseeds = [5]\n[fixed]\nspeed_fts = 20')
    assert collect_rows(other, out) == []
    assert [r["seed"] for r in collect_rows(spec, out)] == [0, 1]


# -- the command line ----------------------------------------------------------------------


def parse(argv):
    parser = argparse.ArgumentParser(prog="swarmsearch")
    cli_sweep.add_parser(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(argv)


def test_cli_sweep_on_an_existing_cluster(client, tmp_path, capsys):
    out = tmp_path / "cli"
    address = client.scheduler_info()["address"]
    args = parse(["sweep", "tiny", "--out", str(out), "--scheduler", address, "--quiet"])
    assert args.command_run(args) == 0
    assert len(read_csv(out / "results.csv")) == 2
    args = parse(["sweep", "tiny", "--out", str(out), "--dry-run"])
    assert args.command_run(args) == 0
    assert "2 runs (1 speed_fts x 1 aircraft x 2 seeds)" in capsys.readouterr().out


def test_cli_reports_failed_runs_with_exit_1(client, tmp_path, capsys):
    spec_file = tmp_path / "half.toml"
    spec_file.write_text(FAILING)
    address = client.scheduler_info()["address"]
    args = parse(["sweep", str(spec_file), "--out", str(tmp_path / "o"), "--scheduler", address])
    assert args.command_run(args) == 1
    captured = capsys.readouterr()
    assert "1 done, 1 failed" in captured.out
    assert "ParameterError: laser scan period" in captured.out
    # Not a terminal: progress as lines (the last when nothing remains), no bar redraws.
    assert "done 1, failed 1, remaining 0" in captured.err.splitlines()[-1]
    assert "\r" not in captured.err


@pytest.mark.parametrize(
    "argv, message",
    [
        (["sweep", "no-such-spec"], "swarmsearch: error: no-such-spec: unknown spec"),
        (["sweep", "bad.toml"], "swarmsearch: error: bad.toml: seeds: missing required field"),
    ],
)
def test_cli_bad_spec_is_one_line_exit_2(tmp_path, monkeypatch, capsys, argv, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.toml").write_text('scenario = "tiny"\n[fixed]\nspeed_fts = 20\n')
    args = parse(argv)
    assert args.command_run(args) == 2
    err = capsys.readouterr().err
    assert err.startswith(message) and err.count("\n") == 1


def test_cli_workers_and_scheduler_are_exclusive():
    with pytest.raises(SystemExit):
        parse(["sweep", "tiny", "--workers", "2", "--scheduler", "tcp://x:1"])
    with pytest.raises(SystemExit):
        parse(["sweep", "tiny", "--workers", "0"])


def test_a_spec_built_in_code_is_copied_as_equivalent_toml():
    from swarmsearch.experiments.spec import spec_from_dict

    raw = {
        "name": "coded",
        "scenario": ["tiny"],
        "seeds": [2, 5],
        "grid": {"speed_mps": [2.5, 5.0], "search.standoff_m": [6.5, 7]},
        "fixed": {"network": "serial-900mhz", "loss": 0.25},
    }
    spec = spec_from_dict(raw)
    assert spec.text == ""
    again = parse_spec(sweep_mod._spec_text(spec))
    assert [point_key(p) for p in again.points()] == [point_key(p) for p in spec.points()]
    assert again.digest() == spec.digest()


RECORDED = """
name = "recorded"
scenario = "tiny"
seeds = [0, 1]
record = [1]
[fixed]
speed_fts = 20
max_time = 20
"""


def test_a_spec_records_the_runs_of_the_seeds_it_names(client, tmp_path):
    pytest.importorskip("rerun", reason="the view extra (rerun-sdk) is not installed")
    spec = parse_spec(RECORDED)
    assert spec.record == (1,)
    out = tmp_path / "rec"
    run_sweep(spec, out, client=client, progress=False)
    keys = {p["seed"]: point_key(p) for p in spec.points()}
    assert (out / "runs" / f"{keys[1]}.rrd").stat().st_size > 0
    assert not (out / "runs" / f"{keys[0]}.rrd").exists()
    # Recording is no parameter: the runs' keys are those of the same spec without it.
    plain = parse_spec(RECORDED.replace("record = [1]\n", ""))
    assert [point_key(p) for p in plain.points()] == list(keys.values())


@pytest.mark.parametrize(
    ("value", "message"),
    [("[7]", "record[0]: seed 7 is not one of the spec's seeds"), ('"yes"', "record: expected")],
)
def test_a_bad_record_value_is_named(value, message):
    with pytest.raises(Exception, match=message.replace("[", r"\[").replace("]", r"\]")):
        parse_spec(RECORDED.replace("record = [1]", f"record = {value}"))
