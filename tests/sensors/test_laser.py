"""The LD-MRS-like scanner: beam pattern, mounting, attitude, occlusion, noise."""

from __future__ import annotations

import dataclasses
import math
import pickle

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.frames import rot_y, rotation_world_body
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors import LaserParams, LaserScan, LaserScanner, cast_rays, surface_bounds
from swarmsearch.vehicles.state import State

ALT = paper.MAPPING_ALTITUDE_M
EXACT = LaserParams(range_sigma_m=0.0, range_resolution_m=0.0)  # no noise, no quantising


def flat_world(size_m: float = 300.0, res: float = 0.5):
    grid = GridSpec((-size_m / 2, -size_m / 2), res, (round(size_m / res),) * 2)
    return np.zeros(grid.shape), grid


def endpoints(scanner: LaserScanner, state: State, scan: LaserScan) -> np.ndarray:
    """World points of the returns (nan rows for no return), shape (N, 3)."""
    origin, d = scanner.world_rays(state)
    return origin + scan.ranges[:, None] * d


# --- the beam pattern -------------------------------------------------------------


def test_default_pattern_is_1360_rays_17000_per_second():
    p = LaserParams()
    assert (p.n_layers, p.n_azimuths, p.n_rays) == (4, 340, 1360)
    assert p.rays_per_second == 17_000.0
    assert p.fov_deg == 85.0 and p.scan_period_s == 0.08
    assert p.max_range_m == paper.SENSOR_RANGE_M
    s = LaserScanner(p)
    assert s.directions_body.shape == (1360, 3) and s.origin_body.shape == (3,)


@pytest.mark.parametrize(
    "params",
    [LaserParams(), LaserParams(azimuth_min_deg=-50.0, azimuth_max_deg=35.0),
     LaserParams(angular_step_deg=0.125, layers_deg=(-0.4, 0.4), mount_pitch_deg=10.0)],
    ids=["default", "datasheet-window", "2-layer"],
)  # fmt: skip
def test_beams_are_unit_forward_and_within_the_field_of_view(params):
    s = LaserScanner(params)
    d = s.directions_body
    np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, atol=1e-12)
    # Undo the mount: back in the scanner frame each beam's angles are the pattern's.
    in_sensor = d @ rot_y(math.radians(params.mount_pitch_deg))
    az = np.degrees(np.arctan2(in_sensor[:, 1], in_sensor[:, 0]))
    el = np.degrees(np.arcsin(in_sensor[:, 2]))
    half = params.angular_step_deg / 2
    assert az.min() == pytest.approx(params.azimuth_min_deg + half)
    assert az.max() == pytest.approx(params.azimuth_max_deg - half)
    np.testing.assert_allclose(np.diff(np.unique(az.round(9))), params.angular_step_deg, atol=1e-9)
    np.testing.assert_allclose(np.unique(el.round(9)), sorted(params.layers_deg), atol=1e-9)
    np.testing.assert_allclose(np.degrees(s.azimuths_rad), az, atol=1e-9)
    assert np.all(d[:, 0] > 0)  # a forward fan
    assert not d.flags.writeable and not s.origin_body.flags.writeable


def test_the_fan_is_pitched_down_by_the_mount():
    s = LaserScanner()
    centre = np.abs(s.azimuths_rad) < math.radians(0.2)
    depression = -np.degrees(np.arcsin(s.directions_body[:, 2]))
    # Centre beams look down by the mount pitch minus the layer elevation.
    np.testing.assert_allclose(
        depression[centre], 30.0 - np.degrees(s.elevations_rad[centre]), atol=0.15
    )
    # Edge beams look down less: asin(cos(az) sin(pitch)) for the scan plane.
    edge = np.abs(s.azimuths_rad) > math.radians(42.3)
    expected = np.degrees(np.arcsin(np.cos(s.azimuths_rad[edge]) * math.sin(math.radians(30.0))))
    np.testing.assert_allclose(depression[edge], expected, atol=1.3)


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("layers_deg", ()),
        ("layers_deg", (0.0, 95.0)),
        ("azimuth_min_deg", 50.0),
        ("azimuth_max_deg", 100.0),
        ("azimuth_min_deg", -80.0),  # 122.5 deg: wider than the LD-MRS's 110
        ("angular_step_deg", 0.0),
        ("angular_step_deg", -0.25),
        ("angular_step_deg", 0.3),  # does not divide 85 deg
        ("scan_rate_hz", 0.0),
        ("scan_rate_hz", math.nan),
        ("max_range_m", -1.0),
        ("max_range_m", math.inf),
        ("range_sigma_m", -0.1),
        ("range_resolution_m", -0.04),
        ("mount_offset_m", (1.0, 0.0)),
        ("mount_offset_m", (1.0, 0.0, math.nan)),
        ("mount_pitch_deg", 90.0),
    ],
)
def test_impossible_parameters_raise_a_parameter_error_naming_them(field, value):
    with pytest.raises(ParameterError, match=rf"^LaserParams\.([a-z_]+, )?{field}\b") as err:
        LaserParams(**{field: value})
    assert ": expected " in str(err.value) and ", got " in str(err.value)


def test_params_are_frozen_and_normalised():
    p = LaserParams(layers_deg=[0, 1], mount_offset_m=[1, 0, 0])
    assert p.layers_deg == (0.0, 1.0) and p.mount_offset_m == (1.0, 0.0, 0.0)
    with pytest.raises(dataclasses.FrozenInstanceError):
        p.max_range_m = 10.0  # type: ignore[misc]


# --- ground footprint -------------------------------------------------------------


def test_ground_footprint_at_the_mapping_altitude():
    near, far, width = LaserScanner().ground_footprint(ALT)
    assert near == pytest.approx(38.14, abs=0.01)
    assert far == pytest.approx(43.12, abs=0.01)
    assert width == pytest.approx(81.0, abs=0.01)


def test_default_mount_pitch_is_near_the_widest_swath():
    widths = {
        p: LaserScanner(LaserParams(mount_pitch_deg=p)).ground_footprint(ALT)[2]
        for p in np.arange(20.0, 40.01, 0.5)
    }
    best = max(widths.values())
    assert widths[30.0] >= 0.98 * best
    assert widths[22.0] < 0.6 * best and widths[35.0] < 0.95 * best
    # The closed form for the scan plane's edge beams meeting the ground at max range.
    h = ALT - 0.3
    assert math.degrees(math.asin(h / (paper.SENSOR_RANGE_M * math.cos(math.radians(42.375))))) == (
        pytest.approx(30.1, abs=0.1)
    )


def test_ground_footprint_matches_a_scan_of_flat_ground():
    s = LaserScanner(EXACT)
    dsm, grid = flat_world()
    state = State([0.0, 0.0, ALT])
    scan = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0))
    pts = endpoints(s, state, scan)[scan.hit]
    near, far, width = s.ground_footprint(ALT)
    assert pts[:, 0].min() == pytest.approx(near, abs=1e-9)
    assert pts[:, 0].max() == pytest.approx(far, abs=1e-9)
    assert np.ptp(pts[:, 1]) == pytest.approx(width, abs=1e-9)


def test_ground_footprint_degenerate_altitudes():
    s = LaserScanner()
    assert s.ground_footprint(200.0)[0] != s.ground_footprint(200.0)[0]  # nan: nothing reaches
    assert s.ground_footprint(200.0)[2] == 0.0
    assert s.ground_footprint(1.0)[2] < s.ground_footprint(ALT)[2]
    for bad in (0.3, -5.0, math.nan):
        with pytest.raises(ValueError, match="altitude_m"):
            s.ground_footprint(bad)


# --- scanning ---------------------------------------------------------------------


def test_level_flight_over_flat_ground_sees_the_ground_ahead():
    s = LaserScanner()
    dsm, grid = flat_world()
    state = State([10.0, -5.0, ALT], yaw=0.3)
    scan = s.scan(dsm, grid, state, 1.5, np.random.default_rng(1))
    assert isinstance(scan, LaserScan) and scan.t == 1.5
    assert scan.hit.mean() >= 0.9
    r = scan.ranges[scan.hit]
    assert np.all((r >= 0) & (r <= s.params.max_range_m))
    pts = endpoints(s, state, scan)[scan.hit]
    assert np.all(np.abs(pts[:, 2]) < 4 * 0.1 + 0.02)  # on the ground, within the noise
    ahead = (pts[:, :2] - state.position[:2]) @ [math.cos(0.3), math.sin(0.3)]
    assert np.all(ahead > 30.0)


def test_nose_up_flare_lifts_the_fan_off_the_ground():
    s = LaserScanner()
    dsm, grid = flat_world()
    flare = State([0.0, 0.0, ALT], pitch=math.radians(-9.0))  # FLU: negative pitch = nose up
    scan = s.scan(dsm, grid, flare, 0.0, np.random.default_rng(0))
    assert scan.hit.mean() < 0.15
    level = s.scan(dsm, grid, State([0.0, 0.0, ALT]), 0.0, np.random.default_rng(0))
    assert level.hit.mean() > 0.95


def test_roll_tilts_the_fan_towards_the_lowered_side():
    s = LaserScanner(EXACT)
    dsm, grid = flat_world()
    state = State([0.0, 0.0, ALT], roll=math.radians(10.0))  # right side down
    scan = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0))
    right = s.azimuths_rad < 0
    assert scan.hit[right].mean() > scan.hit[~right].mean()
    assert np.nanmean(scan.ranges[right]) < np.nanmean(scan.ranges[~right])


def test_yaw_turns_the_fan():
    s = LaserScanner(EXACT)
    dsm, grid = flat_world()
    east = State([0.0, 0.0, ALT], yaw=0.0)
    north = State([0.0, 0.0, ALT], yaw=math.pi / 2)
    p_east = endpoints(s, east, s.scan(dsm, grid, east, 0.0, np.random.default_rng(0)))
    p_north = endpoints(s, north, s.scan(dsm, grid, north, 0.0, np.random.default_rng(0)))
    assert np.nanmin(p_north[:, 1]) > 30.0  # the footprint is now north of the aircraft
    # ... and is the eastward footprint turned by 90 degrees.
    turned = p_east @ rotation_world_body(0.0, 0.0, math.pi / 2).T
    np.testing.assert_allclose(p_north, turned, atol=1e-9)


def test_a_building_in_front_occludes_the_ground_behind_it():
    s = LaserScanner(EXACT)
    dsm, grid = flat_world()
    block = grid.mask_of_box((25.0, -60.0), (35.0, 60.0))
    dsm[block] = 10.0
    state = State([0.0, 0.0, ALT])
    scan = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0))
    pts = endpoints(s, state, scan)[scan.hit]
    assert scan.hit.all()
    assert pts[:, 0].max() <= 35.0 + 1e-9  # nothing seen behind the block
    on_block = pts[:, 0] >= 25.0 - 1e-9
    assert on_block.mean() > 0.9  # the beams that met the ground near 40 m now stop on it
    np.testing.assert_allclose(pts[on_block & (pts[:, 0] > 25.0 + 1e-6), 2], 10.0, atol=1e-9)
    flat = s.scan(np.zeros_like(dsm), grid, state, 0.0, np.random.default_rng(0))
    assert np.all(scan.ranges[flat.hit] <= flat.ranges[flat.hit] + 1e-9)  # nearer, never farther
    assert (~flat.hit).any()  # the roof returns beams that would miss flat ground


def test_exact_scan_equals_cast_rays_of_the_world_beams():
    s = LaserScanner(EXACT)
    dsm, grid = flat_world(120.0, 1.0)
    dsm[10:30, 60:80] = 12.0
    state = State([-5.0, 3.0, ALT], roll=0.05, pitch=0.08, yaw=-0.7)
    scan = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0), outside_height=-2.0)
    o, d = s.world_rays(state)
    ref = cast_rays(dsm, grid, o, d, s.params.max_range_m, outside_height=-2.0)
    np.testing.assert_array_equal(scan.ranges, ref)
    assert scan.directions_body is s.directions_body and scan.origin_body is s.origin_body
    assert scan.max_range == s.params.max_range_m and scan.range_sigma == 0.0


def test_noise_comes_from_the_rng_and_is_deterministic():
    s = LaserScanner()
    dsm, grid = flat_world()
    state = State([0.0, 0.0, ALT], yaw=1.0)
    a = s.scan(dsm, grid, state, 0.0, np.random.default_rng(42))
    b = s.scan(dsm, grid, state, 0.0, np.random.default_rng(42))
    c = s.scan(dsm, grid, state, 0.0, np.random.default_rng(43))
    np.testing.assert_array_equal(a.ranges, b.ranges)
    assert not np.array_equal(a.ranges[a.hit], c.ranges[c.hit])
    # Exactly one standard normal per beam is drawn, whatever the scene.
    rng = np.random.default_rng(7)
    s.scan(dsm, grid, State([0.0, 0.0, 500.0]), 0.0, rng)  # nothing in range
    ref = np.random.default_rng(7)
    ref.standard_normal(s.n_rays)
    assert rng.random() == ref.random()


def test_noise_statistics_and_quantisation():
    dsm, grid = flat_world()
    state = State([0.0, 0.0, ALT])
    truth = LaserScanner(EXACT).scan(dsm, grid, state, 0.0, np.random.default_rng(0)).ranges
    noisy = LaserScanner(dataclasses.replace(EXACT, range_sigma_m=0.1))
    err = np.concatenate(
        [
            noisy.scan(dsm, grid, state, 0.0, np.random.default_rng(k)).ranges - truth
            for k in range(5)
        ]
    )
    err = err[np.isfinite(err)]
    assert abs(err.mean()) < 0.01 and err.std() == pytest.approx(0.1, rel=0.05)
    q = LaserScanner().scan(dsm, grid, state, 0.0, np.random.default_rng(0)).ranges
    q = q[np.isfinite(q)]
    np.testing.assert_allclose(q / 0.04, np.round(q / 0.04), atol=1e-9)


def test_ranges_stay_within_the_device_span():
    # Centre beams hit just inside max range; noise must not report beyond it.
    p = dataclasses.replace(LaserParams(), range_sigma_m=1.0, mount_pitch_deg=22.0)
    s = LaserScanner(p)
    dsm, grid = flat_world()
    scan = s.scan(dsm, grid, State([0.0, 0.0, ALT]), 0.0, np.random.default_rng(3))
    assert scan.hit.any()
    assert np.nanmax(scan.ranges) <= p.max_range_m


def test_origin_inside_a_building_reports_zero_range():
    dsm, grid = flat_world(60.0, 1.0)
    dsm[:] = 50.0
    state = State([0.0, 0.0, ALT])
    exact = LaserScanner(EXACT).scan(dsm, grid, state, 0.0, np.random.default_rng(0))
    np.testing.assert_array_equal(exact.ranges, 0.0)
    noisy = LaserScanner(dataclasses.replace(EXACT, range_sigma_m=0.5))
    r = noisy.scan(dsm, grid, state, 0.0, np.random.default_rng(0)).ranges
    assert np.all((r >= 0.0) & (r < 5 * 0.5)) and (r == 0.0).mean() > 0.3  # clipped at 0


def test_read_only_dsm_bounds_are_cached_and_writable_ones_are_not():
    s = LaserScanner()
    dsm, grid = flat_world(100.0, 0.5)
    dsm[50:60, 120:140] = 8.0
    state = State([0.0, 0.0, ALT])
    writable = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0))
    assert s._bounds_cache is None
    frozen = dsm.copy()
    frozen.setflags(write=False)
    cached = s.scan(frozen, grid, state, 0.0, np.random.default_rng(0))
    first = s._bounds_cache[1]
    again = s.scan(frozen, grid, state, 0.0, np.random.default_rng(0))
    assert s._bounds_cache[1] is first
    explicit = s.scan(dsm, grid, state, 0.0, np.random.default_rng(0), bounds=surface_bounds(dsm))
    for scan in (cached, again, explicit):
        np.testing.assert_array_equal(scan.ranges, writable.ranges)
    assert pickle.loads(pickle.dumps(s))._bounds_cache is None
