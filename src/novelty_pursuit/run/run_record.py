"""How a run's settings are written into its folder and checkpoints and read back, and the
settings every kind of run's config begins with (``RunConfig``: env, budget, seed, threads,
device), each family giving its own env's and budget's default."""

from __future__ import annotations

import dataclasses
import json
import typing
from dataclasses import dataclass, field

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.options import SEED_MAX, check, number
from novelty_pursuit.version import __version__


class RunRecord:
    """How a run's settings are written into its folder and checkpoints and read back: the
    settings and the version that ran them (``reproduce`` reuses only its own), nested
    settings (ACER's, DDPG's, ...) rebuilt from their own dicts."""

    def to_dict(self) -> dict:
        return {**dataclasses.asdict(self), "version": __version__}

    @classmethod
    def from_dict(cls, data: dict):
        """The config ``to_dict`` wrote (the version it names is not a setting)."""
        data = {k: v for k, v in data.items() if k != "version"}
        hints = typing.get_type_hints(cls)
        try:
            nested = {}
            for f in dataclasses.fields(cls):
                part = cls.part_type(hints[f.name], data)
                if part is not None and data.get(f.name) is not None:  # None: a part the run has not
                    nested[f.name] = part(**data[f.name])
            return cls(**{**data, **nested})
        except TypeError as exc:
            raise NoveltyPursuitError(f"config does not match this version of novelty-pursuit: {exc}") from None

    @classmethod
    def part_type(cls, hint, data: dict) -> type | None:
        """The dataclass a part of type ``hint`` is read as (None: no part); of a part that may be
        one of several (the learner), the one the config's env takes (``learner_type``)."""
        options = [t for t in (typing.get_args(hint) or (hint,)) if dataclasses.is_dataclass(t)]
        if len(options) > 1:
            return cls.learner_type(str(data.get("env", "")))
        return options[0] if options else None


DEVICE_HELP = ("torch device of the networks: cpu (the default), or cuda or cuda:N where this machine has one; "
               "same-seed and resume bit-identity are promised on cpu (docs/performance.md)")


def device_field():
    return field(default="cpu", metadata={"help": DEVICE_HELP, "check": check_device})


def check_device(name: str) -> None:
    """``--device``: a torch device this machine has (nothing needs one but the CPU)."""
    import torch

    try:
        device = torch.device(name)
    except (RuntimeError, TypeError):
        raise NoveltyPursuitError(f"--device {name!r} is not a torch device: cpu, cuda or cuda:N") from None
    if device.type not in ("cpu", "cuda"):
        raise NoveltyPursuitError(f"--device {name!r}: cpu, cuda or cuda:N")
    if device.type == "cuda" and not torch.cuda.is_available():
        raise NoveltyPursuitError(f"--device {name}: this machine's torch {torch.__version__} sees no CUDA device "
                                  "(--device cpu runs anywhere)")
    if device.type == "cuda" and (device.index or 0) >= torch.cuda.device_count():
        raise NoveltyPursuitError(f"--device {name}: this machine has {torch.cuda.device_count()} CUDA device(s)")


@dataclass
class RunConfig(RunRecord):
    """What every run's config holds first: the env, the budget, the seed, and where the networks
    compute. A family's config redeclares ``env`` and ``steps`` with its own default and help;
    its nested parts (``pursuit``, ``acer``, ``ddpg``) check themselves in ``validate``."""

    env: str = ""
    steps: int | None = None
    seed: int = field(default=0, metadata=number(
        "seed of the envs, networks, action sampling and replay", 0, SEED_MAX))
    torch_threads: int = field(default=1, metadata=number("PyTorch CPU threads (small nets run best on 1)", 1, 1024))
    device: str = device_field()

    def validate(self) -> None:
        check(self)
        for f in dataclasses.fields(self):
            part = getattr(self, f.name)
            if dataclasses.is_dataclass(part):
                part.validate()


def read_saved(config_type, saved: dict) -> dict:
    """A saved config as this version reads it: the settings added since it was written take
    the values its ``from_dict`` gives such a run (their defaults, or what the run had, e.g.
    ``pi_g_reward`` "her" before the setting existed); one this version cannot read, as written."""
    try:
        return json.loads(json.dumps(config_type.from_dict(saved).to_dict()))
    except (NoveltyPursuitError, TypeError, ValueError):
        return saved
