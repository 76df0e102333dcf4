"""The report's statistics: Student-t intervals, the quadratic fit and its bootstrap.

95% confidence bands are Student-t intervals over the seeds of one point; the
quadratic ``T = a v^2 + b v + c`` (``v`` in ft/s, the paper's unit) is a least-squares
fit to every completed run of a series (``numpy.polyfit``, degree 2); the minimising
speed is the fitted vertex ``-b / 2a`` clipped to the measured speed range when
``a > 0``, else the measured speed with the lowest mean, and its interval is a
percentile bootstrap that resamples the seeds of each speed (a seeded generator, so
the report is reproducible). The reasoning is in ``docs/experiments.md``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "CONFIDENCE",
    "N_BOOT",
    "Quadratic",
    "bootstrap_quadratic",
    "fit_quadratic",
    "minimising_speed",
    "percentile_interval",
    "t_interval",
    "welch_interval",
    "wilson_interval",
]

CONFIDENCE = 0.95
"""The level of every interval in the report (two-sided)."""
N_BOOT = 2000
"""Bootstrap resamples by default."""


def t_interval(values: ArrayLike, *, confidence: float = CONFIDENCE) -> tuple[float, float]:
    """Mean and half-width of the Student-t confidence interval of the mean.

    Parameters
    ----------
    values : array_like of shape (n,)
        Samples (one per seed); n >= 1.
    confidence : float
        Two-sided level in (0, 1).

    Returns
    -------
    mean, half_width : float
        ``half_width`` is nan for a single sample (no interval).

    >>> m, h = t_interval([10.0, 12.0, 14.0])
    >>> m, round(h, 3)          # t(0.975, 2) = 4.303, s = 2, n = 3
    (12.0, 4.968)
    """
    from scipy import stats

    x = np.asarray(values, dtype=float)
    if x.ndim != 1 or len(x) == 0:
        raise ValueError(f"values: expected a non-empty 1-D array, got shape {x.shape}")
    if not 0 < confidence < 1:
        raise ValueError(f"confidence: expected a level in (0, 1), got {confidence!r}")
    mean = float(x.mean())
    if len(x) < 2:
        return mean, math.nan
    sem = float(x.std(ddof=1)) / math.sqrt(len(x))
    return mean, float(stats.t.ppf(0.5 + confidence / 2, len(x) - 1)) * sem


@dataclass(frozen=True)
class Quadratic:
    """A least-squares quadratic ``T = a v^2 + b v + c`` and how well it fits.

    Attributes
    ----------
    a, b, c : float
        Coefficients (s per (ft/s)^2, s per ft/s, s when ``v`` is in ft/s).
    r2_runs : float
        Share of the variance of the individual runs explained.
    r2_means : float
        Share of the variance of the per-speed means explained (seed noise excluded:
        the curve the paper's figures show).
    n_speeds, n_runs : int
    """

    a: float
    b: float
    c: float
    r2_runs: float
    r2_means: float
    n_speeds: int
    n_runs: int

    def __call__(self, v: ArrayLike) -> NDArray[np.float64]:
        """The fitted time, s, at speeds ``v`` (ft/s, any shape)."""
        v = np.asarray(v, dtype=float)
        return self.a * v * v + self.b * v + self.c


def _r2(y: NDArray[np.float64], fitted: NDArray[np.float64]) -> float:
    ss_tot = float(np.sum((y - y.mean()) ** 2))
    ss_res = float(np.sum((y - fitted) ** 2))
    if ss_tot == 0:
        return 1.0 if ss_res == 0 else 0.0
    return 1.0 - ss_res / ss_tot


def fit_quadratic(speeds: ArrayLike, times: ArrayLike) -> Quadratic:
    """Fit ``T = a v^2 + b v + c`` to runs (``numpy.polyfit``, degree 2).

    Parameters
    ----------
    speeds, times : array_like of shape (n,)
        One entry per run; at least 3 distinct speeds.

    >>> q = fit_quadratic([5, 10, 15, 20, 25], [125.0, 50.0, 25.0, 50.0, 125.0])
    >>> round(q.a, 6), round(q.b, 6), round(q.c, 6), q.r2_means
    (1.0, -30.0, 250.0, 1.0)
    """
    v = np.asarray(speeds, dtype=float)
    t = np.asarray(times, dtype=float)
    if v.shape != t.shape or v.ndim != 1:
        raise ValueError(
            f"speeds, times: expected two 1-D arrays of one shape, got {v.shape}, {t.shape}"
        )
    levels = np.unique(v)
    if len(levels) < 3:
        raise ValueError(f"speeds: a quadratic needs at least 3 distinct speeds, got {len(levels)}")
    a, b, c = (float(x) for x in np.polyfit(v, t, 2))
    q = Quadratic(a, b, c, math.nan, math.nan, len(levels), len(v))
    means = np.array([t[v == s].mean() for s in levels])
    return Quadratic(a, b, c, _r2(t, q(v)), _r2(means, q(levels)), len(levels), len(v))


def minimising_speed(quad_a: float, quad_b: float, levels: ArrayLike, means: ArrayLike) -> float:
    """The speed that minimises mapping time: the vertex, or the best measured speed.

    When the fitted quadratic opens upward (``a > 0``) its vertex ``-b / 2a``, clipped
    to the measured speed range; otherwise (no minimum inside) the measured speed
    with the lowest mean time.

    >>> minimising_speed(1.0, -35.0, [5, 10, 30], [9, 8, 7])
    17.5
    >>> minimising_speed(-1.0, 0.0, [5, 10, 30], [9, 8, 7])
    30.0
    """
    lv = np.asarray(levels, dtype=float)
    if quad_a > 0:
        return float(np.clip(-quad_b / (2.0 * quad_a), lv.min(), lv.max()))
    return float(lv[int(np.argmin(np.asarray(means, dtype=float)))])


def bootstrap_quadratic(
    speeds: ArrayLike, times: ArrayLike, *, rng: np.random.Generator, n_boot: int = N_BOOT
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Bootstrap the quadratic: resample the runs of each speed, refit.

    Each resample draws, at every speed, as many runs as it has, with replacement
    (the seeds are the unit of replication; the speeds stay the design).

    Parameters
    ----------
    speeds, times : array_like of shape (n,)
        One entry per run; at least 3 distinct speeds.
    rng : numpy.random.Generator
    n_boot : int
        Resamples (>= 1).

    Returns
    -------
    a : ndarray of shape (n_boot,), float64
        The leading coefficient of each refit.
    v_min : ndarray of shape (n_boot,), float64
        The minimising speed of each refit (:func:`minimising_speed`).
    """
    v = np.asarray(speeds, dtype=float)
    t = np.asarray(times, dtype=float)
    if n_boot < 1:
        raise ValueError(f"n_boot: expected at least 1, got {n_boot}")
    levels = np.unique(v)
    if len(levels) < 3:
        raise ValueError(f"speeds: a quadratic needs at least 3 distinct speeds, got {len(levels)}")
    xs, ys, means = [], [], []
    for s in levels:
        ts = t[v == s]
        draw = ts[rng.integers(len(ts), size=(n_boot, len(ts)))]
        xs.append(np.full(len(ts), s))
        ys.append(draw)
        means.append(draw.mean(axis=1))
    x = np.concatenate(xs)
    y = np.concatenate(ys, axis=1)  # (n_boot, n)
    coef = np.polyfit(x, y.T, 2)  # (3, n_boot)
    a, b = coef[0], coef[1]
    mean_arr = np.stack(means, axis=1)  # (n_boot, levels)
    best = levels[np.argmin(mean_arr, axis=1)]
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = np.clip(-b / (2.0 * a), levels.min(), levels.max())
    return a, np.where(a > 0, vertex, best)


def percentile_interval(x: ArrayLike) -> tuple[float, float]:
    """The central :data:`CONFIDENCE` interval of bootstrap draws ``x`` (percentiles).

    >>> [round(x, 9) for x in percentile_interval(np.arange(101.0))]
    [2.5, 97.5]
    """
    lo, hi = np.percentile(x, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)])
    return float(lo), float(hi)


def welch_interval(
    a: ArrayLike, b: ArrayLike, *, confidence: float = CONFIDENCE
) -> tuple[float, float, float]:
    """``mean(a) - mean(b)`` and its Welch t interval (nan ends with < 2 of either).

    >>> d, lo, hi = welch_interval(np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 2.0]))
    >>> d, round(lo, 3), round(hi, 3)
    (1.0, -1.267, 3.267)
    """
    from scipy import stats

    d = float(np.mean(a) - np.mean(b))
    if len(a) < 2 or len(b) < 2:
        return d, math.nan, math.nan
    va, vb = np.var(a, ddof=1) / len(a), np.var(b, ddof=1) / len(b)
    se = math.sqrt(va + vb)
    if se == 0:
        return d, d, d
    df = (va + vb) ** 2 / (va**2 / (len(a) - 1) + vb**2 / (len(b) - 1))
    h = float(stats.t.ppf(0.5 + confidence / 2, df)) * se
    return d, d - h, d + h


def wilson_interval(k: int, n: int, *, z: float = 1.959964) -> tuple[float, float]:
    """The 95 % Wilson score interval of a proportion ``k / n`` (n >= 1).

    >>> [round(x, 3) for x in wilson_interval(9, 10)]
    [0.596, 0.982]
    """
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)
