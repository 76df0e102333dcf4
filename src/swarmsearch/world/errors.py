"""The one error type of the world package: a user's mistake in a scenario file."""

from __future__ import annotations

from swarmsearch.errors import InputError


class ScenarioError(InputError):
    """A scenario (TOML or GeoJSON) file is unreadable or says something impossible.

    ``str(error)`` is one line, ``"<file>: <field>: <detail>"``, for example
    ``village.toml: buildings[2].height: expected a positive number, got -3``,
    so a command line can print it as it is, without a traceback
    (see :class:`swarmsearch.errors.InputError`).

    >>> str(ScenarioError("a.toml", "area.min", "expected a list of 2 numbers, got 3"))
    'a.toml: area.min: expected a list of 2 numbers, got 3'
    """
