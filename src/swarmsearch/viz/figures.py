"""The run's figures: flight path (Fig. 10), Voronoi surface (Figs. 3-4), coverage.

Matplotlib with the Agg backend (no screen); every figure is written atomically.
Only the command line imports this module (``swarmsearch run``).
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle
from numpy.typing import ArrayLike

from swarmsearch.fileio import atomic_write_bytes
from swarmsearch.planning.buildings import threshold_mask
from swarmsearch.planning.ground import estimate_ground
from swarmsearch.sim.simulation import RunResult

AIRCRAFT_COLORS = (
    "tab:orange",
    "tab:blue",
    "tab:purple",
    "tab:olive",
    "tab:pink",
    "tab:brown",
    "tab:cyan",
    "tab:red",
)


def save_figure(fig: Figure, path: str | Path, *, dpi: int = 120) -> Path:
    """Render ``fig`` to PNG and write it atomically; closes the figure."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def save_figures(
    result: object, out_dir: str | Path, figures: dict[str, Callable[[Any], Figure]]
) -> dict[str, Path]:
    """Draw each of ``figures`` from ``result`` and save it as ``out_dir/<name>.png``.

    Parameters
    ----------
    result : object
        What the figure functions draw from.
    out_dir : str or Path
        The folder written to.
    figures : dict of str to callable
        Name to figure function, in the order they are drawn.

    Returns
    -------
    dict of str to Path
        Name to the PNG written.
    """
    out = Path(out_dir)
    return {name: save_figure(draw(result), out / f"{name}.png") for name, draw in figures.items()}


def map_axes(ax: Axes, lo: ArrayLike, hi: ArrayLike, *, margin_m: float = 0.0) -> None:
    """Frame ``ax`` as a map in world ENU metres, one metre the same length both ways.

    Parameters
    ----------
    ax : Axes
        The panel.
    lo, hi : array_like of shape (2,)
        The south-west and north-east corners shown, m.
    margin_m : float
        Widens the frame on every side, m.
    """
    ax.set_xlim(lo[0] - margin_m, hi[0] + margin_m)
    ax.set_ylim(lo[1] - margin_m, hi[1] + margin_m)
    ax.set_aspect("equal")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")


def _two_decimals(x: float | None) -> str:
    """A score in a figure title: two decimals, or "-" when it was not measured.

    >>> _two_decimals(7 / 9), _two_decimals(None)
    ('0.78', '-')
    """
    return "-" if x is None else f"{x:.2f}"


def _extent(grid) -> list[float]:
    lo, hi = grid.xy_min, grid.xy_max
    return [lo[0], hi[0], lo[1], hi[1]]


def _area_patch(result: RunResult) -> Rectangle:
    s = result.world.scenario
    lo, hi = np.asarray(s.area_min), np.asarray(s.area_max)
    return Rectangle(lo, *(hi - lo), fill=False, edgecolor="cyan", lw=1.5, label="search area")


def path_figure(result: RunResult) -> Figure:
    """Flight paths over the truth surface, area outline, start (square) and end (triangle)."""
    world = result.world
    fig, ax = plt.subplots(figsize=(7, 7))
    relief = world.dsm - world.ground_m
    im = ax.imshow(
        relief,
        origin="lower",
        extent=_extent(world.grid),
        cmap="Greys",
        vmin=0,
        vmax=max(1.0, float(relief.max())),
    )
    fig.colorbar(im, ax=ax, shrink=0.7, label="truth surface above ground (m)")
    ax.add_patch(_area_patch(result))
    traj = result.recorder.trajectory_array()
    modes = np.array(result.recorder.trajectory_modes())
    for i in range(len(result.agents)):
        sel = traj[:, 1] == i
        rows, row_modes = traj[sel], modes[sel]
        if len(rows) == 0:
            continue
        c = AIRCRAFT_COLORS[i % len(AIRCRAFT_COLORS)]
        ax.plot(rows[:, 2], rows[:, 3], color=c, lw=1.2, label=f"aircraft {i} (mapping)")
        # Search legs over the mapping path: the aircraft's colour, dashed and heavier.
        searching = np.where(row_modes == "SEARCH", rows[:, 3], np.nan)
        if np.isfinite(searching).any():
            ax.plot(rows[:, 2], searching, color=c, lw=2.0, ls="--", label=f"aircraft {i} (search)")
        ax.plot(rows[0, 2], rows[0, 3], "s", color="limegreen", ms=8, mec="k")
        ax.plot(rows[-1, 2], rows[-1, 3], "^", color="red", ms=9, mec="k")
    if result.fugitive_xy is not None:
        found = result.found_by is not None
        ax.plot(
            *result.fugitive_xy,
            "*",
            ms=14,
            mec="k",
            color="gold" if found else "white",
            label="fugitive (found)" if found else "fugitive (not found)",
        )
    ax.plot([], [], "s", color="limegreen", mec="k", label="start")
    ax.plot([], [], "^", color="red", mec="k", label="end")
    ax.set_xlabel("x east (m)")
    ax.set_ylabel("y north (m)")
    mt = result.mapping_time_s
    ax.set_title(
        f"{world.scenario.name}: {len(result.agents)} aircraft at {result.speed_mps:.2f} m/s "
        f"({result.speed_mps / 0.3048:.0f} ft/s), seed {result.seed}\n"
        f"mapping {'not finished' if mt is None else f'{mt:.0f} s'}, outcome {result.outcome}"
    )
    ax.legend(loc="upper right", fontsize=8)
    ax.set_aspect("equal")
    return fig


def voronoi_figure(result: RunResult) -> Figure:
    """The observed mask and the 1-norm distance surface with candidate aimpoints."""
    snap = result.recorder.snapshot
    fig, axes = plt.subplots(1, 2, figsize=(12, 5.5))
    if snap is None:
        for ax in axes:
            ax.text(0.5, 0.5, "no mapping plan was recorded", ha="center", va="center")
            ax.set_axis_off()
        return fig
    grid = result.agents[snap.aircraft].area_grid
    ext = _extent(grid)
    plan = snap.plan
    axes[0].imshow(snap.observed, origin="lower", extent=ext, cmap="Greens", vmin=0, vmax=1.5)
    axes[0].set_title(f"observed area cells (aircraft {snap.aircraft}, t = {snap.t:.0f} s)")
    im = axes[1].imshow(plan.distance * grid.resolution, origin="lower", extent=ext, cmap="jet")
    fig.colorbar(im, ax=axes[1], shrink=0.8, label="1-norm distance to observed edge (m)")
    axes[1].set_title("distance surface and candidate aimpoints (Figs. 3-4)")
    for ax in axes:
        if len(plan.nodes_xy):
            ax.plot(
                plan.nodes_xy[:, 0],
                plan.nodes_xy[:, 1],
                "o",
                color="lime",
                mec="k",
                ms=5,
                label="candidate aimpoints",
            )
        if plan.aimpoint_xy is not None:
            ax.plot(*plan.aimpoint_xy, "*", color="yellow", mec="k", ms=16, label="chosen")
        ax.plot(*snap.position_xy, "^", color="white", mec="k", ms=10, label="aircraft")
        map_axes(ax, (ext[0], ext[2]), (ext[1], ext[3]), margin_m=60)
    axes[0].legend(loc="upper right", fontsize=8)
    return fig


def coverage_figure(result: RunResult) -> Figure:
    """Observed share of the search area against time, with the end of mapping."""
    fig, ax = plt.subplots(figsize=(7, 4))
    curve = np.array(result.recorder.coverage_curve or [(0.0, 0.0)])
    ax.plot(curve[:, 0], curve[:, 1] * 100, color="tab:blue")
    if result.mapping_time_s is not None:
        ax.axvline(
            result.mapping_time_s,
            color="k",
            ls="--",
            lw=1,
            label=f"mapping ended, {result.mapping_time_s:.0f} s",
        )
        ax.legend(loc="lower right")
    ax.set_xlabel("time (s)")
    ax.set_ylabel("search area observed (%)")
    ax.set_ylim(0, 102)
    ax.grid(alpha=0.3)
    ax.set_title(f"coverage, {len(result.agents)} aircraft at {result.speed_mps:.2f} m/s")
    return fig


def buildings_figure(result: RunResult) -> Figure:
    """The map's threshold image, the fitted rectangles and the truth outlines (Fig. 5)."""
    fig, ax = plt.subplots(figsize=(7, 7))
    agent = result.detecting_agent()
    scenario = result.world.scenario
    if agent is None or agent.buildings is None:
        ax.text(
            0.5,
            0.5,
            "no building detection was run",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        ax.set_axis_off()
        return fig
    hm = agent.height_map
    ground = estimate_ground(hm.height, hm.observed, agent.map_grid)
    above = threshold_mask(hm.height, ground, threshold_m=agent.config.search.threshold_m)
    ax.imshow(
        np.where(hm.observed, above, np.nan),
        origin="lower",
        extent=_extent(agent.map_grid),
        cmap="Greys",
        vmin=-0.3,
        vmax=1.0,
    )
    for k, b in enumerate(scenario.buildings):
        ring = np.vstack([b.footprint, b.footprint[:1]])
        ax.plot(
            ring[:, 0],
            ring[:, 1],
            color="tab:cyan",
            lw=1.5,
            label="truth footprint" if k == 0 else None,
        )
    for k, b in enumerate(agent.detected_buildings):
        ring = np.vstack([b.corners(), b.corners()[:1]])
        ax.plot(
            ring[:, 0],
            ring[:, 1],
            color="tab:red",
            lw=1.5,
            label="fitted rectangle" if k == 0 else None,
        )
        ax.text(*b.center_xy, str(b.id), color="tab:red", fontsize=8, ha="center", va="center")
    ax.add_patch(_area_patch(result))
    d = result.buildings_dict()
    ax.set_title(
        f"hiding places: {len(agent.detected_buildings)} detected by aircraft {agent.id}, "
        f"{len(scenario.buildings)} in the truth\n"
        f"recall {_two_decimals(d.get('recall'))}, "
        f"precision {_two_decimals(d.get('precision'))}, "
        f"mean IoU {_two_decimals(d.get('mean_iou'))} (threshold image in black)"
    )
    lo, hi = np.asarray(scenario.area_min), np.asarray(scenario.area_max)
    map_axes(ax, lo, hi, margin_m=15)
    ax.legend(loc="upper right", fontsize=8)
    return fig


def separation_figure(result: RunResult) -> Figure:
    """Distance between each pair of aircraft against time (the paper's Fig. 14)."""
    fig, ax = plt.subplots(figsize=(8, 4))
    rec = result.recorder
    n = len(result.agents)
    if n < 2 or not rec.separation_rows:
        ax.text(
            0.5,
            0.5,
            "one aircraft: no separation to show",
            ha="center",
            va="center",
            transform=ax.transAxes,
        )
        ax.set_axis_off()
        return fig
    rows = np.array(rec.separation_rows)
    i, j = np.triu_indices(n, 1)
    for k, (a, b) in enumerate(zip(i, j, strict=True)):
        ax.plot(rows[:, 0], rows[:, 1 + k], lw=1, label=f"aircraft {a}-{b}")
    ax.axhline(
        rec.separation_m,
        color="k",
        ls="--",
        lw=1,
        label=f"commanded separation {rec.separation_m:.2f} m",
    )
    ax.set_xlabel("time (s)")
    ax.set_ylabel("horizontal distance (m)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(
        f"aircraft separation; minimum {rec.min_separation_m:.1f} m, "
        f"{rec.time_below_separation_s:.1f} s below the commanded"
    )
    ax.legend(loc="upper right", fontsize=8, ncol=2)
    return fig


def comms_figure(result: RunResult) -> Figure:
    """Cells and bytes per terrain transmission against time, per aircraft."""
    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for a in result.agents:
        log = np.array(a.link.terrain_log or [(0.0, 0, 0)], dtype=float)
        c = AIRCRAFT_COLORS[a.id % len(AIRCRAFT_COLORS)]
        ax1.plot(log[:, 0], log[:, 1], ".", ms=3, color=c, label=f"aircraft {a.id}")
        ax2.plot(log[:, 0], log[:, 2] / 1000.0, ".", ms=3, color=c)
    ax1.set_ylabel("cells per update")
    ax2.set_ylabel("kB per update")
    ax2.set_xlabel("time (s)")
    for ax in (ax1, ax2):
        ax.grid(alpha=0.3)
    c = result.comms_dict()
    ax1.set_title(
        f"terrain sharing: {c['terrain_updates']} updates, {c['bytes'] / 1000:.0f} kB "
        f"in all ({c['bytes_per_s_mean']:.0f} B/s), {c['dropped']} frames dropped"
    )
    ax1.legend(loc="upper right", fontsize=8)
    return fig


def write_figures(result: RunResult, out_dir: str | Path) -> dict[str, Path]:
    """Write path, voronoi, coverage, buildings, separation and comms PNGs; returns paths."""
    return save_figures(
        result,
        out_dir,
        {
            "path": path_figure,
            "voronoi": voronoi_figure,
            "coverage": coverage_figure,
            "buildings": buildings_figure,
            "separation": separation_figure,
            "comms": comms_figure,
        },
    )
