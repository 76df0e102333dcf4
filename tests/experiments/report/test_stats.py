"""The report's statistics: t intervals, the quadratic fit, its optimum and bootstrap."""

import numpy as np
import pytest

from swarmsearch.experiments.report import (
    bootstrap_quadratic,
    fit_quadratic,
    minimising_speed,
    t_interval,
)
from swarmsearch.experiments.report.stats import percentile_interval

from .sweeps import SPEEDS


def test_t_interval_matches_the_textbook():
    m, h = t_interval([10.0, 12.0, 14.0])
    assert m == 12.0 and h == pytest.approx(4.303 * 2 / np.sqrt(3), rel=1e-3)
    m1, h1 = t_interval([5.0])
    assert m1 == 5.0 and np.isnan(h1)
    with pytest.raises(ValueError, match="values"):
        t_interval([])


def test_quadratic_fit_is_exact_on_a_parabola_and_refuses_two_speeds():
    v = np.repeat([5.0, 10.0, 15.0, 20.0], 2)
    q = fit_quadratic(v, 3 * (v - 12) ** 2 + 7)
    assert (q.a, q.b, q.c) == pytest.approx((3.0, -72.0, 439.0))
    assert q.r2_runs == pytest.approx(1.0) and q.n_speeds == 4 and q.n_runs == 8
    with pytest.raises(ValueError, match="3 distinct speeds"):
        fit_quadratic([5.0, 5.0, 10.0], [1.0, 2.0, 3.0])


@pytest.mark.parametrize(
    "a, b, expected", [(1.0, -35.0, 17.5), (1.0, -100.0, 30.0), (1.0, 0.0, 5.0), (-1.0, 0.0, 30.0)]
)
def test_minimising_speed_is_the_clipped_vertex_or_the_best_speed(a, b, expected):
    assert minimising_speed(a, b, [5.0, 10.0, 30.0], [9.0, 8.0, 7.0]) == expected


def test_bootstrap_is_seeded_and_brackets_the_truth():
    rng = np.random.default_rng(0)
    v = np.repeat(np.array(SPEEDS, dtype=float), 4)
    t = 2.0 * (v - 17.5) ** 2 + 300.0 + rng.normal(0, 10, len(v))
    a1, m1 = bootstrap_quadratic(v, t, rng=np.random.default_rng(1), n_boot=400)
    a2, m2 = bootstrap_quadratic(v, t, rng=np.random.default_rng(1), n_boot=400)
    assert np.array_equal(a1, a2) and np.array_equal(m1, m2)
    assert np.percentile(m1, 2.5) < 17.5 < np.percentile(m1, 97.5)
    assert np.all((m1 >= 5) & (m1 <= 30))


def test_percentile_interval_is_the_central_95_percent():
    lo, hi = percentile_interval(np.linspace(0.0, 1.0, 10001))
    assert lo == pytest.approx(0.025) and hi == pytest.approx(0.975)
