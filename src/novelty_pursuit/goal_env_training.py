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
from novelty_pursuit.goal_exploration import GoalNovelty, GoalPursuitActor
from novelty_pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.her_training import EpisodeCollector, goal_run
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
    return Evaluation(step, returns[:episodes], spheres=spheres[:episodes])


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
    queue = NoveltyQueue(config.queue_size, config.temperature)
    normalise = IntrinsicRewardNormaliser(cfg.num_envs, gamma)
    actor = GoalPursuitActor(pi_g.ddpg if pi_g else None, adapter, rng["pi_g act"])
    collector = EpisodeCollector(adapter, cfg.num_envs, config.seed)
    tester = EpisodeCollector(adapter, cfg.num_envs, config.seed + SEED_MAX // 2)
    writer = MetricsWriter(out) if out is not None else None
    if out is not None:
        write_json(out / "config.json", config.to_dict())
    no_goal = np.zeros((cfg.num_envs, T, 0), np.float32)
    evaluations: list[Evaluation] = [_evaluate(tester, pi_e, config.eval_episodes, 0)]
    attempts = successes = env_steps = cycle = 0
    start = time.perf_counter()
    bar = tqdm(total=config.steps, unit="step", unit_scale=True, disable=not progress, dynamic_ncols=True,
               desc=f"{method} {config.env}")
    try:
        while env_steps < config.steps:
            goal_cycle = pursue and cycle % 2 == 0 and len(queue) > 0  # pi_g's half of the interactions
            if goal_cycle:
                goals = np.stack([queue.sample_state(rng["goals"])["achieved_goal"] for _ in range(cfg.num_envs)])
                actor.start(goals.astype(np.float32), np.ones(cfg.num_envs, bool))
                episode = collector.collect(actor)
                attempts += cfg.num_envs
                successes += int(actor.reached.sum())
            else:
                episode = collector.collect(lambda o, ag, g: pi_e.act(o, np.zeros((len(o), 0)), explore=True))
            cycle += 1
            env_steps += cfg.num_envs * T
            achieved = episode["achieved"]
            rewards = episode["rewards"]
            if rnd is not None:
                states = achieved[:, :-1].reshape(-1, adapter.goal_dim)
                if method == "bonus":  # the next state's novelty, before RND learns from it
                    bonus = rnd.novelty({"achieved_goal": achieved[:, 1:].reshape(-1, adapter.goal_dim)})
                    scaled = np.minimum(normalise(bonus.reshape(cfg.num_envs, T)), BONUS_CLIP)
                    rewards = rewards + config.bonus_coef * scaled.astype(np.float32)
                    rnd.update({"achieved_goal": states})
                else:
                    rnd.observe(states, queue)
            pi_e.store(episode["obs"], achieved[:, :, :0], no_goal, episode["actions"], rewards)  # no goal
            stats = pi_e.learn()
            if goal_cycle:
                pi_g.store(episode["obs"], achieved, np.repeat(goals[:, None], T, axis=1), episode["actions"],
                           episode["rewards"])
            if pi_g is not None and pi_g.replay.num_episodes:
                pi_g.learn()
            if writer is not None:
                for ret, n in zip(episode["returns"], [T] * cfg.num_envs):
                    writer.episode(env_steps, float(ret), n, "pi_g" if goal_cycle else "pi_e")
                writer.scalars(env_steps, stats, "pi_e")
            bar.update(cfg.num_envs * T)
            if env_steps // config.eval_interval > (env_steps - cfg.num_envs * T) // config.eval_interval \
                    or env_steps >= config.steps:
                last = env_steps >= config.steps
                evaluation = _evaluate(tester, pi_e, config.final_eval_episodes if last else config.eval_episodes,
                                       env_steps)
                evaluations.append(evaluation)
                if writer is not None:
                    writer.evaluation(env_steps, evaluation.returns, [T] * len(evaluation.returns), "pi_e")
                    writer.flush()
                bar.set_postfix(eval_return=f"{evaluation.mean:+.2f}",
                                spheres=f"{np.mean(evaluation.spheres):.1f}", refresh=False)
    finally:
        bar.close()
        collector.close()
        tester.close()
        if writer is not None:
            writer.close()
    result = GoalTrainResult(config, evaluations, time.perf_counter() - start, attempts, successes, out)
    if out is not None:
        save_checkpoint(out / "final.pt", config.to_dict(), evaluations[-1].step,
                        {"kind": "goal-env-pi_e", "model": pi_e.state_dict()})
        write_json(out / "summary.json", result.summary())
    return result


__all__ = ["GoalTrainConfig", "GoalTrainResult", "train_goal_env", "GOAL_TRAIN_METHODS"]
