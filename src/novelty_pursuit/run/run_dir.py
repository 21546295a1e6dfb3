"""The output folder of a run: checked before anything is written, never clobbered without
``force``, and the per-episode metrics, TensorBoard events and learning-curve PNG in it."""

from __future__ import annotations

import csv
import hashlib
import io
import json
import os
import secrets
import shutil
import socket
import threading
import time
from pathlib import Path

import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError

# Everything a training run writes, as glob patterns; ``force`` removes exactly these (a
# user's own file in the folder, even in checkpoints/, is never touched).
# Written last by a finished run: each of its files but its checkpoints and events (which kept
# folders leave out), with its size and digest. A run is finished when its record holds
# (``is_complete``), so a run stopped, or short of disk, while it wrote its files is no finished run.
RECORD = "complete.json"
UNRECORDED = ("checkpoints", "tensorboard")
RUN_ARTIFACTS = (RECORD, "config.json", "metrics.csv", "summary.json", "learning_curve.png", "visits.csv",
                 "checkpoints/step_*.pt", "checkpoints/final.pt", "checkpoints/resume.pt", "checkpoints/*.tmp",
                 "tensorboard/events.out.tfevents.*")
METRIC_FIELDS = ("step", "phase", "policy", "episode_return", "episode_length",
                 # pi_g's training episodes only: did it reach its goal, d(ag, g) left at the end,
                 # the queue's mean novelty then (docs/methods.md, "pi_g's diagnostics")
                 "goal_reached", "goal_distance_left", "queue_novelty")
LOCK = ".lock"
# TensorBoard event files are flushed at least this often (seconds): an interrupted run exits within it
FLUSH_SECONDS = 5


class RunLock:
    """One writer per folder: ``LOCK`` names the process that holds it, and the holder touches
    it every ``heartbeat_s`` seconds. A lock is stale, and taken over, when its process is gone
    (same host: the pid is not alive) or, for a holder on another host (a shared filesystem, a
    Ray cluster), when it has not been touched for ``stale_after_s`` seconds; so a crashed run
    does not block its folder forever, and no host relies on a pid it cannot see.

    It cannot be held twice. The lock is written whole to a file of its own and then hard-linked
    as ``LOCK`` (``link`` fails where ``LOCK`` exists, on NFS too), so no reader sees it empty. A
    stale lock is removed only by the process that first links ``TAKEOVER``, and only if ``LOCK``
    still holds what was judged stale (each lock names a token of its own; an inode may be reused):
    a lock taken meanwhile is put back."""

    heartbeat_s = 30.0
    stale_after_s = 300.0
    TAKEOVER = LOCK + ".takeover"

    def __init__(self, folder: Path):
        self.path = Path(folder) / LOCK
        self.held = False
        self._text = None
        self._stop: threading.Event | None = None

    def acquire(self) -> RunLock:
        me = {"pid": os.getpid(), "host": socket.gethostname(), "token": secrets.token_hex(8)}
        mine = self.path.with_name(f"{LOCK}.{me['pid']}.{me['token']}.tmp")
        try:
            mine.write_text(json.dumps(me))
            for attempt in range(5):
                try:
                    os.link(mine, self.path)
                except FileExistsError:
                    self._take_over_if_stale(mine, last=attempt == 4)
                    continue
                self._text = mine.read_text()
                self.held = True
                self._stop = threading.Event()
                threading.Thread(target=self._beat, args=(self._stop,), daemon=True,
                                 name="run-lock-heartbeat").start()
                return self
        except OSError as exc:
            raise NoveltyPursuitError(f"cannot write to output folder {self.path.parent}: "
                                      f"{exc.strerror or exc}") from None
        finally:
            mine.unlink(missing_ok=True)
        raise NoveltyPursuitError(f"cannot take the lock {self.path}")

    def _take_over_if_stale(self, mine: Path, last: bool) -> None:
        """``LOCK`` exists: refuse if its holder is alive, else remove it (once ``TAKEOVER`` is ours)."""
        try:
            text = self.path.read_text()
        except FileNotFoundError:
            return  # released meanwhile: link again
        try:
            holder = json.loads(text)
        except ValueError:
            holder = None
        # a LOCK that names no process (unreadable) is stale as another host's is: untouched for
        # stale_after_s
        holder = holder if isinstance(holder, dict) else {}
        if not self._stale(holder):
            raise NoveltyPursuitError(
                f"output folder {self.path.parent} is in use by process {holder.get('pid')} on "
                f"{holder.get('host')}; wait for it, or delete {self.path} if that run is gone")
        claim = self.path.with_name(self.TAKEOVER)
        try:
            os.link(mine, claim)
        except FileExistsError:  # another process is taking it over: let it finish
            if last:
                raise NoveltyPursuitError(f"another process is taking over the stale lock {self.path}; try again, "
                                          f"or delete {claim} if none is") from None
            time.sleep(0.1)
            return
        try:
            _remove_if_same(self.path, text)
        finally:
            claim.unlink(missing_ok=True)

    def _beat(self, stop: threading.Event) -> None:
        while not stop.wait(self.heartbeat_s):
            try:
                if self.path.read_text() != self._text:  # taken over (this process stalled): not ours
                    return
                os.utime(self.path)
            except OSError:  # released meanwhile, or the folder went away
                return

    def _stale(self, holder: dict) -> bool:
        if holder.get("host") != socket.gethostname():
            # another host's process: its pid means nothing here; its heartbeat does
            try:
                return time.time() - self.path.stat().st_mtime > self.stale_after_s
            except OSError:
                return True
        try:
            os.kill(int(holder["pid"]), 0)
        except ProcessLookupError:
            return True
        except (PermissionError, KeyError, ValueError, TypeError):
            return False
        return False

    def release(self) -> None:
        if self.held:
            if self._stop is not None:
                self._stop.set()
            _remove_if_same(self.path, self._text)
            self.held = False

    def __enter__(self) -> RunLock:
        return self.acquire()

    def __exit__(self, *exc) -> None:
        self.release()


def _remove_if_same(path: Path, text: str) -> None:
    """Remove the file at ``path`` if it holds ``text``: it is moved aside at once (``rename`` is
    atomic) and put back if it holds another (a lock taken meanwhile)."""
    aside = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(6)}.aside")
    try:
        os.rename(path, aside)
    except FileNotFoundError:
        return
    try:
        if aside.read_text() != text:
            os.link(aside, path)
    except FileExistsError:  # a third process linked its lock meanwhile; it holds the folder
        pass
    finally:
        aside.unlink(missing_ok=True)


def entries(folder: Path) -> list[Path]:
    """What ``folder`` holds but its lock's own files (``LOCK``, its claim, temporary and aside
    files), which say who writes there, not what was written."""
    return [p for p in Path(folder).iterdir() if not p.name.startswith(LOCK)]


def _ours(path: Path, artifacts: tuple[str, ...]) -> list[Path]:
    return sorted({p for pattern in artifacts for p in path.glob(pattern)})


def prepare_out_dir(path: str | Path, force: bool = False, artifacts: tuple[str, ...] = RUN_ARTIFACTS,
                    lock: RunLock | None = None) -> Path:
    """Create ``path`` or accept it if empty; a non-empty one needs ``force``, which removes
    exactly the ``artifacts`` (glob patterns) a run writes there and nothing else. With
    ``lock``, the folder's lock is taken first (and the lock file does not count as content).

    Raises :class:`NoveltyPursuitError` (nothing on disk changed) if the folder cannot be
    created or written, is in use, or holds files and ``force`` is off.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NoveltyPursuitError(f"output path {path} exists and is not a folder")
    def refuse_if_not_empty() -> None:
        if not force and entries(path):
            raise NoveltyPursuitError(f"output folder {path} is not empty; pass --force to overwrite its results")

    existed = path.is_dir()
    if existed and lock is not None:
        lock.acquire()  # a folder in use is refused as such, before its contents are looked at
    try:
        if existed:
            refuse_if_not_empty()
        try:
            path.mkdir(parents=True, exist_ok=True)
            probe = path / ".write-test"
            probe.write_bytes(b"")
            probe.unlink()
        except OSError as exc:
            raise NoveltyPursuitError(f"cannot write to output folder {path}: {exc.strerror or exc}") from None
        if not existed and lock is not None:
            lock.acquire()
            refuse_if_not_empty()  # another run may have got in first
    except NoveltyPursuitError:
        if lock is not None:
            lock.release()
        raise
    if force:
        for target in _ours(path, artifacts):
            if target.is_dir():
                shutil.rmtree(target)
            else:
                target.unlink()
    return path


def write_atomically(path: Path, data: str | bytes) -> None:
    """``path`` holds ``data`` whole or is as it was: written beside it, then moved onto it."""
    path = Path(path)
    tmp = path.with_name(f"{path.name}.tmp")
    try:
        tmp.write_bytes(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json(path: Path, data: dict) -> None:
    write_atomically(path, json.dumps(data, indent=2, sort_keys=True) + "\n")


def save_png(fig, path: Path, **kwargs) -> None:
    """A matplotlib figure as ``path`` (a PNG), written atomically."""
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", **kwargs)
    write_atomically(path, buffer.getvalue())


def _recorded(out: Path) -> list[Path]:
    return [p for p in sorted(out.rglob("*")) if p.is_file() and p.relative_to(out).parts[0] not in UNRECORDED
            and p.name != RECORD and not p.name.startswith(LOCK) and not p.name.endswith(".tmp")]


def _digest(path: Path) -> str:
    with open(path, "rb") as f:
        return hashlib.file_digest(f, "sha256").hexdigest()


def write_record(out: Path) -> None:
    """``RECORD``: the run's files as they are now (each one's bytes and sha256), written last."""
    files = {p.relative_to(out).as_posix(): {"bytes": p.stat().st_size, "sha256": _digest(p)} for p in _recorded(out)}
    write_json(out / RECORD, {"files": files})


def is_complete(out: Path) -> bool:
    """Whether ``out`` holds a finished run: its record, and every file it names as recorded."""
    try:
        files = json.loads((Path(out) / RECORD).read_text())["files"]
        return isinstance(files, dict) and bool(files) and all(
            (Path(out) / name).is_file() and not (Path(out) / name).is_symlink()
            and (Path(out) / name).stat().st_size == want["bytes"] and _digest(Path(out) / name) == want["sha256"]
            for name, want in files.items())
    except (OSError, ValueError, KeyError, TypeError):
        return False


class MetricsWriter:
    """``metrics.csv`` (one row per finished training episode, phase ``train``, and per
    evaluation episode, phase ``eval``) plus TensorBoard scalars."""

    def __init__(self, out_dir: Path, resume_at: tuple[int, int] | None = None):
        """``resume_at`` = (bytes, step): continue a run's files from its checkpoint, dropping
        the rows and TensorBoard events written after it (they are written again)."""
        from torch.utils.tensorboard import SummaryWriter  # imported late: slow, and only runs write

        # TensorBoard's writer thread waits for its queue at most until its next flush: a Ctrl-C that
        # lands inside the queue's notify can leave it asleep that long, and close() joins it, so
        # an interrupted run took up to flush_secs (120 by default) to exit
        flush = {"flush_secs": FLUSH_SECONDS}

        if resume_at is None:
            self._file = open(out_dir / "metrics.csv", "w", newline="")
            self._csv = csv.writer(self._file)
            self._csv.writerow(METRIC_FIELDS)
            self.tensorboard = SummaryWriter(str(out_dir / "tensorboard"), **flush)
        else:
            size, step = resume_at
            self._file = open(out_dir / "metrics.csv", "r+", newline="")
            self._file.truncate(size)
            self._file.seek(size)
            self._csv = csv.writer(self._file)
            self.tensorboard = SummaryWriter(str(out_dir / "tensorboard"), purge_step=step, **flush)

    def tell(self) -> int:
        """Bytes of ``metrics.csv`` written so far (after ``flush``)."""
        return self._file.tell()

    def episode(self, step: int, episode_return: float, episode_length: int, policy: str = "policy",
                goal=None) -> None:
        """One training episode; ``goal`` is pi_g's ``GoalOutcome`` for it, if it had a goal."""
        extra = ("", "", "")
        if goal is not None:
            extra = (int(goal.reached), f"{goal.distance_left:g}", f"{goal.queue_novelty:.6g}")
            self.tensorboard.add_scalar(f"train/{policy}/goal_reached", float(goal.reached), step)
            self.tensorboard.add_scalar(f"train/{policy}/goal_distance_left", goal.distance_left, step)
            self.tensorboard.add_scalar(f"train/{policy}/queue_novelty", goal.queue_novelty, step)
        self._csv.writerow((step, "train", policy, f"{episode_return:.6f}", episode_length, *extra))
        self.tensorboard.add_scalar(f"train/{policy}/episode_return", episode_return, step)
        self.tensorboard.add_scalar(f"train/{policy}/episode_length", episode_length, step)

    def evaluation(self, step: int, returns: list[float], lengths: list[int], policy: str,
                   phase: str = "eval", successes: list[bool] | None = None) -> None:
        """One evaluation's episodes: phase ``eval`` in the run's own mode, ``eval-greedy`` or
        ``eval-sampled`` in the other one (``EVAL_PHASES``); ``successes``, each episode's as
        its env defines success (None: a return > 0, a maze's exit)."""
        for r, n in zip(returns, lengths):
            self._csv.writerow((step, phase, policy, f"{r:.6f}", n, "", "", ""))
        tag = "eval" if phase == "eval" else phase.replace("-", "_")
        self.tensorboard.add_scalar(f"{tag}/{policy}/mean_return", sum(returns) / len(returns), step)
        successes = [r > 0 for r in returns] if successes is None else successes
        self.tensorboard.add_scalar(f"{tag}/{policy}/success_rate", sum(successes) / len(successes), step)

    def scalars(self, step: int, values: dict[str, float], prefix: str) -> None:
        for key, value in values.items():
            self.tensorboard.add_scalar(f"{prefix}/{key}", value, step)

    def flush(self) -> None:
        self._file.flush()
        self.tensorboard.flush()

    def close(self) -> None:
        self._file.close()
        self.tensorboard.close()


def read_metrics(path: str | Path) -> list[dict]:
    """The rows of a ``metrics.csv``: step (int), phase, policy, episode_return (float),
    episode_length (int), and for pi_g's episodes
    goal_reached (bool), goal_distance_left and queue_novelty (float), else None."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))

    def number(value, kind):
        return kind(value) if value not in (None, "") else None

    return [{"step": int(r["step"]), "phase": r["phase"], "policy": r["policy"],
             "episode_return": float(r["episode_return"]),
             "episode_length": number(r["episode_length"], int),
             "goal_reached": None if number(r.get("goal_reached"), int) is None else bool(int(r["goal_reached"])),
             "goal_distance_left": number(r.get("goal_distance_left"), float),
             "queue_novelty": number(r.get("queue_novelty"), float)} for r in rows]


# a run's evaluations in its own mode, in the other mode (greedy or sampled) where it has one, and
# the sphere task's final one from perturbed starts
EVAL_PHASES = ("eval", "eval-greedy", "eval-sampled", "eval-perturbed")


def evaluation_curve(rows: list[dict], phase: str = "eval") -> tuple[np.ndarray, np.ndarray]:
    """(steps, mean evaluation return at each step) from ``read_metrics`` rows of ``phase``."""
    by_step: dict[int, list[float]] = {}
    for r in rows:
        if r["phase"] == phase:
            by_step.setdefault(r["step"], []).append(r["episode_return"])
    steps = np.array(sorted(by_step), dtype=np.int64)
    return steps, np.array([np.mean(by_step[s]) for s in steps])


def open_run_outputs(out: Path | None, config: dict, resume_at: tuple[int, int] | None) -> MetricsWriter | None:
    """A training run's outputs as it starts: ``config.json`` (a fresh run's), the checkpoint
    folder and the metrics writer, continued from ``resume_at`` (``MetricsWriter``) on a
    resume; None without an output folder."""
    if out is None:
        return None
    if resume_at is None:
        write_json(out / "config.json", config)
    (out / "checkpoints").mkdir(exist_ok=True)
    return MetricsWriter(out, resume_at=resume_at)
