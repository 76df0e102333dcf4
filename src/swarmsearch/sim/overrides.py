"""Parameter overrides by dotted name: ``"aimpoint.distance_weight" = 0.8``.

Experiment specs and the command line name any parameter of the frozen dataclasses
by a dotted path; this module applies such a mapping with ``dataclasses.replace``, so
every value still goes through its dataclass's validation. Targets:

=====================  ==================================================
prefix                 dataclass
=====================  ==================================================
``sim.``               :class:`~swarmsearch.sim.simulation.SimConfig`
``vehicle.``           :class:`~swarmsearch.vehicles.rotorcraft.RotorcraftParams`
``laser.``             :class:`~swarmsearch.sensors.laser.LaserParams`
``camera.``            :class:`~swarmsearch.sensors.camera.CameraParams`
``navigation.``        :class:`~swarmsearch.sim.navigation.NavigationParams`
``agent.``             :class:`~swarmsearch.agent.config.AgentConfig` (its own fields)
``aimpoint.``, ...     a parameter block of ``AgentConfig`` (``aimpoint``, ``search``,
                       ``sharing``, ``guidance``, ``avoidance``, ``height_map``,
                       ``evidence_grid``, ``link``)
=====================  ==================================================

A mistake is one line that names the dotted key: an unknown block or field, or a value
of the wrong type (a string where a number belongs, a list of the wrong length) is an
:class:`~swarmsearch.errors.InputError` whose ``field`` is the key (``"search.stand_off"``),
checked here against the field's type before the dataclass sees it; a value of the
right type that the dataclass refuses (a negative stand-off) is the dataclass's
:class:`~swarmsearch.errors.ParameterError`.
"""

from __future__ import annotations

import functools
import typing
from collections.abc import Mapping
from dataclasses import fields, is_dataclass, replace
from typing import Any, TypeVar

from swarmsearch.errors import InputError, ParameterError
from swarmsearch.inputs import is_number, show, unknown_key

T = TypeVar("T")

PLAIN_TARGETS = ("sim", "vehicle", "laser", "camera", "navigation", "agent")


def plain_target_classes() -> dict[str, type]:
    """The dataclass behind each of :data:`PLAIN_TARGETS` but ``agent`` (whose fields
    and blocks are :class:`~swarmsearch.agent.config.AgentConfig`'s), as the table
    above lists them; imported on call, so this module stays light to import."""
    from swarmsearch.sensors.camera import CameraParams
    from swarmsearch.sensors.laser import LaserParams
    from swarmsearch.sim.config import SimConfig
    from swarmsearch.sim.navigation import NavigationParams
    from swarmsearch.vehicles.rotorcraft import RotorcraftParams

    return {
        "sim": SimConfig,
        "vehicle": RotorcraftParams,
        "laser": LaserParams,
        "camera": CameraParams,
        "navigation": NavigationParams,
    }


def group_overrides(overrides: Mapping[str, Any]) -> dict[str, dict[str, Any]]:
    """Split ``{"a.b": v}`` into ``{"a": {"b": v}}``; a key without one dot is an error.

    >>> group_overrides({"search.standoff_m": 7.0, "search.min_cells": 3})
    {'search': {'standoff_m': 7.0, 'min_cells': 3}}
    >>> group_overrides({"standoff_m": 7.0})
    Traceback (most recent call last):
    ...
    swarmsearch.errors.InputError: standoff_m: expected 'block.field', e.g. 'search.standoff_m'
    """
    out: dict[str, dict[str, Any]] = {}
    for key, value in overrides.items():
        head, sep, tail = str(key).partition(".")
        if not sep or not head or not tail or "." in tail:
            raise InputError("", str(key), "expected 'block.field', e.g. 'search.standoff_m'")
        out.setdefault(head, {})[tail] = value
    return out


@functools.cache
def _field_types(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


# What a field of each plain type takes, one and many (as a message says it).
_ONE = {bool: "true or false", float: "a finite number", int: "a whole number", str: "a string"}
_MANY = {bool: "booleans", float: "finite numbers", int: "whole numbers", str: "strings"}


def _fits(hint: Any, value: Any) -> bool:
    """Whether ``value`` has the type ``hint`` (an int is a float; a bool is not a number).

    Only the types the parameter records use are checked (float, int, str, bool,
    tuples of them, parameter blocks); any other hint is left to the dataclass.
    """
    if hint is bool:
        return isinstance(value, bool)
    if hint is float:
        return is_number(value)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    if hint is str:
        return isinstance(value, str)
    if isinstance(hint, type) and is_dataclass(hint):
        return False
    if typing.get_origin(hint) is tuple:
        if not isinstance(value, list | tuple):
            return False
        args = typing.get_args(hint)
        kinds = args[:1] * len(value) if args[1:] == (Ellipsis,) else args
        return len(kinds) == len(value) and all(map(_fits, kinds, value))
    return True


def _expected(hint: Any) -> str:
    """How a message names what a field of type ``hint`` takes (see :func:`_fits`)."""
    if isinstance(hint, type) and is_dataclass(hint):
        return "a value (a parameter block's fields are set one by one)"
    if typing.get_origin(hint) is tuple:
        args = typing.get_args(hint)
        many = _MANY.get(args[0], "values")
        return f"a list of {many}" if args[1:] == (Ellipsis,) else f"a list of {len(args)} {many}"
    return _ONE[hint]


def replace_fields(obj: T, values: Mapping[str, Any], *, where: str) -> T:
    """``dataclasses.replace(obj, **values)``, each value checked against its field first.

    Lists become tuples where the field is a tuple (TOML has no tuples).

    Raises
    ------
    InputError
        An unknown field or a value of the wrong type; ``field`` is the dotted key.
    ParameterError
        The dataclass refuses a value (its own validation's message).

    >>> from swarmsearch.agent.search import SearchParams
    >>> replace_fields(SearchParams(), {"standoff_m": 7.0}, where="search").standoff_m
    7.0
    >>> replace_fields(SearchParams(), {"standoff_m": "far"}, where="search")
    Traceback (most recent call last):
    ...
    swarmsearch.errors.InputError: search.standoff_m: expected a finite number, got "far"
    """
    if not values:
        return obj
    types_ = _field_types(type(obj))
    names = [f.name for f in fields(obj)]  # type: ignore[arg-type]
    clean = {}
    for name, value in values.items():
        key = f"{where}.{name}"
        if name not in names:
            raise InputError("", key, unknown_key(name, sorted(names), what="parameter"))
        hint = types_[name]
        if not _fits(hint, value):
            raise InputError("", key, f"expected {_expected(hint)}, got {show(value)}")
        if typing.get_origin(hint) is tuple and isinstance(value, list):
            value = tuple(value)
        clean[name] = value
    try:
        return replace(obj, **clean)  # type: ignore[type-var]
    except (InputError, ParameterError):
        raise
    except ValueError as exc:
        # A record whose validation still raises a plain ValueError: the value is refused.
        raise ParameterError(str(exc)) from None


def apply_agent_overrides(config: T, groups: Mapping[str, Mapping[str, Any]]) -> T:
    """Apply ``agent.*`` and block overrides (``aimpoint.*``, ...) to an AgentConfig.

    Groups of the other targets (``sim``, ``vehicle``, ...) are skipped; an unknown
    block, or a field the run sets from its mission
    (:data:`~swarmsearch.agent.config.MISSION_FIELDS`: the id, area, speed, ...), is an
    :class:`~swarmsearch.errors.InputError` naming its first key.
    """
    from swarmsearch.agent.config import MISSION_FIELDS

    blocks = [f.name for f in fields(config) if is_dataclass(getattr(config, f.name))]  # type: ignore[arg-type]
    for head, values in groups.items():
        if head in PLAIN_TARGETS and head != "agent":
            continue
        if head == "agent":
            for name in values:
                if name in MISSION_FIELDS:
                    raise InputError(
                        "", f"agent.{name}", f"set by the run, not by a parameter override: "
                        f"{MISSION_FIELDS[name]}",
                    )  # fmt: skip
            config = replace_fields(config, values, where="agent")
        elif head in blocks:
            block = replace_fields(getattr(config, head), values, where=head)
            config = replace(config, **{head: block})  # type: ignore[type-var]
        else:
            choices = sorted(set(PLAIN_TARGETS) | set(blocks))
            key = f"{head}.{next(iter(values), '')}"
            raise InputError("", key, unknown_key(head, choices, what=f"block {head!r}"))
    return config
