"""Argument types shared by the subcommands: each checks one kind of value.

And the options several subcommands declare alike (``--out``).

argparse turns their ``ArgumentTypeError`` into a one-line usage error (exit status 2).
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path


def _number(text: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None


def _whole(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None


def positive_float(text: str) -> float:
    """A finite number > 0."""
    value = _number(text)
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"expected a positive number, got {text!r}")
    return value


def share(text: str) -> float:
    """A number in [0, 1]."""
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"expected a share in [0, 1], got {text!r}")
    return value


def positive_int(text: str) -> int:
    """A whole number >= 1."""
    value = _whole(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected at least 1, got {text!r}")
    return value


def seed(text: str) -> int:
    """A whole number >= 0."""
    value = _whole(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected a non-negative seed, got {text!r}")
    return value


def aircraft_id(text: str) -> int:
    """A whole number from 0 to 253 (an aircraft's 0-based id; its MAVLink system id is one
    more, and 255 is the ground station's)."""
    from swarmsearch.vehicles.autopilot_link import MAX_AIRCRAFT_ID

    value = _whole(text)
    if not 0 <= value <= MAX_AIRCRAFT_ID:
        raise argparse.ArgumentTypeError(
            f"expected an aircraft id from 0 to {MAX_AIRCRAFT_ID}, got {text!r}"
        )
    return value


_ENDPOINT = re.compile(r"[a-z][a-z0-9-]*/[^/\s].*")


def zenoh_endpoint(text: str) -> str:
    """A Zenoh endpoint, ``<protocol>/<address>`` (e.g. ``tcp/127.0.0.1:7447``).

    Only the form is checked here (Zenoh checks the rest when the session opens); a
    bare address or host:port is the usual slip, refused in one line instead of as
    Zenoh's own error from deep in its configuration."""
    if not _ENDPOINT.fullmatch(text):
        raise argparse.ArgumentTypeError(
            f"expected a Zenoh endpoint <protocol>/<address>, e.g. tcp/127.0.0.1:7447, got {text!r}"
        )
    return text


def team_name(text: str) -> str:
    """A team name for the flight's topics (:class:`~swarmsearch.flight.session.Topics`
    refuses the characters Zenoh's key expressions reserve)."""
    from swarmsearch.flight.session import Topics

    try:
        Topics(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc).removeprefix("team: ")) from None
    return text


def add_out_option(p: argparse.ArgumentParser | argparse._ArgumentGroup, default: str) -> None:
    """Declare ``--out DIR``, the output folder (None when not given).

    Parameters
    ----------
    p : ArgumentParser or argument group
        Where the option goes.
    default : str
        The help text: what the folder is and where it goes when not given.
    """
    p.add_argument("--out", type=Path, default=None, metavar="DIR", help=default)
