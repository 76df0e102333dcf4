"""The rules the strategy study's claims share: which runs are nominal, the paired
t interval of a saving, and the verdict words (:mod:`~swarmsearch.experiments.report.
strategy_claims` (s1)-(s6), :mod:`~swarmsearch.experiments.report.mission_claims` (s8))."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from swarmsearch.experiments.report.claims import NOT_MEASURED
from swarmsearch.experiments.report.fugitive_claims import float_param, moves
from swarmsearch.experiments.report.results import Run
from swarmsearch.experiments.report.stats import t_interval

__all__ = [
    "NOMINAL_LOSS_MAX",
    "TOL",
    "at_least",
    "combine_verdicts",
    "interval",
    "nominal",
    "pct",
    "significant",
]

NOMINAL_LOSS_MAX = 0.05
"""Mapping claims use runs with no ``loss`` parameter (the preset's, at most 2 %) or one
at most this."""

TOL = 1e-9
"""Slack of a comparison with a target (float noise never flips a verdict)."""


def nominal(r: Run) -> bool:
    """A run for the mapping claims: his fugitive stays put, the loss is the preset's or
    at most :data:`NOMINAL_LOSS_MAX`."""
    loss = float_param(r, "loss")
    return not moves(r) and (loss is None or loss <= NOMINAL_LOSS_MAX + TOL)


def interval(x: NDArray[np.float64]) -> tuple[float, float, float]:
    """Mean and the 95 % Student-t interval (nan ends for fewer than two values)."""
    m, h = t_interval(x)
    return m, m - h, m + h


def pct(x: float) -> str:
    """A fraction as a signed percentage, ``-`` when not finite."""
    return "-" if not math.isfinite(x) else f"{x:+.1%}"


def significant(lo: float) -> bool:
    """Whether an interval's lower end lies above 0."""
    return math.isfinite(lo) and lo > 0


def at_least(g: NDArray[np.float64], target: float) -> str:
    """shown: mean >= target and the interval above 0; suggested: mean >= target only."""
    m, lo, _ = interval(g)
    if m >= target - TOL:
        return "shown" if significant(lo) else "suggested (not significant)"
    return "not shown"


def combine_verdicts(verdicts: list[str]) -> str:
    """One verdict for several contexts: the common measured one, else ``mixed``."""
    measured = [v for v in verdicts if v != NOT_MEASURED]
    if not measured:
        return NOT_MEASURED
    return measured[0] if len(set(measured)) == 1 else "mixed"
