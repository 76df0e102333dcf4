"""The strategy study's claims (s1)-(s8), judged on small purpose-made result tables."""

import json

import pytest

from swarmsearch.experiments.report import write_report
from swarmsearch.experiments.report.claims import NOT_MEASURED
from swarmsearch.experiments.report.fugitive_claims import found_against_speed
from swarmsearch.experiments.report.stats import welch_interval, wilson_interval
from swarmsearch.experiments.report.strategy_claims import evaluate_strategy_claims, strategy_role
from swarmsearch.paper import FT_M

from .sweeps import PNG, analyse, write_csv

COLUMNS = [
    "key", "scenario", "strategy", "aircraft", "speed_mps", "speed_fts", "sensor", "network",
    "seed", "loss", "fugitive_moves", "fugitive_speed", "outcome", "stop_reason",
    "mapping_time_s", "mission_time_s", "found_time_s", "separation_min_m",
    "separation_commanded_m", "fugitive_speed_mps", "fugitive_move_rate_per_s",
    "fugitive_found", "fugitive_found_how", "fugitive_in_sight_fraction", "error",
]  # fmt: skip
# mckenna, 2 aircraft, 20 ft/s, laser: the lower bound is the reach bound, about 34 s.
BOUND_S = 34.1


def row(strategy, seed, t, *, n=2, v=20, loss="", moving=False, fspeed="", **extra):
    """One run's row: mapping time ``t`` s (None: unfinished), found 100 s later."""
    out = {
        "key": f"{strategy}-{n}-{v}-{loss}-{moving}-{fspeed}-{seed}",
        "scenario": "mckenna",
        "strategy": strategy,
        "aircraft": n,
        "speed_mps": repr(v * FT_M),
        "speed_fts": v,
        "sensor": "laser",
        "network": "ethernet-11mbps",
        "seed": seed,
        "loss": loss,
        "fugitive_moves": "true" if moving else "false",
        "fugitive_speed": fspeed,
        "outcome": "CORRAL",
        "stop_reason": "mission_complete",
        "mapping_time_s": "" if t is None else repr(float(t)),
        "mission_time_s": repr(float(t or 0) + 150.0),
        "found_time_s": repr(float(t or 0) + 100.0),
        "separation_min_m": "" if n == 1 else 23.5,
        "separation_commanded_m": "" if n == 1 else 22.86,
        "error": "",
    }
    out.update(extra)
    return out


JITTER = (0.0, 1.0, -1.0, 0.5, -0.5)


def mapping_rows(means, *, n=2, seeds=5, jitter=JITTER, **kw):
    """Rows of each strategy at its mean mapping time, a small jitter in percent per seed
    (shifted by one seed from one strategy to the next, so paired differences vary)."""
    return [
        row(s, k, m * (1 + 0.01 * jitter[(k + i) % len(jitter)]), n=n, **kw)
        for i, (s, m) in enumerate(means.items())
        for k in range(seeds)
    ]


def claims_of(tmp_path, rows):
    an = analyse(write_csv(tmp_path, rows, COLUMNS))
    claims, tables = evaluate_strategy_claims(an)
    return {c.name[:4]: c for c in claims}, tables


PASSING = {"voronoi": 80.0, "lawnmower": 62.0, "frontier": 110.0, "partition": 50.0}


def test_roles_of_the_built_in_strategies():
    roles = {s: strategy_role(s) for s in ("voronoi", "lawnmower", "frontier", "partition")}
    assert roles == {"voronoi": "paper", "lawnmower": "baseline", "frontier": "baseline",
                     "partition": "coordinated"}  # fmt: skip
    assert strategy_role("sweep") == "coordinated"
    assert strategy_role("no-such-plugin") == "baseline"


def test_a_clear_win_is_shown(tmp_path):
    by, _ = claims_of(tmp_path, mapping_rows(PASSING))
    assert by["(s1)"].verdict == "shown"  # 1 - 50/80 = 37.5 %
    assert "partition against voronoi: +37.5%" in by["(s1)"].evidence
    assert by["(s2)"].verdict == "shown"  # 1 - 50/62 = 19 %, the lawnmower the best baseline
    assert "partition against lawnmower: +19.4%" in by["(s2)"].evidence
    assert by["(s3)"].verdict == "shown"  # about 34.1 / 50 = 0.68
    assert "partition: 0.6" in by["(s3)"].evidence
    assert "25%" in by["(s1)"].rule and "t interval excludes 0" in by["(s1)"].rule


def test_a_small_win_is_not_shown(tmp_path):
    means = {"voronoi": 80.0, "lawnmower": 75.0, "partition": 70.0}
    by, _ = claims_of(tmp_path, mapping_rows(means))
    assert by["(s1)"].verdict == "not shown"  # 12.5 %, significant but short of 25 %
    assert by["(s2)"].verdict == "not shown"  # 6.7 %
    assert by["(s3)"].verdict == "not shown"  # 34.1 / 70 = 0.49


def test_a_big_but_noisy_win_is_only_suggested(tmp_path):
    times = {"voronoi": [80, 80, 80], "partition": [40, 95, 40]}
    rows = [row(s, k, t) for s, ts in times.items() for k, t in enumerate(ts)]
    by, _ = claims_of(tmp_path, rows)
    assert by["(s1)"].verdict == "suggested (not significant)"  # mean 27 %, interval reaches 0


def test_missing_data_is_not_measured(tmp_path):
    # the paper's rule alone, one aircraft, 10 ft/s: nothing to judge
    by, tables = claims_of(tmp_path, mapping_rows({"voronoi": 80.0}, n=1, v=10))
    assert set(by) == {"(s1)", "(s2)", "(s3)", "(s4)", "(s5)", "(s6)", "(s7)", "(s8)"}
    for name, claim in by.items():
        assert claim.verdict == NOT_MEASURED, (name, claim.evidence)
        assert claim.rule
    assert tables["found_against_speed"] == []


def test_no_baseline_leaves_s2_unmeasured(tmp_path):
    by, _ = claims_of(tmp_path, mapping_rows({"voronoi": 80.0, "partition": 50.0}))
    assert by["(s1)"].verdict == "shown"
    assert by["(s2)"].verdict == NOT_MEASURED and "no baseline" in by["(s2)"].evidence


def test_gain_growing_with_the_team(tmp_path):
    rows = []
    for n, saving in ((2, 0.30), (4, 0.36), (8, 0.42)):
        rows += mapping_rows({"voronoi": 80.0, "partition": 80.0 * (1 - saving)}, n=n)
    by, tables = claims_of(tmp_path, rows)
    assert by["(s4)"].verdict == "shown"
    (t,) = tables["gain_by_team"]
    assert t["strategy"] == "partition" and t["aircraft"] == [2, 4, 8]
    assert t["gain"] == pytest.approx([0.30, 0.36, 0.42], abs=0.01)


def test_gain_shrinking_with_the_team(tmp_path):
    rows = []
    for n, saving in ((2, 0.30), (8, 0.10)):
        rows += mapping_rows({"voronoi": 80.0, "partition": 80.0 * (1 - saving)}, n=n)
    by, _ = claims_of(tmp_path, rows)
    assert by["(s4)"].verdict == "not shown" and "d = -20.0%" in by["(s4)"].evidence


def test_lossy_runs_every_strategy_completing_no_worse(tmp_path):
    rows = mapping_rows(PASSING, loss="0.01")
    rows += mapping_rows({"voronoi": 100.0, "partition": 98.0, "lawnmower": 101.0}, loss="0.5",
                         jitter=(0.0, 6.0, -6.0, 3.0, -3.0))  # fmt: skip
    by, _ = claims_of(tmp_path, rows)
    assert by["(s5)"].verdict == "shown", by["(s5)"].evidence
    assert "lawnmower 5/5" in by["(s5)"].evidence
    # the lossy runs are left out of the mapping claims: still the nominal win
    assert by["(s1)"].verdict == "shown"


def test_lossy_run_timing_out_or_a_slower_strategy_is_not_shown(tmp_path):
    rows = mapping_rows({"voronoi": 100.0, "partition": 98.0}, loss="0.5")
    rows[-1].update(outcome="TIMEOUT", stop_reason="time_limit")
    by, _ = claims_of(tmp_path, rows)
    assert by["(s5)"].verdict == "not shown" and "partition 4/5" in by["(s5)"].evidence
    slow = mapping_rows({"voronoi": 100.0, "partition": 130.0}, loss="0.5")
    by, _ = claims_of(tmp_path / "slow", slow)
    assert by["(s5)"].verdict == "not shown" and "significantly slower: partition" in (
        by["(s5)"].evidence
    )


def test_separation_per_strategy(tmp_path):
    rows = mapping_rows(PASSING)
    by, _ = claims_of(tmp_path, rows)
    assert by["(s6)"].verdict == "shown" and "partition 5/5" in by["(s6)"].evidence
    rows[-1]["separation_min_m"] = 15.0
    by, _ = claims_of(tmp_path / "close", rows)
    assert by["(s6)"].verdict == "not shown"
    assert "partition 4/5 (closest 15.0 m against 22.9 m)" in by["(s6)"].evidence


def moving_rows(found_by_speed, *, strategy="partition", runs=10):
    """Moving-fugitive runs: ``found_by_speed`` maps his speed (m/s) to runs found."""
    rows = []
    for speed, found in found_by_speed.items():
        for k in range(runs):
            hit = k < found
            rows.append(
                row(strategy, k, 90.0, moving=True, fspeed=speed, fugitive_speed_mps=speed,
                    fugitive_move_rate_per_s=1 / 120, fugitive_found="true" if hit else "false",
                    fugitive_found_how=("open" if k % 2 else "inside") if hit else "",
                    found_time_s=repr(150.0 + k) if hit else "",
                    fugitive_in_sight_fraction=0.9 if hit else "")
            )  # fmt: skip
    return rows


def test_moving_fugitive_found_at_the_default_speed(tmp_path):
    rows = moving_rows({0.5: 10, 1.5: 9, 3.0: 6})
    by, tables = claims_of(tmp_path, rows)
    assert by["(s7)"].verdict == "shown" and "9/10 (90%" in by["(s7)"].evidence
    table = tables["found_against_speed"]
    assert [(t["fugitive_speed_mps"], t["found"], t["runs"]) for t in table] == [
        (0.5, 10, 10), (1.5, 9, 10), (3.0, 6, 10)
    ]  # fmt: skip
    t = table[1]
    assert t["fraction"] == pytest.approx(0.9) and t["found_in_open"] == 4
    assert t["median_found_s"] == pytest.approx(154.0) and t["in_sight_mean"] == pytest.approx(0.9)
    lo, hi = t["interval"]
    assert lo < 0.9 < hi
    # moving-fugitive runs are not nominal: nothing for the mapping claims
    assert by["(s1)"].verdict == NOT_MEASURED


def test_moving_fugitive_missed_too_often_and_a_failed_run_counts(tmp_path):
    by, _ = claims_of(tmp_path, moving_rows({1.5: 8}))
    assert by["(s7)"].verdict == "not shown"
    rows = moving_rows({1.5: 10})
    rows[0].update(error="RuntimeError: boom", mapping_time_s="", found_time_s="",
                   fugitive_speed_mps="", fugitive_found="")  # fmt: skip
    rows[1].update(error="RuntimeError: boom", mapping_time_s="", found_time_s="",
                   fugitive_speed_mps="", fugitive_found="")  # fmt: skip
    by, tables = claims_of(tmp_path / "failed", rows)
    assert by["(s7)"].verdict == "not shown" and "8/10" in by["(s7)"].evidence
    assert tables["found_against_speed"][0]["runs"] == 10


def test_moving_fugitive_only_at_other_speeds_is_not_measured(tmp_path):
    by, tables = claims_of(tmp_path, moving_rows({3.0: 10}))
    assert by["(s7)"].verdict == NOT_MEASURED and "default speeds" in by["(s7)"].evidence
    assert len(tables["found_against_speed"]) == 1


def test_welch_interval_of_unequal_groups():
    d, lo, hi = welch_interval([1.0, 2.0, 3.0, 4.0], [0.0, 0.0, 1.0])
    assert d == pytest.approx(2.5 - 1 / 3) and lo < d < hi
    d, lo, hi = welch_interval([1.0], [0.0, 1.0])
    assert d == pytest.approx(0.5) and lo != lo  # nan: no interval from one value


def test_report_has_the_claims_table_and_the_found_fraction_figure(tmp_path):
    rows = mapping_rows(PASSING) + moving_rows({0.5: 10, 1.5: 9, 3.0: 7})
    folder = write_csv(tmp_path / "sweep", rows, COLUMNS)
    path = write_report(folder, n_boot=50)
    md = path.read_text()
    assert "## Strategy claims" in md
    assert "| claim | verdict | rule | this sweep |" in md
    for name in ("(s1)", "(s2)", "(s3)", "(s4)", "(s5)", "(s6)", "(s7)"):
        assert f"| {name} " in md
    assert f"**{NOT_MEASURED}**" in md  # (s4), (s5): not in this sweep
    assert "## A fugitive who moves: found against his speed" in md
    assert "![Found fraction against the fugitive's speed" in md
    png = path.parent / "fugitive_speed.png"
    assert png.read_bytes()[:8] == PNG
    summary = json.loads((path.parent / "summary.json").read_text())
    got = {c["name"][:4]: c["verdict"] for c in summary["strategy_claims"]}
    assert got["(s1)"] == "shown" and got["(s7)"] == "shown"
    assert [r["found"] for r in summary["found_against_speed"]] == [10, 9, 7]


def test_a_sweep_without_moving_runs_draws_no_fugitive_figure(tmp_path):
    folder = write_csv(tmp_path / "sweep", mapping_rows(PASSING), COLUMNS)
    path = write_report(folder, n_boot=50)
    assert not (path.parent / "fugitive_speed.png").exists()
    assert "no run with `fugitive_moves`" in path.read_text()
    assert found_against_speed(analyse(folder)) == []


def test_wilson_interval_of_a_proportion():
    lo, hi = wilson_interval(9, 10)
    assert lo == pytest.approx(0.596, abs=1e-3) and hi == pytest.approx(0.982, abs=1e-3)
    assert wilson_interval(0, 5)[0] == 0.0 and wilson_interval(5, 5)[1] == 1.0
