"""Laser rays cast per second against the McKenna DSM, one core; and against Open3D.

Fires the default LD-MRS-like pattern (4 layers x 340 azimuths = 1,360 rays a scan,
60.96 m range) from aircraft positions over the area at the paper's 22.86 m mapping
altitude with random headings, in batches of one scan (the simulator's call pattern)
and as one large batch: the plain DDA, with the max-height start (REFERENCE.md measured
3.2 M and 6.6 M rays/s on this machine), and with the default 16 x 16-cell tile level
(flat tiles in closed form) on top. The machine is shared: each row is the best of 5.

``--against-open3d`` (issue 13) casts the same rays with Open3D's Embree ray caster,
``open3d.t.geometry.RaycastingScene`` with ``cast_rays(rays, nthreads=1)``
(https://www.open3d.org/html/python_api/open3d.t.geometry.RaycastingScene.html), on
an exact box mesh of the same DSM (:func:`box_mesh`: the piecewise-constant surface our
caster intersects, as merged roof rectangles, walls between cells of different
height and the flat outside ground) and, with ``--heightfield``, on the usual
heightfield mesh of the raster. Ours and Open3D's are timed alternately in the same
run, per scan and in one batch, by CPU time (both single-threaded; ``--wall`` for the
wall clock), best of 5; it prints M rays/s, the ratio and the agreement (the share of
rays whose ranges agree within 0.5 m, a ray neither returns within the maximum range
counting as agreeing). It needs the ``bench`` extra (``pip install '.[bench]'``:
open3d-cpu and the libusb-package wheel for the libusb-1.0 the open3d wheel links;
``apt-get install libusb-1.0-0`` does as well) and skips with one line without it.

Usage::

    .venv/bin/python benchmarks/bench_raycast.py [--rays 1360000] [--seed 0] [--parallel]
    .venv/bin/python benchmarks/bench_raycast.py --against-open3d [--heightfield] [--wall]

Falls back to a synthetic 0.5 m DSM of a 306 x 322 m world with 15 box buildings of
4-13 m when ``swarmsearch.world`` cannot build the McKenna scenario yet.
"""

from __future__ import annotations

import argparse
import ctypes
import dataclasses
import time

import numpy as np

from swarmsearch import paper
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors import LaserScanner, cast_rays, surface_bounds
from swarmsearch.vehicles.state import State


def synthetic_town(seed: int = 0) -> tuple[np.ndarray, GridSpec, float, str]:
    """A 0.5 m DSM of a 306 x 322 m world with 15 non-overlapping box buildings, 4-13 m."""
    rng = np.random.default_rng(seed)
    grid = GridSpec((0.0, 0.0), 0.5, (644, 612))  # 322 m north x 306 m east
    dsm = np.zeros(grid.shape)
    boxes: list[tuple[float, float, float, float]] = []
    while len(boxes) < 15:
        w, d = rng.uniform(8.0, 25.0, size=2)
        x = rng.uniform(53.0, 253.0 - w)  # the village: the central ~200 m square
        y = rng.uniform(61.0, 261.0 - d)
        if any(x < bx1 + 4 and bx0 < x + w + 4 and y < by1 + 4 and by0 < y + d + 4
               for bx0, by0, bx1, by1 in boxes):  # fmt: skip
            continue
        boxes.append((x, y, x + w, y + d))
        dsm[grid.mask_of_box((x, y), (x + w, y + d))] = rng.uniform(4.0, 13.0)
    return dsm, grid, 0.0, "synthetic 306 x 322 m town, 15 boxes 4-13 m (fallback)"


def load_dsm(seed: int) -> tuple[np.ndarray, GridSpec, float, str]:
    try:
        from swarmsearch.world import build_world, load_scenario  # type: ignore[attr-defined]

        world = build_world(load_scenario("mckenna"))
        return (
            np.asarray(world.dsm, dtype=float),
            world.grid,
            float(world.ground_m),
            "McKenna scenario (swarmsearch.world)",
        )
    except (ImportError, AttributeError, FileNotFoundError) as exc:
        print(f"note: McKenna world unavailable ({exc.__class__.__name__}: {exc})")
        return synthetic_town(seed)


# --- Open3D comparison (--against-open3d) -----------------------------------------


def import_open3d():
    """Open3D, or None with the reason; preloads the ``libusb-package`` wheel's libusb.

    The open3d-cpu wheel links ``libusb-1.0.so.0``, which a bare Debian lacks; the
    ``bench`` extra installs the ``libusb-package`` wheel, whose library has that
    soname: loading it first (globally) satisfies the dependency without apt.
    """
    try:
        import libusb_package

        path = libusb_package.get_library_path()
        if path is not None:
            ctypes.CDLL(str(path), mode=ctypes.RTLD_GLOBAL)
    except (ImportError, OSError):
        pass  # fall back to a system libusb-1.0-0
    try:
        import open3d as o3d
    except ImportError as exc:  # also a missing libusb: "cannot open shared object file"
        return None, f"{exc.__class__.__name__}: {exc}"
    return o3d, ""


def _runs(a: np.ndarray):
    """Runs of equal values along each row of ``a``: (row, start, stop, value) arrays."""
    n_rows, n_cols = a.shape
    change = np.ones((n_rows, n_cols + 1), dtype=bool)
    change[:, 1:-1] = a[:, 1:] != a[:, :-1]
    rows, starts = np.nonzero(change[:, :-1])
    ends = np.empty_like(starts)
    nxt = np.nonzero(change[:, 1:])  # the last column of each run
    ends[:] = nxt[1] + 1
    return rows, starts, ends, a[rows, starts]


def _rectangles(rows, starts, ends, keys):
    """Merge equal (start, stop, key) runs of consecutive rows into rectangles.

    Returns a list of (row0, row1, start, stop, key): rows [row0, row1), columns
    [start, stop).
    """
    out = []
    open_: dict = {}  # (start, stop, key) -> first row
    last_row = -1
    i = 0
    n = len(rows)
    while i < n:
        r = rows[i]
        here = {}
        while i < n and rows[i] == r:
            k = (int(starts[i]), int(ends[i]), keys[i])
            here[k] = open_.pop(k) if (k in open_ and last_row == r - 1) else r
            i += 1
        for (s, e, key), r0 in open_.items():
            out.append((r0, last_row + 1, s, e, key))
        open_ = here
        last_row = r
    for (s, e, key), r0 in open_.items():
        out.append((r0, last_row + 1, s, e, key))
    return out


def box_mesh(dsm: np.ndarray, grid: GridSpec, outside: float, reach: float):
    """The DSM's exact surface as triangles: roofs, walls and the outside ground.

    The same piecewise-constant surface :func:`cast_rays` intersects: each cell a
    column up to its height, flat ``outside`` beyond the raster out to ``reach``
    metres. Equal-height cells merge into rectangles (row runs, then equal runs of
    consecutive rows); a wall stands on each cell edge between different heights
    (the raster's rim against the outside height included), from the lower height
    to the higher, merged the same way.

    Returns
    -------
    vertices : ndarray of shape (V, 3), float32
    triangles : ndarray of shape (T, 3), int32
    """
    res = grid.resolution
    x0, y0 = grid.origin
    quads: list[tuple] = []  # 4 corners each, in order

    # Roofs (and the ground inside the raster).
    for r0, r1, c0, c1, h in _rectangles(*_runs(dsm)):
        xa, xb, ya, yb = x0 + c0 * res, x0 + c1 * res, y0 + r0 * res, y0 + r1 * res
        quads.append(((xa, ya, h), (xb, ya, h), (xb, yb, h), (xa, yb, h)))

    padded = np.pad(dsm, 1, constant_values=outside)
    # Walls on x = x0 + j res (between padded columns j and j + 1), merged along y.
    for j, r0, r1, zl, zh in _wall_runs(padded[1:-1, :-1].T, padded[1:-1, 1:].T):
        x, ya, yb = x0 + j * res, y0 + r0 * res, y0 + r1 * res
        quads.append(((x, ya, zl), (x, yb, zl), (x, yb, zh), (x, ya, zh)))
    # Walls on y = y0 + i res (between padded rows i and i + 1), merged along x.
    for i, c0, c1, zl, zh in _wall_runs(padded[:-1, 1:-1], padded[1:, 1:-1]):
        y, xa, xb = y0 + i * res, x0 + c0 * res, x0 + c1 * res
        quads.append(((xa, y, zl), (xb, y, zl), (xb, y, zh), (xa, y, zh)))
    quads.extend(_outside_ground(grid, outside, reach))
    return _triangulate(quads)


def _wall_runs(a: np.ndarray, b: np.ndarray):
    """Walls between facing cells ``a[k, m]`` and ``b[k, m]`` of different height.

    Returns (k, m0, m1, lo, hi) tuples: along line ``k``, cells ``m0 <= m < m1`` in
    one run of equal (lower, higher) height pairs.
    """
    pairs = np.stack([np.minimum(a, b), np.maximum(a, b)], axis=-1).reshape(-1, 2)
    table, code = np.unique(pairs, axis=0, return_inverse=True)
    code = code.reshape(a.shape)
    code[a == b] = -1  # no wall
    k, m0, m1, c = _runs(code)
    keep = c >= 0
    lo, hi = table[c[keep], 0], table[c[keep], 1]
    return zip(k[keep], m0[keep], m1[keep], lo, hi, strict=True)


def _outside_ground(grid: GridSpec, outside: float, reach: float) -> list[tuple]:
    """Four flat quads around the raster's rectangle, ``reach`` metres wide."""
    (xa, ya), (xb, yb) = grid.xy_min, grid.xy_max
    xl, xr, ys, yn = xa - reach, xb + reach, ya - reach, yb + reach
    z = outside
    return [
        ((xl, ys, z), (xr, ys, z), (xr, ya, z), (xl, ya, z)),  # south
        ((xl, yb, z), (xr, yb, z), (xr, yn, z), (xl, yn, z)),  # north
        ((xl, ya, z), (xa, ya, z), (xa, yb, z), (xl, yb, z)),  # west
        ((xb, ya, z), (xr, ya, z), (xr, yb, z), (xb, yb, z)),  # east
    ]


def _triangulate(quads: list[tuple]):
    v = np.asarray(quads, dtype=np.float32).reshape(-1, 3)
    base = np.arange(len(quads), dtype=np.int32)[:, None] * 4
    corners = np.array([0, 1, 2, 0, 2, 3], dtype=np.int32)  # two triangles a quad
    tri = (base + corners).reshape(-1, 3)
    return v, tri.astype(np.uint32)


def heightfield_mesh(dsm: np.ndarray, grid: GridSpec, outside: float, reach: float):
    """The DSM as a heightfield: a vertex at each cell centre, two triangles per quad.

    Not the same surface (walls become slopes one cell wide): the usual mesh of a
    raster, for the speed comparison only.
    """
    n_rows, n_cols = dsm.shape
    cols = grid.origin[0] + (np.arange(n_cols) + 0.5) * grid.resolution
    rows = grid.origin[1] + (np.arange(n_rows) + 0.5) * grid.resolution
    gx, gy = np.meshgrid(cols, rows)
    v = np.stack([gx, gy, dsm], axis=-1).reshape(-1, 3).astype(np.float32)
    idx = np.arange(n_rows * n_cols, dtype=np.int32).reshape(n_rows, n_cols)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.concatenate([np.stack([a, b, c], 1), np.stack([a, c, d], 1)])
    gv, gt = _triangulate(_outside_ground(grid, outside, reach))
    return np.concatenate([v, gv]), np.concatenate([tri, gt + len(v)]).astype(np.uint32)


AGREE_M = 0.5
"""Agreement tolerance: a ray agrees when both casters return ranges within 0.5 m of
each other, or neither returns anything within the maximum range."""


def agreement(ours: np.ndarray, theirs: np.ndarray, max_range: float) -> tuple[float, float]:
    """Fraction of rays that agree (:data:`AGREE_M`) and the largest |difference|, m.

    ``ours`` is nan where nothing is hit by ``max_range``; ``theirs`` is Open3D's
    ``t_hit`` (inf for no hit), taken as no return beyond ``max_range``.
    """
    theirs = np.where(theirs <= max_range, theirs.astype(np.float64), np.nan)
    both_miss = np.isnan(ours) & np.isnan(theirs)
    diff = np.abs(ours - theirs)  # nan where either misses
    agree = both_miss | (diff <= AGREE_M)
    both_hit = ~np.isnan(diff)
    return float(agree.mean()), float(diff[both_hit].max()) if both_hit.any() else 0.0


def against_open3d(
    dsm, grid, ground, rays, r_max, bounds, *, heightfield: bool, repeat: int, wall: bool
):
    """Ours and Open3D's RaycastingScene on the same rays, one thread, best of ``repeat``.

    Timed by the process's CPU time (both run on one thread), so that time the shared
    machine gives to other processes is not counted; ``wall``: by the wall clock.
    """
    clock = time.perf_counter if wall else time.process_time
    o3d, why = import_open3d()
    if o3d is None:
        print(f"skipped --against-open3d: open3d is not installed ({why}); pip install '.[bench]'")
        return
    n_scans, n_rays = len(rays), rays[0][1].shape[0]
    n = n_scans * n_rays
    big_o = np.repeat(np.array([o for o, _ in rays]), n_rays, axis=0)
    big_d = np.concatenate([d for _, d in rays])
    # Open3D's rays: float32 [ox, oy, oz, dx, dy, dz], built before timing as ours are.
    batch = o3d.core.Tensor(np.hstack([big_o, big_d]).astype(np.float32))
    scans = [
        o3d.core.Tensor(np.hstack([np.broadcast_to(o, d.shape), d]).astype(np.float32))
        for o, d in rays
    ]
    reach = r_max + 100.0  # outside ground wider than any ray can reach

    meshes = [("exact box mesh", box_mesh)]
    if heightfield:
        meshes.append(("heightfield mesh", heightfield_mesh))

    def ours_scan() -> float:
        t0 = clock()
        for o, d in rays:
            cast_rays(dsm, grid, o, d, r_max, outside_height=ground, bounds=bounds)
        return clock() - t0

    def ours_batch() -> float:
        t0 = clock()
        cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=bounds)
        return clock() - t0

    ours = cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=bounds)
    print(f"Open3D {o3d.__version__} t.geometry.RaycastingScene (Embree), cast_rays(nthreads=1)")
    for mesh_name, build in meshes:
        t0 = clock()
        v, tri = build(dsm, grid, ground, reach)
        t_mesh = clock() - t0
        scene = o3d.t.geometry.RaycastingScene(nthreads=1)
        scene.add_triangles(o3d.core.Tensor(v), o3d.core.Tensor(tri))
        theirs = scene.cast_rays(batch, nthreads=1)["t_hit"].numpy()  # also builds the BVH

        def o3d_scan(scene=scene) -> float:
            t0 = clock()
            for r in scans:
                scene.cast_rays(r, nthreads=1)
            return clock() - t0

        def o3d_batch(scene=scene) -> float:
            t0 = clock()
            scene.cast_rays(batch, nthreads=1)
            return clock() - t0

        # Alternated, so that a burst of load on the shared machine hits both.
        best = {"ours scan": np.inf, "ours batch": np.inf, "o3d scan": np.inf, "o3d batch": np.inf}
        cpu0 = time.process_time()
        wall0 = time.perf_counter()
        for _ in range(repeat):
            best["ours scan"] = min(best["ours scan"], ours_scan())
            best["o3d scan"] = min(best["o3d scan"], o3d_scan())
            best["ours batch"] = min(best["ours batch"], ours_batch())
            best["o3d batch"] = min(best["o3d batch"], o3d_batch())
        threads = (time.process_time() - cpu0) / (time.perf_counter() - wall0)
        rate = {k: n / v / 1e6 for k, v in best.items()}
        frac, worst = agreement(ours, theirs, r_max)
        o3d_best = max(rate["o3d scan"], rate["o3d batch"])
        print(
            f"\n{mesh_name}: {len(tri):,} triangles (built in {t_mesh:.1f} s); "
            f"best of {repeat} by {'wall' if wall else 'CPU'} time; "
            f"CPU/wall {threads:.2f} (<= 1: one thread)"
        )
        print(f"{'pattern':<24} {'ours':>8} {'Open3D':>8} {'ours/Open3D':>12} {'/its best':>10}")
        for label, key in (("per scan (1,360 rays)", "scan"), (f"one batch ({n:,})", "batch")):
            a, b = rate[f"ours {key}"], rate[f"o3d {key}"]
            print(f"{label:<24} {a:8.2f} {b:8.2f} {a / b:11.2f}x {a / o3d_best:9.2f}x")
        print("(M rays/s; '/its best': ours against Open3D's faster pattern)")
        print(
            f"agreement: {frac:.4%} of rays (ranges within {AGREE_M} m, or no return within "
            f"{r_max} m from both); largest difference where both hit: {worst:.2g} m"
        )


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rays", type=int, default=1_360_000, help="rays per measurement")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--parallel", action="store_true", help="also time numba prange")
    ap.add_argument(
        "--against-open3d",
        action="store_true",
        help="compare with Open3D's RaycastingScene on an exact box mesh (needs the bench extra)",
    )
    ap.add_argument(
        "--heightfield", action="store_true", help="with --against-open3d: also a heightfield mesh"
    )
    ap.add_argument("--repeat", type=int, default=5, help="timings per row; the best is shown")
    ap.add_argument(
        "--wall", action="store_true", help="with --against-open3d: wall-clock, not CPU, time"
    )
    args = ap.parse_args()

    dsm, grid, ground, label = load_dsm(args.seed)
    # A writable copy (bounds recomputed every scan) and a read-only one (the scanner
    # caches its bounds), whichever the world hands out.
    dsm = np.array(dsm, dtype=float)
    read_only = dsm.copy()
    read_only.setflags(write=False)
    rng = np.random.default_rng(args.seed)
    scanner = LaserScanner()
    n_scans = max(1, args.rays // scanner.n_rays)
    lo = grid.xy_min + 30.0
    hi = grid.xy_max - 30.0
    xy = rng.uniform(lo, hi, size=(n_scans, 2))
    yaw = rng.uniform(-np.pi, np.pi, size=n_scans)
    z = ground + paper.MAPPING_ALTITUDE_M
    rays = [scanner.world_rays(State([x, y, z], yaw=h)) for (x, y), h in zip(xy, yaw, strict=True)]
    big_o = np.repeat(np.array([o for o, _ in rays]), scanner.n_rays, axis=0)
    big_d = np.concatenate([d for _, d in rays])
    r_max = scanner.params.max_range_m
    tiled = surface_bounds(dsm)
    t0 = time.perf_counter()
    tiled = surface_bounds(dsm)
    t_bounds = time.perf_counter() - t0
    top_only = surface_bounds(dsm, tile_cells=1)
    plain = dataclasses.replace(top_only, top=np.inf)  # no bound: start at the origin
    h_top = tiled.top

    # Warm-up: JIT (or load the cache) before timing.
    cast_rays(dsm, grid, rays[0][0], rays[0][1], r_max, outside_height=ground)
    if args.against_open3d:
        print(f"scene: {label}; dsm {dsm.shape} at {grid.resolution} m, tallest {h_top:.1f} m")
        print(f"{n_scans * scanner.n_rays:,} rays = {n_scans} scans at {z} m")
        against_open3d(
            dsm,
            grid,
            ground,
            rays,
            r_max,
            tiled,
            heightfield=args.heightfield,
            repeat=args.repeat,
            wall=args.wall,
        )
        return

    def per_scan(bounds) -> float:
        t0 = time.perf_counter()
        for o, d in rays:
            cast_rays(dsm, grid, o, d, r_max, outside_height=ground, bounds=bounds)
        return time.perf_counter() - t0

    def one_batch(bounds, parallel: bool = False) -> float:
        t0 = time.perf_counter()
        cast_rays(
            dsm, grid, big_o, big_d, r_max,
            outside_height=ground, bounds=bounds, parallel=parallel,
        )  # fmt: skip
        return time.perf_counter() - t0

    def full_scan(dsm, bounds) -> float:
        srng = np.random.default_rng(1)
        states = [State([x, y, z], yaw=h) for (x, y), h in zip(xy, yaw, strict=True)]
        t0 = time.perf_counter()
        for s in states:
            scanner.scan(dsm, grid, s, 0.0, srng, outside_height=ground, bounds=bounds)
        return time.perf_counter() - t0

    n = n_scans * scanner.n_rays
    ref = cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=plain)
    got = cast_rays(dsm, grid, big_o, big_d, r_max, outside_height=ground, bounds=tiled)
    assert np.allclose(ref, got, atol=1e-9, equal_nan=True), "tiled and plain DDA disagree"
    hits = np.isfinite(got).mean()
    rows = [
        ("per scan (1,360 rays), plain DDA", lambda: per_scan(plain)),
        ("per scan, max-height start", lambda: per_scan(top_only)),
        ("per scan, max-height + tiles", lambda: per_scan(tiled)),
        ("one batch, plain DDA", lambda: one_batch(plain)),
        ("one batch, max-height start", lambda: one_batch(top_only)),
        ("one batch, max-height + tiles", lambda: one_batch(tiled)),
        ("LaserScanner.scan, bounds passed", lambda: full_scan(dsm, tiled)),
        ("LaserScanner.scan, read-only dsm", lambda: full_scan(read_only, None)),
        ("LaserScanner.scan, writable dsm", lambda: full_scan(dsm, None)),
    ]
    if args.parallel:
        one_batch(tiled, parallel=True)  # JIT the parallel kernel
        rows.append(("one batch, tiles, parallel, 2 threads", lambda: one_batch(tiled, True)))

    print(f"scene: {label}; dsm {dsm.shape} at {grid.resolution} m, tallest {h_top:.1f} m")
    print(f"{n:,} rays = {n_scans} scans at {paper.MAPPING_ALTITUDE_M} m, {hits:.1%} return")
    print(f"surface_bounds(dsm): {t_bounds * 1e3:.2f} ms (once per DSM)")
    print(f"{'method':<36} {'M rays/s':>9} {'us/scan':>8}")
    for name, fn in rows:
        best = min(fn() for _ in range(args.repeat))
        print(f"{name:<36} {n / best / 1e6:9.2f} {best / n_scans * 1e6:8.1f}")


if __name__ == "__main__":
    main()
