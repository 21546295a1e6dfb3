"""The command line's options: one ``--option`` per field of the library's config dataclasses
(their help, type, default and range), grouped by the part of the method they set."""

from __future__ import annotations

import argparse
import dataclasses
import typing

from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig, TrainConfig
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.goal_config import PI_E_LEARNERS
from novelty_pursuit.run.run_record import DEVICE_HELP
from novelty_pursuit.options import flag
from novelty_pursuit.registry import DEFAULT_BIN_SIZE, VECTOR_ENVS
from novelty_pursuit.grids.targets import TARGETS


FORCE_HELP = ("write into a folder that holds other files, and replace finished runs of other settings "
              "(only reproduce's own files are replaced)")
# an env that a file names is made without --env unless it names a module to import (gym:MODULE:ID)
TRUST_HELP = ("the env that {what} names, given to run it where it names a module to import (gym:MODULE:ID, "
              "minigrid:MODULE:ID: gymnasium imports MODULE, running its code); must be the same name")


class Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (argparse prints the usage block too)."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def add_dataclass_options(group, cls) -> None:
    """One ``--option`` per field of ``cls`` (its parts aside): the field's help text, type and
    default. A goal env's own settings are options of their own group (``goal_env``), and a field
    that another option sets (``--goal-reward``: ``pi_g_shaping``) is none."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if any(dataclasses.is_dataclass(t) for t in (typing.get_args(hints[f.name]) or (hints[f.name],))) \
                or "acer" not in f.metadata.get("runs", ("acer",)) or f.metadata.get("option") is False:
            continue
        name = flag(f.name)
        kind = hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        shown = f.metadata.get("shown", default)  # a default the env decides (None in the field): what it is
        help_text = f"{f.metadata.get('help', '')} (default: {shown})".replace("%", "%%")  # argparse formats help
        if kind is bool:
            group.add_argument(name, action=argparse.BooleanOptionalAction, default=default, help=help_text)
        else:
            base = next((t for t in typing.get_args(kind) if t is not type(None)), kind)
            group.add_argument(name, type=base, default=default, help=help_text, metavar=base.__name__.upper())




HYPERPARAMS_HELP = ("the learner's hyperparameters, NAME=VALUE each (several after one --hyperparams): ACER's on the "
                    "mazes, MiniGrid and SuperMarioBros, DDPG's on the goal envs, e.g. num_envs=8 entropy_coef=0.01; "
                    "every name with its default and citation: 'novelty-pursuit hyperparams'")


def add_hyperparams(group) -> None:
    group.add_argument("--hyperparams", nargs="+", action="extend", default=[], metavar="NAME=VALUE",
                       help=HYPERPARAMS_HELP)


def learner_of(args: argparse.Namespace) -> type:
    """Whose hyperparameters a command's run takes: its kind's learner part (``run/kinds.py``;
    a discrete env's where the env is unknown, whose config then refuses it); ``reproduce``
    sets ACER's alone (Table 3's, in every run of a target on the mazes)."""
    from novelty_pursuit.run.kinds import run_kind

    if args.command == "reproduce":
        return run_kind("train", None).learner
    return run_kind(args.command, getattr(args, "env", None)).learner


def read_hyperparams(args: argparse.Namespace) -> None:
    """``--hyperparams NAME=VALUE``: each value, read as its field's type, set where the options
    of the learner's fields used to land (``NAME`` for ACER, ``ddpg_NAME`` for DDPG) and counted
    as given, so that presets, named rows and the refusals treat it as any option."""
    items = getattr(args, "hyperparams", None)
    if not items:
        return
    from novelty_pursuit.options import field_values

    cls = learner_of(args)
    learner = cls.__name__.removesuffix("Config")
    names = [f.name for f in dataclasses.fields(cls)]
    for item in items:
        name, equals, text = item.partition("=")
        if not equals or name not in names:
            raise NoveltyPursuitError(
                f"--hyperparams {item}: NAME=VALUE with NAME one of {learner}'s hyperparameters "
                f"({', '.join(names)}; 'novelty-pursuit hyperparams' lists them)")
        try:
            value = field_values(cls, [f"{name}={text}"])[name]
        except ValueError as exc:
            kind = typing.get_type_hints(cls)[name]
            kind = next((t for t in typing.get_args(kind) if t is not type(None)), kind)
            what = {bool: "true or false", int: "an integer", float: "a number"}.get(kind, "a value")
            raise NoveltyPursuitError(f"--hyperparams {item}: {name} takes {what}") from None
        dest = getattr(cls, "FLAG_PREFIX", "") + name
        setattr(args, dest, value)
        args.given.add(dest)
    args.given.discard("hyperparams")


def hyperparams_table() -> str:
    """Every learner hyperparameter with its default and citation: the ``hyperparams`` command."""
    from novelty_pursuit.registry import KINDS, env_preset
    from novelty_pursuit.run.kinds import RUN_KINDS, learners

    lines = []
    for cls in learners():
        trains = {learner for k in RUN_KINDS if k.learner is cls for learner in k.learners}
        envs = ", ".join(dict.fromkeys(e.name for e in KINDS if e.trains in trains))
        lines.append(f"{cls.__name__.removesuffix('Config')} (on a {envs}): --hyperparams NAME=VALUE")
        for f in dataclasses.fields(cls):
            default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
            lines.append(f"  {f.name} = {default}: {f.metadata.get('help', '')}")
        mario = env_preset("mario-1-1").get("learner") if "acer" in trains else None
        if mario:
            lines.append("  on SuperMarioBros, Table 3's Mario column where not set: "
                         + ", ".join(f"{k}={v}" for k, v in mario.items()))
        lines.append("")
    return "\n".join(lines).rstrip() + "\n"


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """The command line's options, with ``given``: the names of those it gives, whatever their
    value, so that an option given at its default (``--num-envs 4``, ``--no-overlap``) still
    overrides an env's preset. They are what a second parse keeps when every default is
    suppressed."""
    parser = build_parser()
    args = parser.parse_args(argv)
    parsers = [parser]  # the same parser again, every default suppressed
    while parsers:
        current = parsers.pop()
        current._defaults.clear()  # set_defaults' own (rows) are no options
        for action in current._actions:
            action.default = argparse.SUPPRESS
            if isinstance(action, argparse._SubParsersAction):
                parsers += list(action.choices.values())
    args.given = set(vars(parser.parse_args(argv)))
    read_hyperparams(args)
    return args


def json_object(text: str) -> dict:
    """``--env-kwargs``' value: a JSON object (argparse turns the error into one line)."""
    import json

    try:
        value = json.loads(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"a JSON object of keyword arguments, got {text}")
    return value


def add_env_kwargs(group) -> None:
    from novelty_pursuit.config import ENV_KWARGS_HELP

    group.add_argument("--env-kwargs", type=json_object, default={}, metavar="JSON",
                       help=f"goal envs (gym:ID): {ENV_KWARGS_HELP}, e.g. "
                            "'{\"continuing_task\": false}' (default: none)".replace("%", "%%"))




PI_E_LEARNER_HELP = ("fetch-reach-spheres only: pi_e's learner (and vanilla's and bonus's), 'paper' (A.5's "
                     "DDPG, the default) or 'td3-nstep' (ours: TD3's changes, targets moved every gradient step, "
                     "Q(s') capped by the spheres s' has left and 3-step returns); docs/methods.md")


def add_grid_options(parser) -> None:
    """Where a grid (``reproduce``, ``sweep``) runs: ``grid_ray.BACKENDS``."""
    from novelty_pursuit.grids.grid_ray import BACKENDS

    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="run the grid in local worker processes (default) or as Ray tasks (the ray extra)")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: the Ray cluster to join (default: a local instance for the grid)")


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="novelty-pursuit", description="Efficient exploration by novelty-pursuit (Li & Chen).")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    train = commands.add_parser("train", help="train a policy and write its results",
                                description="Train a policy with ACER (Table 3 defaults) and write "
                                            "config.json, metrics.csv, TensorBoard events, checkpoints "
                                            "and learning_curve.png to --out.")
    run = train.add_argument_group("run")
    add_dataclass_options(run, TrainConfig)
    run.add_argument("--out", required=True, help="output folder (created; must be empty unless --force)")
    run.add_argument("--force", action="store_true", help="overwrite the results of an earlier run in --out")
    run.add_argument("--resume", action="store_true",
                     help="continue the interrupted run in --out from its last checkpoint, with its own settings")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_dataclass_options(train.add_argument_group("novelty-pursuit and bonus (A.5; docs/methods.md)"),
                           NoveltyPursuitConfig)
    add_hyperparams(run)
    train.add_argument("--pi-e-learner", choices=PI_E_LEARNERS, default=None, help=PI_E_LEARNER_HELP)
    add_env_kwargs(train)

    evaluate = commands.add_parser("evaluate", help="run a saved policy and print its mean return")
    evaluate.add_argument("--checkpoint", required=True, help="a .pt file from a run's checkpoints/ folder")
    evaluate.add_argument("--episodes", type=int, default=10, help="episodes to run (default: 10)")
    evaluate.add_argument("--seed", type=int, default=0, help="seed of the envs and action sampling (default: 0)")
    evaluate.add_argument("--greedy", action="store_true", help="take the most probable action instead of sampling")
    evaluate.add_argument("--env", default=None, help=TRUST_HELP.format(what="the checkpoint"))

    explore = commands.add_parser(
        "explore", help="run an exploration method and measure the entropy of visited states",
        description="Run one exploration method (Section 5.1) and report the entropy of the (x, y) "
                    "positions its exploring policy visits. With --out, writes config.json, summary.json, metrics.csv, "
                    "visits.csv and visits.png (Figure 7's heatmap).")
    run = explore.add_argument_group("run")
    add_dataclass_options(run, ExploreConfig)
    run.add_argument("--out", help="output folder (created; must be empty unless --force)")
    run.add_argument("--force", action="store_true", help="overwrite the results of an earlier run in --out")
    run.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    add_dataclass_options(explore.add_argument_group("novelty-pursuit (A.5; docs/methods.md)"),
                           NoveltyPursuitConfig)
    add_hyperparams(run)
    goal_env = explore.add_argument_group(
        "goal envs (--env gym:ID or fetch-reach-spheres; docs/methods.md): the queue's and RND's options above serve "
        "them too, RND scoring the achieved goal's coordinates unless --rnd-inputs position-onehot")
    # default None: given on a maze at all (its default value too), they are refused, not ignored
    goal_env.add_argument("--bin-size", type=float, default=None, metavar="FLOAT",
                          help="side of the voxels of achieved goals that key the queue and the entropy "
                               f"(default: {DEFAULT_BIN_SIZE})")
    goal_env.add_argument("--shaping-bin-size", type=float, default=None, metavar="FLOAT",
                          help="the voxels of pi_g's shaping: their side (default: the env's threshold)")
    add_env_kwargs(goal_env)

    reproduce = commands.add_parser("reproduce", help="reproduce a table or figure of the paper")
    targets = reproduce.add_subparsers(dest="target", required=True, metavar="TARGET")
    for t in TARGETS:
        target = targets.add_parser(t.name, help=t.help, description=t.description)
        target.set_defaults(rows=t.rows, target_spec=t)
        if t.name == "table2":
            target.add_argument("--levels", nargs="+", default=["1-1", "1-2", "1-3"],
                                help="levels (default: 1-1 1-2 1-3)")
        if t.env_help is not None:
            target.add_argument("--env", default="empty-room", help=t.env_help)
        target.add_argument("--seeds", type=int, default=t.seeds, help=t.seeds_help)
        target.add_argument("--steps", type=int, default=t.steps, help=t.steps_help)
        target.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
        target.add_argument("--out", default=f"runs/{t.name}", help=f"output folder (default: runs/{t.name})")
        if t.rows:
            target.add_argument("--methods", default=None, help=t.rows_help)
        target.add_argument("--no-progress", action="store_true", help="hide the progress bar")
        target.add_argument("--force", action="store_true", help=FORCE_HELP)
        add_grid_options(target)
        if t.device:
            target.add_argument("--device", default="cpu", help=f"every run's {DEVICE_HELP} (default: cpu)")
        if t.acer:
            add_hyperparams(target)
        if t.name == "fig4":
            target.add_argument("--pi-e-learner", choices=PI_E_LEARNERS, default=None, help=PI_E_LEARNER_HELP)
        if t.name == "table2":
            target.add_argument("--vector-env", choices=VECTOR_ENVS, default="sync",
                                help="where each run's 8 emulators step: in its process, or one worker process "
                                     "each (for a machine with cores to spare; the same numbers; default: sync)")
            target.add_argument("--overlap", action=argparse.BooleanOptionalAction, default=None,
                                help="collect each next rollout while the learners update (default: Mario's "
                                     "preset, on; docs/performance.md)")

    plot = commands.add_parser("plot", help="plot the evaluation curves of run folders, grouped by method")
    plot.add_argument("runs", nargs="+", metavar="DIR", help="folders written by 'novelty-pursuit train'")
    plot.add_argument("--out", default="curves.png", help="PNG to write, with a CSV beside it (default: curves.png)")
    plot.add_argument("--group-by", choices=("method", "goal_reward"), default="method",
                      help="what makes a curve (default: method)")
    plot.add_argument("--title", default="evaluation return", help="figure title")
    plot.add_argument("--force", action="store_true", help="overwrite an existing --out")

    commands.add_parser("envs", help="list the environments with their sizes and step limits")
    commands.add_parser("hyperparams", help="list the learners' hyperparameters (--hyperparams) with their defaults")
    sweep = commands.add_parser("sweep", help="run a grid of your own settings x seeds from a JSON file",
                                description="Run every variant of a sweep file (settings merged into a base, "
                                            "for several seeds) like reproduce's grids: finished runs in --out "
                                            "are reused; sweep.csv and sweep.md summarise each variant. The "
                                            "file's format is in docs/reproducing.md.")
    sweep.add_argument("file", help="the sweep's JSON file")
    sweep.add_argument("--out", required=True, help="output folder (runs/VARIANT/seed-S inside)")
    sweep.add_argument("--env", default=None, help=TRUST_HELP.format(what="the sweep file"))
    sweep.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    add_grid_options(sweep)
    sweep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    sweep.add_argument("--force", action="store_true", help=FORCE_HELP)
    sweep.add_argument("--yes", action="store_true", help="run a sweep of more than 1,000 runs (refused without)")
    report = commands.add_parser("report", help="gather reproduction folders into one Markdown and HTML report",
                                 description="Every table and figure that the given reproduction folders hold, "
                                             "beside the paper's numbers, with settings, seeds, budget, version "
                                             "and machine: DIR/report.md (images in DIR/images) and a "
                                             "self-contained DIR/report.html.")
    report.add_argument("folders", nargs="+", metavar="REPRO_DIR",
                        help="folders written by reproduce or sweep, or a folder of them (results/)")
    report.add_argument("--out", required=True, help="where report.md and report.html go")
    report.add_argument("--force", action="store_true", help="replace a report already in --out")
    return parser
