"""Checks for the frozen parameter records' ``__post_init__``: one message form for all.

Each check raises :class:`~swarmsearch.errors.ParameterError` with the message
``"<Record>.<field>: expected <what>, got <value>"``, so a user who set an impossible
value (by a dotted override, a spec or a command-line option) reads which parameter
and what it accepts. Array-shape checks on function arguments are not here: a wrong
shape is a bug in the caller, and raises a plain ``ValueError``.

>>> from dataclasses import dataclass
>>> @dataclass(frozen=True)
... class Rates:
...     scan_hz: float = 12.5
...     def __post_init__(self):
...         positive(self, "scan_hz")
>>> Rates(0.0)
Traceback (most recent call last):
...
swarmsearch.errors.ParameterError: Rates.scan_hz: expected a positive number, got 0.0
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from typing import Any, NoReturn

from swarmsearch.errors import ParameterError

__all__ = [
    "fail",
    "finite",
    "fraction",
    "nonnegative",
    "one_of",
    "positive",
    "refuse",
    "share",
    "whole",
]


def _is_real(value: Any) -> bool:
    # numbers.Real takes numpy's scalars too (np.float32, np.int64), which the records
    # accepted before these checks; a bool is not a number here.
    return isinstance(value, numbers.Real) and not isinstance(value, bool)


def fail(record: object, name: str, expected: str, value: Any) -> NoReturn:
    """Raise the one-line :class:`ParameterError` for ``record.name``."""
    if isinstance(value, numbers.Number) and hasattr(value, "item"):
        value = value.item()  # a numpy scalar shown as the number, not np.float64(...)
    refuse(record, name, f"expected {expected}, got {value!r}")


def refuse(record: object, name: str, detail: str) -> NoReturn:
    """Raise :class:`ParameterError` ``"<Record>.<name>: <detail>"`` (a free-form detail).

    >>> refuse(1.5, "footprint", "expected a simple polygon, got zero area")
    Traceback (most recent call last):
    ...
    swarmsearch.errors.ParameterError: float.footprint: expected a simple polygon, got zero area
    """
    raise ParameterError(f"{type(record).__name__}.{name}: {detail}")


def positive(record: object, *names: str) -> None:
    """Each named field is a finite number > 0."""
    for name in names:
        v = getattr(record, name)
        if not (_is_real(v) and math.isfinite(v) and v > 0):
            fail(record, name, "a positive number", v)


def nonnegative(record: object, *names: str) -> None:
    """Each named field is a finite number >= 0."""
    for name in names:
        v = getattr(record, name)
        if not (_is_real(v) and math.isfinite(v) and v >= 0):
            fail(record, name, "a non-negative number", v)


def finite(record: object, *names: str) -> None:
    """Each named field is a finite number."""
    for name in names:
        v = getattr(record, name)
        if not (_is_real(v) and math.isfinite(v)):
            fail(record, name, "a finite number", v)


def share(record: object, *names: str) -> None:
    """Each named field is a number in [0, 1]."""
    for name in names:
        v = getattr(record, name)
        if not (_is_real(v) and 0.0 <= v <= 1.0):
            fail(record, name, "a share in [0, 1]", v)


def fraction(record: object, *names: str) -> None:
    """Each named field is a number in (0, 1]: a share of which some must be taken."""
    for name in names:
        v = getattr(record, name)
        if not (_is_real(v) and 0.0 < v <= 1.0):
            fail(record, name, "a share in (0, 1]", v)


def whole(record: object, name: str, *, minimum: int = 0) -> None:
    """The named field is an int >= ``minimum``."""
    v = getattr(record, name)
    if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= minimum):
        fail(record, name, f"a whole number >= {minimum}", v)


def flag(record: object, *names: str) -> None:
    """Each named field is True or False (not 1, 0 or "true")."""
    for name in names:
        v = getattr(record, name)
        if not isinstance(v, bool):
            fail(record, name, "true or false", v)


def one_of(record: object, name: str, choices: Iterable[Any]) -> None:
    """The named field is one of ``choices``."""
    choices = tuple(choices)
    v = getattr(record, name)
    if v not in choices:
        fail(record, name, "one of " + ", ".join(repr(c) for c in choices), v)
