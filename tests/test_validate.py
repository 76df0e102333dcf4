"""swarmsearch.validate: the parameter records' checks and their one message form."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from swarmsearch.errors import ParameterError
from swarmsearch.validate import (
    fail,
    finite,
    flag,
    fraction,
    nonnegative,
    one_of,
    positive,
    refuse,
    share,
    whole,
)


@dataclass(frozen=True)
class Rec:
    value: object = 1.0


@pytest.mark.parametrize(
    "check, good, bad, expected",
    [
        (
            positive,
            [1, 0.5, np.float32(2.0), np.int64(3)],
            [0, -1.0, math.inf, math.nan, True, "1"],
            "a positive number",
        ),
        (
            nonnegative,
            [0, 0.0, 7, np.float64(0.1)],
            [-1e-9, math.inf, math.nan, False, None],
            "a non-negative number",
        ),
        (
            finite,
            [-5, 0.0, np.float32(-1.5)],
            [math.inf, -math.inf, math.nan, True, "0"],
            "a finite number",
        ),
        (
            share,
            [0, 0.0, 0.5, 1, np.float64(1.0)],
            [-0.1, 1.01, math.nan, True],
            "a share in [0, 1]",
        ),
        (fraction, [1e-9, 0.5, 1], [0, 0.0, 1.5, math.nan, True], "a share in (0, 1]"),
    ],
)
def test_number_checks(check, good, bad, expected):
    for v in good:
        check(Rec(v), "value")
    for v in bad:
        with pytest.raises(ParameterError) as err:
            check(Rec(v), "value")
        assert str(err.value).startswith(f"Rec.value: expected {expected}, got ")


def test_numpy_scalars_are_shown_as_plain_numbers():
    with pytest.raises(ParameterError) as err:
        positive(Rec(np.float64(-2.5)), "value")
    assert str(err.value) == "Rec.value: expected a positive number, got -2.5"


def test_whole_takes_integers_only():
    whole(Rec(3), "value", minimum=1)
    whole(Rec(np.int64(0)), "value")
    for bad in (0, 2.0, True, "3"):
        with pytest.raises(ParameterError, match=r"^Rec\.value: expected a whole number >= 1, "):
            whole(Rec(bad), "value", minimum=1)


def test_flag_takes_true_and_false_only():
    flag(Rec(True), "value")
    flag(Rec(False), "value")
    for bad in (1, 0, "true", None, np.bool_(True)):
        with pytest.raises(ParameterError, match=r"^Rec\.value: expected true or false, got "):
            flag(Rec(bad), "value")


def test_one_of_lists_the_choices():
    one_of(Rec("laser"), "value", ("laser", "camera"))
    with pytest.raises(ParameterError) as err:
        one_of(Rec("sonar"), "value", ("laser", "camera"))
    assert str(err.value) == "Rec.value: expected one of 'laser', 'camera', got 'sonar'"


def test_every_check_names_each_field_it_is_given():
    @dataclass(frozen=True)
    class Two:
        a: float = 1.0
        b: float = -1.0

    with pytest.raises(ParameterError, match=r"^Two\.b: "):
        positive(Two(), "a", "b")


def test_fail_and_refuse_give_one_line():
    with pytest.raises(ParameterError) as err:
        fail(Rec(), "value", "a\nnumber", "x\ny")
    assert "\n" not in str(err.value) and str(err.value).startswith("Rec.value: expected a number")
    with pytest.raises(ParameterError) as err:
        refuse(Rec(), "area", "expected min < max, got min [5, 0], max [5, 9]")
    assert str(err.value) == "Rec.area: expected min < max, got min [5, 0], max [5, 9]"
    assert isinstance(err.value, ValueError)  # code catching ValueError still catches it
