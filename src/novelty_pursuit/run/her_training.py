"""DDPG + HER on a goal-based gymnasium env, baselines' ``her/her.py`` ``train`` (A.5) through
the run's one loop (``loop.run_turns``): per epoch ``n_cycles`` cycles, each one episode in
every env, stored whole, then ``n_batches`` updates on HER batches and one Polyak step of the
target networks; after each epoch ``n_test_rollouts`` test episodes per env with the
deterministic actor. The success rate is the share of episodes whose last step reached the
desired goal: ``info["is_success"]`` (Fetch), ``info["success"]`` (PointMaze, AntMaze), else
the goal test of the env's threshold.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

import novelty_pursuit.run.streams as streams
from novelty_pursuit.envs.goal_env import DEFAULT_BIN_SIZE, GoalEnvAdapter, open_adapter
from novelty_pursuit.learners.agents import ReplayDDPG
from novelty_pursuit.run.collect import EpisodeCollector
from novelty_pursuit.run.checkpoint import save_checkpoint
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.loop import RunState, Schedule
from novelty_pursuit.run.measure import Evaluation, TrainResult
from novelty_pursuit.options import SEED_MAX
from novelty_pursuit.run.evaluate import test_episodes
from novelty_pursuit.run.run_dir import RUN_ARTIFACTS, open_run_outputs, save_png

# the files a run writes
HER_ARTIFACTS = (*RUN_ARTIFACTS, "success.png")


class HERSide:
    """DDPG + HER as the run's loop drives it (``loop.Side``): a turn is one cycle, an episode in
    every env with exploration noise and random actions, stored whole, then ``n_batches``
    updates on HER batches and the cycle's Polyak step. It keeps the cycles' train success and
    losses until the next test."""

    name = "ddpg+her"

    def __init__(self, collector: EpisodeCollector, agent: ReplayDDPG):
        self.collector, self.agent = collector, agent
        self.success: list[float] = []
        self.losses: list[dict] = []

    def collect(self):
        # the loop records no training episode of DDPG + HER: its curve is the tests' success
        return self.collector.collect(lambda o, ag, g: self.agent.ddpg.act(o, g, explore=True))[0], []

    def learn(self, episode, progress: float) -> None:
        self.agent.store(episode["obs"], episode["achieved"], episode["desired"], episode["actions"])
        self.success.append(episode["success"].mean())
        self.losses.append(self.agent.learn())

    def learn_from_other(self, batch, progress: float) -> None:
        pass

    def goal_outcomes(self):
        return None


class HERRun(RunState):
    """A DDPG + HER run: its learner, its envs and its tester, its epochs' curve. It keeps no
    resume point (these runs are short: FetchReach's 10K steps take about a minute)."""

    artifacts = HER_ARTIFACTS
    resumable = False

    @staticmethod
    def env(config: TrainConfig):
        return open_adapter(config.env, DEFAULT_BIN_SIZE, config.env_kwargs)

    @staticmethod
    def check_resumable(config: TrainConfig) -> None:
        raise NoveltyPursuitError("DDPG + HER runs keep no resume point; start the run again with force")

    def __init__(self, config: TrainConfig, adapter: GoalEnvAdapter):
        torch.manual_seed(config.seed)
        act_rng = streams.rng(config.seed, streams.GOAL_ACTIONS)
        replay_rng = streams.rng(config.seed, streams.GOAL_REPLAY)
        cfg, T = config.learner, adapter.horizon
        self.config, self.adapter, self.gamma = config, adapter, cfg.discount(T)
        self.agent = ReplayDDPG.for_env(adapter, cfg, self.gamma, adapter.reward_range, act_rng, replay_rng,
                                        device=config.device)
        self.side = HERSide(EpisodeCollector(adapter, cfg.num_envs, config.seed), self.agent)
        self.tester = EpisodeCollector(adapter, cfg.num_envs, config.seed + SEED_MAX // 2)
        # cycles until the budget is spent (the last one may pass it by less than a cycle); an
        # epoch (a test) every n_cycles, and one after the last cycle
        cycle = T * cfg.num_envs
        cycles = -(-config.steps // cycle)
        self.epochs = -(-cycles // cfg.n_cycles)
        self.schedule = Schedule(cycles * cycle, eval_interval=cfg.n_cycles * cycle)
        super().__init__(self.schedule)
        self.next_eval = self.schedule.eval_interval  # baselines tests after each epoch, not before the first
        self.curve: list[dict] = []
        self.learners = {"ddpg": self.agent}
        self.start = time.perf_counter()

    def open_outputs(self, out: Path | None, config: TrainConfig, resume: bool):
        """``config.json`` with what the run derives (the discount, horizon, epochs and goal space);
        metrics.csv holds each epoch's test episodes, summary.json's ``curve`` the epochs."""
        return open_run_outputs(out, {**config.to_dict(), "gamma": self.gamma, "horizon": self.adapter.horizon,
                                      "epochs": self.epochs, "goal_space": self.adapter.goal_space.describe()}, None)

    def total_steps(self) -> int:
        return self.side.collector.env_steps

    def sides(self):
        return self.side, None

    def evaluate(self, episodes: int) -> Evaluation:
        """An epoch's end: the deterministic actor's success over n_test_rollouts per env."""
        side, agent = self.side, self.agent
        tests = test_episodes(self.tester, lambda o, ag, g: agent.ddpg.act(o, g, explore=False),
                              self.config.learner.n_test_rollouts * len(self.tester.envs))
        steps, successes = side.collector.env_steps, tests["success"]
        row = {"epoch": len(self.curve), "env_steps": steps, "test_success": float(np.mean(successes)),
               "train_success": float(np.mean(side.success)),
               "critic_loss": float(np.mean([l["critic_loss"] for l in side.losses])),
               # with TD3's delayed actor a cycle may report no actor loss (learners/ddpg.py)
               "actor_loss": float(np.mean([l["actor_loss"] for l in side.losses if "actor_loss" in l] or [np.nan])),
               "steps_per_s": steps / (time.perf_counter() - self.start)}
        side.success, side.losses = [], []
        self.curve.append(row)
        return Evaluation(steps, tests["returns"], [self.adapter.horizon] * len(successes), True, successes=successes)

    def postfix(self) -> dict:
        return {"test_success": f"{self.curve[-1]['test_success']:.2f}"} if self.curve else {}

    def close(self) -> None:
        self.side.collector.close()
        self.tester.close()

    def result(self, config: TrainConfig, out: Path | None, resumed_at: int, wall_time: float) -> TrainResult:
        return TrainResult(config, self.evaluations, self.total_steps(), out, agents={"reported": self.agent},
                           wall_time=wall_time, curve=self.curve)

    def finish(self, config: TrainConfig, out: Path, result: TrainResult) -> None:
        save_checkpoint(out / self.final_file, config.to_dict(), result.steps,
                        {"kind": "ddpg-her", "model": self.agent.ddpg.state_dict()})
        _plot_success(self.curve, out / "success.png", f"DDPG+HER on {config.env}, seed {config.seed}")


def _plot_success(curve: list[dict], path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5, 3.5))
    ax.plot([r["env_steps"] for r in curve], [r["test_success"] for r in curve], marker="o")
    ax.set_xlabel("environment steps")
    ax.set_ylabel("test success rate")
    ax.set_ylim(-0.02, 1.02)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    save_png(fig, path, dpi=110)
    plt.close(fig)

