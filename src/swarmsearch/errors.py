"""The package's two kinds of user-facing error, and nothing else.

Every mistake a user can make ends in one of these, and the command line shows them
as one line with exit status 2. Any other exception is a bug in swarmsearch and is
allowed to surface with its traceback.

:class:`InputError`
    Something the user wrote is wrong: a scenario or spec file, a command-line option.
    It names the file (or the option), the field and what was expected.
:class:`ParameterError`
    A parameter's value is impossible (a negative resolution, a speed above the
    airframe's limit), raised by the frozen dataclasses' validation at construction.

Both subclass :class:`ValueError`, so code written against the plain ``ValueError``
of earlier releases still catches them.
"""

from __future__ import annotations

__all__ = ["InputError", "ParameterError", "one_line"]


def one_line(text: object) -> str:
    """``text`` with every run of whitespace (line breaks too) made a single space.

    >>> one_line("expected\\n  a number")
    'expected a number'
    """
    return " ".join(str(text).split())


class InputError(ValueError):
    """A mistake in the user's input: ``"<file>: <field>: <detail>"`` on one line.

    Parameters
    ----------
    file : str
        The file's name as the user knows it (no directory), e.g. ``"village.toml"``,
        or ``""`` for a command-line option.
    field : str
        Dotted path of the offending field (``"buildings[2].height"``) or the option
        (``"--speed"``); empty when the problem concerns the whole file.
    detail : str
        What was expected and what was found.

    >>> str(InputError("a.toml", "area.min", "expected a list of 2 numbers, got 3"))
    'a.toml: area.min: expected a list of 2 numbers, got 3'
    >>> str(InputError("", "--nav", "unknown preset 'gsp'"))
    "--nav: unknown preset 'gsp'"
    """

    def __init__(self, file: str, field: str, detail: str) -> None:
        # One line whatever the parts hold: a line break would split the CLI message.
        self.file = one_line(file)
        self.field = one_line(field)
        self.detail = one_line(detail)
        super().__init__(": ".join(p for p in (self.file, self.field, self.detail) if p))

    @property
    def filename(self) -> str:
        """The file's name (the name earlier releases gave :attr:`file`)."""
        return self.file


class ParameterError(ValueError):
    """An impossible parameter value, found when a parameter record is built.

    The message is one line and starts with the parameter's name, e.g.
    ``"RotorcraftParams.max_speed_mps: expected a positive number, got -1"``.

    >>> str(ParameterError("SimConfig.dt_s: expected a positive number,\\n got 0"))
    'SimConfig.dt_s: expected a positive number, got 0'
    """

    def __init__(self, message: str) -> None:
        super().__init__(one_line(message))


class FlightError(RuntimeError):
    """A flight of separate processes cannot go on: a process died or stopped answering.

    Not a bug of the code but an event of the flight (a crash, a cut link, a timeout);
    the command line shows it as one line naming the process and exits 1.
    """
