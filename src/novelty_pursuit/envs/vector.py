"""Vector envs whose copies step in worker processes, and that a resume point can pickle.

Training steps its ``num_envs`` copies in process by default (gymnasium's ``SyncVectorEnv``).
On SuperMarioBros the emulator is about three quarters of a run's time (docs/performance.md),
so on a machine with cores to spare the copies can step in their own processes
(``--vector-env subprocess``): gymnasium's ``AsyncVectorEnv`` with shared memory. Each copy
is the same env with the same seed either way and steps the same actions, so a run gives
the same numbers with either (a test holds it to that).

A run's state is pickled whole for ``--resume``; an ``AsyncVectorEnv`` holds pipes and
processes, not envs. ``SubprocessVectorEnv`` pickles as its envs' own pickles, fetched from
the workers (each env as ``pickle`` takes it: Mario's emulator by its buttons, envs/mario.py),
and unpickles by starting workers that each rebuild their env from those bytes.
"""

from __future__ import annotations

import functools
import multiprocessing
import pickle
import signal
from typing import Callable

import gymnasium as gym
from gymnasium.vector import AsyncVectorEnv, AutoresetMode, SyncVectorEnv
from gymnasium.vector.async_vector_env import AsyncState, _async_worker

from novelty_pursuit.registry import VECTOR_ENVS


class _Pickles(gym.Wrapper):
    """The env of one worker, able to hand back its own pickle through ``call``."""

    def pickled(self) -> bytes:
        return pickle.dumps(self.env, protocol=pickle.HIGHEST_PROTOCOL)


def _in_worker() -> None:
    """Ctrl-C reaches the terminal's whole process group; the driver handles it and closes the
    workers, so a worker ignores it (else each prints its own traceback). AsyncVectorEnv also
    makes one env in the driver, to read its spaces: the driver keeps its handler."""
    if multiprocessing.parent_process() is not None:
        signal.signal(signal.SIGINT, signal.SIG_IGN)


def _made(factory: Callable[[], gym.Env]) -> gym.Env:
    _in_worker()
    return _Pickles(factory())


def _unpickled(blob: bytes) -> gym.Env:
    _in_worker()
    return _Pickles(pickle.loads(blob))


CLOSE_WAIT_S = 10.0  # how long closing waits for the workers to close their envs and exit, then ends them


def env_worker(*args, **kwargs) -> None:
    """gymnasium's worker, silent once the driver has gone (a Ctrl-C or a crash closed its
    end of the pipe while the worker answered): nothing is left to answer, and each worker would
    print its own traceback."""
    try:
        _async_worker(*args, **kwargs)
    except (BrokenPipeError, ConnectionResetError, EOFError):
        pass


class SubprocessVectorEnv(AsyncVectorEnv):
    """``AsyncVectorEnv`` with SAME_STEP autoreset, shared memory and observations not copied
    (the in-process vector env's behaviour), that pickles as its envs."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]]):
        # forkserver, as Stable-Baselines3's SubprocVecEnv: forking a process that runs threads
        # (PyTorch's, the run lock's heartbeat) is not safe
        super().__init__(env_fns, shared_memory=True, copy=False, context="forkserver",
                         autoreset_mode=AutoresetMode.SAME_STEP, worker=env_worker)

    def close_extras(self, timeout: float | None = None, terminate: bool = False) -> None:
        """Ask every worker to close its env, wait up to ``CLOSE_WAIT_S`` for each to exit, end
        those still running. Unlike gymnasium's, it reads no answer: a call interrupted midway
        (Ctrl-C inside a step, its command half sent or its answer unread) leaves the pipes out
        of step, and waiting on an answer there can wait for ever."""
        if self._state != AsyncState.DEFAULT:  # interrupted while the workers stepped
            self._state, terminate = AsyncState.DEFAULT, True
        if not terminate:
            for pipe in self.parent_pipes:
                if pipe is not None and not pipe.closed:
                    try:
                        pipe.send(("close", None))
                    except OSError:  # the worker has gone already
                        pass
            for process in self.processes:
                process.join(CLOSE_WAIT_S if timeout is None else timeout)
        for process in self.processes:
            if process.is_alive():
                process.terminate()
        for pipe in self.parent_pipes:
            if pipe is not None:
                pipe.close()
        for process in self.processes:
            process.join()

    @classmethod
    def of(cls, factory: Callable[[], gym.Env], num_envs: int) -> SubprocessVectorEnv:
        return cls([functools.partial(_made, factory)] * num_envs)

    def __getstate__(self) -> dict:
        return {"envs": list(self.call("pickled"))}

    def __setstate__(self, state: dict) -> None:
        self.__init__([functools.partial(_unpickled, blob) for blob in state["envs"]])


def make_vector(factory: Callable[[], gym.Env], num_envs: int, kind: str = "sync") -> gym.vector.VectorEnv:
    """``num_envs`` copies of ``factory``'s env, SAME_STEP autoreset, observations not copied
    (the caller copies what it keeps): in process (``sync``) or one worker each
    (``subprocess``)."""
    if kind == "subprocess":
        return SubprocessVectorEnv.of(factory, num_envs)
    if kind != "sync":
        raise ValueError(f"unknown vector env {kind!r}; known: {', '.join(VECTOR_ENVS)}")
    return SyncVectorEnv([factory] * num_envs, autoreset_mode=AutoresetMode.SAME_STEP, copy=False)
