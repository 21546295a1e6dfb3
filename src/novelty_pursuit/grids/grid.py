"""Grids of runs, as ``reproduce``, ``sweep`` and the benchmarks run them: every (label, seed)
run in its own folder ``OUT/runs/LABEL/seed-S``, in worker processes (or Ray tasks,
``grid_ray.py``), one grid per folder at a time (``RunLock``); a folder that already holds the
finished results of the same settings, written since its env's numbers last changed
(``version.NUMBERS_SINCE``), is reused, so an interrupted grid continues where it stopped.
The runners below are what a worker runs: one explore or train run on any env, its summary.
"""

from __future__ import annotations

import json
import os
import signal
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted
from novelty_pursuit.run.kinds import run_kind
from novelty_pursuit.run.driver import explore, train
from novelty_pursuit.run.measure import read_result
from novelty_pursuit.grids.grid_ray import BACKENDS
from novelty_pursuit.options import check_number
from novelty_pursuit.registry import kind_of
from novelty_pursuit.run.run_dir import RunLock, entries, is_complete, write_json
from novelty_pursuit.run.run_record import read_saved
from novelty_pursuit.version import __version__, numbers_current


def run_explore(config_dict: dict, run_dir: str) -> dict:
    """One explore run on any env, its config the one of its kind (``run/kinds.py``)."""
    config = run_kind("explore", config_dict.get("env")).config.from_dict(config_dict)
    return explore(config, run_dir, force=True, progress=False).summary()


def run_train(config_dict: dict, run_dir: str) -> dict:
    """One training run on any env (its config type from what ``train`` runs there,
    ``registry.EnvKind.trains``): its summary. A run interrupted after a resume point
    continues from it."""
    config = run_kind("train", config_dict.get("env")).config.from_dict(config_dict)
    try:
        return train(config, run_dir, progress=False, resume=True).summary()
    except NoveltyPursuitError:
        return train(config, run_dir, force=True, progress=False).summary()


# Written into every reproduction folder: a folder with files but without it is the user's,
# and reproduce writes into it only with --force.
MARKER = "reproduction.json"


def _saved_settings(run_dir: Path) -> tuple[dict, dict] | None:
    """(config, summary) of a finished run folder (``run_dir.is_complete``), or None if unfinished
    or unreadable."""
    if not is_complete(run_dir):
        return None
    try:
        return json.loads((run_dir / "config.json").read_text()), read_result(run_dir)
    except (OSError, ValueError):
        return None


def _saved_config(run_dir: Path) -> dict | None:
    """The config.json a run folder holds (finished or not), or None."""
    try:
        config = json.loads((run_dir / "config.json").read_text())
    except (OSError, ValueError):
        return None
    return config if isinstance(config, dict) else None


def _difference(saved: dict, wanted: dict, prefix: str = "") -> str:
    """The first setting in which two configs differ, as 'name saved -> wanted'."""
    for key in sorted(set(saved) | set(wanted)):
        a, b = saved.get(key), wanted.get(key)
        if isinstance(a, dict) and isinstance(b, dict):
            found = _difference(a, b, f"{prefix}{key}.")
            if found:
                return found
        elif a != b:
            return f"{prefix}{key} {a} (wanted {b})"
    return ""


def numbers_of(config: dict) -> str:
    """Whose numbers a config's run makes (``EnvKind.numbers``, a key of ``version.NUMBERS_SINCE``);
    a name no kind claims is read as a maze's."""
    kind = kind_of(str(config.get("env", "")))
    return "mazes" if kind is None else kind.numbers


def _current(saved: dict) -> bool:
    """Whether a saved run has this version's numbers: written since its numbers last changed."""
    return numbers_current(numbers_of(saved), saved.get("version"))


def _with_later_defaults(config_type, saved: dict) -> dict:
    """A saved config with this version's numbers read as this version reads it: a setting
    added without a change of numbers keeps the old numbers at its default
    (``benchmarks/run_hashes.py``), so such a run is still a current run. A config of older
    numbers is compared as written."""
    return read_saved(config_type, saved) if _current(saved) else saved


# Settings that say how a run ran, not what it computes: a finished run is reused whatever they were
NUMBER_NEUTRAL = ("vector_env",)


def same_numbers(saved: dict, wanted: dict) -> bool:
    """Same settings, and the saved run written since its env's numbers last changed (the
    version a config names is not compared otherwise)."""
    def of(config: dict) -> dict:
        return {k: v for k, v in config.items() if k not in NUMBER_NEUTRAL and k != "version"}
    return _current(saved) and of(saved) == of(wanted)


def machine_description() -> str:
    """What ran a reproduction, as the report states it: CPU, cores, Python, PyTorch, NumPy."""
    import platform

    import torch

    return (f"{platform.machine()} {_cpu_model() or platform.processor() or platform.system()} "
            f"({torch.backends.cpu.get_cpu_capability()}), {os.cpu_count()} cores, "
            f"Python {platform.python_version()}, torch {torch.__version__}, numpy {np.__version__}"
            + (f", GPU {torch.cuda.get_device_name(0)}" if torch.cuda.is_available() else ""))


def _cpu_model() -> str:
    """The processor's name where Linux gives it (``platform.processor()`` is empty there): these
    machines' speeds, and bfloat16's, differ by it."""
    try:
        with open("/proc/cpuinfo") as f:
            return next((line.split(":", 1)[1].strip() for line in f if line.startswith("model name")), "")
    except OSError:
        return ""


# What reproduce writes at the top of its folder (besides MARKER).
_OUTPUTS = {"runs", "table1.csv", "table1.md", "table1.json", "figure7.png", "figure7.csv", "figure3.png",
            "figure3.csv", "figure3_final.csv", "figure4.png", "figure4.csv", "figure4_final.csv"}


def is_reproduction(out: Path) -> bool:
    """Written by reproduce: it has ``MARKER``, or it holds nothing but reproduce's outputs and a
    ``runs`` folder (such as the peers' runs ``benchmarks/peers.py`` writes before reproduce)."""
    if (out / MARKER).exists():
        return True
    names = {p.name for p in entries(out)}
    return "runs" in names and names <= _OUTPUTS


def make_folder(out: Path) -> None:
    """A grid's output folder, made where missing (a file in its place is a one-line error)."""
    if out.exists() and not out.is_dir():
        raise NoveltyPursuitError(f"output path {out} exists and is not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None


def prepare(out: Path, force: bool) -> None:
    """Accept the folder ``out`` (made, its lock held: ``run_all``) if empty or a reproduction
    folder (``MARKER``); a folder holding other files needs ``force`` (then only reproduce's own
    files in it are replaced)."""
    if not is_reproduction(out) and entries(out) and not force:
        raise NoveltyPursuitError(f"output folder {out} holds files that reproduce did not write; pass --force to "
                                  "write into it (only reproduce's own tables, figures and runs get replaced)")
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
        if not (out / MARKER).exists():
            write_json(out / MARKER, {"format": "novelty-pursuit-reproduction", "version": __version__,
                                      "machine": machine_description()})
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None


def _worker_init() -> None:
    """A pool worker: Ctrl-C is the driver's to handle (it cancels the grid, run_all), and the
    worker ends when its driver does, even by SIGKILL, so no run writes into a folder whose
    lock names a dead process (Linux: the kernel's parent-death signal; elsewhere a thread
    that watches the parent)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    parent = os.getppid()
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        if libc.prctl(1, signal.SIGKILL, 0, 0, 0) == 0:  # PR_SET_PDEATHSIG
            if os.getppid() != parent:  # the driver died before the signal was armed
                os._exit(1)
            return
    except (OSError, AttributeError):
        pass
    import threading
    import time

    def watch() -> None:
        while os.getppid() == parent:
            time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, daemon=True).start()


def run_all(out: Path, configs: dict, runner, workers: int | None, progress: bool, desc: str,
            slow_first=lambda key: 0, force: bool = False, backend: str = "local", address: str | None = None) -> dict:
    """Run ``configs`` ({(label, seed): config}) in worker processes (``backend="local"``) or
    as Ray tasks (``"ray"``, ``grid_ray.py``), reusing finished run folders
    ``out/runs/LABEL/seed-S``; returns {(label, seed): summary}.

    A finished run of other settings in a run's folder is refused unless ``force``. Ctrl-C
    cancels the queued runs, stops those in progress (they keep no result file, so they read
    as unfinished and run again next time) and raises ``NoveltyPursuitInterrupted``."""
    if workers is not None:
        check_number("workers", workers, 1, 1024, integer=True)
    if backend not in BACKENDS:
        raise NoveltyPursuitError(f"unknown backend {backend!r}; known: {', '.join(BACKENDS)}")
    if address is not None and backend != "ray":
        raise NoveltyPursuitError("--address names a Ray cluster; it needs --backend ray")
    if address is not None:  # before anything is written: Ray would wait for ever on a dead address
        from novelty_pursuit.grids.grid_ray import check_reachable

        check_reachable(address)
    make_folder(out)
    with RunLock(out):  # one reproduction per folder at a time; nothing is written before it is ours
        prepare(out, force)
        return _run_all(out, configs, runner, workers, progress, desc, slow_first, force, backend, address)


def _run_all(out: Path, configs: dict, runner, workers: int | None, progress: bool, desc: str,
             slow_first, force: bool, backend: str = "local", address: str | None = None) -> dict:
    summaries, todo = {}, []
    for key, config in configs.items():
        run_dir = out / "runs" / key[0] / f"seed-{key[1]}"
        saved = _saved_settings(run_dir)
        # to_dict names the version, so equal settings also mean this version (numbers change between versions)
        wanted = json.loads(json.dumps(config.resolved().to_dict()))
        if saved is not None:
            saved = (_with_later_defaults(type(config), saved[0]), saved[1])
        if saved is not None and same_numbers(saved[0], wanted):
            summaries[key] = saved[1]
            continue
        if saved is not None and not force:
            raise NoveltyPursuitError(
                f"{run_dir} holds a finished run of other settings ({_difference(saved[0], wanted)}); pass --force "
                "to replace such runs, or choose another --out")
        if saved is None and not force:  # unfinished: continued if it is this run, else not replaced
            begun = _saved_config(run_dir)
            if begun is not None and not same_numbers(_with_later_defaults(type(config), begun), wanted):
                raise NoveltyPursuitError(
                    f"{run_dir} holds a run of other settings or of another kind, unfinished here "
                    f"({_difference(begun, wanted) or 'another config'}); pass --force to replace it, or choose "
                    "another --out")
        todo.append((key, config, run_dir))
    todo.sort(key=lambda item: slow_first(item[0]))  # the pool finishes together
    bar = tqdm(total=len(configs), initial=len(summaries), unit="run", disable=not progress, desc=desc)
    try:
        if backend == "ray":
            from novelty_pursuit.grids.grid_ray import run_on_ray

            summaries.update(run_on_ray(todo, runner, workers, address, GridProgress(bar, todo, summaries), out,
                                        len(configs), len(summaries)))
        else:
            _run_local(todo, runner, workers, bar, summaries, out, len(configs))
    finally:
        bar.close()
    return summaries


def steps_so_far(run_dir: Path) -> int:
    """The environment steps an unfinished training run has reached: the step of the last
    whole row of its ``metrics.csv`` (written as it goes, in buffered blocks); 0 before any."""
    try:
        with open(run_dir / "metrics.csv", "rb") as f:
            f.seek(0, os.SEEK_END)
            f.seek(max(0, f.tell() - 512))
            lines = f.read().decode("utf-8", "replace").split("\n")[1:-1]  # the first and last may be partial
    except OSError:
        return 0
    return next((int(line.split(",", 1)[0]) for line in reversed(lines) if line.split(",", 1)[0].isdigit()), 0)


class GridProgress:
    """The grid's bar shows runs done and, as ``env_steps``, the environment steps of every
    run: a finished run's from its summary, a running one's from its ``metrics.csv``."""

    def __init__(self, bar, todo: list, summaries: dict):
        self.bar, self.running = bar, {key: run_dir for key, _, run_dir in todo}
        self.done_steps = sum(int(s.get("steps", 0)) for s in summaries.values())

    def finished(self, key, summary: dict) -> None:
        self.running.pop(key, None)
        self.done_steps += int(summary.get("steps", 0))
        self.bar.update(1)
        self.show()

    def env_steps(self) -> int:
        return self.done_steps + sum(steps_so_far(d) for d in self.running.values())

    def show(self) -> None:
        self.bar.set_postfix(env_steps=f"{self.env_steps():,}")


def _run_local(todo: list, runner, workers: int | None, bar, summaries: dict, out: Path, total: int) -> None:
    """``todo``'s runs in a pool of worker processes, their summaries into ``summaries``."""
    if not todo:
        return
    pool = ProcessPoolExecutor(max_workers=workers or max(1, min(len(todo), os.cpu_count() or 1)),
                               initializer=_worker_init)
    progress = GridProgress(bar, todo, summaries)
    try:
        futures = {pool.submit(runner, c.to_dict(), str(d)): key for key, c, d in todo}
        pending = set(futures)
        while pending:
            done, pending = wait(pending, timeout=5.0, return_when=FIRST_COMPLETED)
            for future in done:
                summaries[futures[future]] = future.result()
                progress.finished(futures[future], summaries[futures[future]])
            if not done:
                progress.show()
    except KeyboardInterrupt:
        workers_now = list((pool._processes or {}).values())  # shutdown forgets them
        pool.shutdown(wait=False, cancel_futures=True)
        for process in workers_now:  # runs in progress stop now
            process.terminate()
        for process in workers_now:
            process.join(10)
        # a run that finished since the last look is kept too: count what the folders hold
        kept = len(summaries) + sum(1 for key, _, run_dir in todo if key not in summaries and is_complete(run_dir))
        raise NoveltyPursuitInterrupted(
            f"interrupted; kept {kept} finished run(s) of {total} in {out / 'runs'}; the other "
            f"{total - kept} are unfinished and run again when the same command is given") from None
    finally:
        pool.shutdown(wait=True, cancel_futures=True)
