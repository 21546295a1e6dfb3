"""Figure 4's methods on a continuous env without a goal of its own (the four-sphere FetchReach,
A.3): the exploitation policy pi_e is DDPG on the env's rewards (A.5), and the methods differ
in what collects its experience.

- ``vanilla``: pi_e collects everything, with DDPG's Gaussian action noise (Section 5.3), the
  exploration pi_e has in every method (``pi_e_random_eps`` adds baselines' random actions);
- ``bonus``: the same, its rewards r + beta * b / sigma with b the RND error of the next
  state's achieved goal and sigma the running std of its discounted sum (A.5: beta = 0.01);
- ``novelty-pursuit``: cycles alternate between pi_e and the goal-conditioned pi_g (DDPG + HER,
  goals from the queue of novel achieved goals, random actions past the boundary), so pi_e
  interacts for half the samples and learns off-policy from all of them (Section 4.2).

Every cycle (one episode in each of ``num_envs`` envs) ends with pi_e's ``n_batches`` updates
(and pi_g's); reported returns are pi_e's deterministic test episodes.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from novelty_pursuit.agents import ReplayDDPG
from novelty_pursuit.checkpoint import save_checkpoint
from novelty_pursuit.config import GOAL_TRAIN_METHODS, GoalTrainConfig  # defined there; importable from here
from novelty_pursuit.envs.goal_env import GoalEnvAdapter
from novelty_pursuit.exploration import IntrinsicRewardNormaliser
from novelty_pursuit.goal_exploration import GoalNovelty, GoalPursuitExplorer
from novelty_pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.her_training import EpisodeCollector, goal_run
from novelty_pursuit.loop import Outputs, RunCounters, Schedule, run_turns
from novelty_pursuit.train import Evaluation as _Evaluation
from novelty_pursuit.options import SEED_MAX
from novelty_pursuit.run_dir import MetricsWriter, write_json

ARTIFACTS = ("config.json", "metrics.csv", "tensorboard", "summary.json", "final.pt")
BONUS_CLIP = 5.0  # normalised bonuses above this are cut, so that the critic's return range is known


@dataclass
class Evaluation(_Evaluation):
    """The mazes' evaluation record, with the spheres each episode caught."""

    spheres: list[int] = field(default_factory=list)


@dataclass
class GoalTrainResult:
    config: GoalTrainConfig
    evaluations: list[Evaluation]
    wall_time: float
    goal_attempts: int = 0
    goal_successes: int = 0
    out_dir: Path | None = None

    def summary(self) -> dict:
        final = self.evaluations[-1]
        return {"method": self.config.method, "seed": self.config.seed, "steps": final.step,
                "final_return": final.mean, "final_return_ci": list(final.interval),
                "final_episodes": len(final.returns), "final_spheres": float(np.mean(final.spheres)),
                "final_exit_rate": float(np.mean([s > 0 for s in final.spheres])),
                "reached_exit": any(max(e.spheres) > 0 for e in self.evaluations),
                "goal_attempts": self.goal_attempts, "goal_successes": self.goal_successes,
                "wall_time_s": round(self.wall_time, 2)}


def train_goal_env(config: GoalTrainConfig, out_dir: str | Path | None = None, force: bool = False,
                   progress: bool = True) -> GoalTrainResult:
    config.validate()
    with goal_run(config.env, config.bin_size, out_dir, force, ARTIFACTS, config.env_kwargs()) as (adapter, out):
        return _train(config, adapter, out, progress)


def _evaluate(collector: EpisodeCollector, pi_e: ReplayDDPG, episodes: int, step: int) -> Evaluation:
    returns, spheres = [], []
    rounds = -(-episodes // len(collector.envs))
    for _ in range(rounds):
        batch = collector.collect(lambda o, ag, g: pi_e.act(o, np.zeros((len(o), 0)), explore=False))
        returns += batch["returns"].tolist()
        spheres += batch["spheres"].tolist()
    return Evaluation(step, returns[:episodes], [collector.adapter.horizon] * len(returns[:episodes]),
                      spheres=spheres[:episodes])


class RewardLearnerSide:
    """DDPG on the environment's rewards, reading the observation alone (the task has no goal
    of its own), with Gaussian action noise (Section 5.3), as the run's loop drives it
    (``loop.Side``): vanilla and bonus as the explorer, novelty-pursuit's pi_e as the other
    side. Off-policy, it stores and learns from every turn alike, its own or pi_g's. With
    ``bonus`` (the bonus method) its rewards are r + beta * b / sigma, b the RND error of the
    next state's achieved goal, sigma the running std of its discounted sum (A.5)."""

    def __init__(self, collector: EpisodeCollector, learner: ReplayDDPG, name: str, bonus: tuple | None = None):
        self.collector, self.learner, self.name = collector, learner, name
        self.bonus = bonus  # (GoalNovelty, IntrinsicRewardNormaliser, beta)
        n, T = len(collector.envs), collector.adapter.horizon
        self._no_goal = np.zeros((n, T, 0), np.float32)

    def ready(self) -> bool:
        return True

    def collect(self):
        batch = self.collector.collect(lambda o, ag, g: self.learner.act(o, np.zeros((len(o), 0)), explore=True))
        return batch, self.collector.episodes(batch)

    def _rewards(self, batch) -> np.ndarray:
        if self.bonus is None:
            return batch["rewards"]
        novelty, normalise, beta = self.bonus
        achieved, g = batch["achieved"], self.collector.adapter.goal_dim
        # the next state's novelty, before RND learns from the turn
        bonus = novelty.novelty({"achieved_goal": achieved[:, 1:].reshape(-1, g)})
        scaled = np.minimum(normalise(bonus.reshape(batch["rewards"].shape)), BONUS_CLIP)
        novelty.update({"achieved_goal": achieved[:, :-1].reshape(-1, g)})
        return batch["rewards"] + beta * scaled.astype(np.float32)

    def learn(self, batch, progress: float) -> None:
        self.learner.store(batch["obs"], batch["achieved"][:, :, :0], self._no_goal, batch["actions"],
                           self._rewards(batch))
        self.learner.learn()

    learn_from_other = learn  # off-policy: pi_g's episodes are as good as its own

    def goal_outcomes(self):
        return None


def _train(config: GoalTrainConfig, adapter: GoalEnvAdapter, out: Path | None, progress: bool) -> GoalTrainResult:
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    rng = {name: np.random.default_rng([config.seed, i]) for i, name in
           enumerate(("pi_e act", "pi_e replay", "pi_g act", "pi_g replay", "goals"), start=1)}
    cfg, T, method = config.ddpg, adapter.horizon, config.method
    gamma = cfg.discount(T)
    env_range = adapter.task_reward_range
    reward_range = (env_range[0], env_range[1] + (config.bonus_coef * BONUS_CLIP if method == "bonus" else 0.0))
    # pi_e reads the observation alone: the task has no goal of its own
    pi_e_cfg = dataclasses.replace(cfg, action_l2=config.pi_e_action_l2, random_eps=config.pi_e_random_eps)
    pi_e = ReplayDDPG.for_env(adapter, pi_e_cfg, gamma, reward_range, rng["pi_e act"], rng["pi_e replay"],
                              goal_conditioned=False)
    pursue = method == "novelty-pursuit"
    w = config.pi_g_env_reward_weight
    pi_g_range = (adapter.reward_range[0] + w * min(env_range[0], 0.0), adapter.reward_range[1] + w * env_range[1])
    pi_g = ReplayDDPG.for_env(adapter, cfg, gamma, pi_g_range, rng["pi_g act"], rng["pi_g replay"],
                              env_reward_weight=w) if pursue else None
    rnd = GoalNovelty(config.seed, config.rnd_learning_rate, adapter.goal_space, config.rnd_inputs) \
        if method != "vanilla" else None
    collector = EpisodeCollector(adapter, cfg.num_envs, config.seed)  # pi_e and pi_g take turns in the same envs
    tester = EpisodeCollector(adapter, cfg.num_envs, config.seed + SEED_MAX // 2)
    if pursue:
        explorer = GoalPursuitExplorer(collector, adapter, rnd, NoveltyQueue(config.queue_size, config.temperature),
                                       pi_g, rng["pi_g act"], rng["goals"], "pi_g")
        pi_e_side = RewardLearnerSide(collector, pi_e, "pi_e")
    else:
        bonus = (rnd, IntrinsicRewardNormaliser(cfg.num_envs, gamma), config.bonus_coef) if method == "bonus" else None
        explorer, pi_e_side = RewardLearnerSide(collector, pi_e, method, bonus), None
    schedule = Schedule(config.steps, config.eval_interval, config.eval_episodes, config.final_eval_episodes)
    state = RunCounters(schedule)
    writer = MetricsWriter(out) if out is not None else None
    if out is not None:
        write_json(out / "config.json", config.to_dict())
    outputs = Outputs(writer, lambda: None, None, {"ddpg/pi_e": pi_e}) if writer is not None else None
    start = time.perf_counter()
    bar = tqdm(total=config.steps, unit="step", unit_scale=True, disable=not progress, dynamic_ncols=True,
               desc=f"{method} {config.env}")
    try:
        run_turns(state, lambda: collector.env_steps, explorer, pi_e_side, schedule,
                  lambda episodes: _evaluate(tester, pi_e, episodes, collector.env_steps), outputs=outputs, bar=bar,
                  postfix=lambda: {"spheres": f"{np.mean(state.evaluations[-1].spheres):.1f}"})
    finally:
        bar.close()
        collector.close()
        tester.close()
        if writer is not None:
            writer.close()
    attempts, successes = (explorer.attempts, explorer.successes) if pursue else (0, 0)
    result = GoalTrainResult(config, state.evaluations, time.perf_counter() - start, attempts, successes, out)
    if out is not None:
        save_checkpoint(out / "final.pt", config.to_dict(), state.evaluations[-1].step,
                        {"kind": "goal-env-pi_e", "model": pi_e.state_dict()})
        write_json(out / "summary.json", result.summary())
    return result


__all__ = ["GoalTrainConfig", "GoalTrainResult", "train_goal_env", "GOAL_TRAIN_METHODS"]
