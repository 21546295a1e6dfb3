"""Every setting's check in one place.

Each numeric field of a config dataclass declares its range in its metadata (``number``),
each choice field its choices (``choice``); ``check`` tests them all. A new option is
therefore validated by declaring it, and a test refuses a numeric field without a range.
Numbers must be finite, integers where the field is an ``int``, and inside their range.
"""

from __future__ import annotations

import dataclasses
import math
import typing

from novelty_pursuit.errors import NoveltyPursuitError

SEED_MAX = 2**32 - 1  # NumPy's legacy seeds and torch.manual_seed both take this range
STEPS_MAX = 10**12  # ~a year at 30K steps/s; beyond it a number is a typo, not a budget


def number(help: str, lo: float | None = None, hi: float | None = None, *, lo_open: bool = False,
           hi_open: bool = False, **extra) -> dict:
    """Field metadata: ``help`` and the range [lo, hi] (``lo_open``/``hi_open`` exclude an end)."""
    return {"help": help, "range": (lo, hi, lo_open, hi_open), **extra}


def choice(help: str, choices: tuple[str, ...], **extra) -> dict:
    return {"help": help, "choices": tuple(choices), **extra}


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def _show(value) -> str:
    return str(value) if isinstance(value, int) else f"{value:g}"


def describe_range(lo, hi, lo_open=False, hi_open=False) -> str:
    if lo is not None and hi is None:
        if lo == 0:
            return "positive" if lo_open else "non-negative"
        return f"{'>' if lo_open else '>='} {_show(lo)}"
    if lo is None and hi is not None:
        return f"{'<' if hi_open else '<='} {_show(hi)}"
    if lo is None:
        return "finite"
    return f"in {'(' if lo_open else '['}{_show(lo)}, {_show(hi)}{')' if hi_open else ']'}"


def option_name(config, name: str) -> str:
    """How the command line sets field ``name`` of ``config``: ``--NAME``, or ``--hyperparams
    NAME`` for a learner's (the configs that declare ``HYPERPARAMS``)."""
    return f"--hyperparams {name}" if getattr(config, "HYPERPARAMS", False) else flag(name)


def check_number(name: str, value, lo=None, hi=None, lo_open=False, hi_open=False, integer=False,
                 option: str | None = None) -> None:
    """One value: a finite number (an integer if ``integer``) inside the range, else a one-line
    error naming ``option`` (default ``--NAME``)."""
    option = option or flag(name)
    what = "an integer" if integer else "a number"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise NoveltyPursuitError(f"{option} must be {what}, got {value!r}")
    if integer and not (isinstance(value, int) or float(value).is_integer()):
        raise NoveltyPursuitError(f"{option} must be an integer, got {value}")
    if not math.isfinite(value):
        raise NoveltyPursuitError(f"{option} must be a finite number, got {value}")
    low_ok = lo is None or (value > lo if lo_open else value >= lo)
    high_ok = hi is None or (value < hi if hi_open else value <= hi)
    if not (low_ok and high_ok):
        raise NoveltyPursuitError(f"{option} must be {describe_range(lo, hi, lo_open, hi_open)}, got {_show(value)}")


def numeric_fields(cls) -> list[tuple[dataclasses.Field, type]]:
    """The ``int`` and ``float`` fields of a dataclass (optional ones included), with their type."""
    hints = typing.get_type_hints(cls)
    out = []
    for f in dataclasses.fields(cls):
        base = next((t for t in typing.get_args(hints[f.name]) if t is not type(None)), hints[f.name])
        if base in (int, float):
            out.append((f, base))
    return out


def check(config) -> None:
    """The declared checks of every field of ``config`` (nested dataclasses check themselves);
    errors name the command-line option (``option_name``)."""
    for f in dataclasses.fields(config):
        value = getattr(config, f.name)
        if "choices" in f.metadata and value not in f.metadata["choices"]:
            raise NoveltyPursuitError(f"unknown {f.name.replace('_', ' ')} {value!r}; known: "
                                      f"{', '.join(f.metadata['choices'])}")
        if "check" in f.metadata:  # a field's own check (run_record.check_device)
            f.metadata["check"](value)
    for f, kind in numeric_fields(type(config)):
        value = getattr(config, f.name)
        if value is None:  # an optional field left to its default rule
            continue
        if "range" not in f.metadata:
            raise TypeError(f"{type(config).__name__}.{f.name} declares no range (options.number)")
        check_number(f.name, value, *f.metadata["range"], integer=kind is int, option=option_name(config, f.name))


def field_values(cls, items) -> dict:
    """``NAME=VALUE`` strings (``--hyperparams``, a benchmark's ``--ddpg FIELD=VALUE``) as values of
    ``cls``'s fields, each read as its field's type; an unknown name raises KeyError, a bad value
    ValueError."""
    hints = typing.get_type_hints(cls)
    values = {}
    for item in items:
        name, _, text = item.partition("=")
        base = next((t for t in typing.get_args(hints[name]) if t is not type(None)), hints[name])
        if base is bool:
            if text.lower() not in ("true", "false"):
                raise ValueError(f"{name}={text}: true or false")
            values[name] = text.lower() == "true"
        else:
            values[name] = base(text)
    return values
