"""The one error type of the world package: a user's mistake in a scenario file."""

from __future__ import annotations


class ScenarioError(ValueError):
    """A scenario (TOML or GeoJSON) file is unreadable or says something impossible.

    ``str(error)`` is one line, ``"<file>: <field>: <detail>"``, for example
    ``village.toml: buildings[2].height: expected a positive number, got -3``,
    so a command line can print it as it is, without a traceback.

    Parameters
    ----------
    filename : str
        The file's name as the user knows it (no directory), e.g. ``"village.toml"``.
    field : str
        Dotted path of the offending field, e.g. ``"buildings[2].height"``; empty when
        the problem concerns the whole file (a syntax error, a missing file).
    detail : str
        What was expected and what was found.

    >>> str(ScenarioError("a.toml", "area.min", "expected a list of 2 numbers, got 3"))
    'a.toml: area.min: expected a list of 2 numbers, got 3'
    """

    def __init__(self, filename: str, field: str, detail: str) -> None:
        # One line whatever the parts hold: a line break would split the CLI message.
        self.filename = " ".join(str(filename).split())
        self.field = " ".join(str(field).split())
        self.detail = " ".join(str(detail).split())
        parts = [p for p in (self.filename, self.field, self.detail) if p]
        super().__init__(": ".join(parts))
