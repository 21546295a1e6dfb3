"""``sweep``: a grid of your own settings × seeds, run like ``reproduce``'s grids (local worker
processes or Ray tasks, finished runs reused, ``run_all``) and summarised per variant.

The grid is a JSON file::

    {"command": "explore",                      # or "train"
     "seeds": 3,
     "base": {"env": "four-rooms", "method": "novelty-pursuit", "steps": 100000},
     "variants": {"shaping": {},
                  "her": {"pursuit": {"goal_reward": "her"}},
                  "her-half": {"pursuit": {"goal_reward": "her", "her_relabel_prob": 0.5}}}}

Each variant's settings are ``base`` with the variant's entries merged in (nested sections
such as ``pursuit`` and ``learner`` key by key), in the field names of the env's config
(``ExploreConfig`` / ``TrainConfig`` on a discrete env, ``goal_config``'s on a goal env: a run's
``config.json`` shows them); ``seed`` is set per run. A ``method`` may
be a named variant (``bonus-achieved-goal``: the bonus on the achieved goal), which brings its
settings. Runs go to
``OUT/runs/VARIANT/seed-S``; ``sweep.csv`` and ``sweep.md`` hold per variant the mean and
standard deviation over seeds of the entropy (explore), pi_e's final return (train) or the
test success (train's DDPG + HER on a goal env's own goals).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from novelty_pursuit.variants import variant_method, with_variant
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.options import check_number
from novelty_pursuit.grids.grid import run_all, run_explore, run_train
from novelty_pursuit.registry import check_stored_env, env_kind
from novelty_pursuit.grids.tables import write_rows_csv
from novelty_pursuit.run.kinds import COMMANDS, RunKind, run_kind

from novelty_pursuit.run.run_dir import write_atomically

RUNNERS = {"explore": run_explore, "train": run_train}  # a grid's worker function per command


MEASURE_LABELS = {"entropy": "entropy", "final_return": "pi_e's final return", "final_test_success": "test success"}


def _run_kind(command: str, settings: dict) -> RunKind:
    """What a sweep's run of ``settings`` is on its env (the discrete config's default env if
    none); an unknown env is a one-line error."""
    env = settings.get("env", run_kind(command, None).config().env)
    if isinstance(env, str):
        env_kind(env)
    return run_kind(command, env)


def _merge(base: dict, changes: dict) -> dict:
    merged = dict(base)
    for key, value in changes.items():
        merged[key] = _merge(base[key], value) if isinstance(value, dict) and isinstance(base.get(key), dict) else value
    return merged


CONFIRM_ABOVE = 1000  # a sweep of more runs than this needs --yes (it is started only on purpose)
NAME_MAX = 100  # characters of a variant name: a folder's name, and a cell of sweep.md


def _no_duplicates(pairs: list) -> dict:
    keys = [k for k, _ in pairs]
    twice = sorted({k for k in keys if keys.count(k) > 1})
    if twice:
        raise ValueError(f"the key {twice[0]!r} appears twice in one object")
    return dict(pairs)


def _bad_name(name: str) -> str | None:
    """Why a variant name cannot be a run folder's name and a table cell, or None."""
    if not name or name.startswith("."):
        return "empty or starting with '.'"
    if len(name) > NAME_MAX:
        return f"longer than {NAME_MAX} characters"
    if any(c in name for c in '/\\|') or not name.isprintable():
        return "holding '/', '\\', '|' or a control character"
    return None


def load_sweep(path: str | Path, yes: bool = False, trusted_env: str | None = None) -> tuple[tuple, dict]:
    """The sweep's kind of run (``run/kinds.py``) and its configs
    {(variant, seed): config}; one-line errors.
    A sweep of more than ``CONFIRM_ABOVE`` runs needs ``yes``; an env that names a module to
    import, ``trusted_env`` (``registry.check_stored_env``)."""
    path = Path(path)
    try:
        spec = json.loads(path.read_text(), object_pairs_hook=_no_duplicates)
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot read sweep file {path}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise NoveltyPursuitError(f"sweep file {path} is not valid JSON ({exc})") from None
    if not isinstance(spec, dict):
        raise NoveltyPursuitError(f"sweep file {path} must hold a JSON object")
    unknown = set(spec) - {"command", "seeds", "base", "variants"}
    if unknown:
        raise NoveltyPursuitError(f"sweep file {path}: unknown key(s) {', '.join(sorted(unknown))}; "
                                  "known: command, seeds, base, variants")
    command = spec.get("command", "explore")
    if command not in COMMANDS:
        raise NoveltyPursuitError(f"sweep file {path}: command must be one of {', '.join(COMMANDS)}, got {command!r}")
    seeds = spec.get("seeds", 1)
    check_number("seeds", seeds, 1, 1000, integer=True)
    base, variants = spec.get("base", {}), spec.get("variants", {"base": {}})
    if not isinstance(base, dict) or not isinstance(variants, dict) or not variants \
            or not all(isinstance(v, dict) for v in variants.values()):
        raise NoveltyPursuitError(f"sweep file {path}: base must be an object and variants an object of objects")
    bad = [(name, why) for name in variants if (why := _bad_name(name))]
    if bad:
        raise NoveltyPursuitError(f"sweep file {path}: variant names become folders and table cells; "
                                  f"{bad[0][0][:40]!r} is {bad[0][1]}")
    runs = len(variants) * seeds
    if runs > CONFIRM_ABOVE and not yes:
        raise NoveltyPursuitError(f"sweep file {path} asks for {runs:,} runs ({len(variants):,} variants x {seeds} "
                                  f"seeds); pass --yes to run more than {CONFIRM_ABOVE:,}")
    configs = {}
    kinds = set()
    for name, changes in variants.items():
        check_stored_env(_merge(base, changes).get("env"), trusted_env, f"sweep file {path}, variant {name!r},",
                         must_equal=False)
        try:
            kind = _run_kind(command, _merge(base, changes))
        except NoveltyPursuitError as exc:  # an unknown env
            raise NoveltyPursuitError(f"sweep file {path}, variant {name!r}: {exc}") from None
        kinds.add(kind)
        config_type = kind.config
        merged = _merge(base, changes)
        defaults = config_type(env=merged["env"]) if "env" in merged else config_type()  # the env's parts
        settings = _merge(_merge(defaults.to_dict(), base), changes)
        label = settings.get("method")  # a method, or a named variant (NAMED_VARIANTS): its method and settings
        for seed in range(seeds):
            try:
                if "method" in settings:  # DDPG + HER on an env's own goals has no method to vary
                    config = with_variant(config_type.from_dict({**settings, "seed": seed,
                                                                 "method": variant_method(label)}), label)
                else:
                    config = config_type.from_dict({**settings, "seed": seed})
                config.validate()
            except NoveltyPursuitError as exc:
                raise NoveltyPursuitError(f"sweep file {path}, variant {name!r}: {exc}") from None
            except (TypeError, ValueError, AttributeError) as exc:  # a setting of the wrong kind, e.g. a list
                raise NoveltyPursuitError(f"sweep file {path}, variant {name!r}: its settings do not fit the "
                                          f"{command} config ({type(exc).__name__}: {exc})") from None
            configs[(name, seed)] = config
    if len(kinds) > 1:  # one kind: the same runs, measured alike
        raise NoveltyPursuitError(f"sweep file {path}: its variants are runs of different kinds (envs of another "
                                  "kind); one sweep compares one kind of run")
    return kinds.pop(), configs


def run_sweep(path: str | Path, out_dir: str | Path, workers: int | None = None, progress: bool = True,
              force: bool = False, backend: str = "local", address: str | None = None, yes: bool = False,
              trusted_env: str | None = None) -> list[dict]:
    kind, configs = load_sweep(path, yes, trusted_env)
    runner, measure = RUNNERS[kind.command], kind.measure
    out = Path(out_dir)
    summaries = run_all(out, configs, runner, workers, progress, "sweep", force=force, backend=backend,
                        address=address)
    rows = []
    for name in dict.fromkeys(key[0] for key in configs):
        values = np.array([summaries[key][measure] for key in sorted(configs) if key[0] == name], float)
        rows.append({"variant": name, "seeds": len(values), f"{measure}_mean": float(values.mean()),
                     f"{measure}_std": float(values.std()), "per_seed": " ".join(f"{v:.4f}" for v in values)})
    write_rows_csv(rows, out / "sweep.csv")
    write_atomically(out / "sweep.md", format_sweep(rows) + "\n")
    return rows


def format_sweep(rows: list[dict]) -> str:
    measure = next(key[:-len("_mean")] for key in rows[0] if key.endswith("_mean"))
    label = MEASURE_LABELS.get(measure, measure)
    lines = [f"| variant | seeds | {label}, mean ± std over seeds | per seed |", "|---|---|---|---|"]
    lines += [f"| {r['variant']} | {r['seeds']} | {r[f'{measure}_mean']:.3f} ± {r[f'{measure}_std']:.3f} | "
              f"{r['per_seed']} |" for r in rows]
    return "\n".join(lines)
