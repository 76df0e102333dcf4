"""The paper's five claims, judged on a known quadratic and on purpose-made data."""

import pytest

from swarmsearch.experiments.report import evaluate_claims
from swarmsearch.experiments.report.claims import NOT_MEASURED

from .sweeps import TRUTH, analyse, make_rows, verdicts, write_csv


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


def test_too_few_speeds_for_a_quadratic(tmp_path):
    an = analyse(write_csv(tmp_path, make_rows(strategies=("voronoi",), speeds=(10, 20))))
    got = verdicts(an)
    assert got["(a)"] == got["(b)"] == NOT_MEASURED


def test_the_gain_table_behind_claim_c(tmp_path):
    an = analyse(write_csv(tmp_path, make_rows(strategies=("voronoi",), noise=0.0, seeds=2)))
    _, gains = evaluate_claims(an)
    (g,) = gains
    assert g["condition"] == "voronoi" and g["speeds_fts"] == [5, 10, 15, 20, 25, 30]
    # noise-free: g = 1 - T2/T1 exactly, T_n = a_n (v - 17.5)^2 + c_n
    (a1, c1), (a2, c2) = TRUTH[1], TRUTH[2]
    for v, gain in zip(g["speeds_fts"], g["gain"], strict=True):
        assert gain == pytest.approx(1 - (a2 * (v - 17.5) ** 2 + c2) / (a1 * (v - 17.5) ** 2 + c1))
    lo, hi = g["D_interval"]
    assert lo == pytest.approx(g["D"]) == pytest.approx(hi)  # no noise, no spread
