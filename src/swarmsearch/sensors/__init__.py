"""Sensors: what an aircraft's devices report, simulated from the truth.

:func:`cast_rays` casts rays against a 2.5D height raster (DSM), and
:class:`LaserScanner` models the paper's nose-mounted Sick LD-MRS on top of it.
Sensor functions take the truth as plain arrays (DSM, GridSpec, outside height),
never a world object; the readings they return (:mod:`swarmsearch.sensors.readings`)
carry no truth.
"""

from swarmsearch.sensors.dsm_bounds import SurfaceBounds, surface_bounds
from swarmsearch.sensors.laser import LaserParams, LaserScanner
from swarmsearch.sensors.raycast import cast_rays
from swarmsearch.sensors.readings import LaserScan

__all__ = [
    "LaserParams",
    "LaserScan",
    "LaserScanner",
    "SurfaceBounds",
    "cast_rays",
    "surface_bounds",
]
