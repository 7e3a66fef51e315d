"""numba, optional: the ``jit`` decorator of the package's compiled kernels and their disk cache.

When numba is installed (and ``NUMBA_DISABLE_JIT`` is not set) :data:`ENABLED` is True, :func:`jit`
compiles a function in nopython mode and caches it on disk, and the callers that have a
pure-numpy path take the compiled one; otherwise :func:`jit` returns the function unchanged and
it runs as plain Python. The cache stamps every kernel of the package with the contents of all
:data:`KERNEL_FILES`, so that an edit of any kernel file recompiles them all.
"""

from __future__ import annotations

import functools
import hashlib
import os
from collections.abc import Callable

try:
    import numba
except ImportError:  # pragma: no cover - exercised where numba is absent
    numba = None  # type: ignore[assignment]

ENABLED = numba is not None and not numba.config.DISABLE_JIT
"""True when the compiled kernels are used (numba installed and not disabled)."""

PACKAGE_DIR = os.path.dirname(os.path.abspath(__file__))
"""The directory of the ``hri_safety_gym`` package."""

KERNEL_FILES = ("safety/kernels.py", "envs/kernels.py", "envs/human/kernels.py",
                "envs/jacobians.py", "envs/mujoco_c.py")
"""The package's files that define compiled kernels (relative to :data:`PACKAGE_DIR`)."""


def kernel_sources_stamp() -> bytes:
    """SHA-256 of the contents of every :data:`KERNEL_FILES` file: the freshness stamp of every
    kernel in numba's disk cache.

    numba stamps a cached function with its own file only, yet a kernel carries the code of the
    kernels it calls, inlined, from other files too (numba#1833): after an edit of
    ``envs/kernels.py``, ``mujoco_c.measure`` would load its old ``closest_contact`` from the
    cache. With this stamp an edit of any kernel file recompiles them all."""
    stats = []
    for name in KERNEL_FILES:
        path = os.path.join(PACKAGE_DIR, name)
        st = os.stat(path)
        stats.append((path, st.st_mtime_ns, st.st_size))
    return _hash_files(tuple(stats))


@functools.lru_cache(maxsize=8)
def _hash_files(stats: tuple[tuple[str, int, int], ...]) -> bytes:
    """The hash of the files in ``stats`` (path, mtime, size: the key of the memo)."""
    digest = hashlib.sha256()
    for path, _, _ in stats:
        with open(path, "rb") as f:
            digest.update(f.read())
    return digest.digest()


if ENABLED:
    from numba.core import caching

    class _KernelFilesStamp:
        """Mixin for numba's source-file cache locators: takes this package's functions only,
        and stamps them with :func:`kernel_sources_stamp` instead of their own file's."""

        @classmethod
        def from_function(cls, py_func: Callable, py_file: str) -> object:
            if not os.path.abspath(py_file).startswith(PACKAGE_DIR + os.sep):
                return None
            return super().from_function(py_func, py_file)  # type: ignore[misc]

        def get_source_stamp(self) -> bytes:
            return kernel_sources_stamp()

    class _KernelsInCacheDir(_KernelFilesStamp, caching.UserProvidedCacheLocator):
        """The package's kernels in the user's ``NUMBA_CACHE_DIR``."""

    class _KernelsInTree(_KernelFilesStamp, caching.InTreeCacheLocator):
        """The package's kernels in its ``__pycache__`` folders."""

    # numba takes the first locator class that accepts a function: each goes before its parent
    for _locator in (_KernelsInCacheDir, _KernelsInTree):
        _classes = caching.CacheImpl._locator_classes
        if _locator not in _classes:
            _classes.insert(_classes.index(_locator.__mro__[2]), _locator)


def jit(fn: Callable) -> Callable:
    """``fn`` compiled in nopython mode (cached on disk) when numba is enabled, else ``fn``."""
    if not ENABLED:
        return fn
    return numba.njit(cache=True, nogil=True, error_model="numpy")(fn)


literal_unroll = numba.literal_unroll if numba is not None else (lambda values: values)
"""numba's ``literal_unroll`` (a loop over a heterogeneous tuple in a kernel); without numba the
identity."""
