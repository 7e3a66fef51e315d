"""The worker process of a batched vector env: it builds its envs, then steps them on a
one-byte command and writes the results into the shared arrays.

The protocol, on one socket per worker (the main process's end in
:class:`~hri_safety_gym.vector.BatchedVectorEnv`):

- at start the worker builds its envs and sends ``OK`` and their spaces (pickled, once), then
  receives the name of the shared block and attaches to it;
- ``STEP`` (one byte, nothing pickled): step every env with its row of the shared actions,
  autoresetting as the mode says, write the rows, answer ``OK`` (followed, on a step where an
  episode of the worker ended and episode keys were asked for, by those entries pickled);
- ``RESET`` then a pickled ``(seeds, options)``; ``CALL`` then a pickled
  ``(name, args, kwargs, indices)`` (``name`` an attribute's name, or a function called as
  ``name(env, *args, **kwargs)``), answered ``OK`` and the pickled results; ``CLOSE``: close
  the envs and end;
- on an exception the worker answers ``ERROR`` and a pickled :class:`Failure`, and ends.

The worker ends too when the main process's end of the socket closes (the main process ended).
"""

from __future__ import annotations

import contextlib
import os
import pickle
import signal
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection
from typing import Any

import gymnasium as gym
import numpy as np
from threadpoolctl import threadpool_limits

from hri_safety_gym.vector.buffers import SharedArrays, vector_layout
from hri_safety_gym.vector.infos import NUM_SAFETY, write_info

STEP, RESET, CALL, CLOSE, OK, ERROR = b"s", b"r", b"a", b"c", b"k", b"e"
"""The protocol's bytes (see the module docstring)."""

NEXT_STEP, SAME_STEP = "NextStep", "SameStep"
"""The autoreset modes (the values of Gymnasium's ``AutoresetMode``)."""


@dataclass(frozen=True)
class Failure:
    """What went wrong in a worker.

    Attributes:
        env_index: the env whose call raised (None: not one env's, e.g. the attach).
        kind: the exception's class name.
        message: ``str`` of the exception.
        trace: the worker's formatted traceback.
        error: the exception itself when it pickles, else None.
    """

    env_index: int | None
    kind: str
    message: str
    trace: str
    error: BaseException | None


@dataclass(frozen=True)
class WorkerSpec:
    """What a worker gets at start.

    Attributes:
        make_env: ``make_env(index) -> gym.Env``, picklable (an
            :class:`~hri_safety_gym.vector.EnvRecipe`).
        first: the global index of its first env.
        count: how many envs it runs.
        num_envs: envs of the whole vector env.
        autoreset_mode: :data:`NEXT_STEP` or :data:`SAME_STEP`.
        info_paths: the carried info keys as paths.
        episode_keys: top-level info keys sent (pickled) on an episode's last step.
    """

    make_env: Callable[[int], gym.Env]
    first: int
    count: int
    num_envs: int
    autoreset_mode: str
    info_paths: tuple[tuple[str, ...], ...]
    episode_keys: tuple[str, ...] = ()


def _send(fd: int, conn: Connection, code: bytes, payload: Any = None) -> None:
    os.write(fd, code)
    if payload is not None:
        conn.send_bytes(pickle.dumps(payload, protocol=pickle.HIGHEST_PROTOCOL))


def _failure(error: BaseException, env_index: int | None) -> Failure:
    try:
        pickle.loads(pickle.dumps(error))
        kept: BaseException | None = error
    except Exception:
        kept = None
    return Failure(env_index, type(error).__name__, str(error),
                   "".join(traceback.format_exception(error)), kept)


class Runner:
    """A worker's envs and their rows of the shared arrays."""

    def __init__(self, spec: WorkerSpec, envs: Sequence[gym.Env], shared: SharedArrays) -> None:
        self.spec = spec
        self.envs = list(envs)
        self.rows = range(spec.first, spec.first + spec.count)
        self.shared = shared
        self.pending_reset = [False] * spec.count
        self.current = spec.first

    def _write(self, row: int, obs: Any, info: dict, final: bool = False) -> None:
        s = self.shared
        if final:
            s.final_obs[row] = obs
            write_info(info, self.spec.info_paths, s.final_info, s.final_info_present,
                       s.final_safety, s.final_safety_present, row)
        else:
            s.obs[row] = obs
            write_info(info, self.spec.info_paths, s.info, s.info_present, s.safety,
                       s.safety_present, row)

    def step(self) -> dict[int, dict[str, Any]]:
        """Step the envs; the :attr:`WorkerSpec.episode_keys` of the infos of envs whose
        episode ended, by env index (empty without episode keys)."""
        s = self.shared
        same_step = self.spec.autoreset_mode == SAME_STEP
        keys = self.spec.episode_keys
        ended: dict[int, dict[str, Any]] = {}
        for j, (env, row) in enumerate(zip(self.envs, self.rows, strict=True)):
            self.current = row
            if self.pending_reset[j]:
                obs, info = env.reset()
                reward: Any = 0.0
                terminated = truncated = False
            else:
                obs, reward, terminated, truncated, info = env.step(s.actions[row].copy())
            done = bool(terminated or truncated)
            if done and keys:
                ended[row] = {key: info[key] for key in keys if key in info}
            if same_step:
                s.final[row] = done
                if done:
                    self._write(row, obs, info, final=True)
                    obs, info = env.reset()
                    done = False
            self._write(row, obs, info)
            s.rewards[row] = reward
            s.terminated[row] = terminated
            s.truncated[row] = truncated
            self.pending_reset[j] = done
        return ended

    def reset(self, seeds: Sequence[int | None], options: dict | None) -> None:
        s = self.shared
        for j, (env, row, seed) in enumerate(zip(self.envs, self.rows, seeds, strict=True)):
            self.current = row
            obs, info = env.reset(seed=seed, options=options)
            self._write(row, obs, info)
            s.rewards[row] = 0.0
            s.terminated[row] = s.truncated[row] = s.final[row] = False
            self.pending_reset[j] = False

    def call(self, name: str | Callable[..., Any], args: tuple, kwargs: dict,
             indices: Sequence[int]) -> list[Any]:
        out = []
        for env, row in zip(self.envs, self.rows, strict=True):
            if row not in indices:
                continue
            self.current = row
            if callable(name):
                out.append(name(env, *args, **kwargs))
                continue
            value = env.get_wrapper_attr(name)
            out.append(value(*args, **kwargs) if callable(value) else value)
        return out

    def close(self) -> None:
        for env in self.envs:
            env.close()


def run_worker(spec: WorkerSpec, conn: Connection) -> None:
    """The worker process's main function (see the module docstring)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)    # Ctrl-C: the main process closes us
    threadpool_limits(1)    # one BLAS thread: the env's matrices are small (evaluation.workers)
    fd = conn.fileno()
    envs: list[gym.Env] = []
    runner: Runner | None = None
    index: int | None = None
    try:
        for index in range(spec.first, spec.first + spec.count):
            envs.append(spec.make_env(index))
        index = None
        first = envs[0]
        _send(fd, conn, OK, [(env.observation_space, env.action_space) for env in envs]
              + [dict(first.metadata)])
        name = pickle.loads(conn.recv_bytes())
        obs_space, action_space = first.observation_space, first.action_space
        layout = vector_layout(spec.num_envs, obs_space.shape, np.dtype(obs_space.dtype).str,
                               action_space.shape, np.dtype(action_space.dtype).str,
                               len(spec.info_paths), NUM_SAFETY)
        runner = Runner(spec, envs, SharedArrays(layout, name))
        _send(fd, conn, OK)
        while True:
            code = os.read(fd, 1)
            index = None
            if code == STEP:
                ended = runner.step()
                _send(fd, conn, OK, ended or None)
            elif code == RESET:
                seeds, options = pickle.loads(conn.recv_bytes())
                runner.reset(seeds, options)
                os.write(fd, OK)
            elif code == CALL:
                name, args, kwargs, indices = pickle.loads(conn.recv_bytes())
                _send(fd, conn, OK, runner.call(name, args, kwargs, indices))
            else:   # CLOSE, or b"" when the main process is gone
                break
    except (BrokenPipeError, ConnectionResetError, EOFError):
        pass    # the main process is gone: nobody to tell
    except Exception as error:
        where = index if runner is None else runner.current
        with contextlib.suppress(OSError):
            _send(fd, conn, ERROR, _failure(error, where))
    finally:
        for env in envs:
            with contextlib.suppress(Exception):
                env.close()
        if runner is not None:
            runner.shared.close()
        conn.close()
