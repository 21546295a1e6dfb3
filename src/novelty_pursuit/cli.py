"""``novelty-pursuit``: a thin command line over the library.

Every subcommand parses its options into the library's config dataclasses and calls one
library function. Bad input ends in one line on stderr and exit status 2, never a traceback.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import sys
import time
import typing
from pathlib import Path

from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted
from novelty_pursuit.config import (DEVICE_HELP, FIG4_ROWS, TABLE1_ROWS, ACERConfig,
                                    DDPGConfig, ExploreConfig, NoveltyPursuitConfig, PI_E_LEARNERS, PI_G_DDPG,
                                    TrainConfig, check_pi_e_learner, check_spheres_in_goal, with_preset)
from novelty_pursuit.registry import (DEFAULT_BIN_SIZE, GOAL_ENV_NAMES, MARIO_NAMES, VECTOR_ENVS, env_kind,
                                      is_goal_env, is_mario)
from novelty_pursuit.options import flag


FORCE_HELP = ("write into a folder that holds other files, and replace finished runs of other settings "
              "(only reproduce's own files are replaced)")


class _Parser(argparse.ArgumentParser):
    """argparse, but a usage error is one line (argparse prints the usage block too)."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"{self.prog}: error: {message}\n")


def _add_dataclass_options(group, cls, skip: tuple[str, ...] = (), prefix: str = "",
                           defaults: dict | None = None) -> None:
    """One ``--option`` per field of ``cls``: the field's help text, type and default (or this
    command's, from ``defaults``); ``prefix`` keeps apart the fields of two configs that share
    names (``--ddpg-batch-size``)."""
    hints = typing.get_type_hints(cls)
    for f in dataclasses.fields(cls):
        if f.name in skip or dataclasses.is_dataclass(hints[f.name]):
            continue
        name = flag(prefix + f.name)
        kind = hints[f.name]
        default = f.default if f.default is not dataclasses.MISSING else f.default_factory()
        default = (defaults or {}).get(f.name, default)
        help_text = f"{f.metadata.get('help', '')} (default: {default})".replace("%", "%%")  # argparse formats help
        if kind is bool:
            group.add_argument(name, action=argparse.BooleanOptionalAction, default=default, help=help_text)
        else:
            base = next((t for t in typing.get_args(kind) if t is not type(None)), kind)
            group.add_argument(name, type=base, default=default, help=help_text, metavar=base.__name__.upper())


def _dataclass_from_args(cls, args: argparse.Namespace, prefix: str = ""):
    names = {f.name for f in dataclasses.fields(cls)}
    values = vars(args)
    return cls(**{name: values[prefix + name] for name in names if prefix + name in values})


def _nested_from_args(cls, args: argparse.Namespace):
    """An explore or train config from the options, its env's preset (``registry.env_preset``:
    Mario's Table 3 column) in every ACER and novelty-pursuit setting the user left alone."""
    config = _dataclass_from_args(cls, args)
    config.pursuit = _dataclass_from_args(NoveltyPursuitConfig, args)
    config.acer = _dataclass_from_args(ACERConfig, args)
    given = set()
    for part, kind in (("acer", ACERConfig), ("pursuit", NoveltyPursuitConfig)):
        changed = set(_changed(args, kind))
        given |= {f"{part}.{f.name}" for f in dataclasses.fields(kind) if flag(f.name) in changed}
    return with_preset(config, given)


def _changed(args: argparse.Namespace, cls, prefix: str = "") -> list[str]:
    """The options of ``cls`` given other values than their defaults."""
    return _changed_names(args, [prefix + f.name for f in dataclasses.fields(cls)])


def _changed_names(args: argparse.Namespace, names) -> list[str]:
    values = vars(args)
    return [flag(name) for name in names if name in values and values[name] != args.parser.get_default(name)]


def _maze_options_given(args: argparse.Namespace, allowed: tuple[str, ...] = ()) -> list[str]:
    """The maze methods' options (ACER's, novelty-pursuit's) given on a goal env, but ``allowed``."""
    return [f for f in _changed(args, ACERConfig) + _changed(args, NoveltyPursuitConfig) if f not in allowed]


def _json_object(text: str) -> dict:
    """``--env-kwargs``' value: a JSON object (argparse turns the error into one line)."""
    import json

    try:
        value = json.loads(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(f"not JSON ({exc})") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"a JSON object of keyword arguments, got {text}")
    return value


def _add_env_kwargs(group) -> None:
    from novelty_pursuit.config import ENV_KWARGS_HELP

    group.add_argument("--env-kwargs", type=_json_object, default={}, metavar="JSON",
                       help=f"goal envs (gym:ID): {ENV_KWARGS_HELP}, e.g. "
                            "'{\"continuing_task\": false}' (default: none)".replace("%", "%%"))


def _refuse_env_kwargs(args: argparse.Namespace) -> None:
    if args.env_kwargs:
        raise NoveltyPursuitError(f"--env-kwargs are a goal env's (--env gym:ID) constructor options; {args.env} "
                                  "takes the project's own options")


PI_E_LEARNER_HELP = ("fetch-reach-spheres only: pi_e's learner (and vanilla's and bonus's), 'paper' (A.5's DDPG, the "
                     "default) or 'td3' (TD3's changes and targets moved every gradient step; ours, docs/goal-envs.md)")
SPHERES_HELP = ("fetch-reach-spheres only: the achieved goal also holds the four sphere flags, so RND scores them "
                "and pi_g's goals name them (ours, not the paper's: docs/goal-envs.md)")


def _add_grid_options(parser) -> None:
    """Where a grid (``reproduce``, ``sweep``) runs: ``grid_ray.BACKENDS``."""
    from novelty_pursuit.grid_ray import BACKENDS

    parser.add_argument("--backend", choices=BACKENDS, default="local",
                        help="run the grid in local worker processes (default) or as Ray tasks (the ray extra)")
    parser.add_argument("--address", default=None,
                        help="with --backend ray: the Ray cluster to join (default: a local instance for the grid)")


def _build_parser() -> argparse.ArgumentParser:
    parser = _Parser(prog="novelty-pursuit", description="Efficient exploration by novelty-pursuit (Li & Chen).")
    commands = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    train = commands.add_parser("train", help="train a policy and write its results",
                                description="Train a policy with ACER (Table 3 defaults) and write "
                                            "config.json, metrics.csv, TensorBoard events, checkpoints "
                                            "and learning_curve.png to --out.")
    run = train.add_argument_group("run")
    _add_dataclass_options(run, TrainConfig)
    run.add_argument("--out", required=True, help="output folder (created; must be empty unless --force)")
    run.add_argument("--force", action="store_true", help="overwrite the results of an earlier run in --out")
    run.add_argument("--resume", action="store_true",
                     help="continue the interrupted run in --out from its last checkpoint, with its own settings")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    train.set_defaults(parser=train)
    _add_dataclass_options(train.add_argument_group("novelty-pursuit and bonus (A.5; docs/exploration.md)"),
                           NoveltyPursuitConfig)
    _add_dataclass_options(train.add_argument_group("ACER (Table 3; baselines' ACER where the paper is silent)"),
                           ACERConfig)
    _add_dataclass_options(train.add_argument_group("DDPG + HER, for --env gym:ID (A.5; baselines' HER where "
                                                    "the paper is silent)"), DDPGConfig, prefix=DDPGConfig.FLAG_PREFIX)
    train.add_argument("--spheres-in-goal", action="store_true", help=SPHERES_HELP)
    train.add_argument("--pi-e-learner", choices=PI_E_LEARNERS, default=None, help=PI_E_LEARNER_HELP)
    _add_env_kwargs(train)

    evaluate = commands.add_parser("evaluate", help="run a saved policy and print its mean return")
    evaluate.add_argument("--checkpoint", required=True, help="a .pt file from a run's checkpoints/ folder")
    evaluate.add_argument("--episodes", type=int, default=10, help="episodes to run (default: 10)")
    evaluate.add_argument("--seed", type=int, default=0, help="seed of the envs and action sampling (default: 0)")
    evaluate.add_argument("--greedy", action="store_true", help="take the most probable action instead of sampling")

    explore = commands.add_parser(
        "explore", help="run an exploration method and measure the entropy of visited states",
        description="Run one exploration method (Section 5.1) and report the entropy of the (x, y) "
                    "positions its exploring policy visits. With --out, writes config.json, result.json, "
                    "visits.csv and visits.png (Figure 7's heatmap).")
    run = explore.add_argument_group("run")
    _add_dataclass_options(run, ExploreConfig)
    run.add_argument("--out", help="output folder (created; must be empty unless --force)")
    run.add_argument("--force", action="store_true", help="overwrite the results of an earlier run in --out")
    run.add_argument("--json", action="store_true", help="print the result as one JSON object on stdout")
    run.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    _add_dataclass_options(explore.add_argument_group("novelty-pursuit (A.5; docs/exploration.md)"),
                           NoveltyPursuitConfig)
    _add_dataclass_options(explore.add_argument_group("ACER (Table 3)"), ACERConfig)
    explore.set_defaults(parser=explore)
    goal_env = explore.add_argument_group("goal envs (--env gym:ID or fetch-reach-spheres; docs/goal-envs.md)")
    # default None: given on a maze at all (its default value too), they are refused, not ignored
    goal_env.add_argument("--bin-size", type=float, default=None, metavar="FLOAT",
                          help="side of the voxels of achieved goals that key the queue and the entropy "
                               f"(default: {DEFAULT_BIN_SIZE})")
    from novelty_pursuit.goal_rewards import GOAL_ENV_SHAPINGS

    goal_env.add_argument("--pi-g-shaping", choices=GOAL_ENV_SHAPINGS, default=None,
                          help="pi_g's reward beside the env's goal reward: none (default, A.5), or experience: "
                               "Eq. 3's shaping over experienced paths between voxels (ours, for walls)")
    goal_env.add_argument("--shaping-bin-size", type=float, default=None, metavar="FLOAT",
                          help="with --pi-g-shaping experience: the voxels' side (default: the env's threshold)")
    goal_env.add_argument("--goal-rnd-inputs", choices=("position", "position-onehot"), default=None,
                          help="what RND scores on a goal env: the achieved goal's coordinates (default) or its "
                               "voxel, one one-hot vector per axis")
    # explore's only learner is pi_g, whose targets move after every gradient step (PI_G_DDPG)
    _add_dataclass_options(goal_env, DDPGConfig, prefix=DDPGConfig.FLAG_PREFIX, defaults=PI_G_DDPG)
    _add_env_kwargs(goal_env)

    reproduce = commands.add_parser("reproduce", help="reproduce a table or figure of the paper")
    targets = reproduce.add_subparsers(dest="target", required=True, metavar="TARGET")
    table1 = targets.add_parser(
        "table1", help="Table 1 (entropy of visited states) and Figure 7",
        description="Run the six exploration variants for several seeds in parallel processes, print "
                    "Table 1 beside the paper's numbers and write table1.csv, table1.md and figure7.png. "
                    "Finished runs in --out are reused.")
    table1.add_argument("--seeds", type=int, default=5, help="seeds per variant (default: 5, as the paper)")
    table1.add_argument("--steps", type=int, default=None, help="steps per run (default: Table 3's, 200K)")
    table1.add_argument("--env", default="empty-room", help="environment (default: empty-room, as the paper)")
    table1.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    table1.add_argument("--out", default="runs/table1", help="output folder (default: runs/table1)")
    table1.add_argument("--methods", default=",".join(TABLE1_ROWS),
                        help="comma-separated rows to run: the six variants of Section 5.1 and the named variant "
                             "bonus-achieved-goal (default: all seven)")
    table1.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    table1.add_argument("--force", action="store_true", help=FORCE_HELP)
    _add_dataclass_options(table1.add_argument_group("ACER of every run (Table 3)"), ACERConfig)

    fig7 = targets.add_parser(
        "fig7", help="Figure 7: the queue against the true exploration boundary, from random data",
        description="Run the random policy with RND and the queue alongside for several seeds, draw Figure 7 "
                    "and report how well the queue matches the true boundary (A.2): the share of the queue's k "
                    "most novel cells inside it, queued cells among the 10%% most visited, and the rank "
                    "correlation of RND error and visit count. Finished runs in --out are reused.")
    fig7.add_argument("--seeds", type=int, default=5, help="seeds (default: 5)")
    fig7.add_argument("--steps", type=int, default=100_000, help="random steps per run (default: 100000)")
    fig7.add_argument("--env", default="empty-room", help="environment (default: empty-room, as the paper)")
    fig7.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    fig7.add_argument("--out", default="runs/fig7", help="output folder (default: runs/fig7)")
    fig7.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    fig7.add_argument("--force", action="store_true", help=FORCE_HELP)

    fig3 = targets.add_parser(
        "fig3", help="Figure 3: HER, shaping, distance and sparse goal rewards (pi_e's curves)",
        description="Train novelty-pursuit on Empty Room with each goal reward for several seeds in parallel "
                    "and plot pi_e's evaluation return (mean ± std over seeds). Finished runs in --out are reused.")
    fig4 = targets.add_parser(
        "fig4", help="Figure 4: vanilla vs bonus vs novelty-pursuit on a maze",
        description="Train vanilla, bonus and novelty-pursuit with the same budget for several seeds in "
                    "parallel, plot their evaluation returns and write the final returns as CSV. Finished runs "
                    "in --out are reused.")
    for target, default_out in ((fig3, "runs/fig3"), (fig4, "runs/fig4")):
        target.add_argument("--env", default="empty-room", help="empty-room (default), four-rooms or maze:PATH")
        target.add_argument("--seeds", type=int, default=5, help="seeds per curve (default: 5)")
        target.add_argument("--steps", type=int, default=None, help="steps per run (default: Table 3's)")
        target.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
        target.add_argument("--out", default=default_out, help=f"output folder (default: {default_out})")
        target.add_argument("--no-progress", action="store_true", help="hide the progress bar")
        target.add_argument("--force", action="store_true", help=FORCE_HELP)
        target.set_defaults(parser=target)
        _add_dataclass_options(target.add_argument_group("ACER of every run (Table 3)"), ACERConfig)
    fig4.add_argument("--spheres-in-goal", action="store_true", help=SPHERES_HELP)
    fig4.add_argument("--pi-e-learner", choices=PI_E_LEARNERS, default=None, help=PI_E_LEARNER_HELP)
    fig4.add_argument("--methods", default=",".join(FIG4_ROWS),
                      help="comma-separated rows to train: vanilla, bonus, novelty-pursuit and the named variant "
                           "bonus-achieved-goal (default: all four)")
    table2 = targets.add_parser(
        "table2", help="Table 2 and Figure 5: vanilla vs bonus vs novelty-pursuit on SuperMarioBros",
        description="Train vanilla, bonus and novelty-pursuit (pi_e reported) on SuperMarioBros levels with "
                    "Table 3's Mario settings and one budget, print Table 2 beside the paper's and write "
                    "table2.csv, table2.md and figure5-LEVEL.png. Finished runs in --out are reused.")
    table2.add_argument("--levels", nargs="+", default=["1-1", "1-2", "1-3"], help="levels (default: 1-1 1-2 1-3)")
    table2.add_argument("--seeds", type=int, default=3, help="seeds per method (default: 3, as the paper)")
    table2.add_argument("--steps", type=int, default=None,
                        help="steps per run (default: 60000 on this 2-core machine; the paper's is 18M)")
    table2.add_argument("--methods", default="vanilla,bonus,novelty-pursuit",
                        help="comma-separated rows to train (default: the paper's three; the named variant "
                             "bonus-achieved-goal is a fourth)")
    table2.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    table2.add_argument("--out", default="runs/table2", help="output folder (default: runs/table2)")
    table2.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    table2.add_argument("--force", action="store_true", help=FORCE_HELP)
    for target in (table1, fig7, fig3, fig4, table2):
        target.set_defaults(parser=target)
        _add_grid_options(target)
    for target in (fig4, table2):
        target.add_argument("--device", default="cpu", help=f"every run's {DEVICE_HELP} (default: cpu)")
    table2.add_argument("--vector-env", choices=VECTOR_ENVS, default="sync",
                        help="where each run's 8 emulators step: in its process, or one worker process each "
                             "(for a machine with cores to spare; the same numbers; default: sync)")

    plot = commands.add_parser("plot", help="plot the evaluation curves of run folders, grouped by method")
    plot.add_argument("runs", nargs="+", metavar="DIR", help="folders written by 'novelty-pursuit train'")
    plot.add_argument("--out", default="curves.png", help="PNG to write, with a CSV beside it (default: curves.png)")
    plot.add_argument("--group-by", choices=("method", "goal_reward"), default="method",
                      help="what makes a curve (default: method)")
    plot.add_argument("--title", default="evaluation return", help="figure title")
    plot.add_argument("--force", action="store_true", help="overwrite an existing --out")

    commands.add_parser("envs", help="list the environments with their sizes and step limits")
    sweep = commands.add_parser("sweep", help="run a grid of your own settings x seeds from a JSON file",
                                description="Run every variant of a sweep file (settings merged into a base, "
                                            "for several seeds) like reproduce's grids: finished runs in --out "
                                            "are reused; sweep.csv and sweep.md summarise each variant. The "
                                            "file's format is in docs/cluster.md.")
    sweep.add_argument("file", help="the sweep's JSON file")
    sweep.add_argument("--out", required=True, help="output folder (runs/VARIANT/seed-S inside)")
    sweep.add_argument("--workers", type=int, default=None, help="worker processes (default: CPU count)")
    _add_grid_options(sweep)
    sweep.add_argument("--no-progress", action="store_true", help="hide the progress bar")
    sweep.add_argument("--force", action="store_true", help=FORCE_HELP)
    sweep.add_argument("--yes", action="store_true", help="run a sweep of more than 1,000 runs (refused without)")
    report = commands.add_parser("report", help="gather reproduction folders into one Markdown and HTML report",
                                 description="Every table and figure that the given reproduction folders hold, "
                                             "beside the paper's numbers, with settings, seeds, budget, version "
                                             "and machine: DIR/report.md (images in DIR/images) and a "
                                             "self-contained DIR/report.html.")
    report.add_argument("folders", nargs="+", metavar="REPRO_DIR", help="folders written by reproduce or sweep")
    report.add_argument("--out", required=True, help="where report.md and report.html go")
    report.add_argument("--force", action="store_true", help="replace a report already in --out")
    return parser


def _cmd_train(args: argparse.Namespace) -> None:
    from novelty_pursuit.train import resume_config, train

    check_spheres_in_goal(args.env, args.spheres_in_goal)
    check_pi_e_learner(args.env, args.pi_e_learner)
    saved = _saved_env(args.out) if args.resume else None
    if saved in GOAL_ENV_NAMES:
        return _train_sphere_task(args)  # a Figure 4 run on a goal env continues
    if is_goal_env(saved):
        raise NoveltyPursuitError(f"the run in {args.out} is DDPG + HER on {saved}, and those runs keep no resume "
                                  "point; start it again with --force")
    if is_goal_env(args.env):
        _refuse_vector_env(args)
        return _train_goal_env(args)
    if not args.resume:
        _refuse_env_kwargs(args)
    ddpg = _changed(args, DDPGConfig, DDPGConfig.FLAG_PREFIX)
    if ddpg:
        raise NoveltyPursuitError(f"{', '.join(ddpg)}: DDPG options apply to continuous goal envs (--env gym:ID), "
                                  f"not to {args.env}, whose actions are discrete (ACER)")
    if args.resume:
        _refuse_options_on_resume(args)
        config = resume_config(args.out)
    else:
        config = _nested_from_args(TrainConfig, args)
    start = time.perf_counter()
    try:
        result = train(config, out_dir=args.out, force=args.force, progress=not args.no_progress,
                       resume=args.resume)
    except KeyboardInterrupt:
        raise NoveltyPursuitInterrupted(_interrupted_train(args.out)) from None
    wall = time.perf_counter() - start
    reached = sum(e.episode_return > 0 for e in result.episodes)
    final = result.evaluations[-1]
    resumed = f", resumed at step {result.resumed_at}" if result.resumed_at else ""
    if is_mario(result.config.env):
        from novelty_pursuit.envs.mario import TILE

        how_far = f"farthest x_pos of any step {TILE * result.farthest_cell()}"
    else:
        how_far = f"{reached} reached the {env_kind(result.config.env).success}"
    print(f"{result.config.method} on {result.config.env}: {result.steps} steps (episodes of at most "
          f"{result.config.max_episode_steps}{resumed}) in {wall:.0f} s "
          f"({(result.steps - result.resumed_at) / wall:.0f} steps/s); reported policy: {len(result.episodes)} training "
          f"episodes, {how_far}, "
          + (f"mean return of the last 20 {result.final_return():+.3f}; " if result.episodes
             else "no training episode finished; ")
          + f"final evaluation {final.mean:+.3f} (95% CI {final.interval[0]:+.3f} to {final.interval[1]:+.3f}) "
          f"over {len(final.returns)} episodes"
          + ("" if is_mario(result.config.env) else f" ({env_kind(result.config.env).success} in {final.exit_rate:.0%})")
          + f"; results in {result.out_dir}")


def _train_goal_env(args: argparse.Namespace) -> None:
    """DDPG + HER on a goal-based gymnasium env's own desired goals: the standard learner there
    (``her_training``); the maze methods' options do not apply."""
    from novelty_pursuit.her_training import HERConfig, train_her

    if args.env in GOAL_ENV_NAMES:  # a task with its own rewards and no desired goal: Figure 4's methods
        return _train_sphere_task(args)
    maze_only = _maze_options_given(args)
    # these runs are short (FetchReach: 10K steps in about a minute) and keep no resume point
    unresumable = _changed_names(args, ("checkpoint_interval",)) + (["--resume"] if args.resume else [])
    if maze_only or unresumable or args.method != "vanilla":
        given = maze_only + unresumable + ([f"--method {args.method}"] if args.method != "vanilla" else [])
        raise NoveltyPursuitError(f"{', '.join(given)}: on {args.env} train runs DDPG + HER on the env's own goals "
                                  "(--method vanilla), keeps no resume point and takes the --ddpg-* options only")
    config = HERConfig(env=args.env, env_kwargs=args.env_kwargs,
                       steps=args.steps if args.steps is not None else HERConfig.steps,
                       seed=args.seed, torch_threads=args.torch_threads, device=args.device,
                       ddpg=_dataclass_from_args(DDPGConfig, args, DDPGConfig.FLAG_PREFIX))
    try:
        result = train_her(config, out_dir=args.out, force=args.force, progress=not args.no_progress)
    except KeyboardInterrupt:
        raise NoveltyPursuitInterrupted(f"interrupted; {args.out} holds no finished run") from None
    reached = result.steps_to_success(0.95)
    _say_rounded(config.steps, result.curve[-1]["env_steps"], config.ddpg.num_envs)
    print(f"ddpg+her on {config.env}: {result.curve[-1]['env_steps']} steps in {result.wall_time:.0f} s "
          f"({result.curve[-1]['steps_per_s']:.0f} steps/s, tests included); test success "
          + ", ".join(f"{r['test_success']:.2f}" for r in result.curve)
          + f" (one per epoch); >= 0.95 {'at step ' + str(reached) if reached else 'never'}; results in {args.out}")


def _say_rounded(asked: int, ran: int, num_envs: int) -> None:
    """A goal env's budget runs in whole cycles (one episode in each env): say where that
    rounded ``--steps`` up."""
    if ran != asked:
        print(f"note: --steps {asked} ran as {ran}: goal envs run whole cycles of one episode in each of the "
              f"{num_envs} envs", file=sys.stderr)


def _refuse_vector_env(args: argparse.Namespace) -> None:
    if args.vector_env != "sync":
        raise NoveltyPursuitError(f"--vector-env {args.vector_env}: on {args.env} the DDPG learners step their envs "
                                  "in this process; --vector-env applies to ACER's envs (mazes, SuperMarioBros)")


def _refuse_options_on_resume(args: argparse.Namespace) -> None:
    """--resume takes the run's own settings: any other run option given is refused, not ignored."""
    given = [k for k, v in vars(args).items()
             if k not in ("out", "resume", "no_progress", "parser", "command") and v != args.parser.get_default(k)]
    if given:
        raise NoveltyPursuitError(f"--resume continues the run in {args.out} with its own settings; drop "
                                  + ", ".join(flag(k) for k in given))


def _saved_env(out: str | None) -> str | None:
    """The env of the run saved in ``out`` (its config.json), or None where there is none."""
    import json

    try:
        return json.loads((Path(out) / "config.json").read_text()).get("env")
    except (OSError, ValueError, TypeError, AttributeError):
        return None


def _train_sphere_task(args: argparse.Namespace) -> None:
    from novelty_pursuit.config import GoalTrainConfig
    from novelty_pursuit.goal_env_training import train_goal_env
    from novelty_pursuit.train import resume_config

    if args.resume:
        _refuse_options_on_resume(args)
        config = resume_config(args.out, GoalTrainConfig)
    else:
        maze_only = _maze_options_given(args, allowed=("--bonus-inputs",))
        if maze_only:
            raise NoveltyPursuitError(f"{', '.join(maze_only)}: on {args.env} every method learns with DDPG (A.5); "
                                      "it takes the --ddpg-* options (and --bonus-inputs) only")
        config = GoalTrainConfig(env=args.env, env_kwargs=args.env_kwargs, method=args.method, seed=args.seed,
                                 torch_threads=args.torch_threads,
                                 device=args.device, spheres_in_goal=args.spheres_in_goal,
                                 bonus_inputs=args.bonus_inputs, pi_e_learner=args.pi_e_learner or "paper",
                                 ddpg=_dataclass_from_args(DDPGConfig, args, DDPGConfig.FLAG_PREFIX),
                                 **({"steps": args.steps} if args.steps is not None else {}),
                                 **({"checkpoint_interval": args.checkpoint_interval}
                                    if args.checkpoint_interval != args.parser.get_default("checkpoint_interval")
                                    else {}))
    try:
        result = train_goal_env(config, out_dir=args.out, force=args.force, progress=not args.no_progress,
                                resume=args.resume)
    except KeyboardInterrupt:
        raise NoveltyPursuitInterrupted(_interrupted_train(args.out)) from None
    s = result.summary()
    _say_rounded(config.steps, s["steps"], config.ddpg.num_envs)
    low, high = s["final_return_ci"]
    perturbed = (f"; from perturbed starts {s['final_return_perturbed']:+.3f}, {s['final_spheres_perturbed']:.2f} "
                 "spheres" if "final_return_perturbed" in s else "")
    print(f"{s['method']} on {config.env}: {s['steps']} steps in {s['wall_time_s']:.0f} s; pi_e's final evaluation "
          f"{s['final_return']:+.3f} (95% CI {low:+.3f} to {high:+.3f}) over {s['final_episodes']} episodes, "
          f"{s['final_spheres']:.2f} spheres caught per episode{perturbed}; results in {args.out}")


def _interrupted_train(out: str) -> str:
    resume = Path(out) / "checkpoints" / "resume.pt"
    if resume.is_file():
        return (f"interrupted; {out} keeps the run up to its last checkpoint: continue it with "
                f"'novelty-pursuit train --resume --out {out}'")
    return f"interrupted before the first checkpoint; {out} holds no finished or resumable run"


def _cmd_evaluate(args: argparse.Namespace) -> None:
    from novelty_pursuit.evaluate import evaluate

    result = evaluate(args.checkpoint, episodes=args.episodes, seed=args.seed, greedy=args.greedy)
    policy = "greedy" if result.greedy else "sampled"
    print(f"return {result.mean:+.3f} ± {result.std:.3f} over {len(result.returns)} episodes "
          f"({policy} policy, checkpoint at step {result.checkpoint_step})")


def _cmd_explore(args: argparse.Namespace) -> None:
    import json

    from novelty_pursuit.exploration import explore

    if is_goal_env(args.env):
        _refuse_vector_env(args)
        return _explore_goal_env(args)
    _refuse_env_kwargs(args)
    ddpg = _changed(args, DDPGConfig, DDPGConfig.FLAG_PREFIX) + _changed_names(
        args, ("bin_size", "goal_rnd_inputs", "pi_g_shaping", "shaping_bin_size"))
    if ddpg:
        raise NoveltyPursuitError(f"{', '.join(ddpg)}: goal-env options apply to --env gym:ID, not to {args.env}")
    config = _nested_from_args(ExploreConfig, args)
    result = explore(config, out_dir=args.out, force=args.force, progress=not args.no_progress)
    s = result.summary()
    if args.json:
        print(json.dumps(s, sort_keys=True))
    else:
        print(f"{s['method']} on {s['env']} (seed {s['seed']}, {s['steps']} steps, episodes of at most "
              f"{s['max_episode_steps']}): entropy {s['entropy']:.3f} "
              f"of max {s['max_entropy']:.3f}; {s['visited_cells']}/{s['reachable_cells']} cells visited"
              + (f"; goals reached {s['goal_successes']}/{s['goal_attempts']}" if s["goal_attempts"] else "")
              + (f"; results in {args.out}" if args.out else ""))


def _explore_goal_env(args: argparse.Namespace) -> None:
    import json

    from novelty_pursuit.goal_exploration import GoalExploreConfig, check_goal_env_method, explore_goal_env

    check_goal_env_method(args.method, args.env)
    # the queue's and RND's options serve goal envs too; the rest of pursuit's are the mazes'
    acer = _maze_options_given(args, allowed=("--queue-size", "--temperature", "--rnd-learning-rate"))
    if acer or args.max_episode_steps is not None:
        given = acer + (["--max-episode-steps"] if args.max_episode_steps is not None else [])
        raise NoveltyPursuitError(f"{', '.join(given)}: on {args.env} pi_g is DDPG + HER and episodes are the env's "
                                  "own; give --ddpg-* options instead")
    config = GoalExploreConfig(env=args.env, env_kwargs=args.env_kwargs, method=args.method,
                               steps=args.steps, seed=args.seed, torch_threads=args.torch_threads, device=args.device,
                               bin_size=DEFAULT_BIN_SIZE if args.bin_size is None else args.bin_size,
                               rnd_inputs=args.goal_rnd_inputs or "position",
                               pi_g_shaping=args.pi_g_shaping or "none", shaping_bin_size=args.shaping_bin_size,
                               pursuit=_dataclass_from_args(NoveltyPursuitConfig, args),
                               ddpg=_dataclass_from_args(DDPGConfig, args, DDPGConfig.FLAG_PREFIX))
    result = explore_goal_env(config, out_dir=args.out, force=args.force, progress=not args.no_progress)
    s = result.summary()
    _say_rounded(result.config.steps, s["steps"], config.ddpg.num_envs)
    if args.json:
        print(json.dumps(s, sort_keys=True))
    else:
        print(f"{s['method']} on {s['env']} (seed {s['seed']}, {s['steps']} steps): entropy {s['entropy']:.3f} of max "
              f"{s['max_entropy']:.3f} over voxels of {s['bin_size']:g}; {s['visited_voxels']}/{s['voxels']} voxels "
              f"visited" + (f"; goals reached {s['goal_successes']}/{s['goal_attempts']}" if s["goal_attempts"] else "")
              + (f"; results in {args.out}" if args.out else ""))


def _cmd_reproduce(args: argparse.Namespace) -> None:
    from novelty_pursuit import reproduce as rp

    if args.target == "table2":
        rows = rp.reproduce_table2(args.out, levels=tuple(args.levels), seeds=args.seeds,
                                   steps=args.steps or rp.TABLE2_STEPS, workers=args.workers,
                                   methods=_train_methods(args),
                                   progress=not args.no_progress, force=args.force, backend=args.backend,
                                   address=args.address,
                                   settings={"device": args.device, "vector_env": args.vector_env})
        print(rp.format_table2(rows))
        print(f"written: {args.out}/table2.csv, table2.md, " + ", ".join(f"figure5-{lv}.png" for lv in args.levels))
        return
    common = {"seeds": args.seeds, "steps": args.steps, "workers": args.workers, "env": args.env,
              "progress": not args.no_progress, "force": args.force, "backend": args.backend, "address": args.address}
    if args.target == "fig7":
        numbers = rp.reproduce_table1(args.out, methods=("random",), figure7_only=True, **common)
        print(rp.format_figure7(numbers))
        print(f"written: {args.out}/figure7.png, figure7.csv")
        return
    # ACER's options replace the env's preset only where given (on a maze: the same defaults)
    acer = _changed(args, ACERConfig)
    common["acer"] = _dataclass_from_args(ACERConfig, args) if acer else None
    if args.target == "table1":
        methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
        unknown = [m for m in methods if m not in TABLE1_ROWS]
        if unknown or not methods:
            raise NoveltyPursuitError(f"unknown method(s) {', '.join(unknown) or '(none)'}; known: "
                                      f"{', '.join(TABLE1_ROWS)}")
        rows = rp.reproduce_table1(args.out, methods=methods, **common)
        print(rp.format_table1(rows))
        figure7 = "random" in methods and math.isfinite(rows[0]["max_entropy"])  # an env with a map
        print(f"written: {args.out}/table1.csv, table1.md" + (", figure7.png" if figure7 else ""))
    elif args.target == "fig3":
        print(rp.format_final_returns(rp.reproduce_fig3(args.out, **common)))
        print(f"written: {args.out}/figure3.png, figure3.csv, figure3_final.csv")
    else:
        if is_goal_env(args.env) and acer:
            raise NoveltyPursuitError(f"{', '.join(acer)}: on {args.env} every method learns with DDPG (A.5), not ACER")
        methods = _train_methods(args)
        check_spheres_in_goal(args.env, args.spheres_in_goal)
        check_pi_e_learner(args.env, args.pi_e_learner)
        print(rp.format_final_returns(rp.reproduce_fig4(args.out, methods=methods, spheres_in_goal=args.spheres_in_goal,
                                                        pi_e_learner=args.pi_e_learner or "paper",
                                                        device=args.device, **common)))
        print(f"written: {args.out}/figure4.png, figure4.csv, figure4_final.csv")


def _train_methods(args: argparse.Namespace) -> tuple[str, ...]:
    """``--methods`` of a training grid (fig4, table2): some of ``FIG4_ROWS`` (the methods and
    their named variants)."""
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    if not methods or any(m not in FIG4_ROWS for m in methods):
        raise NoveltyPursuitError(f"--methods takes some of {', '.join(FIG4_ROWS)}, got {args.methods!r}")
    return methods


def _cmd_plot(args: argparse.Namespace) -> None:
    from novelty_pursuit.plotting import grouped_curves, plot_grouped_curves

    out = Path(args.out)
    if out.suffix.lower() != ".png":
        raise NoveltyPursuitError(f"--out must name a .png file, got {out}")
    if not args.force and (out.exists() or out.with_suffix(".csv").exists()):
        raise NoveltyPursuitError(f"{out} or its CSV exists; pass --force to overwrite")
    if not out.parent.is_dir():
        raise NoveltyPursuitError(f"folder {out.parent} does not exist")
    curves = grouped_curves(args.runs, args.group_by)
    try:
        plot_grouped_curves(curves, out, args.title)
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot write {out}: {exc.strerror or exc}") from None
    for label, c in curves.items():
        print(f"{label}: {len(c['runs'])} runs, final evaluation return {c['mean'][-1]:+.3f} ± {c['std'][-1]:.3f}")
    print(f"written: {out}, {out.with_suffix('.csv')}")


def _cmd_envs(args: argparse.Namespace) -> None:
    from novelty_pursuit.envs import describe_envs

    print(f"{'name':<12} {'gymnasium id':<30} {'size':<6} {'cells':>5} {'max steps':>9} {'max entropy':>11}  summary")
    for row in describe_envs():
        print(f"{row['name']:<12} {row['gym_id']:<30} {row['size']:<6} {row['reachable_cells']:>5} "
              f"{row['max_steps']:>9} {row['max_entropy']:>11.3f}  {row['summary']}")
    print("maze:PATH    NoveltyPursuit/Maze-v0         any ASCII layout file ('#' wall, '.' floor, 'S' start, "
          "'G' exit); step limit by its size (docs/environments.md)")
    print(f"{'fetch-reach-spheres':<12} {'NoveltyPursuit/FetchReachSpheres-v0':<30} {'':<6} {'':>5} {50:>9} {'':>11}  "
          "FetchReach with four spheres to catch, +1 each, -0.02 a step otherwise (Section 5, A.3)")
    print("gym:ID       any goal-based gymnasium env   dict observations with achieved_goal (FetchReach-v4, ...); "
          "entropy over voxels of achieved goals (docs/goal-envs.md)")
    print("minigrid:ID  any MiniGrid env               its 7x7 view, seven actions and reward, the agent's cell as the "
          "achieved goal; minigrid:ID@SEED: one layout, every reset seed SEED's (docs/environments.md)")
    for name, gym_id in MARIO_NAMES.items():
        print(f"{name:<12} {gym_id:<30} {'':<6} {'':>5} {800:>9} {'':>11}  SuperMarioBros {name[len('mario-'):]}, "
              "A.3's preprocessing, ACER with Table 3's Mario column (docs/mario.md)")


def _cmd_sweep(args: argparse.Namespace) -> None:
    from novelty_pursuit.sweep import format_sweep, run_sweep

    rows = run_sweep(args.file, args.out, workers=args.workers, progress=not args.no_progress, force=args.force,
                     yes=args.yes,
                     backend=args.backend, address=args.address)
    print(format_sweep(rows))
    print(f"written: {args.out}/sweep.csv, sweep.md")


def _cmd_report(args: argparse.Namespace) -> None:
    from novelty_pursuit.report import write_report

    report = write_report(args.folders, args.out, force=args.force)
    print(f"report of {len(report.sections)} table(s) and figure(s) in {args.out}/report.md and report.html"
          + (f"; missing: {len(report.missing)}" if report.missing else "")
          + "".join(f"\nskipped {folder}: {why}" for folder, why in report.skipped))


def main(argv: list[str] | None = None) -> int:
    args = _build_parser().parse_args(argv)
    handlers = {"train": _cmd_train, "evaluate": _cmd_evaluate, "explore": _cmd_explore,
                "reproduce": _cmd_reproduce, "plot": _cmd_plot, "envs": _cmd_envs,
                "report": _cmd_report, "sweep": _cmd_sweep}
    try:
        handlers[args.command](args)
    except NoveltyPursuitError as exc:
        print(f"novelty-pursuit: error: {exc}", file=sys.stderr)
        return 2
    except NoveltyPursuitInterrupted as exc:
        print(f"novelty-pursuit: {exc}", file=sys.stderr)
        return 130
    except KeyboardInterrupt:
        print("novelty-pursuit: interrupted", file=sys.stderr)
        return 130
    return 0


if __name__ == "__main__":
    sys.exit(main())
