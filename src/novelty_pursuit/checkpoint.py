"""Checkpoints: the run's config plus tensors, loaded with ``weights_only=True`` (no pickled
code runs on load); anything else at the path is reported as one error line."""

from __future__ import annotations

import os
import pickle
import struct
from pathlib import Path

import torch

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.version import __version__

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
# A resume file: this line, the pickle's length and the pickle (protocol 5), then each large
# array's bytes out of band (a length, then the bytes). torch.save builds the whole pickle in
# memory first: for SuperMarioBros' two 750 MiB replays that took 6.8 GiB of RSS on top of the
# run (benchmarks/resume_point.py); out of band, the arrays are written from where they are.
_RESUME_MAGIC = b"novelty-pursuit resume state, pickle 5 with out-of-band buffers\n"


def save_resume_state(path: Path, state) -> None:
    """A run's whole state, pickled (``train --resume``); written atomically like a checkpoint.
    The torch random stream is stored with it (``state.torch_rng``)."""
    state.torch_rng = torch.get_rng_state()
    tmp = path.with_suffix(path.suffix + ".tmp")
    buffers: list[pickle.PickleBuffer] = []
    try:
        head = pickle.dumps({"format": RESUME_FORMAT, "version": __version__, "state": state}, protocol=5,
                            buffer_callback=buffers.append)
        with open(tmp, "wb") as f:
            f.write(_RESUME_MAGIC + struct.pack("<Q", len(head)))
            f.write(head)
            f.write(struct.pack("<Q", len(buffers)))
            for buffer in buffers:
                raw = buffer.raw()
                f.write(struct.pack("<Q", raw.nbytes))
                f.write(raw)
    except BaseException:  # Ctrl-C mid-write: keep the previous state, leave no half file
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def _read_resume_file(path: Path) -> dict:
    with open(path, "rb") as f:
        if f.read(len(_RESUME_MAGIC)) != _RESUME_MAGIC:  # a torch.save file (0.4.0's first resume states)
            return torch.load(path, map_location="cpu", weights_only=False)
        head = f.read(struct.unpack("<Q", f.read(8))[0])
        buffers = []
        for _ in range(struct.unpack("<Q", f.read(8))[0]):
            size = struct.unpack("<Q", f.read(8))[0]
            buffer = bytearray(size)  # writable: the arrays go on being written after the resume
            if f.readinto(buffer) != size:
                raise EOFError("truncated")
            buffers.append(buffer)
        return pickle.loads(head, buffers=buffers)


def load_resume_state(path: Path, kind: type):
    """The state ``save_resume_state`` wrote, if it is a ``kind`` of this version. Unlike a
    checkpoint (tensors only) it is a pickle: load only resume files of your own runs."""
    try:
        saved = _read_resume_file(path)
    except Exception as exc:  # a truncated or foreign file raises many types
        raise NoveltyPursuitError(f"resume state {path} is corrupted ({type(exc).__name__})") from None
    if not isinstance(saved, dict) or saved.get("format") != RESUME_FORMAT or not isinstance(saved.get("state"), kind):
        raise NoveltyPursuitError(f"{path} is not a novelty-pursuit resume state of this kind of run")
    refuse_other_version(path, saved.get("version"))
    return saved["state"]


def refuse_other_version(what, version) -> None:
    """A run continues only under the version that started it (its numbers would not match)."""
    if version != __version__:
        raise NoveltyPursuitError(f"{what} was written by novelty-pursuit {version}, this is {__version__}: a run "
                                  "cannot continue under another version")
