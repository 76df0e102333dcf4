"""RotorcraftParams: defaults from the paper, validation, with_speed, hover_state."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.errors import ParameterError
from swarmsearch.vehicles import RotorcraftParams, State, hover_state

FIELDS = [f.name for f in dataclasses.fields(RotorcraftParams)]


def test_defaults_cite_the_paper() -> None:
    p = RotorcraftParams()
    assert p.max_speed_mps == paper.DEFAULT_SPEED_MPS == pytest.approx(6.096)
    assert p.max_accel_mps2 == paper.MAX_ACCEL_MPS2 == pytest.approx(1.524)
    assert p.climb_rate_max_mps > p.descent_rate_max_mps
    assert p.yaw_rate_max_rad_s == pytest.approx(math.radians(30))
    assert p.max_tilt_rad == pytest.approx(math.radians(20))


@pytest.mark.parametrize("name", FIELDS)
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf, -math.inf])
def test_non_positive_or_non_finite_field_raises(name: str, bad: float) -> None:
    with pytest.raises(ValueError, match=rf"RotorcraftParams\.{name}: expected a positive number"):
        RotorcraftParams(**{name: bad})


@pytest.mark.parametrize("bad", ["3", None, True, (1.0,)])
def test_non_number_field_raises(bad: object) -> None:
    with pytest.raises(ParameterError, match=r"RotorcraftParams\.max_speed_mps: expected a pos"):
        RotorcraftParams(max_speed_mps=bad)  # type: ignore[arg-type]


@pytest.mark.parametrize("tilt", [math.pi / 2, 2.0, 10.0])
def test_tilt_at_or_beyond_vertical_raises(tilt: float) -> None:
    with pytest.raises(ValueError, match=r"max_tilt_rad must be below pi/2"):
        RotorcraftParams(max_tilt_rad=tilt)


def test_tilt_too_small_for_the_acceleration_raises() -> None:
    needed = math.atan(paper.MAX_ACCEL_MPS2 / paper.GRAVITY_MPS2)
    RotorcraftParams(max_tilt_rad=needed)  # exactly enough is fine
    with pytest.raises(ValueError, match=r"max_tilt_rad must be at least atan"):
        RotorcraftParams(max_tilt_rad=0.99 * needed)
    with pytest.raises(ValueError, match=r"max_tilt_rad must be at least atan"):
        RotorcraftParams(max_accel_mps2=5.0)  # needs 27 deg, default cap is 20


def test_int_fields_become_floats() -> None:
    p = RotorcraftParams(max_speed_mps=5, climb_rate_max_mps=3)
    assert type(p.max_speed_mps) is float and p.max_speed_mps == 5.0
    assert type(p.climb_rate_max_mps) is float


def test_params_are_frozen() -> None:
    with pytest.raises(dataclasses.FrozenInstanceError):
        RotorcraftParams().max_speed_mps = 1.0  # type: ignore[misc]


@pytest.mark.parametrize("speed", paper.SEARCH_SPEEDS_MPS)
def test_with_speed_changes_only_the_speed(speed: float) -> None:
    base = RotorcraftParams(climb_rate_max_mps=3.0)
    p = base.with_speed(speed)
    assert p.max_speed_mps == speed
    assert dataclasses.replace(p, max_speed_mps=base.max_speed_mps) == base


@pytest.mark.parametrize("bad", [0.0, -1.524, math.nan])
def test_with_speed_validates(bad: float) -> None:
    with pytest.raises(ValueError, match=r"max_speed_mps"):
        RotorcraftParams().with_speed(bad)


def test_speed_above_the_airframe_limit_is_refused_naming_the_limit() -> None:
    p = RotorcraftParams()
    assert p.with_speed(p.airframe_max_speed_mps).max_speed_mps == p.airframe_max_speed_mps
    with pytest.raises(ParameterError, match=r"above the airframe's limit.*airframe_max_speed_mps"):
        p.with_speed(np.nextafter(p.airframe_max_speed_mps, np.inf))
    with pytest.raises(ParameterError, match=r"speed 3.048e\+08 m/s \(1e\+09 ft/s\)"):
        p.with_speed(1e9 * paper.FT_M)
    # A faster airframe may fly faster.
    assert RotorcraftParams(airframe_max_speed_mps=60.0).with_speed(50.0).max_speed_mps == 50.0


def test_hover_state() -> None:
    s = hover_state([1.0, 2.0, 22.86], yaw=-0.5)
    assert isinstance(s, State)
    np.testing.assert_array_equal(s.position, [1.0, 2.0, 22.86])
    np.testing.assert_array_equal(s.velocity, [0.0, 0.0, 0.0])
    assert (s.roll, s.pitch, s.yaw, s.yaw_rate) == (0.0, 0.0, -0.5, 0.0)
    np.testing.assert_allclose(s.R_world_body[:, 2], [0.0, 0.0, 1.0], atol=1e-15)
