"""The sender's side of terrain sharing: which cells changed and still need sending.

The paper shares "observations of terrain" while keeping to "only essential
information at some minimum rate in order to preserve limited wireless bandwidth".
:class:`TerrainOutbox` keeps the set of cells whose map values changed since they were
last handed to the network, turns them into :class:`~swarmsearch.comms.messages.TerrainUpdate`
messages of at most a byte budget (oldest-marked cells first, so under a tight budget
every cell gets its turn), encodes them keeping each frame's cell list, and puts back
the cells of frames the network's queue refused
(:meth:`~swarmsearch.comms.network.SimulatedNetwork.send` returns them), so a terrain
delta is never lost in the queue. Values are read from the map when the update
is built, so a cell that changed twice is sent once, with its newest value. Loss in the
air is not repaired: it is silent, as on a real link, and the cell is sent again only
if it changes again.

It lives on the agent's side because it reads the own map; the radio package
(:mod:`swarmsearch.comms`) knows frames and messages, not maps.
"""

from __future__ import annotations

import itertools
from collections.abc import Iterable

import numpy as np
from numpy.typing import ArrayLike, NDArray

from swarmsearch.comms.encoding import encode_terrain
from swarmsearch.comms.messages import TerrainUpdate
from swarmsearch.comms.terrain_cells import TERRAIN_CELLS_PER_FRAME, grid_id, max_terrain_cells
from swarmsearch.mapping.height_map import HeightMap

__all__ = ["RETAIN_BYTES", "TerrainOutbox"]

_MAX_CELLS = 255 * TERRAIN_CELLS_PER_FRAME  # 255 fragments

RETAIN_BYTES = 1 << 20
"""How many bytes of its latest terrain frames an outbox keeps the cell lists of, by
default (4 times the largest preset's queue, ``ethernet-11mbps``'s 256 KiB)."""


class TerrainOutbox:
    """Changed cells of one aircraft's height map waiting to be shared.

    Parameters
    ----------
    height_map : HeightMap
        The own-ship map; values are read from it when an update is built.
    sender : int
        The own aircraft id (the updates' ``sender``).
    retain_bytes : int, keyword-only
        How many bytes of the frames it encoded, newest first, it keeps the cell lists
        of. A frame can come back refused as long as it sits in the network's queue;
        the frames accepted after it sit there too (terrain leaves the queue first in,
        first out, and an evicted one comes back at once), so a queue limit of at most
        ``retain_bytes`` means no refused frame is ever forgotten.

    Attributes
    ----------
    grid_id : int
        :func:`swarmsearch.comms.terrain_cells.grid_id` of the map's grid, put in every update.
    updates_built, cells_built, cells_requeued : int
        Running totals (for the run's comms summary).

    Examples
    --------
    >>> hm = HeightMap.covering((0.0, 0.0), (30.0, 30.0))
    >>> out = TerrainOutbox(hm, sender=0)
    >>> out.mark(hm.insert_points([[1.0, 1.0, 4.0], [7.0, 1.0, 2.0]], [0.01, 0.01], t=0.5))
    >>> len(out)
    2
    >>> u = out.build(1.0, seq=0)
    >>> u.flat_idx, u.height, len(out)
    (array([0, 2]), array([4., 2.]), 0)
    >>> frames = out.encode(u)
    >>> out.requeue(frames), len(out)     # the network refused the frame
    (2, 2)
    """

    def __init__(self, height_map: HeightMap, sender: int, *, retain_bytes: int = RETAIN_BYTES):
        if not isinstance(height_map, HeightMap):
            raise ValueError(f"height_map: expected a HeightMap, got {type(height_map).__name__}")
        self._map = height_map
        self.sender = int(sender)
        self.grid_id = grid_id(height_map.grid)
        self._n_cells = height_map.grid.rows * height_map.grid.cols
        # An insertion-ordered set: a cell keeps its place when marked again.
        self._pending: dict[int, None] = {}
        # The cells of each frame encoded lately, oldest first, and their total size.
        self._sent: dict[bytes, NDArray[np.int64]] = {}
        self._sent_bytes = 0
        self.retain_bytes = int(retain_bytes)
        self.updates_built = 0
        self.cells_built = 0
        self.cells_requeued = 0

    def __len__(self) -> int:
        """Cells waiting to be sent."""
        return len(self._pending)

    def mark(self, flat_idx: ArrayLike) -> None:
        """Mark cells as changed (e.g. what ``HeightMap.insert_points`` returned).

        Parameters
        ----------
        flat_idx : array_like of int, shape (K,)
            Flat cell indices of the map, in ``[0, rows * cols)``.
        """
        idx = np.asarray(flat_idx)
        if idx.size == 0:
            return
        if idx.ndim != 1 or idx.dtype.kind not in "iu":  # signed or unsigned integers
            raise ValueError(f"flat_idx: expected integer indices of shape (K,), got {idx.shape}")
        cells = idx.tolist()  # the bounds on the list: numpy's min and max cost more
        if min(cells) < 0 or max(cells) >= self._n_cells:
            raise ValueError(f"flat_idx: expected indices in [0, {self._n_cells})")
        self._pending.update(dict.fromkeys(cells))

    def build(self, t: float, seq: int, *, max_bytes: int | None = None) -> TerrainUpdate | None:
        """A terrain update of the oldest-marked cells, within ``max_bytes`` on the wire.

        Parameters
        ----------
        t : float
            Now, s; not before any cell's time of observation.
        seq : int
            The message sequence number to use (the agent's counter).
        max_bytes : int, optional
            Byte budget for the update's frames
            (:func:`swarmsearch.comms.terrain_cells.max_terrain_cells`); default: everything
            waiting, up to 6630 cells (255 frames).

        Returns
        -------
        TerrainUpdate or None
            ``None`` if nothing is waiting or the budget holds no cell. The cells in
            it are no longer marked.
        """
        n = min(len(self._pending), _MAX_CELLS)
        if max_bytes is not None:
            n = min(n, max_terrain_cells(max_bytes))
        if n == 0:
            return None
        idx = np.fromiter(itertools.islice(self._pending, n), dtype=np.int64, count=n)
        h, var, tm = self._map.cells(idx)
        known = np.isfinite(h)  # always, for cells the map changed; a guard all the same
        cells = (idx, h, var, tm)
        if not known.all():  # (the update copies its arrays: no indexing when all known)
            cells = tuple(a[known] for a in cells)
        update = TerrainUpdate(self.sender, seq, t, *cells, grid_id=self.grid_id)
        if n == len(self._pending):  # all of them (the budget mostly holds everything)
            self._pending.clear()
        else:
            for i in idx.tolist():
                del self._pending[i]
        self.updates_built += 1
        self.cells_built += update.n_cells
        return update

    def encode(self, update: TerrainUpdate) -> list[bytes]:
        """The update's frames (:func:`~swarmsearch.comms.encoding.encode_terrain`), each
        remembered with its cells until :attr:`retain_bytes` of newer frames follow."""
        # Forget the oldest first, before this batch: every earlier batch's refusals
        # have been handed back by now.
        while self._sent_bytes > self.retain_bytes:
            oldest = next(iter(self._sent))
            del self._sent[oldest]
            self._sent_bytes -= len(oldest)
        frames = []
        for frame, cells in encode_terrain(update):
            if frame not in self._sent:
                self._sent[frame] = cells
                self._sent_bytes += len(frame)
            frames.append(frame)
        return frames

    def requeue(self, refused_frames: Iterable[bytes]) -> int:
        """Mark again the cells of our terrain frames that the network refused.

        The cells are those :meth:`encode` kept for each frame; frames it did not
        encode (other messages, other senders) are ignored, so the whole list
        :meth:`~swarmsearch.comms.network.SimulatedNetwork.send` returned may be
        passed. The cells go to the front: they have waited longest.

        Returns
        -------
        int
            Number of cells marked again.
        """
        cells: list[int] = []
        for frame in refused_frames:
            got = self._sent.pop(bytes(frame), None)
            if got is not None:
                self._sent_bytes -= len(frame)
                cells.extend(got.tolist())
        if cells:
            self._pending = dict.fromkeys(cells) | self._pending
            self.cells_requeued += len(cells)
        return len(cells)
