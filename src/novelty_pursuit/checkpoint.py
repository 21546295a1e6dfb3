"""Checkpoints: the run's config plus tensors, loaded with ``weights_only=True`` (no pickled
code runs on load); anything else at the path is reported as one error line."""

from __future__ import annotations

import os
from pathlib import Path

import torch

from novelty_pursuit.errors import NoveltyPursuitError

FORMAT = "novelty-pursuit-checkpoint"
VERSION = 1


def save_checkpoint(path: Path, config: dict, step: int, learner_state: dict) -> None:
    """Write atomically: a crash mid-save leaves the previous file intact."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        torch.save({"format": FORMAT, "version": VERSION, "config": config, "step": step, **learner_state}, tmp)
    except BaseException:  # Ctrl-C mid-write: no half file left behind
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def load_checkpoint(path: str | Path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise NoveltyPursuitError(f"checkpoint {path} does not exist")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as exc:  # torch raises many types for a truncated or foreign file
        raise NoveltyPursuitError(f"checkpoint {path} is corrupted or not a checkpoint ({type(exc).__name__})") from None
    if not isinstance(state, dict) or state.get("format") != FORMAT:
        raise NoveltyPursuitError(f"{path} is not a novelty-pursuit checkpoint")
    if state.get("version") != VERSION:
        raise NoveltyPursuitError(f"checkpoint {path} has version {state.get('version')}, expected {VERSION}")
    for key in ("config", "step", "model"):
        if key not in state:
            raise NoveltyPursuitError(f"checkpoint {path} is incomplete: no {key!r}")
    return state


RESUME_FORMAT = "novelty-pursuit-resume"


def save_resume_state(path: Path, state) -> None:
    """A run's whole state, pickled (``train --resume``); written atomically like a checkpoint.
    The torch random stream is stored with it (``state.torch_rng``)."""
    from novelty_pursuit.version import __version__

    state.torch_rng = torch.get_rng_state()
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        torch.save({"format": RESUME_FORMAT, "version": __version__, "state": state}, tmp)
    except BaseException:  # Ctrl-C mid-write: keep the previous state, leave no half file
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def load_resume_state(path: Path, kind: type):
    """The state ``save_resume_state`` wrote, if it is a ``kind`` of this version. Unlike a
    checkpoint (tensors only) it is a pickle: load only resume files of your own runs."""
    from novelty_pursuit.version import __version__

    try:
        saved = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as exc:  # a truncated or foreign file raises many types
        raise NoveltyPursuitError(f"resume state {path} is corrupted ({type(exc).__name__})") from None
    if not isinstance(saved, dict) or saved.get("format") != RESUME_FORMAT or not isinstance(saved.get("state"), kind):
        raise NoveltyPursuitError(f"{path} is not a novelty-pursuit resume state of this kind of run")
    if saved.get("version") != __version__:
        raise NoveltyPursuitError(f"{path} was written by novelty-pursuit {saved.get('version')}, this is "
                                  f"{__version__}: a run cannot continue under another version")
    return saved["state"]
