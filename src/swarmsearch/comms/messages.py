"""What the aircraft share: one frozen record per message type, and nothing else.

The paper's "Data Sharing" section lists what each aircraft must provide:
"observations of terrain, current mode of operation, ... and own-ship position and
velocity"; after mapping, "one of the aircraft ... runs the building detection routine
and sends the list of buildings to the other", and "from that point forward [they]
share changes to their mode and the number of the building which they will search
next". Hence:

=====================  =====================================================
message                carries
=====================  =====================================================
:class:`TerrainUpdate`  changed cells of the 2.5D height map (index, height,
                        variance, time of observation)
:class:`ModeReport`     the current mode (the agent's ``Mode`` value)
:class:`StateReport`    own-ship position, velocity and heading
:class:`BuildingList`   the detected buildings (rectangles)
:class:`SearchClaim`    the building the sender will search next
:class:`SearchResult`   a building searched; fugitive found or not, and where
:class:`MappingAimpoint` the aimpoint the sender maps towards (ours, not the
                        paper's: so that the others avoid it, issue #4)
=====================  =====================================================

Every message carries ``sender`` (aircraft id, 0..254), ``seq`` (the sender's message
sequence number, 0..65535, one counter for all types; it wraps) and ``t`` (the
sender's mission time, seconds, 0 <= t < 4294967.2955, the uint32 millisecond range
of the wire format). The records validate at construction and hold plain values
(tuples, read-only arrays), so a message cannot change after it is built.

The height map stores a variance, not the paper's "confidence", and the receiver's
merge (:meth:`swarmsearch.mapping.height_map.HeightMap.merge_cells`) takes exactly
``(flat_idx, height, variance, time)``, so that is what a :class:`TerrainUpdate` holds.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

__all__ = [
    "MAX_SENDER",
    "MAX_TIME_S",
    "MODES",
    "BuildingList",
    "BuildingRecord",
    "MappingAimpoint",
    "Message",
    "ModeReport",
    "SearchClaim",
    "SearchResult",
    "StateReport",
    "TerrainUpdate",
]

MODES: tuple[str, ...] = ("MAP", "FIND_BLDGS", "SELECT_NEXT", "SEARCH", "CORRAL", "LOITER")
"""The agent's mode names (``swarmsearch.agent.modes.Mode`` values), in wire-code order.

comms may not import the agent, so the names are repeated here; a test checks that
they equal the ``Mode`` enum's values.
"""

MAX_SENDER = 254
"""Largest aircraft id: the MAVLink system id is ``sender + 1`` and must fit a byte."""

MAX_TIME_S = (2**32 - 1) / 1000.0
"""Largest message time, s: the wire carries milliseconds in a uint32 (49.7 days)."""

_MAX_SEQ = 2**16 - 1
_MAX_ID = 2**16 - 2  # building ids are uint16 on the wire; 65535 means "none"


def _check_header(obj: object) -> None:
    name = type(obj).__name__
    sender = obj.sender  # type: ignore[attr-defined]
    seq = obj.seq  # type: ignore[attr-defined]
    t = obj.t  # type: ignore[attr-defined]
    if not (_is_int(sender) and 0 <= sender <= MAX_SENDER):
        raise ValueError(f"{name}.sender: expected an int in [0, {MAX_SENDER}], got {sender!r}")
    if not (_is_int(seq) and 0 <= seq <= _MAX_SEQ):
        raise ValueError(f"{name}.seq: expected an int in [0, {_MAX_SEQ}], got {seq!r}")
    if not (_is_real(t) and 0.0 <= t <= MAX_TIME_S):
        raise ValueError(f"{name}.t: expected a time in [0, {MAX_TIME_S}] s, got {t!r}")
    # Normalised to plain int and float (already so for nearly every message)
    if type(sender) is not int:
        object.__setattr__(obj, "sender", int(sender))
    if type(seq) is not int:
        object.__setattr__(obj, "seq", int(seq))
    if type(t) is not float:
        object.__setattr__(obj, "t", float(t))


def _is_int(x: object) -> bool:
    if type(x) is int:  # the common case first: isinstance of a union costs more
        return True
    return isinstance(x, int | np.integer) and not isinstance(x, bool)


def _is_real(x: object) -> bool:
    if type(x) is float:
        return math.isfinite(x)
    return (
        isinstance(x, int | float | np.integer | np.floating)
        and not isinstance(x, bool)
        and math.isfinite(x)
    )


def _vector(obj: object, attr: str, n: int) -> None:
    name = type(obj).__name__
    value = getattr(obj, attr)
    try:
        v = tuple(map(float, value))
    except (TypeError, ValueError):
        raise ValueError(f"{name}.{attr}: expected {n} finite numbers, got {value!r}") from None
    if len(v) != n or not all(map(math.isfinite, v)):
        raise ValueError(f"{name}.{attr}: expected {n} finite numbers, got {value!r}")
    object.__setattr__(obj, attr, v)


def _scalar(obj: object, attr: str, *, low: float | None = None) -> None:
    name = type(obj).__name__
    value = getattr(obj, attr)
    if not _is_real(value) or (low is not None and value < low):
        bound = "" if low is None else f" >= {low}"
        raise ValueError(f"{name}.{attr}: expected a finite number{bound}, got {value!r}")
    if type(value) is not float:
        object.__setattr__(obj, attr, float(value))


def _building_id(obj: object, attr: str, *, optional: bool = False) -> None:
    name = type(obj).__name__
    value = getattr(obj, attr)
    if optional and value is None:
        return
    if not (_is_int(value) and 0 <= value <= _MAX_ID):
        none = " or None" if optional else ""
        raise ValueError(f"{name}.{attr}: expected an int in [0, {_MAX_ID}]{none}, got {value!r}")
    object.__setattr__(obj, attr, int(value))


def _read_only(a: NDArray) -> NDArray:
    a.setflags(write=False)
    return a


# ---------------------------------------------------------------------------------------
@dataclass(frozen=True, eq=False)
class TerrainUpdate:
    """Changed cells of the sender's 2.5D height map, ready for ``HeightMap.merge_cells``.

    Attributes
    ----------
    sender, seq, t
        See the module docstring.
    flat_idx : ndarray of int64, shape (K,)
        Flat cell index ``row * cols + col`` on the shared map grid, in ``[0, 2**32)``.
    height : ndarray of float64, shape (K,)
        Top-surface height, metres (world z), finite, ``|height| < 32000``.
    variance : ndarray of float64, shape (K,)
        Height variance, m^2, ``>= 0`` (``inf``: unknown; the receiver skips the cell).
    time : ndarray of float64, shape (K,)
        Time of the observation that last changed the cell, s, finite and ``<= t``.
    grid_id : int
        :func:`swarmsearch.comms.terrain_cells.grid_id` of the grid the indices refer to, so that
        a receiver on another grid can refuse the cells; 0 means unspecified.

    Equality is not defined (arrays); compare the fields.

    Examples
    --------
    >>> u = TerrainUpdate(0, 7, 12.5, [3, 4], [1.0, 2.0], [0.01, 0.04], [12.0, 12.4])
    >>> u.flat_idx, u.n_cells
    (array([3, 4]), 2)
    """

    sender: int
    seq: int
    t: float
    flat_idx: NDArray[np.int64]
    height: NDArray[np.float64]
    variance: NDArray[np.float64]
    time: NDArray[np.float64]
    grid_id: int = 0

    def __post_init__(self) -> None:
        _check_header(self)
        idx = np.asarray(self.flat_idx)
        if idx.ndim != 1:
            raise ValueError(f"TerrainUpdate.flat_idx: expected shape (K,), got {idx.shape}")
        if idx.size and idx.dtype.kind not in "iu":  # signed or unsigned integers
            raise ValueError("TerrainUpdate.flat_idx: expected integer cell indices")
        idx = idx.astype(np.int64)
        if idx.size and (idx.min() < 0 or idx.max() > 2**32 - 1):
            raise ValueError("TerrainUpdate.flat_idx: expected indices in [0, 2**32)")
        arrays = {}
        for name in ("height", "variance", "time"):
            a = np.array(getattr(self, name), dtype=np.float64)
            if a.shape != idx.shape:
                raise ValueError(
                    f"TerrainUpdate.{name}: expected shape {idx.shape} like flat_idx, got {a.shape}"
                )
            arrays[name] = a
        h, v, tm = arrays["height"], arrays["variance"], arrays["time"]
        # Each check by a reduction or two: NaN propagates through min and max and
        # fails every comparison, so these refuse exactly what the elementwise tests
        # would (an update is built for every send and every receipt).
        if idx.size:
            if not np.abs(h).max() < 32000.0:
                raise ValueError("TerrainUpdate.height: expected finite heights, |h| < 32000 m")
            if not v.min() >= 0:
                raise ValueError("TerrainUpdate.variance: expected variances >= 0 (inf: unknown)")
            first, last = tm.min(), tm.max()
            if not (math.isfinite(first) and math.isfinite(last)):
                raise ValueError("TerrainUpdate.time: expected finite observation times")
            if last > self.t:
                raise ValueError(
                    f"TerrainUpdate.time: observation times must not be after the message "
                    f"time t = {self.t}, got up to {last}"
                )
        if not (_is_int(self.grid_id) and 0 <= self.grid_id <= 0xFFFF):
            raise ValueError(
                f"TerrainUpdate.grid_id: expected an int in [0, 65535], got {self.grid_id!r}"
            )
        object.__setattr__(self, "grid_id", int(self.grid_id))
        object.__setattr__(self, "flat_idx", _read_only(idx))
        for name, a in arrays.items():
            object.__setattr__(self, name, _read_only(a))

    @property
    def n_cells(self) -> int:
        """Number of cells carried."""
        return int(self.flat_idx.size)


@dataclass(frozen=True)
class ModeReport:
    """The sender's current mode, sent on every change.

    Attributes
    ----------
    mode : str
        One of :data:`MODES` (an agent ``Mode`` is accepted: it is a ``str``).

    >>> ModeReport(1, 0, 3.0, "SEARCH").mode
    'SEARCH'
    """

    sender: int
    seq: int
    t: float
    mode: str

    def __post_init__(self) -> None:
        _check_header(self)
        if not (isinstance(self.mode, str) and str(self.mode) in MODES):
            raise ValueError(f"ModeReport.mode: expected one of {MODES}, got {self.mode!r}")
        # A StrEnum member becomes its plain value, so the record compares and prints
        # the same whether it was built by the agent or by the decoder.
        object.__setattr__(self, "mode", str.__str__(self.mode))


@dataclass(frozen=True)
class StateReport:
    """Own-ship position, velocity and heading, for collision avoidance and sequencing.

    Attributes
    ----------
    position : tuple of 3 float
        World ENU position, metres.
    velocity : tuple of 3 float
        World ENU velocity, m/s.
    heading : float
        Yaw, radians counterclockwise from east.

    >>> StateReport(0, 1, 0.5, (1, 2, 3), (0, 0, 0), 0.0).position
    (1.0, 2.0, 3.0)
    """

    sender: int
    seq: int
    t: float
    position: tuple[float, float, float]
    velocity: tuple[float, float, float]
    heading: float

    def __post_init__(self) -> None:
        _check_header(self)
        _vector(self, "position", 3)
        _vector(self, "velocity", 3)
        _scalar(self, "heading")


@dataclass(frozen=True)
class BuildingRecord:
    """One detected building: the rectangle fitted to a blob of the height map.

    Attributes
    ----------
    building_id : int
        Id, unique in its list, in [0, 65534].
    center_xy : tuple of 2 float
        Rectangle centre, metres.
    length_m, width_m : float
        Sides, metres (>= 0), length along ``heading_rad``.
    heading_rad : float
        Direction of the length side, radians counterclockwise from east.
    height_m : float
        Roof height, metres (world z).
    """

    building_id: int
    center_xy: tuple[float, float]
    length_m: float
    width_m: float
    heading_rad: float
    height_m: float

    def __post_init__(self) -> None:
        _building_id(self, "building_id")
        _vector(self, "center_xy", 2)
        _scalar(self, "length_m", low=0.0)
        _scalar(self, "width_m", low=0.0)
        _scalar(self, "heading_rad")
        _scalar(self, "height_m")


@dataclass(frozen=True)
class BuildingList:
    """The buildings found by the aircraft that ran detection, sent once.

    Attributes
    ----------
    buildings : tuple of BuildingRecord
        In the sender's order; ids are unique. May be empty (nothing was found).

    >>> b = BuildingRecord(4, (10.0, 20.0), 12.0, 8.0, 0.3, 9.0)
    >>> BuildingList(0, 2, 60.0, [b]).buildings[0].building_id
    4
    """

    sender: int
    seq: int
    t: float
    buildings: tuple[BuildingRecord, ...] = field(default=())

    def __post_init__(self) -> None:
        _check_header(self)
        try:
            items = tuple(self.buildings)
        except TypeError:
            raise ValueError(
                f"BuildingList.buildings: expected a sequence of BuildingRecord, "
                f"got {self.buildings!r}"
            ) from None
        if not all(isinstance(b, BuildingRecord) for b in items):
            raise ValueError("BuildingList.buildings: expected BuildingRecord items")
        ids = [b.building_id for b in items]
        if len(set(ids)) != len(ids):
            raise ValueError(f"BuildingList.buildings: building ids must be unique, got {ids}")
        object.__setattr__(self, "buildings", items)


@dataclass(frozen=True)
class SearchClaim:
    """The building the sender will search next; ``None`` withdraws its claim.

    >>> SearchClaim(1, 9, 70.0, 3).building_id
    3
    """

    sender: int
    seq: int
    t: float
    building_id: int | None

    def __post_init__(self) -> None:
        _check_header(self)
        _building_id(self, "building_id", optional=True)


@dataclass(frozen=True)
class SearchResult:
    """A building has been searched: was the fugitive there, and where.

    Attributes
    ----------
    building_id : int
    found : bool
    fugitive_xyz : tuple of 3 float or None
        Where he was seen, metres; given if and only if ``found``.

    >>> SearchResult(0, 10, 80.0, 3, True, (1.0, 2.0, 0.0)).found
    True
    """

    sender: int
    seq: int
    t: float
    building_id: int
    found: bool
    fugitive_xyz: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        _check_header(self)
        _building_id(self, "building_id")
        if not isinstance(self.found, bool | np.bool_):
            raise ValueError(f"SearchResult.found: expected a bool, got {self.found!r}")
        object.__setattr__(self, "found", bool(self.found))
        if self.found != (self.fugitive_xyz is not None):
            raise ValueError(
                "SearchResult.fugitive_xyz: expected a position if and only if found is True"
            )
        if self.found:
            _vector(self, "fugitive_xyz", 3)


@dataclass(frozen=True)
class MappingAimpoint:
    """The aimpoint the sender is mapping towards, so that the others choose elsewhere.

    >>> MappingAimpoint(0, 3, 5.0, (40.0, 60.0)).xy
    (40.0, 60.0)
    """

    sender: int
    seq: int
    t: float
    xy: tuple[float, float]

    def __post_init__(self) -> None:
        _check_header(self)
        _vector(self, "xy", 2)


Message = (
    TerrainUpdate
    | ModeReport
    | StateReport
    | BuildingList
    | SearchClaim
    | SearchResult
    | MappingAimpoint
)
"""Any message (a type alias for annotations and ``isinstance``)."""
