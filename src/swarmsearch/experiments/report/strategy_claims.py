"""The strategy study's claims (issue 15), each judged on the sweep by a stated rule.

Beside the paper's five claims (:mod:`~swarmsearch.experiments.report.claims`), a
sweep of the mapping strategies (the ``baselines`` and ``strategies`` studies, the
``moving-fugitive`` study) is judged against issue 15's "done when":

====  =========================================================================
(s1)  the best coordinated strategy maps >= 25 % faster than the paper's rule
(s2)  ... and >= 10 % faster than the best baseline (2 aircraft, 20 ft/s)
(s3)  its efficiency (lower bound / mapping time) is >= 0.6
(s4)  its gain over the paper's rule grows, not shrinks, from 2 to 8 aircraft
(s5)  with 50 % message loss every strategy completes, no worse than the paper's
      uncoordinated rule
(s6)  every strategy keeps the separation in every run
(s7)  a fugitive who moves is found in >= 90 % of runs at the default speeds
(s8)  the whole mission, the fugitive in each building in turn, is >= 30 % shorter
      with the best combination of options than with the paper's rules
====  =========================================================================

and :func:`~swarmsearch.experiments.report.fugitive_claims.found_against_speed` tables
the found fraction against his speed (the report's table and figure; (s7) and that
table live in :mod:`~swarmsearch.experiments.report.fugitive_claims`; (s8) in
:mod:`~swarmsearch.experiments.report.mission_claims`). The verdicts
are the paper claims' words; a claim whose runs the sweep does not hold is
:data:`~swarmsearch.experiments.report.claims.NOT_MEASURED`.

Which strategy is which: ``voronoi`` is the paper's rule (and the *uncoordinated* rule
the coordinated ones fall back to); a strategy is *coordinated* when its planner is a
:class:`~swarmsearch.planning.strategies.TeamAwareStrategy` (it is told the team's
positions: ``partition``, ``sweep``, and any plugin that asks), else a *baseline*
(``lawnmower``, ``frontier``). Mapping claims (s1)-(s4) use the *nominal* runs: a
fugitive who does not move and no more than :data:`NOMINAL_LOSS_MAX` frame loss.
Every comparison is paired by seed (the same seed gives every strategy the same start
and random draws) within one *context*: the same scenario, sensors, network and other
parameters. No draw is random here: the intervals are Student-t (paired) and Welch,
so the paper claims' bootstrap draws are unchanged.
"""

from __future__ import annotations

import functools
import math
from collections import defaultdict
from collections.abc import Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.experiments.report.analysis import Analysis, seed_means
from swarmsearch.experiments.report.claim_rules import (
    NOMINAL_LOSS_MAX,
    TOL,
    at_least,
    combine_verdicts,
    interval,
    nominal,
    pct,
    significant,
)
from swarmsearch.experiments.report.claims import NOT_MEASURED, SEPARATION_TOLERANCE_M, Claim
from swarmsearch.experiments.report.fugitive_claims import (
    claim_moving_fugitive,
    float_param,
    found_against_speed,
    moves,
)
from swarmsearch.experiments.report.mission_claims import claim_whole_mission
from swarmsearch.experiments.report.results import PAPER_STRATEGY, Run
from swarmsearch.experiments.report.stats import CONFIDENCE, welch_interval

__all__ = [
    "EFFICIENCY_MIN",
    "GAIN_VS_BASELINE",
    "GAIN_VS_PAPER",
    "LOSS_STUDIED",
    "NOMINAL_LOSS_MAX",
    "STUDY_AIRCRAFT",
    "STUDY_SPEED_FTS",
    "evaluate_strategy_claims",
    "lossy",
    "nominal",
    "strategy_role",
]

STUDY_AIRCRAFT = 2
"""The team size of claims (s1)-(s3)."""
STUDY_SPEED_FTS = 20.0
"""The search speed of claims (s1)-(s4), ft/s (the paper's default)."""
GAIN_VS_PAPER = 0.25
"""(s1): the least relative saving in mapping time, ``1 - T/T_voronoi``."""
GAIN_VS_BASELINE = 0.10
"""(s2): the least relative saving against the best baseline."""
EFFICIENCY_MIN = 0.6
"""(s3): the least mean efficiency, lower bound / mapping time."""
LARGEST_TEAM = 8
"""(s4): the gain is compared between 2 aircraft and the largest team up to this."""
LOSS_STUDIED = 0.5
"""(s5): the frame loss probability of the lossy runs."""

# -- which strategy is which, which runs count -------------------------------------------


@functools.lru_cache(maxsize=64)
def strategy_role(name: str) -> str:
    """``"paper"``, ``"coordinated"`` or ``"baseline"`` for a strategy's name.

    Coordinated means its planner takes the team's positions (a
    :class:`~swarmsearch.planning.strategies.TeamAwareStrategy`); a name this
    installation cannot build (a plugin not installed here) is a baseline.

    >>> [strategy_role(s) for s in ("voronoi", "lawnmower", "frontier", "partition", "sweep")]
    ['paper', 'baseline', 'baseline', 'coordinated', 'coordinated']
    """
    if name == PAPER_STRATEGY:
        return "paper"
    from swarmsearch.geometry.grid import GridSpec
    from swarmsearch.planning.strategies import TeamAwareStrategy, make_mapping_planner

    try:
        planner = make_mapping_planner(
            name, GridSpec((0.0, 0.0), 3.048, (8, 8)), n_aircraft=2, swath_m=10.0
        )
    except ValueError:  # unknown here, or a plugin that fails to load (an InputError)
        return "baseline"
    return "coordinated" if isinstance(planner, TeamAwareStrategy) else "baseline"


def lossy(r: Run) -> bool:
    """A run of claim (s5): loss :data:`LOSS_STUDIED`, a fugitive who stays put."""
    loss = float_param(r, "loss")
    return not moves(r) and loss is not None and abs(loss - LOSS_STUDIED) < TOL


def _context(r: Run) -> tuple:
    """Everything of a run's condition but its strategy: the runs that pair by seed."""
    return (r.scenario, r.sensor, r.network, r.setting)


def _context_label(an: Analysis, ctx: tuple, contexts: Sequence[tuple]) -> str:
    """The parts of a context that vary between ``contexts`` (empty: the only one)."""
    parts = []
    if len({c[0] for c in contexts}) > 1:
        parts.append(an.scenario_names.get(ctx[0], ctx[0]))
    for k, name in ((1, "sensor"), (2, "network")):
        if len({c[k] for c in contexts}) > 1:
            parts.append(f"{name} {ctx[k] or 'default'}")
    for j, (name, value) in enumerate(ctx[3]):
        if len({c[3][j][1] for c in contexts if len(c[3]) > j}) > 1:
            parts.append(f"{name}={value}")
    return ", ".join(parts)


def _times(runs: Sequence[Run]) -> dict[str, dict[int, float]]:
    """strategy -> seed -> mapping time, s: over the runs that finished mapping, the
    seed's mean (its one run, unless a case parameter is crossed with the seeds,
    :attr:`Run.case`)."""
    pairs: dict[str, list[tuple[int, float]]] = defaultdict(list)
    for r in runs:
        t = r.get("mapping_time_s")
        if t is not None and t > 0:
            pairs[r.strategy].append((r.seed, t))
    return {s: seed_means(p) for s, p in pairs.items()}


def _paired_gain(a: dict[int, float], b: dict[int, float]) -> NDArray[np.float64]:
    """Per common seed, the relative saving of ``a`` over ``b``: ``1 - T_a / T_b``."""
    seeds = sorted(set(a) & set(b))
    return np.array([1.0 - a[s] / b[s] for s in seeds], dtype=float)


def _gain_text(g: NDArray[np.float64]) -> str:
    m, lo, hi = interval(g)
    return f"{pct(m)} [{pct(lo)}, {pct(hi)}] over {len(g)} seeds"


# -- (s1)-(s4): coordinated mapping ------------------------------------------------------


def _study_points(an: Analysis, n: int) -> dict[tuple, list[Run]]:
    """Nominal runs at ``n`` aircraft and :data:`STUDY_SPEED_FTS`, by context."""
    out: dict[tuple, list[Run]] = defaultdict(list)
    for r in an.runs:
        if r.aircraft == n and abs(r.speed_key - STUDY_SPEED_FTS) < 1e-6 and nominal(r):
            out[_context(r)].append(r)
    return out


def _best(times: dict[str, dict[int, float]], role: str) -> str | None:
    """The strategy of ``role`` with the lowest mean mapping time (None: none flown)."""
    names = [s for s in sorted(times) if strategy_role(s) == role and times[s]]
    return min(names, key=lambda s: float(np.mean(list(times[s].values()))), default=None)


def _coordination(an: Analysis) -> dict[str, Any]:
    """Per context at 2 aircraft: the mapping times, the best coordinated strategy, the
    best baseline; what (s1)-(s4) judge."""
    points = _study_points(an, STUDY_AIRCRAFT)
    contexts = sorted(points, key=repr)
    out = []
    for ctx in contexts:
        times = _times(points[ctx])
        out.append(
            {
                "context": ctx,
                "label": _context_label(an, ctx, contexts),
                "runs": points[ctx],
                "times": times,
                "best": _best(times, "coordinated"),
                "baseline": _best(times, "baseline"),
                "paper": PAPER_STRATEGY if times.get(PAPER_STRATEGY) else None,
            }
        )
    return {"contexts": out}


def _where(entry: dict[str, Any]) -> str:
    return f"{entry['label']}: " if entry["label"] else ""


def _missing(entry: dict[str, Any], need: Sequence[str]) -> str | None:
    """Why a context cannot be judged (None: it can)."""
    lacks = [w for w in need if entry[w] is None]
    names = {"best": "no coordinated strategy", "paper": "no voronoi run",
             "baseline": "no baseline"}  # fmt: skip
    return ", ".join(names[w] for w in lacks) or None


def _study_where() -> str:
    return f"{STUDY_AIRCRAFT} aircraft at {STUDY_SPEED_FTS:g} ft/s"


def claim_faster_than_paper(co: dict[str, Any], *, against: str) -> Claim:
    """(s1) against the paper's rule, or (s2) against the best baseline (``against``:
    ``"paper"`` or ``"baseline"``)."""
    paper = against == "paper"
    target = GAIN_VS_PAPER if paper else GAIN_VS_BASELINE
    other = "the paper's Voronoi rule" if paper else "the best baseline"
    name = (
        f"({'s1' if paper else 's2'}) best coordinated strategy maps >= {target:.0%} faster "
        f"than {other}"
    )
    rule = (
        f"nominal runs, {_study_where()}; the coordinated strategy with the lowest mean "
        f"mapping time against {'voronoi' if paper else 'the baseline with the lowest mean'}"
        f"; saving g = 1 - T/T_other paired by seed: shown if mean g >= {target:.0%} and "
        f"its {CONFIDENCE:.0%} t interval excludes 0; suggested (not significant) if mean "
        f"g >= {target:.0%} only; not shown if mean g < {target:.0%}"
    )
    verdicts, lines = [], []
    for e in co["contexts"]:
        why = _missing(e, ("best", against))
        if why:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}{why}")
            continue
        ref = e[against]
        g = _paired_gain(e["times"][e["best"]], e["times"][ref])
        if not len(g):
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}{e['best']} and {ref} share no seed")
            continue
        v = at_least(g, target)
        verdicts.append(v)
        lines.append(f"{_where(e)}{e['best']} against {ref}: {_gain_text(g)}: {v}")
    evidence = "; ".join(lines) or f"no nominal run with {_study_where()}"
    quote = "issue 15: done when, coordinated mapping"
    return Claim(name, quote, rule, combine_verdicts(verdicts), evidence)


def claim_efficiency(an: Analysis, co: dict[str, Any]) -> Claim:
    """(s3): the best coordinated strategy's efficiency is >= 0.6."""
    name = f"(s3) its efficiency (lower bound / mapping time) >= {EFFICIENCY_MIN:g}"
    rule = (
        f"the best coordinated strategy of (s1), {_study_where()}: the mean over its "
        f"nominal runs of bound / mapping time (experiments/bounds.py) >= {EFFICIENCY_MIN:g}: "
        "shown; else not shown"
    )
    verdicts, lines = [], []
    for e in co["contexts"]:
        if e["best"] is None:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}no coordinated strategy")
            continue
        effs = np.array(
            [x for r in e["runs"] if r.strategy == e["best"] if (x := an.efficiency(r)) is not None]
        )
        if not len(effs):
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}{e['best']}: no lower bound or no finished mapping")
            continue
        m, lo, hi = interval(effs)
        v = "shown" if m >= EFFICIENCY_MIN - TOL else "not shown"
        verdicts.append(v)
        ci = "" if not math.isfinite(lo) else f" [{lo:.2f}, {hi:.2f}]"
        lines.append(f"{_where(e)}{e['best']}: {m:.2f}{ci} over {len(effs)} runs: {v}")
    evidence = "; ".join(lines) or f"no nominal run with {_study_where()}"
    return Claim(name, "issue 15: done when", rule, combine_verdicts(verdicts), evidence)


def claim_gain_grows(an: Analysis, co: dict[str, Any]) -> tuple[Claim, list[dict[str, Any]]]:
    """(s4): the best coordinated strategy's gain over the paper's rule grows from 2 to 8
    aircraft; also the gain table by team size."""
    name = f"(s4) its gain grows from {STUDY_AIRCRAFT} to {LARGEST_TEAM} aircraft"
    rule = (
        f"the best coordinated strategy of (s1), nominal runs at {STUDY_SPEED_FTS:g} ft/s: "
        f"saving g(n) = 1 - T/T_voronoi paired by seed at each team size n; "
        f"d = mean g(N) - mean g({STUDY_AIRCRAFT}), N the largest team <= {LARGEST_TEAM} "
        f"flown: shown if d > 0 and its {CONFIDENCE:.0%} Welch interval excludes 0; "
        "suggested (not significant) if d >= 0 only; not shown if d < 0"
    )
    verdicts, lines, tables = [], [], []
    by_size = {
        n: _study_points(an, n)
        for n in sorted({r.aircraft for r in an.runs})
        if STUDY_AIRCRAFT <= n <= LARGEST_TEAM
    }
    for e in co["contexts"]:
        best = e["best"]
        if best is None or e["paper"] is None:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}{_missing(e, ('best', 'paper'))}")
            continue
        gains: dict[int, NDArray[np.float64]] = {}
        for n, points in by_size.items():
            times = _times(points.get(e["context"], []))
            if times.get(best) and times.get(PAPER_STRATEGY):
                g = _paired_gain(times[best], times[PAPER_STRATEGY])
                if len(g):
                    gains[n] = g
        sizes = sorted(gains)
        row = {"context": e["label"] or "-", "strategy": best, "aircraft": sizes,
               "gain": [float(gains[n].mean()) for n in sizes]}  # fmt: skip
        tables.append(row)
        if STUDY_AIRCRAFT not in gains or len(sizes) < 2:
            verdicts.append(NOT_MEASURED)
            lines.append(f"{_where(e)}{best} and voronoi flown at {len(sizes)} team size(s)")
            continue
        big = sizes[-1]
        d, lo, hi = welch_interval(gains[big], gains[STUDY_AIRCRAFT])
        if d > 0 and significant(lo):
            v = "shown"
        elif d >= 0:
            v = "suggested (not significant)"
        else:
            v = "not shown"
        verdicts.append(v)
        each = ", ".join(f"{n}: {gains[n].mean():+.1%}" for n in sizes)
        ci = "" if not math.isfinite(lo) else f" [{lo:+.1%}, {hi:+.1%}]"
        lines.append(f"{_where(e)}{best} against voronoi by aircraft {each}; d = {d:+.1%}{ci}: {v}")
    evidence = "; ".join(lines) or f"no nominal run with {_study_where()}"
    return Claim(name, "issue 15: done when", rule, combine_verdicts(verdicts), evidence), tables


# -- (s5) message loss, (s6) separation ---------------------------------------------------


def _complete(r: Run) -> bool:
    return (
        not r.failed
        and r.get("mapping_time_s") is not None
        and r.stop_reason != "time_limit"
        and r.outcome != "TIMEOUT"
    )


def claim_message_loss(an: Analysis) -> Claim:
    """(s5): with 50 % frame loss every strategy completes, no worse than voronoi."""
    name = (
        f"(s5) with {LOSS_STUDIED:.0%} message loss every strategy completes, no worse than "
        "the uncoordinated rule"
    )
    rule = (
        f"runs with loss = {LOSS_STUDIED:g} and a fugitive who stays put: every run (failed "
        "ones included) without error, its mapping finished and not stopped by the time "
        "limit; and for each other strategy, team size, speed and context, the "
        f"{CONFIDENCE:.0%} t interval of the paired (by seed) difference T - T_voronoi at "
        "the same loss not above 0 (not significantly slower than the paper's uncoordinated "
        "rule): shown if both hold; not shown if either fails"
    )
    runs = [r for r in an.all_runs if lossy(r)]
    if not runs:
        return Claim(name, "issue 15: done when", rule, NOT_MEASURED,
                     f"no run with loss = {LOSS_STUDIED:g}")  # fmt: skip
    by_strategy: dict[str, list[Run]] = defaultdict(list)
    for r in runs:
        by_strategy[r.strategy].append(r)
    done = {s: sum(_complete(r) for r in rs) for s, rs in by_strategy.items()}
    complete = all(done[s] == len(by_strategy[s]) for s in by_strategy)
    parts = [", ".join(f"{s} {done[s]}/{len(rs)}" for s, rs in sorted(by_strategy.items()))]
    parts[0] = "completed: " + parts[0]
    points: dict[tuple, list[Run]] = defaultdict(list)
    for r in runs:
        if not r.failed:
            points[(_context(r), r.aircraft, r.speed_key)].append(r)
    worse, compared = [], []
    for key in sorted(points, key=repr):
        times = _times(points[key])
        ref = times.get(PAPER_STRATEGY)
        if not ref:
            continue
        for s in sorted(times):
            seeds = sorted(set(times[s]) & set(ref))
            if s == PAPER_STRATEGY or not seeds:
                continue
            d = np.array([times[s][k] - ref[k] for k in seeds])
            m, lo, hi = interval(d)
            base = float(np.mean([ref[k] for k in seeds]))
            ci = f" [{pct(lo / base)}, {pct(hi / base)}]" if math.isfinite(lo) else ""
            compared.append(f"{s} ({key[1]} aircraft, {key[2]:g} ft/s) {m / base:+.1%}{ci}")
            if significant(lo):
                worse.append(s)
    if compared:
        parts.append(
            "T - T_voronoi, in % of T_voronoi, paired by seed [95% t interval]: "
            + ", ".join(compared)
        )
    else:
        parts.append("no voronoi run at this loss to compare with")
    if worse:
        parts.append(f"significantly slower: {', '.join(sorted(set(worse)))}")
    if not complete or worse:
        verdict = "not shown"
    elif not compared and len(by_strategy) > 1:
        verdict = NOT_MEASURED
    else:
        verdict = "shown"
    return Claim(name, "issue 15: done when", rule, verdict, "; ".join(parts))


def claim_separation_by_strategy(an: Analysis) -> Claim:
    """(s6): every strategy keeps the commanded separation in every run."""
    name = "(s6) separation kept by every strategy in every run"
    rule = (
        "per strategy, in every run with two or more aircraft (message loss and a moving "
        f"fugitive included): the closest approach >= the commanded separation - "
        f"{SEPARATION_TOLERANCE_M:g} m"
    )
    have = [r for r in an.runs if r.aircraft >= 2 and r.get("separation_min_m") is not None]
    if not have:
        evidence = "no run with two or more aircraft reports its closest approach"
        return Claim(name, "issue 15: done when", rule, NOT_MEASURED, evidence)
    lines, bad = [], False
    for s in sorted({r.strategy for r in have}):
        rs = [r for r in have if r.strategy == s]
        ok = [
            r
            for r in rs
            if r.get("separation_min_m") >= r.commanded_separation_m - SEPARATION_TOLERANCE_M
        ]
        closest = min(rs, key=lambda r: r.get("separation_min_m") - r.commanded_separation_m)
        bad |= len(ok) < len(rs)
        lines.append(
            f"{s} {len(ok)}/{len(rs)} (closest {closest.get('separation_min_m'):.1f} m against "
            f"{closest.commanded_separation_m:.1f} m)"
        )
    verdict = "not shown" if bad else "shown"
    return Claim(name, "issue 15: done when", rule, verdict, "; ".join(lines))


def evaluate_strategy_claims(an: Analysis) -> tuple[list[Claim], dict[str, Any]]:
    """Claims (s1)-(s8) in order, and their tables: ``gain_by_team`` (s4) and
    ``found_against_speed`` (:func:`found_against_speed`)."""
    co = _coordination(an)
    grows, gain_table = claim_gain_grows(an, co)
    found = found_against_speed(an)
    claims = [
        claim_faster_than_paper(co, against="paper"),
        claim_faster_than_paper(co, against="baseline"),
        claim_efficiency(an, co),
        grows,
        claim_message_loss(an),
        claim_separation_by_strategy(an),
        claim_moving_fugitive(found),
        claim_whole_mission(an),
    ]
    return claims, {"gain_by_team": gain_table, "found_against_speed": found}
