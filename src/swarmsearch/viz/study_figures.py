"""The sweep report's ten figures, drawn from an :class:`Analysis` of ``results.csv``.

``swarmsearch report`` (:func:`swarmsearch.experiments.report.write_report`) decides
which figures the sweep's data allow and calls :func:`write_study_figures`; each
figure is a PNG written atomically into the report's folder:

``mapping_time``  mapping time against speed, 95% bands, a line per aircraft count and
                  the lower bound dashed, a panel per condition (the paper's Figs. 11, 13)
``fit``           per-speed means and the fitted quadratics, a panel per series
``optimum``       bootstrap distributions of the speed that minimises mapping time
``mission_time``  mission time and time to find the fugitive against speed
``separation``    closest approach per run against speed (the paper's Fig. 14, summarised)
``comms``         bytes sent per second, against speed and per aircraft count
``bounds``        each run's lower bound against its mapping time; efficiency by speed
``scale_free``    mapping time and the scale-free time of the paper's strategy's curves
``baselines``     mapping time per strategy with the lower bound, a panel per team size
``fugitive_speed`` the found fraction of a fugitive who moves against his speed, 95 %
                  Wilson intervals, a line per strategy and team (docs/fugitive.md)

The figures use matplotlib's object-oriented API (:class:`matplotlib.figure.Figure`,
no pyplot): nothing here selects a backend or keeps a figure registry, so importing
this module changes no global state. PNGs are rendered by the Agg canvas at 110 dpi.
"""

from __future__ import annotations

import io
import math
from collections import defaultdict
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from swarmsearch import paper
from swarmsearch.experiments.report.analysis import Analysis, Series
from swarmsearch.experiments.report.claims import (
    NOT_MEASURED,
    PAPER_OPTIMUM_FTS,
    SEPARATION_TOLERANCE_M,
)
from swarmsearch.experiments.report.fugitive_claims import FOUND_MIN, found_against_speed
from swarmsearch.fileio import atomic_write_bytes

__all__ = [
    "FIGURE_MAKERS",
    "LINE_STYLES",
    "baselines_figure",
    "bounds_figure",
    "comms_figure",
    "fit_figure",
    "fugitive_speed_figure",
    "mapping_time_figure",
    "mission_time_figure",
    "optimum_figure",
    "save_study_figure",
    "scale_free_figure",
    "separation_figure",
    "write_study_figures",
]

LINE_STYLES = ("-", "--", ":", "-.")
"""One line style per condition where a figure overlays several (colour: team size)."""
DPI = 110


def save_study_figure(fig: Figure, path: str | Path) -> Path:
    """Render ``fig`` to PNG (110 dpi, tight box) and write it atomically to ``path``."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    return atomic_write_bytes(path, buf.getvalue())


# -- shared pieces -----------------------------------------------------------------------


def _colour(an: Analysis, n: int) -> Any:
    """The colour of team size ``n``: one tab10 colour per aircraft count of the sweep."""
    return matplotlib.colormaps["tab10"](an.aircraft_counts.index(n) % 10)


def _line_style(an: Analysis, s: Series) -> str:
    return LINE_STYLES[an.conditions.index(s.condition) % len(LINE_STYLES)]


MAX_LEGEND = 12
"""Most entries a figure's legend names; a sweep with more series (a study whose grid
places the fugitive in each of 15 buildings has 60) gets a note instead, since the
legend would squeeze the axes to nothing; the report's tables name every series."""


def _legend(ax: Any, **kwargs: Any) -> None:
    """``ax.legend(**kwargs)``, or a note when it would name over :data:`MAX_LEGEND`."""
    _, labels = ax.get_legend_handles_labels()
    n = len(dict.fromkeys(labels))  # a series may draw a band and its points
    if n <= MAX_LEGEND:
        ax.legend(**kwargs)
        return
    ax.text(
        0.01, 0.99, f"{n} series: named in the report's tables",
        transform=ax.transAxes, ha="left", va="top", fontsize=7,
    )  # fmt: skip


def _figure(width: float, height: float) -> Figure:
    return Figure(figsize=(width, height), layout="constrained")


def _panels(k: int, *, width: float = 5.2, height: float = 3.8) -> tuple[Figure, list[Axes]]:
    """A figure of ``k`` panels, up to 3 a row, each ``width`` x ``height`` inches."""
    cols = min(k, 3)
    rows = math.ceil(k / cols)
    fig = _figure(width * cols, height * rows)
    axes = fig.subplots(rows, cols, squeeze=False)
    flat = list(axes.ravel())
    for ax in flat[k:]:
        ax.set_visible(False)
    return fig, flat[:k]


def _band(
    ax: Axes, an: Analysis, s: Series, metric: str, *, label: str, colour: Any = None, **kw: Any
) -> bool:
    """The series' per-speed means of ``metric`` with a 95% band; False when it has none."""
    c = s.curve(metric)
    if not c:
        return False
    v = np.array([p[0] for p in c])
    m = np.array([p[2] for p in c])
    h = np.nan_to_num(np.array([p[3] for p in c]), nan=0.0)  # one seed: no band
    colour = colour if colour is not None else _colour(an, s.aircraft)
    kw.setdefault("linestyle", "-")
    ax.plot(v, m, marker="o", color=colour, label=label, **kw)
    ax.fill_between(v, m - h, m + h, color=colour, alpha=0.2, linewidth=0)
    return True


def _bound_curve(an: Analysis, s: Series) -> tuple[list[float], list[float]]:
    """(speed ft/s, lower bound s) of the series, at the speeds with a bound."""
    xs, ys = [], []
    for v in s.speeds:
        b = an.bound(s.points[v].runs[0])
        if b is not None:
            xs.append(v)
            ys.append(b.bound_s)
    return xs, ys


def _speed_axes(ax: Axes, ylabel: str) -> None:
    ax.set_xlabel("commanded speed, ft/s")
    ax.set_ylabel(ylabel)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)


# -- the figures --------------------------------------------------------------------------


def mapping_time_figure(an: Analysis) -> Figure:
    """Mapping time against speed with 95% bands and lower bounds, a panel per condition."""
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
        _speed_axes(ax, "time to complete mapping, s")
        _legend(ax, fontsize=7)
    fig.suptitle("Mapping time against speed (the paper's Figs. 11 and 13)")
    return fig


def fit_figure(an: Analysis) -> Figure:
    """Runs, per-speed means and the fitted quadratic with its optimum, a panel per series."""
    keys = [k for k, f in an.fits.items() if "quadratic" in f]
    fig, axes = _panels(max(1, len(keys)))
    if not keys:
        axes[0].text(0.5, 0.5, "fewer than 3 speeds: no quadratic", ha="center", va="center")
        return fig
    for ax, key in zip(axes, keys, strict=True):
        s, fit = an.series[key], an.fits[key]
        q = fit["quadratic"]
        c = s.curve("mapping_time_s")
        v = np.array([p[0] for p in c])
        m = np.array([p[2] for p in c])
        h = np.nan_to_num(np.array([p[3] for p in c]), nan=0.0)
        colour = _colour(an, s.aircraft)
        vr, tr = s.xy("mapping_time_s")
        ax.plot(vr, tr, ".", color=colour, alpha=0.4, label="runs")
        ax.errorbar(v, m, yerr=h, fmt="o", color=colour, capsize=3, label="mean, 95% CI")
        grid = np.linspace(v.min(), v.max(), 200)
        label = f"{q.a:.3g} v² {q.b:+.3g} v {q.c:+.3g} (R² {q.r2_means:.2f})"
        ax.plot(grid, q(grid), "-", color="k", lw=1, label=label)
        lo, hi = fit["v_min_interval"]
        ax.axvspan(lo, hi, color="tab:green", alpha=0.15, label="minimising speed, 95%")
        ax.axvline(fit["v_min"], color="tab:green", lw=1)
        ax.set_title(fit["series"])
        ax.set_xlabel("commanded speed v, ft/s")
        ax.set_ylabel("time to complete mapping, s")
        ax.grid(alpha=0.3)
        _legend(ax, fontsize=7)
    fig.suptitle("Quadratic fits of mapping time against speed")
    return fig


def optimum_figure(an: Analysis) -> Figure:
    """The bootstrap draws of each series' minimising speed against the paper's range.

    The draws are jittered vertically with :attr:`Analysis.rng` (after the claims'
    draws, so the same table gives the same picture).
    """
    keys = [k for k, f in an.fits.items() if "v_min" in f]
    fig = _figure(7, 3.2 + 0.35 * len(keys))
    ax = fig.subplots()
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
    _legend(ax, fontsize=7, loc="upper right")
    ax.grid(alpha=0.3, axis="x")
    return fig


def mission_time_figure(an: Analysis) -> Figure:
    """Mission time (left) and time to find the fugitive (right) against speed."""
    fig = _figure(11, 4.2)
    axes = fig.subplots(1, 2)
    for metric, ax, title in (
        ("mission_time_s", axes[0], "mission time (to CORRAL or LOITER)"),
        ("found_time_s", axes[1], "time to find the fugitive"),
    ):
        drew = False
        for s in an.ordered_series():
            ls = _line_style(an, s)
            drew |= _band(ax, an, s, metric, label=an.series_label(s), linestyle=ls)
        if not drew:
            ax.text(0.5, 0.5, NOT_MEASURED, ha="center", va="center", transform=ax.transAxes)
        ax.set_title(title)
        _speed_axes(ax, "s")
        if drew:
            _legend(ax, fontsize=7)
    return fig


def separation_figure(an: Analysis) -> Figure:
    """A box of closest approaches per team size and speed, and the commanded separation."""
    teams = [n for n in an.aircraft_counts if n >= 2]
    fig = _figure(8, 4.2)
    ax = fig.subplots()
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
            commanded += [r.commanded_separation_m for r in an.runs if r.aircraft == n]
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
    _legend(ax, fontsize=7)
    return fig


def comms_figure(an: Analysis) -> Figure:
    """Bytes sent per second against speed (left) and per aircraft count (right)."""
    fig = _figure(11, 4.2)
    axes = fig.subplots(1, 2)
    for s in an.ordered_series():
        ls = _line_style(an, s)
        _band(axes[0], an, s, "comms_bytes_per_s", label=an.series_label(s), linestyle=ls)
    _speed_axes(axes[0], "bytes sent per second (team)")
    _legend(axes[0], fontsize=7)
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


def bounds_figure(an: Analysis) -> Figure:
    """Each run's lower bound against its mapping time (left); mean efficiency by speed."""
    fig = _figure(11, 4.4)
    axes = fig.subplots(1, 2)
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
    _legend(axes[0], fontsize=7)
    for n in an.aircraft_counts:
        by_v: dict[float, list[float]] = defaultdict(list)
        for r in an.runs:
            if r.aircraft == n and (e := an.efficiency(r)) is not None:
                by_v[r.speed_key].append(e)
        if by_v:
            v = sorted(by_v)
            means = [np.mean(by_v[x]) for x in v]
            axes[1].plot(v, means, "o-", color=_colour(an, n), label=f"{n} aircraft (mean)")
    axes[1].set_xlabel("commanded speed, ft/s")
    axes[1].set_ylabel("efficiency = bound / actual")
    axes[1].set_ylim(0, 1.05)
    axes[1].set_title("Efficiency (1 = no strategy could be faster)")
    axes[1].grid(alpha=0.3)
    _legend(axes[1], fontsize=7)
    return fig


def scale_free_figure(an: Analysis) -> Figure:
    """Mapping time (left) and scale-free time (right) of :attr:`Analysis.primary_series`."""
    curves = an.primary_series
    fig = _figure(11, 4.4)
    axes = fig.subplots(1, 2)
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
        _legend(ax, fontsize=7)
    one = len({s.condition[0] for s in curves}) == 1
    fig.suptitle(
        "Does the scale-free time collapse the curves?"
        + (" (one scenario in this sweep: aircraft counts only)" if one else "")
    )
    return fig


def baselines_figure(an: Analysis) -> Figure:
    """Mapping time of every strategy with the lower bound, a panel per team size."""
    fig, axes = _panels(len(an.aircraft_counts))
    cmap = matplotlib.colormaps["Dark2"]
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
        _speed_axes(ax, "time to complete mapping, s")
        _legend(ax, fontsize=7)
    fig.suptitle("Strategies side by side, with the lower bound")
    return fig


def fugitive_speed_figure(an: Analysis) -> Figure:
    """Found fraction of a fugitive who moves against his speed (m/s), with 95 % Wilson
    intervals: a line per strategy, team size, search speed and his decision rate (as
    many as the sweep varies; drawn a little apart at each speed), and the 90 % target."""
    table = found_against_speed(an)
    groups: dict[tuple, list[dict[str, Any]]] = defaultdict(list)
    for row in table:
        groups[(row["strategy"], row["aircraft"], row["speed_fts"], row["rate_per_s"])].append(row)
    varies = [len({k[i] for k in groups}) > 1 for i in range(4)]
    fig = _figure(6.4, 4.2)
    ax = fig.add_subplot()
    speeds = [r["fugitive_speed_mps"] for r in table]
    # Lines side by side at each speed (a found fraction of 1 is common to many).
    step = 0.012 * ((max(speeds) - min(speeds)) or 1.0) if speeds else 0.0
    for j, (key, rows) in enumerate(sorted(groups.items())):
        shift = step * (j - (len(groups) - 1) / 2)
        x = np.array([r["fugitive_speed_mps"] for r in rows]) + shift
        y = np.array([r["fraction"] for r in rows])
        lo = np.array([r["interval"][0] for r in rows])
        hi = np.array([r["interval"][1] for r in rows])
        parts = [key[0]]
        if varies[1]:
            parts.append(f"{key[1]} aircraft")
        if varies[2]:
            parts.append(f"{key[2]:g} ft/s")
        if varies[3]:
            parts.append(f"rate {key[3]:.3g}/s")
        colour = matplotlib.colormaps["tab10"](j % 10)
        # (clipped: the Wilson ends of 0 and 1 may miss the fraction by a rounding)
        err = [np.clip(y - lo, 0, None), np.clip(hi - y, 0, None)]
        ax.errorbar(x, y, yerr=err, fmt="o" + LINE_STYLES[j // 10 % 4],
                    color=colour, capsize=3, label=", ".join(parts))  # fmt: skip
    ax.axhline(FOUND_MIN, color="tab:red", lw=1, ls="--", label=f"target {FOUND_MIN:.0%}")
    ax.set_xlabel("fugitive's running speed, m/s")
    ax.set_ylabel("fraction of runs he was found")
    ax.set_ylim(-0.02, 1.05)
    ax.grid(alpha=0.3)
    _legend(ax, fontsize=7)
    ax.set_title("A fugitive who moves: found against his speed")
    return fig


FIGURE_MAKERS: dict[str, Callable[[Analysis], Figure]] = {
    "mapping_time": mapping_time_figure,
    "fit": fit_figure,
    "optimum": optimum_figure,
    "mission_time": mission_time_figure,
    "separation": separation_figure,
    "comms": comms_figure,
    "bounds": bounds_figure,
    "scale_free": scale_free_figure,
    "baselines": baselines_figure,
    "fugitive_speed": fugitive_speed_figure,
}
"""Every figure by its name (the PNG's stem), in the report's order."""


def write_study_figures(an: Analysis, out_dir: str | Path, names: Iterable[str]) -> dict[str, Path]:
    """Draw the figures ``names`` and write ``<out_dir>/<name>.png``; returns name -> path.

    The figures are drawn in :data:`FIGURE_MAKERS` order whatever the order of
    ``names`` (the optimum figure draws from :attr:`Analysis.rng`).

    Raises
    ------
    KeyError
        A name that is not one of :data:`FIGURE_MAKERS`.
    """
    wanted = set(names)
    unknown = wanted - set(FIGURE_MAKERS)
    if unknown:
        raise KeyError(f"no such report figure: {', '.join(sorted(unknown))}")
    out = Path(out_dir)
    return {
        name: save_study_figure(make(an), out / f"{name}.png")
        for name, make in FIGURE_MAKERS.items()
        if name in wanted
    }
