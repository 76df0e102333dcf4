"""The one reader of the user's TOML files: scenarios and experiment specs alike.

Both file kinds are found, read and checked the same way, and a mistake in either
becomes one line ``"<file>: <field>: <detail>"`` (an
:class:`~swarmsearch.errors.InputError` subclass the caller chooses: ``ScenarioError``
for a scenario, ``SpecError`` for a spec):

:func:`locate`
    A built-in by name or a file by path; an unknown name lists the built-ins.
:func:`read_toml`
    The file's text (UTF-8) and its parsed tables; unreadable bytes, text that is not
    UTF-8 and invalid TOML each end in one line naming the file.
:class:`Reader`
    Typed getters for the parsed values (a table, a string, a number of a sign, a
    whole number, an ``[x, y]`` point in the file's length unit, ...), each failing
    with the file and the dotted field.
:func:`show`, :func:`is_number`, :func:`unknown_key`
    A value as the user wrote it, the one number test (no booleans, finite only),
    and the "unknown key (did you mean ...?)" text, also used for dotted parameters.

>>> r = Reader("a.toml")
>>> r.number(-3, "buildings[2].height", sign="positive")
Traceback (most recent call last):
...
swarmsearch.errors.InputError: a.toml: buildings[2].height: expected a positive number, got -3
"""

from __future__ import annotations

import difflib
import json
import math
import tomllib
from collections.abc import Iterable
from importlib.resources.abc import Traversable
from pathlib import Path
from typing import Any, NoReturn

import numpy as np
from numpy.typing import NDArray

from swarmsearch.errors import InputError

__all__ = [
    "Reader",
    "builtin_names",
    "is_number",
    "locate",
    "parse_toml",
    "read_toml",
    "show",
    "unknown_key",
]

_SHOW_MAX = 60
"""Longest shown value, characters: a message must stay one readable line."""

_SIGNS = {
    "any": "a number",
    "positive": "a positive number",
    "nonnegative": "a non-negative number",
}


def show(value: Any) -> str:
    """A value as the user wrote it in TOML, at most 60 characters.

    Strings are quoted with TOML's (and JSON's) escapes, so a line break in a value
    cannot split the message; tables are ``a table``.

    >>> show(True), show("two\\nlines"), show([1, 2.5, "a"]), show({"x": 1})
    ('true', '"two\\\\nlines"', '[1, 2.5, "a"]', 'a table')
    >>> show(float("nan")), show(None), len(show(list(range(40))))
    ('nan', 'null', 60)
    """
    if isinstance(value, bool):
        text = "true" if value else "false"
    elif value is None:  # TOML has none, but GeoJSON (JSON) has null
        text = "null"
    elif isinstance(value, str):
        text = json.dumps(value, ensure_ascii=False)
    elif isinstance(value, int | float):
        text = repr(value)
    elif isinstance(value, list | tuple):
        text = "[" + ", ".join(show(v) for v in value) + "]"
    elif isinstance(value, dict):
        text = "a table"
    else:
        text = f"{type(value).__name__} {value}"
    return text if len(text) <= _SHOW_MAX else text[: _SHOW_MAX - 3] + "..."


def is_number(value: Any) -> bool:
    """Whether ``value`` is a finite int or float (a boolean is not a number here).

    >>> is_number(3), is_number(2.5), is_number(True), is_number(float("inf")), is_number("3")
    (True, True, False, False, False)
    """
    return isinstance(value, int | float) and not isinstance(value, bool) and math.isfinite(value)


def unknown_key(key: str, allowed: Iterable[str], extra: str = "", *, what: str = "key") -> str:
    """The detail for a ``what`` not in ``allowed``, with the nearest one as a hint.

    >>> unknown_key("heigth", ("center", "height"))
    "unknown key (did you mean 'height'? expected one of: center, height)"
    """
    allowed = tuple(allowed)
    near = difflib.get_close_matches(key, allowed, n=1)
    hint = f"did you mean {near[0]!r}? " if near else ""
    return f"unknown {what} ({hint}expected one of: {', '.join(allowed)}{extra})"


def builtin_names(folder: Traversable) -> list[str]:
    """The names of the ``.toml`` files in a package folder, sorted, without the suffix."""
    return sorted(
        p.name.removesuffix(".toml") for p in folder.iterdir() if p.name.endswith(".toml")
    )


def locate(
    name_or_path: str | Path, folder: Traversable, *, error: type[InputError], kind: str
) -> Path | Traversable:
    """A built-in file by name, or the file at a path, checked to exist.

    Parameters
    ----------
    name_or_path : str or Path
        A built-in's name (a file ``<name>.toml`` in ``folder``) or a path.
    folder : Traversable
        The package folder of the built-ins.
    error : type of InputError
        What to raise.
    kind : str
        What the file is, for the message (``"scenario"``, ``"spec"``).

    Raises
    ------
    InputError
        ``error``: a bare name that is neither a built-in nor a file lists the
        built-ins; a missing path or a directory says so.
    """
    if isinstance(name_or_path, str) and name_or_path in builtin_names(folder):
        return folder.joinpath(f"{name_or_path}.toml")
    path = Path(name_or_path)
    if path.is_file():
        return path
    if isinstance(name_or_path, str) and not path.suffix and path.name == name_or_path:
        raise error(
            name_or_path,
            "",
            f"unknown {kind}: not a built-in (one of {', '.join(builtin_names(folder))}) "
            "and no such file",
        )
    reason = "is a directory" if path.is_dir() else "no such file"
    raise error(path.name, "", f"cannot read the {kind} file: {reason}")


def read_toml(
    source: Path | Traversable, *, error: type[InputError], kind: str
) -> tuple[str, dict[str, Any]]:
    """A TOML file's text and its parsed tables; any failure is one ``error`` line.

    The message names the file by ``source.name``: its bytes unreadable (the OS's
    reason), not UTF-8, or not TOML (tomllib's message, with the line and column).
    """
    try:
        raw = source.read_bytes()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise error(source.name, "", f"cannot read the {kind} file: {reason}") from None
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(source.name, "", f"expected UTF-8 text, got {exc.reason}") from None
    return text, parse_toml(text, filename=source.name, error=error)


def parse_toml(text: str, *, filename: str, error: type[InputError]) -> dict[str, Any]:
    """TOML text's tables, or one ``error`` line ``"<file>: invalid TOML: ..."``.

    >>> parse_toml("a = [", filename="x.toml", error=InputError)  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    swarmsearch.errors.InputError: x.toml: invalid TOML: ... (at end of document)
    """
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(filename, "", f"invalid TOML: {exc}") from None


class Reader:
    """Typed getters for one file's raw TOML values, failing with file-and-field lines.

    Each getter takes the raw value and its dotted field (``"buildings[2].height"``)
    and returns the value checked (and, for lengths, in metres) or raises ``error``.

    Parameters
    ----------
    filename : str
        The file's name as the user knows it.
    error : type of InputError
        What every failure raises (``ScenarioError``, ``SpecError``).
    scale : float
        Metres per length unit of the file (set it once the file's ``units`` is read).
    unit : str
        That unit's name, as lengths are shown back (``"m"``, ``"ft"``).
    """

    def __init__(
        self,
        filename: str,
        error: type[InputError] = InputError,
        *,
        scale: float = 1.0,
        unit: str = "m",
    ) -> None:
        self.filename = filename
        self.error = error
        self.scale = scale
        self.unit = unit

    # -- failing ---------------------------------------------------------------------

    def fail(self, field: str, detail: str) -> NoReturn:
        """Raise ``error(filename, field, detail)``."""
        raise self.error(self.filename, field, detail)

    def expect(self, field: str, expected: str, got: Any) -> NoReturn:
        """Fail with ``"expected <expected>, got <the value as written>"``."""
        self.fail(field, f"expected {expected}, got {show(got)}")

    def missing(self, field: str, expected: str) -> NoReturn:
        """Fail for a required field that is absent."""
        self.fail(field, f"missing required field, expected {expected}")

    def unknown(self, field: str, key: str, allowed: Iterable[str], extra: str = "") -> NoReturn:
        """Fail for a key that is not allowed (see :func:`unknown_key`)."""
        self.fail(field, unknown_key(key, allowed, extra))

    def check_keys(self, table: dict[str, Any], prefix: str, allowed: Iterable[str]) -> None:
        """Fail at the first key of ``table`` not in ``allowed`` (field ``prefix + key``)."""
        allowed = tuple(allowed)
        for key in table:
            if key not in allowed:
                self.unknown(f"{prefix}{key}", key, allowed)

    # -- getters ---------------------------------------------------------------------

    def table(self, value: Any, field: str) -> dict[str, Any]:
        """A table (``[field]``)."""
        if not isinstance(value, dict):
            self.expect(field, f"a table [{field}]", value)
        return value

    def tables(self, value: Any, field: str) -> list[dict[str, Any]]:
        """An array of tables (``[[field]]`` blocks)."""
        if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
            self.expect(field, f"an array of tables ([[{field}]] blocks)", value)
        return value

    def string(self, value: Any, field: str) -> str:
        """A string, without NUL characters (no name or path holds one; a path with
        one is the operating system's ValueError)."""
        if not isinstance(value, str) or "\x00" in value:
            self.expect(field, "a string", value)
        return value

    def number(
        self, value: Any, field: str, *, sign: str = "any", expected: str | None = None
    ) -> float:
        """A finite number; ``sign`` is ``"any"``, ``"positive"`` or ``"nonnegative"``.

        ``expected`` replaces the message's ``"a positive number"`` (say, with the unit).
        """
        ok = is_number(value)
        if ok and sign == "positive":
            ok = value > 0
        elif ok and sign == "nonnegative":
            ok = value >= 0
        if not ok:
            self.expect(field, expected or _SIGNS[sign], value)
        return float(value)

    def whole(self, value: Any, field: str, *, minimum: int = 0) -> int:
        """An integer (not a boolean, not a float) >= ``minimum``."""
        if isinstance(value, bool) or not isinstance(value, int) or value < minimum:
            self.expect(field, f"a whole number >= {minimum}", value)
        return value

    def length(self, value: Any, field: str, *, sign: str = "any") -> float:
        """A length in the file's unit, returned in metres."""
        return self.number(value, field, sign=sign) * self.scale

    def vector(self, value: Any, field: str, n: int, *, sign: str = "any") -> NDArray[np.float64]:
        """A list of ``n`` finite numbers, as written (no unit conversion), shape (n,)."""
        names = {2: "[x, y]", 3: "[x, y, z]"}[n]
        what = f"a list of {n} {'positive ' if sign == 'positive' else ''}numbers {names}"
        if (
            not isinstance(value, list)
            or len(value) != n
            or not all(is_number(v) and (sign != "positive" or v > 0) for v in value)
        ):
            self.expect(field, what, value)
        return np.array(value, dtype=float)

    def point(self, value: Any, field: str, n: int = 2, *, sign: str = "any") -> NDArray:
        """A point or size of ``n`` lengths in the file's unit, returned in metres."""
        return self.vector(value, field, n, sign=sign) * self.scale

    def fmt_xy(self, xy_m: NDArray) -> str:
        """Metres shown back in the file's unit, as the user would write them."""
        v = np.asarray(xy_m, dtype=float) / self.scale
        return "[" + ", ".join(f"{c:.6g}" for c in v) + "]"
