"""The subcommands: each turns its options into the library's configs and calls one library
function. Which options a run reads follows from its kind's config (``run/kinds.py``): an
option given that the run would not read is refused in one line, never ignored."""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import signal
import statistics
import sys
import threading
import time
from pathlib import Path

from novelty_pursuit.config import NoveltyPursuitConfig, TrainConfig, with_preset
from novelty_pursuit.goal_config import (GOAL_PURSUIT, GOAL_REWARD_FIELDS, SphereTaskConfig, check_pi_e_learner,
                                         goal_reward_setting)
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.errors import NoveltyPursuitError, NoveltyPursuitInterrupted
from novelty_pursuit.options import flag
from novelty_pursuit.registry import MARIO_NAMES, env_kind, is_mario
from novelty_pursuit.run.kinds import RunKind, read_settings, run_kind


def _names(*classes, prefix: str = "") -> set[str]:
    return {prefix + f.name for cls in classes for f in dataclasses.fields(cls)}


# Options every run takes, or that say how the command runs rather than what the run computes
_ALWAYS = {"env", "seed", "steps", "torch_threads", "device", "out", "force", "json", "no_progress", "resume",
           "command"}
_DDPG = _names(DDPGConfig, prefix=DDPGConfig.FLAG_PREFIX)
_ACER = _names(ACERConfig)


def option(name: str) -> str:
    """How the command line gives the setting held as ``name``: a learner's as ``--hyperparams``."""
    if name in _DDPG:
        return f"--hyperparams {name[len(DDPGConfig.FLAG_PREFIX):]}"
    return f"--hyperparams {name}" if name in _ACER else flag(name)


def given(args: argparse.Namespace, names=None) -> list[str]:
    """The options (their dest names) the command line gave (``parser.parse_args``' ``given``)."""
    names = vars(args) if names is None else names
    return [n for n in names if n in args.given]


def refuse_unread(args: argparse.Namespace, kind: RunKind) -> set[str]:
    """The options of the run given; any that a run of ``kind`` does not read (its config's
    fields, ``kinds.read_settings``; ``--goal-reward`` where it sets a field) is refused."""
    reads = read_settings(kind) | {"method"}
    if GOAL_REWARD_FIELDS.get(kind.config.__name__, ("",))[0] in reads:  # --goal-reward sets that field there
        reads.add("goal_reward")
    what = kind.what
    changed = given(args)
    unread = [n for n in changed if n not in reads and n not in _ALWAYS]
    if unread:
        shown = [f"--method {args.method}" if n == "method" else option(n) for n in unread]
        raise NoveltyPursuitError(f"{', '.join(shown)}: {what.format(env=args.env)}")
    return set(changed)


def from_args(cls, args: argparse.Namespace, prefix: str = ""):
    values = vars(args)
    return cls(**{f.name: values[prefix + f.name] for f in dataclasses.fields(cls) if prefix + f.name in values})


def acer_config(cls, args: argparse.Namespace):
    """An ACER run's config from the options, its env's preset (``registry.env_preset``: Mario's
    Table 3 column) in every ACER and novelty-pursuit setting the user left alone."""
    config = from_args(cls, args)
    config.pursuit = from_args(NoveltyPursuitConfig, args)
    config.learner = from_args(ACERConfig, args)
    changed = set(given(args))
    return with_preset(config, {f"{part}.{f.name}" for part, kind in (("learner", ACERConfig),
                                                                     ("pursuit", NoveltyPursuitConfig), ("run", cls))
                                for f in dataclasses.fields(kind) if f.name in changed})


def goal_config(cls, args: argparse.Namespace, changed: set[str], runs: str = "ddpg"):
    """A goal env's config: the settings given, the env's defaults for the rest (``GOAL_PURSUIT``'s
    in the pursuit part; DDPG + HER, ``runs`` "her", has none; the sphere task's task part)."""
    if "goal_reward" in changed and cls.__name__ in GOAL_REWARD_FIELDS:  # --goal-reward sets its field there
        name, value = goal_reward_setting(cls, args.goal_reward, args.env)
        setattr(args, name, value)
        args.given.add(name)  # a named row then keeps it
        changed.add(name)
    values = vars(args)
    fields = {f.name for f in dataclasses.fields(cls)}
    kwargs = {name: values[name] for name in fields & (changed | {"env", "method", "seed", "torch_threads", "device"})
              if name in values and name not in ("pursuit", "learner", "task")}
    if runs != "her":
        reads = cls.__dataclass_fields__["pursuit"].metadata["reads"][runs]  # the part's fields the run reads
        kwargs["pursuit"] = NoveltyPursuitConfig(**{**GOAL_PURSUIT, **{k: values[k] for k in changed if k in reads}})
    if "task" in fields and runs == "ddpg":  # the sphere task's part: --pi-e-learner, --goal-reward
        kwargs["task"] = SphereTaskConfig(**{k: values[k] for k in changed & _names(SphereTaskConfig)})
    return cls(**kwargs, learner=from_args(DDPGConfig, args, DDPGConfig.FLAG_PREFIX))


def finished() -> None:
    """The command's run has finished and its files are complete: a Ctrl-C or SIGTERM from here
    on (while its line prints, or the interpreter exits) changes nothing, so it exits 0 (``main``
    gives a Python caller its own handlers back)."""
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _say_rounded(asked: int, ran: int, num_envs: int) -> None:
    """A goal env's budget runs in whole cycles (one episode in each env): say where that
    rounded ``--steps`` up."""
    if ran != asked:
        print(f"note: --steps {asked} ran as {ran}: goal envs run whole cycles of one episode in each of the "
              f"{num_envs} envs", file=sys.stderr)


def _refuse_options_on_resume(args: argparse.Namespace) -> None:
    """--resume takes the run's own settings: any other run option given is refused, not ignored
    (``--env``, which must name the run's own env, trusts an env that imports a module)."""
    others = [k for k in given(args) if k not in ("out", "resume", "no_progress", "command", "env")]
    if others:
        raise NoveltyPursuitError(f"--resume continues the run in {args.out} with its own settings; drop "
                                  + ", ".join(option(k) for k in others))


def _saved_env(out: str | None) -> str | None:
    """The env of the run saved in ``out`` (its config.json), or None where there is none."""
    try:
        return json.loads((Path(out) / "config.json").read_text()).get("env")
    except (OSError, ValueError, TypeError, AttributeError):
        return None


def _where_train_stands(out: str) -> str:
    """What a stopped training run left in ``out``: a resume point to continue from, or none."""
    if (Path(out) / "checkpoints" / "resume.pt").is_file():
        return (f"{out} keeps the run up to its last checkpoint: continue it with "
                f"'novelty-pursuit train --resume --out {out}'")
    return f"{out} holds no finished or resumable run (it stopped before its first checkpoint)"


def _named_row(args: argparse.Namespace) -> str | None:
    """``--method`` naming a named row (``variants.NAMED_VARIANTS``: novelty-pursuit-plus, ours, and
    the others): ``args.method`` becomes its method, and the row is returned for ``_with_row``."""
    from novelty_pursuit.variants import NAMED_VARIANTS, variant_method

    label = getattr(args, "method", None)
    if label not in NAMED_VARIANTS:
        return None
    args.method = variant_method(label)
    return label


def _with_row(config, label: str | None, args: argparse.Namespace):
    """``config`` with a named row's settings, but for those the command line gave."""
    if label is None:
        return config
    from novelty_pursuit.variants import with_variant

    learner = type(config.learner)  # its options are held as FLAG_PREFIX + name (--hyperparams)
    prefix, pursuit, task, hyperparams = (getattr(learner, "FLAG_PREFIX", ""), _names(NoveltyPursuitConfig),
                                          _names(SphereTaskConfig), _names(learner))
    keep = set()
    for name in given(args):
        keep.add(name)
        if name in pursuit:
            keep.add(f"pursuit.{name}")
        if name in task:
            keep.add(f"task.{name}")
        if name.startswith(prefix) and name[len(prefix):] in hyperparams:
            keep.add(f"learner.{name[len(prefix):]}")
    config = with_variant(config, label, keep)
    config.validate()
    return config


def cmd_train(args: argparse.Namespace) -> None:
    row = None if args.resume else _named_row(args)
    saved = _saved_env(args.out) if args.resume else None
    kind = run_kind("train", saved if saved is not None else args.env)
    runs = env_kind(saved if saved is not None else args.env).trains
    changed = None
    if args.resume and runs == "her":
        raise NoveltyPursuitError(f"the run in {args.out} is DDPG + HER on {saved}, and those runs keep no resume "
                                  "point; start it again with --force" if saved else
                                  f"--resume: {kind.what.format(env=args.env)}")
    if args.resume:
        _refuse_options_on_resume(args)
    else:
        check_pi_e_learner(args.env, args.pi_e_learner)
        changed = refuse_unread(args, kind)
        if runs == "her" and "method" in changed:  # its one method, named as its runs are labelled
            if args.method != "ddpg+her":
                raise NoveltyPursuitError(f"--method {args.method}: {kind.what.format(env=args.env)}")
            changed = changed - {"method"}
        if runs == "ddpg" and "goal_reward" in changed and args.method != "novelty-pursuit":
            raise NoveltyPursuitError(f"--goal-reward is pi_g's goal reward; {args.method} has no pi_g")
    from novelty_pursuit.run.driver import resume_config, train

    if args.resume:
        config = resume_config(args.out, kind.config, env=args.env if "env" in args.given else None)
    else:
        config = acer_config(TrainConfig, args) if runs == "acer" else goal_config(kind.config, args, changed, runs)
        config = _with_row(config, row, args)
    start = time.perf_counter()
    try:
        result = train(config, out_dir=args.out, force=args.force, progress=not args.no_progress,
                       resume=args.resume)
    except KeyboardInterrupt:
        raise NoveltyPursuitInterrupted(f"interrupted; {args.out} holds no finished run" if runs == "her"
                                        else f"interrupted; {_where_train_stands(args.out)}") from None
    except OSError as exc:  # a full disk: the system's words, and what the run left to resume
        if runs == "her" or args.out is None:
            raise
        where = f" ({exc.filename})" if exc.filename else ""
        raise OSError(exc.errno, f"{exc.strerror or exc}{where}; {_where_train_stands(args.out)}") from None
    finished()
    if runs != "acer":  # whole cycles of one episode per env
        _say_rounded(config.steps, result.steps, config.learner.num_envs)
    print(_train_line(result, time.perf_counter() - start))


def _train_line(result, wall: float) -> str:
    """What a finished training run prints: its speed and the reported policy's final evaluation
    (the env's success beside the return), or DDPG + HER's test success per epoch."""
    c, final = result.config, result.evaluations[-1]
    resumed = f", resumed at step {result.resumed_at}" if result.resumed_at else ""
    line = (f"{c.method} on {c.env}: {result.steps} steps{resumed} in {wall:.0f} s "
            f"({(result.steps - result.resumed_at) / wall:.0f} steps/s); ")
    if result.curve:
        reached = result.steps_to_success(0.95)
        return (line + "test success " + ", ".join(f"{r['test_success']:.2f}" for r in result.curve)
                + f" (one per epoch); >= 0.95 {'at step ' + str(reached) if reached else 'never'}; "
                f"results in {result.out_dir}")
    success = env_kind(c.env).success
    if isinstance(c.learner, ACERConfig):  # the reported policy's training episodes
        if is_mario(c.env):
            from novelty_pursuit.envs.mario import TILE

            how_far = f"farthest x_pos of any step {TILE * result.farthest_cell()}"
        else:
            how_far = f"{sum(e.episode_return > 0 for e in result.episodes)} reached the {success}"
        line += (f"reported policy: {len(result.episodes)} training episodes (of at most {c.max_episode_steps} "
                 f"steps), {how_far}, " + (f"mean return of the last 20 {result.final_return():+.3f}; "
                                          if result.episodes else "no training episode finished; "))
    line += (f"final evaluation {final.mean:+.3f} (95% CI {final.interval[0]:+.3f} to {final.interval[1]:+.3f}) "
             f"over {len(final.returns)} episodes, {success} in {final.success_rate:.0%}")
    if final.spheres:
        line += f", {statistics.mean(final.spheres):.2f} spheres caught per episode"
    if result.perturbed is not None:
        p = result.perturbed
        line += f"; from perturbed starts {p.mean:+.3f}, {statistics.mean(p.spheres):.2f} spheres"
    return line + f"; results in {result.out_dir}"


def cmd_evaluate(args: argparse.Namespace) -> None:
    from novelty_pursuit.run.evaluate import evaluate

    result = evaluate(args.checkpoint, episodes=args.episodes, seed=args.seed, greedy=args.greedy, env=args.env)
    policy = "greedy" if result.greedy else "sampled"
    print(f"return {result.mean:+.3f} ± {result.std:.3f} over {len(result.returns)} episodes "
          f"({policy} policy, checkpoint at step {result.checkpoint_step})")


def cmd_explore(args: argparse.Namespace) -> None:
    goal_env = env_kind(args.env).continuous
    row = _named_row(args)
    kind = run_kind("explore", args.env)
    changed = refuse_unread(args, kind)
    from novelty_pursuit.run.driver import explore

    config = goal_config(kind.config, args, changed) if goal_env else acer_config(kind.config, args)
    config = _with_row(config, row, args)
    result = explore(config, out_dir=args.out, force=args.force, progress=not args.no_progress)
    finished()
    s = result.summary()
    if goal_env:
        _say_rounded(result.config.steps, s["steps"], config.learner.num_envs)
    if args.json:
        print(json.dumps(s, sort_keys=True))
        return
    where = (f"{s['steps']} steps): entropy {s['entropy']:.3f} of max {s['max_entropy']:.3f} over voxels of "
             f"{s['bin_size']:g}; {s['visited_voxels']}/{s['voxels']} voxels visited" if goal_env else
             f"{s['steps']} steps, episodes of at most {s['max_episode_steps']}): entropy {s['entropy']:.3f} of max "
             f"{s['max_entropy']:.3f}; {s['visited_cells']}/{s['reachable_cells']} cells visited")
    print(f"{result.label} on {s['env']} (seed {s['seed']}, {where}"
          + (f"; goals reached {s['goal_successes']}/{s['goal_attempts']}" if s["goal_attempts"] else "")
          + (f"; results in {args.out}" if args.out else ""))


def target_methods(args: argparse.Namespace) -> tuple[str, ...]:
    """``--methods``: some of the target's rows (``targets.TARGETS``: methods and named variants)."""
    known = args.rows
    if args.methods is None:
        return args.target_spec.default_rows_on(getattr(args, "env", None))
    methods = tuple(m.strip() for m in args.methods.split(",") if m.strip())
    unknown = [m for m in methods if m not in known]
    if unknown or not methods:
        raise NoveltyPursuitError(f"unknown method(s) {', '.join(unknown) or '(none)'}: --methods takes some of "
                                  f"{', '.join(known)}")
    return methods


def cmd_reproduce(args: argparse.Namespace) -> None:
    from novelty_pursuit.grids import reproduce as rp
    from novelty_pursuit.grids.tables import format_final_returns

    grid = {"workers": args.workers, "progress": not args.no_progress, "force": args.force, "backend": args.backend,
            "address": args.address}
    if args.target == "table2":
        from novelty_pursuit.grids import table2

        rows = table2.reproduce_table2(args.out, levels=tuple(args.levels), seeds=args.seeds,
                                       steps=args.steps or table2.TABLE2_STEPS, methods=target_methods(args),
                                       settings={"device": args.device, "vector_env": args.vector_env,
                                                 **({} if args.overlap is None else {"overlap": args.overlap})},
                                       **grid)
        print(table2.format_table2(rows))
        print(f"written: {args.out}/table2.csv, table2.md, " + ", ".join(f"figure5-{lv}.png" for lv in args.levels))
        return
    common = {"seeds": args.seeds, "steps": args.steps, "env": args.env, **grid}
    if args.target == "fig7":
        numbers = rp.reproduce_table1(args.out, methods=("random",), figure7_only=True, **common)
        print(rp.format_figure7(numbers))
        print(f"written: {args.out}/figure7.png, figure7.csv")
        return
    # ACER's options replace the env's preset only where given (on a maze: the same defaults)
    acer = [option(n) for n in given(args, _ACER)]
    common["acer"] = from_args(ACERConfig, args) if acer else None
    if args.target == "table1":
        methods = target_methods(args)
        rows = rp.reproduce_table1(args.out, methods=methods, **common)
        print(rp.format_table1(rows))
        figure7 = "random" in methods and math.isfinite(rows[0]["max_entropy"])  # an env with a map
        print(f"written: {args.out}/table1.csv, table1.md" + (", figure7.png" if figure7 else ""))
    elif args.target == "fig3":
        print(format_final_returns(rp.reproduce_fig3(args.out, **common)))
        print(f"written: {args.out}/figure3.png, figure3.csv, figure3_final.csv")
    else:
        if env_kind(args.env).continuous and acer:
            raise NoveltyPursuitError(f"{', '.join(acer)}: on {args.env} every method learns with DDPG (A.5), not ACER")
        check_pi_e_learner(args.env, args.pi_e_learner)
        print(format_final_returns(rp.reproduce_fig4(args.out, methods=target_methods(args),
                                                     pi_e_learner=args.pi_e_learner,
                                                     device=args.device, **common)))
        print(f"written: {args.out}/figure4.png, figure4.csv, figure4_final.csv")


def cmd_plot(args: argparse.Namespace) -> None:
    from novelty_pursuit.report.plotting import grouped_curves, plot_grouped_curves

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


def cmd_envs(args: argparse.Namespace) -> None:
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
          "entropy over voxels of achieved goals (docs/methods.md)")
    print("minigrid:ID  any MiniGrid env               its 7x7 view, seven actions and reward, the agent's cell as the "
          "achieved goal; minigrid:ID@SEED: one layout, every reset seed SEED's (docs/environments.md)")
    for name, gym_id in MARIO_NAMES.items():
        print(f"{name:<12} {gym_id:<30} {'':<6} {'':>5} {800:>9} {'':>11}  SuperMarioBros {name[len('mario-'):]}, "
              "A.3's preprocessing, ACER with Table 3's Mario column (docs/environments.md)")


def cmd_hyperparams(args: argparse.Namespace) -> None:
    from novelty_pursuit.cli.parser import hyperparams_table

    print(hyperparams_table(), end="")


def cmd_sweep(args: argparse.Namespace) -> None:
    from novelty_pursuit.grids.sweep import format_sweep, run_sweep

    rows = run_sweep(args.file, args.out, workers=args.workers, progress=not args.no_progress, force=args.force,
                     yes=args.yes, backend=args.backend, address=args.address, trusted_env=args.env)
    print(format_sweep(rows))
    print(f"written: {args.out}/sweep.csv, sweep.md")


def cmd_report(args: argparse.Namespace) -> None:
    from novelty_pursuit.report.report_page import write_report

    report = write_report(args.folders, args.out, force=args.force)
    print(f"report of {len(report.sections)} table(s) and figure(s) in {args.out}/report.md and report.html"
          + (f"; missing: {len(report.missing)}" if report.missing else "")
          + "".join(f"\nskipped {folder}: {why}" for folder, why in report.skipped))
