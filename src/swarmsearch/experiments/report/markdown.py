"""``report.md``: the report's text, one function per section.

Each ``_section`` function returns its lines (a blank line after each paragraph and
table); :func:`render_markdown` joins them in the report's order. Nothing here
computes a statistic the summary does not hold: the numbers come from the
:class:`~swarmsearch.experiments.report.analysis.Analysis` and the claims.
"""

from __future__ import annotations

import json
import math
from collections import defaultdict
from collections.abc import Callable, Collection, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.experiments.report.analysis import Analysis, Point, sensor_overrides
from swarmsearch.experiments.report.claims import NOT_MEASURED, Claim
from swarmsearch.experiments.report.stats import CONFIDENCE, t_interval

__all__ = ["Figures", "render_markdown"]


@dataclass(frozen=True)
class Figures:
    """The report's figures: those written (name -> PNG path) and those the data allow.

    A figure the data allow but nobody drew (no figure writer was given) is "not
    drawn"; one the data do not allow is "not measured in this sweep".
    """

    written: Mapping[str, Path]
    drawable: Collection[str]

    def embed(self, name: str, caption: str) -> list[str]:
        """The Markdown image of figure ``name``, or a line saying why there is none."""
        if name in self.written:
            return [f"![{caption}]({self.written[name].name})", ""]
        why = "not drawn" if name in self.drawable else NOT_MEASURED
        return [f"*{caption}: {why}.*", ""]


def render_markdown(
    an: Analysis,
    claims: list[Claim],
    gains: list[dict[str, Any]],
    figures: Figures,
    collapse: dict[str, Any],
    strategy: tuple[list[Claim], dict[str, Any]] | None = None,
) -> str:
    """The whole of ``report.md``.

    Parameters
    ----------
    an : Analysis
    claims : list of Claim
        The five claims (:func:`~swarmsearch.experiments.report.claims.evaluate_claims`).
    gains : list of dict
        The two-aircraft gain tables behind claim (c).
    figures : Figures
        Which figures were written, and which the data allow.
    collapse : dict
        :func:`~swarmsearch.experiments.report.analysis.collapse`.
    strategy : (list of Claim, dict), optional
        The strategy study's claims and tables
        (:func:`~swarmsearch.experiments.report.strategy_claims.evaluate_strategy_claims`);
        without them the report has no strategy sections.
    """
    s_claims, s_tables = strategy if strategy is not None else ([], {})
    sections = (
        _header(an),
        _claims_section(claims),
        _strategy_claims_section(s_claims),
        _gain_by_team_section(s_tables.get("gain_by_team")),
        _moving_fugitive_section(s_tables.get("found_against_speed"), figures),
        _mapping_time_section(an, figures),
        _fit_section(an, figures),
        _gain_section(gains),
        _mission_section(an, figures),
        _detection_section(an),
        _separation_section(an, figures),
        _comms_section(an, figures),
        _bounds_section(an, figures),
        _scale_free_section(an, collapse, figures),
        _baselines_section(an, figures),
        _failed_section(an),
        _columns_section(an),
    )
    return "\n".join(line for lines in sections for line in lines)


# -- formatting ------------------------------------------------------------------------


def _table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> list[str]:
    out = ["| " + " | ".join(header) + " |", "|" + "|".join("---" for _ in header) + "|"]
    out += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return [*out, ""]


def _fmt(x: float | None, spec: str = ".1f") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "-"
    return format(x, spec)


def _mean_ci(vals: NDArray[np.float64], spec: str = ".1f") -> str:
    if not len(vals):
        return "-"
    m, h = t_interval(vals)
    return f"{m:{spec}}" + ("" if not math.isfinite(h) else f" ± {h:{spec}}")


def _sweep_name(sweep_dir: Path) -> str:
    """The sweep's name from its ``sweep.json`` when it has one, else the folder's name."""
    folder = sweep_dir.resolve().name
    try:
        name = json.loads((sweep_dir / "sweep.json").read_text(encoding="utf-8"))["name"]
    except (OSError, ValueError, KeyError, TypeError):
        return folder
    return f"{name} (`{folder}`)" if isinstance(name, str) and name else folder


# -- sections ----------------------------------------------------------------------------


def _header(an: Analysis) -> list[str]:
    """The title, what was read, and a warning about runs that never finished mapping."""
    seeds = ", ".join(map(str, an.seeds[:12])) + (", ..." if len(an.seeds) > 12 else "")
    lines = [
        f"# Sweep report: {_sweep_name(an.sweep_dir)}",
        "",
        f"{len(an.all_runs)} runs read from `results.csv`: {len(an.runs)} used, "
        f"{len(an.failed)} failed (listed at the end, excluded).",
        "",
        f"- scenarios: {', '.join(an.scenarios) or '-'}",
        f"- strategies: {', '.join(an.strategies) or '-'}",
        f"- aircraft: {', '.join(map(str, an.aircraft_counts)) or '-'}",
        f"- speeds: {', '.join(f'{v:g}' for v in an.speeds) or '-'} ft/s",
        f"- seeds: {len(an.seeds)} ({seeds})",
        "",
    ]
    cases = sorted({r.case for r in an.runs if r.case}, key=repr)
    if cases:
        names = sorted({k for c in cases for k, _ in c})
        lines += [
            f"Cases crossed with the seeds: {', '.join(names)} ({len(cases)} values). A "
            "table's mean and interval are over the seeds, each seed's value the mean over "
            "its cases (for `fugitive`: him equally likely in each of the buildings flown).",
            "",
        ]
    no_mapping = [r for r in an.runs if r.get("mapping_time_s") is None]
    # A run that found him while still mapping (searching while mapping) ended in
    # CORRAL with no mapping time: that is not a mapping that never finished.
    early = [r for r in no_mapping if r.found_while_mapping]
    unfinished = [r for r in no_mapping if not r.found_while_mapping]
    if early:
        lines += [
            f"{len(early)} run(s) found the fugitive before mapping was over (searching "
            "while mapping), so they have no mapping time: counted in the tables' "
            "`unfinished` column and left out of the mapping means (which then describe the "
            "runs that mapped to the end), kept in the find times.",
            "",
        ]
    if unfinished:
        lines += [
            f"{len(unfinished)} run(s) never finished mapping (no mapping time): they are "
            "counted in the tables' `unfinished` column and left out of the means, so the "
            "means at those points are optimistic.",
            "",
        ]
    return lines


def _claims_section(claims: list[Claim]) -> list[str]:
    """Each claim: its verdict, the paper's words, the rule and this sweep's evidence."""
    lines = [
        "## Claims",
        "",
        "Each of the paper's claims (Simulation Results) against this sweep, by the rule "
        "stated. Verdicts: *shown*, *consistent* (the data allow it but do not pin it "
        f"down), *suggested (not significant)*, *not shown*, *mixed* (differs between "
        f"series), *{NOT_MEASURED}*.",
        "",
    ]
    for c in claims:
        lines += [
            f"### {c.name}: **{c.verdict}**",
            "",
            f"- paper: {c.paper}",
            f"- rule: {c.rule}",
            f"- this sweep: {c.evidence}",
            "",
        ]
    return lines


def _cell(text: str) -> str:
    """Text for a Markdown table cell: no pipes, one line."""
    return " ".join(str(text).replace("|", "/").split())


def _strategy_claims_section(claims: list[Claim]) -> list[str]:
    """The strategy study's claims (issue 15) as one table: claim, verdict, rule, data."""
    if not claims:
        return []
    rows = [[_cell(c.name), f"**{c.verdict}**", _cell(c.rule), _cell(c.evidence)] for c in claims]
    return [
        "## Strategy claims",
        "",
        "Issue 15's targets for the strategies beyond the paper's, against this sweep, each "
        "by the rule stated (`swarmsearch.experiments.report.strategy_claims`; rules "
        "tabled in docs/experiments.md). Coordinated: a strategy told the team's "
        "positions (`partition`, `sweep`); baseline: the others but `voronoi`, the paper's "
        "(uncoordinated) rule. Savings are `1 - T/T_other` of the mapping time, paired by "
        "seed.",
        "",
        *_table(["claim", "verdict", "rule", "this sweep"], rows),
    ]


def _gain_by_team_section(table: list[dict[str, Any]] | None) -> list[str]:
    """The best coordinated strategy's saving against voronoi by team size (claim (s4))."""
    if not table or not any(row["aircraft"] for row in table):
        return []
    rows = [
        [row["context"], row["strategy"],
         ", ".join(f"{n}: {g:+.1%}" for n, g in zip(row["aircraft"], row["gain"], strict=True))]
        for row in table
    ]  # fmt: skip
    return [
        "### Coordinated saving against voronoi by team size",
        "",
        *_table(["context", "strategy", "saving by aircraft (mean, paired by seed)"], rows),
    ]


def _moving_fugitive_section(table: list[dict[str, Any]] | None, figures: Figures) -> list[str]:
    """A fugitive who moves: the found fraction against his speed."""
    if table is None:
        return []
    lines = ["## A fugitive who moves: found against his speed", ""]
    if not table:
        return [*lines, f"{NOT_MEASURED.capitalize()}: no run with `fugitive_moves`.", ""]
    rows = [
        [
            row["strategy"], row["aircraft"], f"{row['speed_fts']:g}",
            f"{row['rate_per_s']:.4g}", f"{row['fugitive_speed_mps']:g}", row["runs"],
            f"{row['found']} ({row['fraction']:.0%})",
            f"[{row['interval'][0]:.0%}, {row['interval'][1]:.0%}]",
            _fmt(row["median_found_s"]), row["found_in_open"],
            _fmt(row["in_sight_mean"], ".2f"),
        ]
        for row in table
    ]  # fmt: skip
    header = [
        "strategy", "aircraft", "speed ft/s", "his rate /s", "his speed m/s", "runs", "found",
        "95% Wilson", "median find s", "found in open", "in sight (hold)",
    ]  # fmt: skip
    caption = "Found fraction against the fugitive's speed, 95% Wilson intervals"
    return [
        *lines,
        "Runs with `fugitive_moves` (docs/fugitive.md); a failed run counts as not found. "
        "Find times are from the mission's start.",
        "",
        *_table(header, rows),
        *figures.embed("fugitive_speed", caption),
    ]


def _point_rows(an: Analysis, cells: Callable[[Point], list[Any]]) -> list[list[Any]]:
    """A table's rows, one a point in :meth:`Analysis.ordered_series` order: condition,
    aircraft and speed (ft/s), then ``cells(point)``."""
    return [
        [an.label(s.condition), s.aircraft, f"{v:g}", *cells(s.points[v])]
        for s in an.ordered_series()
        for v in s.speeds
    ]


def _mapping_time_section(an: Analysis, figures: Figures) -> list[str]:
    """Mapping time per point: runs, unfinished, mean and interval, bound, efficiency."""

    def cells(p: Point) -> list[Any]:
        t = p.values("mapping_time_s")
        b = an.bound(p.runs[0])
        effs = [e for r in p.runs if (e := an.efficiency(r)) is not None]
        return [
            len(p.runs), len(p.runs) - p.count("mapping_time_s"), _mean_ci(t),
            _fmt(b and b.bound_s),
            _fmt(float(np.mean(effs)) if effs else None, ".2f"),
        ]  # fmt: skip

    rows = _point_rows(an, cells)
    header = [
        "condition", "aircraft", "speed ft/s", "runs", "unfinished",
        "mapping time s (mean ± 95% CI)", "lower bound s", "efficiency",
    ]  # fmt: skip
    return [
        "## Mapping time against speed",
        "",
        *figures.embed("mapping_time", "Mapping time against speed, 95% bands, lower bound dashed"),
        *_table(header, rows),
    ]


def _fit_row(fit: dict[str, Any]) -> list[Any]:
    q = fit.get("quadratic")
    if q is None:
        return [fit["series"], *["-"] * 6, f"{NOT_MEASURED} ({fit['n_speeds']} speeds)"]
    alo, ahi = fit["a_interval"]
    vlo, vhi = fit["v_min_interval"]
    return [
        fit["series"], f"{q.a:.4g} [{alo:.3g}, {ahi:.3g}]", f"{q.b:.4g}", f"{q.c:.4g}",
        f"{q.r2_runs:.3f}", f"{q.r2_means:.3f}", f"{fit['v_min']:.1f} [{vlo:.1f}, {vhi:.1f}]",
        "vertex inside the range" if fit["vertex_inside"] else "at a range end",
    ]  # fmt: skip


def _fit_section(an: Analysis, figures: Figures) -> list[str]:
    """The quadratic of each series and its minimising speed, with intervals."""
    header = [
        "series", "a (95%)", "b", "c", "R² runs", "R² means", "minimising speed ft/s (95%)",
        "note",
    ]  # fmt: skip
    return [
        "## Quadratic fit and the optimum speed",
        "",
        "`T = a v² + b v + c`, `v` in ft/s, least squares over every completed run of a "
        "series. R² is given on the runs and on the per-speed means (seed noise excluded). "
        "The minimising speed is the vertex `-b/2a` clipped to the measured range when "
        "`a > 0`, else the measured speed with the lowest mean; intervals are "
        f"{CONFIDENCE:.0%} percentile bootstraps ({an.n_boot} resamples of the seeds at each "
        "speed).",
        "",
        *_table(header, [_fit_row(fit) for fit in an.fits.values()]),
        *figures.embed("fit", "Per-speed means and the fitted quadratics"),
        *figures.embed("optimum", "Bootstrap distribution of the minimising speed"),
    ]


def _gain_section(gains: list[dict[str, Any]]) -> list[str]:
    """The relative gain of two aircraft over one, by speed (claim (c)'s tables)."""
    lines = ["## Two aircraft against one", ""]
    if not gains:
        why = "the sweep does not fly both one and two aircraft"
        return [*lines, f"{NOT_MEASURED.capitalize()}: {why}.", ""]
    for g in gains:
        lines += [f"{g['condition']}: relative gain 1 - T2/T1 by speed:", ""]
        lines += _table(
            ["speed ft/s", *[f"{v:g}" for v in g["speeds_fts"]]],
            [["gain", *[f"{x:+.0%}" for x in g["gain"]]]],
        )
    return lines


def _mission_section(an: Analysis, figures: Figures) -> list[str]:
    """Mission time, time to find the fugitive, and the outcomes, per point."""

    def cells(p: Point) -> list[Any]:
        found = p.values("found_time_s")
        outcomes: dict[str, int] = defaultdict(int)
        for r in p.runs:
            outcomes[r.outcome or "?"] += 1
        return [
            _mean_ci(p.values("mission_time_s")), _mean_ci(found),
            f"{p.count('found_time_s')}/{len(p.runs)}",
            ", ".join(f"{k} {n}" for k, n in sorted(outcomes.items())),
        ]  # fmt: skip

    title = "## Mission time and time to find the fugitive"
    if an.runs and all(r.outcome == "MAPPED" for r in an.runs):
        return [
            title, "",
            'Every run stopped once mapped (`until = "mapped"`): no search was flown, so '
            "there are no mission or find times here.", "",
        ]  # fmt: skip
    rows = _point_rows(an, cells)
    header = [
        "condition", "aircraft", "speed ft/s", "mission time s", "found time s", "found",
        "outcomes",
    ]  # fmt: skip
    caption = "Mission time and time to find the fugitive against speed"
    return [
        title,
        "",
        *figures.embed("mission_time", caption),
        *_table(header, rows),
    ]


DETECTION_METRICS = (
    ("recall", ".2f"),
    ("precision", ".2f"),
    ("mean_iou", ".2f"),
    ("outline_mean_iou", ".2f"),
    ("split_errors", ".1f"),
    ("merge_errors", ".1f"),
)
"""The detection table's measures (``buildings`` of ``result.json``) and their format."""


def _detection_section(an: Analysis) -> list[str]:
    """Building detection per point: the detecting aircraft's list against the truth."""
    title = "## Building detection"
    if not any(r.get("recall") is not None for r in an.runs):
        return [title, "", "Not measured in this sweep: no run reports a detection.", ""]

    def cells(p: Point) -> list[Any]:
        out: list[Any] = [f"{p.count('recall')}/{len(p.runs)}"]
        for metric, spec in DETECTION_METRICS:
            per_run = [x for r in p.runs if (x := r.get(metric)) is not None]
            if not per_run:
                out.append("-")
                continue
            # The worst run beside the mean: the least recall, precision or IoU, the
            # most split or merge errors.
            worst = max(per_run) if metric.endswith("errors") else min(per_run)
            out.append(f"{float(np.mean(p.values(metric))):{spec}} ({worst:{spec}})")
        return out

    header = [
        "condition", "aircraft", "speed ft/s", "detected", "recall", "precision",
        "rectangle IoU", "outline IoU", "split errors", "merge errors",
    ]  # fmt: skip
    return [
        title,
        "",
        "The detecting aircraft's hiding places against the truth footprints (buildings "
        "too small for the map left out), mean over the seeds with the worst run in "
        "brackets; split errors: truth buildings sharing a detection; merge errors: "
        'detections sharing a truth building (docs/buildings.md, "Scores").',
        "",
        *_table(header, _point_rows(an, cells)),
    ]


def _separation_section(an: Analysis, figures: Figures) -> list[str]:
    """The closest approach per team size and speed (teams of two or more only)."""
    caption = "Closest approach per run against speed, commanded separation in red"
    lines = ["## Separation", "", *figures.embed("separation", caption)]
    multi = [r for r in an.runs if r.aircraft >= 2 and r.get("separation_min_m") is not None]
    if not multi:
        return lines
    rows = []
    for n in sorted({r.aircraft for r in multi}):
        for v in an.speeds:
            here = [r for r in multi if r.aircraft == n and r.speed_key == v]
            vals = np.array([r.get("separation_min_m") for r in here])
            below = [b for r in here if (b := r.get("separation_time_below_s")) is not None]
            if len(vals):
                rows.append(
                    [n, f"{v:g}", f"{vals.min():.1f}", f"{np.median(vals):.1f}",
                     _fmt(max(below) if below else None)]
                )  # fmt: skip
    header = [
        "aircraft", "speed ft/s", "closest m (min over runs)", "closest m (median)",
        "longest time below commanded s",
    ]  # fmt: skip
    return [*lines, *_table(header, rows)]


def _comms_section(an: Analysis, figures: Figures) -> list[str]:
    """Bytes per second, bytes per run and terrain cells per update, per team size."""
    rows = []
    for n in an.aircraft_counts:

        def values(metric: str, n: int = n) -> NDArray[np.float64]:
            return np.array(
                [v for r in an.runs if r.aircraft == n if (v := r.get(metric)) is not None]
            )

        rows.append(
            [
                n,
                _mean_ci(values("comms_bytes_per_s")),
                _mean_ci(values("comms_bytes"), ".0f"),
                _mean_ci(values("terrain_cells_per_update_mean")),
            ]
        )
    header = ["aircraft", "bytes/s (mean ± 95% CI)", "bytes per run", "terrain cells per update"]
    caption = "Bytes sent per second against speed and per aircraft count"
    return ["## Communication", "", *figures.embed("comms", caption), *_table(header, rows)]


def _bound_rows(an: Analysis) -> list[list[Any]]:
    """One row per distinct bound: (scenario, team, speed, sensor, sensor overrides)."""
    rows = []
    seen = set()
    for r in sorted(an.runs, key=lambda r: (r.scenario_name, r.aircraft, r.speed_key, r.sensor)):
        b = an.bound(r)
        k = (r.scenario, r.aircraft, r.speed_key, r.sensor, sensor_overrides(r.params))
        if b is None or k in seen:
            continue
        seen.add(k)
        rows.append(
            [
                r.scenario_name, r.aircraft, f"{r.speed_key:g}", r.sensor or "scenario's",
                f"{b.swath_m:.1f}", f"{b.range_m:.1f}", f"{b.sweep_s:.1f}", f"{b.reach_s:.1f}",
                f"{b.bound_s:.1f}",
            ]
        )  # fmt: skip
    return rows


def _efficiency_summary(an: Analysis) -> list[str]:
    effs = [e for r in an.runs if (e := an.efficiency(r)) is not None]
    if not effs:
        return []
    above = sum(e > 1 for e in effs)
    beat = (
        f" **{above} run(s) beat the bound**: the bound's assumptions do not hold "
        "for them (see docs/experiments.md)."
        if above
        else " No run beat the bound."
    )
    return [
        f"Efficiency over {len(effs)} runs: mean {np.mean(effs):.2f}, best "
        f"{max(effs):.2f}, worst {min(effs):.2f}." + beat,
        "",
    ]


def _bounds_section(an: Analysis, figures: Figures) -> list[str]:
    """The lower bounds, the efficiency summary, and the problems met computing them."""
    header = [
        "scenario", "aircraft", "speed ft/s", "sensor", "swath m", "reach m", "sweep s",
        "reach s", "bound s",
    ]  # fmt: skip
    caption = "Lower bound against actual mapping time; efficiency against speed"
    notes = [f"- {note}" for note in an.notes]
    return [
        "## Lower bound and efficiency",
        "",
        "Every run's lower bound is `max(sweep, reach)` for its scenario, speed, team and "
        "sensors (`swarmsearch.experiments.bounds`, reasoning in docs/experiments.md): "
        "`sweep = A / (N w v)`, `reach` = the time to bring the farthest map cell within "
        "the sensor's reach of some aircraft. Efficiency = bound / actual mapping time; "
        "1 would mean no strategy could be faster. The bounds ignore turns, acceleration "
        "and occlusion, so they are loose: an efficiency well below 1 is expected of any "
        "real strategy. Per-run values are in `bounds.csv`.",
        "",
        *_table(header, _bound_rows(an)),
        *_efficiency_summary(an),
        *figures.embed("bounds", caption),
        *notes,
        *([""] if notes else []),
    ]


def _collapse_verdict(collapse: dict[str, Any]) -> list[str]:
    if not collapse.get("shared_speeds"):
        return ["Fewer than two curves share a speed: nothing to collapse in this sweep.", ""]
    raw, sf = collapse["cv_raw"], collapse["cv_scale_free"]
    verdict = (
        "collapses them (spread below 10%)"
        if sf < 0.1
        else ("brings them closer" if sf < raw else "does not bring them closer")
    )
    return [
        f"Spread between the {collapse['curves']} curves (coefficient of variation of "
        f"their means at the {collapse['shared_speeds']} shared speeds): raw mapping "
        f"time {raw:.0%}, scale-free time {sf:.0%}: the normalisation {verdict}.",
        "",
    ]


def _scale_free_section(an: Analysis, collapse: dict[str, Any], figures: Figures) -> list[str]:
    """Whether the scale-free time brings the curves of areas and team sizes together."""
    lines = [
        "## Scale-independent measure",
        "",
        "The scale-free time `T / (A / (N w v))` is the mapping time in units of a perfect "
        "sweep of the area by the team (1 = a perfect sweep; the paper asks for such a "
        "measure as future work). If it captures the task's scale, curves of different "
        "areas and team sizes fall onto one.",
        "",
    ]
    if len(an.scenarios) == 1:
        lines += [
            f"Only one scenario ({an.scenarios[0]}) in this sweep: the figure compares "
            "aircraft counts only.",
            "",
        ]
    caption = "Mapping time and scale-free time against speed"
    return [*lines, *_collapse_verdict(collapse), *figures.embed("scale_free", caption)]


def _baseline_table(an: Analysis, n: int) -> list[str]:
    """Mapping time per strategy and speed for teams of ``n``, with the lower bound."""
    rows = []
    for v in an.speeds:
        here = [r for r in an.runs if r.aircraft == n and r.speed_key == v]
        row: list[Any] = [f"{v:g}"]
        for strat in an.strategies:
            vals = np.array(
                [
                    t
                    for r in here
                    if r.strategy == strat
                    if (t := r.get("mapping_time_s")) is not None
                ]
            )
            row.append(_mean_ci(vals))
        bound = next((b.bound_s for r in here if (b := an.bound(r)) is not None), None)
        rows.append([*row, _fmt(bound)])
    return [
        f"{n} aircraft, mapping time s (mean ± 95% CI):",
        "",
        *_table(["speed ft/s", *an.strategies, "lower bound"], rows),
    ]


def _baselines_section(an: Analysis, figures: Figures) -> list[str]:
    """The strategies side by side (several strategies only)."""
    lines = ["## Baselines", ""]
    if len(an.strategies) < 2:
        return [
            *lines,
            f"Only one strategy ({', '.join(an.strategies) or '-'}) in this sweep: no "
            "baselines to compare.",
            "",
        ]
    for n in an.aircraft_counts:
        lines += _baseline_table(an, n)
    return [*lines, *figures.embed("baselines", "Mapping time per strategy with the lower bound")]


def _failed_section(an: Analysis) -> list[str]:
    """The failed runs, each with the first line of its error."""
    lines = ["## Failed runs", ""]
    if not an.failed:
        return [*lines, "None.", ""]
    rows = [
        [
            r.row, r.key or "-", r.scenario_name, r.strategy, r.aircraft, f"{r.speed_key:g}",
            r.seed, r.error.replace("|", "/").splitlines()[0][:200],
        ]
        for r in an.failed
    ]  # fmt: skip
    header = ["line", "key", "scenario", "strategy", "aircraft", "speed ft/s", "seed", "error"]
    return [*lines, *_table(header, rows)]


def _columns_section(an: Analysis) -> list[str]:
    """How every column of ``results.csv`` was read."""
    return [
        "## Columns",
        "",
        f"- parameters: {', '.join(an.columns['parameters'])}",
        f"- metrics: {', '.join(an.columns['metrics'])}",
        "",
    ]
