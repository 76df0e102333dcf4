"""TerrainOutbox: marking, byte budgets, each frame's cells kept for a refusal; map to map."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.agent.terrain_outbox import TerrainOutbox
from swarmsearch.comms.codec import Decoder, encode, max_terrain_cells, terrain_update_bytes
from swarmsearch.comms.messages import StateReport
from swarmsearch.mapping.height_map import HeightMap


def scanned_map(n: int, t: float = 2.0, seed: int = 0) -> tuple[HeightMap, np.ndarray]:
    hm = HeightMap.covering((0.0, 0.0), (150.0, 150.0))
    rng = np.random.default_rng(seed)
    pts = np.column_stack([rng.uniform(0, 150, n), rng.uniform(0, 150, n), rng.uniform(0, 12, n)])
    changed = hm.insert_points(pts, np.full(n, 0.02), t=t)
    return hm, changed


def test_build_takes_oldest_marked_first_within_the_budget():
    hm, changed = scanned_map(400)
    out = TerrainOutbox(hm, sender=1)
    out.mark(changed[::-1])
    out.mark(changed)  # marking again keeps each cell's place
    budget = 1000
    u = out.build(3.0, seq=4, max_bytes=budget)
    assert u.n_cells == max_terrain_cells(budget)
    assert sum(map(len, encode(u))) <= budget
    np.testing.assert_array_equal(u.flat_idx, changed[::-1][: u.n_cells])
    h, v, tm = hm.cells(u.flat_idx)
    np.testing.assert_array_equal(u.height, h)
    np.testing.assert_array_equal(u.variance, v)
    np.testing.assert_array_equal(u.time, tm)
    assert len(out) == changed.size - u.n_cells
    assert (u.sender, u.seq, u.grid_id) == (1, 4, out.grid_id)
    assert out.build(3.0, seq=5, max_bytes=20) is None  # not even one cell fits
    rest = out.build(3.0, seq=5)
    assert rest.n_cells == changed.size - u.n_cells and len(out) == 0
    assert out.build(3.0, seq=6) is None
    assert (out.updates_built, out.cells_built) == (2, changed.size)


def test_requeue_puts_refused_cells_first_and_ignores_other_frames():
    hm, changed = scanned_map(200)
    out = TerrainOutbox(hm, sender=0)
    out.mark(changed)
    u = out.build(3.0, seq=0, max_bytes=terrain_update_bytes(60))
    out.mark([7, 8])
    frames = out.encode(u)
    other = TerrainOutbox(hm, sender=3)
    other.mark([1, 2])
    foreign = other.encode(other.build(3.0, seq=0))  # another sender's terrain: not ours
    state = encode(StateReport(0, 1, 3.0, (0, 0, 0), (0, 0, 0), 0.0))
    n = out.requeue(frames[1:] + foreign + state + [b"junk"])
    assert n == u.n_cells - 26
    pending = list(out._pending)
    assert pending[:n] == u.flat_idx[26:].tolist()
    assert out.cells_requeued == n
    assert out.requeue(frames[1:]) == 0  # a frame's cells come back once


def test_validation():
    hm, _ = scanned_map(10)
    out = TerrainOutbox(hm, sender=0)
    with pytest.raises(ValueError, match="flat_idx"):
        out.mark([hm.grid.rows * hm.grid.cols])
    with pytest.raises(ValueError, match="flat_idx"):
        out.mark([1.5])
    with pytest.raises(ValueError, match="flat_idx"):
        out.mark(np.array([True, False]))  # flags are not indices
    with pytest.raises(ValueError, match="height_map"):
        TerrainOutbox("map", sender=0)
    out.mark([])
    assert len(out) == 0


def test_two_maps_converge_through_the_codec():
    # Aircraft A scans, shares everything; B merges: B's map equals A's within the
    # codec's quantisation, and echoing B's cells back does not change A.
    a, changed = scanned_map(800, seed=1)
    b = HeightMap(a.grid)
    out = TerrainOutbox(a, sender=0)
    out.mark(changed)
    d = Decoder(grid_id=out.grid_id)
    seq = 0
    while len(out):
        seq += 1
        for m in d.feed_frames(encode(out.build(3.0, seq=seq, max_bytes=2000))):
            b.merge_cells(m.flat_idx, m.height, m.variance, m.time)
    known = np.isfinite(a.height)
    assert np.array_equal(known, np.isfinite(b.height))
    assert np.all(np.abs(a.height[known] - b.height[known]) <= 0.01 + 1e-9)
    assert np.all(b.variance[known] >= a.variance[known])
    assert np.array_equal(a.observed, b.observed)
    back = TerrainOutbox(b, sender=1)
    back.mark(np.flatnonzero(known))
    before = a.height.copy(), a.variance.copy(), a.time.copy()
    for m in Decoder().feed_frames(encode(back.build(3.0, seq=0))):
        assert a.merge_cells(m.flat_idx, m.height, m.variance, m.time).size == 0
    for x, y in zip(before, (a.height, a.variance, a.time), strict=True):
        np.testing.assert_array_equal(x, y)


def test_encode_gives_the_codecs_frames_and_keeps_their_cells():
    hm, changed = scanned_map(300)
    out = TerrainOutbox(hm, sender=2)
    out.mark(changed)
    u = out.build(3.0, seq=9)
    frames = out.encode(u)
    assert len(frames) > 2
    assert frames == encode(u)  # the same bytes on the wire as the codec's encode
    # Each refused frame brings back exactly the cells the receiver would decode from it.
    d = Decoder(grid_id=out.grid_id)
    (decoded,) = d.feed_frames(frames)
    for k in (2, 0):
        start = 26 * k
        n = out.requeue([frames[k]])
        assert n == 26
        assert list(out._pending)[:n] == decoded.flat_idx[start : start + 26].tolist()
    assert len(out) == 52


def test_requeue_never_decodes_a_frame_it_did_not_encode():
    # A terrain frame of this sender that the outbox did not encode (built elsewhere
    # from the same update) is ignored: the cells come from the outbox's own record.
    hm, changed = scanned_map(50)
    out = TerrainOutbox(hm, sender=0)
    out.mark(changed)
    u = out.build(3.0, seq=1)
    assert out.requeue(encode(u)) == 0 and len(out) == 0


def test_the_oldest_frames_are_forgotten_past_the_retained_bytes():
    hm, changed = scanned_map(400)
    out = TerrainOutbox(hm, sender=0, retain_bytes=600)
    out.mark(changed)
    first = out.encode(out.build(3.0, seq=0, max_bytes=terrain_update_bytes(26)))
    second = out.encode(out.build(3.0, seq=1, max_bytes=terrain_update_bytes(52)))
    third = out.encode(out.build(3.0, seq=2, max_bytes=terrain_update_bytes(26)))
    # 260 + 520 bytes were kept when the third batch came: more than 600, so the
    # first batch was forgotten; the second is still within reach.
    assert out.requeue(first) == 0
    assert out.requeue(second) == 52
    assert out.requeue(third) == 26
