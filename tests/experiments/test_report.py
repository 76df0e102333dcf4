"""The sweep report: statistics, claims, figures, and clear errors for a bad table."""

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from swarmsearch.cli.report import add_parser, run
from swarmsearch.experiments.bounds import lower_bound
from swarmsearch.experiments.report import (
    Analysis,
    ReportError,
    bootstrap_quadratic,
    evaluate_claims,
    fit_quadratic,
    minimising_speed,
    read_results,
    t_interval,
    write_report,
)
from swarmsearch.paper import FT_M
from swarmsearch.world import load_scenario

PNG = b"\x89PNG\r\n\x1a\n"
COLUMNS = [
    "key", "scenario", "strategy", "aircraft", "speed_mps", "speed_fts", "sensor",
    "network", "seed", "outcome", "stop_reason", "mapping_time_s", "mission_time_s",
    "observed_fraction", "recall", "precision", "mean_iou", "found_time_s",
    "separation_min_m", "separation_commanded_m", "separation_time_below_s",
    "comms_bytes", "comms_bytes_per_s", "terrain_cells_per_update_mean", "wall_time_s",
    "error",
]  # fmt: skip
SPEEDS = (5, 10, 15, 20, 25, 30)
# T = a (v - 17.5)^2 + c per aircraft count: the paper's shape, optimum at 17.5 ft/s.
TRUTH = {1: (2.0, 300.0), 2: (1.2, 220.0)}


def make_rows(
    *,
    speeds=SPEEDS,
    seeds=3,
    aircraft=(1, 2),
    strategies=("voronoi", "lawnmower"),
    scenario="mckenna",
    noise=8.0,
    time=None,
):
    """Synthetic runs: by default the known quadratic plus Gaussian noise."""
    rng = np.random.default_rng(7)
    rows = []
    for strategy in strategies:
        for n in aircraft:
            for v in speeds:
                for seed in range(seeds):
                    if time is None:
                        a, c = TRUTH[n]
                        t = a * (v - 17.5) ** 2 + c + (strategy != "voronoi") * 40.0
                    else:
                        t = time(scenario, n, v)
                    t += rng.normal(0.0, noise)
                    rows.append(
                        {
                            "key": f"{scenario}-{strategy}-{n}-{v}-{seed}",
                            "scenario": scenario,
                            "strategy": strategy,
                            "aircraft": n,
                            "speed_mps": repr(v * FT_M),
                            "speed_fts": v,
                            "sensor": "laser",
                            "network": "ethernet-11mbps",
                            "seed": seed,
                            "outcome": "CORRAL",
                            "stop_reason": "mission_complete",
                            "mapping_time_s": repr(t),
                            "mission_time_s": repr(t + 150.0),
                            "observed_fraction": 0.98,
                            "recall": 1.0,
                            "precision": 1.0,
                            "mean_iou": 0.8,
                            "found_time_s": repr(t + 100.0),
                            "separation_min_m": "" if n == 1 else 24.0 + rng.random(),
                            "separation_commanded_m": "" if n == 1 else 22.86,
                            "separation_time_below_s": "" if n == 1 else 0.0,
                            "comms_bytes": 900.0 * n * t,
                            "comms_bytes_per_s": 900.0 * n,
                            "terrain_cells_per_update_mean": 40.0,
                            "wall_time_s": 2.0,
                            "error": "",
                        }
                    )
    return rows


def write_csv(folder: Path, rows, columns=COLUMNS) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.DictWriter(f, columns, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    return folder


def analyse(folder: Path, n_boot=300) -> Analysis:
    runs, columns = read_results(folder / "results.csv")
    return Analysis(runs, columns, sweep_dir=folder, n_boot=n_boot, seed=0)


def verdicts(an: Analysis) -> dict[str, str]:
    claims, _ = evaluate_claims(an)
    return {c.name[:3]: c.verdict for c in claims}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    folder = write_csv(tmp_path_factory.mktemp("sweep"), make_rows())
    path = write_report(folder)
    return folder, path, json.loads((path.parent / "summary.json").read_text())


# -- the full report on the known quadratic ---------------------------------------


def test_the_report_recovers_the_quadratic_and_the_optimum(report):
    _, _, summary = report
    fits = {f["series"]: f for f in summary["fits"]}
    for n, (a, c) in TRUTH.items():
        f = fits[f"voronoi, {n} aircraft"]
        # a (v - 17.5)^2 + c = a v^2 - 35 a v + (306.25 a + c)
        assert f["a"] == pytest.approx(a, rel=0.05)
        assert f["b"] == pytest.approx(-35 * a, rel=0.05)
        assert f["c"] == pytest.approx(306.25 * a + c, rel=0.05)
        assert f["r2_means"] > 0.98
        assert f["v_min_fts"] == pytest.approx(17.5, abs=0.5)
        lo, hi = f["v_min_interval_fts"]
        assert 17.0 < lo <= f["v_min_fts"] <= hi < 18.0


def test_the_report_shows_claims_a_and_b_and_the_rest(report):
    _, _, summary = report
    got = {c["name"][:3]: c["verdict"] for c in summary["claims"]}
    assert got["(a)"] == "shown"
    assert got["(b)"] == "shown"
    assert got["(d)"] == "shown"
    assert got["(e)"] == "shown"
    # T2/T1 with T = a(v - 17.5)^2 + c: the gain is largest at the ends by construction
    assert got["(c)"] == "shown"


def test_every_promised_figure_and_section_is_written(report):
    folder, path, _ = report
    assert path == folder / "report" / "report.md"
    for name in (
        "mapping_time", "fit", "optimum", "mission_time", "separation", "comms",
        "bounds", "scale_free", "baselines",
    ):  # fmt: skip
        png = folder / "report" / f"{name}.png"
        assert png.read_bytes()[:8] == PNG, name
    md = path.read_text()
    for section in (
        "## Claims", "## Mapping time against speed", "## Quadratic fit and the optimum speed",
        "## Two aircraft against one", "## Mission time and time to find the fugitive",
        "## Separation", "## Communication", "## Lower bound and efficiency",
        "## Scale-independent measure", "## Baselines", "## Failed runs",
    ):  # fmt: skip
        assert section in md, section
    assert "Only one scenario (mckenna)" in md
    assert "![" in md and "(mapping_time.png)" in md


def test_every_run_gets_its_lower_bound_and_efficiency(report):
    folder, _, summary = report
    with open(folder / "report" / "bounds.csv") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == summary["runs"] == 72
    b = lower_bound(load_scenario("mckenna"), speed_mps=5 * FT_M, n_aircraft=2, sensor="laser")
    row = next(r for r in rows if r["aircraft"] == "2" and float(r["speed_fts"]) == 5)
    assert float(row["bound_s"]) == pytest.approx(b.bound_s, rel=1e-5)
    eff = float(row["efficiency"])
    assert eff == pytest.approx(b.bound_s / float(row["mapping_time_s"]), rel=1e-4)
    sf = float(row["scale_free_time"])
    assert sf == pytest.approx(float(row["mapping_time_s"]) / b.sweep_s, rel=1e-4)
    assert summary["efficiency"]["above_1"] == 0


def test_the_report_is_reproducible(report, tmp_path):
    folder, path, summary = report
    again = write_report(folder, out_dir=tmp_path / "again")
    assert json.loads((again.parent / "summary.json").read_text()) == summary
    assert again.read_text() == path.read_text()


# -- claims on purpose-made data --------------------------------------------------------


def test_a_linear_trend_is_not_called_quadratic(tmp_path):
    rows = make_rows(strategies=("voronoi",), time=lambda s, n, v: 900.0 - 20.0 * v)
    an = analyse(write_csv(tmp_path, rows))
    got = verdicts(an)
    assert got["(a)"] == "not shown"
    assert got["(b)"] == "not shown"  # the minimum sits at 30 ft/s, outside 15-20


def test_gains_largest_mid_range_do_not_show_claim_c(tmp_path):
    def t(scenario, n, v):
        base = 2.0 * (v - 17.5) ** 2 + 300.0
        return base if n == 1 else base * (0.9 - 0.3 * (v in (15, 20)))

    got = verdicts(analyse(write_csv(tmp_path, make_rows(strategies=("voronoi",), time=t))))
    assert got["(c)"] == "not shown"


def test_imperfect_detection_and_a_close_pass_are_reported(tmp_path):
    rows = make_rows(strategies=("voronoi",))
    rows[0]["recall"] = 0.75
    close = next(r for r in rows if r["aircraft"] == 2)
    close["separation_min_m"] = 12.0
    an = analyse(write_csv(tmp_path, rows))
    claims, _ = evaluate_claims(an)
    by = {c.name[:3]: c for c in claims}
    assert by["(d)"].verdict == "not shown" and "1 imperfect" in by["(d)"].evidence
    assert by["(e)"].verdict == "not shown" and "12.0 m" in by["(e)"].evidence


def test_one_aircraft_count_and_one_strategy_are_not_measured(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(1,))
    folder = write_csv(tmp_path, rows)
    path = write_report(folder, n_boot=200)
    summary = json.loads((path.parent / "summary.json").read_text())
    got = {c["name"][:3]: c["verdict"] for c in summary["claims"]}
    assert got["(c)"] == got["(e)"] == "not measured in this sweep"
    assert got["(a)"] == "shown"
    assert not (path.parent / "separation.png").exists()
    assert not (path.parent / "baselines.png").exists()
    md = path.read_text()
    assert "Only one strategy (voronoi)" in md
    assert "separation.png" not in md and "Closest approach" in md


def test_too_few_speeds_for_a_quadratic(tmp_path):
    an = analyse(write_csv(tmp_path, make_rows(strategies=("voronoi",), speeds=(10, 20))))
    got = verdicts(an)
    assert got["(a)"] == got["(b)"] == "not measured in this sweep"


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


def test_failed_runs_are_listed_and_left_out(tmp_path):
    rows = make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2)
    bad = dict(rows[0], key="deadbeef", seed=9, mapping_time_s="", mission_time_s="oops",
               error="RuntimeError: the solver diverged\nTraceback ...")  # fmt: skip
    folder = write_csv(tmp_path, [*rows, bad])
    path = write_report(folder, n_boot=100)
    md = path.read_text()
    failed = md.split("## Failed runs")[1]
    assert "deadbeef" in failed and "RuntimeError: the solver diverged" in failed
    assert "Traceback" not in failed
    summary = json.loads((path.parent / "summary.json").read_text())
    assert summary["runs"] == len(rows) + 1 and summary["failed"] == 1
    assert 9 not in summary["seeds"]


def test_unknown_columns_are_parameters_unless_they_vary_with_the_seed(tmp_path):
    rng = np.random.default_rng(3)
    rows = []
    for standoff in (5.0, 9.0):
        for r in make_rows(strategies=("voronoi",), aircraft=(1,), seeds=2):
            rows.append(r | {"search.standoff_m": standoff, "gadgets": rng.random()})
    folder = write_csv(tmp_path, rows, [*COLUMNS, "search.standoff_m", "gadgets"])
    runs, columns = read_results(folder / "results.csv")
    assert "search.standoff_m" in columns["parameters"]
    assert "gadgets" in columns["metrics"]
    an = Analysis(runs, columns, sweep_dir=folder, n_boot=50, seed=0)
    assert len(an.conditions) == 2
    assert {an.label(c) for c in an.conditions} == {
        "voronoi, search.standoff_m=5.0",
        "voronoi, search.standoff_m=9.0",
    }


# -- statistics -------------------------------------------------------------------------


def test_t_interval_matches_the_textbook():
    m, h = t_interval([10.0, 12.0, 14.0])
    assert m == 12.0 and h == pytest.approx(4.303 * 2 / np.sqrt(3), rel=1e-3)
    m1, h1 = t_interval([5.0])
    assert m1 == 5.0 and np.isnan(h1)
    with pytest.raises(ValueError, match="values"):
        t_interval([])


def test_quadratic_fit_is_exact_on_a_parabola_and_refuses_two_speeds():
    v = np.repeat([5.0, 10.0, 15.0, 20.0], 2)
    q = fit_quadratic(v, 3 * (v - 12) ** 2 + 7)
    assert (q.a, q.b, q.c) == pytest.approx((3.0, -72.0, 439.0))
    assert q.r2_runs == pytest.approx(1.0) and q.n_speeds == 4 and q.n_runs == 8
    with pytest.raises(ValueError, match="3 distinct speeds"):
        fit_quadratic([5.0, 5.0, 10.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "a, b, expected", [(1.0, -35.0, 17.5), (1.0, -100.0, 30.0), (1.0, 0.0, 5.0), (-1.0, 0.0, 30.0)]
)
def test_minimising_speed_is_the_clipped_vertex_or_the_best_speed(a, b, expected):
    assert minimising_speed(a, b, [5.0, 10.0, 30.0], [9.0, 8.0, 7.0]) == expected


def test_bootstrap_is_seeded_and_brackets_the_truth():
    rng = np.random.default_rng(0)
    v = np.repeat(np.array(SPEEDS, dtype=float), 4)
    t = 2.0 * (v - 17.5) ** 2 + 300.0 + rng.normal(0, 10, len(v))
    a1, m1 = bootstrap_quadratic(v, t, rng=np.random.default_rng(1), n_boot=400)
    a2, m2 = bootstrap_quadratic(v, t, rng=np.random.default_rng(1), n_boot=400)
    assert np.array_equal(a1, a2) and np.array_equal(m1, m2)
    assert np.percentile(m1, 2.5) < 17.5 < np.percentile(m1, 97.5)
    assert np.all((m1 >= 5) & (m1 <= 30))


# -- bad input ----------------------------------------------------------------------------


@pytest.mark.parametrize(
    "content, fragment",
    [
        (None, "no such file"),
        ("", "empty"),
        (",".join(COLUMNS) + "\n", "no runs"),
        ("scenario,aircraft,seed\nmckenna,1,0\n", "missing column(s) mapping_time_s"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,5,fast\n",
         "line 2: column mapping_time_s: expected a number, got 'fast'"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,one,0,5,10\n",
         "column aircraft"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,5\n",
         "line 2: expected 5 fields, got 4"),
        ("scenario,aircraft,seed,speed_fts,mapping_time_s\nmckenna,1,0,-5,10\n",
         "positive speed"),
    ],
)  # fmt: skip
def test_a_bad_table_gives_a_one_line_error(tmp_path, content, fragment):
    if content is not None:
        (tmp_path / "results.csv").write_text(content)
    with pytest.raises(ReportError, match=None) as err:
        write_report(tmp_path)
    message = str(err.value)
    assert fragment in message and "\n" not in message
    assert "results.csv" in message


def _cli(argv):
    import argparse

    parser = argparse.ArgumentParser(prog="swarmsearch")
    add_parser(parser.add_subparsers(dest="command"))
    return run(parser.parse_args(argv))


def test_cli_writes_the_report_and_says_where(tmp_path, capsys):
    folder = write_csv(tmp_path / "sweep", make_rows(strategies=("voronoi",), seeds=2))
    out = tmp_path / "elsewhere"
    assert _cli(["report", str(folder), "--out", str(out), "--bootstrap", "100"]) == 0
    text = capsys.readouterr().out
    assert str(out / "report.md") in text and "(b) optimum" in text
    assert (out / "mapping_time.png").read_bytes()[:8] == PNG


@pytest.mark.parametrize("make", ["missing", "empty", "malformed", "nofolder", "csv-named"])
def test_cli_bad_input_is_one_line_on_stderr_with_status_2(tmp_path, capsys, make):
    folder = tmp_path / "sweep"
    if make != "nofolder":
        folder.mkdir()
    if make == "empty":
        (folder / "results.csv").write_text("")
    elif make in ("malformed", "csv-named"):
        (folder / "results.csv").write_text("scenario,aircraft\nmckenna,1\n")
    target = folder / "results.csv" if make == "csv-named" else folder
    assert _cli(["report", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("swarmsearch: error: ") and err.count("\n") == 1
    if make in ("malformed", "csv-named"):
        assert "missing column(s)" in err
