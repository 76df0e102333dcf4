"""The paper's experiment parameters (Johnson et al. 2013, Table 1), in SI.

Every default elsewhere in the package that comes from the paper refers to a name
here, so there is one place to read (and cite) them. Feet appear only in the
conversion constant.
"""

from __future__ import annotations

FT_M = 0.3048
"""One international foot in metres."""

SEARCH_SPEEDS_MPS = tuple(v * FT_M for v in (5, 10, 15, 20, 25, 30))
"""Nominal search speeds studied: 5..30 ft/s in steps of 5 (Table 1), m/s."""

DEFAULT_SPEED_MPS = 20 * FT_M
"""The speed of the paper's Fig. 10 flight path: 20 ft/s = 6.096 m/s."""

MAX_ACCEL_MPS2 = 5 * FT_M
"""Maximum horizontal acceleration: 5 ft/s^2 = 1.524 m/s^2 (Table 1)."""

MAPPING_ALTITUDE_M = 75 * FT_M
"""Mapping altitude above the ground: 75 ft = 22.86 m (Table 1)."""

SENSOR_RANGE_M = 200 * FT_M
"""Sensor range: about 200 ft = 60.96 m (Table 1)."""

MAP_RESOLUTION_M = 10 * FT_M
"""Terrain map cell size: 10 ft = 3.048 m (Table 1)."""

THRESHOLD_HEIGHT_M = 10 * FT_M
"""Building detection threshold height: 10 ft = 3.048 m (Table 1)."""

PLAN_RATE_HZ = 1.0
"""Maximum plan update rate: 1 Hz (Table 1)."""

SEARCH_AREA_M = (480 * FT_M, 530 * FT_M)
"""Search area: 480 ft x 530 ft = 146.30 m x 161.54 m (Table 1)."""

SEPARATION_M = 75 * FT_M
"""Commanded aircraft separation: 75 ft = 22.86 m, about 6 rotor diameters (Table 1)."""

GRAVITY_MPS2 = 9.80665
"""Standard gravity, m/s^2."""
