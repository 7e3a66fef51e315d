"""Where tasks run: in this process, on the local process pool, or on a Ray cluster.

One :class:`Backend` serves ``evaluate``, ``stress`` and ``falsify``, in the two ways they use
it:

- :meth:`Backend.as_completed` (and :func:`stream`, which opens a backend for one batch): each
  result as soon as its task ends, so the runner appends every row to ``results.csv`` the
  moment it has it;
- :meth:`Backend.map`: a batch's results in the order of its tasks, the backend kept open
  across batches (``falsify`` evaluates a generation at a time, and its workers start once).

``backend="local"`` with one worker runs the tasks in this process; with more it is
:func:`~hri_safety_gym.evaluation.workers.worker_pool`, whose workers run one BLAS thread and
end with their parent (killed or stopped: the backend ends them without waiting for their
tasks when its block ends in an exception, a signal's
:class:`~hri_safety_gym.errors.Stopped` too). ``backend="ray"`` runs each task as a Ray remote
function: on the cluster at ``address`` (``host:port`` or ``ray://host:port``, checked to
answer before Ray's own minutes of retries), or a local instance when None, ``"auto"`` or
``"local"``; Ray is the optional extra ``ray``, and a clear error says so when it is missing.

A task function and its tasks must be picklable (module-level functions, frozen dataclasses).
"""

from __future__ import annotations

import socket
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures import as_completed as _futures_completed
from types import ModuleType
from typing import TypeVar

from hri_safety_gym.errors import HRISafetyError, check_choice, check_range
from hri_safety_gym.evaluation.workers import stop_workers, worker_pool

BACKENDS = ("local", "ray")
"""The backends: the local process pool, a Ray cluster."""

LOCAL_ADDRESSES = (None, "auto", "local")
"""Ray addresses that start (or find) a Ray instance on this machine: not checked to answer."""

_UNREACHABLE = "start one with 'ray start --head' or omit --address for a local instance"

T = TypeVar("T")
R = TypeVar("R")


class Backend:
    """A backend open for a run (a context manager): in this process (``workers=1``), on the
    local process pool of ``workers`` processes, or on Ray at ``address`` (module docstring).

    Raises:
        ParameterError: ``workers`` not in 1..1024, ``backend`` not one of :data:`BACKENDS`.
        HRISafetyError: (on entering) Ray is not installed, or nothing answers at ``address``.
    """

    def __init__(self, workers: int = 1, backend: str = "local",
                 address: str | None = None) -> None:
        self.workers = int(check_range("workers", workers, 1, 1024))
        self.backend = check_choice("backend", backend, BACKENDS)
        self.address = address
        self._executor: ProcessPoolExecutor | None = None
        self._ray: ModuleType | None = None

    def __enter__(self) -> Backend:
        if self.backend == "ray":
            self._ray = start_ray(self.address)
        elif self.workers > 1:
            self._executor = worker_pool(self.workers)
        return self

    def __exit__(self, *exc: object) -> None:
        """Close the backend; after an exception (a signal's
        :class:`~hri_safety_gym.errors.Stopped` too, or a consumer that left
        :meth:`as_completed`) without waiting for the running tasks."""
        if self._executor is not None:
            if exc and exc[0] is not None:
                stop_workers(self._executor)
            else:
                self._executor.shutdown(cancel_futures=True)
            self._executor = None
        if self._ray is not None:
            self._ray.shutdown()
            self._ray = None

    def map(self, function: Callable[[T], R], tasks: Sequence[T]) -> list[R]:
        """``[function(t) for t in tasks]``, computed by the backend (in the tasks' order)."""
        if not tasks:
            return []
        if self._ray is not None:
            remote = self._ray.remote(function)
            return list(self._ray.get([remote.remote(t) for t in tasks]))
        if self._executor is not None:
            return list(self._executor.map(function, tasks))
        return [function(t) for t in tasks]

    def as_completed(self, function: Callable[[T], R], tasks: Sequence[T]) -> Iterator[R]:
        """``function(t)`` of every task, each as soon as it is computed (in this process: in
        the tasks' order)."""
        if self._ray is not None:
            remote = self._ray.remote(function)
            pending = [remote.remote(t) for t in tasks]
            while pending:
                done, pending = self._ray.wait(pending, num_returns=1)
                yield self._ray.get(done[0])
        elif self._executor is not None:
            futures = [self._executor.submit(function, t) for t in tasks]
            for future in _futures_completed(futures):
                yield future.result()
        else:
            yield from map(function, tasks)


def stream(function: Callable[[T], R], tasks: Sequence[T], workers: int = 1,
           backend: str = "local", address: str | None = None) -> Iterator[R]:
    """:meth:`Backend.as_completed` on a backend opened for these tasks alone, closed when the
    last result is taken (at once, without waiting for running tasks, when the consumer stops
    early or raises). Nothing starts before the first result is asked for."""
    with Backend(workers, backend, address) as pool:
        yield from pool.as_completed(function, tasks)


def check_reachable(address: str, timeout: float = 3.0) -> None:
    """Fail fast (Ray itself retries for minutes) when nothing listens at ``host:port``
    (``ray://`` stripped).

    Raises:
        HRISafetyError: nothing answers within ``timeout`` seconds, or no port in ``address``.
    """
    host, _, port = address.removeprefix("ray://").rpartition(":")
    try:
        with socket.create_connection((host, int(port)), timeout=timeout):
            pass
    except (OSError, ValueError) as err:
        raise HRISafetyError(f"cannot reach the Ray cluster at {address!r} ({err}); "
                             f"{_UNREACHABLE}") from None


def start_ray(address: str | None) -> ModuleType:
    """``ray``, initialised afresh at ``address`` (:data:`LOCAL_ADDRESSES`: a local instance;
    else checked by :func:`check_reachable` first) without its dashboard or its workers' logs.

    Raises:
        HRISafetyError: Ray is not installed (the extra to install is named), or the cluster
            cannot be reached (Ray's first line of why).
    """
    try:
        import ray
    except ImportError:
        raise HRISafetyError("--backend ray needs Ray: pip install 'hri-safety-gym[ray]'") \
            from None
    if address is not None and address not in LOCAL_ADDRESSES:
        check_reachable(address)
    if ray.is_initialized():
        ray.shutdown()
    try:
        ray.init(address=address, log_to_driver=False, include_dashboard=False)
    except (ConnectionError, RuntimeError, ValueError) as err:
        first = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise HRISafetyError(f"cannot reach the Ray cluster at {address!r} ({first}); "
                             f"{_UNREACHABLE}") from None
    return ray
