"""How a mission looks in Rerun: aircraft colours, map rasters, the truth surface mesh.

Frames: world ENU metres, z up; rasters are ``array[row, col]`` with row 0 south, as
the maps are.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from swarmsearch.viz import snapshot as sn

__all__ = ["aircraft_rgb", "distance_rgba", "grid_map", "height_rgba", "surface_mesh"]


# Aircraft colours (RGB), cycled: tab10 without the greys.
_PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)


def aircraft_rgb(i: int) -> tuple[int, int, int]:
    """The colour of aircraft ``i`` in every view (RGB bytes)."""
    c = _PALETTE[i % len(_PALETTE)]
    return int(c[0]), int(c[1]), int(c[2])


def height_rgba(layers: sn.MapLayers, z_lo: float, z_hi: float) -> NDArray[np.uint8]:
    """RGBA (R, C, 4) of a height map: viridis by height, observed cells opaque,
    seen-but-unconfirmed cells faint, unknown cells clear."""
    from matplotlib import colormaps

    h = layers.height
    known = np.isfinite(h)
    span = max(z_hi - z_lo, 1e-6)
    u = np.clip((np.where(known, h, z_lo) - z_lo) / span, 0.0, 1.0)
    rgba = (colormaps["viridis"](u) * 255).astype(np.uint8)
    alpha = np.where(layers.observed, 255, np.where(known, 70, 0)).astype(np.uint8)
    rgba[..., 3] = alpha
    return np.ascontiguousarray(rgba)


def distance_rgba(distance: NDArray[np.integer]) -> NDArray[np.uint8]:
    """RGBA (R, C, 4) of the unobserved-area distance transform: magma by distance,
    observed cells (distance 0) clear."""
    from matplotlib import colormaps

    d = np.asarray(distance, dtype=np.float64)
    top = max(float(d.max()), 1.0)
    rgba = (colormaps["magma"](d / top) * 255).astype(np.uint8)
    rgba[..., 3] = np.where(d > 0, 200, 0).astype(np.uint8)
    return np.ascontiguousarray(rgba)


def grid_map(rr: Any, rgba: NDArray[np.uint8], grid: Any, z: float) -> Any:
    """A GridMap of an (R, C, 4) raster on ``grid`` at height ``z`` m (row 0 south)."""
    rows, cols = rgba.shape[:2]
    return rr.GridMap(
        data=rgba.tobytes(),
        format=rr.components.ImageFormat(
            width=cols, height=rows, color_model="RGBA", channel_datatype="U8"
        ),
        cell_size=float(grid.resolution),
        translation=[float(grid.origin[0]), float(grid.origin[1]), float(z)],
    )


def surface_mesh(world: Any, *, step_m: float = 1.0) -> tuple[NDArray, NDArray, NDArray]:
    """The truth DSM as a triangle mesh: vertices (V, 3) m, triangles (T, 3), colours
    (V, 3) bytes; sampled every ``step_m`` metres (at least one DSM cell)."""
    from matplotlib import colormaps

    grid = world.grid
    k = max(1, round(step_m / grid.resolution))
    z = np.asarray(world.dsm)[::k, ::k]
    rows, cols = z.shape
    gx, gy = (c[::k, ::k] for c in grid.cell_centers())
    verts = np.column_stack([gx.ravel(), gy.ravel(), z.ravel()]).astype(np.float32)
    idx = np.arange(rows * cols).reshape(rows, cols)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    tris = np.concatenate([np.column_stack([a, b, d]), np.column_stack([a, d, c])]).astype(
        np.uint32
    )
    lo, hi = float(z.min()), float(z.max())
    u = (z.ravel() - lo) / max(hi - lo, 1e-6)
    colours = (colormaps["cividis"](0.25 + 0.75 * u)[:, :3] * 255).astype(np.uint8)
    return verts, tris, colours
