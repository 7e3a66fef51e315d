"""What a fresh interpreter has imported after one import statement: for the tests that keep
optional and heavy dependencies out of a module's imports."""

from __future__ import annotations

import json
import subprocess
import sys


def imported_after(statement: str, packages: tuple[str, ...]) -> list[str]:
    """The modules of ``packages`` (a package or any of its submodules) that a fresh Python
    has in ``sys.modules`` after running ``statement``, sorted."""
    code = (f"{statement}; import json, sys; "
            f"print(json.dumps(sorted(m for m in sys.modules if any("
            f"m == p or m.startswith(p + '.') for p in {list(packages)!r}))))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])
