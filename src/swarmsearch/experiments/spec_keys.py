"""The stable names of sweep points: canonical JSON and the key hashed from it.

A point (a flat dict of parameters, :meth:`swarmsearch.experiments.spec.Spec.points`)
is named by :func:`point_key`, the first 16 hex digits of the SHA-256 of its
:func:`canonical_json`: sorted keys, no spaces, ASCII, a whole float written as an
integer (so ``20`` and ``20.0`` are one point). The sweep names each run's file by it.
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Mapping
from typing import Any

__all__ = ["canonical_json", "point_key"]

# Whole floats below 2**53 are written as integers in the canonical form: exact there.
_EXACT_INT = 2.0**53


def _normalise(value: Any) -> Any:
    """A JSON-ready value with whole floats as integers (``20.0`` -> ``20``)."""
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, got {value!r}")
        if value.is_integer() and abs(value) < _EXACT_INT:
            return int(value)
        return value
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return _normalise(value.item())
    if isinstance(value, list | tuple):
        return [_normalise(v) for v in value]
    if isinstance(value, Mapping):
        return {str(k): _normalise(v) for k, v in value.items()}
    raise TypeError(f"cannot put a {type(value).__name__} in a point: {value!r}")


def canonical_json(value: Any) -> str:
    """The canonical JSON text of a point (or any plain value) that keys are hashed from.

    Sorted keys, no spaces, ASCII only, whole floats as integers; other floats in
    Python's shortest round-trip form (the same on every platform and version).

    >>> canonical_json({"speed_fts": 20.0, "aircraft": 1, "loss": 0.25})
    '{"aircraft":1,"loss":0.25,"speed_fts":20}'
    """
    return json.dumps(
        _normalise(value), sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False
    )


def point_key(point: Mapping[str, Any]) -> str:
    """A run's stable name: the first 16 hex digits of SHA-256 of its canonical JSON.

    >>> point_key({"scenario": "tiny", "speed_fts": 20, "seed": 0})
    'f3f108675b061839'
    >>> point_key({"seed": 0, "speed_fts": 20.0, "scenario": "tiny"})
    'f3f108675b061839'
    """
    return hashlib.sha256(canonical_json(dict(point)).encode("ascii")).hexdigest()[:16]
