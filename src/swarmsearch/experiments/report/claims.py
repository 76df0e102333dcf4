"""The paper's five claims (Simulation Results), each judged on the sweep by a stated rule.

Verdicts: *shown*, *consistent* (the data allow it but do not pin it down),
*suggested (not significant)*, *not shown*, *mixed* (differs between series), and
*not measured in this sweep*. Claims (a)-(c) are judged on the series of the paper's
strategy (:attr:`Analysis.primary_conditions`); the rules are tabled in
``docs/experiments.md``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.experiments.report.analysis import Analysis
from swarmsearch.experiments.report.results import Run
from swarmsearch.experiments.report.stats import CONFIDENCE, percentile_interval

__all__ = [
    "NOT_MEASURED",
    "PAPER_OPTIMUM_FTS",
    "R2_MIN",
    "SEPARATION_TOLERANCE_M",
    "Claim",
    "claim_detection",
    "claim_optimum",
    "claim_quadratic",
    "claim_separation",
    "claim_two_aircraft",
    "evaluate_claims",
]

NOT_MEASURED = "not measured in this sweep"
"""The verdict (and the report's phrase) when the sweep does not hold a claim's data."""
PAPER_OPTIMUM_FTS = (15.0, 20.0)
"""The paper's optimal search speed range, ft/s (Simulation Results, Fig. 11)."""
R2_MIN = 0.8
"""Claim (a): the quadratic must explain at least this share of the per-speed means."""
SEPARATION_TOLERANCE_M = 1.0
"""Claim (e): a closest approach this much below the commanded separation still counts."""


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, and whether this sweep shows it."""

    name: str
    paper: str
    rule: str
    verdict: str
    evidence: str


def _combine(verdicts: list[str], order: Sequence[str]) -> str:
    """One word for several series: the common verdict, else "mixed"."""
    if not verdicts:
        return NOT_MEASURED
    if len(set(verdicts)) == 1:
        return verdicts[0]
    measured = [v for v in verdicts if v in order]
    return "mixed" if measured else verdicts[0]


def claim_quadratic(an: Analysis) -> Claim:
    """(a): mapping time is roughly quadratic in speed (Fig. 11)."""
    rule = (
        f"per series of the paper's strategy: at least 4 speeds, R^2 of the quadratic on the "
        f"per-speed means >= {R2_MIN}, and the {CONFIDENCE:.0%} bootstrap interval of the "
        "leading coefficient a above 0"
    )
    verdicts, lines = [], []
    for (cond, _n), fit in an.fits.items():
        if cond not in an.primary_conditions:
            continue
        q = fit.get("quadratic")
        if q is None or fit["n_speeds"] < 4:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{fit['series']}: only {fit['n_speeds']} speed(s)")
            continue
        lo, hi = fit["a_interval"]
        ok = q.r2_means >= R2_MIN and lo > 0
        verdicts.append("shown" if ok else "not shown")
        lines.append(
            f"{fit['series']}: R^2 {q.r2_means:.2f} (means), a = {q.a:.3g} "
            f"[{lo:.3g}, {hi:.3g}] s/(ft/s)^2: {'shown' if ok else 'not shown'}"
        )
    return Claim(
        "(a) mapping time roughly quadratic in speed",
        '"The relationship between the two seems to be roughly quadratic" (Fig. 11)',
        rule,
        _combine(verdicts, ("shown", "not shown")),
        "; ".join(lines) or "no completed mapping runs",
    )


def claim_optimum(an: Analysis) -> Claim:
    """(b): the speed minimising mapping time lies between 15 and 20 ft/s (Fig. 11)."""
    lo_p, hi_p = PAPER_OPTIMUM_FTS
    rule = (
        f"the {CONFIDENCE:.0%} bootstrap interval of the minimising speed inside "
        f"[{lo_p:g}, {hi_p:g}] ft/s: shown; overlapping it: consistent; disjoint: not shown"
    )
    verdicts, lines = [], []
    for (cond, _n), fit in an.fits.items():
        if cond not in an.primary_conditions:
            continue
        if "v_min" not in fit:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{fit['series']}: only {fit['n_speeds']} speed(s)")
            continue
        lo, hi = fit["v_min_interval"]
        if lo >= lo_p and hi <= hi_p:
            v = "shown"
        elif hi >= lo_p and lo <= hi_p:
            v = "consistent"
        else:
            v = "not shown"
        verdicts.append(v)
        lines.append(f"{fit['series']}: {fit['v_min']:.1f} ft/s [{lo:.1f}, {hi:.1f}]: {v}")
    return Claim(
        "(b) optimum search speed between 15 and 20 ft/s",
        '"it appears the optimal search speed is between 15 and 20 ft/s" (Fig. 11)',
        rule,
        _combine(verdicts, ("shown", "consistent", "not shown")),
        "; ".join(lines) or "no completed mapping runs",
    )


def _gain_difference(t1: list[NDArray], t2: list[NDArray]) -> tuple[NDArray, float]:
    """Relative gains 1 - T2/T1 per speed and (mean end gain - mean middle gain)."""
    g = 1.0 - np.array([b.mean() for b in t2]) / np.array([a.mean() for a in t1])
    return g, float(np.mean(g[[0, -1]]) - np.mean(g[1:-1]))


def claim_two_aircraft(an: Analysis) -> tuple[Claim, list[dict[str, Any]]]:
    """(c): a second aircraft helps most at the ends of the speed range (Fig. 13).

    Also returns, per condition judged, the gain table behind the verdict (keys
    ``condition``, ``speeds_fts``, ``gain``, ``D``, ``D_interval``).
    """
    rule = (
        "relative gain g = 1 - T2/T1 of the mean mapping times; D = mean g at the lowest and "
        "highest speeds - mean g at the others (at least 3 common speeds): shown if the "
        f"{CONFIDENCE:.0%} bootstrap interval of D (seeds resampled) lies above 0, suggested "
        "if D > 0 but the interval reaches 0, not shown if D <= 0"
    )
    verdicts, lines, tables = [], [], []
    for cond in an.primary_conditions:
        s1, s2 = an.series.get((cond, 1)), an.series.get((cond, 2))
        if s1 is None or s2 is None:
            continue
        common = []
        for v in sorted(set(s1.points) & set(s2.points)):
            a = s1.points[v].values("mapping_time_s")
            b = s2.points[v].values("mapping_time_s")
            if len(a) and len(b) and a.mean() > 0:
                common.append((v, a, b))
        name = an.label(cond)
        if len(common) < 3:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{name}: {len(common)} speed(s) flown by both one and two aircraft")
            continue
        speeds = [c[0] for c in common]
        t1, t2 = [c[1] for c in common], [c[2] for c in common]
        g, d = _gain_difference(t1, t2)
        r1 = [an.rng.integers(len(a), size=(an.n_boot, len(a))) for a in t1]
        r2 = [an.rng.integers(len(b), size=(an.n_boot, len(b))) for b in t2]
        m1 = np.stack([a[i].mean(axis=1) for a, i in zip(t1, r1, strict=True)], axis=1)
        m2 = np.stack([b[i].mean(axis=1) for b, i in zip(t2, r2, strict=True)], axis=1)
        gb = 1.0 - m2 / m1
        boot = gb[:, [0, -1]].mean(axis=1) - gb[:, 1:-1].mean(axis=1)
        lo, hi = percentile_interval(boot)
        v = "shown" if lo > 0 else ("suggested (not significant)" if d > 0 else "not shown")
        verdicts.append(v)
        gains = ", ".join(f"{x:g}: {gi:+.0%}" for x, gi in zip(speeds, g, strict=True))
        lines.append(f"{name}: gains {gains}; D = {d:+.2f} [{lo:+.2f}, {hi:+.2f}]: {v}")
        tables.append(
            {
                "condition": name,
                "speeds_fts": speeds,
                "gain": g.tolist(),
                "D": d,
                "D_interval": [lo, hi],
            }
        )
    if not verdicts:
        evidence = "this sweep does not fly both one and two aircraft"
    else:
        evidence = "; ".join(lines)
    claim = Claim(
        "(c) two aircraft help most at the ends of the speed range",
        '"significantly improved at the high and low ends of the simulated speeds, and more '
        'modestly at the mid-range" (Fig. 13)',
        rule,
        _combine(verdicts, ("shown", "suggested (not significant)", "not shown")),
        evidence,
    )
    return claim, tables


def claim_detection(an: Analysis) -> Claim:
    """(d): building detection is accurate in every run."""
    name = "(d) building detection accurate in every run"
    quote = '"accurately identified the set of buildings in every scenario"'
    rule = (
        "recall = precision = 1 in every completed run (a run that never ran detection "
        "counts against, unless it found the fugitive first: searching while mapping)"
    )
    # A run that found him before mapping was over ended before any list was drawn:
    # nothing to judge, not a failure of the detection.
    runs = [r for r in an.runs if not r.found_while_mapping]
    early = len(an.runs) - len(runs)
    have = [r for r in runs if r.get("recall") is not None and r.get("precision") is not None]
    if not have:
        return Claim(name, quote, rule, NOT_MEASURED, "no run reports recall and precision")
    perfect = [r for r in have if r.get("recall") >= 1 - 1e-9 and r.get("precision") >= 1 - 1e-9]
    never = len(runs) - len(have)
    bad = len(have) - len(perfect)
    ok = bad == 0 and never == 0
    parts = [f"{len(perfect)} of {len(runs)} runs perfect"]
    iou = [x for r in have if (x := r.get("mean_iou")) is not None]
    if iou:
        parts[0] += f" (footprint IoU mean {np.mean(iou):.2f})"
    if bad:
        worst_r = min(r.get("recall") for r in have)
        worst_p = min(r.get("precision") for r in have)
        parts.append(f"{bad} imperfect (lowest recall {worst_r:.2f}, precision {worst_p:.2f})")
    if never:
        parts.append(f"{never} never ran detection")
    if early:
        parts.append(f"{early} found him while mapping, before any detection (not judged)")
    return Claim(name, quote, rule, "shown" if ok else "not shown", "; ".join(parts))


def claim_separation(an: Analysis) -> Claim:
    """(e): the aircraft keep their commanded separation (Fig. 14)."""
    name = "(e) separation kept"
    quote = (
        '"The graph also confirms that the simple collision avoidance logic is effective" (Fig. 14)'
    )
    rule = (
        f"in every run with two or more aircraft, the closest approach >= the commanded "
        f"separation - {SEPARATION_TOLERANCE_M:g} m"
    )
    have = [r for r in an.runs if r.aircraft >= 2 and r.get("separation_min_m") is not None]
    if not have:
        evidence = "no run with two or more aircraft reports its closest approach"
        return Claim(name, quote, rule, NOT_MEASURED, evidence)

    def margin(r: Run) -> float:
        return r.get("separation_min_m") - r.commanded_separation_m

    short = [
        r
        for r in have
        if r.get("separation_min_m") < r.commanded_separation_m - SEPARATION_TOLERANCE_M
    ]
    closest = min(have, key=margin)
    evidence = (
        f"{len(have) - len(short)} of {len(have)} runs kept it; closest "
        f"{closest.get('separation_min_m'):.1f} m against "
        f"{closest.commanded_separation_m:.1f} m commanded"
    )
    return Claim(name, quote, rule, "not shown" if short else "shown", evidence)


def evaluate_claims(an: Analysis) -> tuple[list[Claim], list[dict[str, Any]]]:
    """The five claims (a)-(e) in order, and the two-aircraft gain tables behind (c)."""
    two, gains = claim_two_aircraft(an)
    return [
        claim_quadratic(an),
        claim_optimum(an),
        two,
        claim_detection(an),
        claim_separation(an),
    ], gains
