"""Unit conversions at the edges (scenario files, CLI). Inside, everything is SI."""

from __future__ import annotations

import math

from swarmsearch.paper import FT_M


def ft_to_m(value_ft: float) -> float:
    """Feet to metres."""
    return value_ft * FT_M


def m_to_ft(value_m: float) -> float:
    """Metres to feet."""
    return value_m / FT_M


def deg_to_rad(value_deg: float) -> float:
    """Degrees to radians."""
    return math.radians(value_deg)


def rad_to_deg(value_rad: float) -> float:
    """Radians to degrees."""
    return math.degrees(value_rad)
