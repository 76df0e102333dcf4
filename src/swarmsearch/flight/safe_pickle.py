"""Pickles between our own processes, unpickled with an allowlist.

The world uploads each agent's mission (its :class:`~swarmsearch.agent.AgentConfig`)
and collects each agent's final state for the result as pickles: they are records of
this package. A pickle can name any callable, so :func:`loads` refuses every class
outside this package, numpy and a few harmless builtins: a corrupt or hostile message
is a clear :class:`UnpicklingError`, never code run. The one exception is a strategy
plugin's package (a ``swarmsearch.strategies`` entry point's top-level package,
docs/strategies.md): its planner is part of the agent's state, and its classes (never
its functions) are admitted as this package's are; it is code the user installed and
every agent process runs anyway.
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


def _plugin_packages() -> frozenset[str]:
    """The top-level packages of the installed strategy plugins (not imported here)."""
    from importlib.metadata import entry_points

    from swarmsearch.planning.plugins import ENTRY_POINT_GROUP

    return frozenset(ep.module.split(".")[0] for ep in entry_points(group=ENTRY_POINT_GROUP))


class _Allowlist(pickle.Unpickler):
    def __init__(self, file: io.BytesIO) -> None:
        super().__init__(file)
        self._plugins: frozenset[str] | None = None  # looked up at the first need

    def _ours(self, module: str) -> bool:
        if module.startswith("swarmsearch."):
            return True
        if self._plugins is None:
            self._plugins = _plugin_packages()
        return module.split(".")[0] in self._plugins

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _ALLOWED:
            return super().find_class(module, name)
        if module.split(".")[0] == "numpy" and name in _NUMPY:
            return super().find_class(module, name)
        if not name.startswith("__") and self._ours(module):
            obj = super().find_class(module, name)
            if isinstance(obj, type):  # records, enums, planners: never a function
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
