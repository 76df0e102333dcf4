"""Grid index <-> world conversions (the one owner of that arithmetic)."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from swarmsearch.geometry.grid import (
    GridSpec,
    cell_index,
    cell_indices,
    cell_of,
    cell_to_world,
    clamped_cell_index,
    dda_axis,
    world_to_cell,
)

finite = st.floats(-1e4, 1e4, allow_nan=False)


@given(
    ox=finite,
    oy=finite,
    res=st.floats(0.05, 50.0),
    rows=st.integers(1, 500),
    cols=st.integers(1, 500),
    r=st.integers(0, 499),
    c=st.integers(0, 499),
)
# No deadline: the first example pays the jitted helpers' load from numba's cache,
# which on a loaded machine takes longer than Hypothesis' default 200 ms.
@settings(deadline=None)
def test_cell_to_world_to_cell_round_trips(ox, oy, res, rows, cols, r, c):
    g = GridSpec((ox, oy), res, (rows, cols))
    r, c = min(r, rows - 1), min(c, cols - 1)
    xy = g.cell_to_world(r, c)
    assert g.world_to_cell(xy) == (r, c)
    assert g.contains_point(xy)


@given(x=finite, y=finite, res=st.floats(0.1, 10.0))
def test_world_point_lies_in_its_cell(x, y, res):
    g = GridSpec((0.0, 0.0), res, (10, 10))
    r, c = g.world_to_cell([x, y])
    center = g.cell_to_world(r, c)
    assert abs(center[0] - x) <= 0.5 * res * (1 + 1e-9) + 1e-9
    assert abs(center[1] - y) <= 0.5 * res * (1 + 1e-9) + 1e-9


def test_row_is_y_and_row_zero_is_south():
    g = GridSpec((10.0, 20.0), 2.0, (4, 3))
    assert g.world_to_cell([10.1, 20.1]) == (0, 0)
    assert g.world_to_cell([15.9, 27.9]) == (3, 2)
    np.testing.assert_allclose(g.cell_to_world(3, 0), [11.0, 27.0])
    x, y = g.cell_centers()
    assert x.shape == (4, 3) and y[0, 0] < y[-1, 0] and x[0, 0] < x[0, -1]


def test_function_forms_match_methods():
    g = GridSpec((0.0, 0.0), 3.0, (5, 5))
    pts = np.array([[1.0, 14.0], [7.0, 2.0]])
    assert [a.tolist() for a in world_to_cell(g, pts)] == [a.tolist() for a in g.world_to_cell(pts)]
    np.testing.assert_array_equal(cell_to_world(g, [0, 4], [1, 2]), g.cell_to_world([0, 4], [1, 2]))


def test_covering_exact_multiple_has_no_sliver():
    g = GridSpec.covering((0.0, 0.0), (480 * 0.3048, 530 * 0.3048), 10 * 0.3048)
    assert g.shape == (53, 48)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(origin=(0, 0), resolution=0.0, shape=(2, 2)), "resolution"),
        (dict(origin=(0, 0), resolution=-1.0, shape=(2, 2)), "resolution"),
        (dict(origin=(0, 0), resolution=math.nan, shape=(2, 2)), "resolution"),
        (dict(origin=(0, 0), resolution=1.0, shape=(0, 2)), "shape"),
    ],
)
def test_invalid_grids_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        GridSpec(**kwargs)


def test_covering_empty_extent_is_refused():
    with pytest.raises(ValueError, match="empty"):
        GridSpec.covering((0, 0), (0, 5), 1.0)


def test_aligned_with():
    a = GridSpec((0.0, 0.0), 3.0, (5, 5))
    assert a.aligned_with(GridSpec((-9.0, 6.0), 3.0, (2, 2)))
    assert not a.aligned_with(GridSpec((-8.0, 6.0), 3.0, (2, 2)))
    assert not a.aligned_with(GridSpec((0.0, 0.0), 2.0, (2, 2)))


# -- the jitted cell helper (the kernels' form of world_to_cell) ----------------------
# deadline=None: the first example may compile (or load) the numba functions.


@settings(deadline=None)
@given(ox=finite, oy=finite, res=st.floats(0.05, 50.0), x=finite, y=finite)
def test_cell_helpers_agree_with_gridspec(ox, oy, res, x, y):
    g = GridSpec((ox, oy), res, (10, 10))
    rows, cols = g.world_to_cell([x, y])
    assert cell_index(x, g.origin[0], g.resolution) == cols
    assert cell_index(y, g.origin[1], g.resolution) == rows
    assert cell_of(x, y, g.origin[0], g.origin[1], g.resolution) == (rows, cols)
    assert clamped_cell_index(x, g.origin[0], g.resolution, 0, 10) == min(max(cols, 0), 9)
    # The formula itself, in numpy, as GridSpec wrote it before the helper.
    assert cols == np.floor((np.float64(x) - g.origin[0]) / g.resolution).astype(np.int64)


@settings(deadline=None)
@given(
    ox=finite,
    oy=finite,
    res=st.floats(0.05, 50.0),
    r=st.integers(-50, 549),
    c=st.integers(-50, 549),
)
def test_cell_helper_round_trips_through_cell_centres(ox, oy, res, r, c):
    g = GridSpec((ox, oy), res, (500, 500))
    x, y = g.cell_to_world(r, c)
    assert cell_of(x, y, g.origin[0], g.origin[1], g.resolution) == (r, c)
    rows, cols = g.world_to_cell(g.cell_to_world([r, r], [c, c]))
    assert rows.tolist() == [r, r] and cols.tolist() == [c, c]


def test_cell_indices_keeps_shapes_and_marks_unusable_coordinates():
    assert cell_indices(np.zeros((2, 3, 4)), 0.0, 1.0).shape == (2, 3, 4)
    assert cell_indices(np.zeros(0), 0.0, 1.0).shape == (0,)
    assert isinstance(cell_indices(3.5, 0.0, 1.0), np.int64)
    far = np.iinfo(np.int64).min
    got = cell_indices([np.nan, np.inf, -np.inf, 1e300, -2.5], 0.0, 1.0)
    np.testing.assert_array_equal(got, [far, far, far, far, -3])
    g = GridSpec((0.0, 0.0), 1.0, (4, 4))
    assert not g.contains_point([np.nan, 1.0])


@settings(deadline=None)  # the first call compiles the kernel
@given(
    o=finite,
    d=st.floats(-10.0, 10.0).filter(lambda d: d == 0.0 or abs(d) > 1e-6),
    res=st.floats(0.05, 50.0),
    i=st.integers(-50, 50),
)
def test_dda_axis_steps_to_the_next_cell_boundary(o, d, res, i):
    step, t_next, t_delta = dda_axis(o, d, 0.0, i, res)
    if d == 0.0:
        assert (step, t_next, t_delta) == (0, math.inf, math.inf)
        return
    assert step == (1 if d > 0 else -1)
    assert t_delta == res / abs(d)
    # The boundary reached at t_next is the cell's far side along the direction.
    boundary = (i + 1) * res if d > 0 else i * res
    assert math.isclose(o + t_next * d, boundary, rel_tol=1e-9, abs_tol=1e-6 * res)


@settings(deadline=None)  # the first call compiles (or loads) the array kernel
@given(
    x=st.one_of(st.floats(-1e6, 1e6), st.sampled_from([math.nan, math.inf, -math.inf, 1e300])),
    y=st.floats(-1e6, 1e6),
    res=st.floats(0.1, 10.0),
)
def test_the_scalar_cell_lookup_is_the_array_one(x, y, res):
    g = GridSpec((-3.7, 12.25), res, (5, 7))
    rows, cols = g.world_to_cell(np.array([[x, y]]))
    assert g.cell_at(x, y) == (int(rows[0]), int(cols[0]))
    assert all(type(i) is int for i in g.cell_at(x, y))
