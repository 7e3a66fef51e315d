"""The local process pool of episode workers, and how its workers end with their parent.

:func:`worker_pool` is the pool of ``evaluate``, ``stress`` and ``falsify``. Its workers end
with the process that started them, however it ends:

- stopped by a signal (the command line turns SIGTERM and SIGINT into
  :class:`~hri_safety_gym.errors.Stopped`) or by any exception, the code that owns the pool
  calls :func:`stop_workers`: the queued tasks are cancelled and the running workers
  terminated, without waiting for their episodes;
- killed (SIGKILL, an out-of-memory kill), it can do nothing: each worker's watchdog thread
  (:func:`_watch_parent`) sees its parent gone and ends the worker.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import threading
import time
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor
from contextlib import contextmanager

from threadpoolctl import threadpool_limits

PARENT_POLL = 0.2
"""Seconds between a worker's checks that its parent process is alive."""


def worker_pool(workers: int) -> ProcessPoolExecutor:
    """A local pool of ``workers`` episode processes, each with one BLAS thread
    (:func:`_one_blas_thread`) that ends when its parent process ends (module docstring)."""
    context = multiprocessing.get_context()
    # fork and spawn make the workers children of this process; forkserver makes them children
    # of its server (which ends with this process), so there the first parent seen is watched
    parent = os.getpid() if context.get_start_method() in ("fork", "spawn") else None
    return ProcessPoolExecutor(max_workers=workers, mp_context=context,
                               initializer=_start_worker, initargs=(parent,))


def stop_workers(pool: ProcessPoolExecutor) -> None:
    """End ``pool`` at once: cancel its queued tasks and terminate its running workers (an
    interrupted run must not wait for their episodes)."""
    terminate = getattr(pool, "terminate_workers", None)     # Python >= 3.14
    if terminate is not None:
        terminate()
        return
    processes = list((pool._processes or {}).values())      # what terminate_workers ends
    pool.shutdown(wait=False, cancel_futures=True)
    for process in processes:
        if process.is_alive():
            process.terminate()
    for process in processes:
        process.join(timeout=5.0)


def _start_worker(parent: int | None) -> None:
    """Initializer of an episode worker: one BLAS thread, the default signal handling, and the
    watchdog of its parent (``parent``: its pid, None to watch the first parent seen)."""
    _one_blas_thread()
    # a forked worker inherits the parent's Python handlers: SIGTERM (stop_workers) must end it;
    # Ctrl-C reaches the whole process group, and the parent then stops the pool itself
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    expected = os.getppid() if parent is None else parent
    threading.Thread(target=_watch_parent, args=(expected,), name="parent-watchdog",
                     daemon=True).start()


def _watch_parent(parent: int) -> None:
    """End this worker process as soon as its parent is not ``parent`` any more.

    A watchdog thread polling ``os.getppid()`` rather than Linux's ``prctl(PR_SET_PDEATHSIG)``:
    the death signal is Linux only, is sent when the *thread* that forked the worker ends
    (a pool started from a thread that has since ended would lose its workers mid-run), and a
    worker forked just before its parent died would miss it. An orphan is re-parented (to
    init or a subreaper) on every POSIX system, so a changed parent pid is certain; a parent
    already gone at the worker's start is caught by the first check. The cost is one system
    call per :data:`PARENT_POLL` and an exit up to that late (an episode is a Python loop of
    short compiled calls, so the interpreter lets this thread run every few milliseconds).
    """
    while os.getppid() == parent:
        time.sleep(PARENT_POLL)
    os._exit(1)   # no clean-up: the parent that would collect the results is gone


def _one_blas_thread() -> None:
    """Limit this process's BLAS (numpy's OpenBLAS) to one thread, with threadpoolctl.

    An episode worker already fills its core. Building an env (the robot's inverse kinematics)
    otherwise wakes OpenBLAS's worker thread, which then spins for about 0.1 s on the core of the
    other episode worker; with an env built per episode that cost the 2-worker sweep of
    ``benchmarks/evaluate_scaling.py`` about 10 % (9.1-9.4 s against 8.4 s). Results are the
    same: the golden protocol gives the same strings either way (the env's matrices are too
    small for OpenBLAS to split)."""
    threadpool_limits(1)


@contextmanager
def single_threaded_torch() -> Iterator[None]:
    """Run torch with one intra-op thread inside the block (restored after): one small MLP per
    control step gains nothing from threads, and parallel episodes (one per core) would fight
    over them. Imports torch (the optional extra ``rl``)."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        yield
    finally:
        torch.set_num_threads(threads)
