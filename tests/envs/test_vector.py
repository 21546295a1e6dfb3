"""The subprocess vector env: closing it, and its workers, whatever state a Ctrl-C or a crash
left the pipes in."""

import multiprocessing as mp
import os
import signal
import time

from gymnasium.vector.utils import CloudpickleWrapper

from novelty_pursuit.envs import make_env, make_vector_env
from novelty_pursuit.envs.vector import env_worker


def test_a_worker_whose_driver_has_gone_ends_without_a_traceback(corridor):
    # The driver's end closed (Ctrl-C, a crash): the worker's read fails, and gymnasium's worker
    # then tries to report that on the same pipe and raises BrokenPipeError, which each worker
    # process would print.
    parent, child = mp.Pipe()
    parent.close()
    queue = mp.Queue()
    env_worker(0, CloudpickleWrapper(lambda: make_env(corridor)), child, parent, None, queue,
            None, None)  # returns
    assert queue.get(timeout=5)[1] is EOFError  # the read that failed, reported where the driver would look


def test_closing_after_a_worker_died_neither_hangs_nor_raises(corridor):
    envs = make_vector_env(corridor, num_envs=2, kind="subprocess")
    envs.reset(seed=0)
    os.kill(envs.processes[0].pid, signal.SIGKILL)
    envs.processes[0].join(5)
    start = time.monotonic()
    envs.close()
    assert time.monotonic() - start < 5 and not any(p.is_alive() for p in envs.processes)


def test_closing_while_the_workers_step_ends_them(corridor):
    envs = make_vector_env(corridor, num_envs=2, kind="subprocess")
    envs.reset(seed=0)
    envs.step_async([0, 0])  # interrupted before step_wait
    envs.close()
    assert not any(p.is_alive() for p in envs.processes)
