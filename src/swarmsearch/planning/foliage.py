"""Vegetation in the threshold image: blobs, and cells, the laser saw through.

A tree crown rises above the threshold height like a roof, but a laser beam that hits
it often has a second echo behind it (the ground or a roof seen through the leaves);
a roof never does in this simulator. The ``-foliage`` detection methods
(:func:`swarmsearch.planning.buildings.detect_buildings`) use the per-cell counts of
:class:`~swarmsearch.mapping.echo_counts.EchoCounts` to drop whole crowns and to cut
crowns off the roofs they touch (:func:`without_foliage`). Numbers and limits:
docs/vegetation.md.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy import ndimage

__all__ = [
    "FOLIAGE_ECHO_FRACTION",
    "MIN_FOLIAGE_CELL_ECHOES",
    "MIN_FOLIAGE_ECHOES",
    "MIN_REMNANT_CELLS",
    "blob_echo_shares",
    "vegetation_blobs",
    "without_foliage",
]


FOLIAGE_ECHO_FRACTION = 0.1
"""A blob is vegetation when more than this share of the first echoes in its cells had
a second echo behind them (:mod:`swarmsearch.mapping.echo_counts`). Measured on
tests/data/trees-town.toml (benchmarks/trees_study.py, docs/vegetation.md): every
building's share is 0 (the simulated beam has no width, so a roof edge never splits
it), a crown's 0.15-0.44 at k = 0.1 / m, 0.26-0.83 at 0.3 / m, 0.33-0.84 at 1 / m. 0.2
let 3 of 30 thin crowns (k = 0.1 / m) through; 0.1 drops them all. A real scanner's
beam, 0.8 deg tall, splits on roof edges too: re-measure this on real scans."""


MIN_FOLIAGE_ECHOES = 5
"""Fewest first echoes in a blob for its echo share to decide: fewer, and the blob is
kept (a building is never dropped on a handful of beams)."""


MIN_FOLIAGE_CELL_ECHOES = 3
"""Fewest first echoes in one cell for its own share to cut it off a blob (a crown
touching a roof)."""


MIN_REMNANT_CELLS = 3
"""Smallest piece kept of a blob that lost leafy cells, cells (28 m^2 on 10 ft cells).
A crown's low rim, where most first echoes come from the ground seen through it, has
a share under the threshold; two such cells were left of a crown against a roof in one
of ten runs of tests/data/trees-touch.toml and reported as a building."""


def without_foliage(
    mask: NDArray[np.bool_],
    labels: NDArray[np.integer],
    n: int,
    echoes: tuple[ArrayLike, ArrayLike],
    max_echo_fraction: float,
    structure: NDArray[np.bool_],
) -> NDArray[np.bool_]:
    """The threshold image less the crowns: whole ones, and those touching roofs.

    A cell is leafy when at least :data:`MIN_FOLIAGE_CELL_ECHOES` first echoes landed
    in it and more than ``max_echo_fraction`` of them had a second. A blob most of
    whose echoed cells are leafy (the median cell share above the threshold) is a
    crown and goes whole, rim and all. From the others (a roof, or a roof with a crown
    against it: one blob on 10 ft cells) the leafy cells are cut; a roof cell has no
    second echoes, so the building keeps its cells but those under the crown. What is
    left of a blob that lost cells stays only where the laser vouches for it: at least
    :data:`MIN_FOLIAGE_ECHOES` first echoes, a share at most the threshold, and
    :data:`MIN_REMNANT_CELLS` cells (the rim of a crown goes with the crown).
    """
    first = np.asarray(echoes[0])
    multi = np.asarray(echoes[1])
    echoed = mask & (first >= MIN_FOLIAGE_CELL_ECHOES)
    with np.errstate(invalid="ignore", divide="ignore"):
        cell_share = np.where(echoed, multi / np.maximum(first, 1), 0.0)
    leafy = echoed & (cell_share > max_echo_fraction)
    if not leafy.any():
        return mask
    n_first, _ = blob_echo_shares(labels, n, echoes)
    index = np.arange(1, n + 1)
    n_echoed = np.bincount(labels[echoed], minlength=n + 1)[1:]
    med = np.atleast_1d(ndimage.median(cell_share, np.where(echoed, labels, 0), index))
    crown = (n_echoed > 0) & (n_first >= MIN_FOLIAGE_ECHOES) & (med > max_echo_fraction)
    whole = np.concatenate([[False], crown])[labels]
    cut = np.zeros(n + 1, dtype=bool)
    cut[np.unique(labels[leafy])] = True
    cut[0] = False
    rest = mask & ~whole & ~leafy
    pieces, m = ndimage.label(rest, structure=structure)
    if m == 0:
        return rest
    n_first, share = blob_echo_shares(pieces, m, echoes)
    size = np.bincount(pieces.ravel(), minlength=m + 1)[1:]
    # The original blob of each piece (a piece lies inside one blob).
    first_cell = ndimage.minimum(labels, pieces, np.arange(1, m + 1))
    from_cut = cut[np.asarray(first_cell, dtype=np.int64)]
    vouched = (
        (n_first >= MIN_FOLIAGE_ECHOES) & (share <= max_echo_fraction) & (size >= MIN_REMNANT_CELLS)
    )
    drop = from_cut & ~vouched
    return rest & ~np.concatenate([[False], drop])[pieces]


def vegetation_blobs(
    labels: NDArray[np.integer],
    n: int,
    echoes: tuple[ArrayLike, ArrayLike],
    max_echo_fraction: float = FOLIAGE_ECHO_FRACTION,
) -> NDArray[np.bool_]:
    """Which of blobs 1..n the laser saw through: vegetation, not a hiding place.

    Parameters
    ----------
    labels : ndarray of shape (R, C), int
        Blob labels, 0 outside any blob.
    n : int
        Number of blobs.
    echoes : (first, multi) of array_like of shape (R, C), int
        Per cell, first echoes and first echoes with a second echo behind.
    max_echo_fraction : float
        A blob is vegetation above this share of multi-echo beams.

    Returns
    -------
    ndarray of shape (n,), bool

    >>> labels = np.array([[1, 1, 0, 2, 2]])
    >>> first = np.array([[10, 10, 4, 6, 6]]); multi = np.array([[0, 1, 4, 5, 3]])
    >>> vegetation_blobs(labels, 2, (first, multi)).tolist()
    [False, True]
    """
    n_first, share = blob_echo_shares(labels, n, echoes)
    return (n_first >= MIN_FOLIAGE_ECHOES) & (share > max_echo_fraction)


def blob_echo_shares(
    labels: NDArray[np.integer], n: int, echoes: tuple[ArrayLike, ArrayLike]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """First echoes in each of blobs 1..n and the share of them with a second echo.

    Returns
    -------
    n_first, share : ndarray of shape (n,), float64
        ``share`` is nan for a blob without echoes.
    """
    first = np.asarray(echoes[0])
    multi = np.asarray(echoes[1])
    if first.shape != labels.shape or multi.shape != labels.shape:
        raise ValueError(f"echoes: expected two arrays of shape {labels.shape}")
    flat = np.asarray(labels).ravel()
    n_first = np.bincount(flat, weights=first.ravel(), minlength=n + 1)[1 : n + 1]
    n_multi = np.bincount(flat, weights=multi.ravel(), minlength=n + 1)[1 : n + 1]
    with np.errstate(invalid="ignore", divide="ignore"):
        share = np.where(n_first > 0, n_multi / np.maximum(n_first, 1), np.nan)
    return n_first, share
