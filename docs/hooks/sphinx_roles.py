"""Griffe extension for the docs site: Sphinx cross-reference roles in docstrings as autorefs.

The package's docstrings are Google-style with Sphinx roles (``:class:`~a.b.C```, ``:func:``,
``:meth:``, ``:attr:``, ``:data:``, ``:mod:``, ``:exc:``, ``:obj:``), which Markdown would print
as they are. Once griffe has loaded the whole package this extension rewrites every docstring:

- a role whose target griffe resolves inside the package (absolute, or relative to the object,
  its class or its module, as Sphinx resolves it, or else the one public object of the package
  with that name) becomes an autoref to the object's canonical path: a link where the API
  reference renders the object, code text where it does not;
- a role naming another library (gymnasium, numpy, mujoco, ...), or a name that griffe does not
  model but the module's source defines (a class made inside a function, a tuple assignment),
  becomes code text;
- a role whose target exists nowhere is logged as a warning, which fails ``mkdocs build
  --strict``: a broken reference breaks the build;
- reStructuredText's ``::`` before a literal block becomes ``:`` (the indented block stays a
  code block in Markdown).

mkdocs.yml loads it as an extension of mkdocstrings' python handler.
"""

from __future__ import annotations

import html
import logging
import re
from pathlib import Path
from typing import Any

import griffe

_log = logging.getLogger("mkdocs.hooks.sphinx_roles")

ROLE = re.compile(r":(?:py:)?(class|func|meth|attr|data|mod|exc|obj|const):`(~?)([^`<>]+?)`")
LITERAL_BLOCK = re.compile(r"(\S)::(\n\s*\n)")
EXTERNAL = ("gymnasium", "gym", "numpy", "np", "mujoco", "torch", "stable_baselines3", "sb3",
            "ray", "cma", "numba", "scipy", "pytest", "dm_control", "mink", "matplotlib",
            "threadpoolctl", "collections", "typing", "dataclasses", "pathlib", "math",
            "functools", "ctypes", "multiprocessing", "concurrent", "pickle", "json", "csv",
            "hypothesis", "tqdm", "pybvh", "imageio", "argparse", "logging", "os", "sys")
"""Top-level names of other libraries: their roles become code text (no inventories are
loaded, so the build needs no network)."""


def _lookup(collection: griffe.ModulesCollection, path: str) -> griffe.Object | None:
    """The object at ``path`` (aliases followed), or None."""
    try:
        obj = collection.get_member(path)
    except Exception:  # griffe raises several kinds for a missing name
        return None
    try:
        return obj.final_target if isinstance(obj, griffe.Alias) else obj
    except Exception:  # an alias to something outside the package
        return None


def _candidates(obj: griffe.Object, target: str) -> list[str]:
    """Where Sphinx would look for ``target`` named in ``obj``'s docstring, nearest first."""
    target = target.lstrip(".")
    scopes = []
    scope: griffe.Object | None = obj
    while scope is not None:
        scopes.append(scope.path)
        scope = scope.parent
    return [f"{path}.{target}" for path in scopes] + [target]


def _by_name(pkg: griffe.Module) -> dict[str, list[griffe.Object]]:
    """Every object of the package under its own name (aliases left out)."""
    index: dict[str, list[griffe.Object]] = {}
    for obj in _walk(pkg):
        index.setdefault(obj.name, []).append(obj)
    return index


def _defined_in_source(obj: griffe.Object, target: str) -> bool:
    """Whether the source file of ``obj``'s module defines ``target``'s last name."""
    try:
        source = Path(obj.module.filepath).read_text()
    except (OSError, TypeError, AttributeError):
        return False
    name = re.escape(target.rsplit(".", 1)[-1])
    definition = (rf"^\s*(?:class|def)\s+{name}\b"  # a class or function, at any depth
                  rf"|^\s*(?:\w+\s*,\s*)*{name}\s*(?:,\s*\w+\s*)*(?::[^=\n]*)?=(?!=)")  # a = ...
    return re.search(definition, source, re.M) is not None


def _title(kind: str, target: str, short: bool) -> str:
    name = target.rsplit(".", 1)[-1] if short else target.lstrip(".")
    if kind in ("func", "meth"):
        name += "()"
    return f"<code>{html.escape(name)}</code>"


def rewrite(text: str, obj: griffe.Object, collection: griffe.ModulesCollection,
            by_name: dict[str, list[griffe.Object]]) -> str:
    """``text`` with its Sphinx roles as autorefs or code and ``::`` as ``:``."""

    def role(match: re.Match[str]) -> str:
        kind, tilde = match.group(1), match.group(2)
        target = re.sub(r"\s+", "", match.group(3))
        title = _title(kind, target, bool(tilde))
        if target.split(".", 1)[0] in EXTERNAL:
            return title
        for path in _candidates(obj, target):
            found = _lookup(collection, path)
            if found is not None:
                return _autoref(found, title)
        named = [o for o in by_name.get(target.rsplit(".", 1)[-1], []) if o.is_public]
        if len(named) == 1 and named[0].path.endswith(target.lstrip(".")):
            return _autoref(named[0], title)
        if _defined_in_source(obj, target):
            return title
        _log.warning("%s: broken cross-reference :%s:`%s`", obj.path, kind, target)
        return title

    return LITERAL_BLOCK.sub(r"\1:\2", ROLE.sub(role, text))


def _autoref(obj: griffe.Object, title: str) -> str:
    return f'<autoref identifier="{html.escape(obj.path)}" optional>{title}</autoref>'


def _walk(obj: griffe.Object):
    yield obj
    for member in obj.members.values():
        if isinstance(member, griffe.Alias):
            continue
        yield from _walk(member)


class SphinxRoles(griffe.Extension):
    """Rewrite the Sphinx roles of every docstring of a package once it is loaded."""

    def on_package(self, *, pkg: griffe.Module, loader: griffe.GriffeLoader,
                   **kwargs: Any) -> None:
        by_name = _by_name(pkg)
        for obj in _walk(pkg):
            if obj.docstring is not None:
                obj.docstring.value = rewrite(obj.docstring.value, obj,
                                              loader.modules_collection, by_name)
