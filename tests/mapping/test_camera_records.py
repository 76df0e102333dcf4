"""The camera tracker's records: CameraMappingParams refuses bad values, its prior."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.mapping.camera_records import CameraMappingParams


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"min_depth_m": 30.0}, "min_depth_m"),
        ({"depth_prior_m": -1.0}, "depth_prior_m"),
        ({"max_tracked": 0}, "max_tracked"),
        ({"min_match_ratio": 2.0}, "min_match_ratio"),
        ({"gate_chi2": 0.0}, "gate_chi2"),
        ({"converged_sigma_m": np.nan}, "converged_sigma_m"),
    ],
)
def test_bad_parameters_are_refused(kwargs, name):
    with pytest.raises(ParameterError, match=rf"^CameraMappingParams\.{name}: expected "):
        CameraMappingParams(**kwargs)


def test_the_prior_reaches_infinity():
    p = CameraMappingParams()
    assert p.rho0 - 2 * p.sigma_rho <= 0.0
    assert 1.0 / (p.rho0 + 2 * p.sigma_rho) == pytest.approx(p.min_depth_m)
