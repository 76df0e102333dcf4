"""Elevation rasters (GeoTIFF DSM and DTM) resampled onto the truth grid.

A scenario may give its surface as a digital surface model (DSM: ground, roofs,
crowns) and, optionally, the bare-earth digital terrain model (DTM), each a GeoTIFF in
any projected CRS. :func:`read_raster` brings one onto the scenario's truth
:class:`~swarmsearch.geometry.grid.GridSpec`:

1. every truth cell centre (local ENU, metres, about the geo origin ``lonlat_min``)
   goes to WGS84 with :func:`pymap3d.enu2geodetic` at zero height, the exact inverse of
   what :mod:`swarmsearch.world.geojson` does to footprints, so rasters and footprints
   share one frame; then to the raster's CRS with a :class:`pyproj.Transformer`, then
   to fractional pixel indices with the raster's inverse affine transform;
2. only the window of the raster under the world is read (a city tile stays on disk);
3. nodata pixels (the raster's nodata value, or NaN) are filled from the nearest valid
   pixel (:func:`scipy.ndimage.distance_transform_edt`), unless more than
   :data:`MAX_NODATA_FRACTION` of the search area's cells fall on them;
4. values are interpolated bilinearly at the cell centres
   (:func:`scipy.ndimage.map_coordinates`, order 1). Truth cells in the margin beyond
   the raster take the nearest edge pixel; the search area itself must be covered.

Heights are taken as they are, in metres (the CRS's vertical datum is not converted):
z in the scenario is then the raster's height, so aircraft starts are absolute too.

Without a DTM the ground is estimated from the DSM (:func:`low_envelope`): a
progressive morphological filter marks as objects what sharp-sided openings up to
:data:`GROUND_WINDOW_M` remove, and those cells take the nearest ground cell's height.

Every mistake is a :class:`~swarmsearch.world.errors.ScenarioError` naming the scenario
file, the field (``terrain.dsm``) and the raster's name.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np
import pymap3d
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.world.errors import ScenarioError

MAX_NODATA_FRACTION = 0.1
"""Largest share of the search area's truth cells that may fall on nodata pixels and be
filled; beyond it the raster is refused (a tenth: a few dark roofs or a pond, not a
missing tile)."""

LATTICE_STEP = 16
"""Cells between the exactly transformed cell centres (:func:`_enu_to_crs`)."""

GROUND_WINDOW_M = 30.0
"""Largest window of the ground filter when no DTM is given, m: wider than most
buildings (the largest built-in, mckenna's, is about 25 m across)."""

GROUND_SLOPE = 0.3
"""Steepest ground the filter keeps, m per m (the plane scenarios' :data:`MAX_SLOPE`)."""

GROUND_TOLERANCE_M = 0.3
"""Height an opening may lower ground by beyond what its slope explains, m (roughness)."""


@dataclass(frozen=True, eq=False)
class Elevation:
    """A scenario's surface and ground from rasters, on its truth grid.

    Attributes
    ----------
    grid : GridSpec
        The truth grid (area + margin at the scenario's resolution).
    dsm : ndarray of shape grid.shape, float64, read-only
        Surface height at each cell centre, metres.
    ground : ndarray of shape grid.shape, float64, read-only
        Bare-ground height at each cell centre, metres (the DTM, or the DSM's low
        envelope), never above ``dsm``.
    ground_source : {"dtm", "low-envelope"}
        Where ``ground`` came from.
    files : tuple of str
        The raster files' names (DSM, then DTM if any), for people.
    """

    grid: GridSpec
    dsm: NDArray[np.float64]
    ground: NDArray[np.float64]
    ground_source: Literal["dtm", "low-envelope"]
    files: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        for name in ("dsm", "ground"):
            a = np.array(getattr(self, name), dtype=float)
            if a.shape != self.grid.shape or not np.all(np.isfinite(a)):
                raise ValueError(f"Elevation.{name}: expected finite values of {self.grid.shape}")
            a.setflags(write=False)
            object.__setattr__(self, name, a)

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Elevation):
            return NotImplemented
        return (
            self.grid == other.grid
            and self.ground_source == other.ground_source
            and np.array_equal(self.dsm, other.dsm)
            and np.array_equal(self.ground, other.ground)
        )

    __hash__ = None  # type: ignore[assignment]

    def ground_height(self, xy: ArrayLike) -> NDArray[np.float64]:
        """Ground under world points, bilinear between cell centres, metres.

        Parameters
        ----------
        xy : array_like of shape (..., 2)
            World (x, y), metres; beyond the grid the nearest edge cell's ground.

        Returns
        -------
        ndarray of shape (...), float64
        """
        p = np.asarray(xy, dtype=float)
        res, (x0, y0) = self.grid.resolution, self.grid.origin
        rows = (p[..., 1] - y0) / res - 0.5
        cols = (p[..., 0] - x0) / res - 0.5
        coords = np.stack([rows.reshape(-1), cols.reshape(-1)])
        out = ndimage.map_coordinates(self.ground, coords, order=1, mode="nearest")
        return out.reshape(p.shape[:-1])


def _fail(filename: str, field: str, name: str, detail: str) -> ScenarioError:
    return ScenarioError(filename, field, f"{name}: {detail}")


def _enu_to_crs(
    grid: GridSpec, lonlat_origin: NDArray[np.float64], crs: Any
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Every cell centre of ``grid`` in ``crs`` coordinates, each of shape grid.shape.

    Exact (pymap3d, then pyproj) on a lattice of every :data:`LATTICE_STEP` th cell
    centre and the last ones, bilinear between: the map from a tangent plane to a
    projection bends by about ``d^2 / R``, 1e-5 m across a lattice square, and the
    exact transform of millions of cells would take seconds.
    """
    import pyproj

    def lattice(n: int) -> NDArray[np.int64]:
        return np.unique(np.r_[np.arange(0, n, LATTICE_STEP), n - 1])

    rows, cols = lattice(grid.rows), lattice(grid.cols)
    res, (x0, y0) = grid.resolution, grid.origin
    xs, ys = np.meshgrid(x0 + (cols + 0.5) * res, y0 + (rows + 0.5) * res)
    lat, lon, _ = pymap3d.enu2geodetic(
        xs, ys, 0.0, float(lonlat_origin[1]), float(lonlat_origin[0]), 0.0, deg=True
    )
    to_crs = pyproj.Transformer.from_crs("EPSG:4326", crs.to_wkt(), always_xy=True)
    cx, cy = (np.asarray(v, dtype=float) for v in to_crs.transform(lon, lat))
    # Fractional lattice index of every cell, then bilinear on the lattice.
    ri = np.interp(np.arange(grid.rows), rows, np.arange(len(rows)))
    ci = np.interp(np.arange(grid.cols), cols, np.arange(len(cols)))
    rr, cc = np.meshgrid(ri, ci, indexing="ij")
    at = np.stack([rr, cc])
    return (
        ndimage.map_coordinates(cx, at, order=1, mode="nearest"),
        ndimage.map_coordinates(cy, at, order=1, mode="nearest"),
    )


def read_raster(
    src: Path,
    grid: GridSpec,
    lonlat_origin: ArrayLike,
    area: tuple[ArrayLike, ArrayLike],
    *,
    filename: str,
    field: str,
) -> NDArray[np.float64]:
    """One GeoTIFF's band 1 resampled onto the truth grid (the module's steps).

    Parameters
    ----------
    src : Path
        The raster file.
    grid : GridSpec
        The truth grid, local ENU metres.
    lonlat_origin : array_like of shape (2,)
        WGS84 (lon, lat) degrees of the ENU origin (the scenario's ``lonlat_min``).
    area : (array_like of shape (2,), array_like of shape (2,))
        The search area's (xy_min, xy_max), metres: it must be covered.
    filename, field : str
        The scenario file's name and the key (``"terrain.dsm"``), for errors.

    Returns
    -------
    ndarray of shape grid.shape, float64
        Height at each cell centre, metres, finite.

    Raises
    ------
    ScenarioError
        One line: the file missing or unreadable, no CRS, a geographic CRS, the search
        area not covered, all nodata, or too much nodata.
    """
    import rasterio
    from rasterio.errors import RasterioError
    from rasterio.windows import Window

    name = src.name
    if not src.is_file():
        raise _fail(filename, field, name, "expected an existing GeoTIFF file, found none")
    try:
        with rasterio.open(src) as ds:
            crs, transform = ds.crs, ds.transform
            if crs is None:
                raise _fail(
                    filename, field, name,
                    "expected a raster with a projected CRS (e.g. UTM, EPSG:326xx), got none",
                )  # fmt: skip
            if not crs.is_projected:
                raise _fail(
                    filename, field, name,
                    f"expected a projected CRS in metres or feet (e.g. UTM, EPSG:326xx), "
                    f"got geographic {crs.to_string()} (reproject it, e.g. gdalwarp -t_srs)",
                )  # fmt: skip
            cx, cy = _enu_to_crs(grid, np.asarray(lonlat_origin, dtype=float), crs)
            inv = ~transform  # world -> fractional (col, row), corners at whole numbers
            col_f = inv.a * cx + inv.b * cy + inv.c
            row_f = inv.d * cx + inv.e * cy + inv.f
            x, y = grid.cell_centers()
            lo, hi = (np.asarray(a, dtype=float) for a in area)
            in_area = (x >= lo[0]) & (x <= hi[0]) & (y >= lo[1]) & (y <= hi[1])
            outside = (col_f < 0) | (col_f > ds.width) | (row_f < 0) | (row_f > ds.height)
            if np.any(outside & in_area):
                share = np.count_nonzero(outside & in_area) / max(np.count_nonzero(in_area), 1)
                raise _fail(
                    filename, field, name,
                    f"expected a raster covering the search area, but {share:.0%} of it lies "
                    f"outside (check [area] lonlat_min and the raster's CRS {crs.to_string()})",
                )  # fmt: skip
            # Only the window under the world, one pixel wider for the interpolation.
            c0 = max(int(math.floor(col_f.min())) - 1, 0)
            r0 = max(int(math.floor(row_f.min())) - 1, 0)
            c1 = min(int(math.ceil(col_f.max())) + 1, ds.width)
            r1 = min(int(math.ceil(row_f.max())) + 1, ds.height)
            band = ds.read(1, window=Window(c0, r0, c1 - c0, r1 - r0), masked=True)
    except RasterioError as e:
        raise _fail(
            filename, field, name,
            # GDAL quotes the full path; the convention is the file's name alone.
            f"expected a readable GeoTIFF, got an error: {str(e).replace(str(src), name)}",
        ) from None  # fmt: skip
    values = np.asarray(band.filled(np.nan), dtype=float)
    invalid = np.ma.getmaskarray(band) | ~np.isfinite(values)
    if invalid.all():
        raise _fail(filename, field, name, "expected elevations, got only nodata under the world")
    # Pixel index of each cell centre in the window (pixel centres at index + 0.5).
    rr, cc = row_f - r0 - 0.5, col_f - c0 - 0.5
    near = np.stack([np.clip(np.rint(rr), 0, values.shape[0] - 1).astype(np.int64),
                     np.clip(np.rint(cc), 0, values.shape[1] - 1).astype(np.int64)])  # fmt: skip
    on_nodata = invalid[near[0], near[1]] & in_area
    share = np.count_nonzero(on_nodata) / max(np.count_nonzero(in_area), 1)
    if share > MAX_NODATA_FRACTION:
        raise _fail(
            filename, field, name,
            f"expected at most {MAX_NODATA_FRACTION:.0%} nodata over the search area, "
            f"got {share:.0%}",
        )  # fmt: skip
    if invalid.any():
        idx = ndimage.distance_transform_edt(invalid, return_distances=False, return_indices=True)
        values = values[idx[0], idx[1]]
    out = ndimage.map_coordinates(values, np.stack([rr, cc]), order=1, mode="nearest")
    return np.asarray(out, dtype=float)


def low_envelope(
    dsm: NDArray[np.float64],
    resolution: float,
    window_m: float = GROUND_WINDOW_M,
    max_slope: float = GROUND_SLOPE,
) -> NDArray[np.float64]:
    """A ground estimate without a DTM: a progressive morphological filter, metres.

    The DSM is opened (grey erosion then dilation) over square windows doubling from
    3 cells to ``window_m`` (Zhang et al. 2003). A cell an opening lowers by more than
    ground of ``max_slope`` could fall across the window's growth (plus
    :data:`GROUND_TOLERANCE_M`) is an object, a roof or crown; the cells left are
    ground, and each object cell (grown by two cells, for the walls' interpolated
    feet) takes the ground of the nearest ground cell. So a hill whose slope stays
    below ``max_slope`` keeps its top, and anything narrower than the window with a
    steep side goes.

    Parameters
    ----------
    dsm : ndarray of shape (R, C)
        Surface heights, metres.
    resolution : float
        Cell side, metres.
    window_m : float
        Largest window side, metres: objects wider than this stay.
    max_slope : float
        Steepest ground, m per m.

    Returns
    -------
    ndarray of shape (R, C), float64
        Never above ``dsm``.

    >>> d = np.zeros((40, 40)); d[15:25, 15:25] = 6.0
    >>> float(low_envelope(d, 1.0, 15.0).max())
    0.0
    """
    surface = np.asarray(dsm, dtype=float)
    objects = np.zeros(surface.shape, dtype=bool)
    k_max, k_prev, k = max(3, int(round(window_m / resolution)) | 1), 1, 3
    while True:
        opened = ndimage.grey_opening(surface, size=(k, k), mode="nearest")
        drop = max_slope * (k - k_prev) * resolution + GROUND_TOLERANCE_M
        objects |= surface - opened > drop
        surface, k_prev = opened, k
        if k >= k_max:
            break
        k = min(2 * k + 1, k_max)
    objects = ndimage.binary_dilation(objects, iterations=2)
    if objects.all():
        return np.asarray(surface, dtype=float)
    idx = ndimage.distance_transform_edt(objects, return_distances=False, return_indices=True)
    return np.minimum(dsm[idx[0], idx[1]], dsm)


def load_elevation(
    dsm: Path,
    dtm: Path | None,
    grid: GridSpec,
    lonlat_origin: ArrayLike,
    area: tuple[ArrayLike, ArrayLike],
    *,
    filename: str,
) -> Elevation:
    """The DSM (and the DTM if given) on the truth grid, with the ground they imply.

    Parameters
    ----------
    dsm, dtm : Path
        The rasters (``dtm`` may be None: the ground is then :func:`low_envelope`).
    grid, lonlat_origin, area, filename
        As :func:`read_raster`.

    Returns
    -------
    Elevation
        Its ground is capped by the DSM (a DTM a little above the DSM, from a different
        survey, would otherwise put the ground over the roofs' feet).
    """
    surface = read_raster(dsm, grid, lonlat_origin, area, filename=filename, field="terrain.dsm")
    if dtm is None:
        ground = low_envelope(surface, grid.resolution)
        return Elevation(grid, surface, ground, "low-envelope", (dsm.name,))
    bare = read_raster(dtm, grid, lonlat_origin, area, filename=filename, field="terrain.dtm")
    return Elevation(grid, surface, np.minimum(bare, surface), "dtm", (dsm.name, dtm.name))
