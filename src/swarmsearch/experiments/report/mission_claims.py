"""Claim (s8) of the strategy study: the whole mission, shortened by the best options.

Issue 15's target for the whole mission: with the fugitive in each of the scenario's
buildings in turn, the time from the start to finding him (MAP to CORRAL) is at least
:data:`MISSION_GAIN` shorter with the best combination of options than with the
paper's rules. A *combination* is a run's mapping strategy, its search rule (the
``search`` parameter, ``greedy`` when absent), whether it searches while mapping
(``search_while_mapping``, off when absent) and what a search flies (the
``search.loop`` parameter, ``rectangle`` when absent: the paper's perimeter loop, or
``cover``); the paper's is ``voronoi``, ``greedy``, off, ``rectangle``. A run counts
when its ``fugitive`` parameter is a building index and he stays put, at the nominal
loss; its time is ``found_time_s``. A run in which he was not found counts at the time
it stopped (``mission_time_s``), which understates it; the evidence says how many of
the best combination's runs that was.

The comparison is per *context* (scenario, sensors, network, team size, speed and the
other parameters) and per seed: for each seed the mean time over the buildings both
the combination and the paper's rules were flown with (a fugitive equally likely in
each), the saving ``g = 1 - T / T_paper``, a Student-t interval over the seeds. The
best combination is the one with the largest mean saving.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np

from swarmsearch.experiments.report.analysis import Analysis
from swarmsearch.experiments.report.claim_rules import (
    at_least,
    combine_verdicts,
    interval,
    nominal,
)
from swarmsearch.experiments.report.claims import NOT_MEASURED, Claim
from swarmsearch.experiments.report.results import PAPER_STRATEGY, Run
from swarmsearch.experiments.report.stats import CONFIDENCE

__all__ = ["MISSION_GAIN", "PAPER_COMBINATION", "claim_whole_mission", "combination"]

MISSION_GAIN = 0.30
"""(s8): the least relative saving of the whole mission, ``1 - T/T_paper``."""
PAPER_COMBINATION = (PAPER_STRATEGY, "greedy", False, "rectangle")
"""The paper's rules: Voronoi mapping, greedy-with-exceptions search, strict phases, the
perimeter loop round each building."""
OPTION_PARAMS = ("search", "search_while_mapping", "search.loop", "fugitive")
"""Parameters that make the combination or the case, not the context."""


def combination(r: Run) -> tuple[str, str, bool, str]:
    """A run's (strategy, search rule, searches while mapping, search path)."""
    early = (r.param("search_while_mapping") or "false").strip().lower() == "true"
    loop = (r.param("search.loop") or "rectangle").strip()
    return (r.strategy, r.param("search") or "greedy", early, loop)


def _label(c: tuple[str, str, bool, str]) -> str:
    """``voronoi/greedy+early+cover``: the options beyond the paper's, in order."""
    return (
        f"{c[0]}/{c[1]}" + ("+early" if c[2] else "") + ("" if c[3] == "rectangle" else f"+{c[3]}")
    )


def _building(r: Run) -> int | None:
    text = (r.param("fugitive") or "").strip()
    return int(text) if text.isdigit() else None


def _counts(r: Run) -> bool:
    return not r.failed and nominal(r) and _building(r) is not None


def _context(r: Run) -> tuple:
    rest = tuple((k, v) for k, v in r.params if k not in OPTION_PARAMS and k != "loss")
    return (r.scenario, r.sensor, r.network, r.aircraft, r.speed_key, rest)


def _time(r: Run) -> tuple[float | None, bool]:
    """(time to find him, s; whether he was found)."""
    t = r.get("found_time_s")
    if t is not None:
        return t, True
    return r.get("mission_time_s"), False


def claim_whole_mission(an: Analysis) -> Claim:
    """(s8): the whole mission >= 30 % shorter with the best combination of options."""
    name = (
        f"(s8) the whole mission is >= {MISSION_GAIN:.0%} shorter with the best combination "
        "of options than with the paper's rules"
    )
    rule = (
        "runs with the fugitive in a given building (the fugitive parameter), who stays put, "
        "at the nominal loss; per context, seed and combination (strategy, search rule, "
        "searching while mapping, search path) the mean time to find him over the buildings "
        "flown with both it and voronoi/greedy; saving g = 1 - T/T_paper paired by seed: "
        f"shown if the best combination's mean g >= {MISSION_GAIN:.0%} and its "
        f"{CONFIDENCE:.0%} t interval excludes 0; suggested (not significant) if mean "
        f"g >= {MISSION_GAIN:.0%} only; not shown if mean g < {MISSION_GAIN:.0%}"
    )
    quote = "issue 15: done when, the whole mission"
    runs = [r for r in an.runs if _counts(r)]
    if not runs:
        evidence = "no run with the fugitive in a given building"
        return Claim(name, quote, rule, NOT_MEASURED, evidence)
    # context -> combination -> seed -> building -> (time, found)
    table: dict[tuple, dict[tuple, dict[int, dict[int, tuple[float, bool]]]]] = defaultdict(
        lambda: defaultdict(lambda: defaultdict(dict))
    )
    for r in runs:
        t, found = _time(r)
        if t is not None:
            table[_context(r)][combination(r)][r.seed].setdefault(_building(r), (t, found))
    lines, verdicts = [], []
    contexts = sorted(table, key=repr)
    for ctx in contexts:
        where = f"{ctx[3]} aircraft, {ctx[4]:g} ft/s"
        if len({c[0] for c in contexts}) > 1:
            where = f"{an.scenario_names.get(ctx[0], ctx[0])}, {where}"
        combos = table[ctx]
        paper = combos.get(PAPER_COMBINATION)
        if not paper or len(combos) < 2:
            lines.append(f"{where}: " + ("no voronoi/greedy run" if not paper else "no option"))
            verdicts.append(NOT_MEASURED)
            continue
        best = None
        for c in sorted(combos, key=_label):
            if c == PAPER_COMBINATION:
                continue
            gains, unfound = [], 0
            for seed, by_building in combos[c].items():
                common = sorted(set(by_building) & set(paper.get(seed, {})))
                if not common:
                    continue
                t = float(np.mean([by_building[b][0] for b in common]))
                t0 = float(np.mean([paper[seed][b][0] for b in common]))
                gains.append(1.0 - t / t0)
                unfound += sum(not by_building[b][1] for b in common)
            if gains and (best is None or np.mean(gains) > np.mean(best[1])):
                best = (c, np.array(gains), unfound)
        if best is None:
            lines.append(f"{where}: no combination shares a seed and building with the paper's")
            verdicts.append(NOT_MEASURED)
            continue
        c, g, unfound = best
        m, lo, hi = interval(g)
        v = at_least(g, MISSION_GAIN)
        ci = f" [{lo:+.1%}, {hi:+.1%}]" if math.isfinite(lo) else ""
        note = f" ({unfound} runs did not find him: their stop time counted)" if unfound else ""
        lines.append(
            f"{where}: best {_label(c)}: saving {m:+.1%}{ci} over {len(g)} seeds{note}: {v}"
        )
        verdicts.append(v)
    return Claim(name, quote, rule, combine_verdicts(verdicts), "; ".join(lines))
