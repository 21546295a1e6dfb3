"""How experience is collected: a collector steps its envs under a policy's ``act`` and
returns one turn's batch with the episodes that ended in it (``collect(act) -> (batch,
episodes)``, ``env_steps``, ``close``), the unit the run's loop (``loop.run_turns``) alternates
between the explorer and pi_e. Two kinds, as the two learners' papers collect:

- ``RolloutCollector`` (ACER, A.5): T steps in each of N vector envs, episodes running on across
  calls; a rollout is the flat dict of arrays that ACER's replay stores (``buffers.Rollout``);
- ``EpisodeCollector`` (DDPG + HER, baselines' RolloutWorker): one whole episode in each of N
  goal envs, reset together, with the episode's achieved and desired goals.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from gymnasium.vector import VectorEnv

from novelty_pursuit.learners.buffers import Rollout
from novelty_pursuit.envs.goal_env import GoalEnvAdapter, episode_boundary_state, restore_episode_boundary_state

# Given the batched observation, return (actions [N], behaviour probabilities mu [N, A]),
# optionally with a dict of extra per-step fields [N, ...] (a goal) stored as "key" [N, T, ...].
ActFn = Callable[[dict[str, np.ndarray]], tuple]
# Called after each vector step with (next obs, terminated, truncated, final obs of ended
# episodes as a dict of [N, ...] arrays, valid where an episode ended).
StepHook = Callable[[dict[str, np.ndarray], np.ndarray, np.ndarray, dict[str, np.ndarray]], None]


def sample_categorical(probs: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """One draw per row of ``probs`` by inverse CDF (one uniform per row, no Python loop)."""
    cdf = np.cumsum(probs, axis=1)
    u = rng.random(probs.shape[0])[:, None] * cdf[:, -1:]
    return np.minimum((cdf <= u).sum(axis=1), probs.shape[1] - 1)


@dataclass
class Episode:
    step: int  # environment steps taken by the whole run when the episode ended
    env_index: int
    episode_return: float
    episode_length: int


class RolloutCollector:
    """Steps a vector env for T steps at a time, keeping observations across calls."""

    def __init__(self, envs: VectorEnv, rollout_length: int, seed: int):
        self.envs = envs
        self.rollout_length = rollout_length
        self.num_envs = envs.num_envs
        self.obs, _ = envs.reset(seed=seed)
        self.env_steps = 0
        self._returns = np.zeros(self.num_envs)
        self._lengths = np.zeros(self.num_envs, dtype=np.int64)
        n_actions = int(envs.single_action_space.n)
        n, t = self.num_envs, rollout_length
        self._buffers: Rollout = {
            "actions": np.zeros((n, t), np.int64),
            "rewards": np.zeros((n, t), np.float32),
            "behaviour_probs": np.zeros((n, t, n_actions), np.float32),
            "terminated": np.zeros((n, t), bool),
            "truncated": np.zeros((n, t), bool),
        }
        for key, value in self.obs.items():
            self._buffers[f"obs/{key}"] = np.zeros((n, t + 1, *value.shape[1:]), value.dtype)
            self._buffers[f"final_obs/{key}"] = np.zeros((n, t, *value.shape[1:]), value.dtype)

    def close(self) -> None:
        self.envs.close()

    def collect(self, act: ActFn, after_step: StepHook | None = None) -> tuple[Rollout, list[Episode]]:
        """One rollout under ``act``; returns it (fresh arrays) and the episodes that ended.

        ``final_obs/*`` holds the last observation of every episode that ended at a step
        (terminated or truncated); elsewhere it is zero.
        """
        buf = {k: np.zeros_like(v) for k, v in self._buffers.items()}
        episodes: list[Episode] = []
        for t in range(self.rollout_length):
            for key, value in self.obs.items():
                buf[f"obs/{key}"][:, t] = value
            actions, mu, *more = act(self.obs)
            for key, value in (more[0] if more else {}).items():
                if key not in buf:
                    buf[key] = np.zeros((self.num_envs, self.rollout_length, *np.shape(value)[1:]),
                                        np.asarray(value).dtype)
                buf[key][:, t] = value
            self.obs, rewards, terminated, truncated, info = self.envs.step(actions)
            self.env_steps += self.num_envs
            buf["actions"][:, t] = actions
            buf["behaviour_probs"][:, t] = mu
            buf["rewards"][:, t] = rewards
            buf["terminated"][:, t] = terminated
            buf["truncated"][:, t] = truncated
            self._returns += rewards
            self._lengths += 1
            ended = np.flatnonzero(terminated | truncated)
            for i in ended:
                for key, value in info["final_obs"][i].items():
                    buf[f"final_obs/{key}"][i, t] = value
            if after_step is not None:
                after_step(self.obs, terminated, truncated, {k[len("final_obs/"):]: v[:, t] for k, v in buf.items()
                                                             if k.startswith("final_obs/")})
            for i in ended:
                episodes.append(Episode(self.env_steps, int(i), float(self._returns[i]), int(self._lengths[i])))
                self._returns[i] = 0.0
                self._lengths[i] = 0
        for key, value in self.obs.items():
            buf[f"obs/{key}"][:, self.rollout_length] = value
        return buf, episodes


def episode_succeeded(info: dict, achieved: np.ndarray, desired: np.ndarray, space) -> bool:
    """Whether an episode's last step reached its desired goal, as the env reports it: Fetch's
    ``is_success``, the mazes' ``success`` (PointMaze, AntMaze), else the goal test of the
    threshold read from the env's reward."""
    for key in ("is_success", "success"):
        if key in info:
            return bool(info[key])
    return bool(space.distance(achieved, desired) <= space.threshold)


class EpisodeCollector:
    """One whole episode in each of ``num_envs`` envs per call, as baselines' RolloutWorker."""

    def __init__(self, adapter: GoalEnvAdapter, num_envs: int, seed: int):
        self.adapter = adapter
        self.envs = [adapter.make() for _ in range(num_envs)]
        self._seeds = [seed * 10_000 + i for i in range(num_envs)]  # the first reset only
        self.env_steps = 0

    def _reset(self, options: list[dict | None] | None = None) -> list[dict]:
        seeds, self._seeds = self._seeds, [None] * len(self.envs)
        options = options or [None] * len(self.envs)
        return [env.reset(seed=s, options=o)[0] for env, s, o in zip(self.envs, seeds, options)]

    def collect(self, act, reset_options: list[dict | None] | None = None) -> tuple[dict[str, np.ndarray],
                                                                                   list[Episode]]:
        """``act(obs [E, o], achieved [E, g], desired [E, g]) -> actions [E, u]``; returns the
        episode batch and its episodes. ``reset_options``: each env's reset options (the sphere
        task's perturbed starts)."""
        T, n = self.adapter.horizon, len(self.envs)
        a = self.adapter
        obs = np.zeros((n, T + 1, a.obs_dim), np.float32)
        achieved = np.zeros((n, T + 1, a.goal_dim), np.float32)
        desired = np.zeros((n, T, a.goal_dim), np.float32)
        actions = np.zeros((n, T, a.action_dim), np.float32)
        rewards = np.zeros((n, T), np.float32)
        spheres = np.zeros(n, np.int64)  # caught, where the env counts them (the four-sphere task)
        success = np.zeros(n, bool)
        current = self._reset(reset_options)
        for t in range(T + 1):
            obs[:, t] = [o["observation"] for o in current]
            achieved[:, t] = [o["achieved_goal"] for o in current]
            if t == T:
                break
            desired[:, t] = [o["desired_goal"] for o in current]
            actions[:, t] = act(obs[:, t], achieved[:, t], desired[:, t])
            stepped = [env.step(u) for env, u in zip(self.envs, actions[:, t])]
            current = [s[0] for s in stepped]
            rewards[:, t] = [s[1] for s in stepped]
            spheres += [s[4].get("spheres_caught", 0) for s in stepped]
            if t == T - 1:
                success = np.array([episode_succeeded(s[4], o["achieved_goal"], o["desired_goal"], a.goal_space)
                                    for s, o in zip(stepped, current)])
        self.env_steps += n * T
        returns = rewards.sum(1)
        return ({"obs": obs, "achieved": achieved, "desired": desired, "actions": actions, "rewards": rewards,
                 "returns": returns, "spheres": spheres, "success": success},
                [Episode(self.env_steps, i, float(r), T) for i, r in enumerate(returns)])

    # pickled for --resume between turns, when every env's episode has ended: each env as its
    # random stream and physics (envs/goal_env.py), made afresh when loaded
    def __getstate__(self) -> dict:
        return {**{k: v for k, v in self.__dict__.items() if k != "envs"},
                "env_states": [episode_boundary_state(env) for env in self.envs]}

    def __setstate__(self, state: dict) -> None:
        saved = state.pop("env_states")
        self.__dict__.update(state)
        self.envs = [self.adapter.make() for _ in saved]
        for env, env_state in zip(self.envs, saved):
            restore_episode_boundary_state(env, env_state)

    def close(self) -> None:
        for env in self.envs:
            env.close()
