"""The package's import layers: every import of a ``hri_safety_gym`` module points down
:data:`LAYERS`, and no modules import each other in a circle.

The imports are read from the source with :mod:`ast` (nothing is imported): ``import x`` and
``from x import y`` at module level and inside functions and classes, relative imports resolved
against the importing module. ``from pkg import name`` is an import of the submodule
``pkg.name`` when there is one, else of ``pkg``. Importing ``a.b.c`` also runs the ``__init__``
of ``a`` and ``a.b``; those implicit imports of the parent packages are not edges here (every
module would otherwise import the top-level package).
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

PACKAGE = "hri_safety_gym"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE

LAYERS: tuple[tuple[str, ...], ...] = (
    ("__main__",),
    ("pytest_plugin", "cli"),
    ("rl",),
    ("vector",),
    ("evaluation", "__init__"),
    ("methods",),
    ("baselines",),
    ("wrappers",),
    ("metrics", "envs"),
    ("specs",),
    ("safety",),
    ("errors", "jit", "_render_backend", "_version"),
)
"""The layers, top to bottom; a module may import modules of its own layer or of any layer
below it. An entry names a top-level module or subpackage of ``hri_safety_gym`` (``__init__``:
the package's own ``__init__.py``); a subpackage's layer holds all of its modules."""

RANK = {part: rank for rank, layer in enumerate(LAYERS) for part in layer}


def module_name(path: Path) -> str:
    """The dotted name of the module at ``path`` (a package by its ``__init__.py``)."""
    parts = (PACKAGE, *path.relative_to(ROOT).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


MODULES = {module_name(path): path for path in sorted(ROOT.rglob("*.py"))}


def layer_of(module: str) -> str:
    """The :data:`LAYERS` entry of a module of the package."""
    parts = module.split(".")
    return "__init__" if len(parts) == 1 else parts[1]


def imports_of(module: str) -> set[str]:
    """The package's modules that ``module`` imports, anywhere in its source."""
    path = MODULES[module]
    package = module if path.name == "__init__.py" else module.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[:len(base) - (node.level - 1)]
                source = ".".join([*base, node.module] if node.module else base)
            else:
                source = node.module or ""
            for alias in node.names:
                submodule = f"{source}.{alias.name}"
                found.add(submodule if submodule in MODULES else source)
    return {name for name in found if name in MODULES and name != module}


GRAPH = {module: imports_of(module) for module in MODULES}


def test_every_module_has_a_layer():
    missing = sorted({layer_of(module) for module in MODULES} - set(RANK))
    assert not missing, f"modules of {PACKAGE} in no layer of LAYERS: {missing}"
    # the reader can find a module's layer only if the list names each entry once
    assert len(RANK) == sum(len(layer) for layer in LAYERS)


def test_the_imports_are_read():
    # a sample of known imports, so that a broken reader cannot pass the tests below
    assert f"{PACKAGE}.errors" in GRAPH[f"{PACKAGE}.evaluation.runner"]
    assert f"{PACKAGE}.cli" in GRAPH[f"{PACKAGE}.__main__"]
    assert f"{PACKAGE}.evaluation.workers" in GRAPH[f"{PACKAGE}.rl.table"]  # inside a function


def test_no_import_points_up_a_layer():
    upward = sorted(f"{module} ({layer_of(module)}) imports {target} ({layer_of(target)})"
                    for module, targets in GRAPH.items() for target in targets
                    if RANK[layer_of(target)] < RANK[layer_of(module)])
    assert not upward, "imports from a lower layer to a higher one:\n" + "\n".join(upward)


def find_circle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import circle of ``graph`` (its modules, the first repeated at the end), or None:
    a depth-first search that meets a module still on its path."""
    done: set[str] = set()
    path: list[str] = []
    on_path: set[str] = set()

    def visit(module: str) -> list[str] | None:
        path.append(module)
        on_path.add(module)
        for target in sorted(graph[module]):
            if target in on_path:
                return [*path[path.index(target):], target]
            if target not in done:
                circle = visit(target)
                if circle:
                    return circle
        path.pop()
        on_path.discard(module)
        done.add(module)
        return None

    for module in sorted(graph):
        if module not in done:
            circle = visit(module)
            if circle:
                return circle
    return None


@pytest.mark.parametrize(("graph", "circle"), [
    ({"a": {"b"}, "b": {"c"}, "c": set()}, None),
    ({"a": {"b"}, "b": {"c"}, "c": {"a"}}, ["a", "b", "c", "a"]),
    ({"a": {"b", "c"}, "b": {"c"}, "c": {"c"}}, ["c", "c"]),
])
def test_the_circle_search(graph, circle):
    assert find_circle(graph) == circle


def test_no_import_circle():
    circle = find_circle(GRAPH)
    assert circle is None, "import circle: " + " -> ".join(circle or [])
