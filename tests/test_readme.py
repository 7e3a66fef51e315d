"""The README's commands and examples stay true, and it stays a front page."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
MAX_LINES = 200
"""A front page: what it is, install and run, an example, the ids, the methods, the headline
results and where the docs are; the rest lives in ``docs/``."""


def test_ci_runs_the_readme_test_command():
    bash = re.search(r"```bash\n(.*?)```", README, re.S).group(1)
    commands = [line for line in bash.splitlines() if line and not line.startswith("#")]
    main_job, test_command = commands[0], commands[1]
    assert "hri-safety-gym evaluate" in main_job
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    assert test_command in ci


def test_python_examples_run():
    namespace: dict = {}
    for block in re.findall(r"```python\n(.*?)```", README, re.S):
        exec(compile(block, "README.md", "exec"), namespace)
    assert 0.0 <= namespace["result"].scale <= 1.0
    assert namespace["info"]["hri"]["task_progress"] == 1.0


def test_readme_is_a_front_page():
    assert len(README.splitlines()) <= MAX_LINES


def test_readme_links_and_pictures_exist():
    targets = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", README)
    local = [t for t in targets if not re.match(r"[a-z]+://", t)]
    assert local, "the README links no docs page or picture"
    missing = [t for t in local if not (ROOT / t).exists()]
    assert not missing, f"README links to missing files: {missing}"
