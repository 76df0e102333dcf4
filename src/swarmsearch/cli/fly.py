"""``swarmsearch fly``, ``world`` and ``agent``: the mission with every brain in its own
process (see :mod:`swarmsearch.flight`)."""

from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

from swarmsearch.cli.argtypes import aircraft_id, positive_float, team_name, zenoh_endpoint
from swarmsearch.errors import InputError

COMMANDS = ("fly", "world", "agent")


def add_parsers(sub, add_mission_options) -> None:
    fly = sub.add_parser(
        "fly", help="fly one mission with the world and each aircraft's brain as processes"
    )
    add_mission_options(fly)
    _add_flight_options(fly)
    world = sub.add_parser("world", help="the world process alone (agents connect to it)")
    add_mission_options(world)
    _add_flight_options(world)
    world.add_argument(
        "--connect", action="append", default=[], metavar="ENDPOINT", type=zenoh_endpoint,
        help="Zenoh endpoint to connect to, e.g. a router's (repeatable)",
    )  # fmt: skip
    world.add_argument(
        "--zenoh-mode", choices=("peer", "client"), default="peer",
        help="peer to peer (default) or a client of a Zenoh router given in --connect",
    )  # fmt: skip
    world.add_argument(
        "--autopilot-host", default="127.0.0.1", metavar="ADDRESS",
        help="address of the autopilot UDP ports, as the agents reach it (default: 127.0.0.1)",
    )  # fmt: skip
    world.add_argument(
        "--listen", default="tcp/127.0.0.1:7447", metavar="ENDPOINT", type=zenoh_endpoint,
        help="Zenoh endpoint the agents connect to (default: tcp/127.0.0.1:7447)",
    )  # fmt: skip
    agent = sub.add_parser("agent", help="one aircraft's brain alone (connects to a world)")
    agent.add_argument("--id", type=aircraft_id, required=True, help="aircraft id (0-based)")
    agent.add_argument(
        "--connect", action="append", default=[], metavar="ENDPOINT", type=zenoh_endpoint,
        help="Zenoh endpoint of the world or a router (repeatable)",
    )  # fmt: skip
    agent.add_argument(
        "--listen", action="append", default=None, metavar="ENDPOINT", type=zenoh_endpoint,
        help="Zenoh endpoint to listen on (default: tcp/127.0.0.1:0)",
    )  # fmt: skip
    agent.add_argument("--team", default="team", type=team_name,
                       help="team name in the topics (default: team)")  # fmt: skip
    agent.add_argument("--die-with", type=int, default=None, metavar="PID",
                       help=argparse.SUPPRESS)  # fly: end with this parent  # fmt: skip
    agent.add_argument(
        "--zenoh-mode", choices=("peer", "client"), default="peer",
        help="peer to peer (default) or a client of a Zenoh router given in --connect",
    )  # fmt: skip
    agent.add_argument(
        "--key", default=None, metavar="FILE",
        help="the team's signing key (32 raw bytes or 64 hex digits), if the mission signs",
    )  # fmt: skip
    agent.add_argument("--timeout", type=positive_float, default=30.0, metavar="S",
                       help="longest wait for the world, wall s (default: 30)")  # fmt: skip


def _add_flight_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("flight")
    g.add_argument("--team", default=None, type=team_name,
                   help="team name in the topics (default: unique)")  # fmt: skip
    g.add_argument("--timeout", type=positive_float, default=30.0, metavar="S",
                   help="longest wait for an agent's answer, wall s (default: 30)")  # fmt: skip
    clock = g.add_mutually_exclusive_group()
    clock.add_argument(
        "--lockstep",
        action="store_true",
        help="a tick advances when every live agent has answered (default)",
    )
    clock.add_argument(
        "--realtime", nargs="?", type=float, const=1.0, default=None, metavar="FACTOR",
        help="pace the world to the wall clock, FACTOR simulated s per wall s (default 1); "
        "late agents are late, results vary from run to run",
    )  # fmt: skip
    g.add_argument(
        "--kill", action="append", default=[], metavar="ID@T",
        help="SIGKILL aircraft ID's agent process at simulated time T s (repeatable)",
    )  # fmt: skip
    g.add_argument(
        "--restart", action="append", default=[], metavar="ID@T",
        help="start aircraft ID's agent again (empty memory) at T s (repeatable)",
    )  # fmt: skip
    g.add_argument(
        "--partition", action="append", default=[], metavar="A,B|C,D@T1-T2",
        help="cut the radio between groups of aircraft from T1 to T2 s (repeatable)",
    )  # fmt: skip


def _partitions(specs: list[str]):
    from swarmsearch.flight.mission import Partition

    out = []
    for text in specs:
        try:
            groups_text, _, when = text.partition("@")
            t0, _, t1 = when.partition("-")
            groups = tuple(
                tuple(int(x) for x in g.split(",") if x.strip()) for g in groups_text.split("|")
            )
            if len(groups) < 2 or not all(groups):
                raise ValueError
            out.append(Partition(groups, float(t0), float(t1)))
        except ValueError:
            raise InputError("", "partition", f"expected A,B|C,D@T1-T2, got {text!r}") from None
        if not out[-1].t0_s < out[-1].t1_s:
            raise InputError("", "partition", f"expected T1 < T2 in {text!r}")
    return tuple(out)


def _faults(kills: list[str], restarts: list[str]):
    from swarmsearch.flight.world_process import Fault

    out = []
    for kind, specs in (("kill", kills), ("restart", restarts)):
        for text in specs:
            who, sep, when = text.partition("@")
            try:
                if not sep:
                    raise ValueError
                aircraft, t = int(who), float(when)
                if aircraft < 0 or not t >= 0:
                    raise ValueError
            except ValueError:
                raise InputError("", kind, f"expected ID@T (e.g. 1@60), got {text!r}") from None
            out.append(Fault(kind, aircraft, t))
    return tuple(out)


def _check_ids(n: int, faults, partitions) -> None:
    """Every aircraft a fault or a partition names is in the team of ``n`` (ids 0 to
    n - 1): one line otherwise (a kill of an aircraft that does not exist was dropped
    without a word)."""
    for f in faults:
        if f.aircraft >= n:
            raise InputError(
                "", f.kind, f"aircraft {f.aircraft} is not in the team (ids 0 to {n - 1})"
            )
    for p in partitions:
        extra = sorted(i for g in p.groups for i in g if i >= n)
        if extra:
            raise InputError(
                "", "partition", f"aircraft {extra[0]} is not in the team (ids 0 to {n - 1})"
            )


def run(args: argparse.Namespace) -> int:
    if args.command == "agent":
        return _agent(args)
    return _fly(args, spawn=args.command == "fly")


def _agent(args: argparse.Namespace) -> int:
    if args.die_with is not None:
        from swarmsearch.flight.supervisor import die_with

        die_with(args.die_with)
    from swarmsearch.flight.agent_process import run_agent
    from swarmsearch.flight.session import SessionOptions, Topics

    options = SessionOptions(
        listen=args.listen or ["tcp/127.0.0.1:0"], connect=args.connect, mode=args.zenoh_mode
    )
    signing = None
    if args.key is not None:
        from swarmsearch.comms.signing import LinkSigning, SigningKey

        signing = LinkSigning.for_team(SigningKey.load(args.key))
    return run_agent(args.id, options, Topics(args.team), signing=signing, timeout_s=args.timeout)


def _fly(args: argparse.Namespace, *, spawn: bool) -> int:
    from swarmsearch.cli.mission import _as_option, _notice, finish_run, run_spec_from_args
    from swarmsearch.cli.watch import Watch
    from swarmsearch.fileio import write_json
    from swarmsearch.flight.session import SessionOptions
    from swarmsearch.flight.supervisor import (
        AgentProcesses,
        free_tcp_port,
        terminate_as_interrupt,
    )
    from swarmsearch.flight.world_process import FlightSetup, fly_world
    from swarmsearch.sim.build import team_sensors
    from swarmsearch.sim.progress import RunProgress
    from swarmsearch.sim.warmup import warm_up

    try:
        spec = run_spec_from_args(args)
        kinds = team_sensors(spec)
    except InputError as exc:
        raise _as_option(exc) from None
    if spec.until != "mission":  # the world process ends on the brains' reports alone
        raise InputError("", "--until", f"fly flies whole missions, got {spec.until!r}")
    partitions = _partitions(args.partition)
    faults = _faults(args.kill, args.restart)
    _check_ids(len(kinds), faults, partitions)
    team = args.team or f"fly{os.getpid()}"
    listen = f"tcp/127.0.0.1:{free_tcp_port()}" if spawn else args.listen
    session = (
        SessionOptions(listen=[listen])
        if spawn
        else SessionOptions(listen=[listen], connect=args.connect, mode=args.zenoh_mode)
    )
    out = args.out or Path("out") / f"fly-{spec.scenario}-seed{spec.seed}"
    watch = Watch(args, out)
    setup = FlightSetup(
        session=session,
        team=team,
        timeout_s=args.timeout,
        partitions=partitions,
        faults=faults,
        realtime=args.realtime,
        autopilot_host=getattr(args, "autopilot_host", "127.0.0.1"),
        record=watch.agent_record(),
    )
    out.mkdir(parents=True, exist_ok=True)
    # Only the kernels of the sensors this team carries; the brains load them from the
    # cache the warm-up fills (they carry the same sensors).
    compile_s = warm_up(notice=None if args.quiet else _notice, sensors=kinds)
    terminate_as_interrupt()
    children = AgentProcesses(connect=listen, team=team, log_dir=str(out))
    processes = [{"role": "world", "pid": os.getpid(), "exit": None}]

    def start_agents(world) -> None:
        world.sim.observers.extend(watch.observers)
        # Where everything listens, for a ground station or a test to attach to.
        write_json(
            out / "flight.json",
            {
                "team": team,
                "zenoh": listen,
                "world_pid": os.getpid(),
                "autopilot": [
                    {"id": i, "host": ep.host, "port": ep.port}
                    for i, ep in enumerate(world.endpoints)
                ],
            },
        )
        key = world.sim.setup.signing_key
        if key is not None:
            # The agents load the team key from a file (never from the command line or
            # a topic): the given one, or a fresh one beside the results, 0600.
            path = spec.key_file or str(key.write(out / "team.key"))
            children.extra_args = ["--key", str(path)]
        if spawn:
            for i in range(len(world.sim.team)):
                children.start(i)
        if not args.quiet:
            watching.append(RunProgress(world.sim, spec.max_time_s, world.sim.world.scenario.name))

    watching: list[RunProgress] = []  # the world's progress, once it exists

    def progress(t: float) -> None:
        if watching:
            watching[0](t)

    try:
        result = fly_world(
            spec,
            setup,
            on_ready=start_agents,
            check_alive=children.check_alive if spawn else None,
            kill=children.kill if spawn else None,
            start=children.start if spawn else None,
            progress=progress,
        )
        children.wait_all()
    finally:
        for bar in watching:
            bar.close()
        children.reap()
        if sys.exc_info()[0] is not None:
            watch.abort()
            watch.close()
    processes[0]["exit"] = 0
    processes += children.history
    watch.merge_agent_parts(len(result.agents))
    return finish_run(
        result,
        out,
        watch,
        args,
        compile_s=compile_s,
        then=lambda paths: _add_processes(paths["result"], processes),
    )


def _add_processes(result_path: Path, processes: list[dict]) -> None:
    from swarmsearch.fileio import write_json

    doc = json.loads(Path(result_path).read_text())
    doc["processes"] = processes
    write_json(result_path, doc)
