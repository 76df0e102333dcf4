"""The agent's radio over Zenoh, with the link model emulated at the receiver.

Every agent publishes each of its MAVLink 2 frames as one Zenoh sample on
``radio/<own id>``; the payload is exactly the frame's bytes. An attachment tags the
sample with the tick, the sender and the frame's index in that tick's outbox (the
world's lockstep clock needs them; a real radio would not carry them). Every agent
subscribes to ``radio/*``.

The network presets (loss, latency, bandwidth, range, queue) still apply: each
receiver runs its own replica of the shared-channel model
(:class:`~swarmsearch.comms.network.SimulatedNetwork`), fed with every sender's frames
in the world's turn order and seeded like the in-process network, so in lockstep each
replica makes exactly the deliveries, losses and refusals the in-process run makes
(the channel is one medium: to know when a frame is on the air, a receiver must know
what everyone queued). The range limit needs where the antennas truly are: the world
hands the positions at each send to the emulator, never to the brain.

Frames that arrive without a valid tag (injected by someone outside the team) or
whose bytes do not match what the sender reported are not part of any turn: they are
delivered as heard, at the next turn, and the agent's link (signature check, decoder)
refuses or takes them like anything else in the air. A partition cuts the radio
between groups at the receiver: the cut sender's frames are dropped before the
emulator and never waited for.
"""

from __future__ import annotations

import hashlib
import struct
import threading
import time
from collections import defaultdict
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from swarmsearch.comms.network import LinkParams, SimulatedNetwork
from swarmsearch.flight.session import declare_publisher

__all__ = ["RadioBus", "TurnRecord", "frame_digest", "tag", "untag"]

_TAG = struct.Struct("<IHH")  # tick, sender, index of the frame in the sender's outbox


def frame_digest(frame: bytes) -> str:
    """A short digest naming a frame in the world's turn record (hex, 16 chars)."""
    return hashlib.blake2b(frame, digest_size=8).hexdigest()


def tag(tick: int, sender: int, index: int) -> bytes:
    """The attachment of a radio sample."""
    return _TAG.pack(tick, sender, index)


def untag(attachment: bytes | None) -> tuple[int, int, int] | None:
    """``(tick, sender, index)`` of an attachment, or None if it is not one of ours."""
    if attachment is None or len(attachment) != _TAG.size:
        return None
    return _TAG.unpack(attachment)


@dataclass(frozen=True)
class TurnRecord:
    """One sender's send in the world's turn order.

    Attributes
    ----------
    tick : int
        The dynamics step.
    t : float
        Its time, s.
    sender : int
    digests : tuple of str
        :func:`frame_digest` of each frame it handed to its radio, in order.
    positions : ndarray of shape (n, 3) or None
        True positions at that send (for the range limit), m.
    """

    tick: int
    t: float
    sender: int
    digests: tuple[str, ...]
    positions: np.ndarray | None

    def to_json(self) -> list:
        pos = None if self.positions is None else self.positions.tolist()
        return [self.tick, self.t, self.sender, list(self.digests), pos]

    @classmethod
    def from_json(cls, item: list) -> TurnRecord:
        tick, t, sender, digests, pos = item
        return cls(
            int(tick),
            float(t),
            int(sender),
            tuple(str(d) for d in digests),
            None if pos is None else np.array(pos, dtype=np.float64),
        )


class RadioBus:
    """One agent's radio: Zenoh publisher and subscriber plus the emulated channel.

    Parameters
    ----------
    session
        The process's Zenoh session.
    radio_key : Callable[[int | str], str]
        Key expression of a sender's radio topic (``Topics.radio``).
    own_id, n_nodes : int
    link : LinkParams
        The network preset, emulated here.
    rng : numpy.random.Generator
        The emulator's loss stream (the in-process network's, in the same state).
    cut : callable, optional
        ``cut(t, sender, receiver) -> bool``: the radio between them is cut (partition).
    """

    def __init__(
        self,
        session,
        radio_key: Callable[[int | str], str],
        *,
        own_id: int,
        n_nodes: int,
        link: LinkParams,
        rng: np.random.Generator,
        cut: Callable[[float, int, int], bool] | None = None,
        lossless: bool = True,
    ) -> None:
        self.own_id = own_id
        self.model = SimulatedNetwork(link, n_nodes, rng)
        self._cut = cut or (lambda t, s, r: False)
        self._lock = threading.Condition()
        self._tagged: dict[tuple[int, int], list[bytes]] = defaultdict(list)
        self._foreign: list[bytes] = []
        self.samples_in = 0
        self.frames_published = 0
        # Lockstep replays need every frame; real time may lose them (see session.py).
        self._pub = declare_publisher(session, radio_key(own_id), lossless=lossless)
        self._sub = session.declare_subscriber(radio_key("*"), self._on_sample)

    def close(self) -> None:
        for x in (self._sub, self._pub):
            try:
                x.undeclare()
            except Exception:  # the session may already be closed
                pass

    # -- Zenoh side ----------------------------------------------------------------
    def _on_sample(self, sample) -> None:
        frame = bytes(sample.payload.to_bytes())
        att = sample.attachment
        key = untag(None if att is None else bytes(att.to_bytes()))
        with self._lock:
            self.samples_in += 1
            if key is None:
                self._foreign.append(frame)
            elif key[1] != self.own_id:
                self._tagged[(key[0], key[1])].append(frame)
            self._lock.notify_all()

    def publish(self, tick: int, frames: Sequence[bytes]) -> list[str]:
        """Put each frame on the air (Zenoh); returns their digests for the world."""
        for k, f in enumerate(frames):
            self._pub.put(f, attachment=tag(tick, self.own_id, k))
        self.frames_published += len(frames)
        return [frame_digest(f) for f in frames]

    # -- the emulated channel --------------------------------------------------------
    def _frames_of(self, rec: TurnRecord, deadline: float) -> list[bytes]:
        """The sender's frames of one turn, in its order, waiting for them to arrive."""
        want = list(rec.digests)
        key = (rec.tick, rec.sender)
        with self._lock:
            while True:
                have = {frame_digest(f): f for f in self._tagged.get(key, [])}
                if all(d in have for d in want):
                    got = self._tagged.pop(key, [])
                    # Anything else under that tag is not what the sender sent.
                    extra = [f for f in got if frame_digest(f) not in set(want)]
                    self._foreign.extend(extra)
                    return [have[d] for d in want]
                left = deadline - time.monotonic()
                if left <= 0:
                    missing = sum(d not in have for d in want)
                    raise TimeoutError(
                        f"radio: {missing} frame(s) of aircraft {rec.sender} at tick "
                        f"{rec.tick} never arrived"
                    )
                self._lock.wait(min(left, 0.5))

    def replay(self, records: Sequence[TurnRecord], *, timeout_s: float) -> None:
        """Feed the other senders' turns (world order) into the emulated channel."""
        deadline = time.monotonic() + timeout_s
        for rec in records:
            if rec.sender == self.own_id:
                continue
            if self._cut(rec.t, rec.sender, self.own_id):
                with self._lock:
                    self._tagged.pop((rec.tick, rec.sender), None)
                continue
            frames = self._frames_of(rec, deadline) if rec.digests else []
            # As the in-process loop does for that sender: its delivery first (which
            # advances the channel under the previous positions), then its send.
            self.model.deliver(rec.t, rec.sender)
            self.model.send(rec.t, rec.sender, frames, rec.positions)

    def catch_up(self, t: float, dt_s: float, positions: np.ndarray | None) -> None:
        """Real-time clock: feed every other sender's frames heard so far (tick order).

        Without the world's turn order the channel is fed in the order the frames'
        ticks say, at their ticks' times (never before the channel's own clock), with
        the latest true positions the world sent: an emulation as good as a receiver
        can make it, not a replica of the in-process run.
        """
        with self._lock:
            ready = sorted(k for k in self._tagged if k[0] * dt_s <= t + 1e-9)
            batches = [(k, self._tagged.pop(k)) for k in ready]
        for (tick, sender), frames in batches:
            if self._cut(tick * dt_s, sender, self.own_id):
                continue
            when = max(tick * dt_s, self.model.last_time)
            self.model.deliver(when, sender)
            self.model.send(when, sender, frames, positions)

    def deliver(self, t: float) -> list[bytes]:
        """What has arrived for the own aircraft by ``t``: the channel's, then foreign."""
        out = self.model.deliver(t, self.own_id)
        with self._lock:
            foreign, self._foreign = self._foreign, []
        return out + foreign

    def send(
        self, t: float, tick: int, frames: Sequence[bytes], positions: np.ndarray | None
    ) -> tuple[list[bytes], list[str]]:
        """Queue the own frames in the channel and put them on the air.

        Returns ``(refused, digests)``: the frames the channel's queue would not take
        (for the agent to re-mark) and the digests of everything published.
        """
        refused = self.model.send(t, self.own_id, list(frames), positions)
        digests = self.publish(tick, frames)
        return refused, digests
