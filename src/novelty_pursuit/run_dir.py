"""The output folder of a run: checked before anything is written, never clobbered without
``force``, and the per-episode metrics, TensorBoard events and learning-curve PNG in it."""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError

# Everything a training run writes; ``force`` removes exactly these and nothing else.
RUN_ARTIFACTS = ("config.json", "metrics.csv", "learning_curve.png", "checkpoints", "tensorboard")
METRIC_FIELDS = ("step", "phase", "policy", "episode_return", "episode_length")


def prepare_out_dir(path: str | Path, force: bool = False, artifacts: tuple[str, ...] = RUN_ARTIFACTS) -> Path:
    """Create ``path`` or accept it if empty; a non-empty one needs ``force``, which removes
    exactly the ``artifacts`` a run writes there and nothing else.

    Raises :class:`NoveltyPursuitError` (nothing on disk changed) if the folder cannot be
    created or written, or holds files and ``force`` is off.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise NoveltyPursuitError(f"output path {path} exists and is not a folder")
    if path.is_dir() and any(path.iterdir()):
        if not force:
            raise NoveltyPursuitError(f"output folder {path} is not empty; pass --force to overwrite its results")
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot write to output folder {path}: {exc.strerror or exc}") from None
    if force:
        for name in artifacts:
            target = path / name
            if target.is_dir():
                shutil.rmtree(target)
            elif target.exists():
                target.unlink()
    return path


def write_json(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2, sort_keys=True) + "\n")
    os.replace(tmp, path)


class MetricsWriter:
    """``metrics.csv`` (one row per finished training episode, phase ``train``, and per
    evaluation episode, phase ``eval``) plus TensorBoard scalars."""

    def __init__(self, out_dir: Path):
        from torch.utils.tensorboard import SummaryWriter  # imported late: slow, and only runs write

        self._file = open(out_dir / "metrics.csv", "w", newline="")
        self._csv = csv.writer(self._file)
        self._csv.writerow(METRIC_FIELDS)
        self.tensorboard = SummaryWriter(str(out_dir / "tensorboard"))

    def episode(self, step: int, episode_return: float, episode_length: int, policy: str = "policy") -> None:
        self._csv.writerow((step, "train", policy, f"{episode_return:.6f}", episode_length))
        self.tensorboard.add_scalar(f"train/{policy}/episode_return", episode_return, step)
        self.tensorboard.add_scalar(f"train/{policy}/episode_length", episode_length, step)

    def evaluation(self, step: int, returns: list[float], policy: str) -> None:
        for r in returns:
            self._csv.writerow((step, "eval", policy, f"{r:.6f}", ""))
        self.tensorboard.add_scalar(f"eval/{policy}/mean_return", sum(returns) / len(returns), step)
        self.tensorboard.add_scalar(f"eval/{policy}/exit_rate", sum(r > 0 for r in returns) / len(returns), step)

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
    episode_length (int, or None for evaluation rows)."""
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    return [{"step": int(r["step"]), "phase": r["phase"], "policy": r["policy"],
             "episode_return": float(r["episode_return"]),
             "episode_length": int(r["episode_length"]) if r["episode_length"] else None} for r in rows]


def evaluation_curve(rows: list[dict]) -> tuple[np.ndarray, np.ndarray]:
    """(steps, mean evaluation return at each step) from ``read_metrics`` rows."""
    by_step: dict[int, list[float]] = {}
    for r in rows:
        if r["phase"] == "eval":
            by_step.setdefault(r["step"], []).append(r["episode_return"])
    steps = np.array(sorted(by_step), dtype=np.int64)
    return steps, np.array([np.mean(by_step[s]) for s in steps])
