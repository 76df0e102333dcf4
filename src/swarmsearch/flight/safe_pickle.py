"""Pickles between our own processes, unpickled with an allowlist.

The world uploads each agent's mission (its :class:`~swarmsearch.agent.AgentConfig`)
and collects each agent's final state for the result as pickles: they are records of
this package. A pickle can name any callable, so :func:`loads` refuses every class
outside this package, numpy and a few harmless builtins: a corrupt or hostile message
is a clear :class:`UnpicklingError`, never code run.
"""

from __future__ import annotations

import io
import pickle
from typing import Any

__all__ = ["dumps", "loads"]

_ALLOWED = {
    ("builtins", n) for n in ("slice", "set", "frozenset", "complex", "range", "bytearray")
} | {("collections", n) for n in ("deque", "OrderedDict", "defaultdict")}
# How numpy pickles arrays, dtypes and scalars (numpy 1.x and 2.x module names).
_NUMPY = {"dtype", "ndarray", "_frombuffer", "_reconstruct", "scalar"}


class _Allowlist(pickle.Unpickler):
    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        if module.split(".")[0] == "numpy" and name in _NUMPY:
            return super().find_class(module, name)
        if module.startswith("swarmsearch.") and not name.startswith("__"):
            obj = super().find_class(module, name)
            if isinstance(obj, type):  # our records and enums, never a function
                return obj
        raise pickle.UnpicklingError(f"refused class {module}.{name}")


def dumps(obj: Any) -> bytes:
    """``obj`` as a pickle (protocol 5)."""
    return pickle.dumps(obj, protocol=5)


def loads(data: bytes) -> Any:
    """The object in ``data``; ``pickle.UnpicklingError`` for anything not allowed."""
    try:
        return _Allowlist(io.BytesIO(data)).load()
    except pickle.UnpicklingError:
        raise
    except Exception as exc:  # truncated or corrupt bytes
        raise pickle.UnpicklingError(f"corrupt pickle ({type(exc).__name__}: {exc})") from None
