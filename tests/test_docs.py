"""The documentation stays a reference: no history of its making, every public name in the API
reference, and the examples on the pages run.

The site itself is built by ``mkdocs build --strict`` in CI (``.ci/run``), which fails on broken
links and on docstring cross-references that name nothing.
"""

from __future__ import annotations

import importlib
import importlib.util
import pkgutil
import re
from pathlib import Path

import pytest

import hri_safety_gym

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

HISTORY = re.compile(r"issues? [0-9]|session [0-9]|machine [A-Z]\b|final[ ]code", re.IGNORECASE)
"""Narration of how the project was made: work items and work periods by number, machines by
letter, code called final. (The search of ``grep -rniE``, spelled so that this file does not
match itself.)"""

SKIPPED_DIRS = {".git", ".venv", "venv", "site", "build", "dist", "__pycache__", ".pytest_cache",
                ".ruff_cache", ".mypy_cache", ".hypothesis", "results"}
"""Not the repository's text: version control, environments, build and run outputs (the root
``results/`` is git-ignored; ``docs/results/`` is checked)."""

def text_files() -> list[tuple[Path, str]]:
    """Every text file of the repository, outside :data:`SKIPPED_DIRS`."""
    files = []
    for path in sorted(ROOT.rglob("*")):
        relative = path.relative_to(ROOT)
        if not path.is_file() or any(part in SKIPPED_DIRS or part.endswith(".egg-info")
                                     for part in relative.parts[:-1]):
            continue
        data = path.read_bytes()
        if b"\0" in data:
            continue
        try:
            files.append((relative, data.decode("utf-8")))
        except UnicodeDecodeError:
            continue
    return files


def test_no_history_of_the_making_in_the_repository():
    hits = []
    for relative, text in text_files():
        for number, line in enumerate(text.splitlines(), 1):
            if HISTORY.search(line):
                hits.append(f"{relative}:{number}: {line.strip()[:120]}")
    assert not hits, "history of the project's making:\n" + "\n".join(hits)


def public_packages() -> list[str]:
    """``hri_safety_gym`` and every subpackage that declares ``__all__``."""
    names = ["hri_safety_gym"]
    for info in pkgutil.walk_packages(hri_safety_gym.__path__, "hri_safety_gym."):
        if info.ispkg:
            names.append(info.name)
    return [name for name in names if hasattr(importlib.import_module(name), "__all__")]


def api_directives() -> set[str]:
    """The identifiers the API reference pages render (``::: identifier`` lines)."""
    found = set()
    for page in (DOCS / "api").glob("*.md"):
        found.update(re.findall(r"^::: *([\w.]+) *$", page.read_text(), re.M))
    return found


@pytest.mark.parametrize("package", public_packages())
def test_every_public_name_is_in_the_api_reference(package):
    rendered = api_directives()
    missing = [name for name in importlib.import_module(package).__all__
               if f"{package}.{name}" not in rendered]
    assert not missing, (f"{package}.__all__ names missing from docs/api/*.md "
                         f"(add a '::: {package}.<name>' line): {missing}")


def python_blocks(page: Path) -> list[str]:
    return re.findall(r"```python\n(.*?)```", page.read_text(), re.S)


@pytest.mark.parametrize("page", ["getting-started.md", "tutorials/bring_your_own.md",
                                  "concepts/safety-state.md"])
def test_page_examples_run(page):
    namespace: dict = {}
    for block in python_blocks(DOCS / page):
        exec(compile(block, page, "exec"), namespace)
    assert "env" in namespace


def test_every_docs_page_is_in_the_site():
    config = (ROOT / "mkdocs.yml").read_text()
    pages = {p.relative_to(DOCS).as_posix() for p in DOCS.rglob("*.md")}
    listed = set(re.findall(r"[\w/.-]+\.md", config))
    assert not pages - listed, f"pages in neither nav nor not_in_nav: {sorted(pages - listed)}"
    assert not listed - pages, f"mkdocs.yml lists missing pages: {sorted(listed - pages)}"


def test_sphinx_roles_become_autorefs_and_broken_ones_warn(caplog):
    griffe = pytest.importorskip("griffe")
    spec = importlib.util.spec_from_file_location("sphinx_roles",
                                                  DOCS / "hooks" / "sphinx_roles.py")
    roles = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(roles)
    source = {"__init__.py": "", "core.py": '''
class Thing:
    """A thing, see :func:`~pkg.core.make` and :meth:`Thing.use`, like :class:`numpy.ndarray`.
    Also :data:`nothing_here`, and a literal block::

        x = 1
    """

    def use(self):
        """Use it."""


def make():
    """Make a :class:`Thing`."""
'''}
    extensions = griffe.load_extensions(roles.SphinxRoles)
    with griffe.temporary_visited_package("pkg", source, extensions=extensions) as pkg:
        text = pkg["core.Thing"].docstring.value
        assert '<autoref identifier="pkg.core.make" optional><code>make()</code></autoref>' in text
        assert '<autoref identifier="pkg.core.Thing.use" optional>' in text
        assert "<code>numpy.ndarray</code>" in text and "<autoref identifier=\"numpy" not in text
        assert "a literal block:\n" in text
        assert '<autoref identifier="pkg.core.Thing" optional>' in pkg["core.make"].docstring.value
    assert "broken cross-reference :data:`nothing_here`" in caplog.text


def test_the_info_contract_page_prints_every_schema_constant():
    """docs/concepts/info.md has one row per key of each schema constant, with its type and
    the start of its meaning as the code states them (cross-references become links there)."""
    from hri_safety_gym.envs.info import HRI_FIELDS, INFO_SCHEMA, TRANSIENT_FIELDS
    from hri_safety_gym.wrappers.filter import FILTER_FIELDS

    page = (ROOT / "docs" / "concepts" / "info.md").read_text()
    for table in (INFO_SCHEMA, HRI_FIELDS, TRANSIENT_FIELDS, FILTER_FIELDS):
        for key, (kind, meaning) in table.items():
            row = f"| `{key}` | {kind.__name__} | {meaning[:30]}"
            assert row in page, f"docs/concepts/info.md lacks a row starting {row!r}"
