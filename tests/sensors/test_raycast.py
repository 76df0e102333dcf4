"""Ray casting against a height raster: analytic cases, a brute-force marcher, properties."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.dsm_bounds import surface_bounds
from swarmsearch.sensors.raycast import cast_rays

TILES = [1, 3, 16]  # no coarse level, partial edge tiles, the default


def unit(*v: float) -> np.ndarray:
    a = np.asarray(v, dtype=float)
    return a / np.linalg.norm(a)


def heights_along(dsm, grid, outside, points):
    """Surface height under each world point (the cell that holds it; outside: flat)."""
    rows, cols = grid.world_to_cell(points[..., :2])
    inside = grid.contains_cell(rows, cols)
    h = np.full(points.shape[:-1], float(outside))
    h[inside] = dsm[rows[inside], cols[inside]]
    return h


def town(seed: int = 3, shape=(30, 40), res=1.0):
    """A small raster with box buildings of 2-15 m on ground at 0."""
    rng = np.random.default_rng(seed)
    grid = GridSpec((-5.0, 2.0), res, shape)
    dsm = np.zeros(shape)
    for _ in range(8):
        r, c = rng.integers(0, shape[0] - 4), rng.integers(0, shape[1] - 4)
        h, w = rng.integers(2, 8, size=2)
        dsm[r : r + h, c : c + w] = rng.uniform(2.0, 15.0)
    return dsm, grid


# --- analytic cases ---------------------------------------------------------------


@pytest.mark.parametrize("tile", TILES)
@pytest.mark.parametrize("height", [5.0, 22.86])
@pytest.mark.parametrize("depression_deg", [10.0, 30.0, 60.0, 90.0])
def test_flat_ground_range_is_height_over_sin_depression(tile, height, depression_deg):
    grid = GridSpec((0.0, 0.0), 0.5, (400, 400))
    dsm = np.zeros(grid.shape)
    dep = math.radians(depression_deg)
    az = np.radians(np.arange(0.0, 360.0, 15.0))  # all headings, incl. the axes
    d = np.stack(
        [math.cos(dep) * np.cos(az), math.cos(dep) * np.sin(az), -math.sin(dep) * np.ones_like(az)],
        axis=-1,
    )
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    r = cast_rays(
        dsm, grid, [100.0, 100.0, height], d, 500.0, bounds=surface_bounds(dsm, tile_cells=tile)
    )
    np.testing.assert_allclose(r, height / math.sin(dep), rtol=1e-12)


@pytest.mark.parametrize("tile", TILES)
def test_ray_hitting_a_wall_returns_the_entry_into_the_column(tile):
    grid = GridSpec((0.0, 0.0), 1.0, (20, 20))
    dsm = np.zeros(grid.shape)
    dsm[:, 15:] = 10.0
    b = surface_bounds(dsm, tile_cells=tile)
    # Horizontal ray at 5 m (below the roof) towards the wall at x = 15.
    r = cast_rays(dsm, grid, [2.25, 7.3, 5.0], unit(1, 0, 0)[None], 60.0, bounds=b)
    assert r[0] == pytest.approx(12.75, abs=1e-12)
    # Oblique descending ray: enters the column at x = 15 with z still below 10.
    d = unit(1.0, 0.5, -0.2)
    r = cast_rays(dsm, grid, [3.0, 1.0, 9.0], d[None], 60.0, bounds=b)
    t_wall = (15.0 - 3.0) / d[0]
    assert 9.0 + t_wall * d[2] < 10.0
    assert r[0] == pytest.approx(t_wall, abs=1e-9)


@pytest.mark.parametrize("tile", TILES)
def test_ray_descending_onto_a_roof_returns_the_height_crossing(tile):
    grid = GridSpec((0.0, 0.0), 1.0, (20, 20))
    dsm = np.zeros(grid.shape)
    dsm[:, 10:] = 8.0
    d = unit(1.0, 0.0, -0.5)
    r = cast_rays(
        dsm, grid, [5.0, 10.5, 12.0], d[None], 60.0, bounds=surface_bounds(dsm, tile_cells=tile)
    )
    t_roof = (12.0 - 8.0) / -d[2]
    assert 5.0 + t_roof * d[0] > 10.0  # the crossing is over the roof, not before the wall
    assert r[0] == pytest.approx(t_roof, abs=1e-12)


def test_ray_passes_over_a_low_wall_and_lands_behind_it():
    grid = GridSpec((0.0, 0.0), 1.0, (10, 40))
    dsm = np.zeros(grid.shape)
    dsm[:, 10:12] = 3.0
    d = unit(1.0, 0.0, -0.25)
    r = cast_rays(dsm, grid, [0.5, 5.5, 6.0], d[None], 60.0)
    assert r[0] == pytest.approx(6.0 / -d[2], abs=1e-12)  # the ground at x = 24.5


@pytest.mark.parametrize("outside", [0.0, -3.0, 7.0])
def test_ray_leaving_the_raster_hits_the_outside_ground(outside):
    grid = GridSpec((0.0, 0.0), 1.0, (10, 10))
    dsm = np.full(grid.shape, -10.0)  # a pit: nothing inside is hit by a shallow ray
    d = unit(1.0, 0.3, -0.1)
    o = np.array([5.0, 5.0, 12.0])
    r = cast_rays(dsm, grid, o, d[None], 500.0, outside_height=outside)
    t = (o[2] - outside) / -d[2]
    assert o[0] + t * d[0] > 10.0  # lands beyond the raster
    assert r[0] == pytest.approx(t, abs=1e-9)


def test_ray_from_outside_hits_the_outside_ground_before_the_raster():
    grid = GridSpec((0.0, 0.0), 1.0, (10, 10))
    dsm = np.full(grid.shape, 50.0)
    d = unit(1.0, 0.0, -1.0)
    r = cast_rays(dsm, grid, [-20.0, 5.0, 10.0], d[None], 100.0, outside_height=0.0)
    assert r[0] == pytest.approx(10.0 * math.sqrt(2), abs=1e-12)


def test_ray_from_outside_enters_through_the_raster_edge_wall():
    grid = GridSpec((0.0, 0.0), 1.0, (10, 10))
    dsm = np.full(grid.shape, 50.0)
    r = cast_rays(dsm, grid, [-20.0, 5.0, 10.0], unit(1, 0, 0)[None], 100.0)
    assert r[0] == pytest.approx(20.0, abs=1e-12)


def test_nothing_within_max_range_is_nan_and_the_boundary_is_inclusive():
    grid = GridSpec((0.0, 0.0), 1.0, (100, 100))
    dsm = np.zeros(grid.shape)
    d = unit(1.0, 0.0, -1.0)
    o = [10.0, 50.0, 20.0]
    t = 20.0 * math.sqrt(2)
    assert np.isnan(cast_rays(dsm, grid, o, d[None], t - 1e-6))[0]
    assert cast_rays(dsm, grid, o, d[None], t + 1e-6)[0] == pytest.approx(t)


@pytest.mark.parametrize(
    "d", [unit(0, 0, 1), unit(1, 0, 0.01), unit(-1, 2, 0.5), unit(1, 1, 0)], ids=str
)
def test_rays_above_everything_that_do_not_descend_return_nan(d):
    grid = GridSpec((0.0, 0.0), 1.0, (20, 20))
    dsm = np.zeros(grid.shape)
    dsm[5:8, 5:8] = 12.0
    assert np.isnan(cast_rays(dsm, grid, [10.0, 10.0, 15.0], d[None], 1000.0))[0]


def test_upward_ray_from_low_origin_can_still_hit_a_taller_wall():
    grid = GridSpec((0.0, 0.0), 1.0, (20, 20))
    dsm = np.zeros(grid.shape)
    dsm[:, 15:] = 30.0
    d = unit(1.0, 0.0, 0.5)
    r = cast_rays(dsm, grid, [2.0, 5.5, 3.0], d[None], 100.0)
    assert r[0] == pytest.approx(13.0 / d[0], abs=1e-12)


@pytest.mark.parametrize(
    ("origin", "outside"),
    [
        ([5.5, 5.5, 3.0], 0.0),
        ([5.5, 5.5, 10.0], 0.0),
        ([-3.0, 4.0, -1.0], 0.0),
        ([-3.0, 4.0, 2.0], 2.0),
    ],
)
def test_origin_at_or_under_the_surface_returns_zero(origin, outside):
    grid = GridSpec((0.0, 0.0), 1.0, (10, 10))
    dsm = np.zeros(grid.shape)
    dsm[4:7, 4:7] = 10.0
    d = np.array([unit(1, 0, 0), unit(0, 0, 1), unit(-1, 1, -1)])
    np.testing.assert_array_equal(
        cast_rays(dsm, grid, origin, d, 50.0, outside_height=outside), 0.0
    )


@pytest.mark.parametrize("tile", TILES)
def test_vertical_and_axis_aligned_rays(tile):
    grid = GridSpec((0.0, 0.0), 1.0, (10, 10))
    dsm = np.arange(100, dtype=float).reshape(10, 10) / 10.0
    b = surface_bounds(dsm, tile_cells=tile)
    down = cast_rays(dsm, grid, [3.5, 6.5, 20.0], unit(0, 0, -1)[None], 50.0, bounds=b)
    assert down[0] == pytest.approx(20.0 - dsm[6, 3])
    # Horizontal along +y at 5.05 m up column 5 (h = row + 0.5): stops entering row 5.
    r = cast_rays(dsm, grid, [5.5, 0.5, 5.05], unit(0, 1, 0)[None], 50.0, bounds=b)
    first = np.argmax(dsm[:, 5] >= 5.05)
    assert r[0] == pytest.approx(first - 0.5)


def test_shared_origin_equals_per_ray_origins_and_parallel_equals_serial():
    dsm, grid = town()
    rng = np.random.default_rng(0)
    d = rng.normal(size=(500, 3))
    d[:, 2] = -np.abs(d[:, 2])
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    o = np.array([10.0, 15.0, 20.0])
    shared = cast_rays(dsm, grid, o, d, 1e5)
    per_ray = cast_rays(dsm, grid, np.tile(o, (500, 1)), d, 1e5)
    par = cast_rays(dsm, grid, o, d, 1e5, parallel=True)
    np.testing.assert_array_equal(shared, per_ray)
    np.testing.assert_array_equal(shared, par)
    assert np.isfinite(shared).all()  # every ray descends, so it meets some ground


def test_empty_batch():
    dsm, grid = town()
    r = cast_rays(dsm, grid, np.zeros((0, 3)), np.zeros((0, 3)), 10.0)
    assert r.shape == (0,) and r.dtype == np.float64


def test_single_cell_raster():
    grid = GridSpec((0.0, 0.0), 2.0, (1, 1))
    dsm = np.array([[4.0]])
    d = np.array([unit(0, 0, -1), unit(1, 0, -1)])
    r = cast_rays(dsm, grid, [1.0, 1.0, 10.0], d, 50.0, outside_height=-1.0)
    np.testing.assert_allclose(r, [6.0, 11.0 * math.sqrt(2)])


def terraces(seed: int = 2):
    """8 x 8-cell plateaus of random heights (flat tiles for tile sizes dividing 8)."""
    rng = np.random.default_rng(seed)
    dsm = np.repeat(np.repeat(rng.uniform(0.0, 10.0, (5, 4)), 8, axis=0), 8, axis=1)[:37, :29]
    return np.ascontiguousarray(dsm), GridSpec((-5.0, 2.0), 0.5, dsm.shape)


@pytest.mark.parametrize("scene", [town, terraces])
@pytest.mark.parametrize("tile", [2, 3, 5, 8, 16])
def test_tiled_traversal_equals_the_plain_one(tile, scene):
    dsm, grid = scene(seed=7, shape=(37, 29), res=0.5) if scene is town else scene()
    rng = np.random.default_rng(tile)
    n = 3000
    o = np.column_stack([rng.uniform(-10, 15, n), rng.uniform(-2, 25, n), rng.uniform(0.5, 30, n)])
    d = rng.normal(size=(n, 3))
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    plain = dataclasses.replace(surface_bounds(dsm, tile_cells=1), top=np.inf)
    ref = cast_rays(dsm, grid, o, d, 40.0, bounds=plain)
    got = cast_rays(dsm, grid, o, d, 40.0, bounds=surface_bounds(dsm, tile_cells=tile))
    np.testing.assert_allclose(got, ref, atol=1e-9, equal_nan=True)
    assert 0.2 < np.isfinite(ref).mean() < 0.9  # a mix of hits and misses


# --- brute force ------------------------------------------------------------------


def brute_force(dsm, grid, o, d, max_range, step, outside=0.0):
    """First sample at or below the surface of the cell it is over; nan if none."""
    t = np.arange(0.0, max_range + step / 2, step)
    p = o + t[:, None] * d
    below = p[:, 2] <= heights_along(dsm, grid, outside, p)
    return t[np.argmax(below)] if below.any() else np.nan


def test_agrees_with_a_brute_force_fine_step_marcher():
    dsm, grid = town(seed=11)
    rng = np.random.default_rng(5)
    n, step, max_range = 400, 2e-3, 40.0
    o = np.column_stack([rng.uniform(-5, 35, n), rng.uniform(2, 32, n), rng.uniform(1, 25, n)])
    az = rng.uniform(0, 2 * np.pi, n)
    el = rng.uniform(-np.pi / 2, np.pi / 6, n)
    d = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    fast = cast_rays(dsm, grid, o, d, max_range)
    slow = np.array([brute_force(dsm, grid, o[i], d[i], max_range, step) for i in range(n)])
    both = np.isfinite(fast) & np.isfinite(slow)
    # The marcher samples every 2 mm, so it finds a hit at most one step late ...
    assert np.all(slow[both] >= fast[both] - 1e-9)
    close = np.abs(slow - fast) <= step + 1e-9
    agree = np.where(np.isfinite(fast), close, np.isnan(slow))
    # ... except where the ray only grazes a column for less than a step.
    assert agree.mean() >= 0.99, np.flatnonzero(~agree)
    assert np.isfinite(fast).mean() > 0.5


# --- properties -------------------------------------------------------------------


@st.composite
def scenes(draw):
    rows = draw(st.integers(1, 8))
    cols = draw(st.integers(1, 8))
    res = draw(st.sampled_from([0.5, 1.0, 2.0]))
    heights = draw(
        st.lists(
            st.sampled_from([0.0, 1.0, 2.5, 4.0, 7.0]) | st.floats(-2, 9),
            min_size=rows * cols,
            max_size=rows * cols,
        )
    )
    dsm = np.array(heights, dtype=float).reshape(rows, cols)
    grid = GridSpec((draw(st.floats(-3, 3)), draw(st.floats(-3, 3))), res, (rows, cols))
    outside = draw(st.sampled_from([0.0, -1.0, 3.0]))
    span = (grid.xy_max - grid.xy_min) + 4
    origin = np.array(
        [
            grid.xy_min[0] - 2 + draw(st.floats(0, 1)) * span[0],
            grid.xy_min[1] - 2 + draw(st.floats(0, 1)) * span[1],
            draw(st.floats(-3, 14)),
        ]
    )
    az = draw(st.floats(0, 2 * math.pi))
    el = draw(st.floats(-math.pi / 2, math.pi / 2))
    d = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    d /= np.linalg.norm(d)
    tile = draw(st.sampled_from([1, 2, 3]))
    return dsm, grid, outside, origin, d, tile


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scenes())
def test_a_ray_never_passes_through_a_cell_higher_than_itself(scene):
    dsm, grid, outside, o, d, tile = scene
    max_range = 30.0
    t_hit = cast_rays(
        dsm,
        grid,
        o,
        d[None],
        max_range,
        outside_height=outside,
        bounds=surface_bounds(dsm, tile_cells=tile),
    )[0]
    tol = 1e-9
    end = max_range if np.isnan(t_hit) else t_hit - 1e-6
    if end > 0:
        s = np.linspace(0.0, end, 4001)
        p = o + s[:, None] * d
        assert np.all(p[:, 2] > heights_along(dsm, grid, outside, p) - tol)
    if np.isnan(t_hit):
        return
    assert 0.0 <= t_hit <= max_range
    hit = o + t_hit * d
    if t_hit > 1e-6:
        # The hit point is not below the surface of the cell the ray comes from ...
        before = o + (t_hit - 1e-6) * d
        assert hit[2] >= heights_along(dsm, grid, outside, before[None])[0] - 1e-5
    # ... and it is at or below the surface of a cell that touches it: a real hit.
    eps = 1e-7
    around = hit[None, :] + np.array(
        [[sx, sy, 0.0] for sx in (-eps, 0, eps) for sy in (-eps, 0, eps)]
    )
    assert hit[2] <= heights_along(dsm, grid, outside, around).max() + 1e-6


# --- validation -------------------------------------------------------------------


def test_bad_inputs_raise_value_errors():
    dsm, grid = town()
    d = unit(1, 0, -1)[None]
    o = [1.0, 1.0, 5.0]
    with pytest.raises(ValueError, match="does not match grid shape"):
        cast_rays(dsm[:-1], grid, o, d, 10.0)
    with pytest.raises(ValueError, match="unit vectors"):
        cast_rays(dsm, grid, o, np.array([[1.0, 1.0, 0.0]]), 10.0)
    with pytest.raises(ValueError, match="unit vectors"):
        cast_rays(dsm, grid, o, np.array([[np.nan, 0.0, 0.0]]), 10.0)
    with pytest.raises(ValueError, match=r"directions must have shape \(N, 3\)"):
        cast_rays(dsm, grid, o, [1.0, 0.0, 0.0], 10.0)
    with pytest.raises(ValueError, match="origins must have shape"):
        cast_rays(dsm, grid, np.zeros((2, 3)), np.tile(d, (3, 1)), 10.0)
    with pytest.raises(ValueError, match="origins must be finite"):
        cast_rays(dsm, grid, [np.nan, 0.0, 0.0], d, 10.0)
    for bad in (0.0, -1.0, np.inf, np.nan):
        with pytest.raises(ValueError, match="max_range"):
            cast_rays(dsm, grid, o, d, bad)
    with pytest.raises(ValueError, match="outside_height"):
        cast_rays(dsm, grid, o, d, 10.0, outside_height=np.nan)
    with pytest.raises(ValueError, match="bounds were computed for"):
        cast_rays(dsm, grid, o, d, 10.0, bounds=surface_bounds(dsm[:, :-1]))
    with pytest.raises(ValueError, match="non-empty 2D"):
        surface_bounds(np.zeros(5))
    with pytest.raises(ValueError, match="finite heights"):
        surface_bounds(np.array([[0.0, np.nan]]))
    for bad in (0, -2, 2.5, True):
        with pytest.raises(ValueError, match="tile_cells"):
            surface_bounds(dsm, tile_cells=bad)


def test_surface_bounds_hold_tile_maxima():
    dsm = np.arange(35, dtype=float).reshape(5, 7)
    b = surface_bounds(dsm, tile_cells=3)
    assert b.shape == (5, 7) and b.top == 34.0
    np.testing.assert_array_equal(b.tile_max, [[16.0, 19.0, 20.0], [30.0, 33.0, 34.0]])
    np.testing.assert_array_equal(b.tile_min, [[0.0, 3.0, 6.0], [21.0, 24.0, 27.0]])
    assert not b.tile_max.flags.writeable and not b.tile_min.flags.writeable


# --- the kernel against its former self ---------------------------------------------
# Issue 13 rewrote the kernel for speed (one function body, the ground shortcut) with
# the HARD rule that no range changes by a single bit. The oracle below is the former
# three-function kernel (ray clip, tile DDA, cell DDA), transcribed to plain Python:
# the same IEEE operations in the same order, so the same doubles.


def _o_flat_hit(oz, dz, ta, tb, height):
    if oz + ta * dz <= height:
        return ta
    if dz < 0.0:
        th = (oz - height) / -dz
        if th <= tb:
            return th
    return math.nan


def _o_index(x, x0, res, lo, hi):
    return min(max(math.floor((x - x0) / res), lo), hi - 1)


def _o_steps(c, r, x0, y0, side, ox, oy, dx, dy):
    if dx > 0.0:
        sx, tmx, tdx = 1, (x0 + (c + 1) * side - ox) / dx, side / dx
    elif dx < 0.0:
        sx, tmx, tdx = -1, (x0 + c * side - ox) / dx, -side / dx
    else:
        sx, tmx, tdx = 0, math.inf, math.inf
    if dy > 0.0:
        sy, tmy, tdy = 1, (y0 + (r + 1) * side - oy) / dy, side / dy
    elif dy < 0.0:
        sy, tmy, tdy = -1, (y0 + r * side - oy) / dy, -side / dy
    else:
        sy, tmy, tdy = 0, math.inf, math.inf
    return sx, tmx, tdx, sy, tmy, tdy


def _o_dda(hts, x0, y0, cell, ox, oy, oz, dx, dy, dz, ta, tb, r_lo, r_hi, c_lo, c_hi):
    c = _o_index(ox + ta * dx, x0, cell, c_lo, c_hi)
    r = _o_index(oy + ta * dy, y0, cell, r_lo, r_hi)
    sx, tmx, tdx, sy, tmy, tdy = _o_steps(c, r, x0, y0, cell, ox, oy, dx, dy)
    t_enter, z_enter = ta, oz + ta * dz
    while True:
        t_exit = tmx if tmx < tmy else tmy
        last = t_exit >= tb
        if last:
            t_exit = tb
        h = hts[r, c]
        if z_enter <= h:
            return t_enter
        z_exit = oz + t_exit * dz
        if z_exit <= h:
            return max(t_enter, (oz - h) / -dz)
        if last:
            return math.nan
        if tmx < tmy:
            c, tmx = c + sx, tmx + tdx
        else:
            r, tmy = r + sy, tmy + tdy
        if c < c_lo or c >= c_hi or r < r_lo or r >= r_hi:
            return math.nan
        t_enter, z_enter = t_exit, z_exit


def _o_dda_tiled(dsm, tiles, lo, b, x0, y0, res, ox, oy, oz, dx, dy, dz, ta, tb):
    n_rows, n_cols = dsm.shape
    n_trows, n_tcols = tiles.shape
    side = res * b
    c = _o_index(ox + ta * dx, x0, side, 0, n_tcols)
    r = _o_index(oy + ta * dy, y0, side, 0, n_trows)
    sx, tmx, tdx, sy, tmy, tdy = _o_steps(c, r, x0, y0, side, ox, oy, dx, dy)
    t_enter, z_enter = ta, oz + ta * dz
    while True:
        t_exit = tmx if tmx < tmy else tmy
        last = t_exit >= tb
        if last:
            t_exit = tb
        h = tiles[r, c]
        z_exit = oz + t_exit * dz
        if z_enter <= h or z_exit <= h:
            if lo[r, c] == h:
                return t_enter if z_enter <= h else max(t_enter, (oz - h) / -dz)
            t = _o_dda(
                dsm, x0, y0, res, ox, oy, oz, dx, dy, dz, t_enter, t_exit,
                r * b, min(r * b + b, n_rows), c * b, min(c * b + b, n_cols),
            )  # fmt: skip
            if t == t:
                return t
        if last:
            return math.nan
        if tmx < tmy:
            c, tmx = c + sx, tmx + tdx
        else:
            r, tmy = r + sy, tmy + tdy
        if c < 0 or c >= n_tcols or r < 0 or r >= n_trows:
            return math.nan
        t_enter, z_enter = t_exit, z_exit


def oracle(dsm, grid, bounds, o, d, t_max, outside_h):
    """The former kernel, ray by ray (``o`` of shape (N, 3) or (3,))."""
    dsm, tiles, lo, b = dsm.tolist(), bounds.tile_max, bounds.tile_min, bounds.tile_cells
    dsm = np.asarray(dsm)
    x0, y0, res = grid.origin[0], grid.origin[1], grid.resolution
    n_rows, n_cols = dsm.shape
    x1, y1 = x0 + n_cols * res, y0 + n_rows * res
    top = max(bounds.top, outside_h)
    o = np.atleast_2d(o)
    out = np.empty(len(d))
    for i in range(len(d)):
        ox, oy, oz = (float(v) for v in o[0 if len(o) == 1 else i])
        dx, dy, dz = (float(v) for v in d[i])
        out[i] = _o_cast_one(dsm, tiles, lo, b, x0, y0, res, x1, y1, ox, oy, oz, dx, dy, dz,
                             t_max, outside_h, top)  # fmt: skip
    return out


def _o_cast_one(dsm, tiles, lo, b, x0, y0, res, x1, y1, ox, oy, oz, dx, dy, dz, t_max, oh, top):
    n_rows, n_cols = dsm.shape
    if x0 <= ox < x1 and y0 <= oy < y1:
        h_here = dsm[_o_index(oy, y0, res, 0, n_rows), _o_index(ox, x0, res, 0, n_cols)]
    else:
        h_here = oh
    if oz <= h_here:
        return 0.0
    t0, t1 = 0.0, t_max
    if oz > top:
        if dz >= 0.0:
            return math.nan
        t0 = (oz - top) / -dz
    elif dz > 0.0:
        t1 = min(t1, (top - oz) / dz)
    if t0 > t1:
        return math.nan
    t_in, t_out = -math.inf, math.inf
    for a0, a1, oa, da in ((x0, x1, ox, dx), (y0, y1, oy, dy)):
        if da != 0.0:
            ta, tb = (a0 - oa) / da, (a1 - oa) / da
            t_in, t_out = max(t_in, min(ta, tb)), min(t_out, max(ta, tb))
        elif not (a0 <= oa < a1):
            t_in = math.inf
    if t_in >= t_out:
        return _o_flat_hit(oz, dz, t0, t1, oh)
    if t_in > t0:
        t = _o_flat_hit(oz, dz, t0, min(t_in, t1), oh)
        if t == t:
            return t
    ta, tb = max(t_in, t0), min(t_out, t1)
    if ta <= tb:
        if b > 1:
            t = _o_dda_tiled(dsm, tiles, lo, b, x0, y0, res, ox, oy, oz, dx, dy, dz, ta, tb)
        else:
            t = _o_dda(dsm, x0, y0, res, ox, oy, oz, dx, dy, dz, ta, tb, 0, n_rows, 0, n_cols)
        if t == t:
            return t
    if t_out < t1:
        return _o_flat_hit(oz, dz, max(t_out, t0), t1, oh)
    return math.nan


def bits(a):
    """The doubles' bit patterns, +0 for -0 (Python's and numba's max may pick either)."""
    return np.where(a == 0.0, 0.0, a).view(np.int64)


def oracle_scenes(seed):
    """Ground with boxes (the shortcut's home ground), random rays, edge-aligned ones."""
    rng = np.random.default_rng(seed)
    for k in range(6):
        rows, cols = (int(v) for v in rng.integers(8, 60, size=2))
        res = float(rng.choice([0.5, 1.0, 0.3]))
        grid = GridSpec((float(rng.choice([0.0, -7.5])), float(rng.choice([0.0, 2.25]))), res,
                        (rows, cols))  # fmt: skip
        g = float(rng.choice([0.0, 1.5]))
        dsm = np.full((rows, cols), g)
        for _ in range(int(rng.integers(0, 5))):
            r, c = rng.integers(0, rows), rng.integers(0, cols)
            dsm[r : r + rng.integers(1, 6), c : c + rng.integers(1, 6)] = g + rng.choice(
                [-0.5, 3.0, 8.0]
            )
        n = 400
        ext = np.array([cols, rows]) * res
        o = np.column_stack(
            [grid.origin + rng.uniform(0, 1, (n, 2)) * ext, g + rng.uniform(0.1, 25, n)]
        )
        if k % 2:  # origins on cell edges and centres
            o[:, :2] = grid.origin + np.round((o[:, :2] - grid.origin) / res * 2) / 2 * res
        az, el = rng.uniform(0, 2 * np.pi, n), -rng.uniform(0.02, 1.5, n)
        d = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        if k % 3 == 2:  # ground crossings exactly on cell edges: the shortcut's guard
            t = (o[:, 2] - g) / -d[:, 2]
            p = o[:, :2] + t[:, None] * d[:, :2]
            p = grid.origin + np.round((p - grid.origin) / res) * res
            d = np.column_stack([p - o[:, :2], np.full(n, g) - o[:, 2]])
        d[: n // 4] = rng.normal(size=(n // 4, 3))  # any direction, upward too
        d /= np.linalg.norm(d, axis=1, keepdims=True)
        yield dsm, grid, o, d, float(rng.choice([g, g - 1.0])), float(rng.choice([8.0, 60.0]))


@pytest.mark.parametrize("seed", [0, 1])
def test_ranges_are_those_of_the_former_kernel_bit_for_bit(seed):
    for dsm, grid, o, d, outside, max_range in oracle_scenes(seed):
        for tile in (1, 3, 16):
            bounds = surface_bounds(dsm, tile_cells=tile)
            for origins in (o, o[0]):
                want = oracle(dsm, grid, bounds, origins, d, max_range, outside)
                got = cast_rays(dsm, grid, origins, d, max_range, outside_height=outside,
                                bounds=bounds)  # fmt: skip
                np.testing.assert_array_equal(bits(got), bits(want))


def test_ground_shortcut_changes_no_range_and_answers_open_ground():
    grid = GridSpec((0.0, 0.0), 0.5, (200, 240))
    dsm = np.zeros(grid.shape)
    dsm[90:110, 100:130] = 9.0  # one building in a field
    rng = np.random.default_rng(4)
    n = 20_000
    o = np.column_stack([rng.uniform(5, 115, n), rng.uniform(5, 95, n), np.full(n, 22.86)])
    az, el = rng.uniform(0, 2 * np.pi, n), -rng.uniform(0.3, 1.2, n)
    d = np.column_stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
    with_map = surface_bounds(dsm)
    without = surface_bounds(dsm, clearance=False)
    assert without.clearance is None and with_map.ground == 0.0
    a = cast_rays(dsm, grid, o, d, 60.0, bounds=with_map)
    b = cast_rays(dsm, grid, o, d, 60.0, bounds=without)
    np.testing.assert_array_equal(a.view(np.int64), b.view(np.int64))
    # Most of these rays land on open ground: their range is the crossing of z = 0.
    ground = np.isclose(a, 22.86 / -d[:, 2])
    assert ground.mean() > 0.5


def test_clearance_is_the_chessboard_distance_to_another_height():
    from scipy import ndimage

    rng = np.random.default_rng(2)
    dsm = np.zeros((70, 300))
    dsm[rng.random(dsm.shape) < 0.002] = 3.0
    b = surface_bounds(dsm)
    assert b.ground == 0.0
    want = ndimage.distance_transform_cdt(dsm == 0.0, metric="chessboard")
    np.testing.assert_array_equal(b.clearance, np.minimum(want, 255))
    assert b.clearance.dtype == np.uint8 and not b.clearance.flags.writeable
    dsm[10, 10] = -1.0  # the ground is the lowest height: now a single cell
    b = surface_bounds(dsm)
    assert b.ground == -1.0 and b.clearance[10, 10] == 1 and b.clearance.sum() == 1
    assert surface_bounds(np.zeros((3, 600))).clearance.max() == 255  # capped
