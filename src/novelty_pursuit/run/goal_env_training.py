"""Figure 4's methods on a continuous env without a goal of its own (the four-sphere FetchReach,
A.3): the exploitation policy pi_e is DDPG on the env's rewards (A.5), and the methods differ
in what collects its experience.

- ``vanilla``: pi_e collects everything, with DDPG's Gaussian action noise (Section 5.3), the
  exploration pi_e has in every method (``pi_e_random_eps`` adds baselines' random actions);
- ``bonus``: the same, its rewards r + the exploration bonus of ``bonus.py`` (RND on the next
  observation, normalised and clipped; A.5: beta = 0.01);
- ``novelty-pursuit``: cycles alternate between pi_e and the goal-conditioned pi_g (DDPG + HER,
  goals from the queue of novel achieved goals, random actions past the boundary), so pi_e
  interacts for half the samples and learns off-policy from all of them (Section 4.2).

The methods are parts run by the one loop of every method (``loop.py``): vanilla's and bonus's
explorer is pi_e itself (``RewardLearnerSide``), novelty-pursuit's is the goal pursuit of
``goal_exploration.GoalPursuitExplorer`` with pi_e as the other side. A turn is a cycle (one
episode in each of ``num_envs`` envs) and ends with pi_e's ``n_batches`` updates (and pi_g's);
reported returns are pi_e's deterministic test episodes.
"""

from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
import torch

import novelty_pursuit.run.streams as streams
from novelty_pursuit.learners.agents import ReplayDDPG, check_value_bound
from novelty_pursuit.pursuit.bonus import BONUS_CLIP, ExplorationBonus
from novelty_pursuit.run.checkpoint import save_checkpoint
from novelty_pursuit.run.collect import EpisodeCollector
from novelty_pursuit.run.evaluate import test_episodes
from novelty_pursuit.envs.goal_env import GoalEnvAdapter, open_adapter
from novelty_pursuit.pursuit.exploitation import RewardLearnerSide
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.run.goal_exploration import GoalPursuitExplorer
from novelty_pursuit.pursuit.goal_rewards import EuclideanShaping, no_goal_reward
from novelty_pursuit.pursuit.goal_selection import ValueCutoff, goal_tracker
from novelty_pursuit.run.loop import RunState, Schedule
from novelty_pursuit.run.measure import Evaluation, TrainResult
from novelty_pursuit.pursuit.novelty import RND, GoalNovelty
from novelty_pursuit.options import SEED_MAX
from novelty_pursuit.run.run_dir import RECORD, MetricsWriter

# the files a run writes (checkpoints/final.pt once finished)
ARTIFACTS = (RECORD, "config.json", "metrics.csv", "tensorboard", "summary.json", "checkpoints")


def _evaluate(collector: EpisodeCollector, pi_e: ReplayDDPG, episodes: int, step: int,
              offsets: np.ndarray | None = None) -> Evaluation:
    """pi_e's deterministic episodes (``offsets``: the perturbed starts); an episode succeeds when
    it catches a sphere."""
    tests = test_episodes(collector, lambda o, ag, g: pi_e.act(o, np.zeros((len(o), 0)), explore=False), episodes,
                          offsets)
    return Evaluation(step, tests["returns"], [collector.adapter.horizon] * len(tests["returns"]),
                      successes=[s > 0 for s in tests["spheres"]], spheres=tests["spheres"], starts=tests["starts"])


class GoalRun(RunState):
    """Everything a goal-env run changes (learners, replays, RND, queue, envs, random streams,
    counters), pickled between turns, when every env's episode has ended."""

    artifacts = ARTIFACTS

    @staticmethod
    def env(config: TrainConfig):
        return open_adapter(config.env, config.bin_size, config.env_kwargs,
                            check=functools.partial(check_value_bound, config.learner))

    def __init__(self, config: TrainConfig, adapter: GoalEnvAdapter):
        torch.manual_seed(config.seed)
        rng = {name: streams.rng(config.seed, entry) for name, entry in streams.GOAL_TRAIN.items()}
        cfg, p, T, method = config.learner, config.pursuit, adapter.horizon, config.method
        self.config = config
        gamma = cfg.discount(T)
        env_range = adapter.task_reward_range
        reward_range = (env_range[0], env_range[1] + (p.bonus_coef * BONUS_CLIP if method == "bonus" else 0.0))
        # pi_e reads the observation alone: the task has no goal of its own
        pi_e_cfg = config.pi_e_ddpg()
        self.pi_e = ReplayDDPG.for_env(adapter, pi_e_cfg, gamma, reward_range, rng["pi_e act"], rng["pi_e replay"],
                                       goal_conditioned=False, device=config.device,
                                       bound_slack=(reward_range[1] - env_range[1]) / (1.0 - gamma))
        # value_bound and n_step are of the env's return, which pi_e, vanilla and bonus learn;
        # pi_g's critic learns its goal reward, relabelled by HER
        cfg = cfg.for_goal_reward()
        pursue = method == "novelty-pursuit"
        w = p.env_reward_weight
        shaping, goal_reward, goal_range = None, None, adapter.reward_range  # Eq. 2 as the env pays it, HER
        if config.task.pi_g_reward == "shaping":  # A.5: Eq. 3's shaping and the env's rewards
            shaping, goal_reward = EuclideanShaping(adapter.goal_space), no_goal_reward
            goal_range = (-shaping.bound, shaping.bound)
            # baselines' action penalty is sized to HER's -1 a step; Eq. 3 pays distance, about
            # eps a step at most, so the penalty follows it (unscaled, pi_g learns to keep still)
            cfg = dataclasses.replace(cfg, action_l2=cfg.action_l2 * adapter.goal_space.threshold)
        pi_g_range = (goal_range[0] + w * min(env_range[0], 0.0), goal_range[1] + w * env_range[1])
        pi_g = ReplayDDPG.for_env(adapter, cfg, gamma, pi_g_range, rng["pi_g act"], rng["pi_g replay"],
                                  env_reward_weight=w, device=config.device, shaping=shaping,
                                  goal_reward=goal_reward) if pursue else None

        def goal_novelty():
            return GoalNovelty(config.seed, p.rnd_learning_rate, adapter.goal_space, p.rnd_inputs, config.device,
                               cfg.precision, adapter.obs_dim)

        if pursue:  # MEGA's cut-off, where goals are chosen so: a shaped value is no reachability
            cutoff = ValueCutoff(pi_g.ddpg.value, pi_g_range, gamma, T) if shaping is None else None
            tracker = goal_tracker(p, goal_novelty, adapter.goal_space, config.seed, cutoff)
        elif method == "bonus" and p.bonus_inputs == "achieved-goal":
            rnd = goal_novelty()
        elif method == "bonus":  # the paper's bonus: RND on the observation (bonus.py)
            rnd = RND(config.seed, p.rnd_learning_rate, inputs="observation", goal_dim=adapter.obs_dim,
                      device=config.device, precision=cfg.precision)
        else:
            rnd = None
        self.collector = EpisodeCollector(adapter, cfg.num_envs, config.seed)  # pi_e and pi_g share the envs
        self.tester = EpisodeCollector(adapter, cfg.num_envs, config.seed + SEED_MAX // 2)
        if pursue:
            self.explorer = GoalPursuitExplorer(self.collector, adapter, tracker, pi_g, rng["pi_g act"], rng["goals"],
                                                "pi_g", self.pi_e, config.task.pi_e_leads,
                                                rng["pi_e leads"])
            self.pi_e_side = RewardLearnerSide(self.collector, self.pi_e, "pi_e")
        else:
            bonus = ExplorationBonus(rnd, p.bonus_coef, cfg.num_envs, gamma) if method == "bonus" else None
            self.explorer = RewardLearnerSide(self.collector, self.pi_e, method, bonus, p.bonus_inputs)
            self.pi_e_side = None
        self.schedule = Schedule(config.steps, config.eval_interval, config.eval_episodes,
                                 config.final_eval_episodes, config.checkpoint_interval)
        super().__init__(self.schedule)
        self.resumable = adapter.resumable
        self.learners = {"ddpg/pi_e": self.pi_e}
        self.perturbed = None
        self.torch_rng = torch.get_rng_state()

    def total_steps(self) -> int:
        return self.collector.env_steps

    def sides(self):
        return self.explorer, self.pi_e_side

    def evaluate(self, episodes: int) -> Evaluation:
        return _evaluate(self.tester, self.pi_e, episodes, self.total_steps())

    def postfix(self) -> dict:
        return {"spheres": f"{np.mean(self.evaluations[-1].spheres):.1f}"}

    def after_training(self, writer: MetricsWriter | None) -> None:
        """The sphere task's second final evaluation: pi_e's deterministic episodes from starts
        moved by seeded gripper offsets, uniform in +-``eval_start_jitter`` per axis (drawn from
        the run's stream [seed, 7], in envs of their own made after training, so nothing of
        training or of the first evaluation changes). None where the env has no such start."""
        config, adapter = self.config, self.collector.adapter
        jitter = config.task.eval_start_jitter
        if jitter == 0:
            return
        rng = streams.rng(config.seed, streams.EVAL_STARTS)
        offsets = rng.uniform(-jitter, jitter, (config.final_eval_episodes, 3))
        collector = EpisodeCollector(adapter, config.learner.num_envs, config.seed + SEED_MAX // 2 + 1)
        try:
            self.perturbed = _evaluate(collector, self.pi_e, config.final_eval_episodes, self.total_steps(), offsets)
        finally:
            collector.close()
        if writer is not None:
            p = self.perturbed
            writer.evaluation(p.step, p.returns, p.lengths, "pi_e", "eval-perturbed", p.successes)

    def close(self) -> None:
        self.collector.close()
        self.tester.close()
        self.collector.adapter.close()  # a resumed run's own (closing twice is harmless)

    def result(self, config: TrainConfig, out: Path | None, resumed_at: int, wall_time: float) -> TrainResult:
        pursuit = self.pi_e_side is not None
        attempts, successes = (self.explorer.attempts, self.explorer.successes) if pursuit else (0, 0)
        return TrainResult(config, self.evaluations, self.total_steps(), out, self.episodes, {"reported": self.pi_e},
                           {}, resumed_at, goal_attempts=attempts, goal_successes=successes, wall_time=wall_time,
                           perturbed=self.perturbed)

    def finish(self, config: TrainConfig, out: Path, result: TrainResult) -> None:
        save_checkpoint(out / self.final_file, config.to_dict(), self.evaluations[-1].step,
                        {"kind": "goal-env-pi_e", "model": self.pi_e.state_dict()})
