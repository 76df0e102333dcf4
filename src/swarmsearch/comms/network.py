"""A simulated radio network: one shared broadcast channel with the paper's limits.

The simulator owns it (it uses the true positions for the range limit); an agent only
hands it frames and gets frames back. Per tick, for aircraft ``i``::

    frames   = network.deliver(t, i)                      # what has arrived by t
    refused  = network.send(t, i, encoded_frames, positions)

Model
-----
* **One shared medium.** All aircraft share one radio channel, as the paper's
  aircraft shared one 802.11b link or one 900 MHz FreeWave network: one frame is on
  the air at a time, at ``bandwidth_bps``, and every frame is a broadcast heard by
  every other aircraft in range. When the channel is free, the next frame is taken
  round-robin over the senders that have one ready (a fair, work-conserving stand-in
  for CSMA or a polling radio; collisions are not modelled, their cost is in the loss
  rate). ``bandwidth_bps = None``: frames take no air time.
* **Per-sender queue** of at most ``queue_limit_bytes``, two classes: control frames
  (state, mode, claims, results, building list, aimpoint) go before terrain frames,
  so that a terrain backlog does not delay the state reports that collision avoidance
  needs.
* **Send rate limit.** With ``send_rate_hz``, a sender's frames become ready at most
  ``send_rate_hz`` times a second: the frames of a :meth:`SimulatedNetwork.send` call
  that comes sooner wait for the next slot (a TDMA-like radio), together with any
  further calls before that slot. Nothing is refused for it.
* **Latency and loss.** A frame reaches each receiver ``latency_s`` after its
  transmission ends, unless it is lost: a Bernoulli draw with ``loss_rate`` per frame
  and receiver, from the network's generator, in a fixed order (``n_nodes`` draws per
  transmitted frame, one per node id, whether or not it is in range, so the loss
  pattern does not depend on the geometry; none when the rate is 0 or 1). Radio loss
  is silent, as on a real link.
* **Range.** A receiver further than ``range_m`` (3D, at the latest positions handed to
  :meth:`SimulatedNetwork.send`, i.e. within one tick of the transmission) misses the
  frame.

Overflow policy (the queue is full)
-----------------------------------
* A new :class:`~swarmsearch.comms.messages.StateReport` frame **replaces** the
  sender's queued one, in its place in the queue (newest state wins; the old one is
  counted as superseded, not returned).
* A terrain frame that does not fit is **refused**: :meth:`SimulatedNetwork.send`
  returns it, so the sender keeps its cells marked as changed
  (:meth:`swarmsearch.agent.terrain_outbox.TerrainOutbox.requeue`). Terrain deltas are never
  lost silently in the queue.
* Any other frame that does not fit first **evicts** the sender's most recently queued
  terrain frames (returned from the same call, so the sender re-marks their cells);
  if it still does not fit it is refused and returned.

Counters (per node, :class:`NodeCounters`): offered, sent (on the air), refused and
superseded (queue), delivered, lost (air) and out of range, in frames and bytes, and
messages (a multi-frame message counts once, with its last fragment).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import asdict, dataclass, fields

import numpy as np
from numpy.typing import ArrayLike

from swarmsearch.comms.messages import StateReport, TerrainUpdate
from swarmsearch.comms.wire import MAX_FRAME_BYTES, MSG_ID, frame_queue_kind
from swarmsearch.validate import fail, nonnegative

__all__ = ["LinkParams", "NodeCounters", "SimulatedNetwork"]

_STATE_ID = MSG_ID[StateReport]
_TERRAIN_ID = MSG_ID[TerrainUpdate]


def _positive_or_none(record: object, name: str, *, integer: bool = False) -> None:
    value = getattr(record, name)
    if value is None:
        return
    ok_type = isinstance(value, int) if integer else isinstance(value, int | float)
    if isinstance(value, bool) or not ok_type or not (math.isfinite(value) and value > 0):
        fail(record, name, f"{'an int' if integer else 'a number'} > 0 or None", value)


@dataclass(frozen=True)
class LinkParams:
    """Limits of the simulated radio channel (see the module docstring).

    Attributes
    ----------
    bandwidth_bps : float or None
        Channel rate, bits per second of frame bytes, shared by all senders;
        ``None``: unlimited (no air time).
    latency_s : float
        Delay from the end of a transmission to its arrival, seconds (>= 0).
    loss_rate : float
        Probability that a frame is lost to one receiver, in [0, 1]; 1 delivers nothing.
    range_m : float or None
        Largest sender-receiver distance that hears a frame, metres; ``None``: any.
    send_rate_hz : float or None
        Most transmit slots per second per sender; ``None``: no limit.
    queue_limit_bytes : int or None
        Bytes a sender may have queued; at least one frame (280 bytes); ``None``:
        unbounded.

    The defaults are the ``ideal`` preset; see :mod:`swarmsearch.comms.presets`.
    """

    bandwidth_bps: float | None = None
    latency_s: float = 0.0
    loss_rate: float = 0.0
    range_m: float | None = None
    send_rate_hz: float | None = None
    queue_limit_bytes: int | None = None

    def __post_init__(self) -> None:
        _positive_or_none(self, "bandwidth_bps")
        _positive_or_none(self, "range_m")
        _positive_or_none(self, "send_rate_hz")
        _positive_or_none(self, "queue_limit_bytes", integer=True)
        nonnegative(self, "latency_s")
        p = self.loss_rate
        if isinstance(p, bool) or not isinstance(p, int | float) or not (0 <= p <= 1):
            fail(self, "loss_rate", "a probability in [0, 1]", p)
        q = self.queue_limit_bytes
        if q is not None and q < MAX_FRAME_BYTES:
            fail(
                self,
                "queue_limit_bytes",
                f"at least one frame ({MAX_FRAME_BYTES} bytes) or None",
                q,
            )

    @property
    def delivers(self) -> bool:
        """Whether any frame can ever arrive (False for the ``none`` preset)."""
        return self.loss_rate < 1.0


@dataclass
class NodeCounters:
    """Traffic of one node; ``*_frames``/``*_bytes``, ``*_messages`` where it applies.

    As a sender: ``offered`` (handed to send), ``sent`` (transmitted), ``refused``
    (queue full: returned to the sender, including evicted terrain), ``superseded``
    (an older state report replaced in the queue). As a receiver: ``delivered``,
    ``lost`` (in the air), ``out_of_range``.
    """

    offered_messages: int = 0
    offered_frames: int = 0
    offered_bytes: int = 0
    sent_messages: int = 0
    sent_frames: int = 0
    sent_bytes: int = 0
    refused_frames: int = 0
    refused_bytes: int = 0
    superseded_frames: int = 0
    superseded_bytes: int = 0
    delivered_messages: int = 0
    delivered_frames: int = 0
    delivered_bytes: int = 0
    lost_frames: int = 0
    lost_bytes: int = 0
    out_of_range_frames: int = 0
    out_of_range_bytes: int = 0

    @property
    def dropped_frames(self) -> int:
        """Frames the sender's queue did not transmit (refused + superseded)."""
        return self.refused_frames + self.superseded_frames

    def as_dict(self) -> dict[str, int]:
        """Plain dict of the counters (for result.json)."""
        return asdict(self)

    def __iadd__(self, other: NodeCounters) -> NodeCounters:
        for f in fields(self):
            setattr(self, f.name, getattr(self, f.name) + getattr(other, f.name))
        return self


def _beyond(positions: list[list[float]], sender: int, range_m: float) -> list[bool]:
    """Whether each node is further than ``range_m`` from ``sender`` (3D or 2D).

    The same floating-point operations as ``np.linalg.norm(p - p[sender], axis=1)``:
    the differences, their squares summed left to right, the (correctly rounded)
    square root; ``tests/comms/test_network.py`` checks the two agree bit for bit.
    """
    me = positions[sender]
    out = []
    if len(me) == 3:
        x0, y0, z0 = me
        for x, y, z in positions:
            dx, dy, dz = x - x0, y - y0, z - z0
            out.append(math.sqrt(dx * dx + dy * dy + dz * dz) > range_m)
    else:
        x0, y0 = me
        for x, y in positions:
            dx, dy = x - x0, y - y0
            out.append(math.sqrt(dx * dx + dy * dy) > range_m)
    return out


class _Queued:
    __slots__ = ("frame", "last", "ready")

    def __init__(self, frame: bytes, ready: float, last: bool) -> None:
        self.frame = frame
        self.ready = ready  # earliest transmission start, s
        self.last = last  # the last fragment of its message (for message counts)


class _Sender:
    __slots__ = ("bulk", "control", "queued_bytes", "slot_t", "state")

    def __init__(self) -> None:
        self.control: deque[_Queued] = deque()
        self.bulk: deque[_Queued] = deque()
        self.queued_bytes = 0
        self.state: _Queued | None = None  # the queued state report, if any
        self.slot_t = -math.inf  # time of the latest transmit slot taken

    def head_ready(self) -> float:
        r = math.inf
        if self.control:
            r = self.control[0].ready
        if self.bulk and self.bulk[0].ready < r:
            r = self.bulk[0].ready
        return r


class SimulatedNetwork:
    """Frames between ``n_nodes`` aircraft over one simulated channel.

    Parameters
    ----------
    params : LinkParams
    n_nodes : int
        Number of aircraft (node ids 0 .. n_nodes - 1, the message ``sender`` ids).
    rng : numpy.random.Generator
        The network's own generator (spawned from the run's seed): the loss draws.

    Calls must come in non-decreasing time ``t``. The network is deterministic: the
    same calls with the same generator state give the same deliveries.

    Examples
    --------
    >>> net = SimulatedNetwork(LinkParams(latency_s=0.1), 2, np.random.default_rng(0))
    >>> net.send(0.0, 0, [b"frame"], None)
    []
    >>> net.deliver(0.05, 1), net.deliver(0.1, 1), net.deliver(0.1, 0)
    ([], [b'frame'], [])
    """

    def __init__(self, params: LinkParams, n_nodes: int, rng: np.random.Generator) -> None:
        if not isinstance(params, LinkParams):
            raise ValueError(f"params: expected LinkParams, got {type(params).__name__}")
        if isinstance(n_nodes, bool) or not isinstance(n_nodes, int) or n_nodes < 1:
            raise ValueError(f"n_nodes: expected an int >= 1, got {n_nodes!r}")
        if not isinstance(rng, np.random.Generator):
            raise ValueError(f"rng: expected a numpy Generator, got {type(rng).__name__}")
        self.params = params
        self.n_nodes = n_nodes
        self._rng = rng
        self._senders = [_Sender() for _ in range(n_nodes)]
        self._inbox: list[deque[tuple[float, bytes, bool]]] = [deque() for _ in range(n_nodes)]
        # The latest positions, one list of 2 or 3 floats per node (checked on entry).
        self._positions: list[list[float]] | None = None
        self._free_t = -math.inf  # when the channel is next free
        self._rr = 0  # round-robin pointer
        # The earliest head-of-queue ready time over all senders, or None when a queue
        # changed since it was taken: _advance runs twice per aircraft and tick, and
        # mostly finds nothing due, which this answers without visiting every sender.
        self._first_ready: float | None = None
        self._t = -math.inf
        self.counters = [NodeCounters() for _ in range(n_nodes)]

    # -- the two calls -----------------------------------------------------------
    def send(
        self,
        t: float,
        sender: int,
        frames: Sequence[bytes],
        positions: ArrayLike | None = None,
    ) -> list[bytes]:
        """Queue a sender's frames for broadcast; returns those the queue will not send.

        Parameters
        ----------
        t : float
            Now, s (not before the previous call's time).
        sender : int
            Node id.
        frames : sequence of bytes
            Encoded frames in order (:func:`swarmsearch.comms.encoding.encode`).
        positions : array_like of shape (n_nodes, 2) or (n_nodes, 3), optional
            Every node's position now, metres (the simulator's truth); needed when
            ``range_m`` is set and there are two nodes or more, kept until the next
            call that gives them.

        Returns
        -------
        list of bytes
            This sender's frames refused by the full queue, from this call or evicted
            from earlier ones (see the overflow policy); empty when all fit.
        """
        self._check_time(t)
        self._check_node(sender, "sender")
        if positions is not None:
            self._set_positions(positions)
        elif self.params.range_m is not None and self.n_nodes > 1 and self._positions is None:
            # (one node has nobody to be in range of: its frames reach no one anyway)
            raise ValueError("positions: required when LinkParams.range_m is set")
        self._advance(t)
        s = self._senders[sender]
        c = self.counters[sender]
        if frames:
            self._first_ready = None
        ready = self._slot(s, t) if frames else t
        limit = self.params.queue_limit_bytes
        refused: list[bytes] = []
        for raw in frames:
            if not isinstance(raw, bytes | bytearray | memoryview) or len(raw) == 0:
                raise ValueError("frames: expected a sequence of non-empty bytes")
            frame = bytes(raw)
            size = len(frame)
            msg_id, last = frame_queue_kind(frame)
            c.offered_frames += 1
            c.offered_bytes += size
            c.offered_messages += int(last)
            if msg_id == _STATE_ID and s.state is not None:
                old = s.state
                if self._make_room(s, size - len(old.frame), limit, refused, evict=True):
                    c.superseded_frames += 1
                    c.superseded_bytes += len(old.frame)
                    s.queued_bytes += size - len(old.frame)
                    old.frame = frame
                    old.ready = max(old.ready, ready)
                    continue
            elif self._make_room(s, size, limit, refused, evict=msg_id != _TERRAIN_ID):
                q = _Queued(frame, ready, last)
                if msg_id == _TERRAIN_ID:
                    s.bulk.append(q)
                else:
                    s.control.append(q)
                    if msg_id == _STATE_ID:
                        s.state = q
                s.queued_bytes += size
                continue
            refused.append(frame)
        for f in refused:
            c.refused_frames += 1
            c.refused_bytes += len(f)
        return refused

    def deliver(self, t: float, receiver: int) -> list[bytes]:
        """The frames that have arrived at ``receiver`` by time ``t``, in arrival order."""
        self._check_time(t)
        self._check_node(receiver, "receiver")
        self._advance(t)
        box = self._inbox[receiver]
        c = self.counters[receiver]
        out = []
        while box and box[0][0] <= t:
            _, frame, last = box.popleft()
            out.append(frame)
            c.delivered_frames += 1
            c.delivered_bytes += len(frame)
            c.delivered_messages += int(last)
        return out

    # -- queries -------------------------------------------------------------------
    @property
    def last_time(self) -> float:
        """Time of the latest call, s (-inf before any): calls must not go back."""
        return self._t

    def generator_state(self) -> dict:
        """The loss stream's state (``bit_generator.state``): a receiver-side replica of
        this channel seeded with it draws the same losses (``swarmsearch fly``)."""
        return self._rng.bit_generator.state

    def queued_bytes(self, sender: int) -> int:
        """Bytes waiting in a sender's queue (for metrics; an agent cannot see it)."""
        self._check_node(sender, "sender")
        return self._senders[sender].queued_bytes

    def totals(self) -> NodeCounters:
        """The counters summed over all nodes."""
        total = NodeCounters()
        for c in self.counters:
            total += c
        return total

    # -- internals -------------------------------------------------------------------
    def _check_time(self, t: float) -> None:
        if type(t) is float and t >= self._t and t - t == 0.0:  # the common case: finite
            self._t = t
            return
        if isinstance(t, bool) or not isinstance(t, int | float) or not math.isfinite(t):
            raise ValueError(f"t: expected a finite time, got {t!r}")
        if t < self._t:
            raise ValueError(f"t: expected non-decreasing times, got {t} after {self._t}")
        self._t = float(t)

    def _check_node(self, i: int, what: str) -> None:
        if type(i) is int and 0 <= i < self.n_nodes:
            return
        if isinstance(i, bool) or not isinstance(i, int | np.integer) or not 0 <= i < self.n_nodes:
            raise ValueError(f"{what}: expected a node id in [0, {self.n_nodes}), got {i!r}")

    def _set_positions(self, positions: ArrayLike) -> None:
        # Only the values are kept (as Python floats, below), so an array of floats
        # is read as it is; anything else is converted, as before.
        if type(positions) is np.ndarray and positions.dtype == np.float64:
            p = positions
        else:
            p = np.array(positions, dtype=np.float64)
        if p.ndim != 2 or p.shape[0] != self.n_nodes or p.shape[1] not in (2, 3):
            raise ValueError(
                f"positions: expected shape ({self.n_nodes}, 2) or ({self.n_nodes}, 3), "
                f"got {p.shape}"
            )
        rows = p.tolist()
        # Python floats from here on: a few nodes cost less than numpy's per-call setup.
        # A finite sum means every coordinate is finite (inf and NaN carry through a
        # sum); only a sum that is not (or overflowed) needs the values one by one.
        if not math.isfinite(sum(map(sum, rows))) and not all(
            math.isfinite(x) for row in rows for x in row
        ):
            raise ValueError("positions: expected finite coordinates")
        self._positions = rows

    def _slot(self, s: _Sender, t: float) -> float:
        """Time from which this call's frames may go (the send rate limit)."""
        rate = self.params.send_rate_hz
        if rate is None:
            return t
        period = 1.0 / rate
        if t <= s.slot_t:  # a slot is already booked and not yet reached: join it
            return s.slot_t
        s.slot_t = t if t >= s.slot_t + period else s.slot_t + period
        return s.slot_t

    def _make_room(
        self, s: _Sender, need: int, limit: int | None, refused: list[bytes], *, evict: bool = False
    ) -> bool:
        if limit is None or s.queued_bytes + need <= limit:
            return True
        if not evict:
            return False
        # Evict the newest terrain first: the oldest is nearest the air and its cells
        # have waited longest.
        freed = 0
        victims = []
        for q in reversed(s.bulk):
            if s.queued_bytes - freed + need <= limit:
                break
            victims.append(q)
            freed += len(q.frame)
        if s.queued_bytes - freed + need > limit:
            return False
        for q in victims:
            s.bulk.pop()
            refused.append(q.frame)
        s.queued_bytes -= freed
        return True

    def _advance(self, t: float) -> None:
        """Put on the air every frame whose transmission starts by ``t``."""
        senders = self._senders
        n = self.n_nodes
        bw = self.params.bandwidth_bps
        while True:
            first = self._first_ready
            if first is None:  # the earliest head of any queue (head_ready, inlined)
                first = math.inf
                for sd in senders:
                    if sd.control and sd.control[0].ready < first:
                        first = sd.control[0].ready
                    if sd.bulk and sd.bulk[0].ready < first:
                        first = sd.bulk[0].ready
                self._first_ready = first
            if first == math.inf:
                return
            start = max(self._free_t, first)
            if start > t:
                return
            self._first_ready = None  # a frame leaves a queue below
            for k in range(n):
                i = (self._rr + k) % n
                if senders[i].head_ready() <= start:
                    break
            self._rr = (i + 1) % n
            s = senders[i]
            queue = s.control if s.control and s.control[0].ready <= start else s.bulk
            q = queue.popleft()
            if q is s.state:
                s.state = None
            s.queued_bytes -= len(q.frame)
            end = start + (0.0 if bw is None else 8.0 * len(q.frame) / bw)
            self._free_t = end
            self._transmit(i, q, end)

    def _transmit(self, sender: int, q: _Queued, end: float) -> None:
        size = len(q.frame)
        c = self.counters[sender]
        c.sent_frames += 1
        c.sent_bytes += size
        c.sent_messages += int(q.last)
        p = self.params
        n = self.n_nodes
        if 0.0 < p.loss_rate < 1.0:
            # One draw per node, as random(n) would make them (the same stream, value
            # for value), as Python floats: cheaper for a team of a few.
            draw, rate = self._rng.random, p.loss_rate
            lost = [draw() < rate for _ in range(n)]
        else:
            lost = [p.loss_rate >= 1.0] * n
        if p.range_m is not None and n > 1:  # (alone: no receiver to be far from)
            far = _beyond(self._positions, sender, p.range_m)
        else:
            far = [False] * n
        arrive = end + p.latency_s
        for r in range(n):
            if r == sender:
                continue
            cr = self.counters[r]
            if far[r]:
                cr.out_of_range_frames += 1
                cr.out_of_range_bytes += size
            elif lost[r]:
                cr.lost_frames += 1
                cr.lost_bytes += size
            else:
                self._inbox[r].append((arrive, q.frame, q.last))
