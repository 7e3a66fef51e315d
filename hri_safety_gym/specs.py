"""Objects named by ``package.module:attribute`` specs: a user's filter, method or controller.

:func:`import_spec` is the one loader of such specs (the methods of
:func:`hri_safety_gym.methods.make_method`, the controllers of ``--controller``). The current
directory is importable, as it is for ``python -m``: a package in the folder a command runs from
needs neither ``PYTHONPATH`` nor an install.
"""

from __future__ import annotations

import importlib
import os
import sys
from typing import Any

from hri_safety_gym.errors import ParameterError, close_match

SPEC_FORM = "package.module:attribute"
"""How a spec names an object: an importable module, a colon, an attribute of it (dots reach
into nested attributes, e.g. ``my_pkg.filters:Filters.half``)."""


def is_spec(text: str) -> bool:
    """True when ``text`` has the form of :data:`SPEC_FORM` (a colon; registered names and
    built-in names have none)."""
    return ":" in text


def import_path() -> None:
    """Put the current directory on ``sys.path`` (first, as ``python -m`` does) unless it is
    there already (as itself or as ``""``)."""
    cwd = os.getcwd()
    if cwd not in sys.path and "" not in sys.path:
        sys.path.insert(0, cwd)


def import_spec(spec: str, kind: str) -> Any:
    """The object ``spec`` names (``"my_pkg.filters:Half"``), imported with the current
    directory on ``sys.path``.

    Args:
        spec: ``package.module:attribute``.
        kind: what the spec is for ("method", "controller"), for the messages.

    Raises:
        ParameterError: a spec not of that form, a module that cannot be imported (with the
            import error and where it was searched), or a missing attribute (with the closest
            attribute the module has).
    """
    module_name, sep, attribute = spec.partition(":")
    if not (sep and module_name.strip() and attribute.strip()):
        raise ParameterError(f"{kind} {spec!r} must be {SPEC_FORM!r}")
    import_path()
    try:
        module = importlib.import_module(module_name)
    except ImportError as err:
        raise ParameterError(
            f"{kind} {spec!r}: cannot import {module_name!r} ({err}); searched the current "
            f"directory {os.getcwd()} and sys.path (install the package, e.g. 'pip install -e "
            ".', or run from the folder that holds it)") from None
    value: Any = module
    for name in attribute.split("."):
        if not hasattr(value, name):
            near = close_match(name, (n for n in dir(value) if not n.startswith("_")))
            owner = module_name if value is module else getattr(value, "__name__", "it")
            raise ParameterError(f"{kind} {spec!r}: {owner} has no attribute {name!r}"
                                 + (f"; did you mean {near!r}?" if near else ""))
        value = getattr(value, name)
    return value
