"""The agent-side tracker: matching, gating, deletion, convergence into the maps."""

from __future__ import annotations

import numpy as np

from swarmsearch.mapping.camera_mapping import CameraMapper
from swarmsearch.mapping.camera_records import CameraMappingParams
from swarmsearch.mapping.evidence_grid import EvidenceGrid
from swarmsearch.mapping.height_map import HeightMap
from swarmsearch.sensors.camera import Camera
from swarmsearch.sensors.features import FeatureDetector, FeatureParams
from swarmsearch.vehicles.state import State

CAM = Camera()


def _state(k: int, v: float = 6.0, dt: float = 0.05) -> State:
    return State(position=[-60.0 + v * dt * k, 0.0, 22.86], velocity=[v, 0.0, 0.0])


def _frame(points, state, codes, rng, t=0.0):
    idx, uv, _ = CAM.project(points, state)
    uv = uv + rng.normal(0.0, CAM.params.pixel_sigma_px, uv.shape)
    return CAM.frame(t, uv, np.asarray(codes)[idx]), idx


def test_a_flight_over_flat_ground_maps_it_accurately(flat_grid, ground_points):
    dsm, grid = flat_grid
    rng = np.random.default_rng(0)
    pts = ground_points(rng, 6000, lo=(-70.0, -60.0), hi=(90.0, 60.0))
    det = FeatureDetector(
        pts, params=FeatureParams(outlier_share=0.1), rng=np.random.default_rng(1)
    )
    hm = HeightMap.covering((-100.0, -100.0), (100.0, 100.0))
    eg = EvidenceGrid(hm.grid, z_min=0.0)
    mapper = CameraMapper(hm, eg)
    truth_of = []
    changed_all = set()
    for k in range(120):
        s = _state(k)
        d = det.detect(dsm, grid, s, 0.05 * k, rng)
        truth_of.append(d.landmark)
        changed = mapper.insert_frame(d.frame, s)
        assert np.all(np.diff(changed) > 0)
        changed_all |= set(changed.tolist())
    st = mapper.stats()
    assert st["frames"] == 120 and st["features_converged"] > 500
    assert st["ekf_updates"] > st["features_converged"]
    conv = mapper.converged_points()
    assert len(conv) == st["features_converged"]
    truth = pts[[truth_of[f][i] for f, i in conv.source]]
    err = np.linalg.norm(conv.position - truth, axis=1)
    assert np.median(err) < 0.8
    assert np.all(np.sqrt(np.trace(conv.covariance, axis1=1, axis2=2)) <= 1.0 + 1e-9)
    e = conv.position - truth
    nees = np.einsum("ki,ki->k", e, np.linalg.solve(conv.covariance, e[..., None])[..., 0])
    assert 1.5 < nees.mean() < 6.0
    # The map: the cells the converged points fell in are known, near the ground, observed.
    rows, cols = hm.grid.world_to_cell(conv.position[:, :2])
    flat = np.unique(rows * hm.grid.cols + cols)
    assert set(flat.tolist()) <= changed_all
    assert np.all(hm.observed.ravel()[flat])
    assert np.nanmax(np.abs(hm.height)) < 3.5
    # The evidence grid: the points' voxels are more likely occupied than not.
    assert (eg.logodds > 0).sum() > 0 and (eg.logodds < 0).sum() > 0


def test_a_gross_outlier_is_rejected_by_the_gate():
    rng = np.random.default_rng(2)
    point = np.array([[30.0, 2.0, 0.0]])
    mapper = CameraMapper(None, None)
    for k in range(3):
        f, _ = _frame(point, _state(k), [77], rng, t=0.05 * k)
        mapper.insert_frame(f, _state(k))
    assert mapper.n_tracked == 1
    before = mapper._x[mapper._alive].copy()
    updates = mapper.updates
    # Its descriptor 300 px away from where the feature must be.
    f, _ = _frame(point, _state(3), [77], rng)
    bad = CAM.frame(0.15, f.pixels + np.array([300.0, -120.0]), f.descriptors)
    mapper.insert_frame(bad, _state(3))
    assert mapper.outliers_rejected == 1
    assert mapper.updates == updates
    assert np.array_equal(mapper._x[mapper._alive], before)
    # The true detection next frame is matched again.
    f, _ = _frame(point, _state(4), [77], rng)
    mapper.insert_frame(f, _state(4))
    assert mapper.updates == updates + 1 and mapper.outliers_rejected == 1


def test_a_feature_that_keeps_failing_is_deleted():
    rng = np.random.default_rng(3)
    point = np.array([[40.0, 0.0, 0.0]])
    p = CameraMappingParams(max_consecutive_misses=4)
    mapper = CameraMapper(None, None, p)
    for k in range(2):
        f, _ = _frame(point, _state(k), [5], rng)
        mapper.insert_frame(f, _state(k))
    assert mapper.n_tracked == 1
    empty = CAM.frame(0.0, np.zeros((0, 2)), np.zeros(0, np.int64))
    for k in range(2, 5):
        mapper.insert_frame(empty, _state(k))
        assert mapper.n_tracked == 1
    mapper.insert_frame(empty, _state(5))
    assert mapper.n_tracked == 0 and mapper.features_deleted == 1


def test_a_feature_needs_two_consistent_sightings_to_start():
    rng = np.random.default_rng(4)
    pts = np.array([[30.0, 3.0, 0.0], [35.0, -4.0, 0.0]])
    mapper = CameraMapper(None, None)
    f, _ = _frame(pts, _state(0), [1, 2], rng)
    mapper.insert_frame(f, _state(0))
    assert mapper.n_tracked == 0  # seen once
    # Next frame: code 1 where it was, code 2 jumped across the image (a look-alike).
    f, _ = _frame(pts, _state(1), [1, 2], rng)
    jumped = f.pixels.copy()
    jumped[1] += [400.0, 200.0]
    mapper.insert_frame(CAM.frame(0.05, jumped, f.descriptors), _state(1))
    assert mapper.n_tracked == 1 and mapper.features_initialised == 1
    ids, _, sig = mapper.inverse_depths()
    assert ids.tolist() == [0] and sig[0] < CameraMappingParams().sigma_rho


def test_a_converged_feature_is_retired_and_its_landmark_starts_afresh():
    rng = np.random.default_rng(5)
    point = np.array([[20.0, 8.0, 0.0]])
    hm = HeightMap.covering((-100.0, -100.0), (100.0, 100.0))
    mapper = CameraMapper(hm, None)
    for k in range(200):
        f, _ = _frame(point, _state(k, v=3.0), [9], rng, t=0.05 * k)
        if f.n_detections == 0:
            break
        mapper.insert_frame(f, _state(k, v=3.0))
    conv = mapper.converged_points()
    assert len(conv) >= 2
    assert len(set(conv.feature_id.tolist())) == len(conv)  # distinct features
    assert np.all(np.diff(conv.source[:, 0]) > 0)  # each from later images
    assert np.all(np.linalg.norm(conv.position - point, axis=1) < 2.0)


def test_empty_frames_and_no_maps_are_fine():
    mapper = CameraMapper(None, None)
    empty = CAM.frame(0.0, np.zeros((0, 2)), np.zeros(0, np.int64))
    out = mapper.insert_frame(empty, _state(0))
    assert out.dtype == np.int64 and out.size == 0
    assert mapper.converged_points().position.shape == (0, 3)
    assert mapper.stats()["frames"] == 1
