"""Simulated network: latency, loss, range, bandwidth, queue policy, rate limit, presets."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch.agent.terrain_outbox import TerrainOutbox
from swarmsearch.comms.codec import Decoder, encode, frame_info
from swarmsearch.comms.messages import (
    BuildingList,
    BuildingRecord,
    ModeReport,
    StateReport,
    TerrainUpdate,
)
from swarmsearch.comms.network import LinkParams, SimulatedNetwork, _beyond
from swarmsearch.comms.presets import DEFAULT_PRESET, PRESETS, network_params
from swarmsearch.comms.wire import frame_queue_kind
from swarmsearch.errors import InputError, ParameterError
from swarmsearch.mapping.height_map import HeightMap


def net(n: int = 2, seed: int = 0, **kw) -> SimulatedNetwork:
    return SimulatedNetwork(LinkParams(**kw), n, np.random.default_rng(seed))


def state(sender: int, seq: int, t: float, x: float = 0.0) -> bytes:
    (f,) = encode(StateReport(sender, seq, t, (x, 0.0, 20.0), (1.0, 0.0, 0.0), 0.0))
    return f


def terrain(sender: int, seq: int, n: int, t: float = 10.0) -> list[bytes]:
    return encode(
        TerrainUpdate(
            sender, seq, t, np.arange(n), np.full(n, 3.0), np.full(n, 0.01), np.full(n, t)
        )
    )


def test_latency_delays_delivery():
    nw = net(latency_s=0.2)
    nw.send(1.0, 0, [b"x"], None)
    assert nw.deliver(1.19, 1) == []
    assert nw.deliver(1.2, 1) == [b"x"]
    assert nw.deliver(5.0, 1) == []  # delivered once
    assert nw.deliver(5.0, 0) == []  # never to the sender itself


def test_broadcast_reaches_every_other_node():
    nw = net(4)
    nw.send(0.0, 2, [b"a", b"b"], None)
    assert [nw.deliver(0.0, r) for r in range(4)] == [[b"a", b"b"]] * 2 + [[]] + [[b"a", b"b"]]


@pytest.mark.parametrize("loss", [0.1, 0.35])
def test_loss_rate_matches_statistically(loss):
    n = 4000
    nw = net(3, seed=11, loss_rate=loss)
    for k in range(n):
        nw.send(k * 0.01, 0, [b"f"], None)
    got = [len(nw.deliver(n * 0.01, r)) for r in (1, 2)]
    sd = math.sqrt(loss * (1 - loss) / n)
    for g in got:
        assert abs((1 - g / n) - loss) < 4 * sd
    assert got[0] != got[1]  # independent per receiver
    assert nw.counters[1].lost_frames == n - got[0]


def test_range_limit_uses_the_given_positions():
    nw = net(3, range_m=100.0)
    pos = np.array([[0.0, 0.0, 20.0], [60.0, 80.0, 20.0], [100.0, 10.0, 20.0]])
    nw.send(0.0, 0, [b"f"], pos)
    assert nw.deliver(0.0, 1) == [b"f"]  # exactly 100 m: in range
    assert nw.deliver(0.0, 2) == []
    assert nw.counters[2].out_of_range_frames == 1
    pos[2] = [50.0, 0.0, 20.0]  # it comes closer
    nw.send(1.0, 0, [b"g"], pos)
    assert nw.deliver(1.0, 2) == [b"g"]
    with pytest.raises(ValueError, match="positions: required"):
        net(2, range_m=10.0).send(0.0, 0, [b"x"])
    alone = net(1, range_m=10.0)  # nobody to be in range of: no positions needed
    assert alone.send(0.0, 0, [b"x"]) == [] and alone.deliver(0.0, 0) == []


@pytest.mark.parametrize("dims", [2, 3])
def test_range_test_is_numpys_norm_bit_for_bit(dims):
    # The channel computes distances in Python floats; they must be numpy's norm.
    rng = np.random.default_rng(5)
    for _ in range(300):
        n = int(rng.integers(2, 9))
        p = rng.standard_normal((n, dims)) * 10.0 ** rng.uniform(-2, 4, (n, dims))
        sender = int(rng.integers(n))
        d = np.linalg.norm(p - p[sender], axis=1)
        for r in (d[(sender + 1) % n], float(np.median(d)), *rng.uniform(0, d.max(), 3)):
            want = (d > r).tolist()
            assert _beyond(p.tolist(), sender, float(r)) == want
            # the distance itself, not only the verdict at one range
            assert (
                _beyond(p.tolist(), sender, float(np.nextafter(r, -np.inf)))
                == (d > np.nextafter(r, -np.inf)).tolist()
            )


def test_the_queue_kind_is_what_frame_info_says():
    frames = [
        *encode(TerrainUpdate(1, 3, 2.0, np.arange(60), np.zeros(60), np.ones(60), np.ones(60))),
        *encode(StateReport(0, 1, 1.0, (1, 2, 3), (0, 0, 0), 0.0)),
        b"\xfd" + bytes(11),
        b"short",
    ]
    frames += [f[:k] for f in frames[:3] for k in (12, 15, 18, 23)]
    for f in frames:
        info = frame_info(f)
        want = (None, True) if info is None else (info.msg_id, info.part == info.parts - 1)
        assert frame_queue_kind(f) == want, f


def test_burst_drains_at_the_bandwidth():
    bw, lat = 115_200.0, 0.03
    frames = terrain(0, 1, 400)  # 16 frames
    nbytes = sum(map(len, frames))
    nw = net(bandwidth_bps=bw, latency_s=lat)
    assert nw.send(0.0, 0, frames, None) == []
    done = nbytes * 8 / bw + lat
    first = len(frames[0]) * 8 / bw + lat
    assert nw.deliver(first - 1e-6, 1) == []
    assert len(nw.deliver(first, 1)) == 1
    assert len(nw.deliver(done - 1e-6, 1)) == len(frames) - 2
    assert len(nw.deliver(done, 1)) == 1
    assert nw.counters[0].sent_bytes == nbytes
    assert nw.counters[1].delivered_messages == 1 and nw.counters[0].offered_messages == 1


def test_shared_medium_round_robin_between_senders():
    nw = net(3, bandwidth_bps=10_000.0)
    a = [state(0, k, 0.0, x=k) for k in range(1)] + terrain(0, 1, 100)
    b = terrain(1, 1, 100)
    nw.send(0.0, 0, a, None)
    nw.send(0.0, 1, b, None)
    got = nw.deliver(100.0, 2)
    senders = [frame_info(f).sender for f in got]
    assert len(got) == len(a) + len(b)
    assert senders[:8] == [0, 1, 0, 1, 0, 1, 0, 1]
    # The channel was shared: the whole exchange took the sum of both bursts' air time.
    total = sum(map(len, a + b)) * 8 / 10_000.0
    nw2 = net(3, bandwidth_bps=10_000.0)
    nw2.send(0.0, 0, a, None)
    nw2.send(0.0, 1, b, None)
    assert len(nw2.deliver(total - 1e-6, 2)) == len(got) - 1


def test_state_and_control_go_before_a_terrain_backlog():
    nw = net(bandwidth_bps=20_000.0)
    nw.send(0.0, 0, terrain(0, 1, 200), None)
    nw.send(0.05, 0, [state(0, 2, 0.05)], None)
    kinds = [frame_info(f).msg_id for f in nw.deliver(10.0, 1)]
    assert kinds.index(43000) <= 2  # behind at most the frames already on the air


def test_newest_state_wins_in_the_queue():
    nw = net(bandwidth_bps=8_000.0)
    blist = BuildingList(0, 0, 0.0, tuple(BuildingRecord(i, (0, 0), 1, 1, 0, 1) for i in range(27)))
    nw.send(0.0, 0, encode(blist), None)  # keeps the channel busy ~0.8 s
    for k in range(1, 6):
        assert nw.send(0.1 * k, 0, [state(0, k, 0.1 * k, x=k)], None) == []
    d = Decoder()
    got = d.feed_frames(nw.deliver(5.0, 1))
    states = [m for m in got if isinstance(m, StateReport)]
    assert [m.seq for m in states] == [5]
    assert isinstance(got[0], BuildingList)
    assert nw.counters[0].superseded_frames == 4 and nw.counters[0].dropped_frames == 4


def test_refused_terrain_is_returned_and_the_outbox_marks_it_again():
    hm = HeightMap.covering((0.0, 0.0), (300.0, 300.0))
    n = 300
    pts = np.column_stack(
        [(np.arange(n) % 90) * 3.048 + 1.0, (np.arange(n) // 90) * 3.048 + 1.0, np.full(n, 4.0)]
    )
    outbox = TerrainOutbox(hm, sender=0)
    outbox.mark(hm.insert_points(pts, np.full(n, 0.01), t=1.0))
    assert len(outbox) == n
    update = outbox.build(1.0, seq=0)
    frames = outbox.encode(update)
    nw = net(bandwidth_bps=115_200.0, queue_limit_bytes=1024)
    refused = nw.send(1.0, 0, frames, None)
    # 1024 bytes hold three full frames and then the small last one; the rest is refused.
    assert refused == frames[3:-1]
    lost = Decoder()
    refused_cells = set(
        np.concatenate([m.flat_idx for m in lost.feed_frames(refused) + lost.flush()]).tolist()
    )
    assert outbox.requeue(refused) == len(refused_cells) == 26 * len(refused)
    assert set(outbox._pending) == refused_cells
    d = Decoder()
    got = d.feed_frames(nw.deliver(10.0, 1)) + d.flush()
    delivered = set(got[0].flat_idx.tolist())
    remarked = set(outbox._pending)
    assert delivered.isdisjoint(remarked)
    assert delivered | remarked == set(update.flat_idx.tolist())
    assert nw.counters[0].refused_frames == len(refused)


def test_control_frames_evict_queued_terrain_which_is_returned():
    nw = net(bandwidth_bps=1_000.0, queue_limit_bytes=790)
    frames = terrain(0, 1, 4 * 26)  # four full frames of 260 bytes
    nw.send(0.0, 0, [state(0, 0, 0.0)], None)  # on the air at once
    refused = nw.send(0.0, 0, frames, None)
    assert refused == frames[3:]  # the queue took what fits: 780 bytes
    mode = encode(ModeReport(0, 2, 0.0, "SEARCH"))[0]
    evicted = nw.send(0.0, 0, [mode], None)
    assert len(evicted) == 1 and frame_info(evicted[0]).msg_id == 43002
    got = Decoder().feed_frames(nw.deliver(100.0, 1))
    assert any(isinstance(m, ModeReport) for m in got)


def test_send_rate_limit_groups_sends_into_slots():
    # 2 Hz: a send within 0.5 s of the last slot waits for the next one, with any others.
    nw = net(send_rate_hz=2.0)
    arrivals = {}
    for k in range(16):
        t = round(0.1 * k, 10)
        if k < 10:
            assert nw.send(t, 0, [bytes([k])], None) == []
        for f in nw.deliver(t, 1):
            arrivals[f[0]] = t
    assert arrivals == {
        0: 0.0,
        1: 0.5,
        2: 0.5,
        3: 0.5,
        4: 0.5,
        5: 0.5,
        6: 1.0,
        7: 1.0,
        8: 1.0,
        9: 1.0,
    }


def test_loss_draws_are_random_n_per_frame():
    # n draws per transmitted frame, node by node: the stream of rng.random(n).
    n, frames = 4, 60
    nw = net(n, seed=9, loss_rate=0.5)
    for k in range(frames):
        nw.send(k * 0.1, k % n, [b"f%d" % k])
    nw.deliver(frames * 0.1, 0)
    ref = np.random.default_rng(9)
    lost = np.zeros(n, dtype=int)
    for k in range(frames):
        draws = ref.random(n) < 0.5
        draws[k % n] = False  # the sender's own draw is taken and ignored
        lost += draws
    assert [c.lost_frames for c in nw.counters] == lost.tolist()
    assert nw.generator_state() == ref.bit_generator.state


def test_none_preset_delivers_nothing():
    nw = SimulatedNetwork(network_params("none"), 3, np.random.default_rng(0))
    for k in range(50):
        nw.send(k * 0.1, k % 3, [state(k % 3, k, k * 0.1)], np.zeros((3, 3)))
    assert all(nw.deliver(100.0, r) == [] for r in range(3))
    assert nw.totals().delivered_frames == 0 and nw.totals().lost_frames == 100
    assert not nw.params.delivers


def _run(seed: int) -> tuple[list, dict]:
    nw = SimulatedNetwork(network_params("serial-900mhz", loss=0.2), 3, np.random.default_rng(seed))
    pos = np.array([[0.0, 0, 20], [50.0, 0, 20], [0.0, 80, 20]])
    log = []
    for k in range(60):
        t = 0.04 * k
        for i in range(3):
            log.append((t, i, nw.deliver(t, i)))
            frames = [state(i, k, t, x=k)] + (terrain(i, k, 40) if k % 10 == 0 else [])
            nw.send(t, i, frames, pos)
    return log, nw.totals().as_dict()


def test_same_seed_same_deliveries():
    a, b, c = _run(5), _run(5), _run(6)
    assert a == b
    assert a != c


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"bandwidth_bps": 0}, "bandwidth_bps"),
        ({"bandwidth_bps": math.inf}, "bandwidth_bps"),
        ({"latency_s": -1.0}, "latency_s"),
        ({"loss_rate": 1.5}, "loss_rate"),
        ({"loss_rate": True}, "loss_rate"),
        ({"range_m": -3.0}, "range_m"),
        ({"send_rate_hz": 0.0}, "send_rate_hz"),
        ({"queue_limit_bytes": 100}, "queue_limit_bytes"),
        ({"queue_limit_bytes": 1e6}, "queue_limit_bytes"),
    ],
)
def test_link_params_validate(kw, match):
    with pytest.raises(ParameterError, match=rf"^LinkParams\.{match}: expected .*, got "):
        LinkParams(**kw)


def test_network_calls_validate():
    nw = net(2)
    with pytest.raises(ValueError, match="sender"):
        nw.send(0.0, 2, [b"x"])
    with pytest.raises(ValueError, match="frames"):
        nw.send(0.0, 0, [b""])
    with pytest.raises(ValueError, match="positions"):
        nw.send(0.0, 0, [b"x"], np.zeros((3, 3)))
    nw.deliver(1.0, 0)
    with pytest.raises(ValueError, match="non-decreasing"):
        nw.deliver(0.5, 1)
    with pytest.raises(ValueError, match="n_nodes"):
        SimulatedNetwork(LinkParams(), 0, np.random.default_rng(0))
    with pytest.raises(ValueError, match="rng"):
        SimulatedNetwork(LinkParams(), 2, 42)


def test_presets_and_overrides():
    assert set(PRESETS) == {"ideal", "ethernet-11mbps", "serial-900mhz", "none"}
    assert network_params() == PRESETS[DEFAULT_PRESET] == PRESETS["ethernet-11mbps"]
    assert PRESETS["serial-900mhz"].bandwidth_bps == 115_200.0
    assert PRESETS["ideal"] == LinkParams()
    p = network_params("serial-900mhz", loss=0.1, latency=0.2, bandwidth=9600)
    assert (p.loss_rate, p.latency_s, p.bandwidth_bps, p.range_m) == (0.1, 0.2, 9600.0, 5000.0)
    table = {"preset": "ideal", "loss": 0.3, "latency": 0.01}
    assert network_params(table).loss_rate == 0.3
    assert network_params(table, loss=0.05).loss_rate == 0.05  # the CLI wins
    assert network_params({}).bandwidth_bps == 11e6


@pytest.mark.parametrize(
    "args, kw, match",
    [
        (("wifi",), {}, "network.preset: expected one of"),
        (({"preset": "ideal", "jitter": 0.1},), {}, "network.jitter: unknown key"),
        (("ideal",), {"loss": 2.0}, "network.loss"),
        (("ideal",), {"loss": "high"}, "network.loss"),
        (("ideal",), {"latency": -0.1}, "network.latency"),
        (("ideal",), {"bandwidth": 0}, "network.bandwidth"),
        (({"bandwidth": math.nan},), {}, "network.bandwidth"),
        (("none",), {"loss": 0.0}, "'none' delivers nothing"),
    ],
)
def test_network_params_refuses_bad_settings(args, kw, match):
    with pytest.raises(InputError, match=match) as err:
        network_params(*args, **kw)
    assert err.value.file == "" and err.value.field.startswith("network.")
