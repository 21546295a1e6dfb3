"""Ray as the backend of ``reproduce``'s grids (``--backend ray [--address ADDR]``).

Each run that is not already finished becomes one Ray task asking for one CPU (every run
is single-threaded, ``torch_threads`` 1); it writes its run folder under the reproduction's
``runs/`` exactly as a local worker would, so the folder must be on a filesystem the workers
share (on one machine it is), and returns its summary to the driver. Finished runs are found
and reused by the driver before anything is submitted, as locally.

A task whose worker dies (killed, out of memory) or whose run raises is retried up to
``RETRIES`` times; a training run's retry resumes from its last checkpoint
(``grid.run_train``), an exploration run starts again (it keeps no checkpoint). A run
that fails every try is reported by name with its error after the rest of the grid has
finished; it is never dropped silently. Ctrl-C cancels the pending tasks and stops the
running ones. Without ``address`` a local Ray instance is started for the grid (and stopped
after it; ``RAY_ADDRESS`` is not read); with one, the grid joins that cluster (``ray start
--head`` on the head node), once its address has answered within ``CONNECT_TIMEOUT`` seconds:
Ray itself retries an address that does not answer for ever.
"""

from __future__ import annotations

import logging
import signal
import threading
from pathlib import Path

from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted
from novelty_pursuit.run.run_dir import is_complete

BACKENDS = ("local", "ray")  # where reproduce's and sweep's grids run: worker processes, or Ray tasks
RETRIES = 2  # tries after the first
CONNECT_TIMEOUT = 10.0  # seconds a cluster's address has to answer before anything is written


def check_reachable(address: str) -> None:
    """A one-line error unless something listens at ``address`` (HOST:PORT, or ray://HOST:PORT)."""
    import socket

    host, _, port = address.removeprefix("ray://").rpartition(":")
    if not host or not port.isdigit():
        raise NoveltyPursuitError(f"--address {address!r} is not HOST:PORT (the head's GCS address, e.g. HEAD:6379)")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise NoveltyPursuitError(f"nothing answers at {address} within {CONNECT_TIMEOUT:.0f} s "
                                  f"({exc.strerror or type(exc).__name__}); start the cluster there with "
                                  "'ray start --head', or check the address") from None


def _one_line(exc: BaseException) -> str:
    cause = getattr(exc, "cause", None) or exc  # a RayTaskError carries the run's own exception
    text = str(cause).strip().splitlines()
    return f"{type(cause).__name__}: {text[-1] if text else ''}".strip()


def _connect(address: str | None, workers: int | None):
    try:
        import ray
    except ImportError:
        raise NoveltyPursuitError("--backend ray needs Ray: pip install -e \".[ray]\"") from None
    if ray.is_initialized():  # a driver that connected itself (tests, notebooks) keeps its session
        return ray, False
    # A local instance's processes (GCS, raylet, and through it the workers) inherit an ignored
    # SIGINT: Ctrl-C in a terminal reaches the whole process group, and the driver needs them
    # alive to cancel the grid's tasks and shut the instance down. Joining a cluster starts no
    # such process here, so Ctrl-C stays live while it connects.
    ignore = threading.current_thread() is threading.main_thread() and address is None
    handler = signal.signal(signal.SIGINT, signal.SIG_IGN) if ignore else None
    # a local instance keeps Ray's default, token authentication, without its notice on stderr
    notice = logging.getLogger("ray._private.authentication.authentication_token_setup")
    level = notice.level
    if address is None:
        notice.setLevel(logging.ERROR)
    try:
        ray.init(address=address or "local", num_cpus=workers if address is None else None, include_dashboard=False,
                 log_to_driver=False, configure_logging=False)
    except Exception as exc:  # ConnectionError, a bad address, a port in use: one line
        where = f" at {address}" if address else ""
        raise NoveltyPursuitError(f"cannot start or reach Ray{where}: {_one_line(exc)}") from None
    finally:
        notice.setLevel(level)
        if ignore:
            signal.signal(signal.SIGINT, handler)
    return ray, True


def run_on_ray(todo: list, runner, workers: int | None, address: str | None, progress, out: Path, total: int,
               finished: int) -> dict:
    """Run ``todo`` ([(key, config, run_dir)]) as Ray tasks; returns {key: summary}. ``progress``
    (``reproduce.GridProgress``) hears of each finished run and shows the grid's steps."""
    summaries, failed = {}, []
    if not todo:  # every run finished already: no need to start Ray
        return summaries
    ray, started = _connect(address, workers)
    try:
        task = ray.remote(num_cpus=1, max_retries=RETRIES, retry_exceptions=True)(runner)
        refs = {task.remote(config.to_dict(), str(run_dir)): (key, run_dir) for key, config, run_dir in todo}
        pending, waits = list(refs), 0
        try:
            while pending:
                # a bounded wait: Python handles Ctrl-C only between calls into Ray's core
                done, pending = ray.wait(pending, num_returns=1, timeout=0.5)
                for ref in done:
                    key, run_dir = refs[ref]
                    try:
                        summaries[key] = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        failed.append(f"{key[0]} seed {key[1]} ({run_dir}): {_one_line(exc)}")
                    progress.finished(key, summaries.get(key, {}))
                waits += 1
                if waits % 10 == 0:  # every 5 s: the running runs' steps from their metrics.csv
                    progress.show()
        except KeyboardInterrupt:
            for ref in pending:
                ray.cancel(ref, force=True)
            # a run that finished since the last look is kept too: count what the folders hold
            kept = finished + len(summaries) + sum(1 for key, _, run_dir in todo
                                                   if key not in summaries and is_complete(run_dir))
            raise NoveltyPursuitInterrupted(
                f"interrupted; kept {kept} finished run(s) of {total} in {out / 'runs'}; the other {total - kept} are "
                "unfinished and run again when the same command is given") from None
    finally:
        if started:
            ray.shutdown()
    if failed:
        raise NoveltyPursuitError(f"{len(failed)} run(s) failed in all {RETRIES + 1} tries ({'; '.join(failed)}); the "
                                  f"{finished + len(summaries)} finished run(s) are kept and are reused next time")
    return summaries
