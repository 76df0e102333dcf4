"""Scenario variants for one run: the fugitive drawn from the seed, the team's size."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch import paper
from swarmsearch.world import FugitiveSpec, Scenario, load_scenario, parse_scenario
from swarmsearch.world.variants import draw_fugitive_building, with_aircraft_count


def test_draw_fugitive_building_uses_only_the_given_generator():
    s = load_scenario("mckenna")
    draws = [draw_fugitive_building(s, np.random.default_rng(seed)) for seed in range(200)]
    again = [draw_fugitive_building(s, np.random.default_rng(seed)) for seed in range(200)]
    assert draws == again
    assert set(draws) == set(range(len(s.buildings)))  # every building can hide him
    fixed = load_scenario("tiny")
    rng = np.random.default_rng(1)
    state = rng.bit_generator.state
    assert draw_fugitive_building(fixed, rng) == 0
    assert rng.bit_generator.state == state  # a fixed index consumes no randomness
    nobody = Scenario(
        name="n", area_min=np.zeros(2), area_max=np.full(2, 9.0), fugitive=FugitiveSpec("none")
    )
    assert draw_fugitive_building(nobody, rng) is None


# --------------------------------------------------------- aircraft count


@pytest.fixture
def three_ships():
    text = "[area]\nmin = [0, 0]\nmax = [100, 100]\n" + "".join(
        f"[[aircraft]]\nstart = [{-10.0 * (i + 1)}, -30.0, 22.86]\nheading_deg = 270.0\n"
        for i in range(3)
    )
    return parse_scenario(text)


def test_more_aircraft_line_up_on_the_left_of_the_last(three_ships):
    five = with_aircraft_count(three_ships, 5)
    assert len(five.aircraft) == 5
    assert five.aircraft[:3] == three_ships.aircraft
    last = three_ships.aircraft[-1]
    # Heading 270 deg faces south; its left is east (+x).
    for k, a in enumerate(five.aircraft[3:], start=1):
        np.testing.assert_allclose(
            a.position, last.position + np.array([k * paper.SEPARATION_M, 0, 0]), atol=1e-9
        )
        assert a.heading_rad == last.heading_rad and a.sensor == last.sensor
    assert len(three_ships.aircraft) == 3  # input unchanged


def test_fewer_aircraft_keep_the_first(three_ships):
    two = with_aircraft_count(three_ships, 2)
    assert two.aircraft == three_ships.aircraft[:2]
    assert with_aircraft_count(three_ships, 3) == three_ships


def test_default_aircraft_pair_is_separated_by_the_paper_distance():
    one = with_aircraft_count(load_scenario("mckenna"), 1)
    two = with_aircraft_count(one, 2)
    d = np.linalg.norm(two.aircraft[1].position - two.aircraft[0].position)
    assert d == pytest.approx(paper.SEPARATION_M)
    assert two.aircraft[1].position[2] == two.aircraft[0].position[2]
    # Both outside the search area.
    assert all(np.any(a.position[:2] < two.area_min) for a in two.aircraft)


@pytest.mark.parametrize("n", [0, -1, 1.5, True, "2", None])
def test_invalid_aircraft_count(three_ships, n):
    with pytest.raises(ValueError, match="aircraft count"):
        with_aircraft_count(three_ships, n)


def test_numpy_integer_count_is_accepted(three_ships):
    assert len(with_aircraft_count(three_ships, np.int64(4)).aircraft) == 4
