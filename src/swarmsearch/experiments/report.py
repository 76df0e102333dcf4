"""``swarmsearch report``: figures and a Markdown report from a sweep's ``results.csv``.

:func:`write_report` reads ``results.csv`` (one row per run, as the sweep writes it),
computes what the paper's Simulation Results section shows and what issue #5 adds,
and writes into the output folder (default ``<sweep>/report``), every file atomically:

=======================  ==============================================================
``report.md``            the report, with a "Claims" section stating for each of the
                         paper's claims whether this sweep shows it, and by which rule
``summary.json``         the same numbers, machine-readable (fits, optima, claims)
``bounds.csv``           every run's lower bound, efficiency and scale-free time
``mapping_time.png``     mapping time against speed, 95% bands, a line per aircraft
                         count, a panel per strategy (the paper's Figs. 11 and 13)
``fit.png``              per-speed means and the fitted quadratics
``optimum.png``          bootstrap distributions of the speed that minimises mapping time
``mission_time.png``     mission time and time to find the fugitive against speed
``separation.png``       closest approach per run against speed, and the commanded
                         separation (the paper's Fig. 14, summarised)
``comms.png``            communication volume, bytes/s, per aircraft count
``bounds.png``           each run's lower bound against its mapping time; efficiency
``scale_free.png``       mapping time and the scale-free time (units of a perfect sweep)
``baselines.png``        mapping time per strategy with the bound beside (several
                         strategies only)
=======================  ==============================================================

A figure whose data the sweep does not hold (separation with one aircraft, baselines
with one strategy) is not drawn; the report says "not measured in this sweep".

Statistics (also in ``docs/experiments.md``): 95% confidence bands are Student-t
intervals over the seeds of one point; the quadratic ``T = a v^2 + b v + c`` (``v`` in
ft/s, the paper's unit) is a least-squares fit to every completed run of a series
(``numpy.polyfit``, degree 2); the minimising speed is the fitted vertex ``-b / 2a``
clipped to the measured speed range when ``a > 0``, else the measured speed with the
lowest mean, and its interval is a percentile bootstrap that resamples the seeds of
each speed (a seeded generator, so the report is reproducible).
"""

from __future__ import annotations

import csv
import io
import json
import math
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch import paper
from swarmsearch.experiments.bounds import LowerBound, efficiency, lower_bound, scale_free_time
from swarmsearch.fileio import atomic_write_bytes, atomic_write_text, write_json

__all__ = [
    "METRIC_COLUMNS",
    "PARAMETER_COLUMNS",
    "Analysis",
    "Claim",
    "Quadratic",
    "ReportError",
    "Run",
    "bootstrap_quadratic",
    "evaluate_claims",
    "fit_quadratic",
    "minimising_speed",
    "read_results",
    "t_interval",
    "write_report",
]

CORE_COLUMNS = (
    "scenario",
    "scenario_name",
    "strategy",
    "aircraft",
    "speed_mps",
    "speed_fts",
    "sensor",
    "network",
    "seed",
)
"""Parameters the report reads itself: the rest become part of a run's condition."""

PARAMETER_COLUMNS = (*CORE_COLUMNS, "max_time", "fugitive_emerges")
"""The parameter columns the report knows by name (the sweep's resolved parameters)."""

METRIC_COLUMNS = (
    "mapping_time_s",
    "mission_time_s",
    "observed_fraction",
    "recall",
    "precision",
    "mean_iou",
    "found_time_s",
    "separation_min_m",
    "separation_commanded_m",
    "separation_time_below_s",
    "comms_bytes",
    "comms_bytes_per_s",
    "terrain_cells_per_update_mean",
    "wall_time_s",
    # further measures the sweep writes (swarmsearch.experiments.sweep.METRICS)
    "sim_time_s",
    "center_error_m_mean",
    "heading_error_deg_mean",
    "buildings_truth",
    "buildings_detected",
    "fugitive_building",
    "found_by",
    "comms_messages",
    "comms_dropped",
    "decode_errors",
    "distance_flown_m_total",
)
"""The numeric metric columns the report knows by name (empty string = missing)."""

TEXT_METRIC_COLUMNS = ("key", "outcome", "stop_reason", "error")
REQUIRED_COLUMNS = ("scenario", "aircraft", "seed", "mapping_time_s")

PAPER_STRATEGY = "voronoi"
PAPER_OPTIMUM_FTS = (15.0, 20.0)
"""The paper's optimal search speed range, ft/s (Simulation Results, Fig. 11)."""
R2_MIN = 0.8
"""Claim (a): the quadratic must explain at least this share of the per-speed means."""
SEPARATION_TOLERANCE_M = 1.0
"""Claim (e): a closest approach this much below the commanded separation still counts."""
CONFIDENCE = 0.95
N_BOOT = 2000
FIGURES = (
    "mapping_time",
    "fit",
    "optimum",
    "mission_time",
    "separation",
    "comms",
    "bounds",
    "scale_free",
    "baselines",
)


class ReportError(ValueError):
    """A missing, empty or malformed ``results.csv``: one line, naming the file."""


# -- reading -------------------------------------------------------------------


@dataclass(frozen=True)
class Run:
    """One row of ``results.csv``, parsed.

    ``row`` is the file's line number; ``scenario`` what the sweep ran (a built-in name
    or a path) and ``scenario_name`` its display name; ``params`` the other parameter
    columns (name, raw text) sorted by name, which together with the scenario,
    strategy, sensor and network make the run's *condition*; ``metrics`` every numeric
    metric (None when missing).
    """

    row: int
    key: str
    scenario: str
    scenario_name: str
    strategy: str
    aircraft: int
    speed_mps: float
    sensor: str
    network: str
    seed: int
    params: tuple[tuple[str, str], ...]
    metrics: dict[str, float | None]
    outcome: str = ""
    stop_reason: str = ""
    error: str = ""

    @property
    def speed_fts(self) -> float:
        return self.speed_mps / paper.FT_M

    @property
    def speed_key(self) -> float:
        """The speed in ft/s rounded so that float noise never splits a point."""
        return round(self.speed_fts, 6)

    @property
    def condition(self) -> tuple:
        """Everything but speed, team size and seed: one panel of the figures."""
        return (self.scenario, self.strategy, self.sensor, self.network, self.params)

    @property
    def failed(self) -> bool:
        return bool(self.error)

    def get(self, name: str) -> float | None:
        return self.metrics.get(name)


def _number(text: str, *, where: str) -> float | None:
    t = text.strip()
    if t == "" or t.lower() in ("none", "null", "nan"):
        return None
    try:
        value = float(t)
    except ValueError:
        raise ReportError(f"{where}: expected a number, got {text!r}") from None
    return value if math.isfinite(value) else None


def _whole(text: str, *, where: str) -> int:
    value = _number(text, where=where)
    if value is None or value != int(value):
        raise ReportError(f"{where}: expected a whole number, got {text!r}")
    return int(value)


def read_results(path: str | Path) -> tuple[list[Run], dict[str, list[str]]]:
    """Parse a sweep's ``results.csv``.

    Parameters
    ----------
    path : path-like
        The CSV file (a header row, then one row per run).

    Returns
    -------
    runs : list of Run
        Every row, failed ones included (``Run.failed``).
    columns : dict
        ``{"parameters": [...], "metrics": [...], "ignored": [...]}``: how the
        columns were read. An unknown column is a parameter, unless its values
        differ between the seeds of runs that share every known parameter (then it
        is a metric the report does not know, e.g. a new counter).

    Raises
    ------
    ReportError
        The file is missing, empty, has no runs, lacks a required column, or holds a
        value of the wrong kind (the message names the row and the column).
    """
    path = Path(path)
    if not path.is_file():
        raise ReportError(f"{path}: no such file (expected a sweep's results.csv)")
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ReportError(f"{path}: cannot read ({exc})") from None
    reader = csv.reader(io.StringIO(text))
    try:
        header = next(reader, None)
        rows = list(reader)
    except csv.Error as exc:
        raise ReportError(f"{path}: not a CSV file ({exc})") from None
    if not header or not any(h.strip() for h in header):
        raise ReportError(f"{path}: empty (expected a header row and one row per run)")
    header = [h.strip() for h in header]
    if len(set(header)) != len(header):
        dup = sorted({h for h in header if header.count(h) > 1})
        raise ReportError(f"{path}: duplicate column(s) {', '.join(dup)}")
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if "speed_mps" not in header and "speed_fts" not in header:
        missing.append("speed_mps or speed_fts")
    if missing:
        raise ReportError(f"{path}: missing column(s) {', '.join(missing)}")
    rows = [r for r in rows if any(v.strip() for v in r)]
    if not rows:
        raise ReportError(f"{path}: no runs (only a header)")
    records = []
    for i, values in enumerate(rows, start=2):
        if len(values) != len(header):
            raise ReportError(f"{path}: line {i}: expected {len(header)} fields, got {len(values)}")
        records.append((i, dict(zip(header, values, strict=True))))

    known = set(PARAMETER_COLUMNS) | set(METRIC_COLUMNS) | set(TEXT_METRIC_COLUMNS)
    unknown = [h for h in header if h not in known]
    extra_params, extra_metrics = _classify_unknown(records, unknown)
    condition_params = sorted(
        [c for c in PARAMETER_COLUMNS if c in header and c not in CORE_COLUMNS] + extra_params
    )

    runs = []
    for i, rec in records:
        error = rec.get("error", "").strip()

        def where(col: str, i: int = i) -> str:
            return f"{path}: line {i}: column {col}"

        aircraft = _whole(rec["aircraft"], where=where("aircraft"))
        if aircraft < 1:
            raise ReportError(f"{where('aircraft')}: expected at least 1, got {aircraft}")
        seed = _whole(rec["seed"], where=where("seed"))
        speed = _number(rec.get("speed_mps", ""), where=where("speed_mps"))
        if speed is None:
            fts = _number(rec.get("speed_fts", ""), where=where("speed_fts"))
            speed = None if fts is None else fts * paper.FT_M
        if speed is None or speed <= 0:
            raise ReportError(f"{where('speed_mps')}: expected a positive speed")
        metrics: dict[str, float | None] = {}
        for col in (*METRIC_COLUMNS, *extra_metrics):
            raw = rec.get(col, "")
            try:
                metrics[col] = _number(raw, where=where(col))
            except ReportError:
                # A failed run's leftovers, or a measure the report does not know,
                # need not be numbers.
                if not error and col in METRIC_COLUMNS:
                    raise
                metrics[col] = None
        source = rec["scenario"].strip()
        name = rec.get("scenario_name", "").strip()
        if not name:
            name = Path(source).stem if source.endswith(".toml") else source
        runs.append(
            Run(
                row=i,
                key=rec.get("key", "").strip(),
                scenario=source,
                scenario_name=name,
                strategy=rec.get("strategy", "").strip() or PAPER_STRATEGY,
                aircraft=aircraft,
                speed_mps=speed,
                sensor=rec.get("sensor", "").strip(),
                network=rec.get("network", "").strip(),
                seed=seed,
                params=tuple((c, rec[c].strip()) for c in condition_params),
                metrics=metrics,
                outcome=rec.get("outcome", "").strip(),
                stop_reason=rec.get("stop_reason", "").strip(),
                error=error,
            )
        )
    columns = {
        "parameters": [h for h in header if h in PARAMETER_COLUMNS or h in extra_params],
        "metrics": [h for h in header if h in METRIC_COLUMNS or h in extra_metrics],
        "ignored": [h for h in header if h in TEXT_METRIC_COLUMNS],
    }
    return runs, columns


def _classify_unknown(
    records: list[tuple[int, dict[str, str]]], unknown: list[str]
) -> tuple[list[str], list[str]]:
    """Split unknown columns into parameters (crossed with the seeds) and metrics.

    A grid parameter takes the same set of values for every seed of a point (the
    sweep crosses it with the seeds); a measured quantity differs from seed to seed.
    With one seed per point nothing tells them apart, and the column is a parameter.
    """
    groups: dict[tuple, dict[str, list[dict[str, str]]]] = defaultdict(lambda: defaultdict(list))
    for _, rec in records:
        point = tuple(rec.get(c, "").strip() for c in PARAMETER_COLUMNS if c != "seed")
        groups[point][rec.get("seed", "").strip()].append(rec)
    params, metrics = [], []
    for col in unknown:
        crossed = True
        for by_seed in groups.values():
            sets = {frozenset(r[col].strip() for r in rs) for rs in by_seed.values()}
            if len(sets) > 1:
                crossed = False
                break
        (params if crossed else metrics).append(col)
    return params, metrics


# -- statistics ------------------------------------------------------------------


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


def _percentiles(x: NDArray[np.float64]) -> tuple[float, float]:
    lo, hi = np.percentile(x, [50 * (1 - CONFIDENCE), 50 * (1 + CONFIDENCE)])
    return float(lo), float(hi)


# -- analysis --------------------------------------------------------------------


@dataclass
class Point:
    """Runs of one (condition, aircraft, speed)."""

    runs: list[Run] = field(default_factory=list)

    def values(self, metric: str) -> NDArray[np.float64]:
        return np.array([v for r in self.runs if (v := r.get(metric)) is not None], dtype=float)


@dataclass
class Series:
    """One line of a figure: a condition and a team size, over speed."""

    condition: tuple
    aircraft: int
    points: dict[float, Point] = field(default_factory=dict)

    @property
    def speeds(self) -> list[float]:
        return sorted(self.points)

    def runs(self) -> list[Run]:
        return [r for s in self.speeds for r in self.points[s].runs]

    def xy(self, metric: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        rs = [(r.speed_key, r.get(metric)) for r in self.runs() if r.get(metric) is not None]
        if not rs:
            return np.zeros(0), np.zeros(0)
        v, t = zip(*rs, strict=True)
        return np.array(v, dtype=float), np.array(t, dtype=float)

    def curve(self, metric: str) -> list[tuple[float, int, float, float]]:
        """(speed ft/s, n, mean, half-width) at each speed with data."""
        out = []
        for s in self.speeds:
            vals = self.points[s].values(metric)
            if len(vals):
                m, h = t_interval(vals)
                out.append((s, len(vals), m, h))
        return out


class Analysis:
    """Everything the report shows, computed once from the runs of a sweep.

    Parameters
    ----------
    runs : list of Run
        Every row of ``results.csv`` (:func:`read_results`); failed runs are set aside.
    columns : dict
        How the columns were read (:func:`read_results`).
    sweep_dir : Path
        The sweep's folder (scenario paths in the table may be relative to it).
    n_boot : int
        Bootstrap resamples.
    seed : int
        Seed of the one generator every bootstrap draws from, in a fixed order.

    Attributes
    ----------
    runs, failed : list of Run
        The completed and the failed runs.
    conditions : list of tuple
        Distinct conditions (scenario, strategy, sensor, network, parameters), sorted.
    series : dict
        ``(condition, aircraft) -> Series``: the lines of the figures.
    fits : dict
        ``(condition, aircraft) ->`` the quadratic fit, its bootstrap intervals and the
        minimising speed (keys ``quadratic``, ``a_interval``, ``v_min``,
        ``v_min_interval``; absent with fewer than 3 speeds).
    notes : list of str
        Problems met on the way (a scenario that cannot be loaded for its bound).
    """

    def __init__(
        self,
        runs: list[Run],
        columns: dict[str, list[str]],
        *,
        sweep_dir: Path,
        n_boot: int,
        seed: int,
    ) -> None:
        self.all_runs = runs
        self.columns = columns
        self.sweep_dir = sweep_dir
        self.n_boot = n_boot
        self.rng = np.random.default_rng(seed)
        self.failed = [r for r in runs if r.failed]
        self.runs = [r for r in runs if not r.failed]
        self.notes: list[str] = []
        self.conditions = sorted({r.condition for r in self.runs}, key=_sort_key)
        self.series: dict[tuple, Series] = {}
        for r in self.runs:
            s = self.series.setdefault((r.condition, r.aircraft), Series(r.condition, r.aircraft))
            s.points.setdefault(r.speed_key, Point()).runs.append(r)
        self.aircraft_counts = sorted({r.aircraft for r in self.runs})
        self.strategies = sorted({r.strategy for r in self.runs})
        self.scenario_names = {r.scenario: r.scenario_name for r in runs}
        self.scenarios = sorted({r.scenario_name for r in self.runs})
        self.speeds = sorted({r.speed_key for r in self.runs})
        self.seeds = sorted({r.seed for r in self.runs})
        self.bounds: dict[int, LowerBound | None] = {}  # by Run.row
        self._compute_bounds()
        self.fits: dict[tuple, dict[str, Any]] = {}
        self._compute_fits()

    # labels ----------------------------------------------------------------------
    def label(self, condition: tuple) -> str:
        """A short name for a condition: only the parts that vary in this sweep."""
        parts = []
        names = ("scenario", "strategy", "sensor", "network")
        for k, name in enumerate(names):
            values = {c[k] for c in self.conditions}
            if name == "strategy":
                parts.append(condition[k])
            elif name == "scenario" and len(values) > 1:
                parts.append(self.scenario_names.get(condition[k], condition[k]))
            elif len(values) > 1:
                parts.append(f"{name} {condition[k] or 'default'}")
        extras = condition[4]
        for j, (name, value) in enumerate(extras):
            if len({c[4][j][1] for c in self.conditions if len(c[4]) > j}) > 1:
                parts.append(f"{name}={value}")
        return ", ".join(parts)

    def series_label(self, s: Series) -> str:
        return f"{self.label(s.condition)}, {s.aircraft} aircraft"

    @property
    def primary_conditions(self) -> list[tuple]:
        """The conditions of the paper's strategy (all conditions if it is absent)."""
        paper_ = [c for c in self.conditions if c[1] == PAPER_STRATEGY]
        return paper_ or self.conditions

    # bounds ---------------------------------------------------------------------
    def _scenario(self, name: str, cache: dict[str, Any]) -> Any:
        if name in cache:
            return cache[name]
        from swarmsearch.world import load_scenario

        candidates: list[str | Path] = [name]
        if name.endswith(".toml"):
            candidates += [self.sweep_dir / name, self.sweep_dir.parent / name]
        scenario, problem = None, None
        for c in candidates:
            try:
                scenario = load_scenario(c)
                break
            except (ValueError, OSError) as exc:
                problem = str(exc).splitlines()[0] if str(exc) else type(exc).__name__
        if scenario is None:
            self.notes.append(f"scenario {name!r}: no lower bound ({problem})")
        cache[name] = scenario
        return scenario

    def _compute_bounds(self) -> None:
        scenarios: dict[str, Any] = {}
        done: dict[tuple, LowerBound | None] = {}
        for r in self.runs:
            overrides = _sensor_overrides(r.params)
            sensor = [s for s in r.sensor.split(",") if s.strip()] or None
            k = (r.scenario, r.speed_key, r.aircraft, r.sensor, overrides)
            if k not in done:
                scenario = self._scenario(r.scenario, scenarios)
                done[k] = None
                if scenario is not None:
                    try:
                        done[k] = _bound_for(scenario, r, sensor, overrides)
                    except (ValueError, TypeError) as exc:
                        self.notes.append(f"{self.label(r.condition)}: no lower bound ({exc})")
            self.bounds[r.row] = done[k]

    def bound(self, r: Run) -> LowerBound | None:
        """The run's lower bound, or None when it could not be computed."""
        return self.bounds.get(r.row)

    def efficiency(self, r: Run) -> float | None:
        """bound / mapping time, or None (no bound, or mapping never finished)."""
        b = self.bound(r)
        t = r.get("mapping_time_s")
        return None if b is None or t is None or t <= 0 else efficiency(b.bound_s, t)

    def scale_free(self, r: Run) -> float | None:
        """The run's mapping time in units of a perfect sweep, or None."""
        b = self.bound(r)
        t = r.get("mapping_time_s")
        if b is None or t is None:
            return None
        return scale_free_time(
            t, area_m2=b.area_m2, n_aircraft=r.aircraft, swath_m=b.swath_m, speed_mps=r.speed_mps
        )

    # fits -----------------------------------------------------------------------
    def _compute_fits(self) -> None:
        for key, s in sorted(self.series.items(), key=lambda kv: _sort_key(kv[0])):
            v, t = s.xy("mapping_time_s")
            entry: dict[str, Any] = {"series": self.series_label(s), "n_speeds": len(set(v))}
            if len(set(v)) >= 3:
                q = fit_quadratic(v, t)
                levels = np.unique(v)
                means = np.array([t[v == x].mean() for x in levels])
                a_boot, vmin_boot = bootstrap_quadratic(v, t, rng=self.rng, n_boot=self.n_boot)
                entry |= {
                    "quadratic": q,
                    "a_interval": _percentiles(a_boot),
                    "v_min": minimising_speed(q.a, q.b, levels, means),
                    "v_min_interval": _percentiles(vmin_boot),
                    "v_min_boot": vmin_boot,
                    "vertex_inside": q.a > 0 and levels.min() < -q.b / (2 * q.a) < levels.max(),
                }
            self.fits[key] = entry


def _sort_key(obj: Any) -> str:
    return repr(obj)


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def _sensor_overrides(params: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
    """The parameter columns that change the sensor models or the map cell."""
    return tuple(
        (k, v)
        for k, v in params
        if k.startswith(("laser.", "camera.")) or k == "height_map.resolution_m"
    )


def _bound_for(
    scenario: Any, r: Run, sensor: list[str] | None, overrides: tuple[tuple[str, str], ...]
) -> LowerBound:
    from swarmsearch.sensors.camera import CameraParams
    from swarmsearch.sensors.laser import LaserParams
    from swarmsearch.sim.overrides import replace_fields

    laser: dict[str, Any] = {}
    camera: dict[str, Any] = {}
    resolution = paper.MAP_RESOLUTION_M
    for k, text in overrides:
        head, _, name = k.partition(".")
        value = _parse_value(text)
        if head == "laser":
            laser[name] = value
        elif head == "camera":
            camera[name] = value
        else:
            resolution = float(value)
    return lower_bound(
        scenario,
        speed_mps=r.speed_mps,
        n_aircraft=r.aircraft,
        sensor=sensor,
        laser_params=replace_fields(LaserParams(), laser, where="laser"),
        camera_params=replace_fields(CameraParams(), camera, where="camera"),
        resolution_m=resolution,
    )


# -- claims ----------------------------------------------------------------------


@dataclass(frozen=True)
class Claim:
    """One of the paper's claims, and whether this sweep shows it."""

    name: str
    paper: str
    rule: str
    verdict: str
    evidence: str


def _fmt(x: float | None, spec: str = ".1f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _combine(verdicts: list[str], order: Sequence[str]) -> str:
    """One word for several series: the common verdict, else "mixed"."""
    if not verdicts:
        return "not measured in this sweep"
    if len(set(verdicts)) == 1:
        return verdicts[0]
    measured = [v for v in verdicts if v in order]
    return "mixed" if measured else verdicts[0]


def claim_quadratic(an: Analysis) -> Claim:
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
            verdicts.append("not measured in this sweep")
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
            verdicts.append("not measured in this sweep")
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
            verdicts.append("not measured in this sweep")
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
        lo, hi = _percentiles(boot)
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
    rule = (
        "recall = precision = 1 in every completed run (a run that never ran detection "
        "counts against)"
    )
    runs = an.runs
    have = [r for r in runs if r.get("recall") is not None and r.get("precision") is not None]
    if not have:
        return Claim(
            "(d) building detection accurate in every run",
            '"accurately identified the set of buildings in every scenario"',
            rule,
            "not measured in this sweep",
            "no run reports recall and precision",
        )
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
    return Claim(
        "(d) building detection accurate in every run",
        '"accurately identified the set of buildings in every scenario"',
        rule,
        "shown" if ok else "not shown",
        "; ".join(parts),
    )


def claim_separation(an: Analysis) -> Claim:
    rule = (
        f"in every run with two or more aircraft, the closest approach >= the commanded "
        f"separation - {SEPARATION_TOLERANCE_M:g} m"
    )
    have = [r for r in an.runs if r.aircraft >= 2 and r.get("separation_min_m") is not None]
    if not have:
        return Claim(
            "(e) separation kept",
            '"The graph also confirms that the simple collision avoidance logic is effective" '
            "(Fig. 14)",
            rule,
            "not measured in this sweep",
            "no run with two or more aircraft reports its closest approach",
        )
    short = [r for r in have if r.get("separation_min_m") < _commanded(r) - SEPARATION_TOLERANCE_M]
    closest = min(have, key=lambda r: r.get("separation_min_m") - _commanded(r))
    evidence = (
        f"{len(have) - len(short)} of {len(have)} runs kept it; closest "
        f"{closest.get('separation_min_m'):.1f} m against {_commanded(closest):.1f} m commanded"
    )
    return Claim(
        "(e) separation kept",
        '"The graph also confirms that the simple collision avoidance logic is effective" '
        "(Fig. 14)",
        rule,
        "not shown" if short else "shown",
        evidence,
    )


def _commanded(r: Run) -> float:
    c = r.get("separation_commanded_m")
    return paper.SEPARATION_M if c is None else c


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


# -- figures ---------------------------------------------------------------------


LINE_STYLES = ("-", "--", ":", "-.")
"""One line style per condition where a figure overlays several (colour: team size)."""


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=110, bbox_inches="tight")
    _pyplot().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _colour(an: Analysis, n: int) -> Any:
    import matplotlib

    return matplotlib.colormaps["tab10"](an.aircraft_counts.index(n) % 10)


def _panels(k: int, *, width: float = 5.2, height: float = 3.8):
    plt = _pyplot()
    cols = min(k, 3)
    rows = math.ceil(k / cols)
    fig, axes = plt.subplots(
        rows, cols, figsize=(width * cols, height * rows), squeeze=False, layout="constrained"
    )
    flat = list(axes.ravel())
    for ax in flat[k:]:
        ax.set_visible(False)
    return fig, flat[:k]


def _band(ax, an: Analysis, s: Series, metric: str, *, label: str, colour=None, **kw) -> bool:
    c = s.curve(metric)
    if not c:
        return False
    v = np.array([p[0] for p in c])
    m = np.array([p[2] for p in c])
    h = np.nan_to_num(np.array([p[3] for p in c]), nan=0.0)
    colour = colour if colour is not None else _colour(an, s.aircraft)
    kw.setdefault("linestyle", "-")
    ax.plot(v, m, marker="o", color=colour, label=label, **kw)
    ax.fill_between(v, m - h, m + h, color=colour, alpha=0.2, linewidth=0)
    return True


def _bound_curve(an: Analysis, s: Series) -> tuple[list[float], list[float]]:
    xs, ys = [], []
    for v in s.speeds:
        b = an.bound(s.points[v].runs[0])
        if b is not None:
            xs.append(v)
            ys.append(b.bound_s)
    return xs, ys


def fig_mapping_time(an: Analysis) -> Any:
    fig, axes = _panels(len(an.conditions))
    for ax, cond in zip(axes, an.conditions, strict=True):
        for n in an.aircraft_counts:
            s = an.series.get((cond, n))
            if s is None:
                continue
            _band(ax, an, s, "mapping_time_s", label=f"{n} aircraft (mean, 95% CI)")
            bx, by = _bound_curve(an, s)
            if bx:
                ax.plot(
                    bx, by, "--", color=_colour(an, n), lw=1, label=f"{n} aircraft: lower bound"
                )
        ax.set_title(an.label(cond))
        ax.set_xlabel("commanded speed, ft/s")
        ax.set_ylabel("time to complete mapping, s")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Mapping time against speed (the paper's Figs. 11 and 13)")
    return fig


def fig_fit(an: Analysis) -> Any:
    keys = [k for k, f in an.fits.items() if "quadratic" in f]
    fig, axes = _panels(max(1, len(keys)))
    if not keys:
        axes[0].text(0.5, 0.5, "fewer than 3 speeds: no quadratic", ha="center", va="center")
        return fig
    for ax, key in zip(axes, keys, strict=True):
        s, fit = an.series[key], an.fits[key]
        q: Quadratic = fit["quadratic"]
        c = s.curve("mapping_time_s")
        v = np.array([p[0] for p in c])
        m = np.array([p[2] for p in c])
        h = np.nan_to_num(np.array([p[3] for p in c]), nan=0.0)
        colour = _colour(an, s.aircraft)
        vr, tr = s.xy("mapping_time_s")
        ax.plot(vr, tr, ".", color=colour, alpha=0.4, label="runs")
        ax.errorbar(v, m, yerr=h, fmt="o", color=colour, capsize=3, label="mean, 95% CI")
        grid = np.linspace(v.min(), v.max(), 200)
        ax.plot(
            grid,
            q(grid),
            "-",
            color="k",
            lw=1,
            label=f"{q.a:.3g} v² {q.b:+.3g} v {q.c:+.3g} (R² {q.r2_means:.2f})",
        )
        lo, hi = fit["v_min_interval"]
        ax.axvspan(lo, hi, color="tab:green", alpha=0.15, label="minimising speed, 95%")
        ax.axvline(fit["v_min"], color="tab:green", lw=1)
        ax.set_title(fit["series"])
        ax.set_xlabel("commanded speed v, ft/s")
        ax.set_ylabel("time to complete mapping, s")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Quadratic fits of mapping time against speed")
    return fig


def fig_optimum(an: Analysis) -> Any:
    keys = [k for k, f in an.fits.items() if "v_min" in f]
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(7, 3.2 + 0.35 * len(keys)), layout="constrained")
    lo_p, hi_p = PAPER_OPTIMUM_FTS
    ax.axvspan(lo_p, hi_p, color="tab:orange", alpha=0.15, label="paper: 15-20 ft/s")
    for j, key in enumerate(keys):
        fit = an.fits[key]
        boot = fit["v_min_boot"]
        jitter = j + 0.25 * (an.rng.random(len(boot)) - 0.5)
        ax.plot(boot, jitter, ".", ms=2, alpha=0.15, color=_colour(an, key[1]))
        lo, hi = fit["v_min_interval"]
        ax.plot([lo, hi], [j, j], "-", color="k", lw=2)
        ax.plot(fit["v_min"], j, "D", color="k")
    ax.set_yticks(range(len(keys)), [an.fits[k]["series"] for k in keys])
    ax.set_xlabel("speed minimising mapping time, ft/s (bootstrap; bar: 95% interval)")
    if an.speeds:
        ax.set_xlim(min(an.speeds[0], lo_p) - 1, max(an.speeds[-1], hi_p) + 1)
    ax.legend(fontsize=7, loc="upper right")
    ax.grid(alpha=0.3, axis="x")
    return fig


def fig_mission_time(an: Analysis) -> Any:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for metric, ax, title in (
        ("mission_time_s", axes[0], "mission time (to CORRAL or LOITER)"),
        ("found_time_s", axes[1], "time to find the fugitive"),
    ):
        drew = False
        for (cond, _n), s in sorted(an.series.items(), key=lambda kv: _sort_key(kv[0])):
            ls = LINE_STYLES[an.conditions.index(cond) % len(LINE_STYLES)]
            drew |= _band(ax, an, s, metric, label=an.series_label(s), linestyle=ls)
        if not drew:
            ax.text(
                0.5,
                0.5,
                "not measured in this sweep",
                ha="center",
                va="center",
                transform=ax.transAxes,
            )
        ax.set_title(title)
        ax.set_xlabel("commanded speed, ft/s")
        ax.set_ylabel("s")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        if drew:
            ax.legend(fontsize=7)
    return fig


def fig_separation(an: Analysis) -> Any:
    plt = _pyplot()
    teams = [n for n in an.aircraft_counts if n >= 2]
    fig, ax = plt.subplots(figsize=(8, 4.2), layout="constrained")
    width = 0.8 * min(np.diff(an.speeds).min() if len(an.speeds) > 1 else 5.0, 5.0)
    box_w = width / max(1, len(teams))
    commanded = []
    for j, n in enumerate(teams):
        data, pos = [], []
        for v in an.speeds:
            vals = [
                r.get("separation_min_m")
                for r in an.runs
                if r.aircraft == n and r.speed_key == v and r.get("separation_min_m") is not None
            ]
            commanded += [_commanded(r) for r in an.runs if r.aircraft == n]
            if vals:
                data.append(vals)
                pos.append(v + (j - (len(teams) - 1) / 2) * box_w)
        if data:
            bp = ax.boxplot(
                data, positions=pos, widths=0.85 * box_w, patch_artist=True, manage_ticks=False
            )
            for patch in bp["boxes"]:
                patch.set_facecolor(_colour(an, n))
                patch.set_alpha(0.5)
            ax.plot([], [], "s", color=_colour(an, n), alpha=0.5, label=f"{n} aircraft")
    c = float(np.median(commanded)) if commanded else paper.SEPARATION_M
    ax.axhline(c, color="tab:red", lw=1.2, label=f"commanded {c:.2f} m")
    ax.axhline(
        c - SEPARATION_TOLERANCE_M,
        color="tab:red",
        lw=0.8,
        ls=":",
        label=f"commanded - {SEPARATION_TOLERANCE_M:g} m",
    )
    ax.set_xlabel("commanded speed, ft/s")
    ax.set_ylabel("closest approach in the run, m")
    ax.set_title("Aircraft separation (the paper's Fig. 14, one value per run)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return fig


def fig_comms(an: Analysis) -> Any:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), layout="constrained")
    for (cond, _n), s in sorted(an.series.items(), key=lambda kv: _sort_key(kv[0])):
        ls = LINE_STYLES[an.conditions.index(cond) % len(LINE_STYLES)]
        _band(axes[0], an, s, "comms_bytes_per_s", label=an.series_label(s), linestyle=ls)
    axes[0].set_xlabel("commanded speed, ft/s")
    axes[0].set_ylabel("bytes sent per second (team)")
    axes[0].set_ylim(bottom=0)
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    data = []
    for n in an.aircraft_counts:
        vals = [r.get("comms_bytes_per_s") for r in an.runs if r.aircraft == n]
        data.append([v for v in vals if v is not None])
    keep = [(n, d) for n, d in zip(an.aircraft_counts, data, strict=True) if d]
    if keep:
        axes[1].boxplot([d for _, d in keep], tick_labels=[str(n) for n, _ in keep])
    axes[1].set_xlabel("aircraft")
    axes[1].set_ylabel("bytes sent per second (team), all speeds")
    axes[1].grid(alpha=0.3)
    fig.suptitle("Communication volume")
    return fig


def fig_bounds(an: Analysis) -> Any:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    top = 0.0
    for n in an.aircraft_counts:
        pts = [
            (r.get("mapping_time_s"), an.bound(r).bound_s)
            for r in an.runs
            if r.aircraft == n and r.get("mapping_time_s") is not None and an.bound(r) is not None
        ]
        if pts:
            x, y = np.array(pts).T
            top = max(top, float(x.max()), float(y.max()))
            axes[0].plot(x, y, "o", ms=4, alpha=0.6, color=_colour(an, n), label=f"{n} aircraft")
    axes[0].plot([0, top], [0, top], "k-", lw=0.8, label="bound = actual")
    axes[0].set_xlabel("mapping time of the run, s")
    axes[0].set_ylabel("lower bound, s")
    axes[0].set_title("Lower bound against the actual time")
    axes[0].grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    for n in an.aircraft_counts:
        by_v: dict[float, list[float]] = defaultdict(list)
        for r in an.runs:
            if r.aircraft == n and (e := an.efficiency(r)) is not None:
                by_v[r.speed_key].append(e)
        if by_v:
            v = sorted(by_v)
            axes[1].plot(
                v,
                [np.mean(by_v[x]) for x in v],
                "o-",
                color=_colour(an, n),
                label=f"{n} aircraft (mean)",
            )
    axes[1].set_xlabel("commanded speed, ft/s")
    axes[1].set_ylabel("efficiency = bound / actual")
    axes[1].set_ylim(0, 1.05)
    axes[1].set_title("Efficiency (1 = no strategy could be faster)")
    axes[1].grid(alpha=0.3)
    axes[1].legend(fontsize=7)
    return fig


def fig_scale_free(an: Analysis, curves: list[Series]) -> Any:
    plt = _pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), layout="constrained")
    for s in curves:
        c_raw = s.curve("mapping_time_s")
        pts: dict[float, list[float]] = defaultdict(list)
        for r in s.runs():
            if (z := an.scale_free(r)) is not None:
                pts[r.speed_key].append(z)
        label = an.series_label(s)
        if len(an.scenarios) == 1:
            label = f"{an.scenarios[0]}, {label}"
        if c_raw:
            axes[0].plot([p[0] for p in c_raw], [p[2] for p in c_raw], "o-", label=label)
        if pts:
            v = sorted(pts)
            axes[1].plot(v, [np.mean(pts[x]) for x in v], "o-", label=label)
    axes[0].set_ylabel("time to complete mapping, s")
    axes[1].set_ylabel("scale-free time  T / (A / (N w v))")
    axes[1].axhline(1.0, color="k", lw=0.8, ls=":", label="a perfect sweep")
    for ax in axes:
        ax.set_xlabel("commanded speed, ft/s")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    one = len({s.condition[0] for s in curves}) == 1
    fig.suptitle(
        "Does the scale-free time collapse the curves?"
        + (" (one scenario in this sweep: aircraft counts only)" if one else "")
    )
    return fig


def fig_baselines(an: Analysis) -> Any:
    fig, axes = _panels(len(an.aircraft_counts))
    plt = _pyplot()
    cmap = plt.get_cmap("Dark2")
    for ax, n in zip(axes, an.aircraft_counts, strict=True):
        drew_bound = False
        for j, strategy in enumerate(an.strategies):
            for cond in an.conditions:
                s = an.series.get((cond, n))
                if s is None or cond[1] != strategy:
                    continue
                _band(ax, an, s, "mapping_time_s", label=an.label(cond), colour=cmap(j % 8))
                if not drew_bound:
                    bx, by = _bound_curve(an, s)
                    if bx:
                        ax.plot(bx, by, "k--", lw=1, label="lower bound")
                        drew_bound = True
        ax.set_title(f"{n} aircraft")
        ax.set_xlabel("commanded speed, ft/s")
        ax.set_ylabel("time to complete mapping, s")
        ax.set_ylim(bottom=0)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("Strategies side by side, with the lower bound")
    return fig


# -- the report ------------------------------------------------------------------


def _collapse(an: Analysis, curves: list[Series]) -> dict[str, Any]:
    """Spread between curves at shared speeds: raw mapping time vs scale-free time.

    The spread at a speed is the coefficient of variation (std / mean) of the curves'
    means there; the summary is its mean over the speeds at least two curves share.
    """
    raw: dict[float, list[float]] = defaultdict(list)
    norm: dict[float, list[float]] = defaultdict(list)
    for s in curves:
        for v in s.speeds:
            t = s.points[v].values("mapping_time_s")
            z = [x for r in s.points[v].runs if (x := an.scale_free(r)) is not None]
            if len(t) and len(z):
                raw[v].append(float(t.mean()))
                norm[v].append(float(np.mean(z)))
    shared = [v for v in raw if len(raw[v]) >= 2 and np.mean(raw[v]) > 0 and np.mean(norm[v]) > 0]
    if not shared:
        return {"curves": len(curves), "shared_speeds": 0}

    def cv(d: dict[float, list[float]]) -> float:
        return float(np.mean([np.std(d[v]) / np.mean(d[v]) for v in shared]))

    return {
        "curves": len(curves),
        "shared_speeds": len(shared),
        "cv_raw": cv(raw),
        "cv_scale_free": cv(norm),
    }


def _md_table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return [*out, ""]


def _mean_ci(vals: NDArray[np.float64], spec: str = ".1f") -> str:
    if not len(vals):
        return "-"
    m, h = t_interval(vals)
    return f"{m:{spec}}" + ("" if not math.isfinite(h) else f" ± {h:{spec}}")


def _jsonable(x: Any) -> Any:
    if isinstance(x, dict):
        return {str(k): _jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return _jsonable(x.tolist())
    if isinstance(x, (np.floating, float)):
        return float(x) if math.isfinite(x) else None
    if isinstance(x, (np.integer, np.bool_)):
        return x.item()
    return x


def write_report(
    sweep_dir: str | Path,
    *,
    out_dir: str | Path | None = None,
    n_boot: int = N_BOOT,
    seed: int = 0,
) -> Path:
    """Write the sweep's report and figures; returns the path of ``report.md``.

    Parameters
    ----------
    sweep_dir : path-like
        The sweep's folder, holding ``results.csv``.
    out_dir : path-like, optional
        Where to write (default ``sweep_dir / "report"``).
    n_boot : int
        Bootstrap resamples for the intervals of the optimum, the quadratic's
        curvature and the two-aircraft gain.
    seed : int
        Seed of the bootstrap's generator: the same data give the same report.

    Raises
    ------
    ReportError
        ``results.csv`` is missing, empty or malformed (one line, naming the file).
    """
    sweep = Path(sweep_dir)
    out = Path(out_dir) if out_dir is not None else sweep / "report"
    runs, columns = read_results(sweep / "results.csv")
    an = Analysis(runs, columns, sweep_dir=sweep, n_boot=n_boot, seed=seed)

    claims, gain_tables = evaluate_claims(an)

    primary = [
        s
        for k, s in sorted(an.series.items(), key=lambda kv: _sort_key(kv[0]))
        if k[0] in an.primary_conditions
    ]
    figures: dict[str, Path] = {}
    makers: list[tuple[str, Callable[[], Any], bool]] = [
        ("mapping_time", lambda: fig_mapping_time(an), bool(an.runs)),
        ("fit", lambda: fig_fit(an), any("quadratic" in f for f in an.fits.values())),
        ("optimum", lambda: fig_optimum(an), any("v_min" in f for f in an.fits.values())),
        ("mission_time", lambda: fig_mission_time(an), bool(an.runs)),
        (
            "separation",
            lambda: fig_separation(an),
            any(r.aircraft >= 2 and r.get("separation_min_m") is not None for r in an.runs),
        ),
        (
            "comms",
            lambda: fig_comms(an),
            any(r.get("comms_bytes_per_s") is not None for r in an.runs),
        ),
        ("bounds", lambda: fig_bounds(an), any(an.efficiency(r) is not None for r in an.runs)),
        (
            "scale_free",
            lambda: fig_scale_free(an, primary),
            any(an.scale_free(r) is not None for r in an.runs),
        ),
        ("baselines", lambda: fig_baselines(an), len(an.strategies) >= 2),
    ]
    for name, make, has_data in makers:
        if has_data:
            figures[name] = _save(make(), out / f"{name}.png")

    collapse = _collapse(an, primary)
    _write_bounds_csv(an, out / "bounds.csv")
    md = _markdown(an, claims, gain_tables, figures, collapse)
    path = atomic_write_text(out / "report.md", md)
    write_json(out / "summary.json", _jsonable(_summary(an, claims, gain_tables, collapse)))
    return path


def _write_bounds_csv(an: Analysis, path: Path) -> None:
    cols = [
        "key",
        "scenario",
        "strategy",
        "aircraft",
        "speed_fts",
        "sensor",
        "seed",
        "mapping_time_s",
        "sweep_s",
        "reach_s",
        "bound_s",
        "swath_m",
        "range_m",
        "efficiency",
        "scale_free_time",
    ]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(cols)
    for r in an.runs:
        b = an.bound(r)
        t = r.get("mapping_time_s")

        def num(x: float | None) -> str:
            return "" if x is None else f"{x:.6g}"

        w.writerow(
            [
                r.key,
                r.scenario_name,
                r.strategy,
                r.aircraft,
                f"{r.speed_fts:.6g}",
                r.sensor,
                r.seed,
                num(t),
                num(b and b.sweep_s),
                num(b and b.reach_s),
                num(b and b.bound_s),
                num(b and b.swath_m),
                num(b and b.range_m),
                num(an.efficiency(r)),
                num(an.scale_free(r)),
            ]
        )
    atomic_write_text(path, buf.getvalue())


def _summary(an: Analysis, claims: list[Claim], gains: list[dict], collapse: dict) -> dict:
    fits = []
    for fit in an.fits.values():
        entry: dict[str, Any] = {"series": fit["series"], "n_speeds": fit["n_speeds"]}
        if "quadratic" in fit:
            q = fit["quadratic"]
            entry |= {
                "a": q.a,
                "b": q.b,
                "c": q.c,
                "r2_runs": q.r2_runs,
                "r2_means": q.r2_means,
                "a_interval": list(fit["a_interval"]),
                "v_min_fts": fit["v_min"],
                "v_min_interval_fts": list(fit["v_min_interval"]),
            }
        fits.append(entry)
    effs = [e for r in an.runs if (e := an.efficiency(r)) is not None]
    return {
        "runs": len(an.all_runs),
        "failed": len(an.failed),
        "scenarios": an.scenarios,
        "strategies": an.strategies,
        "aircraft": an.aircraft_counts,
        "speeds_fts": an.speeds,
        "seeds": an.seeds,
        "claims": [
            {"name": c.name, "verdict": c.verdict, "rule": c.rule, "evidence": c.evidence}
            for c in claims
        ],
        "fits": fits,
        "two_aircraft_gain": gains,
        "efficiency": {
            "runs": len(effs),
            "mean": float(np.mean(effs)) if effs else None,
            "max": max(effs) if effs else None,
            "above_1": sum(e > 1 for e in effs),
        },
        "collapse": collapse,
        "notes": an.notes,
    }


def _sweep_name(sweep_dir: Path) -> str:
    """The sweep's name from its ``sweep.json`` when it has one, else the folder's name."""
    folder = sweep_dir.resolve().name
    try:
        name = json.loads((sweep_dir / "sweep.json").read_text(encoding="utf-8"))["name"]
    except (OSError, ValueError, KeyError, TypeError):
        return folder
    return f"{name} (`{folder}`)" if isinstance(name, str) and name else folder


def _markdown(
    an: Analysis,
    claims: list[Claim],
    gains: list[dict],
    figures: dict[str, Path],
    collapse: dict[str, Any],
) -> str:
    L: list[str] = []
    nm = "not measured in this sweep"

    def fig(name: str, caption: str) -> None:
        if name in figures:
            L.extend([f"![{caption}]({figures[name].name})", ""])
        else:
            L.extend([f"*{caption}: {nm}.*", ""])

    L += [f"# Sweep report: {_sweep_name(an.sweep_dir)}", ""]
    L += [
        f"{len(an.all_runs)} runs read from `results.csv`: {len(an.runs)} used, "
        f"{len(an.failed)} failed (listed at the end, excluded).",
        "",
        f"- scenarios: {', '.join(an.scenarios) or '-'}",
        f"- strategies: {', '.join(an.strategies) or '-'}",
        f"- aircraft: {', '.join(map(str, an.aircraft_counts)) or '-'}",
        f"- speeds: {', '.join(f'{v:g}' for v in an.speeds) or '-'} ft/s",
        f"- seeds: {len(an.seeds)} ({', '.join(map(str, an.seeds[:12]))}"
        f"{', ...' if len(an.seeds) > 12 else ''})",
        "",
    ]
    unfinished = [r for r in an.runs if r.get("mapping_time_s") is None]
    if unfinished:
        L += [
            f"{len(unfinished)} run(s) never finished mapping (no mapping time): they are "
            "counted in the tables' `unfinished` column and left out of the means, so the "
            "means at those points are optimistic.",
            "",
        ]

    L += ["## Claims", ""]
    L += [
        "Each of the paper's claims (Simulation Results) against this sweep, by the rule "
        "stated. Verdicts: *shown*, *consistent* (the data allow it but do not pin it "
        f"down), *suggested (not significant)*, *not shown*, *mixed* (differs between "
        f"series), *{nm}*.",
        "",
    ]
    for c in claims:
        L += [
            f"### {c.name}: **{c.verdict}**",
            "",
            f"- paper: {c.paper}",
            f"- rule: {c.rule}",
            f"- this sweep: {c.evidence}",
            "",
        ]

    L += ["## Mapping time against speed", ""]
    fig("mapping_time", "Mapping time against speed, 95% bands, lower bound dashed")
    rows = []
    for _key, s in sorted(an.series.items(), key=lambda kv: _sort_key(kv[0])):
        for v in s.speeds:
            p = s.points[v]
            t = p.values("mapping_time_s")
            b = an.bound(p.runs[0])
            effs = [e for r in p.runs if (e := an.efficiency(r)) is not None]
            rows.append(
                [
                    an.label(s.condition),
                    s.aircraft,
                    f"{v:g}",
                    len(p.runs),
                    len(p.runs) - len(t),
                    _mean_ci(t),
                    _fmt(b and b.bound_s),
                    _fmt(float(np.mean(effs)) if effs else None, ".2f"),
                ]
            )
    L += _md_table(
        [
            "condition",
            "aircraft",
            "speed ft/s",
            "runs",
            "unfinished",
            "mapping time s (mean ± 95% CI)",
            "lower bound s",
            "efficiency",
        ],
        rows,
    )

    L += ["## Quadratic fit and the optimum speed", ""]
    L += [
        "`T = a v² + b v + c`, `v` in ft/s, least squares over every completed run of a "
        "series. R² is given on the runs and on the per-speed means (seed noise excluded). "
        "The minimising speed is the vertex `-b/2a` clipped to the measured range when "
        "`a > 0`, else the measured speed with the lowest mean; intervals are "
        f"{CONFIDENCE:.0%} percentile bootstraps ({an.n_boot} resamples of the seeds at each "
        "speed).",
        "",
    ]
    rows = []
    for fit in an.fits.values():
        q = fit.get("quadratic")
        if q is None:
            rows.append(
                [fit["series"], "-", "-", "-", "-", "-", "-", f"{nm} ({fit['n_speeds']} speeds)"]
            )
            continue
        alo, ahi = fit["a_interval"]
        vlo, vhi = fit["v_min_interval"]
        rows.append(
            [
                fit["series"],
                f"{q.a:.4g} [{alo:.3g}, {ahi:.3g}]",
                f"{q.b:.4g}",
                f"{q.c:.4g}",
                f"{q.r2_runs:.3f}",
                f"{q.r2_means:.3f}",
                f"{fit['v_min']:.1f} [{vlo:.1f}, {vhi:.1f}]",
                "vertex inside the range" if fit["vertex_inside"] else "at a range end",
            ]
        )
    L += _md_table(
        [
            "series",
            "a (95%)",
            "b",
            "c",
            "R² runs",
            "R² means",
            "minimising speed ft/s (95%)",
            "note",
        ],
        rows,
    )
    fig("fit", "Per-speed means and the fitted quadratics")
    fig("optimum", "Bootstrap distribution of the minimising speed")

    L += ["## Two aircraft against one", ""]
    if gains:
        for g in gains:
            L += [f"{g['condition']}: relative gain 1 - T2/T1 by speed:", ""]
            L += _md_table(
                ["speed ft/s", *[f"{v:g}" for v in g["speeds_fts"]]],
                [["gain", *[f"{x:+.0%}" for x in g["gain"]]]],
            )
    else:
        L += [f"{nm.capitalize()}: the sweep does not fly both one and two aircraft.", ""]

    L += ["## Mission time and time to find the fugitive", ""]
    fig("mission_time", "Mission time and time to find the fugitive against speed")
    rows = []
    for _key, s in sorted(an.series.items(), key=lambda kv: _sort_key(kv[0])):
        for v in s.speeds:
            p = s.points[v]
            found = p.values("found_time_s")
            outcomes = defaultdict(int)
            for r in p.runs:
                outcomes[r.outcome or "?"] += 1
            rows.append(
                [
                    an.label(s.condition),
                    s.aircraft,
                    f"{v:g}",
                    _mean_ci(p.values("mission_time_s")),
                    _mean_ci(found),
                    f"{len(found)}/{len(p.runs)}",
                    ", ".join(f"{k} {n}" for k, n in sorted(outcomes.items())),
                ]
            )
    L += _md_table(
        [
            "condition",
            "aircraft",
            "speed ft/s",
            "mission time s",
            "found time s",
            "found",
            "outcomes",
        ],
        rows,
    )

    L += ["## Separation", ""]
    fig("separation", "Closest approach per run against speed, commanded separation in red")
    multi = [r for r in an.runs if r.aircraft >= 2 and r.get("separation_min_m") is not None]
    if multi:
        rows = []
        for n in sorted({r.aircraft for r in multi}):
            for v in an.speeds:
                vals = np.array(
                    [
                        r.get("separation_min_m")
                        for r in multi
                        if r.aircraft == n and r.speed_key == v
                    ]
                )
                below = [
                    r.get("separation_time_below_s")
                    for r in multi
                    if r.aircraft == n and r.speed_key == v
                ]
                below = [b for b in below if b is not None]
                if len(vals):
                    rows.append(
                        [
                            n,
                            f"{v:g}",
                            f"{vals.min():.1f}",
                            f"{np.median(vals):.1f}",
                            _fmt(max(below) if below else None),
                        ]
                    )
        L += _md_table(
            [
                "aircraft",
                "speed ft/s",
                "closest m (min over runs)",
                "closest m (median)",
                "longest time below commanded s",
            ],
            rows,
        )

    L += ["## Communication", ""]
    fig("comms", "Bytes sent per second against speed and per aircraft count")
    rows = []
    for n in an.aircraft_counts:
        bps = np.array(
            [v for r in an.runs if r.aircraft == n if (v := r.get("comms_bytes_per_s")) is not None]
        )
        tot = np.array(
            [v for r in an.runs if r.aircraft == n if (v := r.get("comms_bytes")) is not None]
        )
        cells = np.array(
            [
                v
                for r in an.runs
                if r.aircraft == n
                if (v := r.get("terrain_cells_per_update_mean")) is not None
            ]
        )
        rows.append([n, _mean_ci(bps), _mean_ci(tot, ".0f"), _mean_ci(cells)])
    L += _md_table(
        ["aircraft", "bytes/s (mean ± 95% CI)", "bytes per run", "terrain cells per update"], rows
    )

    L += ["## Lower bound and efficiency", ""]
    L += [
        "Every run's lower bound is `max(sweep, reach)` for its scenario, speed, team and "
        "sensors (`swarmsearch.experiments.bounds`, reasoning in docs/experiments.md): "
        "`sweep = A / (N w v)`, `reach` = the time to bring the farthest map cell within "
        "the sensor's reach of some aircraft. Efficiency = bound / actual mapping time; "
        "1 would mean no strategy could be faster. The bounds ignore turns, acceleration "
        "and occlusion, so they are loose: an efficiency well below 1 is expected of any "
        "real strategy. Per-run values are in `bounds.csv`.",
        "",
    ]
    effs = [e for r in an.runs if (e := an.efficiency(r)) is not None]
    rows = []
    seen = set()
    for r in sorted(an.runs, key=lambda r: (r.scenario_name, r.aircraft, r.speed_key, r.sensor)):
        b = an.bound(r)
        k = (r.scenario, r.aircraft, r.speed_key, r.sensor, _sensor_overrides(r.params))
        if b is None or k in seen:
            continue
        seen.add(k)
        rows.append(
            [
                r.scenario_name,
                r.aircraft,
                f"{r.speed_key:g}",
                r.sensor or "scenario's",
                f"{b.swath_m:.1f}",
                f"{b.range_m:.1f}",
                f"{b.sweep_s:.1f}",
                f"{b.reach_s:.1f}",
                f"{b.bound_s:.1f}",
            ]
        )
    L += _md_table(
        [
            "scenario",
            "aircraft",
            "speed ft/s",
            "sensor",
            "swath m",
            "reach m",
            "sweep s",
            "reach s",
            "bound s",
        ],
        rows,
    )
    if effs:
        above = sum(e > 1 for e in effs)
        L += [
            f"Efficiency over {len(effs)} runs: mean {np.mean(effs):.2f}, best "
            f"{max(effs):.2f}, worst {min(effs):.2f}."
            + (
                f" **{above} run(s) beat the bound**: the bound's assumptions do not hold "
                "for them (see docs/experiments.md)."
                if above
                else " No run beat the bound."
            ),
            "",
        ]
    fig("bounds", "Lower bound against actual mapping time; efficiency against speed")
    for note in an.notes:
        L += [f"- {note}"]
    if an.notes:
        L += [""]

    L += ["## Scale-independent measure", ""]
    L += [
        "The scale-free time `T / (A / (N w v))` is the mapping time in units of a perfect "
        "sweep of the area by the team (1 = a perfect sweep; the paper asks for such a "
        "measure as future work). If it captures the task's scale, curves of different "
        "areas and team sizes fall onto one.",
        "",
    ]
    if len(an.scenarios) == 1:
        L += [
            f"Only one scenario ({an.scenarios[0]}) in this sweep: the figure compares "
            "aircraft counts only.",
            "",
        ]
    if collapse.get("shared_speeds"):
        raw, sf = collapse["cv_raw"], collapse["cv_scale_free"]
        verdict = (
            "collapses them (spread below 10%)"
            if sf < 0.1
            else ("brings them closer" if sf < raw else "does not bring them closer")
        )
        L += [
            f"Spread between the {collapse['curves']} curves (coefficient of variation of "
            f"their means at the {collapse['shared_speeds']} shared speeds): raw mapping "
            f"time {raw:.0%}, scale-free time {sf:.0%}: the normalisation {verdict}.",
            "",
        ]
    else:
        L += ["Fewer than two curves share a speed: nothing to collapse in this sweep.", ""]
    fig("scale_free", "Mapping time and scale-free time against speed")

    L += ["## Baselines", ""]
    if len(an.strategies) >= 2:
        for n in an.aircraft_counts:
            rows = []
            for v in an.speeds:
                row: list[Any] = [f"{v:g}"]
                bound = None
                for strat in an.strategies:
                    vals = np.array(
                        [
                            t
                            for r in an.runs
                            if r.aircraft == n and r.speed_key == v and r.strategy == strat
                            if (t := r.get("mapping_time_s")) is not None
                        ]
                    )
                    row.append(_mean_ci(vals))
                    for r in an.runs:
                        if r.aircraft == n and r.speed_key == v and an.bound(r) is not None:
                            bound = an.bound(r).bound_s
                            break
                rows.append([*row, _fmt(bound)])
            L += [f"{n} aircraft, mapping time s (mean ± 95% CI):", ""]
            L += _md_table(["speed ft/s", *an.strategies, "lower bound"], rows)
        fig("baselines", "Mapping time per strategy with the lower bound")
    else:
        L += [
            f"Only one strategy ({', '.join(an.strategies) or '-'}) in this sweep: no "
            "baselines to compare.",
            "",
        ]

    L += ["## Failed runs", ""]
    if an.failed:
        rows = [
            [
                r.row,
                r.key or "-",
                r.scenario_name,
                r.strategy,
                r.aircraft,
                f"{r.speed_key:g}",
                r.seed,
                r.error.replace("|", "/").splitlines()[0][:200],
            ]
            for r in an.failed
        ]
        L += _md_table(
            ["line", "key", "scenario", "strategy", "aircraft", "speed ft/s", "seed", "error"], rows
        )
    else:
        L += ["None.", ""]

    L += ["## Columns", ""]
    L += [
        f"- parameters: {', '.join(an.columns['parameters'])}",
        f"- metrics: {', '.join(an.columns['metrics'])}",
        "",
    ]
    return "\n".join(L)
