"""Atomic file writes: a temp file in the target directory, then a rename.

A reader (or a resumed sweep) never sees a half-written file, and a crash mid-write
leaves the previous version intact.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Mapping
from dataclasses import fields, is_dataclass
from pathlib import Path
from typing import Any

import numpy as np


def atomic_write_bytes(path: str | Path, data: bytes, *, mode: int | None = None) -> Path:
    """Write ``data`` to ``path`` atomically; returns the path.

    The data goes to a temporary file beside ``path`` (created 0600 by
    :func:`tempfile.mkstemp`) that is renamed over it: a reader never sees half a file.
    ``mode``, when given, is set on the temporary file before anything is written
    (whatever the umask), so the file never has other permissions, not even briefly.
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        if mode is not None:
            os.fchmod(fd, mode)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


def atomic_write_text(path: str | Path, text: str) -> Path:
    """Write UTF-8 text to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def write_json(path: str | Path, obj: Any) -> Path:
    """Write ``obj`` as indented JSON atomically (NaN is refused: use None)."""
    return atomic_write_text(path, json.dumps(obj, indent=2, allow_nan=False) + "\n")


def plain_json(obj: Any) -> Any:
    """``obj`` as plain JSON values: the one cleaner for every document we write.

    Dataclasses become dicts of their fields, mappings dicts with string keys, tuples,
    lists and arrays lists, numpy scalars Python scalars, and a non-finite float None
    (JSON has no NaN). Anything else is returned as it is.

    >>> import numpy as np
    >>> plain_json({"a": (np.float64(1.5), float("inf")), 2: np.arange(2)})
    {'a': [1.5, None], '2': [0, 1]}
    """
    if is_dataclass(obj) and not isinstance(obj, type):
        return {f.name: plain_json(getattr(obj, f.name)) for f in fields(obj)}
    if isinstance(obj, Mapping):
        return {str(k): plain_json(v) for k, v in obj.items()}
    if isinstance(obj, np.ndarray):
        return plain_json(obj.tolist())
    if isinstance(obj, tuple | list):
        return [plain_json(x) for x in obj]
    if isinstance(obj, np.generic):
        obj = obj.item()
    if isinstance(obj, float) and not math.isfinite(obj):
        return None
    return obj
