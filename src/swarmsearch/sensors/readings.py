"""What sensors hand to an agent: readings as a real device reports them.

These records carry no truth: a laser scan is ranges along known beam directions
in the body frame. The agent combines them with its own navigation estimate.
This module imports nothing from the simulator, so the agent may use it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray


@dataclass(frozen=True)
class LaserScan:
    """One scan of a multi-layer laser scanner.

    Attributes
    ----------
    t : float
        Time of the scan, s.
    ranges : ndarray of shape (N,), float64
        Measured range along each beam, metres; ``nan`` where the beam returned
        nothing within the maximum range.
    directions_body : ndarray of shape (N, 3), float64
        Unit beam directions in the body FLU frame (mount rotation applied).
    origin_body : ndarray of shape (3,)
        Position of the scanner in the body frame, metres.
    max_range : float
        The scanner's maximum range, metres (a ``nan`` beam saw nothing up to here).
    range_sigma : float
        1-sigma range noise, metres.
    """

    t: float
    ranges: NDArray[np.float64]
    directions_body: NDArray[np.float64]
    origin_body: NDArray[np.float64]
    max_range: float
    range_sigma: float

    @property
    def hit(self) -> NDArray[np.bool_]:
        """Which beams returned, shape (N,)."""
        return np.isfinite(self.ranges)
