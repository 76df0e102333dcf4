"""Non-flat ground: ``[terrain] slope``, the ground plane, and what stands on it."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch import paper
from swarmsearch.world import (
    MAX_SLOPE,
    Building,
    Scenario,
    Vegetation,
    build_world,
    load_scenario,
    parse_scenario,
    scenario_from_dict,
)

SLOPED = """
[area]
min = [10.0, 20.0]
max = [70.0, 80.0]
[terrain]
margin = 10.0
ground = 5.0
slope = [0.1, -0.05]
[[buildings]]
center = [40.0, 50.0]
size = [12.0, 8.0]
heading_deg = 20.0
height = 6.0
[[vegetation]]
center = [20.0, 70.0]
radius = 2.0
height = 3.0
"""


@pytest.fixture(scope="module")
def sloped_world():
    return build_world(parse_scenario(SLOPED, filename="sloped.toml"))


def _plane(xy, ground=5.0, slope=(0.1, -0.05), origin=(10.0, 20.0)):
    xy = np.asarray(xy, dtype=float)
    return ground + slope[0] * (xy[..., 0] - origin[0]) + slope[1] * (xy[..., 1] - origin[1])


def test_default_is_flat_and_unchanged():
    s = load_scenario("tiny")
    assert s.slope.tolist() == [0.0, 0.0]
    w = build_world(s)
    np.testing.assert_array_equal(w.ground, np.full(w.grid.shape, s.ground_m))
    assert w.ground_height([[1e6, -1e6]]).tolist() == [s.ground_m]


def test_slope_is_read_and_the_plane_is_anchored_at_area_min(sloped_world):
    s = sloped_world.scenario
    assert s.slope.tolist() == [0.1, -0.05]
    assert sloped_world.ground_m == 5.0 == float(s.ground_height(s.area_min))
    pts = np.array([[10.0, 20.0], [70.0, 20.0], [10.0, 80.0], [-500.0, 900.0]])
    np.testing.assert_allclose(sloped_world.ground_height(pts), _plane(pts))
    np.testing.assert_allclose(s.ground_height(pts), _plane(pts))


def test_dsm_includes_the_slope_and_objects_stand_on_local_ground(sloped_world):
    w = sloped_world
    x, y = w.grid.cell_centers()
    plane = _plane(np.stack([x, y], axis=-1))
    np.testing.assert_allclose(w.ground, plane)
    on_building = w.building_id == 0
    assert on_building.sum() > 300
    # Per-cell rule: the roof is the building's height above the ground under each cell.
    np.testing.assert_allclose(w.dsm[on_building], plane[on_building] + 6.0)
    np.testing.assert_allclose(w.height_above_ground[on_building], 6.0)
    crown = w.height_above_ground > 1e-9
    crown &= ~on_building
    assert crown.any()
    assert w.height_above_ground[crown].max() <= 3.0 + 1e-9
    bare = ~crown & ~on_building
    np.testing.assert_allclose(w.dsm[bare], plane[bare])
    assert np.all(w.height_above_ground >= -1e-9)


def test_surface_beyond_the_raster_follows_the_plane(sloped_world):
    far = np.array([[1000.0, 20.0], [10.0, -1000.0]])
    np.testing.assert_allclose(sloped_world.surface_height(far), _plane(far))


def test_arrays_are_read_only(sloped_world):
    with pytest.raises(ValueError):
        sloped_world.ground[0, 0] = 1.0
    with pytest.raises(ValueError):
        sloped_world.dsm[0, 0] = 1.0


def test_slope_is_not_scaled_by_feet():
    text = SLOPED.replace("[area]", 'units = "ft"\n[area]').replace("radius = 2.0", "radius = 6.0")
    s = parse_scenario(text, filename="ft.toml")
    assert s.slope.tolist() == [0.1, -0.05]
    assert s.ground_m == pytest.approx(5.0 * paper.FT_M)
    # 60 ft east of area min: 6 ft higher, whatever the unit.
    assert s.ground_height(s.area_min + np.array([60 * paper.FT_M, 0.0]))[()] == pytest.approx(
        (5.0 + 6.0) * paper.FT_M
    )


def test_default_aircraft_flies_the_mapping_altitude_over_its_own_ground():
    s = scenario_from_dict(
        {"area": {"min": [0, 0], "max": [50, 50]}, "terrain": {"ground": 2.0, "slope": [0.1, 0.2]}}
    )
    a = s.aircraft[0]
    assert a.position[2] == pytest.approx(
        float(s.ground_height(a.position[:2])) + paper.MAPPING_ALTITUDE_M
    )
    assert a.position[2] == pytest.approx(2.0 - 40 * 0.3 + paper.MAPPING_ALTITUDE_M)


@pytest.mark.parametrize(
    ("z", "ok"),
    [(5.0 + 0.1 * -30 + 0.01, True), (5.0 + 0.1 * -30 - 0.01, False)],
    ids=["just-above-local-ground", "just-below-local-ground"],
)
def test_aircraft_start_is_checked_against_the_local_ground(z, ok, scenario_error, write_scenario):
    # Start at x = -20 (30 m west of area min): the ground there is 3 m below ground_m.
    text = SLOPED + f"[[aircraft]]\nstart = [-20.0, 20.0, {z}]\n"
    if ok:
        s = load_scenario(write_scenario(text))
        assert s.aircraft[0].position[2] == pytest.approx(z)
    else:
        msg = scenario_error(text)
        assert "aircraft[0].start: expected z at or above the ground (2 m)" in msg


@pytest.mark.parametrize(
    ("value", "detail"),
    [
        ("[0.3, 0.0]", "gradient magnitude below 0.3"),
        ("[0.25, 0.25]", "got [0.25, 0.25]"),
        ("[-0.4, 0.0]", "got [-0.4, 0.0]"),
        ("[0.1]", "expected a list of 2 numbers [x, y], got [0.1]"),
        ('"steep"', 'got "steep"'),
        ("[0.1, nan]", "expected a list of 2 numbers"),
    ],
    ids=["at-limit", "diagonal-too-steep", "negative-too-steep", "one-number", "string", "nan"],
)
def test_bad_slope_is_a_one_line_error(value, detail, scenario_error):
    text = f"[area]\nmin = [0, 0]\nmax = [10, 10]\n[terrain]\nslope = {value}\n"
    msg = scenario_error(text)
    assert msg.startswith("village.toml: terrain.slope: expected"), msg
    assert detail in msg, msg


def test_scenario_in_code_validates_the_slope():
    with pytest.raises(ValueError, match=r"slope: expected a gradient of magnitude below 0\.3"):
        Scenario(name="s", area_min=np.zeros(2), area_max=np.ones(2), slope=np.array([0.3, 0.0]))
    with pytest.raises(ValueError, match=r"slope: expected an array of shape \(2\)"):
        Scenario(name="s", area_min=np.zeros(2), area_max=np.ones(2), slope=np.zeros(3))
    assert MAX_SLOPE == 0.3


def test_equal_scenarios_compare_slopes_by_value():
    kw = {"name": "s", "area_min": np.zeros(2), "area_max": np.ones(2)}
    a = Scenario(**kw, slope=np.array([0.1, 0.0]))
    assert a == Scenario(**kw, slope=np.array([0.1, 0.0]))
    assert a != Scenario(**kw, slope=np.array([0.0, 0.1]))


@settings(max_examples=40, deadline=None)
@given(
    sx=st.floats(-0.2, 0.2),
    sy=st.floats(-0.2, 0.2),
    ground=st.floats(-100, 100),
    a=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
    b=st.tuples(st.floats(-1e3, 1e3), st.floats(-1e3, 1e3)),
)
def test_ground_is_an_affine_plane(sx, sy, ground, a, b):
    s = Scenario(
        name="s", area_min=np.zeros(2), area_max=np.ones(2), ground_m=ground, slope=[sx, sy]
    )
    pa, pb = np.array(a), np.array(b)
    ga, gb, gm = s.ground_height(np.stack([pa, pb, 0.5 * (pa + pb)]))
    assert gm == pytest.approx(0.5 * (ga + gb), abs=1e-9)
    assert gb - ga == pytest.approx(sx * (pb[0] - pa[0]) + sy * (pb[1] - pa[1]), abs=1e-9)


def test_buildings_and_vegetation_in_code_on_a_slope():
    s = Scenario(
        name="s",
        area_min=np.zeros(2),
        area_max=np.full(2, 40.0),
        margin_m=5.0,
        slope=np.array([0.0, 0.2]),
        buildings=(Building.rectangle([20.0, 20.0], [10.0, 6.0], math.pi / 2, height_m=4.0),),
        vegetation=(Vegetation(np.array([5.0, 35.0]), 1.5, 2.0),),
    )
    w = build_world(s)
    roof = w.dsm[w.building_id == 0]
    # The roof tilts with the ground: 10 m of length along y rise 2 m.
    assert roof.max() - roof.min() == pytest.approx(0.2 * 9.5, abs=1e-9)
    np.testing.assert_allclose(w.height_above_ground[w.building_id == 0], 4.0)
