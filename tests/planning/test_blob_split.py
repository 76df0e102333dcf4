"""The split method's blobs (issue 14): :func:`~swarmsearch.planning.blob_split.split_blobs`
on small hand-made maps (the split method through ``detect_buildings``, on synthetic
top-surface maps: ``test_outlines.py``)."""

from __future__ import annotations

import numpy as np
import pytest

from swarmsearch.geometry.grid import GridSpec
from swarmsearch.planning import blob_split, outlines
from swarmsearch.planning.blob_split import split_blobs
from swarmsearch.planning.buildings import detect_buildings

A = 3.048


def test_small_parts_rejoin_and_a_bad_step_is_refused():
    lab = np.ones((5, 8), dtype=int)
    above = np.full((5, 8), 6.0)
    above[0, 0] = 9.0  # a chimney: one cell, rejoins the roof
    new, m = split_blobs(lab, above)
    assert m == 1 and (new == 1).all()
    with pytest.raises(ValueError, match="step_m"):
        split_blobs(lab, above, step_m=0.0)


def test_a_neck_of_unseen_cells_does_not_cut_a_building():
    """Half an arm not yet observed: the seen blob narrows to one cell there, but the
    unseen cells may be roof, so the L stays one; seen ground there would cut it."""
    g = GridSpec((0.0, 0.0), A, (14, 14))
    above = np.zeros(g.shape)
    above[2:6, 2:12] = 7.0  # the L's foot, 4 cells deep
    above[6:12, 2:6] = 7.0  # its arm, 4 cells wide
    seen = np.ones(g.shape, bool)
    seen[6:8, 2:5] = False  # three of the arm's cells in two rows unseen: a 1-cell neck
    h = np.where(seen, above, np.nan)
    lab = (np.nan_to_num(h) > 3).astype(int)
    assert split_blobs(lab, np.nan_to_num(h), unknown=~seen)[1] == 1
    # The same shape with the cells seen as ground is two buildings.
    assert split_blobs(lab, np.nan_to_num(h))[1] == 2
    found = detect_buildings(h, g, ground=0.0, observed=seen, method="split")
    assert len(found) == 1


def test_a_band_of_wall_returns_on_the_rim_is_no_roof_but_a_narrow_terrace_house_is():
    lab = np.ones((6, 10), dtype=int)
    above = np.full((6, 10), 9.0)
    above[0, 2:8] = 7.8  # walls seen at mid-height along the south side, one cell deep
    assert split_blobs(lab, above)[1] == 1
    terrace = np.full((6, 10), 9.0)
    terrace[:, 4] = 6.0  # a lower house one column wide between two higher ones
    terrace[:, 5:] = 8.5
    assert split_blobs(lab, terrace)[1] == 3


def test_the_split_names_stay_importable_from_outlines():
    """The split method moved out of ``outlines`` (issue 10): its names are re-exported."""
    for name in blob_split.__all__:
        assert name in outlines.__all__ and getattr(outlines, name) is getattr(blob_split, name)
