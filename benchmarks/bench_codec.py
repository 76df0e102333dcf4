"""Throughput of the comms codec and wire cost per changed terrain cell.

Scene: terrain updates as an aircraft sends them, from a 2.5D map over the McKenna
search area with margin (100 x 100 cells at the paper's 10 ft resolution): ``n``
changed cells drawn without replacement, heights 0..12 m (street to roof), variances
1e-4..1 m^2 (log-uniform), observed within the last second. A laser scan changes a
few hundred cells, so updates of 50, 200, 500 and 1,500 cells cover one scan to a few
scans batched. Each update is encoded to MAVLink 2 frames and decoded back with a
fresh :class:`~swarmsearch.comms.codec.Decoder` (datagram mode, as from the network).
A state report (the other frequent message) is timed the same way.

Decoding is memoised by the frames' bytes across decoders (every receiver of a
broadcast gets the same frame), so ``dec msg/s`` times a receiver after the first;
``cold msg/s`` empties the memo first: the first receiver, and all a two-aircraft team
ever does.

Reported: messages/s and wire MB/s for encode, decode (memoised and cold) and both;
bytes on the wire per cell; and how many changed cells per second fit the two link presets.

Run: ``.venv/bin/python benchmarks/bench_codec.py [--repeat N]``
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from swarmsearch.comms import (
    PRESETS,
    Decoder,
    StateReport,
    TerrainUpdate,
    encode,
)
from swarmsearch.comms import decoder as _decoder

GRID_CELLS = 100 * 100
SIZES = (50, 200, 500, 1500)


def terrain_update(n: int, rng: np.random.Generator, seq: int) -> TerrainUpdate:
    t = 300.0
    return TerrainUpdate(
        0,
        seq,
        t,
        rng.choice(GRID_CELLS, n, replace=False),
        rng.uniform(0.0, 12.0, n),
        10.0 ** rng.uniform(-4.0, 0.0, n),
        t - rng.uniform(0.0, 1.0, n),
        grid_id=4242,
    )


def timed(fn, repeat: int) -> float:
    """Best of 5 runs of ``repeat`` calls, seconds per call."""
    best = np.inf
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(repeat):
            fn()
        best = min(best, (time.perf_counter() - t0) / repeat)
    return best


def cold_decode(frames: list[bytes]) -> list:
    """Decode with the parse memo emptied first (what the first receiver pays)."""
    _decoder._PARSED.clear()
    return Decoder().feed_frames(frames)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50, help="calls per timing run")
    args = ap.parse_args()
    rng = np.random.default_rng(0)

    print(
        f"{'message':>22} {'frames':>6} {'bytes':>6} {'B/cell':>6} "
        f"{'enc msg/s':>10} {'dec msg/s':>10} {'cold msg/s':>10} {'both msg/s':>10} "
        f"{'both MB/s':>9}"
    )
    for n in SIZES:
        msg = terrain_update(n, rng, seq=n)
        frames = encode(msg)
        nbytes = sum(map(len, frames))
        (back,) = Decoder().feed_frames(frames)
        assert back.n_cells == n
        t_enc = timed(lambda msg=msg: encode(msg), args.repeat)
        t_dec = timed(lambda frames=frames: Decoder().feed_frames(frames), args.repeat)
        t_cold = timed(lambda frames=frames: cold_decode(frames), args.repeat)
        both = t_enc + t_dec
        print(
            f"{f'terrain, {n} cells':>22} {len(frames):>6} {nbytes:>6} {nbytes / n:>6.2f} "
            f"{1 / t_enc:>10.0f} {1 / t_dec:>10.0f} {1 / t_cold:>10.0f} {1 / both:>10.0f} "
            f"{nbytes / both / 1e6:>9.2f}"
        )

    state = StateReport(0, 1, 300.0, (50.0, 60.0, 22.86), (6.1, 0.2, 0.0), 0.03)
    sf = encode(state)
    t_enc = timed(lambda: encode(state), args.repeat * 20)
    t_dec = timed(lambda: Decoder().feed_frames(sf), args.repeat * 20)
    t_cold = timed(lambda: cold_decode(sf), args.repeat * 20)
    both = t_enc + t_dec
    print(
        f"{'state report':>22} {1:>6} {len(sf[0]):>6} {'':>6} {1 / t_enc:>10.0f} "
        f"{1 / t_dec:>10.0f} {1 / t_cold:>10.0f} {1 / both:>10.0f} "
        f"{len(sf[0]) / both / 1e6:>9.2f}"
    )

    full = encode(terrain_update(26 * 50, rng, seq=1))
    per_cell = sum(map(len, full)) / (26 * 50)
    print(f"\nwire cost of full fragments: {per_cell:.2f} bytes per cell")
    for name in ("serial-900mhz", "ethernet-11mbps"):
        bw = PRESETS[name].bandwidth_bps
        print(f"{name}: {bw / 8 / per_cell:,.0f} changed cells/s fill the whole channel")


if __name__ == "__main__":
    main()
