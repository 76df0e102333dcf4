"""Writing the report's files: ``report.md``, ``summary.json``, ``bounds.csv``, the figures.

:func:`write_report` reads the table, analyses it, judges the claims, has the figures
the data allow drawn (:mod:`swarmsearch.viz.study_figures`, imported only when
figures are asked for) and writes every file atomically.
"""

from __future__ import annotations

import csv
import io
from pathlib import Path
from typing import Any

import numpy as np

from swarmsearch.experiments.report.analysis import Analysis, collapse
from swarmsearch.experiments.report.claims import Claim, evaluate_claims
from swarmsearch.experiments.report.fugitive_claims import moves
from swarmsearch.experiments.report.markdown import Figures, render_markdown
from swarmsearch.experiments.report.results import read_results
from swarmsearch.experiments.report.stats import N_BOOT
from swarmsearch.experiments.report.strategy_claims import evaluate_strategy_claims
from swarmsearch.fileio import atomic_write_text, plain_json, write_json

__all__ = ["BOUNDS_COLUMNS", "FIGURES", "drawable_figures", "summary", "write_report"]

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
    "fugitive_speed",
)
"""The report's figures (PNG stems), in the order they are drawn."""

BOUNDS_COLUMNS = (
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
)
"""The columns of ``bounds.csv``: one row per completed run (times s, lengths m)."""


def write_report(
    sweep_dir: str | Path,
    *,
    out_dir: str | Path | None = None,
    n_boot: int = N_BOOT,
    seed: int = 0,
    figures: bool = True,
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
    figures : bool
        Draw the figures (matplotlib). Without them ``report.md`` says "not drawn"
        where a figure would be, and is otherwise the same text.

    Raises
    ------
    ReportError
        ``results.csv`` is missing, empty or malformed (one line, naming the file).
    """
    sweep = Path(sweep_dir)
    out = Path(out_dir) if out_dir is not None else sweep / "report"
    runs, columns = read_results(sweep / "results.csv")
    an = Analysis(runs, columns, sweep_dir=sweep, n_boot=n_boot, seed=seed)
    # The order matters: the fits (in Analysis), the claims and then the optimum
    # figure draw from one generator.
    claims, gain_tables = evaluate_claims(an)
    strategy = evaluate_strategy_claims(an)  # draws nothing from the generator
    drawable = drawable_figures(an)
    written: dict[str, Path] = {}
    if figures:
        from swarmsearch.viz.study_figures import write_study_figures

        written = write_study_figures(an, out, drawable)
    spread = collapse(an)
    _write_bounds_csv(an, out / "bounds.csv")
    md = render_markdown(an, claims, gain_tables, Figures(written, drawable), spread, strategy)
    path = atomic_write_text(out / "report.md", md)
    doc = summary(an, claims, gain_tables, spread, strategy)
    write_json(out / "summary.json", plain_json(doc))
    return path


def drawable_figures(an: Analysis) -> list[str]:
    """The figures of :data:`FIGURES` the sweep holds data for, in that order.

    Separation needs a team of two or more that reports its closest approach,
    baselines two strategies, the fugitive's speed a run in which he moves; a sweep
    without them gets "not measured in this sweep".
    """
    runs = an.runs
    has_data = {
        "mapping_time": bool(runs),
        "fit": any("quadratic" in f for f in an.fits.values()),
        "optimum": any("v_min" in f for f in an.fits.values()),
        "mission_time": any(r.outcome != "MAPPED" for r in runs),
        "separation": any(r.aircraft >= 2 and r.get("separation_min_m") is not None for r in runs),
        "comms": any(r.get("comms_bytes_per_s") is not None for r in runs),
        "bounds": any(an.efficiency(r) is not None for r in runs),
        "scale_free": any(an.scale_free(r) is not None for r in runs),
        "baselines": len(an.strategies) >= 2,
        "fugitive_speed": any(moves(r) for r in an.all_runs),
    }
    return [name for name in FIGURES if has_data[name]]


def _num(x: float | None) -> str:
    return "" if x is None else f"{x:.6g}"


def _write_bounds_csv(an: Analysis, path: Path) -> None:
    """``bounds.csv``: every completed run's bound, efficiency and scale-free time."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(BOUNDS_COLUMNS)
    for r in an.runs:
        b = an.bound(r)
        w.writerow(
            [
                r.key, r.scenario_name, r.strategy, r.aircraft, f"{r.speed_fts:.6g}", r.sensor,
                r.seed, _num(r.get("mapping_time_s")), _num(b and b.sweep_s),
                _num(b and b.reach_s), _num(b and b.bound_s), _num(b and b.swath_m),
                _num(b and b.range_m), _num(an.efficiency(r)), _num(an.scale_free(r)),
            ]
        )  # fmt: skip
    atomic_write_text(path, buf.getvalue())


def _fit_summary(fit: dict[str, Any]) -> dict[str, Any]:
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
    return entry


def _claim_docs(claims: list[Claim]) -> list[dict[str, str]]:
    return [
        {"name": c.name, "verdict": c.verdict, "rule": c.rule, "evidence": c.evidence}
        for c in claims
    ]


def summary(
    an: Analysis,
    claims: list[Claim],
    gains: list[dict[str, Any]],
    spread: dict[str, Any],
    strategy: tuple[list[Claim], dict[str, Any]] | None = None,
) -> dict[str, Any]:
    """The content of ``summary.json``: counts, claims, fits, gains, efficiency, collapse,
    and with ``strategy`` the strategy study's claims (``strategy_claims``) and tables
    (``gain_by_team``, ``found_against_speed``).

    Values may be numpy scalars; :func:`swarmsearch.fileio.plain_json` makes them JSON.
    """
    effs = [e for r in an.runs if (e := an.efficiency(r)) is not None]
    return {
        "runs": len(an.all_runs),
        "failed": len(an.failed),
        "scenarios": an.scenarios,
        "strategies": an.strategies,
        "aircraft": an.aircraft_counts,
        "speeds_fts": an.speeds,
        "seeds": an.seeds,
        "claims": _claim_docs(claims),
        **(
            {} if strategy is None else {"strategy_claims": _claim_docs(strategy[0]), **strategy[1]}
        ),
        "fits": [_fit_summary(fit) for fit in an.fits.values()],
        "two_aircraft_gain": gains,
        "efficiency": {
            "runs": len(effs),
            "mean": float(np.mean(effs)) if effs else None,
            "max": max(effs) if effs else None,
            "above_1": sum(e > 1 for e in effs),
        },
        "collapse": spread,
        "notes": an.notes,
    }
