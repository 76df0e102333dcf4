"""Trust rules for terrain received from other aircraft (paper, Data Sharing).

"Here we assume that each aircraft trusts own-ship sensors over all others ...
Second, we assume that recent observations are more trustworthy than older
observations." The paper's rule, as :func:`accept_other_cells` implements it: an
other-ship cell is accepted unless it *conflicts* with own-ship data *and* the
own-ship data is *younger* than a configurable age. Accepted cells then go through
the height map's ordinary merge (:meth:`HeightMap.merge_cells`), which fuses agreeing
cells, lets a higher surface win and takes newer evidence over older.

Own-ship age needs to know which cells the own sensors saw and when: the agent keeps
that layer (``own_time``, s, ``nan`` where the own sensors never saw the cell), apart
from the map's ``time`` layer, which also moves with merged cells.

The four cases (tested one by one):

=====================  ===============  ===============
own-ship data          agrees            conflicts
=====================  ===============  ===============
young (< own_trust)    accept (fuse)     **reject**
old   (>= own_trust)   accept (fuse)     accept (merge)
=====================  ===============  ===============

and a cell the own sensors never saw is always accepted.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.validate import nonnegative


@dataclass(frozen=True)
class SharingParams:
    """How far own-ship terrain is trusted over other-ship terrain.

    Attributes
    ----------
    own_trust_age_s : float
        Own-ship data younger than this wins a conflict outright, seconds. An
        assumption (the paper gives no figure): 60 s is about one mapping pass over
        the village at the slower speeds.
    conflict_sigmas : float
        Two heights conflict when they differ by more than this many combined standard
        deviations (the height map's own 2.5-sigma gate).
    """

    own_trust_age_s: float = 60.0
    conflict_sigmas: float = 2.5

    def __post_init__(self) -> None:
        nonnegative(self, "own_trust_age_s", "conflict_sigmas")


def accept_other_cells(
    flat_idx: ArrayLike,
    height: ArrayLike,
    variance: ArrayLike,
    *,
    own_height: NDArray[np.float64],
    own_variance: NDArray[np.float64],
    own_time: NDArray[np.float64],
    now: float,
    params: SharingParams,
) -> NDArray[np.bool_]:
    """Which received cells to merge, by the paper's trust rule.

    Parameters
    ----------
    flat_idx : array_like of int, shape (K,)
        Flat cell indices into the own map.
    height, variance : array_like of float, shape (K,)
        The other ship's cells, m and m^2.
    own_height, own_variance : ndarray of shape (R, C)
        The own map's layers (height nan / variance inf where unknown).
    own_time : ndarray of shape (R, C)
        When the *own sensors* last saw each cell, s (nan: never).
    now : float
        Current time, s.
    params : SharingParams

    Returns
    -------
    ndarray of bool, shape (K,)
        True where the cell should be merged.

    >>> h = np.array([[5.0, 5.0]]); v = np.full((1, 2), 0.01); t = np.array([[99.0, 0.0]])
    >>> accept_other_cells([0, 1], [9.0, 9.0], [0.01, 0.01], own_height=h, own_variance=v,
    ...                    own_time=t, now=100.0, params=SharingParams())
    array([False,  True])
    """
    idx = np.asarray(flat_idx, dtype=np.int64)
    h_other = np.asarray(height, dtype=float)
    v_other = np.asarray(variance, dtype=float)
    h_own = own_height.ravel()[idx]
    v_own = own_variance.ravel()[idx]
    t_own = own_time.ravel()[idx]
    seen = np.isfinite(t_own) & np.isfinite(h_own)
    young = seen & (now - np.where(seen, t_own, -np.inf) < params.own_trust_age_s)
    with np.errstate(invalid="ignore"):
        spread = np.sqrt(np.where(seen, v_own, 0.0) + np.where(np.isfinite(v_other), v_other, 0.0))
        conflict = (
            np.abs(h_other - np.where(seen, h_own, h_other)) > params.conflict_sigmas * spread
        )
    return ~(young & conflict)
