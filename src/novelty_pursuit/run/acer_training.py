"""Every method with ACER on a discrete env (Sections 4.3, 5.2, 5.3; the mazes, MiniGrid,
SuperMarioBros): the run state the one driver (``train.py``) runs, composed of the env's
vector envs, an explorer (``exploration.py``) and, for novelty-pursuit, the exploitation
policy pi_e.

- ``vanilla``: ACER with entropy regularisation; ``bonus``: ACER on r + beta * RND bonus.
  The reported policy is the one that acts.
- ``novelty-pursuit``: pi_g explores (Algorithm 1) in one set of N envs while pi_e, an ACER
  policy without goal input, acts in another set of N; rollouts alternate, so exactly half
  of all environment steps are pi_e's (A.5). pi_e learns off-policy from every rollout of
  both, with environment rewards only; pi_g learns from its own with goal plus environment
  rewards. The reported policy is pi_e (Section 5.3).

Every method takes one ACER iteration of its reported policy per rollout of T x N steps
(one update on the rollout, Poisson(replay_ratio) on replay), so budgets of samples and of
policy updates are the same across methods, as the paper requires.
"""

from __future__ import annotations

import contextlib
from pathlib import Path

import numpy as np
import torch

import novelty_pursuit.run.streams as streams
from novelty_pursuit.learners.agents import ReplayACER
from novelty_pursuit.run.collect import RolloutCollector
from novelty_pursuit.run.checkpoint import save_checkpoint
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.envs import resolve_task
from novelty_pursuit.envs.layout import read_layout_text
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.evaluate import Evaluator
from novelty_pursuit.pursuit.exploitation import ExploitationSide
from novelty_pursuit.run.exploration import STATS_EVERY, Explorer, make_explorer, rollout_goals
from novelty_pursuit.run.loop import RunState, Schedule
from novelty_pursuit.run.measure import Evaluation, TrainResult, visit_counter, write_visits_csv
from novelty_pursuit.learners.networks import build_model
from novelty_pursuit.report.plotting import plot_learning_curve
from novelty_pursuit.registry import MAZE_PREFIX
from novelty_pursuit.run.run_dir import RUN_ARTIFACTS, read_metrics



class ACERRun(RunState):
    """Everything an ACER run changes as it goes (policies, optimisers, replays, RND, queue, the
    vector envs, every random stream, counters, the episodes so far)."""

    artifacts = RUN_ARTIFACTS

    @staticmethod
    def checked(config: TrainConfig) -> TrainConfig:
        return config.resolved()

    @staticmethod
    def env(config: TrainConfig):
        return contextlib.nullcontext(resolve_task(config.env, config.max_episode_steps, config.mario_reward))

    @staticmethod
    def check_resumable(config: TrainConfig) -> None:
        if not resolve_task(config.env, config.max_episode_steps).resumable:
            raise NoveltyPursuitError(f"a run on {config.env} cannot resume: its env's state cannot be saved; start "
                                      "it again with --force")

    def __init__(self, config: TrainConfig, task):
        cfg = config.learner
        torch.manual_seed(config.seed)
        act_rng, replay_rng = streams.rng(config.seed, streams.ACTIONS), streams.rng(config.seed, streams.REPLAY)
        self.config, self.goal_space = config, task.goal_space
        self.schedule = Schedule(config.steps, config.eval_interval, config.eval_episodes,
                                 config.final_eval_episodes, config.checkpoint_interval, STATS_EVERY)
        super().__init__(self.schedule, np.zeros(self.goal_space.visit_shape, np.int64))  # Figures 6 and 8
        self.pursuit = config.method == "novelty-pursuit"
        envs = task.make_vector_env(cfg.num_envs, config.vector_env)
        self.collector = RolloutCollector(envs, cfg.rollout_length, seed=config.seed)
        self.explorer = make_explorer(config.explore_config(), self.collector, task, act_rng, replay_rng,
                                      "pi_g" if self.pursuit else config.method)
        self.exploit_collector = self.exploit_rng = self.pi_e = None
        if self.pursuit:  # pi_e: its own envs (seeded apart from pi_g's), network, replay and streams
            exploit_envs = task.make_vector_env(cfg.num_envs, config.vector_env)
            self.exploit_collector = RolloutCollector(exploit_envs, cfg.rollout_length, seed=config.seed + 10_000)
            self.exploit_rng = streams.rng(config.seed, streams.PI_E_ACTIONS)
            self.pi_e = ReplayACER(build_model(envs, cfg.observe_direction).to(config.device), cfg,
                                   streams.rng(config.seed, streams.PI_E_REPLAY), frame_stack=task.frame_stack)
        if config.overlap:  # acting beside the updates: oneDNN's process-wide switch is left alone
            for learner in (self.pi_e, self.explorer.learner, self.explorer.policy_learner):
                if learner is not None:
                    learner.acer.switch_onednn = False
        # read once, as the run starts: every checkpoint stores the maze it was trained on
        self.layout_record = _layout_record(config.env)
        self.resumable, self.overlap = task.resumable, config.overlap
        self.torch_rng = torch.get_rng_state()

    @property
    def reported(self) -> ReplayACER:
        return self.pi_e if self.pursuit else self.explorer.policy_learner

    @property
    def learners(self) -> dict:
        return {"acer/pi_e": self.pi_e, "acer/pi_g": self.explorer.learner} if self.pursuit \
            else {f"acer/{self.config.method}": self.reported}

    @property
    def count_visits(self):
        return visit_counter(self.goal_space, rollout_goals)

    def total_steps(self) -> int:
        """The run's environment steps: those of the turns taken (with overlap, the turn
        collected ahead is not yet one of them)."""
        collected = self.collector.env_steps + (self.exploit_collector.env_steps if self.pursuit else 0)
        return collected - self.ahead

    def sides(self) -> tuple[Explorer, ExploitationSide | None]:
        pi_e = ExploitationSide(self.exploit_collector, self.pi_e, self.exploit_rng, self.explorer.learner) \
            if self.pursuit else None
        return self.explorer, pi_e

    def evaluate(self, episodes: int) -> Evaluation:
        if getattr(self, "_evaluator", None) is None:  # its own env, made as the run (re)starts
            self._evaluator = Evaluator(self.config)
        return self._evaluator(self.reported.acer.model, self.total_steps(), episodes)

    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "_evaluator"}

    def step_checkpoint(self, out: Path, name: str) -> None:
        extra = {"pi_g_model": self.explorer.learner.acer.model.state_dict()} \
            if self.pursuit and self.explorer.learner else {}
        save_checkpoint(out / "checkpoints" / name, self.config.to_dict(), self.total_steps(),
                        {**self.reported.state_dict(), **extra, **self.layout_record})

    def close(self) -> None:
        self.collector.envs.close()
        if self.pursuit:
            self.exploit_collector.envs.close()

    def result(self, config: TrainConfig, out: Path | None, resumed_at: int, wall_time: float) -> TrainResult:
        agents = {"reported": self.reported}
        steps_by_policy = {config.method: self.collector.env_steps}
        if self.pursuit:
            agents["pi_g"] = self.explorer.learner
            steps_by_policy = {"pi_g": self.collector.env_steps, "pi_e": self.exploit_collector.env_steps}
        return TrainResult(config, self.evaluations, self.total_steps(), out, self.episodes, agents, steps_by_policy,
                           resumed_at, self.visits, self.explorer.attempts, self.explorer.successes, wall_time)

    def finish(self, config: TrainConfig, out: Path, result: TrainResult) -> None:
        self.step_checkpoint(out, "final.pt")
        plot_learning_curve(read_metrics(out / "metrics.csv"), out / "learning_curve.png",
                            f"{config.method} on {config.env}, seed {config.seed}")
        if result.visits is not None:
            write_visits_csv(out / "visits.csv", result.visits, result.visits > 0)


def _layout_record(env: str) -> dict:
    """A custom maze's layout text, stored in its checkpoints: ``evaluate`` then plays the
    maze the policy was trained on, wherever it runs and whatever became of the file."""
    if not env.startswith(MAZE_PREFIX):
        return {}
    return {"layout_text": read_layout_text(env[len(MAZE_PREFIX):])}
