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
from gymnasium.vector.async_vector_env import AsyncState

VECTOR_ENVS = ("sync", "subprocess")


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


class SubprocessVectorEnv(AsyncVectorEnv):
    """``AsyncVectorEnv`` with SAME_STEP autoreset, shared memory and observations not copied
    (the in-process vector env's behaviour), that pickles as its envs."""

    def __init__(self, env_fns: list[Callable[[], gym.Env]]):
        # forkserver, as Stable-Baselines3's SubprocVecEnv: forking a process that runs threads
        # (PyTorch's, the run lock's heartbeat) is not safe
        super().__init__(env_fns, shared_memory=True, copy=False, context="forkserver",
                         autoreset_mode=AutoresetMode.SAME_STEP)

    def close_extras(self, timeout: float | None = None, terminate: bool = False) -> None:
        # a call interrupted midway (Ctrl-C while the workers step) leaves its answer unread on
        # the pipes: abandon it and end the workers, instead of waiting on it
        if self._state != AsyncState.DEFAULT:
            self._state, terminate = AsyncState.DEFAULT, True
        super().close_extras(timeout, terminate)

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
