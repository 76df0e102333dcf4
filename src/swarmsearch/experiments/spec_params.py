"""The parameters of a spec's ``[grid]`` and ``[fixed]``: their names and their checks.

:data:`PARAMETER_KEYS` are the plain keys a spec may give (the table of
:mod:`swarmsearch.experiments.spec`); :func:`check_value` checks one value of one key
where it stands in the file, :func:`check_points` builds each point's network and
dotted parameters once, as the run will, and :func:`check_overrides` applies dotted
parameters to default records. Every mistake is a one-line
:class:`~swarmsearch.experiments.spec.SpecError` through the spec's
:class:`~swarmsearch.inputs.Reader`.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from typing import Any, Protocol

from swarmsearch.errors import InputError, ParameterError
from swarmsearch.experiments.spec_keys import canonical_json
from swarmsearch.inputs import Reader, is_number


class _SpecPoints(Protocol):
    """What :func:`check_points` reads of a :class:`~swarmsearch.experiments.spec.Spec`
    (a protocol, so this module need not import the one that imports it)."""

    @property
    def scenarios(self) -> Sequence[str]: ...

    def points(self) -> Iterable[dict[str, Any]]: ...


__all__ = [
    "MOTION_KEYS",
    "PARAMETER_KEYS",
    "check_overrides",
    "check_points",
    "check_value",
    "strategy_names",
]

PARAMETER_KEYS: tuple[str, ...] = (
    "speed_fts",
    "speed_mps",
    "aircraft",
    "strategy",
    "search",
    "sensors",
    "network",
    "loss",
    "latency",
    "bandwidth",
    "max_time",
    "until",
    "fugitive_emerges",
    "fugitive_moves",
    "fugitive_speed",
    "fugitive_rate",
    "search_while_mapping",
    "nav",
    "fugitive",
)
"""The plain (undotted) keys allowed in ``[grid]`` and ``[fixed]``."""

MOTION_KEYS = ("fugitive_speed", "fugitive_rate")
"""Keys that describe a moving fugitive: a point with one needs ``fugitive_moves = true``."""


def strategy_names() -> tuple[str, ...]:
    """The mapping strategies a spec may name (``"voronoi"``, the paper's, first), with
    the installed ``swarmsearch.strategies`` plugins' names after the built-ins."""
    from swarmsearch.planning.strategies import strategy_names as names

    return names()


def _one_of(
    r: Reader, value: Any, where: str, choices: Sequence[str], expected: str | None = None
) -> None:
    """A string among ``choices``, else the line ``expected`` (default: the choices)."""
    if not isinstance(value, str) or value not in choices:
        r.expect(where, expected or f"one of {', '.join(map(repr, choices))}", value)


def check_value(r: Reader, key: str, value: Any, where: str) -> None:
    """Check one plain parameter's value (dotted ones are checked per point)."""
    if key in ("speed_fts", "speed_mps", "max_time", "bandwidth"):
        r.number(value, where, sign="positive")
    elif key == "aircraft":
        from swarmsearch.sim.runspec import MAX_TEAM, TEAM_SIZES

        if r.whole(value, where, minimum=1) > MAX_TEAM:
            r.expect(where, TEAM_SIZES, value)
    elif key == "loss":
        if not (is_number(value) and 0 <= value <= 1):
            r.expect(where, "a probability in [0, 1]", value)
    elif key == "latency":
        r.number(value, where, sign="nonnegative", expected="a number of seconds >= 0")
    elif key == "strategy":
        _one_of(r, value, where, strategy_names())
    elif key == "search":
        from swarmsearch.planning.allocation import SEARCH_RULES

        _one_of(r, value, where, SEARCH_RULES)
    elif key == "network":
        from swarmsearch.comms.presets import PRESETS

        _one_of(r, value, where, PRESETS, f"a network preset, one of {', '.join(PRESETS)}")
    elif key == "until":
        from swarmsearch.sim.runspec import UNTIL

        _one_of(r, value, where, UNTIL)
    elif key == "fugitive_emerges":
        from swarmsearch.sim.runspec import FUGITIVE_EMERGES

        _one_of(r, value, where, FUGITIVE_EMERGES)
    elif key in ("fugitive_moves", "search_while_mapping"):
        if not isinstance(value, bool):
            r.expect(where, "true or false", value)
    elif key == "fugitive_speed":
        r.number(value, where, sign="positive", expected="a positive number of m/s")
    elif key == "fugitive_rate":
        r.number(value, where, sign="nonnegative", expected="a number of decisions per s >= 0")
    elif key == "fugitive":
        from swarmsearch.world import FUGITIVE_CHOICES

        index = isinstance(value, int) and not isinstance(value, bool) and value >= 0
        if not (index or (isinstance(value, str) and value in FUGITIVE_CHOICES)):
            r.expect(where, 'a building index >= 0, "seed" or "none"', value)
    elif key == "nav":
        from swarmsearch.sim.navigation import NAVIGATION_PRESETS

        presets = ", ".join(NAVIGATION_PRESETS)
        _one_of(r, value, where, NAVIGATION_PRESETS, f"a navigation preset, one of {presets}")
    elif key == "sensors":
        from swarmsearch.world import SENSOR_KINDS

        kinds = value.split(",") if isinstance(value, str) else None
        if not kinds or any(k.strip() not in SENSOR_KINDS for k in kinds):
            r.expect(
                where,
                f"a comma-separated list of {', '.join(SENSOR_KINDS)} (one per aircraft)",
                value,
            )
    elif not _plain(value):
        r.expect(where, "a finite number, string, boolean or a list of them", value)


def _plain(value: Any) -> bool:
    """Whether a dotted parameter's value is one a point can hold (and hash): no NaN."""
    if isinstance(value, list):
        return all(_plain(v) for v in value)
    return isinstance(value, str | bool) or is_number(value)


def check_points(r: Reader, spec: _SpecPoints, origin: dict[str, str]) -> None:
    """Build each point's network and dotted parameters once, as the run will."""
    from swarmsearch.comms.presets import network_params
    from swarmsearch.world import load_scenario, with_fugitive

    scenarios = {s: load_scenario(s) for s in spec.scenarios}
    networks = {s: sc.network for s, sc in scenarios.items()}
    hiding: set[str] = set()
    seen: set[str] = set()
    for point in spec.points():
        motion = [k for k in MOTION_KEYS if k in point]
        if motion and point.get("fugitive_moves") is not True:
            needs = "applies only to a fugitive who moves (fugitive_moves = true)"
            r.fail(origin[motion[0]], needs)
        if "fugitive" in point:
            probe = canonical_json([point["scenario"], point["fugitive"]])
            if probe not in hiding:
                hiding.add(probe)
                try:
                    with_fugitive(scenarios[point["scenario"]], point["fugitive"])
                except ParameterError as exc:
                    r.fail(origin["fugitive"], f"{exc} (scenario {point['scenario']})")
        net = {k: point[k] for k in ("network", "loss", "latency", "bandwidth") if k in point}
        dotted = {k: v for k, v in point.items() if "." in k}
        probe = canonical_json([point["scenario"], net, dotted])
        if probe in seen:
            continue
        seen.add(probe)
        table = dict(networks[point["scenario"]])
        if "network" in net:
            table["preset"] = net["network"]
        try:
            network_params(
                table,
                loss=net.get("loss"),
                latency=net.get("latency"),
                bandwidth=net.get("bandwidth"),
            )
        except (InputError, ParameterError) as exc:
            keys = [k for k in net if k != "network"] or ["network"]
            r.fail(origin[keys[0]], f"{exc} (for {canonical_json(net)})")
        try:
            check_overrides(dotted)
        except InputError as exc:  # an unknown key or a wrong type: it names the key
            r.fail(origin.get(exc.field, "fixed"), exc.detail)
        except ValueError as exc:  # a ParameterError; some records still raise ValueError
            msg = str(exc)
            # The key the message is about: named whole, else by its field's name.
            named = [k for k in dotted if k in msg] or [
                k for k in dotted if k.partition(".")[2] in msg
            ]
            bad = (named or list(dotted) or [""])[0]
            r.fail(origin.get(bad, "fixed"), msg)


def check_overrides(overrides: Mapping[str, Any]) -> None:
    """Check dotted parameters by applying them to default instances of their records.

    An unknown key or a value of the wrong type is an
    :class:`~swarmsearch.errors.InputError` naming the key in its ``field``; a value
    the record refuses is its :class:`~swarmsearch.errors.ParameterError`.

    The overrides are applied the way :class:`~swarmsearch.sim.simulation.Simulation`
    applies them; checks that need a whole mission (a ``sim.dt_s`` that does not
    divide the laser's scan period) fail at run time instead.

    >>> check_overrides({"search.standoff_m": 7.0})
    >>> check_overrides({"search.stand_off": 7.0})  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    swarmsearch.errors.InputError: search.stand_off: unknown parameter (did you mean ...)
    """
    if not overrides:
        return
    from swarmsearch.agent import AgentConfig
    from swarmsearch.sim.overrides import (
        apply_agent_overrides,
        group_overrides,
        plain_target_classes,
        replace_fields,
    )

    groups = group_overrides(overrides)
    for head, cls in plain_target_classes().items():
        if head in groups:
            replace_fields(cls(), groups[head], where=head)
    agent = AgentConfig(aircraft_id=0, area_min=(0.0, 0.0), area_max=(1.0, 1.0), speed_mps=1.0)
    apply_agent_overrides(agent, groups)
