"""No import circles inside swarmsearch: every module's imports run one way.

A circle (``a`` imports ``b``, which imports ``a``) works in Python only as long as
the names each side needs exist when the other side runs, so it breaks on an
innocent reordering, and it usually means two modules share what belongs in a
third. The planning package had one (strategies -> frontier -> strategies, held
together by an import inside a function); this test keeps the whole package free
of them.

The graph is read from the source with :mod:`ast`, without importing anything:

- a node is every module under ``src/swarmsearch`` (a package is its ``__init__``);
- an edge ``a -> b`` is an import in ``a`` that names ``b`` (``import b``,
  ``from b import x``; ``from p import m`` names the module ``p.m`` when there is
  one, else the package ``p``), relative imports resolved against ``a``'s package;
- only edges between swarmsearch modules count; imports inside functions count
  too (they close a circle as surely, only later), and so do imports under
  ``if TYPE_CHECKING:``; each edge is marked with its kind for the message;
- importing ``p.m`` also runs ``p/__init__``, but that implicit edge is not
  counted: every package whose ``__init__`` re-exports its modules would be a
  "circle", and Python handles that case by design.

The strongly connected components of that graph (Tarjan's algorithm, iterative so a
long chain cannot overflow the stack) of more than one module, or of one module that
imports itself, are the circles; the failure names one cycle through each, with the
file and line of every import in it.
"""

from __future__ import annotations

import ast
from collections import deque
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from itertools import pairwise
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGE_DIR = ROOT / "src" / "swarmsearch"


# -- reading the imports -------------------------------------------------------------


@dataclass(frozen=True)
class Edge:
    """One import of one module by another: where it is and when it runs.

    ``kind`` is "module" (runs when the importer is imported), "function" (inside a
    function body: runs when that is called) or "type-checking" (under ``if
    TYPE_CHECKING:``, never at run time).
    """

    source: str
    target: str
    path: Path
    line: int
    kind: str


def module_names(package_dir: Path) -> dict[str, Path]:
    """Every module under ``package_dir``, dotted name -> file (``pkg.__init__`` -> ``pkg``)."""
    root = package_dir.parent
    names: dict[str, Path] = {}
    for path in sorted(package_dir.rglob("*.py")):
        parts = list(path.relative_to(root).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        names[".".join(parts)] = path
    return names


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST) -> Iterable[tuple[ast.Import | ast.ImportFrom, str]]:
    """Every import statement in ``tree`` with its kind (see :class:`Edge`)."""
    stack: list[tuple[ast.AST, str]] = [(tree, "module")]
    while stack:
        node, kind = stack.pop()
        if isinstance(node, ast.Import | ast.ImportFrom):
            yield node, kind
            continue
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda):
            inner = "function" if kind == "module" else kind
            stack.extend((child, inner) for child in ast.iter_child_nodes(node))
        elif isinstance(node, ast.If) and _is_type_checking(node.test):
            stack.extend((child, "type-checking") for child in node.body)
            stack.extend((child, kind) for child in node.orelse)
        else:
            stack.extend((child, kind) for child in ast.iter_child_nodes(node))


def _resolve_base(importer: str, is_package: bool, module: str | None, level: int) -> str | None:
    """The absolute module an ``ImportFrom`` names; None if it climbs out of the tree."""
    if level == 0:
        return module
    parts = importer.split(".") if is_package else importer.split(".")[:-1]
    if level - 1 > len(parts) - 1:
        return None
    base = parts[: len(parts) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def _nearest_module(name: str, modules: Mapping[str, Path]) -> str | None:
    """``name`` if it is a module, else its nearest enclosing module (``import a.b``
    of a missing ``a.b`` still runs ``a``); None outside the tree."""
    parts = name.split(".")
    while parts:
        candidate = ".".join(parts)
        if candidate in modules:
            return candidate
        parts.pop()
    return None


def import_edges(package_dir: Path) -> list[Edge]:
    """Every import between modules of the package at ``package_dir`` (see module doc)."""
    modules = module_names(package_dir)
    edges: list[Edge] = []
    for source, path in modules.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        is_package = path.name == "__init__.py"
        for node, kind in _imports(tree):
            targets: list[str] = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            else:
                base = _resolve_base(source, is_package, node.module, node.level)
                if base is None:
                    continue
                for alias in node.names:
                    sub = f"{base}.{alias.name}"
                    targets.append(sub if sub in modules else base)
            for name in targets:
                target = _nearest_module(name, modules)
                if target is not None:
                    edges.append(Edge(source, target, path, node.lineno, kind))
    return edges


# -- finding the circles -------------------------------------------------------------


def strongly_connected(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of ``graph`` (node -> successors).

    Iterative (an explicit stack of successor iterators), so chains of any length
    are fine. Each component is sorted; the list is in Tarjan's (reverse
    topological) order. Nodes that appear only as successors are nodes too.
    """
    succ: dict[str, list[str]] = {n: sorted(set(s)) for n, s in graph.items()}
    for targets in list(succ.values()):
        for t in targets:
            succ.setdefault(t, [])
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    components: list[list[str]] = []
    counter = 0
    for root in sorted(succ):
        if root in index:
            continue
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        work = [(root, iter(succ[root]))]
        while work:
            node, children = work[-1]
            advanced = False
            for child in children:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(succ[child])))
                    advanced = True
                    break
                if child in on_stack:
                    low[node] = min(low[node], index[child])
            if advanced:
                continue
            work.pop()
            if work:
                parent = work[-1][0]
                low[parent] = min(low[parent], low[node])
            if low[node] == index[node]:
                component = []
                while True:
                    member = stack.pop()
                    on_stack.discard(member)
                    component.append(member)
                    if member == node:
                        break
                components.append(sorted(component))
    return components


def cycles(graph: Mapping[str, Iterable[str]]) -> list[list[str]]:
    """One shortest cycle through each circle of ``graph``, as ``[a, b, ..., a]``.

    A circle is a strongly connected component of two or more nodes, or one node
    with an edge to itself. The cycle starts at the component's first node (sorted)
    and is found by breadth-first search inside the component.
    """
    succ = {n: set(s) for n, s in graph.items()}
    found = []
    for component in strongly_connected(graph):
        start = component[0]
        if len(component) == 1 and start not in succ.get(start, ()):
            continue
        members = set(component)
        came_from: dict[str, str] = {}
        queue = deque([start])
        end = None
        while queue and end is None:
            node = queue.popleft()
            for child in sorted(succ.get(node, ())):
                if child == start:
                    end = node
                    break
                if child in members and child not in came_from:
                    came_from[child] = node
                    queue.append(child)
        assert end is not None  # a strongly connected component always closes
        path = [end]
        while path[-1] != start:
            path.append(came_from[path[-1]])
        found.append([*reversed(path), start])
    return found


def describe(component: list[str], cycle: list[str], edges: Iterable[Edge], root: Path) -> str:
    """A circle for a person: its modules, then ``cycle`` (one cycle through them) one
    line per import, with the file (relative to ``root``), line and kind."""
    by_pair: dict[tuple[str, str], Edge] = {}
    for e in edges:
        # Prefer the import that runs first: module level over function or typing.
        rank = {"module": 0, "function": 1, "type-checking": 2}
        key = (e.source, e.target)
        if key not in by_pair or rank[e.kind] < rank[by_pair[key].kind]:
            by_pair[key] = e
    lines = [
        f"circle of {len(component)} module(s): {', '.join(component)}",
        "  " + " -> ".join(cycle),
    ]
    for a, b in pairwise(cycle):
        e = by_pair[(a, b)]
        lines.append(
            f"    {a} -> {b}  ({e.path.relative_to(root)}:{e.line}, {e.kind}-level import)"
        )
    return "\n".join(lines)


def import_cycles(package_dir: Path) -> list[str]:
    """Every import circle of the package at ``package_dir``, described for a person."""
    edges = import_edges(package_dir)
    graph: dict[str, set[str]] = {name: set() for name in module_names(package_dir)}
    for e in edges:
        graph[e.source].add(e.target)
    members = {c[0]: c for c in strongly_connected(graph)}
    return [describe(members[c[0]], c, edges, package_dir.parent) for c in cycles(graph)]


# -- the contract ----------------------------------------------------------------------


def test_swarmsearch_has_no_import_cycles():
    found = import_cycles(PACKAGE_DIR)
    assert not found, "import cycles in swarmsearch:\n" + "\n".join(found)


def test_the_graph_covers_the_package():
    # Guard against a reader that silently sees nothing (which would pass the test
    # above): imports known to be there are edges, and every module is a node.
    pairs = {(e.source, e.target) for e in import_edges(PACKAGE_DIR)}
    assert ("swarmsearch.planning.strategies", "swarmsearch.planning.frontier") in pairs
    assert ("swarmsearch.planning.frontier", "swarmsearch.planning.base") in pairs
    assert ("swarmsearch.planning.places", "swarmsearch.planning.base") in pairs
    assert len(module_names(PACKAGE_DIR)) > 50


# -- the cycle finder on graphs whose answer is known -------------------------------------


def test_tarjan_finds_the_components_of_a_known_graph():
    graph = {
        "a": ["b"],
        "b": ["c"],
        "c": ["a", "d"],  # a -> b -> c -> a
        "d": ["e"],
        "e": ["d", "f"],  # d <-> e
        "f": [],
    }
    components = sorted(strongly_connected(graph))
    assert components == [["a", "b", "c"], ["d", "e"], ["f"]]
    assert cycles(graph) == [["d", "e", "d"], ["a", "b", "c", "a"]]


def test_a_dag_has_no_cycles_and_a_self_import_is_one():
    dag = {"a": ["b", "c"], "b": ["c"], "c": []}
    assert cycles(dag) == []
    assert cycles({"a": ["a"], "b": ["a"]}) == [["a", "a"]]


def test_the_cycle_named_is_a_shortest_one():
    # A big component a..e with a 2-cycle a <-> e: the one named goes round it.
    graph = {"a": ["b", "e"], "b": ["c"], "c": ["d"], "d": ["a"], "e": ["a"]}
    assert cycles(graph) == [["a", "e", "a"]]


def test_a_long_chain_does_not_overflow_the_stack():
    n = 20_000  # far past Python's recursion limit
    graph = {f"m{i}": [f"m{i + 1}"] for i in range(n)}
    assert cycles(graph) == []
    graph[f"m{n}"] = ["m0"]
    (cycle,) = cycles(graph)
    assert len(cycle) == n + 2 and cycle[0] == cycle[-1] == "m0"


# -- the reader on a package whose imports are known -----------------------------------------


def _write(root: Path, files: dict[str, str]) -> Path:
    for name, text in files.items():
        path = root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
    return root / "pkg"


def test_a_circle_closed_inside_a_function_fails(tmp_path):
    # The planning package's old circle in miniature: the registry imports the
    # baseline inside a function, the baseline imports helpers from the registry.
    pkg = _write(
        tmp_path,
        {
            "pkg/__init__.py": "",
            "pkg/sub/__init__.py": "from pkg.sub.registry import make\n",
            "pkg/sub/registry.py": (
                "def make():\n    from .baseline import Baseline\n    return Baseline()\n"
                "def _helper():\n    return 1\n"
            ),
            "pkg/sub/baseline.py": (
                "from pkg.sub.registry import _helper\nclass Baseline:\n    pass\n"
            ),
            "pkg/other.py": "import os\nimport numpy\nfrom pkg import sub\n",
        },
    )
    (message,) = import_cycles(pkg)
    head, cycle = message.splitlines()[:2]
    assert head == "circle of 2 module(s): pkg.sub.baseline, pkg.sub.registry"
    assert cycle.strip() == "pkg.sub.baseline -> pkg.sub.registry -> pkg.sub.baseline"
    assert "registry.py:2, function-level" in message
    assert "baseline.py:1, module-level" in message


def test_the_reader_resolves_imports(tmp_path):
    pkg = _write(
        tmp_path,
        {
            "pkg/__init__.py": "from . import a\n",
            "pkg/a.py": "from .b import x\nfrom ..outside import y\nimport pkg.c.d\n",
            "pkg/b.py": (
                "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg import a\n"
                "from pkg.c import d, NAME\n"
            ),
            "pkg/c/__init__.py": "NAME = 1\n",
            "pkg/c/d.py": "from .. import b\nfrom . import NAME\n",
        },
    )
    edges = {(e.source, e.target, e.kind) for e in import_edges(pkg)}
    assert edges == {
        ("pkg", "pkg.a", "module"),
        ("pkg.a", "pkg.b", "module"),
        ("pkg.a", "pkg.c.d", "module"),
        ("pkg.b", "pkg.a", "type-checking"),
        ("pkg.b", "pkg.c.d", "module"),
        ("pkg.b", "pkg.c", "module"),
        ("pkg.c.d", "pkg.b", "module"),
        ("pkg.c.d", "pkg.c", "module"),
    }
    # pkg.b <-> pkg.c.d is a circle, and pkg.a -> pkg.b -> pkg.a (typing) joins it.
    (message,) = import_cycles(pkg)
    assert message.splitlines()[:2] == [
        "circle of 3 module(s): pkg.a, pkg.b, pkg.c.d",
        "  pkg.a -> pkg.b -> pkg.a",
    ]
    assert "(pkg/b.py:3, type-checking-level import)" in message


@pytest.mark.parametrize(
    ("importer", "is_package", "module", "level", "expected"),
    [
        ("pkg.sub.mod", False, "x", 1, "pkg.sub.x"),
        ("pkg.sub.mod", False, None, 2, "pkg"),
        ("pkg.sub", True, "x", 1, "pkg.sub.x"),
        ("pkg.sub", True, "x", 2, "pkg.x"),
        ("pkg.mod", False, "x", 3, None),
        ("pkg.mod", False, "os.path", 0, "os.path"),
    ],
)
def test_relative_imports_resolve_against_the_package(
    importer, is_package, module, level, expected
):
    assert _resolve_base(importer, is_package, module, level) == expected
