"""Figures of the vision demo (the paper's Figs. 6-7, and the filter's convergence).

* :func:`path_figure` (``vision_path.png``): the oval, the obstacle and the flown path
  in plan view, and the altitude profile with the avoidance climb;
* :func:`map_figure` (``vision_map.png``): the terrain map built from camera points
  alone, beside the truth;
* :func:`depth_figure` (``vision_depth.png``): the inverse depth of a few features
  against frames, with their 2-sigma bands and the truth.

Matplotlib with the Agg backend; written atomically. Nothing else imports ``viz``.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from swarmsearch.experiments.vision_demo import VisionDemoResult
from swarmsearch.viz.figures import map_axes, save_figures

__all__ = ["depth_figure", "map_figure", "path_figure", "write_vision_figures"]


def _outline(result: VisionDemoResult, **kw) -> Polygon:
    return Polygon(result.obstacle.footprint, closed=True, fill=False, **kw)


def _extent(grid) -> list[float]:
    lo, hi = grid.xy_min, grid.xy_max
    return [lo[0], hi[0], lo[1], hi[1]]


def path_figure(result: VisionDemoResult) -> Figure:
    """Plan view of the flight over the truth, and its altitude profile."""
    world = result.world
    tr = result.trajectory
    g = world.ground_m
    fig, (ax, bx) = plt.subplots(
        2, 1, figsize=(9, 9), gridspec_kw={"height_ratios": [1.6, 1.0]}, constrained_layout=True
    )
    relief = world.dsm - g
    ax.imshow(relief, origin="lower", extent=_extent(world.grid), cmap="Greys",
              vmin=0, vmax=max(1.0, float(relief.max())))  # fmt: skip
    oval = np.vstack([result.oval, result.oval[:1]])
    ax.plot(oval[:, 0], oval[:, 1], "--", color="tab:blue", lw=1, label="commanded oval")
    pts = tr[:, 1:3]
    segs = np.stack([pts[:-1], pts[1:]], axis=1)
    lc = LineCollection(segs, cmap="viridis", lw=2.5)
    lc.set_array(tr[:-1, 3] - g)
    ax.add_collection(lc)
    fig.colorbar(lc, ax=ax, shrink=0.8, label="altitude above ground (m)")
    ax.add_patch(_outline(result, edgecolor="red", lw=2, label="obstacle"))
    ax.plot(*pts[0], "s", color="limegreen", mec="k", ms=8, label="start")
    ax.plot(*pts[-1], "^", color="red", mec="k", ms=9, label="end")
    lo, hi = world.scenario.area_min, world.scenario.area_max
    map_axes(ax, lo, hi, margin_m=10)
    s = result.stats
    ax.set_title(
        f"vision demo: camera-only aircraft at {result.config.speed_mps:.2f} m/s, "
        f"seed {result.seed}\nobstacle {s['obstacle_height_m']:.0f} m tall; "
        f"min clearance {s['min_clearance_m']:.1f} m"
    )
    ax.legend(loc="upper right", fontsize=8)

    t = tr[:, 0]
    under = world.surface_height(pts) - g
    bx.fill_between(t, 0, under, color="0.6", step="mid", label="truth surface below the path")
    bx.plot(t, tr[:, 3] - g, color="tab:green", lw=2, label="aircraft altitude")
    bx.plot(t, tr[:, 4] - g, color="tab:orange", lw=1, ls="--", label="commanded altitude")
    bx.plot(t, tr[:, 5] - g, color="tab:red", lw=0.8, alpha=0.7,
            label="required altitude (climb rule, camera map)")  # fmt: skip
    bx.axhline(s["obstacle_height_m"], color="red", lw=0.8, ls=":", label="obstacle top")
    bx.set_xlabel("time (s)")
    bx.set_ylabel("height above ground (m)")
    bx.set_ylim(0, max(float(np.nanmax(tr[:, 3:5])) - g, s["obstacle_height_m"]) + 8)
    bx.grid(alpha=0.3)
    bx.legend(loc="upper left", fontsize=8)
    bx.set_title("altitude profile: the avoidance climb over the obstacle")
    return fig


def map_figure(result: VisionDemoResult) -> Figure:
    """The camera-built height map (Fig. 7) beside the truth surface."""
    world = result.world
    hm = result.height_map
    g = world.ground_m
    s = result.stats
    vmax = max(1.0, float((world.dsm - g).max()))
    cmap = plt.get_cmap("viridis").with_extremes(bad="white")
    fig, (ax, bx) = plt.subplots(1, 2, figsize=(13, 5.5), constrained_layout=True)
    im = ax.imshow(hm.height - g, origin="lower", extent=_extent(hm.grid), cmap=cmap,
                   vmin=0, vmax=vmax, interpolation="nearest")  # fmt: skip
    fig.colorbar(im, ax=ax, shrink=0.85, label="mapped height above ground (m)")
    ax.add_patch(_outline(result, edgecolor="red", lw=1.5, label="obstacle (truth)"))
    ax.set_title(
        f"terrain map from camera points alone (10 ft cells; white: unobserved)\n"
        f"{s['features_converged']} converged points, {s['map_cells_observed']} cells observed, "
        f"obstacle in map: {s['obstacle_in_map']}"
    )
    bx.imshow(world.dsm - g, origin="lower", extent=_extent(world.grid), cmap=cmap,
              vmin=0, vmax=vmax, interpolation="nearest")  # fmt: skip
    bx.add_patch(_outline(result, edgecolor="red", lw=1.5))
    bx.set_title("truth surface (0.5 m raster)")
    lo, hi = hm.grid.xy_min, hm.grid.xy_max
    for a in (ax, bx):
        oval = np.vstack([result.oval, result.oval[:1]])
        a.plot(oval[:, 0], oval[:, 1], "--", color="k", lw=0.6)
        map_axes(a, lo, hi)
    ax.legend(loc="upper right", fontsize=8)
    return fig


def depth_figure(result: VisionDemoResult) -> Figure:
    """Inverse depth of a few features against frames, with 2-sigma bands and the truth."""
    tracks = result.depth_tracks
    n = max(1, len(tracks))
    cols = 2 if n > 1 else 1
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(6 * cols, 3.4 * rows), squeeze=False,
                             constrained_layout=True)  # fmt: skip
    flat = axes.ravel()
    if not tracks:
        flat[0].text(0.5, 0.5, "no feature converged", ha="center", va="center")
        flat[0].set_axis_off()
        return fig
    on = result.landmarks.building
    for ax, (fid, arr) in zip(flat, tracks.items(), strict=False):
        f, rho, sig, truth = arr.T
        ax.fill_between(f, rho - 2 * sig, rho + 2 * sig, color="tab:blue", alpha=0.25,
                        label="2-sigma band")  # fmt: skip
        ax.plot(f, rho, "o-", color="tab:blue", ms=3, lw=1, label="estimate")
        ax.axhline(truth[0], color="k", ls="--", lw=1, label=f"truth (depth {1 / truth[0]:.1f} m)")
        ax.set_xlabel("frame")
        ax.set_ylabel("inverse depth (1/m)")
        ax.grid(alpha=0.3)
        i = int(np.flatnonzero(result.converged.feature_id == fid)[0])
        lm = int(result.landmark_of_converged[i])
        where = "obstacle" if on[lm] == 0 else ("a building" if on[lm] > 0 else "the ground")
        ax.set_title(f"feature {fid} (on {where}): {len(f)} frames to convergence", fontsize=10)
        ax.legend(fontsize=7, loc="upper right")
    for ax in flat[len(tracks) :]:
        ax.set_axis_off()
    fig.suptitle(
        "inverse depth from the anchor, from the first update to convergence "
        "(the prior's 95% region reaches infinity: rho < 0 is beyond it)"
    )
    return fig


def write_vision_figures(result: VisionDemoResult, out_dir: str | Path) -> dict[str, Path]:
    """Write ``vision_path.png``, ``vision_map.png`` and ``vision_depth.png``; their paths."""
    return save_figures(
        result,
        out_dir,
        {"vision_path": path_figure, "vision_map": map_figure, "vision_depth": depth_figure},
    )
