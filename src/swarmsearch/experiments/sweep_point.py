"""One run of a sweep: fly one point of a spec and flatten its result into a row.

:func:`run_point` builds the point's simulation as the command line builds a run
(:func:`swarmsearch.sim.build.build_simulation` of
:meth:`~swarmsearch.sim.runspec.RunSpec.from_point`), flies it, and returns the flat
row: the point's parameters, the :data:`RESOLVED_PARAMETERS`, the :data:`METRICS` read
from the run's ``result.json`` document, and ``error``. A run that raises is recorded
in the row, never raised, so one bad point cannot stop a sweep. It runs on a Dask
worker; the session that submits it is :mod:`swarmsearch.experiments.sweep`, the table
of the rows :mod:`swarmsearch.experiments.sweep_table`.
"""

from __future__ import annotations

import time
import traceback
from collections.abc import Mapping, Sequence
from typing import Any

from swarmsearch.experiments.spec import point_key
from swarmsearch.fileio import plain_json
from swarmsearch.paper import FT_M

__all__ = ["METRICS", "MOTION_METRICS", "RESOLVED_PARAMETERS", "run_point"]

RESOLVED_PARAMETERS: tuple[str, ...] = (
    "scenario",
    "scenario_name",
    "seed",
    "speed_mps",
    "speed_fts",
    "aircraft",
    "strategy",
    "sensor",
    "network",
    "max_time",
    "fugitive_emerges",
)
"""Parameter columns every row has, resolved from the point and the defaults:
``sensor`` is the team's sensors in the spec's form (``"camera,laser"``, the last
repeated), ``network`` the preset's name, ``max_time`` the time limit in seconds."""

METRICS: tuple[str, ...] = (
    "outcome",
    "stop_reason",
    "mapping_time_s",
    "mission_time_s",
    "sim_time_s",
    "wall_time_s",
    "observed_fraction",
    "recall",
    "precision",
    "mean_iou",
    "outline_mean_iou",
    "split_errors",
    "merge_errors",
    "center_error_m_mean",
    "heading_error_deg_mean",
    "buildings_truth",
    "buildings_detected",
    "fugitive_building",
    "found_time_s",
    "found_by",
    "separation_min_m",
    "separation_commanded_m",
    "separation_time_below_s",
    "comms_messages",
    "comms_bytes",
    "comms_bytes_per_s",
    "comms_dropped",
    "decode_errors",
    "terrain_cells_per_update_mean",
    "distance_flown_m_total",
)
"""Metric columns of a row, from the run's ``result.json`` (None where it has none).
``wall_time_s`` is the whole run on its worker (world, set-up and simulation)."""

MOTION_METRICS: tuple[str, ...] = (
    "fugitive_speed_mps",
    "fugitive_move_rate_per_s",
    "fugitive_move_count",
    "fugitive_refused_seen",
    "fugitive_time_in_open_s",
    "fugitive_sightings",
    "fugitive_found",
    "fugitive_found_how",
    "fugitive_running_at_end",
    "fugitive_in_sight_fraction",
    "fugitive_reopened_places",
)
"""Columns of a run whose fugitive moves (``fugitive_moves``), from ``fugitive.moving``
in its ``result.json`` (docs/fugitive.md): his speed (m/s) and decision rate (per s),
his runs started and the decisions he gave up because he would have been seen, his
time in the open (s), the sightings, whether and how (``open`` or ``inside``) he was
found, whether he was running at the end, the share of the hold after the find in
which he was in sight, and the places the team's belief opened again (summed over the
aircraft). A row has them only when its run has that block: the paper's runs keep
their columns."""


def _speeds(point: Mapping[str, Any]) -> dict[str, float]:
    if "speed_mps" in point:
        return {"speed_mps": point["speed_mps"], "speed_fts": point["speed_mps"] / FT_M}
    return {"speed_mps": point["speed_fts"] * FT_M, "speed_fts": point["speed_fts"]}


def _compact_sensors(kinds: Sequence[str]) -> str:
    """Per-aircraft sensors in the spec's form: trailing repeats dropped."""
    kinds = list(kinds)
    while len(kinds) > 1 and kinds[-1] == kinds[-2]:
        kinds.pop()
    return ",".join(kinds)


def _simulation(point: Mapping[str, Any], row: dict[str, Any]):
    """The point's Simulation, built as the CLI builds one; fills the resolved
    parameters into ``row``."""
    from swarmsearch.sim.build import build_simulation
    from swarmsearch.sim.runspec import RunSpec

    sim = build_simulation(RunSpec.from_point(point))
    row.update(
        scenario_name=sim.world.scenario.name,
        aircraft=len(sim.agents),
        strategy=sim.strategy,
        sensor=_compact_sensors(["+".join(s) for s in sim.sensors]),
        network=sim.setup.network_preset,
        max_time=sim.config.max_time_s,
        fugitive_emerges=sim.config.fugitive_emerges,
    )
    return sim


def _metrics(d: Mapping[str, Any]) -> dict[str, Any]:
    """The row's metrics from a ``result.json`` document."""
    b, f, s, c = d["buildings"], d["fugitive"], d["separation"], d["comms"]
    return {
        "outcome": d["outcome"],
        "stop_reason": d["stop_reason"],
        "mapping_time_s": d["mapping_time_s"],
        "mission_time_s": d["mission_time_s"],
        "sim_time_s": d["sim_time_s"],
        "observed_fraction": d["observed_fraction"],
        "recall": b.get("recall"),
        "precision": b.get("precision"),
        "mean_iou": b.get("mean_iou"),
        "outline_mean_iou": b.get("outline_mean_iou"),
        "split_errors": b.get("split_errors"),
        "merge_errors": b.get("merge_errors"),
        "center_error_m_mean": b.get("center_error_m_mean"),
        "heading_error_deg_mean": b.get("heading_error_deg_mean"),
        "buildings_truth": len(b["truth"]),
        "buildings_detected": None if b["detected"] is None else len(b["detected"]),
        "fugitive_building": f["building"],
        "found_time_s": f["found_time_s"],
        "found_by": f["found_by"],
        "separation_min_m": s["min_m"],
        "separation_commanded_m": s["commanded_m"],
        "separation_time_below_s": s["time_below_commanded_s"],
        "comms_messages": c["messages"],
        "comms_bytes": c["bytes"],
        "comms_bytes_per_s": c["bytes_per_s_mean"],
        "comms_dropped": c["dropped"],
        "decode_errors": c["decode_errors"],
        "terrain_cells_per_update_mean": c["cells_per_terrain_update_mean"],
        "distance_flown_m_total": float(sum(d["distance_flown_m"])),
        **_motion_metrics(f.get("moving")),
    }


def _motion_metrics(m: Mapping[str, Any] | None) -> dict[str, Any]:
    """The :data:`MOTION_METRICS` of a ``fugitive.moving`` block (none without one)."""
    if m is None:
        return {}
    reopened = m.get("reopened_places")
    return {
        "fugitive_speed_mps": m["speed_mps"],
        "fugitive_move_rate_per_s": m["move_rate_per_s"],
        "fugitive_move_count": m["moves"],
        "fugitive_refused_seen": m["refused_seen"],
        "fugitive_time_in_open_s": m["time_in_open_s"],
        "fugitive_sightings": m["sightings"],
        "fugitive_found": m["found"],
        "fugitive_found_how": m["found_how"],
        "fugitive_running_at_end": m["running_at_end"],
        "fugitive_in_sight_fraction": m["in_sight_fraction"],
        "fugitive_reopened_places": (
            None if reopened is None else sum(x for x in reopened if x is not None)
        ),
    }


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_point(
    point: Mapping[str, Any], *, full: bool = False, record: str | None = None
) -> dict[str, Any]:
    """Fly one point of a spec and return its flat row; never raises for a failed run.

    Parameters
    ----------
    point : mapping
        One of :meth:`Spec.points() <swarmsearch.experiments.spec.Spec.points>`.
    full : bool
        Also return the run's ``result.json`` document under ``"result"`` (or, for a
        failed run, the traceback under ``"traceback"``): the run file's content.
    record : str, optional
        Write a Rerun recording of the run to this ``.rrd`` path (the view extra).

    Returns
    -------
    dict
        The point's parameters, ``key``, the :data:`RESOLVED_PARAMETERS`, the
        :data:`METRICS` (and :data:`MOTION_METRICS` for a fugitive who moves) and
        ``error``: ``""`` on success, else ``"Type: message"`` (with ``outcome`` ``""``
        and the metrics None).
    """
    wall0 = time.perf_counter()
    row: dict[str, Any] = {**point, "key": point_key(point)}
    row.update(dict.fromkeys(METRICS))
    extra: dict[str, Any] = {}
    try:
        row.update(_speeds(point))
        sim = _simulation(point, row)
        if record is not None:
            from swarmsearch.viz.rerun_log import RerunRecorder

            sim.observers.append(RerunRecorder(record))
        result = sim.run()
        doc = result.to_dict()
        row.update(_metrics(doc))
        row["error"] = ""
        if full:
            extra["result"] = doc
    except Exception as exc:  # recorded, not raised: one bad point must not stop a sweep
        row["outcome"] = ""
        row["error"] = _one_line(exc)
        if full:
            extra["traceback"] = traceback.format_exc()
    row["wall_time_s"] = time.perf_counter() - wall0
    return plain_json({**row, **extra})
