"""HeightMapParams and the layers' pure helpers: the defaults, refusals, confidence."""

from __future__ import annotations

import math

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.mapping.height_layers import HeightMapParams, confidence_of_variance

P = HeightMapParams()


# -- parameters ------------------------------------------------------------------------
def test_defaults_cite_the_paper() -> None:
    assert P.resolution_m == paper.MAP_RESOLUTION_M
    assert P.mahalanobis_threshold == 2.5
    assert P.confidence_sigma_m == pytest.approx(paper.THRESHOLD_HEIGHT_M / 3)


@pytest.mark.parametrize(
    "field, value",
    [
        ("resolution_m", 0.0),
        ("resolution_m", math.inf),
        ("mahalanobis_threshold", -1.0),
        ("mahalanobis_threshold", math.nan),
        ("lower_outlier_inflation_m2", -0.1),
        ("min_variance_m2", 0.0),
        ("confidence_sigma_m", -1.0),
        ("observed_confidence", 0.0),
        ("observed_confidence", 1.5),
    ],
)
def test_params_reject_impossible_values(field: str, value: float) -> None:
    with pytest.raises(ParameterError, match=rf"^HeightMapParams\.{field}: expected "):
        HeightMapParams(**{field: value})


# -- the derived confidence ------------------------------------------------------------
def test_confidence_is_monotone_decreasing_in_variance() -> None:
    v = np.array([0.0, 1e-3, 0.1, 1.0, 10.0, np.inf])
    c = confidence_of_variance(v, 1.0)
    assert c[0] == 1.0 and c[-1] == 0.0
    assert np.all(np.diff(c) < 0)
