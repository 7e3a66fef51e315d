"""A batched vector env: ``num_envs`` envs over ``num_workers`` processes, several envs per
process, everything of a step in shared memory and nothing pickled per step."""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import pickle
from collections.abc import Callable, Sequence
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from hri_safety_gym.errors import ParameterError, WorkerError, check_choice
from hri_safety_gym.vector.buffers import SharedArrays, vector_layout
from hri_safety_gym.vector.infos import INFO_KEYS, NUM_SAFETY, InfoBuilder, check_keys
from hri_safety_gym.vector.worker import (
    CALL,
    CLOSE,
    ERROR,
    OK,
    RESET,
    STEP,
    Failure,
    WorkerSpec,
    run_worker,
)

START_METHODS = ("forkserver", "spawn")
"""Start methods of the workers (fork is not offered: a forked MuJoCo or numba state, and
threads of the parent, are not safe to inherit)."""

CLOSE_TIMEOUT = 5.0
"""Seconds :meth:`BatchedVectorEnv.close` waits for a worker to end before terminating it."""


def split(num_envs: int, num_workers: int) -> list[tuple[int, int]]:
    """``(first env, count)`` of each worker: contiguous runs, the first workers one env more
    when ``num_envs`` does not divide."""
    base, extra = divmod(num_envs, num_workers)
    out, first = [], 0
    for w in range(num_workers):
        count = base + (w < extra)
        out.append((first, count))
        first += count
    return out


class BatchedVectorEnv(VectorEnv):
    """``num_envs`` envs stepped in ``num_workers`` worker processes, Gymnasium's vector API.

    Each worker runs a contiguous run of the envs (about ``num_envs / num_workers``) in turn.
    The actions, observations, rewards, terminated / truncated flags and the info's numbers
    (:data:`~hri_safety_gym.vector.INFO_KEYS` and ``info["safety"]``) are numpy views of one
    shared-memory block; a step sends each worker one byte and waits for one byte back, so the
    main process spends a few microseconds per step whatever the envs. The info is Gymnasium's
    vector info (arrays with ``_key`` masks) with the same keys on every step.

    Autoreset as Gymnasium's vector envs (``metadata["autoreset_mode"]``): with
    ``AutoresetMode.NEXT_STEP`` (the default) the step after an episode's last one resets that
    env (its action ignored, reward 0, the reset's observation and info); with
    ``AutoresetMode.SAME_STEP`` the last step returns the reset's observation and info, and the
    last ones under ``info["final_obs"]`` (an object array, None for the other envs) and
    ``info["final_info"]``.

    A worker's exception is raised in the main process as
    :class:`~hri_safety_gym.errors.WorkerError` (with the worker's traceback, chained to the
    original exception when it pickles), as is a worker that ended (killed); either closes the
    vector env.

    Args:
        make_env: what each env is: an :class:`~hri_safety_gym.vector.EnvRecipe`, or any
            picklable ``make_env(index) -> gym.Env`` (a module-level function or a
            ``functools.partial`` of one).
        num_envs: envs, >= 1.
        num_workers: worker processes, in [1, num_envs] (default ``min(num_envs, CPUs)``).
        autoreset_mode: ``AutoresetMode.NEXT_STEP`` or ``AutoresetMode.SAME_STEP`` (or their
            values, "NextStep" / "SameStep").
        info_keys: the scalar info entries carried (dotted paths into an env's info).
        episode_keys: top-level info entries (any picklable value) passed on an episode's
            last step only, e.g. a monitor's episode record: pickled then, never on other
            steps; in the info (``final_info`` with ``SAME_STEP``) as object arrays.
        start_method: "forkserver" or "spawn".
        copy: return copies of the shared arrays (default); False returns the views
            themselves, which the next call overwrites.

    Raises:
        ParameterError: an argument out of range (the message names it and the range), or
            envs whose spaces differ or are not ``Box``.
        WorkerError: an env could not be built in a worker.

    >>> from hri_safety_gym.vector import BatchedVectorEnv, EnvRecipe
    >>> envs = BatchedVectorEnv(EnvRecipe("HRISafety/Setup1-v3", {"max_episode_seconds": 2.0},
    ...                                   method="M-4"), num_envs=4, num_workers=2)
    >>> obs, info = envs.reset(seed=0)              # env i seeded with 0 + i
    >>> obs.shape, info["safety"].shape
    ((4, 181), (4, 13))
    >>> obs, reward, terminated, truncated, info = envs.step(np.zeros((4, 16), np.float32))
    >>> scale = info["filter"].get("scale")        # (4,): each env's filter scale
    >>> bool(scale.max() <= 1.0)
    True
    >>> envs.close()
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP}  # noqa: RUF012

    def __init__(self, make_env: Callable[[int], gym.Env], num_envs: int,
                 num_workers: int | None = None, *,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 info_keys: Sequence[str] = INFO_KEYS, episode_keys: Sequence[str] = (),
                 start_method: str = "forkserver",
                 copy: bool = True) -> None:
        self.closed = True      # until the workers are up (close() and __del__ check it)
        self._processes: list[Any] = []
        self._conns: list[Any] = []
        self._shared: SharedArrays | None = None
        if not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ParameterError(f"num_envs must be an int >= 1, got {num_envs!r}")
        cpus = os.cpu_count() or 1
        workers = min(int(num_envs), cpus) if num_workers is None else num_workers
        if not isinstance(workers, (int, np.integer)) or not 1 <= workers <= num_envs:
            raise ParameterError(f"num_workers must be an int in [1, num_envs={num_envs}], got "
                                 f"{num_workers!r}")
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError:
            mode = None
        if mode not in (AutoresetMode.NEXT_STEP, AutoresetMode.SAME_STEP):
            raise ParameterError(f"autoreset_mode must be AutoresetMode.NEXT_STEP or "
                                 f"AutoresetMode.SAME_STEP, got {autoreset_mode!r}")
        start_method = check_choice("start method", start_method, START_METHODS)
        if not callable(make_env):
            raise ParameterError(f"make_env must be an EnvRecipe or a callable "
                                 f"make_env(index) -> gym.Env, got {type(make_env).__name__}")
        self.num_envs = int(num_envs)
        self.num_workers = int(workers)
        self.autoreset_mode = mode
        self.metadata = {**type(self).metadata, "autoreset_mode": mode}
        self.info_keys = tuple(info_keys)
        self.episode_keys = tuple(str(key) for key in episode_keys)
        self.copy = bool(copy)
        self.render_mode = None
        self.spec = None
        self._builder = InfoBuilder(self.info_keys)
        self._slices = split(self.num_envs, self.num_workers)
        paths = check_keys(self.info_keys)
        context = multiprocessing.get_context(start_method)
        self.closed = False
        try:
            for first, count in self._slices:
                parent, child = context.Pipe(duplex=True)
                spec = WorkerSpec(make_env, first, count, self.num_envs, mode.value, paths,
                                  self.episode_keys)
                process = context.Process(target=run_worker, args=(spec, child), daemon=True,
                                          name=f"hri-vector-worker-{len(self._processes)}")
                process.start()
                child.close()   # ours: the worker's end closes with the worker (EOF)
                self._processes.append(process)
                self._conns.append(parent)
            self._fds = [conn.fileno() for conn in self._conns]
            spaces = [self._receive(w, payload=True) for w in range(self.num_workers)]
            self._set_spaces(spaces)
            space, action = self.single_observation_space, self.single_action_space
            layout = vector_layout(self.num_envs, space.shape, np.dtype(space.dtype).str,
                                   action.shape, np.dtype(action.dtype).str, len(paths),
                                   NUM_SAFETY)
            self._shared = SharedArrays(layout)
            for conn in self._conns:
                conn.send_bytes(pickle.dumps(self._shared.name))
            for w in range(self.num_workers):
                self._receive(w)
        except BaseException:
            self.close(terminate=True)
            raise
        self._needs_reset = True

    # --- spaces -------------------------------------------------------------------------------
    def _set_spaces(self, replies: list[list[Any]]) -> None:
        pairs = [pair for reply in replies for pair in reply[:-1]]
        obs_space, action_space = pairs[0]
        for i, (o, a) in enumerate(pairs):
            if o != obs_space or a != action_space:
                raise ParameterError(f"every env of a batched vector env must have the same "
                                     f"spaces; env {i} has {o}, {a}, env 0 {obs_space}, "
                                     f"{action_space}")
        for name, space in (("observation", obs_space), ("action", action_space)):
            if not isinstance(space, gym.spaces.Box):
                raise ParameterError(f"a batched vector env needs Box spaces; the envs' "
                                     f"{name} space is {space}")
        self.env_metadata = replies[0][-1]
        self.single_observation_space = obs_space
        self.single_action_space = action_space
        self.observation_space = batch_space(obs_space, self.num_envs)
        self.action_space = batch_space(action_space, self.num_envs)

    # --- the protocol -------------------------------------------------------------------------
    def _receive(self, w: int, payload: bool = False) -> Any:
        """Wait for worker ``w``'s ``OK`` and, with ``payload``, the object it sends after it;
        raise on anything else."""
        try:
            code = os.read(self._fds[w], 1)
        except OSError:
            code = b""
        if code != OK:
            self._fail(w, code)
        if not payload:
            return None
        try:
            return pickle.loads(self._conns[w].recv_bytes())
        except (EOFError, OSError):
            self._fail(w, b"")
        return None

    def _fail(self, w: int, code: bytes) -> None:
        first, count = self._slices[w]
        envs = f"envs {first}..{first + count - 1}" if count > 1 else f"env {first}"
        process = self._processes[w]
        if code == ERROR:
            failure: Failure = pickle.loads(self._conns[w].recv_bytes())
            where = f"env {failure.env_index}" if failure.env_index is not None else envs
            self.close(terminate=True)
            raise WorkerError(f"worker {w} ({where}) raised {failure.kind}: {failure.message}"
                              f"\n--- the worker's traceback ---\n{failure.trace}"
                              ) from failure.error
        process.join(timeout=1.0)
        self.close(terminate=True)
        raise WorkerError(f"worker {w} (pid {process.pid}, {envs}) ended unexpectedly (exit "
                          f"code {process.exitcode}); the vector env is closed")

    def _broadcast(self, code: bytes, payloads: Sequence[Any] | None = None) -> None:
        for w, fd in enumerate(self._fds):
            try:
                os.write(fd, code)
                if payloads is not None:
                    self._conns[w].send_bytes(pickle.dumps(payloads[w]))
            except OSError:
                self._fail(w, b"")

    def _arrays(self) -> SharedArrays:
        """The shared arrays; raises when the vector env is closed."""
        if self.closed or self._shared is None:
            raise WorkerError("the vector env is closed")
        return self._shared

    # --- Gymnasium's vector API ---------------------------------------------------------------
    def reset(self, *, seed: int | Sequence[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[np.ndarray, dict[str, Any]]:
        """Reset every env: ``seed`` an int seeds env ``i`` with ``seed + i``, a list seeds
        each env, None draws fresh seeds; ``options`` go to every env."""
        s = self._arrays()
        if seed is None or isinstance(seed, (int, np.integer)):
            seeds = [None if seed is None else int(seed) + i for i in range(self.num_envs)]
        else:
            seeds = list(seed)
            if len(seeds) != self.num_envs:
                raise ParameterError(f"seed must be an int, None or a list of num_envs="
                                     f"{self.num_envs} seeds, got {len(seeds)} seeds")
        payloads = [(seeds[first:first + count], options) for first, count in self._slices]
        self._broadcast(RESET, payloads)
        for w in range(self.num_workers):
            self._receive(w)
        self._needs_reset = False
        info = self._builder.build(s.info, s.info_present, s.safety, s.safety_present)
        return self._out(s.obs), info

    def step(self, actions: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray,
                                          dict[str, Any]]:
        """Step every env with its row of ``actions`` (shape ``(num_envs, *action_shape)``)."""
        s = self._arrays()
        if self._needs_reset:
            raise WorkerError("call reset() before step()")
        actions = np.asarray(actions)
        if actions.shape != s.actions.shape:
            raise ParameterError(f"actions must have shape {s.actions.shape} (num_envs, "
                                 f"*single_action_space.shape), got {actions.shape}")
        s.actions[...] = actions
        for w, fd in enumerate(self._fds):
            try:
                os.write(fd, STEP)
            except OSError:
                self._fail(w, b"")
        for w, fd in enumerate(self._fds):
            try:
                code = os.read(fd, 1)
            except OSError:
                code = b""
            if code != OK:
                self._fail(w, code)
        ended: dict[int, dict[str, Any]] = {}
        if self.episode_keys:
            done = s.terminated | s.truncated
            for w, (first, count) in enumerate(self._slices):
                if done[first:first + count].any():
                    try:
                        ended.update(pickle.loads(self._conns[w].recv_bytes()))
                    except (EOFError, OSError):
                        self._fail(w, b"")
        info = self._builder.build(s.info, s.info_present, s.safety, s.safety_present)
        same_step = self.autoreset_mode == AutoresetMode.SAME_STEP
        if ended:
            self._add_episode_info(info.setdefault("final_info", {}) if same_step else info,
                                   ended)
        if same_step and s.final.any():
            final = s.final.copy()
            final_obs = np.full(self.num_envs, None, dtype=object)
            for i in np.flatnonzero(final):
                final_obs[i] = s.final_obs[i].copy()
            info["final_obs"], info["_final_obs"] = final_obs, final
            info["final_info"] = {**self._builder.build(s.final_info, s.final_info_present,
                                                        s.final_safety, s.final_safety_present,
                                                        only=final),
                                  **info.get("final_info", {})}
            info["_final_info"] = final.copy()
        return (self._out(s.obs), self._out(s.rewards), self._out(s.terminated),
                self._out(s.truncated), info)

    def _add_episode_info(self, info: dict[str, Any], ended: dict[int, dict[str, Any]]
                          ) -> None:
        """Add the episode entries of the envs in ``ended`` to ``info`` as object arrays with
        their masks."""
        for key in self.episode_keys:
            values = np.full(self.num_envs, None, dtype=object)
            mask = np.zeros(self.num_envs, dtype=bool)
            for i, entries in ended.items():
                if key in entries:
                    values[i], mask[i] = entries[key], True
            if mask.any():
                info[key], info[f"_{key}"] = values, mask

    def _out(self, array: np.ndarray) -> np.ndarray:
        return array.copy() if self.copy else array

    def call(self, name: str | Callable[..., Any], *args: Any, **kwargs: Any
             ) -> tuple[Any, ...]:
        """``name`` of every env (through its wrappers), called with the arguments when it is a
        method; a picklable function ``name`` is called as ``name(env, *args, **kwargs)`` in
        the env's worker (arguments and results are pickled)."""
        return self.call_on(range(self.num_envs), name, *args, **kwargs)

    def call_on(self, indices: Sequence[int], name: str | Callable[..., Any], *args: Any,
                **kwargs: Any) -> tuple[Any, ...]:
        """:meth:`call` on the envs ``indices`` only (results in env order)."""
        self._arrays()
        wanted = sorted({int(i) for i in indices})
        if any(not 0 <= i < self.num_envs for i in wanted):
            raise ParameterError(f"indices must be in [0, num_envs={self.num_envs}), got "
                                 f"{list(indices)}")
        self._broadcast(CALL, [(name, args, kwargs, wanted)] * self.num_workers)
        out: list[Any] = []
        for w in range(self.num_workers):
            out.extend(self._receive(w, payload=True))
        return tuple(out)

    def get_attr(self, name: str) -> tuple[Any, ...]:
        """The attribute ``name`` of every env (through its wrappers)."""
        return self.call(name)

    def close_extras(self, terminate: bool = False, **kwargs: Any) -> None:
        """End the workers (``terminate``: at once) and free the shared memory."""
        for w, process in enumerate(self._processes):
            if not terminate and process.is_alive():
                with contextlib.suppress(OSError):
                    os.write(self._fds[w], CLOSE)
        for process in self._processes:
            process.join(timeout=0.0 if terminate else CLOSE_TIMEOUT)
            if process.is_alive():
                process.terminate()
                process.join(timeout=CLOSE_TIMEOUT)
            if process.is_alive():
                process.kill()
                process.join()
        for conn in self._conns:
            conn.close()
        if self._shared is not None:
            self._shared.close()
            self._shared = None

    def close(self, **kwargs: Any) -> None:
        """Close the envs and end the workers (a second call does nothing)."""
        if self.closed:
            return
        self.close_extras(**kwargs)
        self.closed = True

    def __del__(self) -> None:
        if not getattr(self, "closed", True):
            self.close(terminate=True)

    def __repr__(self) -> str:
        return (f"BatchedVectorEnv(num_envs={self.num_envs}, num_workers={self.num_workers}, "
                f"autoreset_mode={self.autoreset_mode.name})")
