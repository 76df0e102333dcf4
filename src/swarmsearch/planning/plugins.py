"""Mapping strategies from outside the package: the ``swarmsearch.strategies`` entry points.

A researcher's own strategy plugs in without editing swarmsearch: an installed
distribution declares, in its ``pyproject.toml``,

.. code-block:: toml

    [project.entry-points."swarmsearch.strategies"]
    mine = "my_package.planner:make_planner"

and ``swarmsearch run --strategy mine`` (or ``strategy = "mine"`` in a sweep spec) flies
it. The entry point names a *factory* with the signature of the built-in ones
(:func:`~swarmsearch.planning.strategies.make_mapping_planner` without the name)::

    factory(area_grid, *, aimpoint_params, aircraft_index, n_aircraft, swath_m)
        -> MappingStrategy

called once per aircraft; what it returns must satisfy the
:class:`~swarmsearch.planning.strategies.MappingStrategy` protocol. docs/strategies.md
has a complete example.

The plugins are found the standard way, :func:`importlib.metadata.entry_points` with
``group="swarmsearch.strategies"``, each time they are asked for (a distribution
installed while Python runs is seen; there is no private registry). A built-in name
wins over a plugin of the same name (warned once); of two plugins of one name the
first found wins (warned once). Loading happens only when a strategy is built, so a
broken plugin cannot stop a run that does not use it.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from importlib.metadata import EntryPoint, entry_points

from swarmsearch.errors import InputError

__all__ = ["ENTRY_POINT_GROUP", "load_plugin", "plugin_entry_points", "strategy_names"]

ENTRY_POINT_GROUP = "swarmsearch.strategies"
"""The entry-point group a strategy plugin declares its factory in."""

_warned: set[tuple[str, str]] = set()  # (name, entry point value) already warned about


def _warn_once(name: str, value: str, message: str) -> None:
    if (name, value) not in _warned:
        _warned.add((name, value))
        warnings.warn(message, UserWarning, stacklevel=3)


def plugin_entry_points(builtin: tuple[str, ...]) -> dict[str, EntryPoint]:
    """The installed strategy plugins by name, in name order, without those shadowed.

    Parameters
    ----------
    builtin : tuple of str
        The built-in strategy names; a plugin of one of these names is left out (and
        warned about once).

    Returns
    -------
    dict of str to importlib.metadata.EntryPoint
        Not loaded: loading is :func:`load_plugin`'s.
    """
    found: dict[str, EntryPoint] = {}
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        if ep.name in builtin:
            _warn_once(
                ep.name,
                ep.value,
                f"strategy plugin {ep.name!r} ({ep.value}) is ignored: "
                f"a built-in strategy has that name",
            )
        elif ep.name in found:
            if found[ep.name].value != ep.value:
                _warn_once(
                    ep.name,
                    ep.value,
                    f"strategy plugin {ep.name!r} ({ep.value}) is ignored: "
                    f"{found[ep.name].value} has that name too",
                )
        else:
            found[ep.name] = ep
    return dict(sorted(found.items()))


def strategy_names(builtin: tuple[str, ...]) -> tuple[str, ...]:
    """The built-in names, then the installed plugins' names (sorted)."""
    return (*builtin, *plugin_entry_points(builtin))


def load_plugin(ep: EntryPoint) -> Callable[..., object]:
    """The factory an entry point names, or an :class:`InputError` naming the plugin.

    Any exception the plugin's import raises (a missing module, a syntax error, an
    error at import time) becomes a one-line error: a broken plugin is the user's
    input, not a bug in swarmsearch.
    """
    try:
        factory = ep.load()
    except Exception as exc:  # whatever the plugin's own code raises while importing
        raise plugin_error(ep, f"failed to load: {type(exc).__name__}: {exc}") from exc
    if not callable(factory):
        raise plugin_error(ep, f"is not a factory: got {type(factory).__name__}")
    return factory


def plugin_error(ep: EntryPoint, detail: str) -> InputError:
    """A one-line :class:`InputError` about plugin ``ep`` (field ``strategy``)."""
    return InputError("", "strategy", f"plugin {ep.name!r} ({ep.value}) {detail}")
