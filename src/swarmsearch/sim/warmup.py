"""Compile the numba kernels before the timed part of a run.

Every kernel in the package is ``@njit(cache=True)``: the first process on a machine
compiles them (tens of seconds on two cores) and numba writes the machine code to its
cache (``__pycache__`` beside each source, or ``NUMBA_CACHE_DIR``); later processes
load it in milliseconds. Left alone, that compilation lands inside the first mission's
wall time and its real-time factor reports the compiler, not the simulator.

:func:`warm_up` flies the built-in ``tiny`` mission once with a laser and a camera on
one aircraft, through every mode (MAP, FIND_BLDGS, SELECT_NEXT, SEARCH, CORRAL), and
merges a cell as a teammate's terrain would be, so every kernel a mission uses is
compiled and cached, and returns the seconds numba spent compiling, measured by
numba's own ``numba:compile`` events. A stamp file keyed on the
package's sources, numba's and Python's versions records that the cache is warm, so
later processes skip the warm-up mission altogether; it is written only after a
successful warm-up, and a stale or unwritable stamp only costs one more warm-up.

A run that knows its sensors (``warm_up(sensors=...)``) compiles only their family: a
laser-only mission does not need the camera tracker's kernels (about half of the
compile time), a camera-only one not the laser's. The warm-up mission then carries
those sensors only, and a stamp per family records it; a later run with the other
family warms that one up (what they share is loaded from the cache).
"""

from __future__ import annotations

import hashlib
import os
import sys
import time
from collections.abc import Callable, Iterable
from contextlib import contextmanager
from pathlib import Path

__all__ = ["compile_seconds", "warm_up"]

_STAMP_NAME = "swarmsearch-warm-up.stamp"  # every family
_FAMILIES = frozenset({"laser", "camera"})
# The sensor families warmed up in this process (False: none yet).
_warm_in_this_process: frozenset[str] | bool = False


def _package_key() -> str:
    """A digest of what the compiled kernels depend on: every source file's path,
    size and modification time, and the numba and Python versions."""
    import numba

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(f"{numba.__version__}|{sys.version}".encode())
    for path in sorted(root.rglob("*.py")):
        st = path.stat()
        h.update(f"{path.relative_to(root)}|{st.st_size}|{st.st_mtime_ns}\n".encode())
    return h.hexdigest()


def _stamp_path(family: str | None = None) -> Path:
    # family None: the stamp of a warm-up of every family; else that family's alone.
    name = _STAMP_NAME if family is None else _STAMP_NAME.replace(".stamp", f"-{family}.stamp")
    cache_dir = os.environ.get("NUMBA_CACHE_DIR")
    if cache_dir:
        return Path(cache_dir) / name
    return Path(__file__).resolve().parents[1] / "__pycache__" / name


def _stamp_matches(key: str, family: str | None = None) -> bool:
    try:
        return _stamp_path(family).read_text().strip() == key
    except OSError:
        return False


def _families(sensors: Iterable[str] | None) -> frozenset[str]:
    """The sensor families (``laser``, ``camera``) of sensor kinds such as
    ``"laser+camera"``; every family for None."""
    if sensors is None:
        return _FAMILIES
    found = frozenset(part for kind in sensors for part in kind.split("+"))
    return (found & _FAMILIES) or _FAMILIES


def _write_stamp(key: str, family: str | None = None) -> None:
    path = _stamp_path(family)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(key + "\n")
        tmp.replace(path)  # atomic: concurrent sweep workers never read half a stamp
    except OSError:
        pass  # a read-only install: the next process warms up again, nothing worse


@contextmanager
def compile_seconds():
    """Count the wall seconds numba spends compiling inside the ``with`` block.

    Yields a one-element list whose item holds the running total (s). Nested
    compilations (a kernel calling a kernel) are counted once, at the outermost.
    """
    from numba.core import event

    total = [0.0]

    class _Timer(event.Listener):
        depth = 0
        start = 0.0

        def on_start(self, ev):
            if self.depth == 0:
                self.start = time.perf_counter()
            self.depth += 1

        def on_end(self, ev):
            self.depth -= 1
            if self.depth == 0:
                total[0] += time.perf_counter() - self.start

    with event.install_listener("numba:compile", _Timer()):
        yield total


def _warm_team_kernels() -> None:
    """Compile what a team adds to a one-aircraft mission: the recorder's pair distances,
    merging a teammate's terrain
    (:meth:`~swarmsearch.mapping.height_map.HeightMap.merge_cells`), on a 2 x 2 map,
    and the separation rule with a close teammate (:func:`~swarmsearch.planning.
    stale_reports.report_region`, :func:`~swarmsearch.planning.separation.
    stopping_clearance`, :func:`~swarmsearch.planning.separation.separation_velocity`).
    Their wrappers hand the kernels float64 / int64 C-contiguous arrays whatever they
    are given, so these are the mission's specializations."""
    import numpy as np

    from swarmsearch.geometry.grid import GridSpec
    from swarmsearch.mapping.height_layers import HeightMapParams
    from swarmsearch.mapping.height_map import HeightMap
    from swarmsearch.planning.separation import separation_velocity, stopping_clearance
    from swarmsearch.planning.stale_reports import report_region
    from swarmsearch.sim.recorder import _pair_distances

    _pair_distances(np.zeros((2, 3)), *np.triu_indices(2, 1))  # the recorder's pairs
    params = HeightMapParams()
    grid = GridSpec((0.0, 0.0), params.resolution_m, (2, 2))
    HeightMap(grid, params).merge_cells(
        np.array([0]), np.array([1.0]), np.array([0.04]), np.array([0.0])
    )
    centres, radii = report_region(
        [[10.0, 0.0]], [[0.0, 0.0]], [0.0], 1.0, max_speed_mps=6.0, max_accel_mps2=1.5
    )
    clearance = radii + stopping_clearance(
        [0.0, 0.0], [1.0, 0.0], centres, [[0.0, 0.0]],
        separation_m=20.0, response_time_s=1.0, braking_accel_mps2=1.0,
    )  # fmt: skip
    separation_velocity(
        [0.0, 0.0], [1.0, 0.0], centres, separation_m=clearance,
        own_velocity_xy=[1.0, 0.0], region_radius_m=radii,
    )  # fmt: skip


def warm_up(
    *,
    force: bool = False,
    notice: Callable[[str], None] | None = None,
    sensors: Iterable[str] | None = None,
) -> float:
    """Make sure every kernel is compiled before a timed run; the compile time (s).

    Parameters
    ----------
    force
        Fly the warm-up mission even when the stamp says the cache is warm.
    notice
        Told a line before the warm-up mission flies, and its cost after (the first run
        on a machine would otherwise sit silent while numba compiles).
    sensors
        The sensor kinds the run's aircraft carry (:data:`~swarmsearch.world.scenario.
        SENSOR_KINDS`, e.g. ``["laser", "laser"]``): only their families' kernels are
        compiled. None (default): every family (laser and camera).

    Returns
    -------
    float
        Seconds numba spent compiling (0.0 when the cache was warm, or the warm-up
        already ran in this process).
    """
    global _warm_in_this_process
    need = _families(sensors)
    warm = _warm_in_this_process or frozenset()
    if need <= warm and not force:
        return 0.0
    key = _package_key()
    if not force and (_stamp_matches(key) or all(_stamp_matches(key, family) for family in need)):
        _warm_in_this_process = warm | need
        return 0.0
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    kind = "laser+camera" if need == _FAMILIES else next(iter(need))
    spec = RunSpec(scenario="tiny", aircraft=1, sensors=(kind,), seed=0)
    if notice is not None:
        notice("warming up: compiling the numba kernels, or loading them from their cache")
    wall0 = time.perf_counter()
    with compile_seconds() as compiled:
        sim = build_simulation(spec)
        sim.run()
        for agent in sim.agents:
            # The mission only queues its laser scans in the evidence grid (they are
            # folded in when something reads it, or when the queue is full): fold them
            # in, so the insertion kernel is compiled too.
            agent.evidence_grid.flush()
        _warm_team_kernels()
    _warm_in_this_process = warm | need
    if need == _FAMILIES:
        _write_stamp(key)
    else:
        for family in need:
            _write_stamp(key, family)
    if notice is not None:
        notice(
            f"warmed up in {time.perf_counter() - wall0:.1f} s "
            f"({compiled[0]:.1f} s compiling); the run's timing leaves it out"
        )
    return compiled[0]
