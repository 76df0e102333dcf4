"""The one interface every simulated sensor offers the simulator and the planners.

A sensor model reads the truth as plain arrays (a DSM and its grid) from the
aircraft's true state and returns a reading record; it also owns the two numbers the
planners and the lower bounds need about its view in level flight at a given
altitude: where it looks (the stand-off from which it views an aimpoint) and how wide
a strip it sees (its effective swath). One formula each, used by the aimpoint planner,
the lawnmower lanes and the sweep bound alike.

:class:`~swarmsearch.sensors.laser.LaserScanner` and
:class:`~swarmsearch.sensors.features.FeatureDetector` (the camera's truth side)
implement it.
"""

from __future__ import annotations

from typing import Any, Protocol, runtime_checkable

import numpy as np
from numpy.typing import NDArray

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.sensors.dsm_bounds import SurfaceBounds
from swarmsearch.vehicles.state import State

__all__ = ["Sensor"]


@runtime_checkable
class Sensor(Protocol):
    """What the simulator asks of a sensor model."""

    kind: str
    """``"laser"`` or ``"camera"``: the name scenarios and ``--sensors`` use."""

    def read(
        self,
        dsm: NDArray[np.float64],
        grid: GridSpec,
        state: State,
        t: float,
        rng: np.random.Generator,
        *,
        outside_height: float,
        bounds: SurfaceBounds | None = None,
    ) -> Any:
        """One reading at time ``t`` (s) from the true ``state`` over the truth DSM.

        ``dsm`` is the truth height raster (R, C) in metres on ``grid``;
        ``outside_height`` (m) is the surface beyond it; ``bounds`` is the DSM's
        height pyramid (:func:`~swarmsearch.sensors.raycast.surface_bounds`), built
        once per world; ``rng`` is the sensor's own generator.
        """
        ...

    def view_range_m(self, altitude_m: float) -> float:
        """Horizontal distance (m) at which it views flat ground in level flight at
        ``altitude_m`` above it: the stand-off of an aimpoint on the ground."""
        ...

    def swath_m(self, altitude_m: float) -> float:
        """Across-track width (m) of the flat ground it sees in level flight at
        ``altitude_m``: the ``w`` of the sweep bound and the lawnmower's lane spacing."""
        ...
