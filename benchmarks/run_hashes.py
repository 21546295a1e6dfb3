"""Hashes of short runs, to check that a speed change leaves the numbers as they were.

    .venv/bin/python benchmarks/run_hashes.py [--acting-onednn] > before.txt
    # ... change the code ...
    .venv/bin/python benchmarks/run_hashes.py [--acting-onednn] | diff before.txt -

Each line hashes one run's training episodes, evaluations and final network parameters
(vanilla with replay off, ACER, bonus, novelty-pursuit with shaping and with HER, one on a
custom layout, and one killed after a checkpoint and resumed), or an explore run's visit
counts, goal successes and the queue's contents (novelty-pursuit, the planning oracle, the
counts oracle, both oracles), and the DDPG family's runs on the goal envs (Figure 4's three
methods and the named variant on the four-sphere task, novelty-pursuit exploring FetchReach-v4
and PointMaze's U-maze, DDPG + HER on FetchReach-v4's own goals), and two short SuperMarioBros-1-1 runs in which the
replay runs (novelty-pursuit, bonus). ``--quick`` keeps to the first six lines (0.3.0's set).
Since 0.10.0 the
paper's rows have lines of their own (``paper ...``: TF1's RMSProp, A.3's observation, l2, pi_g
reading g alone, RND on a goal env's observation and on Mario's frame), and so have MEGA's
selection on a maze, Figure 7's random data, ``--overlap`` and ``--vector-env subprocess``; the
other lines run ours (novelty-pursuit-plus). A digest hashes numbers and strings alone, not the
names of keys or layers nor reprs (``digest``), so a restructuring that renames prints the same
lines; lines of this script before its numbers-only digest are not comparable with these.
``--mario`` adds the SuperMarioBros lines; 0.5.0 reads Mario's reward as ``score``, so they
differ from 0.4.0's, which ``--mario-reward clip`` prints again. Bit-level, so compare on one machine only. ``--acting-onednn`` runs
0.1.0's acting path: its hashes equal those of 0.1.0 itself (run this script with
``PYTHONPATH`` pointing at a 0.1.0 checkout's ``src`` to see).
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import os
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def digest(*objs) -> str:
    """A hash of the numbers (and strings) in ``objs`` alone: a dict counts as the multiset of its
    values, its keys' names and order aside; a list or tuple in order; every number, tensor or
    array as float64 values with its shape. So renaming a module, a field, a network's layer or a
    metric, or a type's repr, leaves the line as it was; any changed number changes it."""
    import numpy as np
    import torch

    def h(tag: bytes, *parts: bytes) -> bytes:
        out = hashlib.sha256(tag)
        for part in parts:
            out.update(part)
        return out.digest()

    def array(a: np.ndarray) -> bytes:
        return h(b"a", np.asarray(a.shape, np.int64).tobytes(), np.ascontiguousarray(a, np.float64).tobytes())

    def feed(o) -> bytes:
        if isinstance(o, dict):
            return h(b"d", *sorted(feed(v) for v in o.values()))
        if isinstance(o, (list, tuple)):
            return h(b"l", *(feed(v) for v in o))
        if isinstance(o, torch.Tensor):
            return array(o.detach().cpu().double().numpy())
        if isinstance(o, np.ndarray):
            return feed(o.tolist()) if o.dtype == object else array(o)
        if o is None:
            return h(b"none")
        if isinstance(o, str):
            return h(b"s", o.encode())
        if isinstance(o, bytes):
            return h(b"b", o)
        if isinstance(o, (bool, int, float, np.number, np.bool_)):
            return h(b"n", np.float64(o).tobytes())
        raise TypeError(f"no number to hash in a {type(o).__name__}")

    return h(b"", *(feed(o) for o in objs)).hex()[:16]


def final_file(run: Path) -> Path:
    """A finished run's final checkpoint: ``checkpoints/final.pt`` (a goal-env run before 0.11.0: ``final.pt``)."""
    return next((p for p in (run / "checkpoints" / "final.pt", run / "final.pt") if p.is_file()), run / "final.pt")


def train_digest(r) -> str:
    """A training run: its episodes, evaluations and final network parameters."""
    return digest([(e.step, e.env_index, e.episode_return, e.episode_length) for e in r.episodes],
                  [(v.step, v.returns) for v in r.evaluations],
                  {k: a.acer.model.state_dict() for k, a in r.agents.items()})


def ours(config, *keep):
    """``config`` with 0.9.0's defaults, which since 0.10.0 are novelty-pursuit-plus's settings
    (paper.ours_settings; the defaults are the paper's), but for the settings named in ``keep``
    (``part.field`` or a field: those the line sets itself); unchanged before 0.10.0."""
    try:
        from novelty_pursuit.paper import config_family, ours_settings
        from novelty_pursuit.variants import _with_setting
    except ImportError:
        return config
    for key, value in ours_settings(config_family(config)).items():
        if key not in keep:
            config = _with_setting(config, key, value, "ours")
    return config


def has_paper_rows() -> bool:
    try:
        import novelty_pursuit.paper  # noqa: F401
    except ImportError:
        return False
    return True


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--acting-onednn", action="store_true", help="0.1.0's acting path")
    parser.add_argument("--quick", action="store_true", help="only the lines 0.3.0's script printed")
    parser.add_argument("--mario", action="store_true", help="also a SuperMarioBros run killed and resumed (slow)")
    parser.add_argument("--mario-reward", default=None,
                        help="the Mario run's reward reading (0.4.0's lines: clip; the default: the package's)")
    parser.add_argument("--no-goal-envs", action="store_true", help="no goal-env lines (0.4.0's set)")
    parser.add_argument("--no-mario-lines", action="store_true",
                        help="without the short SuperMarioBros lines that 0.6.0 added")
    args = parser.parse_args()

    from novelty_pursuit.run.driver import ExploreConfig, explore
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.run.driver import TrainConfig, train

    def acer(**kw):
        if "acting_onednn" in ACERConfig.__dataclass_fields__:  # absent before 0.2.0 (always oneDNN)
            kw["acting_onednn"] = args.acting_onednn
        return ACERConfig(**kw)

    start = "learner.replay_start"
    trains = {
        "a2c": ours(TrainConfig(method="vanilla", steps=8000, seed=0, eval_interval=4000, eval_episodes=2,
                                learner=acer(replay_ratio=0.0))),
        "acer": ours(TrainConfig(method="vanilla", steps=14000, seed=0, eval_interval=7000, eval_episodes=2,
                                 learner=acer(replay_start=4000)), start),
        "bonus": ours(TrainConfig(method="bonus", steps=8000, seed=1, eval_interval=4000, eval_episodes=2,
                                  learner=acer(replay_start=4000)), start),
        "novelty-pursuit": ours(TrainConfig(method="novelty-pursuit", steps=16000, seed=2, eval_interval=8000,
                                            eval_episodes=2, learner=acer(replay_start=4000)), start),
    }
    for name, config in trains.items():
        print(name, train_digest(train(config, progress=False)))
    for method in ("novelty-pursuit", "novelty-pursuit-planning-oracle"):
        r = explore(ours(ExploreConfig(method=method, steps=12000, seed=3, learner=acer())), progress=False)
        print("explore", method, digest(r.visits, r.goal_attempts, r.goal_successes))
    if args.quick:
        return
    from novelty_pursuit.config import NoveltyPursuitConfig

    layouts = Path(__file__).resolve().parents[1] / "src" / "novelty_pursuit" / "envs" / "layouts"
    more = {
        "novelty-pursuit her": ours(TrainConfig(method="novelty-pursuit", steps=16000, seed=2, eval_interval=8000,
                                                eval_episodes=2, learner=acer(replay_start=4000),
                                                pursuit=NoveltyPursuitConfig(goal_reward="her")),
                                    start, "pursuit.goal_reward"),
        "novelty-pursuit comb": ours(TrainConfig(env=f"maze:{layouts / 'comb.txt'}", method="novelty-pursuit",
                                                 steps=12000, seed=4, eval_interval=6000, eval_episodes=2,
                                                 learner=acer(replay_start=4000)), start),
    }
    for name, config in more.items():
        print(name, train_digest(train(config, progress=False)))
    for method in ("novelty-pursuit", "novelty-pursuit-planning-oracle", "novelty-pursuit-counts-oracle",
                   "novelty-pursuit-oracles"):
        r = explore(ours(ExploreConfig(method=method, steps=12000, seed=3, learner=acer())), progress=False)
        print("explore queue", method, digest(r.visits, r.queue_goals, r.queue_errors))
    if has_paper_rows():  # the paper's rows (0.10.0): its settings are the defaults
        from novelty_pursuit.variants import with_variant

        for method in ("novelty-pursuit", "novelty-pursuit-planning-oracle", "bonus", "novelty-pursuit-counts-oracle",
                       "novelty-pursuit-oracles", "novelty-pursuit-eq3"):
            r = explore(with_variant(ExploreConfig(steps=12000, seed=3, learner=acer()), method), progress=False)
            print("paper explore", method, digest(r.visits, r.goal_attempts, r.goal_successes, r.queue_goals))
        for method in ("vanilla", "novelty-pursuit", "bonus"):
            config = TrainConfig(method=method, steps=16000, seed=2, eval_interval=8000, eval_episodes=2,
                                 learner=acer(replay_start=4000))
            print("paper", method, train_digest(train(config, progress=False)))
        # paths no other line takes: MEGA's selection on a maze (ours' row), Figure 7's random data
        # and its queue, the overlapped collection and the subprocess envs (each with ours' settings)
        r = explore(with_variant(ExploreConfig(steps=12000, seed=3, learner=acer()), "novelty-pursuit-min-density"),
                    progress=False)
        print("explore min-density", digest(r.visits, r.goal_attempts, r.goal_successes, r.queue_goals))
        r = explore(ExploreConfig(method="random", steps=12000, seed=3, learner=acer()), progress=False)
        print("figure7 random", digest(r.visits, r.queue_goals, r.queue_errors, r.cell_novelty, r.boundary))
        common = dict(steps=8000, eval_interval=4000, eval_episodes=2, learner=acer(replay_start=4000))
        for name, config in (("overlap novelty-pursuit-plus", TrainConfig(method="novelty-pursuit", seed=2,
                                                                          overlap=True, **common)),
                             ("subprocess vanilla", TrainConfig(method="vanilla", seed=1, vector_env="subprocess",
                                                                **common))):
            print(name, train_digest(train(ours(config, start), progress=False)))
    whole, resumed = resumed_run()
    print("novelty-pursuit uninterrupted", whole)
    print("novelty-pursuit resumed", resumed)
    if not args.no_mario_lines:
        for name, config in mario_trains(args.mario_reward).items():
            print(name, train_digest(train(config, progress=False)))
    if args.mario:
        reading = ("--mario-reward", args.mario_reward) if args.mario_reward else ()
        whole, resumed = resumed_run(MARIO_RESUME + reading, kill_at=800)
        print("mario novelty-pursuit uninterrupted", whole)
        print("mario novelty-pursuit resumed", resumed)
    if args.no_goal_envs:
        return
    for name, value in goal_env_digests():
        print(name, value)


def goal_env_digests():
    """The DDPG family: Figure 4's methods on the four-sphere task with A.5's DDPG, and
    novelty-pursuit with the preset learner, alone and with pi_e leading pi_g, both with pi_g on
    HER's reward, and with pi_g on Eq. 3 (pi_e's evaluations, pi_g's goal outcomes, pi_e's final
    parameters); novelty-pursuit exploring FetchReach-v4 and PointMaze's U-maze, pi_g on HER's
    reward alone and with the experienced-path shaping (visits, goal outcomes, the queue's goals)."""
    import tempfile

    from novelty_pursuit.run.checkpoint import load_checkpoint
    from novelty_pursuit.config import ExploreConfig, TrainConfig
    # 0.11.0: one TrainConfig, the sphere task's settings in its task part (``task.``)
    def GoalTrainConfig(**kwargs):
        return TrainConfig(env="fetch-reach-spheres", **kwargs)

    HERConfig = TrainConfig
    from novelty_pursuit.run.driver import train
    from novelty_pursuit.run.driver import explore

    try:
        from novelty_pursuit.variants import with_variant
    except ImportError:  # before 0.6.0: no named variants, and its bonus read the achieved goal
        def with_variant(config, label):
            return dataclasses.replace(config, method="bonus" if label == "bonus-achieved-goal" else label)

    # A.5's DDPG for pi_e, named where the learner is a setting (0.7.0's preset is td3-nstep)
    fields = GoalTrainConfig().task.__dataclass_fields__
    paper = {"pi_e_learner": "paper"} if "pi_e_learner" in fields else {}
    # and pi_g on HER's sparse reward, named where it is a setting (the default but at 0.8.0)
    her = {"pi_g_reward": "her"} if "pi_g_reward" in fields else {}
    rows = [(m, m, paper) for m in ("vanilla", "bonus", "bonus-achieved-goal")]
    rows += [("novelty-pursuit", "novelty-pursuit", {**paper, **her})]
    if "pi_e_learner" in fields and "pi_e_leads" in fields:
        rows += [("novelty-pursuit td3-nstep", "novelty-pursuit", {"pi_e_learner": "td3-nstep", **her}),
                 ("novelty-pursuit td3-nstep pi_e leads", "novelty-pursuit", {"pi_e_learner": "td3-nstep",
                                                                               "pi_e_leads": 25, **her})]
    if her:  # td3-nstep for pi_e, A.5's Eq. 3 and the env's rewards for pi_g (0.8.0's default)
        rows += [("novelty-pursuit td3-nstep eq3", "novelty-pursuit", {"pi_e_learner": "td3-nstep",
                                                                        "pi_g_reward": "shaping"})]
    for name, method, learner in rows:
        with tempfile.TemporaryDirectory() as tmp:
            config = with_variant(GoalTrainConfig(steps=2000, seed=6, eval_interval=1000, eval_episodes=4), method)
            config = ours(config, *(f"task.{k}" for k in learner))
            config = dataclasses.replace(config, task=dataclasses.replace(config.task, **learner))
            r = train(config, Path(tmp) / "run", progress=False)
            model = load_checkpoint(final_file(Path(tmp) / "run"))["model"]
            yield (f"goal-env {name}", digest([(e.step, e.returns, e.spheres) for e in r.evaluations],
                                              r.goal_attempts, r.goal_successes, model))
    # explore's pi_g on HER's reward alone, named where the shaping is a setting (0.9.0's default is
    # experience: its lines follow); PointMaze is a goal env with walls and 300-step episodes
    # (DDPGConfig.schedule_horizon scales the cycle)
    sparse = {"pi_g_shaping": "none"} if "pi_g_shaping" in ExploreConfig.__dataclass_fields__ else {}
    envs = (("gym:FetchReach-v4", 2000, 7), ("gym:PointMaze_UMaze-v3", 4800, 9))
    rows = [("novelty-pursuit", *envs[0], sparse), ("PointMaze", *envs[1], sparse)]
    if sparse:  # pi_g with Eq. 3 over experienced paths added to HER's reward
        rows += [("experience", *envs[0], {"pi_g_shaping": "experience"}),
                 ("PointMaze experience", *envs[1], {"pi_g_shaping": "experience"})]
    for name, env, steps, seed, shaping in rows:
        r = explore(ours(ExploreConfig(env=env, method="novelty-pursuit", steps=steps, seed=seed, **shaping),
                         *shaping), progress=False)
        yield f"goal-env explore {name}", digest(r.visits, r.goal_attempts, r.goal_successes, r.queue_goals)
    if has_paper_rows():  # the paper's rows (0.10.0): RND on the observation, baselines' HER for pi_g and pi_e
        for name, env, steps, seed in (("FetchReach", *envs[0]), ("PointMaze", *envs[1])):
            r = explore(ExploreConfig(env=env, method="novelty-pursuit", steps=steps, seed=seed), progress=False)
            yield f"paper goal-env explore {name}", digest(r.visits, r.goal_attempts, r.goal_successes, r.queue_goals)
        for method in ("vanilla", "bonus", "novelty-pursuit"):
            with tempfile.TemporaryDirectory() as tmp:
                r = train(GoalTrainConfig(method=method, steps=2000, seed=6, eval_interval=1000, eval_episodes=4),
                          Path(tmp) / "run", progress=False)
                model = load_checkpoint(final_file(Path(tmp) / "run"))["model"]
                yield (f"paper goal-env {method}", digest([(e.step, e.returns, e.spheres) for e in r.evaluations],
                                                          r.goal_attempts, r.goal_successes, model))
    # DDPG + HER alone on FetchReach-v4's own goals (her_training.py): its curve and final actor-critic
    with tempfile.TemporaryDirectory() as tmp:
        her = train(HERConfig(env="gym:FetchReach-v4", steps=2000, seed=8), Path(tmp) / "run", progress=False)
        curve = [{k: v for k, v in row.items() if k != "steps_per_s"} for row in her.curve]
        yield "ddpg+her FetchReach-v4", digest(curve, load_checkpoint(final_file(Path(tmp) / "run"))["model"])


def mario_trains(reading: str | None) -> dict:
    """Short SuperMarioBros-1-1 runs long enough for the replay to run (2 envs, rollouts of 20,
    replay from 200 stored transitions): novelty-pursuit (pi_g, pi_e, RND on the tile) and the
    bonus (RND on frames)."""
    from novelty_pursuit.config import NoveltyPursuitConfig, TrainConfig
    from novelty_pursuit.learners.acer import ACERConfig

    acer = ACERConfig(num_envs=2, rollout_length=20, replay_start=200, buffer_size=2000, learning_rate=2.5e-4,
                      lr_schedule="constant", entropy_coef=0.10)
    common = dict(env="mario-1-1", seed=1, max_episode_steps=100, eval_interval=800, eval_episodes=1,
                  final_eval_episodes=1, learner=acer, **({"mario_reward": reading} if reading else {}))
    kept = ("learner.buffer_size", "learner.replay_start")  # the line's own, where ours' differ
    lines = {
        "mario novelty-pursuit": ours(TrainConfig(method="novelty-pursuit", steps=1600, **common,
                                                  pursuit=NoveltyPursuitConfig(queue_size=20, env_reward_weight=2.0,
                                                                               goal_reward="shaping")), *kept),
        "mario bonus": ours(TrainConfig(method="bonus", steps=800, **common,
                                        pursuit=NoveltyPursuitConfig(bonus_coef=1.0)), *kept),
    }
    if has_paper_rows():  # the paper's row on Mario (0.10.0): RND's CNN on the newest frame (A.4)
        lines["paper mario novelty-pursuit"] = TrainConfig(
            method="novelty-pursuit", steps=1600, **common,
            pursuit=NoveltyPursuitConfig(queue_size=20, env_reward_weight=2.0, goal_reward="shaping",
                                         rnd_inputs="frame"))
    return lines


# a short SuperMarioBros-1-1 run: 2 envs, episodes of at most 100 steps, a checkpoint every 400;
# without --overlap, Mario's preset since 0.6.5, so that its lines stay comparable with earlier ones
MARIO_RESUME = ("--no-overlap", "--env", "mario-1-1", "--steps", "1200", "--seed", "1", "--max-episode-steps", "100",
                "--checkpoint-interval", "400", "--eval-interval", "600", "--eval-episodes", "1", "--final-eval-episodes",
                "1", "--hyperparams", "num_envs=2", "rollout_length=20", "replay_start=200", "buffer_size=2000")


def resumed_run(settings: tuple[str, ...] = ("--steps", "12000", "--seed", "5", "--checkpoint-interval", "4000",
                                              "--hyperparams", "replay_start=4000"), kill_at: int = 8000) -> tuple[str, str]:
    """A novelty-pursuit run, once straight through and once killed (SIGKILL) after its
    checkpoint at step ``kill_at`` and resumed: the hashes of final parameters and
    metrics.csv (equal)."""
    import signal
    import subprocess
    import sys
    import tempfile
    import time

    from novelty_pursuit.run.checkpoint import load_checkpoint

    def fingerprint(out: Path) -> str:
        state = load_checkpoint(out / "checkpoints" / "final.pt")
        rows = (out / "metrics.csv").read_text().splitlines()[1:]  # the values, not the header's names
        return digest({k: state[k] for k in ("model", "pi_g_model")}, rows)

    with tempfile.TemporaryDirectory() as tmp:
        # 0.9.0's novelty-pursuit is novelty-pursuit-plus since 0.10.0
        method = "novelty-pursuit-plus" if has_paper_rows() else "novelty-pursuit"
        cmd = [sys.executable, "-m", "novelty_pursuit.cli", "train", "--method", method, *settings,
               "--no-progress", "--out"]
        subprocess.run([*cmd, str(Path(tmp) / "whole")], check=True, stdout=subprocess.DEVNULL)
        out = Path(tmp) / "run"
        proc = subprocess.Popen([*cmd, str(out)], stdout=subprocess.DEVNULL)
        while not (out / "checkpoints" / f"step_{kill_at:08d}.pt").exists() and proc.poll() is None:
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        subprocess.run([sys.executable, "-m", "novelty_pursuit.cli", "train", "--resume", "--out", str(out),
                        "--no-progress"], check=True, stdout=subprocess.DEVNULL)
        return fingerprint(Path(tmp) / "whole"), fingerprint(out)


if __name__ == "__main__":
    main()
