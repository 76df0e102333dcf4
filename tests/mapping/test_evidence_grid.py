"""EvidenceGrid: log-odds updates, clamping, the once-per-scan rule, traversal, queries."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.geometry.grid import GridSpec
from swarmsearch.mapping.evidence_grid import EvidenceGrid, EvidenceGridParams, logit

RES = paper.MAP_RESOLUTION_M
P = EvidenceGridParams()
DZ = P.z_resolution_m
GRID = GridSpec((0.0, 0.0), RES, (6, 8))
L_HIT = np.float32(P.l_hit)
L_MISS = np.float32(P.l_miss)


def new_grid() -> EvidenceGrid:
    return EvidenceGrid(GRID, P, z_min=0.0)


def voxel_centre(eg: EvidenceGrid, k: int, r: int, c: int) -> np.ndarray:
    x, y = eg.grid.cell_to_world(r, c)
    return np.array([x, y, eg.z_bottom + (k + 0.5) * eg.z_resolution])


# -- parameters -----------------------------------------------------------------------
def test_defaults_are_octomaps_and_the_papers() -> None:
    assert P.xy_resolution_m == paper.MAP_RESOLUTION_M
    assert (P.p_hit, P.p_miss, P.clamp_min, P.clamp_max, P.occupancy_threshold) == (
        0.7,
        0.4,
        0.1192,
        0.971,
        0.5,
    )
    assert P.l_min == pytest.approx(-2.0, abs=1e-3) and P.l_max == pytest.approx(3.5, abs=0.02)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"p_hit": 0.5}, "p_hit"),
        ({"p_hit": 1.0}, "p_hit"),
        ({"p_miss": 0.5}, "p_miss"),
        ({"p_miss": 0.0}, "p_miss"),
        ({"clamp_min": 0.6}, "clamp_min"),
        ({"clamp_max": 1.0}, "clamp_max"),
        ({"occupancy_threshold": 0.05}, "occupancy_threshold"),
        ({"z_resolution_m": 0.0}, "z_resolution_m"),
        ({"xy_resolution_m": -3.0}, "xy_resolution_m"),
        ({"z_range_m": (5.0, 5.0)}, "z_range_m"),
        ({"z_range_m": (0.0, math.inf)}, "z_range_m"),
    ],
)
def test_params_reject_impossible_values(kwargs, match: str) -> None:
    with pytest.raises(ParameterError, match=rf"^EvidenceGridParams\.[a-z_, ]*{match}"):
        EvidenceGridParams(**kwargs)


def test_grid_resolution_must_match_params() -> None:
    with pytest.raises(ValueError, match="resolution"):
        EvidenceGrid(GridSpec((0.0, 0.0), 1.0, (2, 2)))


def test_vertical_extent_is_relative_to_the_reference_height() -> None:
    eg = EvidenceGrid(GRID, P, z_min=100.0)
    assert eg.nz == math.ceil(48.0 / DZ)
    assert eg.z_bottom == pytest.approx(97.0)
    assert eg.z_top >= 145.0 and eg.z_top - DZ < 145.0
    assert eg.logodds.shape == (eg.nz, *GRID.shape) and eg.logodds.dtype == np.float32


# -- the update ---------------------------------------------------------------------------
def test_ray_misses_before_the_end_and_hits_the_end_voxel() -> None:
    eg = new_grid()
    z = voxel_centre(eg, 4, 2, 0)[2]
    y = GRID.cell_to_world(2, 0)[1]
    n = eg.insert_rays([[0.5, y, z]], [[6 * RES + 1.0, y, z]], np.array([True]))
    assert n == 7
    row = eg.logodds[4, 2]
    assert np.all(row[:6] == L_MISS)
    assert row[6] == L_HIT
    assert row[7] == 0
    assert np.count_nonzero(eg.logodds) == 7


def test_no_return_beam_misses_every_voxel_it_crosses() -> None:
    eg = new_grid()
    z = voxel_centre(eg, 4, 2, 0)[2]
    y = GRID.cell_to_world(2, 0)[1]
    eg.insert_rays([[0.5, y, z]], [[6 * RES + 1.0, y, z]], np.array([False]))
    assert np.all(eg.logodds[4, 2, :7] == L_MISS) and eg.logodds[4, 2, 7] == 0


def test_diagonal_ray_visits_a_connected_path() -> None:
    eg = new_grid()
    eg.insert_rays([[0.3, 0.2, 0.1]], [[23.0, 17.0, 20.0]], np.array([True]))
    k = np.nonzero(eg.logodds)[0]
    # Face-connected walk: the updated voxels number 1 + the index distance.
    ke, re, ce = (int(v[0]) for v in eg.voxel_index(np.array([[23.0, 17.0, 20.0]]))[:3])
    k0, r0, c0 = (int(v[0]) for v in eg.voxel_index(np.array([[0.3, 0.2, 0.1]]))[:3])
    assert k.size == 1 + abs(ke - k0) + abs(re - r0) + abs(ce - c0)
    assert eg.logodds[ke, re, ce] == L_HIT


def test_many_hits_saturate_at_the_clamp() -> None:
    eg = new_grid()
    o, e = [[0.5, 0.5, 10.0]], [[0.5, 0.5, 1.0]]
    values = []
    for _ in range(10):
        eg.insert_rays(o, e, np.array([True]))
        values.append(float(eg.logodds[eg.voxel_index(np.array(e))[:3]][0]))
    assert values[-1] == pytest.approx(P.l_max, rel=1e-6)
    assert values[3] == pytest.approx(4 * P.l_hit, rel=1e-6)  # below the clamp: a sum
    assert max(values) <= np.float32(P.l_max) + 1e-6
    # ... and the voxels above it, missed ten times, sit at the lower clamp.
    k, r, c, _ = eg.voxel_index(np.array([[0.5, 0.5, 9.0]]))
    assert eg.logodds[k[0], r[0], c[0]] == pytest.approx(P.l_min, rel=1e-6)


def test_clamped_voxel_recovers_after_a_bounded_number_of_contrary_scans() -> None:
    eg = new_grid()
    o, e = [[0.5, 0.5, 10.0]], [[0.5, 0.5, 1.0]]
    for _ in range(50):
        eg.insert_rays(o, e, np.array([True]))
    assert eg.is_occupied([0.5, 0.5, 1.0])
    # Now the beam passes through to the ground below: 3.5 / 0.405 -> 9 scans.
    scans = 0
    while eg.is_occupied([0.5, 0.5, 1.0]):
        eg.insert_rays(o, [[0.5, 0.5, -2.5]], np.array([True]))
        scans += 1
    assert scans == math.ceil(P.l_max / -P.l_miss)


def test_a_voxel_is_updated_once_per_scan_and_a_hit_wins() -> None:
    eg = new_grid()
    y = GRID.cell_to_world(1, 0)[1]
    z = voxel_centre(eg, 3, 1, 0)[2]
    # Three beams through the same voxels; the shortest ends in voxel col 2.
    o = [[0.5, y, z]] * 3
    e = [[7 * RES + 1, y, z], [7 * RES + 1, y + 0.1, z], [2 * RES + 1, y, z]]
    eg.insert_rays(o, e, np.array([True, True, True]))
    row = eg.logodds[3, 1]
    assert np.all(row[:2] == L_MISS) and np.all(row[3:7] == L_MISS)
    assert row[2] == L_HIT  # missed by two beams, hit by one, in the same scan
    assert row[7] == L_HIT


def test_rays_are_clipped_to_the_grid_volume() -> None:
    eg = new_grid()
    y = GRID.cell_to_world(3, 0)[1]
    z = voxel_centre(eg, 5, 3, 0)[2]
    # From outside (west) to outside (east): every column missed, nothing hit.
    n = eg.insert_rays([[-50.0, y, z]], [[80.0, y, z]], np.array([True]))
    assert n == GRID.cols
    assert np.all(eg.logodds[5, 3] == L_MISS)
    # Wholly outside: nothing.
    assert eg.insert_rays([[-50.0, y, z]], [[-10.0, y, z]], np.array([True])) == 0
    assert eg.insert_rays([[5.0, 5.0, 200.0]], [[6.0, 6.0, 100.0]], np.array([True])) == 0


def test_ray_ending_outside_gets_no_hit() -> None:
    eg = new_grid()
    eg.insert_rays([[1.0, 1.0, 5.0]], [[1.0, 1.0, -20.0]], np.array([True]))
    assert not eg.occupied().any() and np.count_nonzero(eg.logodds < 0) > 0


def test_zero_length_ray_hits_its_voxel() -> None:
    eg = new_grid()
    assert eg.insert_rays([[1.0, 1.0, 5.0]], [[1.0, 1.0, 5.0]], np.array([True])) == 1
    assert eg.is_occupied([1.0, 1.0, 5.0])


def test_single_origin_broadcasts_and_empty_scan_is_a_no_op() -> None:
    eg = new_grid()
    assert eg.insert_rays(np.zeros(3), np.empty((0, 3)), np.empty(0, bool)) == 0
    eg.insert_rays([1.0, 1.0, 20.0], [[1.0, 1.0, 0.0], [4.0, 1.0, 0.0]], np.array([True, True]))
    assert eg.occupied().sum() == 2


@pytest.mark.parametrize(
    "origins, endpoints, hit, match",
    [
        (np.zeros(3), np.zeros((2, 2)), np.array([True, True]), "endpoints"),
        (np.zeros((3, 3)), np.zeros((2, 3)), np.array([True, True]), "origins"),
        (np.zeros(3), np.zeros((2, 3)), np.array([1, 1]), "hit"),
        (np.zeros(3), np.zeros((2, 3)), np.array([True]), "hit"),
        (np.array([0.0, 0.0, np.nan]), np.zeros((1, 3)), np.array([True]), "finite"),
    ],
)
def test_insert_rejects_bad_input(origins, endpoints, hit, match: str) -> None:
    with pytest.raises(ValueError, match=match):
        new_grid().insert_rays(origins, endpoints, hit)


@pytest.mark.parametrize(
    "origins, endpoints, hit, match",
    [
        (np.zeros(3), np.zeros((2, 2)), np.array([True, True]), "endpoints"),
        (np.zeros((3, 3)), np.zeros((2, 3)), np.array([True, True]), "origins"),
        (np.zeros(3), np.zeros((2, 3)), np.array([1, 1]), "hit"),
        (np.array([0.0, 0.0, np.nan]), np.zeros((1, 3)), np.array([True]), "finite"),
        (np.zeros(3), np.array([[1.0, np.inf, 0.0]]), np.array([True]), "finite"),
        # finite, but |endpoint - origin| overflows: refused by the kernel's own rule
        (np.array([-1e308, 0, 0]), np.array([[1e308, 0, 0]]), np.array([True]), "finite"),
    ],
)
def test_queue_refuses_bad_input_at_once_and_keeps_what_was_queued(
    origins, endpoints, hit, match: str
) -> None:
    eg, ref = new_grid(), new_grid()
    good = ([[1.0, 1.0, 5.0]], [[20.0, 1.0, 5.0]], np.array([True]))
    eg.queue_rays(*good)
    ref.insert_rays(*good)
    with pytest.raises(ValueError, match=match):
        eg.queue_rays(origins, endpoints, hit)
    assert eg.pending_beams == 1
    assert np.array_equal(eg.logodds, ref.logodds) and eg.pending_beams == 0


def _random_scans(seed: int, n_scans: int) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
    rng = np.random.default_rng(seed)
    lo, hi = np.array([-5.0, -5.0, -4.0]), np.array([30.0, 24.0, 48.0])
    scans = []
    for _ in range(n_scans):
        n = int(rng.integers(1, 30))
        o = rng.uniform(lo, hi)
        e = rng.uniform(lo, hi, size=(n, 3))
        scans.append((o, e, rng.random(n) < 0.6))
    return scans


def test_queued_scans_read_bit_for_bit_as_scans_inserted_at_once() -> None:
    # Thirty scans reach the clamps, so the order of the scans matters: the queue must
    # fold them in one by one in the order they came, interleaved with eager inserts.
    scans = _random_scans(0, 30)
    eager, lazy = new_grid(), new_grid()
    for i, (o, e, h) in enumerate(scans):
        eager.insert_rays(o, e, h)
        if i % 7 == 6:
            lazy.insert_rays(o, e, h)  # folds the queue in first
            assert lazy.pending_beams == 0
        else:
            lazy.queue_rays(o, e, h)
            o[:] = np.nan  # the queue holds its own copy
            e[:] = np.nan
    assert lazy.pending_beams > 0
    assert np.array_equal(lazy.logodds, eager.logodds)
    assert lazy.pending_beams == 0
    assert np.count_nonzero(eager.logodds) > 50


def test_every_query_sees_the_queued_scans() -> None:
    ref = box_scene()
    reads = {
        "occupied_top": lambda g: g.occupied_top(),
        "probability": lambda g: g.probability(),
        "known": lambda g: g.known(),
        "is_occupied": lambda g: g.is_occupied(np.array([[9.0, 5.0, 9.0]])),
        "near": lambda g: g.max_occupied_height_near([9.0, 5.0], 3.0),
        "copy": lambda g: g.copy().logodds,
    }
    for name, read in reads.items():
        eg = box_scene(queued=True)
        assert eg.pending_beams > 0, name
        np.testing.assert_array_equal(read(eg), read(ref), err_msg=name)


def test_a_full_queue_folds_itself_in() -> None:
    scans = _random_scans(1, 12)
    eg = EvidenceGrid(GRID, P, z_min=0.0, max_pending_beams=40)
    ref = new_grid()
    for o, e, h in scans:
        eg.queue_rays(o, e, h)
        ref.insert_rays(o, e, h)
        assert eg.pending_beams <= 40
    assert np.array_equal(eg.logodds, ref.logodds)
    assert EvidenceGrid(GRID, P, max_pending_beams=0).max_pending_beams == 0
    with pytest.raises(ValueError, match="max_pending_beams"):
        EvidenceGrid(GRID, P, max_pending_beams=-1)
    with pytest.raises(ValueError, match="max_pending_beams"):
        EvidenceGrid(GRID, P, max_pending_beams=True)


# -- properties ------------------------------------------------------------------------------
# Subnormal coordinates are left out: a ray 5e-324 m off a voxel face is "on" the face
# for every practical purpose, and which side the kernel and the reference pick differs.
_f = {"allow_subnormal": False}
coord = st.tuples(
    st.floats(-10.0, 35.0, **_f), st.floats(-10.0, 28.0, **_f), st.floats(-6.0, 50.0, **_f)
)
rays = st.lists(st.tuples(coord, coord, st.booleans()), min_size=1, max_size=8)


def _insert(eg: EvidenceGrid, scan) -> None:
    o = np.array([r[0] for r in scan])
    e = np.array([r[1] for r in scan])
    eg.insert_rays(o, e, np.array([r[2] for r in scan]))


@settings(max_examples=50, deadline=None)
@given(st.lists(rays, min_size=1, max_size=4), st.randoms(use_true_random=False))
def test_scan_order_does_not_matter_away_from_the_clamps(scans, rnd) -> None:
    # Four scans never reach a clamp (4 * 0.85 < 3.5 and 4 * -0.41 > -2.0), so the
    # log-odds are plain sums and the order of the scans cannot matter.
    a, b = new_grid(), new_grid()
    for s in scans:
        _insert(a, s)
    shuffled = list(scans)
    rnd.shuffle(shuffled)
    for s in shuffled:
        _insert(b, s)
    np.testing.assert_allclose(a.logodds, b.logodds, atol=1e-5)


def _segment_meets_box(o, e, lo, hi, eps=1e-6) -> bool:
    d = e - o
    s0, s1 = 0.0, 1.0
    for a in range(3):
        if abs(d[a]) < 1e-15:
            if o[a] < lo[a] - eps or o[a] > hi[a] + eps:
                return False
        else:
            ta, tb = sorted(((lo[a] - eps - o[a]) / d[a], (hi[a] + eps - o[a]) / d[a]))
            s0, s1 = max(s0, ta), min(s1, tb)
    return s0 <= s1


@settings(max_examples=80, deadline=None)
@given(coord, coord, st.booleans())
def test_traversal_updates_exactly_the_voxels_the_segment_meets(o, e, hit) -> None:
    eg = new_grid()
    o, e = np.array(o), np.array(e)
    eg.insert_rays(o[None], e[None], np.array([hit]))
    touched = np.argwhere(eg.logodds != 0)
    # Every updated voxel is met by the segment (within rounding) ...
    for k, r, c in touched:
        lo = np.array([GRID.origin[0] + c * RES, GRID.origin[1] + r * RES, eg.z_bottom + k * DZ])
        assert _segment_meets_box(o, e, lo, lo + np.array([RES, RES, DZ]))
    # ... and every voxel holding a point of the segment is updated.
    s = np.linspace(0.0, 1.0, 2001)[:, None]
    pts = o + s * (e - o)
    kk, rr, cc, inside = eg.voxel_index(pts)
    assert np.all(eg.logodds[kk[inside], rr[inside], cc[inside]] != 0)
    # Only the end voxel can be hit.
    end = eg.voxel_index(e[None])
    n_hit = np.count_nonzero(eg.logodds > 0)
    assert n_hit == (1 if hit and end[3][0] else 0)


# -- queries ---------------------------------------------------------------------------------
def box_scene(queued: bool = False) -> EvidenceGrid:
    """Vertical beams over the grid: a 2 x 3-cell box 9 m tall, ground at z = 0.2 elsewhere.

    ``queued``: the two scans queued (:meth:`EvidenceGrid.queue_rays`), not inserted.
    """
    eg = new_grid()
    x, y = GRID.cell_centers()
    box = (x > 6.0) & (x < 12.5) & (y > 3.0) & (y < 11.0)
    top = np.where(box, 9.0, 0.2)
    o = np.column_stack([x.ravel(), y.ravel(), np.full(x.size, 40.0)])
    e = np.column_stack([x.ravel(), y.ravel(), top.ravel()])
    for _ in range(2):
        (eg.queue_rays if queued else eg.insert_rays)(o, e, np.ones(x.size, bool))
    return eg


def test_occupied_top_finds_a_box() -> None:
    eg = box_scene()
    top = eg.occupied_top()
    x, y = GRID.cell_centers()
    box = (x > 6.0) & (x < 12.5) & (y > 3.0) & (y < 11.0)
    assert box.sum() == 6
    k_roof = math.floor((9.0 - eg.z_bottom) / DZ)
    k_ground = math.floor((0.2 - eg.z_bottom) / DZ)
    assert np.all(top[box] == pytest.approx(eg.z_bottom + (k_roof + 1) * DZ))
    assert np.all(top[~box] == pytest.approx(eg.z_bottom + (k_ground + 1) * DZ))
    assert np.all(top[box] >= 9.0) and np.all(top[box] - DZ < 9.0)


def test_occupied_top_is_nan_where_nothing_is_occupied() -> None:
    eg = new_grid()
    eg.insert_rays([[1.0, 1.0, 40.0]], [[1.0, 1.0, 0.0]], np.array([False]))
    assert np.all(np.isnan(eg.occupied_top()))


@pytest.mark.parametrize(
    "xy, radius, expect_box",
    [
        ((9.0, 5.0), 0.0, True),  # inside the box
        ((20.0, 5.0), 4.0, False),  # box edge at 12.19 m, 7.8 m away
        ((20.0, 5.0), 8.0, True),
        ((9.0, 20.0), 5.0, False),  # box's north edge at y 12.19: 7.8 m away
        ((9.0, 20.0), 11.0, True),
    ],
)
def test_max_occupied_height_near(xy, radius: float, expect_box: bool) -> None:
    eg = box_scene()
    tops = eg.occupied_top()
    got = eg.max_occupied_height_near(xy, radius)
    assert got == pytest.approx(np.nanmax(tops) if expect_box else np.nanmin(tops))


def test_max_occupied_height_near_is_minus_inf_when_nothing_is_near() -> None:
    eg = box_scene()
    assert eg.max_occupied_height_near((500.0, 500.0), 10.0) == -math.inf
    assert new_grid().max_occupied_height_near((5.0, 5.0), 10.0) == -math.inf
    with pytest.raises(ValueError, match="radius_m"):
        eg.max_occupied_height_near((5.0, 5.0), -1.0)
    with pytest.raises(ValueError, match="xy"):
        eg.max_occupied_height_near((5.0, 5.0, 1.0), 1.0)


def test_point_queries() -> None:
    eg = box_scene()
    assert eg.is_occupied([9.0, 5.0, 9.0]) and not eg.is_free([9.0, 5.0, 9.0])
    assert eg.is_free([9.0, 5.0, 20.0]) and not eg.is_occupied([9.0, 5.0, 20.0])
    # Unknown (inside the box, never reached) is neither; outside the grid is neither.
    for p in ([9.0, 5.0, 4.0], [-5.0, 5.0, 5.0], [5.0, 5.0, 500.0]):
        assert not eg.is_free(p) and not eg.is_occupied(p)
    prob = eg.probability_at(np.array([[9.0, 5.0, 9.0], [9.0, 5.0, 4.0], [-5.0, 0.0, 0.0]]))
    assert prob[0] == pytest.approx(1 / (1 + math.exp(-2 * P.l_hit)), rel=1e-6)
    assert prob[1] == 0.5 and np.isnan(prob[2])
    assert eg.is_free(np.array([[9.0, 5.0, 20.0], [9.0, 5.0, 9.0]])).tolist() == [True, False]


def test_probability_and_masks_agree() -> None:
    eg = box_scene()
    p = eg.probability()
    assert np.array_equal(eg.occupied(), p > 0.5)
    assert np.array_equal(eg.free(), p < 0.5)
    assert np.array_equal(eg.known(), eg.occupied() | eg.free())


def test_copy_is_independent() -> None:
    a = box_scene()
    b = a.copy()
    b.insert_rays([[1.0, 1.0, 40.0]], [[1.0, 1.0, 30.0]], np.array([True]))
    assert not np.array_equal(a.logodds, b.logodds)
    assert logit(0.5) == 0.0
