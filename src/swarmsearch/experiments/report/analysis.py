"""The analysis behind the report: runs grouped into series, their fits and bounds.

:class:`Analysis` computes, once, everything the claims, the figures and the Markdown
show: the runs of each (condition, team size, speed) point, the quadratic fit of each
series with its bootstrap intervals, every run's lower bound and efficiency
(:mod:`swarmsearch.experiments.bounds`), and whether the scale-free time collapses the
curves (:func:`collapse`).
"""

from __future__ import annotations

import json
from collections import defaultdict
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch import paper
from swarmsearch.experiments.bounds import LowerBound, efficiency, lower_bound, scale_free_time
from swarmsearch.experiments.report.results import PAPER_STRATEGY, Run
from swarmsearch.experiments.report.stats import (
    bootstrap_quadratic,
    fit_quadratic,
    minimising_speed,
    percentile_interval,
    t_interval,
)

__all__ = ["Analysis", "Point", "Series", "collapse", "seed_means", "sensor_overrides"]


def seed_means(pairs: Iterable[tuple[int, float]]) -> dict[int, float]:
    """Seed -> the mean of its values, from ``(seed, value)`` pairs, seeds in first-seen
    order: the unit of replication when a case parameter is crossed with the seeds
    (:attr:`Run.case`). A seed's one value stays itself bit for bit."""
    by_seed: dict[int, list[float]] = {}
    for seed, v in pairs:
        by_seed.setdefault(seed, []).append(v)
    return {s: vs[0] if len(vs) == 1 else float(np.mean(vs)) for s, vs in by_seed.items()}


@dataclass
class Point:
    """Runs of one (condition, aircraft, speed)."""

    runs: list[Run] = field(default_factory=list)

    def values(self, metric: str) -> NDArray[np.float64]:
        """The metric per seed, shape (k,): the seeds whose runs report it, in the order
        they first appear, each the mean over its runs (one run a seed in most sweeps;
        several when a case parameter is crossed with the seeds, :attr:`Run.case`,
        whose runs share the seed's start and draws, so the seed stays the unit of
        replication of every interval and bootstrap)."""
        pairs = [(r.seed, v) for r in self.runs if (v := r.get(metric)) is not None]
        return np.array(list(seed_means(pairs).values()), dtype=float)

    def count(self, metric: str) -> int:
        """How many of the point's runs report the metric."""
        return sum(r.get(metric) is not None for r in self.runs)


@dataclass
class Series:
    """One line of a figure: a condition and a team size, over speed."""

    condition: tuple
    aircraft: int
    points: dict[float, Point] = field(default_factory=dict)

    @property
    def speeds(self) -> list[float]:
        """The speeds flown, ft/s (:attr:`Run.speed_key`), ascending."""
        return sorted(self.points)

    def runs(self) -> list[Run]:
        """Every run of the series, by speed."""
        return [r for s in self.speeds for r in self.points[s].runs]

    def xy(self, metric: str) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """(speed ft/s, metric) per speed and seed with data (:meth:`Point.values`), two
        arrays (k,)."""
        per_speed = [(s, self.points[s].values(metric)) for s in self.speeds]
        v = [s for s, t in per_speed for _ in range(len(t))]
        if not v:
            return np.zeros(0), np.zeros(0)
        return np.array(v, dtype=float), np.concatenate([t for _, t in per_speed])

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
    rng : numpy.random.Generator
        The one generator of every random draw of the report: the fits' bootstraps
        here, then the claims' (:func:`~swarmsearch.experiments.report.claims.evaluate_claims`)
        and the optimum figure's jitter, in the writer's order.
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
        self.conditions = sorted({r.condition for r in self.runs}, key=repr)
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
        """The condition's label and the team size: one line of a figure's legend."""
        return f"{self.label(s.condition)}, {s.aircraft} aircraft"

    def ordered_series(self) -> list[Series]:
        """Every series in one fixed order (by its key's repr): the order of every table,
        legend and bootstrap draw, so the same table gives the same report."""
        return [self.series[k] for k in sorted(self.series, key=repr)]

    @property
    def primary_series(self) -> list[Series]:
        """The series of :attr:`primary_conditions`, in :meth:`ordered_series` order."""
        return [s for s in self.ordered_series() if s.condition in self.primary_conditions]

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
            overrides = sensor_overrides(r.params)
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
        for s in self.ordered_series():
            key = (s.condition, s.aircraft)
            v, t = s.xy("mapping_time_s")
            entry: dict[str, Any] = {"series": self.series_label(s), "n_speeds": len(set(v))}
            if len(set(v)) >= 3:
                q = fit_quadratic(v, t)
                levels = np.unique(v)
                means = np.array([t[v == x].mean() for x in levels])
                a_boot, vmin_boot = bootstrap_quadratic(v, t, rng=self.rng, n_boot=self.n_boot)
                entry |= {
                    "quadratic": q,
                    "a_interval": percentile_interval(a_boot),
                    "v_min": minimising_speed(q.a, q.b, levels, means),
                    "v_min_interval": percentile_interval(vmin_boot),
                    "v_min_boot": vmin_boot,
                    "vertex_inside": q.a > 0 and levels.min() < -q.b / (2 * q.a) < levels.max(),
                }
            self.fits[key] = entry


def _parse_value(text: str) -> Any:
    try:
        return json.loads(text)
    except ValueError:
        return text


def sensor_overrides(params: tuple[tuple[str, str], ...]) -> tuple[tuple[str, str], ...]:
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


def collapse(an: Analysis) -> dict[str, Any]:
    """Spread between curves at shared speeds: raw mapping time vs scale-free time.

    The curves are :attr:`Analysis.primary_series`. The spread at a speed is the
    coefficient of variation (std / mean) of the curves' means there; the summary is its
    mean over the speeds at least two curves share.

    Returns
    -------
    dict
        ``curves`` and ``shared_speeds`` (counts), and with a shared speed ``cv_raw``
        and ``cv_scale_free`` (fractions).
    """
    curves = an.primary_series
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
