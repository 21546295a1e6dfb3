"""Checkpoints: the run's config plus tensors, loaded with ``weights_only=True`` (no pickled
code runs on load); anything else at the path is reported as one error line.

Resume points (``train --resume``) are whole pickled run states, and unpickling can run code.
So each is signed when written, with an HMAC-SHA256 under a key of this user's (created on
first use outside every run folder: ``~/.config/novelty-pursuit/resume.key``, or the file
``$NOVELTY_PURSUIT_KEY`` names), and verified before anything of it is unpickled: a resume
point from elsewhere (a shared folder, a download, a file swapped in) is refused in one line.
``NOVELTY_PURSUIT_TRUST_RESUME=1`` loads one signed under another key, for a folder you trust.
"""

from __future__ import annotations

import errno
import hashlib
import hmac
import os
import pickle
import secrets
import stat
import struct
from pathlib import Path

import torch

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.version import __version__

FORMAT = "novelty-pursuit-checkpoint"
VERSION = 1


def save_checkpoint(path: Path, config: dict, step: int, learner_state: dict) -> None:
    """Write atomically: a crash mid-save leaves the previous file intact. Every run's
    checkpoints go to its folder's ``checkpoints/``, made here on the first."""
    path.parent.mkdir(exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    try:
        torch.save({"format": FORMAT, "version": VERSION, "config": config, "step": step, **learner_state}, tmp)
    except RuntimeError as exc:  # torch's writer on a full disk ("enforce fail"): what the system says
        tmp.unlink(missing_ok=True)
        raise _unwritten(path, exc) from None
    except BaseException:  # Ctrl-C mid-write: no half file left behind
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


def _unwritten(path: Path, exc: RuntimeError) -> OSError:
    """torch's failed write as the OSError it was: no space left, where the disk is full."""
    try:
        full = os.statvfs(path.parent).f_bavail == 0
    except OSError:
        full = False
    if full:
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))
    return OSError(errno.EIO, f"cannot write {path.name} ({str(exc).splitlines()[0][:120]})", str(path))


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
# array's bytes out of band (a length, then the bytes), then the HMAC-SHA256 of everything
# before it. torch.save builds the whole pickle in memory first: for SuperMarioBros' two
# 750 MiB replays that took 6.8 GiB of RSS on top of the run (benchmarks/resume_point.py); out
# of band, the arrays are written from where they are.
RESUME_MAGIC = b"novelty-pursuit resume state, pickle 5 with out-of-band buffers, HMAC-SHA256\n"
KEY_ENV, TRUST_ENV = "NOVELTY_PURSUIT_KEY", "NOVELTY_PURSUIT_TRUST_RESUME"


def key_path() -> Path:
    """Where this user's signing key lives: ``$NOVELTY_PURSUIT_KEY``, else under the config home."""
    if os.environ.get(KEY_ENV):
        return Path(os.environ[KEY_ENV])
    return Path(os.environ.get("XDG_CONFIG_HOME") or Path.home() / ".config") / "novelty-pursuit" / "resume.key"


def signing_key() -> bytes:
    """This user's key (32 random bytes, readable by the user alone), created on first use."""
    path = key_path()
    try:
        if not path.exists():
            path.parent.mkdir(parents=True, exist_ok=True, mode=0o700)
            # written whole under another name, then linked into place (which fails if another
            # run made it first): no run ever reads a key that is still being written
            tmp = path.with_name(f"{path.name}.{os.getpid()}.{secrets.token_hex(4)}.tmp")
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            try:
                with os.fdopen(fd, "wb") as f:
                    f.write(secrets.token_bytes(32))
                    f.flush()
                    os.fsync(f.fileno())
                try:
                    os.link(tmp, path)
                except FileExistsError:  # another run made it first: its key is the key
                    pass
            finally:
                tmp.unlink(missing_ok=True)
        mode = path.stat().st_mode
        if mode & 0o077:  # as ssh refuses a private key that others can read: they could sign resume points
            raise NoveltyPursuitError(f"the key that signs resume points, {path}, can be read or written by others "
                                      f"(mode {stat.S_IMODE(mode):03o}); make it yours alone: chmod 600 {path}")
        key = path.read_bytes()
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot read or create the key that signs resume points, {path}: "
                                  f"{exc.strerror or exc} (set {KEY_ENV} to a file of your own)") from None
    if len(key) < 32:
        raise NoveltyPursuitError(f"the key that signs resume points, {path}, is shorter than 32 bytes")
    return key


def save_resume_state(path: Path, state) -> None:
    """A run's whole state, pickled (``train --resume``); written atomically like a checkpoint.
    The torch random stream is stored with it (``state.torch_rng``)."""
    state.torch_rng = torch.get_rng_state()
    tmp = path.with_suffix(path.suffix + ".tmp")
    buffers: list[pickle.PickleBuffer] = []
    mac = hmac.new(signing_key(), digestmod=hashlib.sha256)
    try:
        head = pickle.dumps({"format": RESUME_FORMAT, "version": __version__, "state": state}, protocol=5,
                            buffer_callback=buffers.append)
        with open(tmp, "wb") as f:
            def write(data) -> None:
                mac.update(data)
                f.write(data)

            write(RESUME_MAGIC + struct.pack("<Q", len(head)))
            write(head)
            write(struct.pack("<Q", len(buffers)))
            for buffer in buffers:
                raw = buffer.raw()
                write(struct.pack("<Q", raw.nbytes))
                write(raw)
            f.write(mac.digest())
    except BaseException:  # Ctrl-C mid-write: keep the previous state, leave no half file
        tmp.unlink(missing_ok=True)
        raise
    os.replace(tmp, path)


class _Unsigned(Exception):
    """A resume file that is not signed by this user's key (nothing of it was unpickled)."""


def _read_resume_file(path: Path) -> dict:
    """The saved dict, unpickled only once its signature checks out (``_Unsigned`` else)."""
    mac = hmac.new(signing_key(), digestmod=hashlib.sha256)
    with open(path, "rb") as f:
        def read(size: int) -> bytes:
            data = f.read(size)
            if len(data) != size:
                raise EOFError("truncated")
            mac.update(data)
            return data

        magic = f.read(len(RESUME_MAGIC))
        if magic != RESUME_MAGIC:
            raise _Unsigned("not a signed resume point")
        mac.update(magic)
        head = read(struct.unpack("<Q", read(8))[0])
        buffers = []
        for _ in range(struct.unpack("<Q", read(8))[0]):
            size = struct.unpack("<Q", read(8))[0]
            buffer = bytearray(size)  # writable: the arrays go on being written after the resume
            if f.readinto(buffer) != size:
                raise EOFError("truncated")
            mac.update(buffer)
            buffers.append(buffer)
        tag = f.read(mac.digest_size)
        if len(tag) != mac.digest_size or f.read(1):
            raise EOFError("truncated or extended")
        if not hmac.compare_digest(tag, mac.digest()) and os.environ.get(TRUST_ENV) != "1":
            raise _Unsigned("signed under another key")
        return pickle.loads(head, buffers=buffers)


def load_resume_state(path: Path, kind: type):
    """The state ``save_resume_state`` wrote, if it is a ``kind`` of this version, signed with
    this user's key (verified before anything is unpickled: unpickling can run code)."""
    try:
        saved = _read_resume_file(path)
    except _Unsigned as why:
        raise NoveltyPursuitError(
            f"resume state {path} is {why}: a resume point is a pickle, which can run code when loaded, so only "
            f"those signed by this user's key ({key_path()}) load; start the run again with --force, or, if you "
            f"trust the folder, resume with {TRUST_ENV}=1") from None
    except NoveltyPursuitError:
        raise
    except (AttributeError, ModuleNotFoundError):  # signed by this user, of classes since moved or renamed
        raise NoveltyPursuitError(f"resume state {path} was written by another version of novelty-pursuit, whose run "
                                  f"state this one cannot read; start the run again with --force") from None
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
