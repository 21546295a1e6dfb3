"""Hindsight experience replay over whole episodes (Andrychowicz et al. 2017, "future"
strategy), as baselines' ``her_sampler.py`` samples it; pi_g's goal reward for continuous goal
spaces (A.5) and the standard way to learn FetchReach.

Episodes are stored whole, with T + 1 observations and achieved goals and T actions, so a
relabelled goal can never come from another episode. A sampled transition t keeps its desired
goal, or with probability k / (k + 1) takes the achieved goal of a uniformly drawn later state
t' in [t + 1, T]: the achieved goal *after* the action is the nearest choice, the goal the
transition reached itself (the two bugs this rules out are Tianshou #811 and SB3 #847). The
reward is recomputed for the goal by the task's own ``compute_reward(next achieved goal, goal)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import torch


class EpisodeReplay:
    """A ring of ``capacity`` transitions held as episodes of length ``horizon``."""

    def __init__(self, capacity: int, horizon: int, obs_dim: int, goal_dim: int, action_dim: int):
        self.horizon = horizon
        self.size = max(1, capacity // horizon)  # episodes
        self.obs = np.zeros((self.size, horizon + 1, obs_dim), np.float32)
        self.achieved = np.zeros((self.size, horizon + 1, goal_dim), np.float32)
        self.desired = np.zeros((self.size, horizon, goal_dim), np.float32)
        self.actions = np.zeros((self.size, horizon, action_dim), np.float32)
        self.rewards = np.zeros((self.size, horizon), np.float32)  # the env's, for learners without HER
        self.stored = 0  # episodes ever stored
        self.next = 0

    @property
    def num_episodes(self) -> int:
        return min(self.stored, self.size)

    @property
    def num_transitions(self) -> int:
        return self.num_episodes * self.horizon

    def add(self, obs: np.ndarray, achieved: np.ndarray, desired: np.ndarray, actions: np.ndarray,
            rewards: np.ndarray | None = None) -> np.ndarray:
        """A batch of ``E`` whole episodes: obs and achieved goals ``[E, T+1, .]``, desired goals
        and actions ``[E, T, .]``, and the env's rewards ``[E, T]`` where the learner uses
        them. Returns the slots they went to."""
        slots = (self.next + np.arange(len(obs))) % self.size
        for i in range(len(obs)):
            slot = self.next
            self.obs[slot], self.achieved[slot] = obs[i], achieved[i]
            self.desired[slot], self.actions[slot] = desired[i], actions[i]
            if rewards is not None:
                self.rewards[slot] = rewards[i]
            self.next = (self.next + 1) % self.size
            self.stored += 1
        return slots

    def sample(self, batch_size: int, rng: np.random.Generator, replay_k: int,
               compute_reward: Callable[[np.ndarray, np.ndarray], np.ndarray] | None,
               episodes: np.ndarray | None = None, env_reward_weight: float = 0.0,
               shaping: Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray] | None = None,
               n_step: int = 1, gamma: float = 1.0) -> dict[str, np.ndarray]:
        """HER transitions: ``obs``, ``next_obs``, ``action``, ``goal``, ``reward`` and (for
        tests and statistics) ``t``, ``goal_t`` (the step whose achieved goal is the goal, -1
        where the desired goal was kept) and ``episode``. ``episodes`` restricts the draw to
        those stored episodes (baselines normalises on the batch just stored). Without
        ``compute_reward`` (a learner on the env's rewards) the stored rewards are returned and
        ``replay_k`` must be 0. ``env_reward_weight`` adds that share of the stored env rewards
        to the goal reward (A.5: pi_g learns from both); ``shaping(ag_t, ag_{t+1}, goal)`` adds a
        shaping term to it (``goal_rewards.VoxelShaping``). ``n_step`` > 1 (the env's rewards
        only): ``reward`` is the discounted sum of the stored rewards of steps t .. t + n - 1
        (fewer where the episode ends first), ``next_obs`` the state after them and
        ``discount`` gamma to the power of the steps summed, for the critic's bootstrap."""
        if compute_reward is None and replay_k:
            raise ValueError("relabelled goals need compute_reward")
        if n_step > 1 and compute_reward is not None:
            raise ValueError("n-step returns are of the env's stored rewards, not of relabelled goals")
        pool = np.arange(self.num_episodes) if episodes is None else np.asarray(episodes)
        episode = pool[rng.integers(0, len(pool), batch_size)]
        t = rng.integers(0, self.horizon, batch_size)
        relabel = rng.random(batch_size) < 1.0 - 1.0 / (1.0 + replay_k)
        offset = (rng.random(batch_size) * (self.horizon - t)).astype(np.int64)  # in [0, T - t)
        future = t + 1 + offset  # in [t + 1, T]
        goal = self.desired[episode, t].copy()
        goal[relabel] = self.achieved[episode[relabel], future[relabel]]
        if compute_reward is None:
            reward = self.rewards[episode, t]
        else:
            reward = np.asarray(compute_reward(self.achieved[episode, t + 1], goal), np.float32)
            if env_reward_weight:
                reward = reward + np.float32(env_reward_weight) * self.rewards[episode, t]
            if shaping is not None:
                reward = reward + shaping(self.achieved[episode, t], self.achieved[episode, t + 1], goal)
        batch = {"obs": self.obs[episode, t], "next_obs": self.obs[episode, t + 1], "action": self.actions[episode, t],
                 "goal": goal, "reward": reward,
                 "t": t, "goal_t": np.where(relabel, future, -1), "episode": episode}
        if n_step > 1:
            steps = np.minimum(n_step, self.horizon - t)  # the episode's end cuts the sum
            k = np.arange(n_step)
            index = np.minimum(t[:, None] + k, self.horizon - 1)
            weights = np.where(k < steps[:, None], np.float64(gamma) ** k, 0.0)
            batch["reward"] = (self.rewards[episode[:, None], index] * weights).sum(1).astype(np.float32)
            batch["next_obs"] = self.obs[episode, t + steps]
            batch["discount"] = (np.float64(gamma) ** steps).astype(np.float32)
        return batch


def to_torch(batch: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    keys = ("obs", "next_obs", "action", "goal", "reward", "return_bound", "discount")
    return {k: torch.from_numpy(np.ascontiguousarray(batch[k])) for k in keys if k in batch}
