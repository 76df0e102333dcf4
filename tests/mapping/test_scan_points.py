"""scan_to_world and insert_scan: geometry with the estimate, variance model, map updates."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.frames import rot_y
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping import (
    EvidenceGrid,
    HeightMap,
    LaserHeightModel,
    insert_scan,
    scan_to_world,
)
from swarmsearch.mapping.scan_points import surface_points
from swarmsearch.sensors.readings import LaserScan
from swarmsearch.vehicles.state import State

ALT = paper.MAPPING_ALTITUDE_M
MOUNT_PITCH = math.asin(ALT / 60.0)  # nose-mounted fan meeting the ground near 60 m


def fan(n_az: int = 41) -> np.ndarray:
    """Body-frame unit directions: 4 LD-MRS layers x n_az azimuths, mount pitched down."""
    el, az = np.meshgrid(np.radians([-1.2, -0.4, 0.4, 1.2]), np.radians(np.linspace(35, -50, n_az)))
    d = np.stack([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)], -1).reshape(-1, 3)
    return d @ rot_y(MOUNT_PITCH).T


def ground_ranges(est: State, dirs_body: np.ndarray, origin_body: np.ndarray, ground_z: float):
    """True ranges to a flat ground plane, computed independently of scan_to_world."""
    R = est.R_world_body
    o = est.position + R @ origin_body
    u = dirs_body @ R.T
    with np.errstate(divide="ignore"):
        r = (ground_z - o[2]) / u[:, 2]
    return np.where((u[:, 2] < 0) & (r <= 60.0), r, np.nan)


@pytest.mark.parametrize(
    "roll, pitch, yaw, height",
    [
        (0.0, 0.0, 0.0, ALT),  # level
        (0.0, math.radians(8.8), 0.3, ALT),  # accelerating: nose down
        # Braking: nose up, the fan rises; from lower down it still meets the ground.
        (0.0, math.radians(-8.8), -2.0, 12.0),
        (math.radians(5.0), math.radians(3.0), 1.0, ALT),
    ],
)
def test_ground_returns_land_on_the_ground(
    roll: float, pitch: float, yaw: float, height: float
) -> None:
    est = State(position=[50.0, -20.0, 5.0 + height], roll=roll, pitch=pitch, yaw=yaw)
    dirs = fan()
    origin_body = np.array([1.2, 0.0, -0.3])  # on the nose, below the hub
    ranges = ground_ranges(est, dirs, origin_body, ground_z=5.0)
    assert np.isfinite(ranges).sum() > 20
    scan = LaserScan(2.0, ranges, dirs, origin_body, 60.0, 0.1)
    sp = scan_to_world(scan, est)
    assert np.array_equal(sp.hit, np.isfinite(ranges))
    np.testing.assert_allclose(sp.points[:, 2], 5.0, atol=1e-9)
    # The sensor sits at the nose, and returns lie within range of it.
    np.testing.assert_allclose(sp.origin, est.position + est.R_world_body @ origin_body)
    np.testing.assert_allclose(np.linalg.norm(sp.points - sp.origin, axis=1), ranges[sp.hit])
    # Returns lie ahead of the aircraft (the fan looks forward).
    heading = np.array([math.cos(yaw), math.sin(yaw)])
    assert np.all((sp.points[:, :2] - est.position[:2]) @ heading > 0)
    # No-returns sit at maximum range along their beams.
    miss = ~sp.hit
    np.testing.assert_allclose(np.linalg.norm(sp.endpoints[miss] - sp.origin, axis=1), 60.0)
    assert np.all(np.isinf(sp.variance[miss]))


def test_nose_up_pitch_loses_the_ground() -> None:
    # REFERENCE.md: a hard flare lifts the fan off the ground.
    dirs = fan()
    level = State(position=[0.0, 0.0, ALT])
    flare = State(position=[0.0, 0.0, ALT], pitch=-math.radians(10.0))
    n_level = np.isfinite(ground_ranges(level, dirs, np.zeros(3), 0.0)).sum()
    n_flare = np.isfinite(ground_ranges(flare, dirs, np.zeros(3), 0.0)).sum()
    assert n_flare < n_level


def test_variance_model_terms() -> None:
    m = LaserHeightModel(angular_sigma_rad=0.01, surface_sigma_m=0.2)
    dirs = np.array([[0.0, 0.0, -1.0], [1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    scan = LaserScan(0.0, np.array([10.0, 10.0, 40.0]), dirs, np.zeros(3), 60.0, 0.05)
    sp = scan_to_world(scan, State(position=[0.0, 0.0, 30.0]), model=m)
    # Straight down: range noise only (plus the cell term). Horizontal: pointing error x range.
    assert sp.variance[0] == pytest.approx(0.05**2 + 0.2**2)
    assert sp.variance[1] == pytest.approx((10 * 0.01) ** 2 + 0.2**2)
    assert sp.variance[2] == pytest.approx((40 * 0.01) ** 2 + 0.2**2)


def test_default_model_makes_one_far_return_observed() -> None:
    # A single return at full range is enough to mark its cell observed.
    dirs = fan()
    est = State(position=[0.0, 0.0, ALT])
    ranges = ground_ranges(est, dirs, np.zeros(3), 0.0)
    sp = scan_to_world(LaserScan(0.0, ranges, dirs, np.zeros(3), 60.0, 0.1), est)
    s2_ref = paper.THRESHOLD_HEIGHT_M**2 / 9
    assert np.all(sp.point_variance < s2_ref)


@pytest.mark.parametrize(
    "field, value", [("angular_sigma_rad", -0.1), ("surface_sigma_m", math.nan)]
)
def test_model_rejects_impossible_values(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"^LaserHeightModel\.{field}: expected a non-neg"):
        LaserHeightModel(**{field: value})


@pytest.mark.parametrize(
    "ranges, dirs, match",
    [
        (np.array([1.0, 2.0]), np.tile([1.0, 0.0, 0.0], (3, 1)), "directions_body"),
        (np.array([1.0]), np.zeros((1, 3)), "directions_body"),
        (np.array([-1.0]), np.array([[1.0, 0.0, 0.0]]), "ranges"),
    ],
)
def test_scan_to_world_rejects_bad_scans(ranges, dirs, match: str) -> None:
    scan = LaserScan(0.0, ranges, dirs, np.zeros(3), 60.0, 0.1)
    with pytest.raises(ValueError, match=match):
        scan_to_world(scan, State(position=[0.0, 0.0, 10.0]))


def test_empty_scan() -> None:
    scan = LaserScan(0.0, np.empty(0), np.empty((0, 3)), np.zeros(3), 60.0, 0.1)
    sp = scan_to_world(scan, State(position=[0.0, 0.0, 10.0]))
    assert sp.endpoints.shape == (0, 3) and sp.hit.shape == (0,)
    hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    assert insert_scan(hm, None, scan, State(position=[0.0, 0.0, 10.0])).size == 0


def test_insert_scan_updates_both_maps() -> None:
    grid = GridSpec.covering((-10.0, -40.0), (80.0, 40.0), paper.MAP_RESOLUTION_M)
    hm = HeightMap(grid)
    eg = EvidenceGrid(grid, z_min=0.0)
    est = State(position=[0.0, 0.0, ALT])
    dirs = fan()
    ranges = ground_ranges(est, dirs, np.zeros(3), 0.0)
    ranges[:3] = np.nan  # a few beams return nothing
    scan = LaserScan(1.5, ranges, dirs, np.zeros(3), 60.0, 0.1)
    changed = insert_scan(hm, eg, scan, est)
    sp = scan_to_world(scan, est)
    binned = surface_points(sp, scan.range_sigma)
    # binned two range sigmas further along each beam, at the measured height
    shift = np.hypot(*(binned[:, :2] - sp.points[:, :2]).T)
    np.testing.assert_allclose(shift, 0.2, atol=1e-9)
    np.testing.assert_array_equal(binned[:, 2], sp.points[:, 2])
    rows, cols = grid.world_to_cell(binned[:, :2])
    assert np.array_equal(changed, np.unique(rows * grid.cols + cols))
    assert np.all(hm.time.ravel()[changed] == 1.5)
    np.testing.assert_allclose(hm.height.ravel()[changed], 0.0, atol=1e-9)
    # The evidence grid's occupied tops sit on the ground's voxel; the air above is free.
    tops = eg.occupied_top()
    assert np.isfinite(tops).sum() > 0
    assert np.all(tops[np.isfinite(tops)] == pytest.approx(eg.z_bottom + 2 * eg.z_resolution))
    assert eg.is_free(est.position + np.array([5.0, 0.0, -2.0]))
    # Either map may be left out.
    hm2 = HeightMap(grid)
    assert np.array_equal(insert_scan(hm2, None, scan, est), changed)
    eg2 = EvidenceGrid(grid, z_min=0.0)
    assert insert_scan(None, eg2, scan, est).size == 0
    assert np.array_equal(eg2.logodds, eg.logodds)


def test_mapping_never_imports_the_truth() -> None:
    code = (
        "import sys, swarmsearch.mapping\n"
        "bad = [m for m in sys.modules if m.startswith(('swarmsearch.world', 'swarmsearch.sim',"
        " 'swarmsearch.agent'))]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)


def test_a_wall_return_is_binned_on_the_wall_side_of_a_cell_boundary():
    # A wall face on the boundary between two map cells; the beam comes from
    # the west and its return, with range noise, lies 5 cm short of the wall. Binned
    # where it was measured it would put a 7 m "roof" in the open cell west of the
    # wall; binned two sigma further along the beam it lands in the wall's own cell.
    import numpy as np

    from swarmsearch.geometry.grid import GridSpec
    from swarmsearch.mapping.height_map import HeightMap
    from swarmsearch.mapping.scan_points import insert_scan
    from swarmsearch.sensors.readings import LaserScan
    from swarmsearch.vehicles.state import State

    hm = HeightMap(GridSpec((0.0, 0.0), 3.048, (10, 20)))
    origin = np.array([0.0, 1.5, 20.0])
    wall_point = np.array([30.43, 1.5, 7.0])  # the wall face is at x = 10 cells = 30.48 m
    d = wall_point - origin
    r = float(np.linalg.norm(d))
    scan = LaserScan(0.0, np.array([r]), (d / r)[None, :], np.zeros(3), 60.0, 0.1)
    changed = insert_scan(hm, None, scan, State(position=origin))
    _, col = np.unravel_index(changed, hm.grid.shape)
    assert list(col) == [10]  # the wall's cell, not the open one in front of it
    assert hm.height[0, 10] == pytest.approx(7.0, abs=1e-6)
    assert np.isnan(hm.height[0, 9])
