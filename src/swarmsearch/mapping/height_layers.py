"""The 2.5D height map's parameters and the conventions of its layers.

:class:`HeightMapParams` holds the map's resolution, the parameters of its fusion
rule (:mod:`swarmsearch.mapping.height_fusion`) and of its confidence measure;
:func:`empty_height_map` gives the layers of an empty map (height ``nan``, variance
``inf``, time ``nan``: unknown) and :func:`confidence_of_variance` the confidence
``s_ref^2 / (s_ref^2 + variance)`` derived from the variance. What the layers mean,
and the map that keeps them, are in :mod:`swarmsearch.mapping.height_map`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.paper import MAP_RESOLUTION_M, THRESHOLD_HEIGHT_M
from swarmsearch.validate import fraction, nonnegative, positive

__all__ = ["HeightMapParams", "confidence_of_variance", "empty_height_map"]


@dataclass(frozen=True)
class HeightMapParams:
    """Parameters of the 2.5D height map and its fusion rule.

    Attributes
    ----------
    resolution_m : float
        Cell side, metres; the paper's 10 ft map resolution (Table 1). Used by
        :meth:`HeightMap.covering`; a map built on a given grid must match it.
    mahalanobis_threshold : float
        Gate on ``|z - h| / sqrt(s2 + s2_z)`` between fusing and treating a point as
        another surface; 2.5 as in ETH elevation_mapping.
    lower_outlier_inflation_m2 : float
        Variance added to a cell when a later scan sees a surface clearly below it
        (ETH's ``multiHeightNoise``), m^2 (>= 0). Default 0: nothing is forgotten, the
        right rule for a static world such as the paper's village. Above 0 a moved
        object is forgotten: with 0.1 m^2 one of the 10 ft threshold height goes after
        (3.048 / 2.5)^2 / 0.1 ~ 15 later scans, about a second of looking at 12.5 Hz.
        The price, measured: a 3 m cell at a roof edge holds roof and street, and a
        later view that sees only its street part (the roof edge faces away, or lies
        behind the wall) inflates the roof at every scan until the street takes the
        cell: (7.5 / 2.5)^2 / 0.1 = 90 scans, seven seconds of hovering. On the
        ``mckenna`` study (paper-table1, 120 runs) 0.1 m^2 cut roof edges off their
        buildings this way; one run kept a 2-cell roof fragment as a phantom building
        and the lowest run's mean IoU was 0.67. With 0: no phantom in 120 runs, lowest
        IoU 0.75 (README). ETH's 9e-6 m^2 suits a legged robot's centimetre cells,
        which are rarely part roof and part ground.
    min_variance_m2 : float
        Variance floor, m^2 (1 cm standard deviation).
    confidence_sigma_m : float
        ``s_ref`` of ``confidence = s_ref^2 / (s_ref^2 + variance)``: the standard
        deviation at which confidence is 1/2. Default one third of the 10 ft threshold
        height (Table 1), so a cell whose height is known to ``s_ref`` cannot cross the
        building threshold by less than a 3-sigma error.
    observed_confidence : float
        A cell is ``observed`` when its confidence is at least this, in (0, 1].
        The default 0.5 means a standard deviation of at most ``confidence_sigma_m``;
        one laser return at the sensor's full range already meets it.
    """

    resolution_m: float = MAP_RESOLUTION_M
    mahalanobis_threshold: float = 2.5
    lower_outlier_inflation_m2: float = 0.0
    min_variance_m2: float = 1e-4
    confidence_sigma_m: float = THRESHOLD_HEIGHT_M / 3.0
    observed_confidence: float = 0.5

    def __post_init__(self) -> None:
        positive(
            self, "resolution_m", "mahalanobis_threshold", "min_variance_m2", "confidence_sigma_m"
        )
        nonnegative(self, "lower_outlier_inflation_m2")
        fraction(self, "observed_confidence")

    def rule(self) -> tuple[float, float, float]:
        """``(gate, inflation, floor)`` the fusion kernels take, as floats.

        The Mahalanobis threshold, the lower-outlier inflation (m^2) and the variance
        floor (m^2): the last three arguments of every kernel of
        :mod:`swarmsearch.mapping.height_fusion`.
        """
        return (
            float(self.mahalanobis_threshold),
            float(self.lower_outlier_inflation_m2),
            float(self.min_variance_m2),
        )


# ---------------------------------------------------------------------------------------
# Pure functions on the layers
# ---------------------------------------------------------------------------------------
def empty_height_map(
    shape: tuple[int, int],
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Arrays of an empty map: height ``nan``, variance ``inf``, time ``nan``.

    >>> h, s2, t = empty_height_map((1, 2))
    >>> h, s2, t
    (array([[nan, nan]]), array([[inf, inf]]), array([[nan, nan]]))
    """
    return np.full(shape, np.nan), np.full(shape, np.inf), np.full(shape, np.nan)


def confidence_of_variance(variance: ArrayLike, sigma_ref_m: float) -> NDArray[np.float64]:
    """Confidence in [0, 1] of height variances: ``s_ref^2 / (s_ref^2 + variance)``.

    Parameters
    ----------
    variance : array_like of float, any shape
        Height variance, m^2 (``inf`` where unknown, giving 0).
    sigma_ref_m : float
        Standard deviation at which the confidence is 1/2, metres.

    Returns
    -------
    ndarray of float64, same shape

    >>> confidence_of_variance([0.0, 1.0, np.inf], 1.0)
    array([1. , 0.5, 0. ])
    """
    s = np.asarray(variance, dtype=float)
    r2 = sigma_ref_m * sigma_ref_m
    return r2 / (r2 + s)
