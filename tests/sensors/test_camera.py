"""The pinhole camera: parameters, mount, projection and back-projection."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.sensors.camera import R_BODY_OPTICAL, Camera, CameraParams, project_points
from swarmsearch.vehicles.state import State


def test_defaults_follow_the_gc1380h_and_a_60_degree_lens():
    p = CameraParams()
    assert (p.width_px, p.height_px, p.frame_rate_hz) == (1360, 1024, 20.0)
    assert p.fx == pytest.approx(680 / math.tan(math.radians(30)))
    assert p.fy == p.fx
    assert (p.cx, p.cy) == (680.0, 512.0)
    assert p.vfov_deg == pytest.approx(2 * math.degrees(math.atan(512 / p.fx)))


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"width_px": 1}, "width_px"),
        ({"height_px": 2.5}, "height_px"),
        ({"hfov_deg": 0.0}, "hfov_deg"),
        ({"hfov_deg": 150.0}, "hfov_deg"),
        ({"frame_rate_hz": 0.0}, "frame_rate_hz"),
        ({"pixel_sigma_px": -1.0}, "pixel_sigma_px"),
        ({"pixel_sigma_px": math.nan}, "pixel_sigma_px"),
        ({"mount_offset_m": (0.0, 1.0)}, "mount_offset_m"),
        ({"mount_pitch_deg": 75.0}, "mount_pitch_deg"),
        ({"mount_pitch_deg": -5.0}, "mount_pitch_deg"),
    ],
)
def test_bad_parameters_are_refused_with_their_name(kwargs, name):
    with pytest.raises(ParameterError, match=rf"^CameraParams\.{name}: expected "):
        CameraParams(**kwargs)


def test_the_optical_frame_mapping_is_a_rotation():
    assert np.allclose(R_BODY_OPTICAL @ R_BODY_OPTICAL.T, np.eye(3))
    assert np.linalg.det(R_BODY_OPTICAL) == pytest.approx(1.0)


@pytest.mark.parametrize("mount", [0.0, 20.0, 35.0, 60.0])
@pytest.mark.parametrize("pitch_deg", [-8.0, 0.0, 8.0])
def test_the_optical_axis_looks_down_by_mount_plus_body_pitch(mount, pitch_deg):
    cam = Camera(CameraParams(mount_pitch_deg=mount))
    yaw = 0.7
    R, _ = cam.pose(State(position=[0, 0, 20.0], yaw=yaw, pitch=math.radians(pitch_deg)))
    axis = R[:, 2]
    assert math.degrees(math.asin(-axis[2])) == pytest.approx(mount + pitch_deg, abs=1e-9)
    assert math.atan2(axis[1], axis[0]) == pytest.approx(yaw, abs=1e-9)
    # Image x (right) is horizontal and to the right of the heading.
    right = R[:, 0]
    assert right[2] == pytest.approx(0.0, abs=1e-12)
    assert np.cross(axis, right)[2] < 0


def test_projection_matches_the_pinhole_formula():
    cam = Camera(CameraParams(mount_pitch_deg=0.0, mount_offset_m=(0.0, 0.0, 0.0)))
    p = cam.params
    state = State(position=[0.0, 0.0, 10.0])
    # 40 m ahead, 3 m to the left, 2 m down: optical (X, Y, Z) = (-3, 2, 40).
    idx, uv, dist = cam.project([[40.0, 3.0, 8.0]], state)
    assert idx.tolist() == [0]
    assert uv[0] == pytest.approx([p.cx + p.fx * -3 / 40, p.cy + p.fy * 2 / 40])
    assert dist[0] == pytest.approx(math.sqrt(40**2 + 3**2 + 2**2))


@settings(max_examples=60, deadline=None)
@given(
    roll=st.floats(-0.3, 0.3),
    pitch=st.floats(-0.3, 0.3),
    yaw=st.floats(-math.pi, math.pi),
    u=st.floats(0.01, 1359.9),
    v=st.floats(0.01, 1023.9),
    depth=st.floats(2.0, 300.0),
)
def test_back_projected_pixels_project_back_to_themselves(roll, pitch, yaw, u, v, depth):
    cam = Camera()
    state = State(position=[3.0, -4.0, 22.86], roll=roll, pitch=pitch, yaw=yaw)
    ray = cam.pixel_rays([[u, v]], state)[0]
    _, centre = cam.pose(state)
    idx, uv, _ = cam.project([centre + depth * ray], state)
    assert idx.tolist() == [0]
    assert uv[0] == pytest.approx([u, v], abs=1e-6)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31 - 1), yaw=st.floats(-math.pi, math.pi))
def test_the_camera_never_sees_behind_itself(seed, yaw):
    rng = np.random.default_rng(seed)
    cam = Camera()
    state = State(position=[0.0, 0.0, 20.0], yaw=yaw, pitch=float(rng.uniform(-0.3, 0.3)))
    pts = rng.uniform(-200, 200, size=(2000, 3))
    idx, _, _ = cam.project(pts, state, min_depth_m=0.5)
    R, r = cam.pose(state)
    z_optical = (pts - r) @ R[:, 2]
    assert np.all(z_optical[idx] > 0.5)
    # And every point in front and inside the frame is reported.
    p = cam.params
    front = z_optical > 0.5
    h = (pts - r) @ R
    with np.errstate(divide="ignore", invalid="ignore"):
        u = p.cx + p.fx * h[:, 0] / h[:, 2]
        v = p.cy + p.fy * h[:, 1] / h[:, 2]
    inside = front & (u >= 0) & (u < p.width_px) & (v >= 0) & (v < p.height_px)
    assert set(idx.tolist()) == set(np.flatnonzero(inside).tolist())


def test_range_and_depth_limits_apply():
    cam = Camera(CameraParams(mount_pitch_deg=0.0, mount_offset_m=(0.0, 0.0, 0.0)))
    state = State(position=[0.0, 0.0, 0.0])
    pts = [[0.05, 0.0, 0.0], [50.0, 0.0, 0.0], [150.0, 0.0, 0.0]]
    idx, _, _ = cam.project(pts, state, min_depth_m=0.1, max_range_m=100.0)
    assert idx.tolist() == [1]
    idx, _, _ = cam.project(np.zeros((0, 3)), state)
    assert idx.shape == (0,)
    with pytest.raises(ValueError, match="points"):
        project_points([[1.0, 2.0]], np.eye(3), np.zeros(3), cam.params)
    with pytest.raises(ValueError, match="min_depth_m"):
        cam.project(pts, state, min_depth_m=0.0)


def test_ground_distances_agree_with_the_projection():
    cam = Camera()
    near, axis, far = cam.ground_distances(paper.MAPPING_ALTITUDE_M)
    assert near < axis < far
    state = State(position=[0.0, 0.0, paper.MAPPING_ALTITUDE_M])
    _, r = cam.pose(state)
    xs = np.linspace(0.5, 200.0, 4000)
    centre_column = np.column_stack([r[0] + xs, np.zeros_like(xs), np.zeros_like(xs)])
    idx, _, _ = cam.project(centre_column, state)
    seen = r[0] + xs[idx] - r[0]
    assert seen.min() == pytest.approx(near, abs=0.1)
    assert seen.max() == pytest.approx(far, abs=0.1)
    with pytest.raises(ValueError, match="altitude"):
        cam.ground_distances(0.1)


def test_frames_carry_the_camera_model_and_check_their_inputs():
    cam = Camera()
    f = cam.frame(1.5, [[1.0, 2.0], [3.0, 4.0]], [7, 8])
    assert f.t == 1.5 and f.n_detections == 2 and f.descriptors.dtype == np.int64
    assert f.fx == cam.params.fx and f.width_px == 1360
    assert np.array_equal(f.R_body_camera, cam.R_body_camera)
    with pytest.raises(ValueError, match="descriptors"):
        cam.frame(0.0, [[1.0, 2.0]], [1, 2])


def test_the_swath_is_the_image_width_on_the_ground_at_the_axis_row():
    # Independent of Camera.swath_m's formula: cast the rays through the two edge pixels
    # of the principal row onto flat ground and measure the distance between the hits.
    cam = Camera()
    h = paper.MAPPING_ALTITUDE_M
    state = State(position=[0.0, 0.0, h])
    p = cam.params
    rays = cam.pixel_rays([[0.0, p.cy], [float(p.width_px), p.cy]], state)
    _, origin = cam.pose(state)
    hits = origin + rays * (-origin[2] / rays[:, 2])[:, None]
    assert cam.swath_m(h) == pytest.approx(np.linalg.norm(hits[0] - hits[1]), rel=1e-9)
    # the axis meets the ground at the view range, between the hits
    assert cam.view_range_m(h) == pytest.approx(hits[0, 0] - origin[0], abs=1e-6)  # from the lens
