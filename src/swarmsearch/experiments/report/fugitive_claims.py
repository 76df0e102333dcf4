"""Claim (s7) of the strategy study: a fugitive who moves, found against his speed.

The runs with ``fugitive_moves`` (docs/fugitive.md) are grouped by strategy, team
size, search speed, his decision rate and his running speed; :func:`found_against_speed`
tables how often and how fast he was found in each group (the report's table and
``fugitive_speed.png``), and :func:`claim_moving_fugitive` judges issue 15's target at
the default speeds: found in >= :data:`FOUND_MIN` of the runs. A failed run counts as
not found. His speed and rate are read from the run's own ``fugitive_speed_mps`` and
``fugitive_move_rate_per_s`` columns, else from the sweep's ``fugitive_speed`` and
``fugitive_rate`` parameters, else the scenario defaults.
"""

from __future__ import annotations

import math
from collections import defaultdict
from typing import Any

import numpy as np

from swarmsearch import paper
from swarmsearch.experiments.report.analysis import Analysis
from swarmsearch.experiments.report.claims import NOT_MEASURED, Claim
from swarmsearch.experiments.report.results import Run
from swarmsearch.experiments.report.stats import wilson_interval

__all__ = ["FOUND_MIN", "claim_moving_fugitive", "found_against_speed", "moves"]

FOUND_MIN = 0.9
"""(s7): the least share of runs in which a fugitive who moves is found."""
DEFAULT_SEARCH_SPEED_FTS = round(paper.DEFAULT_SPEED_MPS / paper.FT_M, 6)
"""The team's default search speed, ft/s (20, the paper's)."""


def float_param(r: Run, name: str) -> float | None:
    text = r.param(name)
    try:
        return None if text is None else float(text)
    except ValueError:
        return None


def moves(r: Run) -> bool:
    """Whether the run's fugitive moves (its ``fugitive_moves`` parameter is true)."""
    return (r.param("fugitive_moves") or "").lower() == "true"


def _fugitive_speed(r: Run) -> float:
    """His running speed, m/s: as the run reports it, else as the sweep set it, else the
    scenario default (a failed run reports nothing)."""
    from swarmsearch.world.scenario import DEFAULT_FUGITIVE_SPEED_MPS

    v = r.get("fugitive_speed_mps")
    if v is None:
        v = float_param(r, "fugitive_speed")
    return DEFAULT_FUGITIVE_SPEED_MPS if v is None else v


def _fugitive_rate(r: Run) -> float:
    from swarmsearch.world.scenario import DEFAULT_FUGITIVE_MOVE_RATE_PER_S

    v = r.get("fugitive_move_rate_per_s")
    if v is None:
        v = float_param(r, "fugitive_rate")
    return DEFAULT_FUGITIVE_MOVE_RATE_PER_S if v is None else v


def _found(r: Run) -> bool:
    return not r.failed and r.get("found_time_s") is not None


def found_against_speed(an: Analysis) -> list[dict[str, Any]]:
    """The found fraction of a fugitive who moves against his speed.

    Returns
    -------
    list of dict
        One per (strategy, aircraft, search speed, his decision rate, his speed), in
        that order: ``strategy``, ``aircraft``, ``speed_fts``, ``rate_per_s``,
        ``fugitive_speed_mps``, ``runs`` (failed ones included: they count as not
        found), ``found``, ``fraction``, ``interval`` (95 % Wilson), ``median_found_s``,
        ``found_in_open``, ``in_sight_mean`` (the hold's mean in-sight share, or None).
    """
    groups: dict[tuple, list[Run]] = defaultdict(list)
    for r in an.all_runs:
        if moves(r):
            rate = round(_fugitive_rate(r), 9)
            key = (r.strategy, r.aircraft, r.speed_key, rate, round(_fugitive_speed(r), 6))
            groups[key].append(r)
    out = []
    for key in sorted(groups):
        rs = groups[key]
        found = [r for r in rs if _found(r)]
        times = [r.get("found_time_s") for r in found]
        sight = [x for r in found if (x := r.get("fugitive_in_sight_fraction")) is not None]
        out.append(
            {
                "strategy": key[0],
                "aircraft": key[1],
                "speed_fts": key[2],
                "rate_per_s": key[3],
                "fugitive_speed_mps": key[4],
                "runs": len(rs),
                "found": len(found),
                "fraction": len(found) / len(rs),
                "interval": list(wilson_interval(len(found), len(rs))),
                "median_found_s": float(np.median(times)) if times else None,
                "found_in_open": sum(r.found_how == "open" for r in found),
                "in_sight_mean": float(np.mean(sight)) if sight else None,
            }
        )
    return out


def claim_moving_fugitive(table: list[dict[str, Any]]) -> Claim:
    """(s7): a fugitive who moves is found in >= 90 % of runs at the default speeds."""
    from swarmsearch.world.scenario import (
        DEFAULT_FUGITIVE_MOVE_RATE_PER_S,
        DEFAULT_FUGITIVE_SPEED_MPS,
    )

    name = f"(s7) a fugitive who moves is found in >= {FOUND_MIN:.0%} of runs"
    rule = (
        f"runs with fugitive_moves at the default speeds (his {DEFAULT_FUGITIVE_SPEED_MPS:g} "
        f"m/s and decision rate {DEFAULT_FUGITIVE_MOVE_RATE_PER_S:.4g}/s, the team's "
        f"{DEFAULT_SEARCH_SPEED_FTS:g} ft/s), per strategy and team size, a failed run counting as "
        f"not found: shown if every one finds him in >= {FOUND_MIN:.0%} of its runs; not "
        "shown otherwise"
    )
    here = [
        row
        for row in table
        if math.isclose(row["fugitive_speed_mps"], DEFAULT_FUGITIVE_SPEED_MPS, rel_tol=1e-6)
        and math.isclose(row["rate_per_s"], DEFAULT_FUGITIVE_MOVE_RATE_PER_S, rel_tol=1e-6)
        and abs(row["speed_fts"] - DEFAULT_SEARCH_SPEED_FTS) < 1e-6
    ]
    if not here:
        why = "no run with a fugitive who moves" if not table else "none at the default speeds"
        return Claim(name, "issue 15: done when", rule, NOT_MEASURED, why)
    lines, ok = [], True
    for row in here:
        lo, hi = row["interval"]
        ok &= row["fraction"] >= FOUND_MIN - 1e-9
        lines.append(
            f"{row['strategy']}, {row['aircraft']} aircraft: {row['found']}/{row['runs']} "
            f"({row['fraction']:.0%}, 95% Wilson [{lo:.0%}, {hi:.0%}])"
        )
    return Claim(name, "issue 15: done when", rule, "shown" if ok else "not shown",
                 "; ".join(lines))  # fmt: skip
