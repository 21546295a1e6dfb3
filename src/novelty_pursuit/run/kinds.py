"""Every kind of run, one entry each: the command, the learners of the envs it runs on
(``registry.EnvKind.trains``), its config, its run state (``loop.RunState``, run by the one
driver, ``driver.py``) and what a sweep reports of it (a field of the run's ``summary.json``).
``train``, ``explore``, the grids, ``sweep`` and the command line read this table; which options a run reads follows from its config's fields
(``read_settings``).

What runs it is named as ``module:attribute`` and imported when asked, since those modules
import the configs this table holds (as ``registry.KINDS`` names each env's adapter).
"""

from __future__ import annotations

import dataclasses
import importlib
import typing
from dataclasses import dataclass

from novelty_pursuit.config import ExploreConfig, TrainConfig, trains
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.learners.ddpg import DDPGConfig


@dataclass(frozen=True)
class RunKind:
    command: str  # "explore" or "train"
    learners: tuple[str, ...]  # the EnvKind.trains of the envs it runs on: "acer", "ddpg", "her"
    config: type  # its command's one config dataclass
    learner: type  # its config's learner part: the hyperparameters --hyperparams sets
    runs: str  # "module:attribute" of its run state
    measure: str  # what a sweep reports of it, a field of that file
    what: str  # what such a run is, for a refusal of an option it does not read ({env}: the env)

    def runner(self):
        module, attribute = self.runs.split(":")
        return getattr(importlib.import_module(module), attribute)


_GOAL_ENVS = "continuous goal envs (--env gym:ID, fetch-reach-spheres)"
RUN_KINDS = (
    RunKind("explore", ("acer",), ExploreConfig, ACERConfig, "novelty_pursuit.run.exploration:DiscreteExploration",
            "entropy",
            f"on {{env}} the methods act with ACER (Table 3); --bin-size, --shaping-bin-size and --env-kwargs apply "
            f"to {_GOAL_ENVS}"),
    RunKind("explore", ("ddpg", "her"), ExploreConfig, DDPGConfig,
            "novelty_pursuit.run.goal_exploration:GoalExploration",
            "entropy",
            "on {env} pi_g is DDPG + HER and episodes are the env's own; it takes DDPG's hyperparameters, the "
            "queue's and RND's options"),
    RunKind("train", ("acer",), TrainConfig, ACERConfig, "novelty_pursuit.run.acer_training:ACERRun",
            "final_return", f"on {{env}} every method learns with ACER (Table 3); DDPG options apply to {_GOAL_ENVS}"),
    RunKind("train", ("ddpg",), TrainConfig, DDPGConfig, "novelty_pursuit.run.goal_env_training:GoalRun",
            "final_return", "on {env} every method learns with DDPG (A.5); it takes DDPG's hyperparameters, the "
            "queue's, RND's and the bonus's options"),
    RunKind("train", ("her",), TrainConfig, DDPGConfig, "novelty_pursuit.run.her_training:HERRun",
            "final_test_success", "on {env} train runs DDPG + HER on the env's own goals (its one method, "
            "ddpg+her), keeps no resume point and takes DDPG's hyperparameters only"),
)
COMMANDS = tuple(dict.fromkeys(k.command for k in RUN_KINDS))


def run_kind(command: str, env) -> RunKind:
    """The kind of a ``command``'s run on ``env``: by what its env's kind trains with (a name no
    kind claims is read as a discrete env's, whose config then refuses it in one line)."""
    learner = trains(env)
    return next(k for k in RUN_KINDS if k.command == command and learner in k.learners)


def kind_of_config(config, command: str | None = None) -> RunKind:
    """The kind of run a config is: its command's (``command`` where a config's type serves two),
    on its env."""
    commands = [k.command for k in RUN_KINDS if type(config) is k.config and command in (None, k.command)]
    if not commands:
        known = ", ".join(dict.fromkeys(k.config.__name__ for k in RUN_KINDS if command in (None, k.command)))
        raise NoveltyPursuitError(f"{command or 'a run'} takes a {known}, not a {type(config).__name__}")
    return run_kind(commands[0], config.env)


def learners() -> tuple[type, ...]:
    """Every learner part of the table's kinds, in the table's order."""
    return tuple(dict.fromkeys(k.learner for k in RUN_KINDS))


def read_settings(kind: RunKind) -> set[str]:
    """The settings a run of ``kind`` reads, by the names the command line holds them under:
    its config's fields (but those whose ``runs`` are other learners': a goal env's voxels on a
    maze), and those of its parts (the kind's learner's under its ``FLAG_PREFIX``; of a part
    whose field declares ``reads``, those alone, per learner where it maps them)."""
    names = set()
    hints = typing.get_type_hints(kind.config)
    for f in dataclasses.fields(kind.config):
        runs = f.metadata.get("runs")
        if runs is not None and not set(runs) & set(kind.learners):
            continue
        part = kind.learner if f.name == "learner" else kind.config.part_type(hints[f.name], {})
        if part is None:
            names.add(f.name)
            continue
        prefix = getattr(part, "FLAG_PREFIX", "")
        wanted = f.metadata.get("reads")
        if isinstance(wanted, dict):
            wanted = next((wanted[learner] for learner in kind.learners if learner in wanted), None)
        names |= {prefix + p.name for p in dataclasses.fields(part) if wanted is None or p.name in wanted}
    return names
