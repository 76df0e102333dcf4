"""The simulated feature detector: visibility, occlusion, caps, noise and outliers."""

from __future__ import annotations

import math
from dataclasses import fields

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.features import FeatureDetector, FeatureParams
from swarmsearch.sensors.readings import CameraFrame
from swarmsearch.vehicles.state import State
from swarmsearch.world import build_world, load_scenario
from swarmsearch.world.landmarks import generate_landmarks

CLEAN = FeatureParams(miss_probability=0.0, outlier_share=0.0, max_features=10_000, buckets=(1, 1))


@pytest.fixture(scope="module")
def village():
    world = build_world(load_scenario("tiny"))
    lm = generate_landmarks(world, rng=np.random.default_rng(5))
    return world, lm


def test_a_wall_hides_what_is_behind_it(ground_points):
    grid = GridSpec((-50.0, -100.0), 0.5, (400, 600))
    dsm = np.zeros(grid.shape)
    rows, cols = np.meshgrid(np.arange(400), np.arange(600), indexing="ij")
    x = grid.cell_to_world(rows, cols)[..., 0]
    dsm[(x >= 40.0) & (x < 42.0)] = 30.0  # a wall 30 m tall across the view
    rng = np.random.default_rng(0)
    front = ground_points(rng, 400, lo=(8.0, -30.0), hi=(38.0, 30.0))
    behind = ground_points(rng, 400, lo=(44.0, -60.0), hi=(120.0, 60.0))
    face = np.column_stack([np.full(50, 40.0), rng.uniform(-10, 10, 50), rng.uniform(1, 25, 50)])
    pts = np.vstack([front, behind, face])
    det = FeatureDetector(pts, params=CLEAN, rng=np.random.default_rng(1))
    for yaw in (-0.3, 0.0, 0.3):
        d = det.detect(dsm, grid, State(position=[0.0, 0.0, 20.0], yaw=yaw), 0.0, rng)
        got = set(d.landmark.tolist())
        assert got, "the ground in front must be seen"
        assert not got & set(range(400, 800)), "a landmark behind the wall was reported"
        assert got & set(range(800, 850)), "the wall's own face is visible"


def _segment_clear(world, origin, target, tol):
    d = float(np.linalg.norm(target - origin))
    ts = np.arange(0.0, max(d - tol - 0.3, 0.0), 0.1)
    p = origin + np.outer(ts / d, target - origin)
    return bool(np.all(p[:, 2] > world.surface_height(p[:, :2])))


@settings(max_examples=12, deadline=None)
@given(
    x=st.floats(-60.0, 120.0),
    y=st.floats(-60.0, 120.0),
    yaw=st.floats(-math.pi, math.pi),
    z=st.floats(8.0, 30.0),
    pitch=st.floats(-0.15, 0.15),
)
def test_occluded_landmarks_are_never_reported(village, x, y, yaw, z, pitch):
    world, lm = village
    p = FeatureParams(miss_probability=0.0, outlier_share=0.0)
    det = FeatureDetector(lm.positions, params=p, rng=np.random.default_rng(2))
    state = State(position=[x, y, z], yaw=yaw, pitch=pitch)
    d = det.detect(world.dsm, world.grid, state, 0.0, np.random.default_rng(3))
    _, r = det.camera.pose(state)
    for k in d.landmark[:60]:
        assert _segment_clear(world, r, lm.positions[k], p.occlusion_tolerance_m)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), yaw=st.floats(-math.pi, math.pi))
def test_the_detector_never_reports_a_landmark_behind_the_camera(
    flat_grid, seed, yaw, ground_points
):
    dsm, grid = flat_grid
    rng = np.random.default_rng(seed)
    pts = np.vstack(
        [ground_points(rng, 3000), rng.uniform(-90, 90, (500, 3)) + np.array([0, 0, 40])]
    )
    det = FeatureDetector(pts, params=CLEAN, rng=rng)
    state = State(position=[0.0, 0.0, 20.0], yaw=yaw, pitch=float(rng.uniform(-0.3, 0.3)))
    d = det.detect(dsm, grid, state, 0.0, rng)
    R, r = det.camera.pose(state)
    depth = (pts[d.landmark] - r) @ R[:, 2]
    assert np.all(depth > det.params.min_depth_m)


def test_caps_misses_noise_and_outliers_have_their_sizes(flat_grid, ground_points):
    dsm, grid = flat_grid
    rng = np.random.default_rng(7)
    pts = ground_points(rng, 20_000)
    params = FeatureParams(max_features=96, buckets=(4, 3), outlier_share=0.2,
                           wrong_descriptor_share=0.5, miss_probability=0.1)  # fmt: skip
    det = FeatureDetector(pts, params=params, rng=np.random.default_rng(8))
    n_out = n = 0
    wrong = new = 0
    errors = []
    for k in range(30):
        state = State(position=[-60.0 + 2.0 * k, 0.0, 22.86], yaw=0.1)
        d = det.detect(dsm, grid, state, 0.05 * k, rng)
        f = d.frame
        assert f.n_detections <= 96
        bu = (f.pixels[:, 0] * 4 / 1360).astype(int)
        bv = (f.pixels[:, 1] * 3 / 1024).astype(int)
        # Per bucket (by the true pixel; noise may cross a border by a pixel or two).
        tb = (d.true_pixels[:, 0] * 4 / 1360).astype(int) + 4 * (
            d.true_pixels[:, 1] * 3 / 1024
        ).astype(int)
        assert np.bincount(tb, minlength=12).max() <= params.per_bucket
        assert np.all((bu >= 0) & (bu < 4) & (bv >= 0) & (bv < 3))
        true_codes = det.codes[d.landmark]
        assert np.array_equal(f.descriptors[~d.outlier], true_codes[~d.outlier])
        out_codes = f.descriptors[d.outlier]
        assert np.all(out_codes != true_codes[d.outlier])
        wrong += int(np.isin(out_codes, det.codes).sum())
        new += int((out_codes >= 2**62).sum())
        n_out += int(d.outlier.sum())
        n += f.n_detections
        errors.append(f.pixels - d.true_pixels)
    assert wrong + new == n_out
    assert abs(n_out / n - 0.2) < 0.04
    assert abs(wrong / n_out - 0.5) < 0.1
    e = np.vstack(errors)
    assert np.std(e) == pytest.approx(det.camera.params.pixel_sigma_px, rel=0.1)
    assert abs(np.mean(e)) < 0.1


def test_the_strongest_visible_landmarks_are_kept_frame_after_frame(flat_grid, ground_points):
    dsm, grid = flat_grid
    rng = np.random.default_rng(2)
    pts = ground_points(rng, 20_000)
    params = FeatureParams(max_features=48, miss_probability=0.0, outlier_share=0.0)
    det = FeatureDetector(pts, params=params, rng=np.random.default_rng(3))
    a = det.detect(dsm, grid, State(position=[0.0, 0.0, 22.86]), 0.0, rng)
    b = det.detect(dsm, grid, State(position=[0.3, 0.0, 22.86]), 0.05, rng)
    shared = np.intersect1d(a.landmark, b.landmark).size
    assert shared >= 0.8 * min(len(a.landmark), len(b.landmark))
    # Each bucket's detections are the strongest of its candidates.
    cam = det.camera
    idx, uv, _ = cam.project(pts, State(position=[0.0, 0.0, 22.86]), min_depth_m=1.0,
                             max_range_m=params.max_range_m)  # fmt: skip
    bucket = (uv[:, 1] * 6 / 1024).astype(int) * 8 + (uv[:, 0] * 8 / 1360).astype(int)
    for bk in range(48):
        members = idx[bucket == bk]
        if len(members) == 0:
            continue
        strongest = members[np.argsort(-det.strength[members])][: params.per_bucket]
        got = set(a.landmark.tolist()) & set(members.tolist())
        assert got == set(strongest.tolist())


def test_same_seeds_same_frames(village):
    world, lm = village
    out = []
    for _ in range(2):
        det = FeatureDetector(lm.positions, rng=np.random.default_rng(11))
        rng = np.random.default_rng(12)
        d = det.detect(world.dsm, world.grid, State(position=[-20.0, 30.0, 22.86]), 0.0, rng)
        out.append(d)
    assert np.array_equal(out[0].frame.pixels, out[1].frame.pixels)
    assert np.array_equal(out[0].frame.descriptors, out[1].frame.descriptors)


def test_the_frame_carries_no_truth():
    names = {f.name for f in fields(CameraFrame)}
    assert names == {
        "t", "pixels", "descriptors", "fx", "fy", "cx", "cy", "width_px", "height_px",
        "R_body_camera", "origin_body", "pixel_sigma",
    }  # fmt: skip


def test_empty_scenes_and_bad_input(flat_grid):
    dsm, grid = flat_grid
    det = FeatureDetector(np.zeros((0, 3)), rng=np.random.default_rng(0))
    d = det.detect(dsm, grid, State(position=[0.0, 0.0, 20.0]), 0.0, np.random.default_rng(1))
    assert d.frame.n_detections == 0 and d.frame.pixels.shape == (0, 2)
    with pytest.raises(ValueError, match="landmarks"):
        FeatureDetector(np.zeros((3, 2)), rng=np.random.default_rng(0))
    with pytest.raises(ValueError, match="landmarks"):
        FeatureDetector([[0.0, 0.0, np.nan]], rng=np.random.default_rng(0))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"max_range_m": 0.0}, "max_range_m"),
        ({"min_depth_m": 200.0}, "min_depth_m"),
        ({"miss_probability": 1.0}, "miss_probability"),
        ({"outlier_share": 1.5}, "outlier_share"),
        ({"max_features": 0}, "max_features"),
        ({"buckets": (0, 2)}, "buckets"),
        ({"occlusion_tolerance_m": -1.0}, "occlusion_tolerance_m"),
    ],
)
def test_bad_parameters_are_refused(kwargs, name):
    with pytest.raises(ParameterError, match=rf"^FeatureParams\.{name}: expected "):
        FeatureParams(**kwargs)


def test_a_camera_underground_sees_nothing(flat_grid, ground_points):
    dsm, grid = flat_grid
    pts = ground_points(np.random.default_rng(0), 500)
    det = FeatureDetector(pts, Camera(), CLEAN, rng=np.random.default_rng(1))
    d = det.detect(
        dsm + 50.0, grid, State(position=[0.0, 0.0, 20.0]), 0.0, np.random.default_rng(2)
    )
    assert d.frame.n_detections == 0


def test_a_camera_looking_above_every_landmark_sees_none(flat_grid, ground_points):
    dsm, grid = flat_grid
    pts = ground_points(np.random.default_rng(0), 500)
    det = FeatureDetector(pts, Camera(), CLEAN, rng=np.random.default_rng(1))
    # Pitched 80 deg nose up: the whole view pyramid climbs away from the ground.
    state = State(position=[0.0, 0.0, 20.0], pitch=-1.4)
    d = det.detect(dsm, grid, state, 0.0, np.random.default_rng(2))
    assert d.frame.n_detections == 0 and d.visible == 0
