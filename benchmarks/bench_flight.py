"""Cost of flying apart: the Zenoh radio on loopback, ``fly`` against ``run``, each agent.

    python benchmarks/bench_flight.py [--part radio|fly|all] [--frames 20000]
                                      [--latency-frames 2000] [--aircraft 1 2 8]
                                      [--max-time 30] [--repeat 1] [--seed 0]

Three measurements (issue #11, "Measured"):

1. **The radio over Zenoh loopback.** Two Zenoh sessions in two processes (peer mode,
   explicit ``tcp/127.0.0.1`` endpoints, multicast scouting off:
   :class:`~swarmsearch.flight.session.SessionOptions`), the sender publishing on
   ``radio/<id>`` and the receiver subscribed to ``radio/*``, as the agents'
   :class:`~swarmsearch.flight.radio.RadioBus` do. Payloads are real frames of our
   dialect: :func:`~swarmsearch.comms.encode` of a StateReport (one frame) and of a
   200-cell TerrainUpdate (several frames), alternated. *Throughput*: a burst of
   ``--frames`` frames put back to back; frames/s = frames / (last arrival - first
   put). *Latency*: ``--latency-frames`` frames paced at 500/s (a loaded radio, not a
   burst queueing behind itself); one way, from a ``CLOCK_MONOTONIC`` stamp in the
   attachment to the receiver's callback (the clock is system-wide on Linux, so the
   two processes share it). The attachment is the RadioBus tag (tick, sender, index)
   plus that 8-byte stamp.
2. **``fly`` against ``run``**: the same mission (McKenna, ``--seed``, ``--max-time``)
   with 1, 2 and 8 aircraft, the two commands alternated (run, fly, run, fly, ...) in
   this one benchmark run, each timed as a whole process (start-up, compilation
   warm-up and output writing included; ``--no-figures``). Reported: each wall time,
   the ratio fly/run, and the real-time factors (simulated s / wall s).
3. **Each agent process during a fly**: CPU time (user + system) and peak resident
   memory (``VmHWM``), polled from ``/proc`` every 0.1 s for the fly's children whose
   command line is ``... swarmsearch agent ...`` (the last reading before the process
   exits; the agents' pids reach ``result.json`` only at the end).

The machine may be shared: quote medians over ``--repeat`` and the ratios, not single
absolute times.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing as mp
import os
import statistics
import struct
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from swarmsearch.comms import StateReport, TerrainUpdate, encode
from swarmsearch.flight.radio import tag
from swarmsearch.flight.session import SessionOptions, Topics, open_session
from swarmsearch.flight.supervisor import free_tcp_port

TEAM = f"bench{os.getpid()}"
STAMP = struct.Struct("<q")  # CLOCK_MONOTONIC ns at the put, after the RadioBus tag
LATENCY_RATE_HZ = 500.0


# -- 1. the radio ---------------------------------------------------------------------
def radio_frames(rng: np.random.Generator) -> list[bytes]:
    """Real frames of our dialect: a state report's and a 200-cell terrain update's."""
    n = 200
    t = 300.0
    update = TerrainUpdate(
        0,
        7,
        t,
        rng.choice(100 * 100, n, replace=False),
        rng.uniform(0.0, 12.0, n),
        10.0 ** rng.uniform(-4.0, 0.0, n),
        t - rng.uniform(0.0, 1.0, n),
        grid_id=4242,
    )
    state = StateReport(0, 8, t, (50.0, 60.0, 22.86), (6.1, 0.2, 0.0), 0.03)
    return list(encode(state)) + list(encode(update))


def _receiver(listen: str, team: str, conn) -> None:
    """Child process: subscribe to radio/*, stamp every arrival, hand the stamps back."""
    session = open_session(SessionOptions(listen=[listen]))
    arrivals: list[tuple[int, bytes, int]] = []

    def on_sample(sample) -> None:
        now = time.monotonic_ns()
        att = sample.attachment
        arrivals.append((now, b"" if att is None else bytes(att.to_bytes()), len(sample.payload)))

    sub = session.declare_subscriber(Topics(team).radio("*"), on_sample)
    conn.send("ready")
    try:
        while True:
            cmd = conn.recv()
            if cmd == "stop":
                break
            # cmd = (phase, expected frames, timeout s): wait for them, return and clear.
            _, expected, timeout_s = cmd
            deadline = time.monotonic() + timeout_s
            while len(arrivals) < expected and time.monotonic() < deadline:
                time.sleep(0.002)
            time.sleep(0.05)  # anything straggling (there should be nothing extra)
            got, arrivals[:] = list(arrivals), []
            conn.send(got)
    finally:
        sub.undeclare()
        session.close()


def bench_radio(n_burst: int, n_latency: int, seed: int) -> dict:
    """Throughput of a burst and one-way latency of paced frames, two processes."""
    frames = radio_frames(np.random.default_rng(seed))
    listen = f"tcp/127.0.0.1:{free_tcp_port()}"
    ctx = mp.get_context("spawn")
    parent, child = ctx.Pipe()
    proc = ctx.Process(target=_receiver, args=(listen, TEAM, child), daemon=True)
    proc.start()
    session = None
    try:
        if not parent.poll(30.0) or parent.recv() != "ready":
            raise RuntimeError("the receiver did not start")
        session = open_session(SessionOptions(listen=["tcp/127.0.0.1:0"], connect=[listen]))
        pub = session.declare_publisher(Topics(TEAM).radio(0))
        # The route exists once the receiver's subscription has reached us: probe.
        for _ in range(200):
            pub.put(frames[0], attachment=tag(0, 0, 0) + STAMP.pack(time.monotonic_ns()))
            parent.send(("probe", 1, 0.05))
            if parent.recv():
                break
        else:
            raise RuntimeError("no route from sender to receiver after 200 probes")

        # Throughput: a burst, back to back.
        sizes = [len(frames[k % len(frames)]) for k in range(n_burst)]
        t0 = time.monotonic_ns()
        for k in range(n_burst):
            pub.put(frames[k % len(frames)], attachment=tag(k // 64, 0, k % 64))
        t_put = time.monotonic_ns()
        parent.send(("burst", n_burst, 60.0))
        burst = parent.recv()
        t_last = max(a[0] for a in burst) if burst else t_put

        # Latency: paced frames, each stamped at the put.
        period = 1.0 / LATENCY_RATE_HZ
        start = time.perf_counter()
        for k in range(n_latency):
            while time.perf_counter() < start + k * period:
                pass  # spin: sleep's granularity would make the pacing uneven
            f = frames[k % len(frames)]
            pub.put(f, attachment=tag(k, 0, 0) + STAMP.pack(time.monotonic_ns()))
        parent.send(("latency", n_latency, 30.0))
        paced = parent.recv()
        pub.undeclare()
    finally:
        if session is not None:
            session.close()
        try:
            parent.send("stop")
        except OSError:
            pass
        proc.join(10.0)
        if proc.is_alive():
            proc.kill()
            proc.join(5.0)
    lat_us = np.array([(now - STAMP.unpack(att[-STAMP.size :])[0]) / 1e3 for now, att, _ in paced])
    wall_s = (t_last - t0) / 1e9
    return {
        "frame_bytes": sorted({len(f) for f in frames}),
        "mean_frame_bytes": float(np.mean(sizes)),
        "burst_frames": n_burst,
        "burst_received": len(burst),
        "burst_put_s": (t_put - t0) / 1e9,
        "burst_s": wall_s,
        "frames_per_s": len(burst) / wall_s,
        "mbytes_per_s": sum(a[2] for a in burst) / wall_s / 1e6,
        "latency_frames": n_latency,
        "latency_received": len(paced),
        "latency_median_us": float(np.median(lat_us)),
        "latency_p99_us": float(np.percentile(lat_us, 99)),
        "latency_max_us": float(lat_us.max()),
    }


# -- 2 and 3. fly against run ---------------------------------------------------------
def _agent_children(pid: int) -> list[int]:
    """Children of ``pid`` whose command line is ``... swarmsearch agent ...``."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            cmd = (d / "cmdline").read_bytes().split(b"\0")
        except (OSError, IndexError, ValueError):
            continue
        if ppid == pid and b"agent" in cmd and b"swarmsearch" in cmd:
            out.append(int(d.name))
    return out


def _proc_reading(pid: int) -> tuple[float, int] | None:
    """(user + system CPU s, VmHWM bytes) of a live process, None if it is gone."""
    try:
        fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return None
    cpu = (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime, stime
    hwm = next(
        (int(ln.split()[1]) * 1024 for ln in status.splitlines() if ln.startswith("VmHWM")), 0
    )
    return cpu, hwm


def run_command(
    command: str, aircraft: int, max_time: float, seed: int, out: Path, fly_timeout: float
) -> dict:
    """One ``swarmsearch run`` or ``fly``, timed whole; for fly, each agent's CPU/memory."""
    argv = [
        sys.executable, "-m", "swarmsearch", command, "--scenario", "mckenna",
        "--aircraft", str(aircraft), "--seed", str(seed), "--max-time", f"{max_time:g}",
        "--no-figures", "--quiet", "--out", str(out),
    ]  # fmt: skip
    if command == "fly":
        # Eight agents starting at once on a small, busy machine can take longer than
        # fly's default wait for the first answer.
        argv += ["--timeout", f"{fly_timeout:g}"]
    agents: dict[int, tuple[float, int]] = {}
    t0 = time.perf_counter()
    proc = subprocess.Popen(argv, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, start_new_session=True)  # fmt: skip
    try:
        while proc.poll() is None:
            if command == "fly":
                for pid in _agent_children(proc.pid):
                    reading = _proc_reading(pid)
                    if reading is not None:
                        agents[pid] = reading
            time.sleep(0.1)
        wall = time.perf_counter() - t0
        err = proc.stderr.read().decode(errors="replace")
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, 9)
            proc.wait(10.0)
        proc.stderr.close()
    if proc.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} exited {proc.returncode}: {err.strip()[-500:]}")
    doc = json.loads((out / "result.json").read_text())
    return {
        "command": command,
        "aircraft": aircraft,
        "wall_s": wall,
        "sim_s": doc["sim_time_s"],
        "loop_s": doc["wall_time_s"],  # the command's own figure: the mission loop alone
        "outcome": doc["outcome"],
        "agents": [{"pid": p, "cpu_s": c, "vmhwm_mb": m / 2**20} for p, (c, m) in agents.items()],
    }


def bench_fly(
    aircraft: list[int], max_time: float, seed: int, repeat: int, fly_timeout: float
) -> list[dict]:
    """run and fly alternated for each team size, ``repeat`` pairs each."""
    rows = []
    with tempfile.TemporaryDirectory(prefix="bench_flight_") as tmp:
        for n in aircraft:
            for r in range(repeat):
                for command in ("run", "fly"):
                    out = Path(tmp) / f"{command}-{n}-{r}"
                    row = run_command(command, n, max_time, seed, out, fly_timeout)
                    row["repeat"] = r
                    rows.append(row)
                    print(
                        f"  {command:>3} {n} aircraft #{r}: {row['wall_s']:7.2f} s wall, "
                        f"{row['sim_s']:.1f} s simulated ({row['outcome']})",
                        flush=True,
                    )
    return rows


def report_fly(rows: list[dict]) -> None:
    print(
        f"\n{'aircraft':>8} {'run wall':>9} {'fly wall':>9} {'fly/run':>8} "
        f"{'run RTF':>8} {'fly RTF':>8} {'loop RTF run/fly':>17} "
        f"{'agent CPU s':>12} {'agent CPU/sim s':>15} "
        f"{'agent VmHWM MB':>15}"
    )
    for n in sorted({r["aircraft"] for r in rows}):
        run = [r for r in rows if r["aircraft"] == n and r["command"] == "run"]
        fly = [r for r in rows if r["aircraft"] == n and r["command"] == "fly"]
        ratios = [f["wall_s"] / r["wall_s"] for r, f in zip(run, fly, strict=True)]
        agents = [a for f in fly for a in f["agents"]]
        sim = statistics.median(f["sim_s"] for f in fly)
        cpu = statistics.median(a["cpu_s"] for a in agents) if agents else float("nan")
        hwm = statistics.median(a["vmhwm_mb"] for a in agents) if agents else float("nan")
        run_wall = statistics.median(r["wall_s"] for r in run)
        fly_wall = statistics.median(f["wall_s"] for f in fly)
        run_loop = statistics.median(r["loop_s"] for r in run)
        fly_loop = statistics.median(f["loop_s"] for f in fly)
        loops = f"{sim / run_loop:.2f}/{sim / fly_loop:.2f}"
        print(
            f"{n:>8} {run_wall:>8.2f}s {fly_wall:>8.2f}s {statistics.median(ratios):>8.2f} "
            f"{sim / run_wall:>8.2f} {sim / fly_wall:>8.2f} {loops:>17} "
            f"{cpu:>12.2f} {cpu / sim:>15.3f} "
            f"{hwm:>15.1f}"
        )
    print("(medians over the repeats; RTF = simulated s / wall s of the whole process; loop "
          "RTF = simulated s / the wall_time_s the command reports, the mission loop alone; "
          "agent figures: median over every agent of every fly)")  # fmt: skip


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--part", choices=("radio", "fly", "all"), default="all")
    ap.add_argument("--frames", type=int, default=20000, help="frames in the burst")
    ap.add_argument("--latency-frames", type=int, default=2000, help="paced frames timed")
    ap.add_argument("--aircraft", type=int, nargs="+", default=[1, 2, 8])
    ap.add_argument("--max-time", type=float, default=30.0, help="simulated s per mission")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeat", type=int, default=1, help="run/fly pairs per team size")
    ap.add_argument(
        "--fly-timeout", type=float, default=180.0, help="fly --timeout: the agents' wait, s"
    )
    ap.add_argument("--json", type=Path, help="also write every figure here")
    args = ap.parse_args()
    doc: dict = {}
    if args.part in ("radio", "all"):
        r = bench_radio(args.frames, args.latency_frames, args.seed)
        doc["radio"] = r
        print(
            f"Zenoh loopback radio, two processes, frames of {r['frame_bytes']} bytes "
            f"(mean {r['mean_frame_bytes']:.0f}):\n"
            f"  burst   {r['burst_received']}/{r['burst_frames']} frames in "
            f"{r['burst_s']:.3f} s: {r['frames_per_s']:,.0f} frames/s, "
            f"{r['mbytes_per_s']:.1f} MB/s (puts took {r['burst_put_s']:.3f} s)\n"
            f"  latency {r['latency_received']}/{r['latency_frames']} frames at "
            f"{LATENCY_RATE_HZ:g}/s, one way: median {r['latency_median_us']:.0f} us, "
            f"99th percentile {r['latency_p99_us']:.0f} us, max {r['latency_max_us']:.0f} us",
            flush=True,
        )
    if args.part in ("fly", "all"):
        print(
            f"\nrun against fly --lockstep, mckenna, seed {args.seed}, --max-time "
            f"{args.max_time:g}, whole processes:",
            flush=True,
        )
        rows = bench_fly(args.aircraft, args.max_time, args.seed, args.repeat, args.fly_timeout)
        doc["fly"] = rows
        report_fly(rows)
    if args.json:
        args.json.write_text(json.dumps(doc, indent=1))


if __name__ == "__main__":
    main()
