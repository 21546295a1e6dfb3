"""pi_g(s, g) for discrete actions (Section 4.2): ACER with the goal as an extra input,
learning from its rollouts and from replay with the goal reward (Eq. 3's shaping, HER, or
Figure 3's others, ``goal_rewards.py``) plus the weighted environment reward (A.5).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from novelty_pursuit.learners.agents import ReplayACER
from novelty_pursuit.learners.buffers import next_values, rollout_to_torch
from novelty_pursuit.config import ExploreConfig
from novelty_pursuit.pursuit.goal_rewards import goal_rewards, her_cuts, her_relabel
from novelty_pursuit.learners.networks import build_model


class GoalConditionedLearner(ReplayACER):
    """pi_g(s, g): ACER with the goal as an extra input (Section 4.2), learning from its
    rollouts and from replay with the goal reward plus the weighted environment reward."""

    def __init__(self, envs, config: ExploreConfig, replay_rng: np.random.Generator, distance, episode_limit: int,
                 frame_stack: bool = False):
        self.p, self.distance = config.pursuit, distance
        model = build_model(envs, config.learner.observe_direction, goal_conditioned=True,
                            goal_input=self.p.goal_input).to(config.device)
        acer = dataclasses.replace(config.learner, entropy_coef=self.p.goal_entropy_coef)
        super().__init__(model, acer, replay_rng, to_batch=self.stored_goal_batch, frame_stack=frame_stack)
        # a replayed segment's goal may come from this many later rollouts (an episode's length)
        self.future_rollouts = math.ceil(episode_limit / config.learner.rollout_length)

    def goal_policy(self, obs: dict[str, np.ndarray], goals: np.ndarray) -> np.ndarray:
        return self.policy({**obs, "goal": goals})

    def stored_goal_batch(self, rollout: dict[str, np.ndarray]) -> dict:
        """The batch under the goals the rollout was collected with (a method, not a lambda:
        ``train --resume`` pickles the learner)."""
        return self.goal_batch(rollout, rollout["goal"])

    def goal_batch(self, rollout: dict[str, np.ndarray], goals: np.ndarray) -> dict:
        """ACER's batch for pi_g under ``goals`` ``[N, T, 2]``: rewards recomputed from the
        stored positions (``observe`` adds ``next_achieved_goal`` to every rollout it stores), and
        reaching the goal ends pi_g's episode."""
        achieved = rollout["obs/achieved_goal"][:, :-1]
        reward, reached = goal_rewards(self.p.goal_reward, achieved, rollout["next_achieved_goal"], goals,
                                       self.distance, self.p.goal_epsilon, self.config.gamma)
        ended = rollout["terminated"] | rollout["truncated"] | reached
        cut = her_cuts(goals, ended)
        if cut.any():  # where a goal changes inside an episode, its trace ends
            obs_keys = [k.removeprefix("obs/") for k in rollout if k.startswith("obs/")]
            rollout = {**rollout, **{f"final_obs/{k}": np.where(
                cut.reshape(*cut.shape, *([1] * (rollout[f"obs/{k}"].ndim - 2))),
                rollout[f"obs/{k}"][:, 1:], rollout[f"final_obs/{k}"]) for k in obs_keys}}
        batch = {
            **{k: v for k, v in rollout.items() if k.startswith(("obs/", "final_obs/"))},
            "obs/goal": np.concatenate([goals, goals[:, -1:]], axis=1),
            "final_obs/goal": goals,
            "actions": rollout["actions"], "behaviour_probs": rollout["behaviour_probs"],
            "rewards": (reward + self.p.env_reward_weight * rollout["rewards"]).astype(np.float32),
            "terminated": rollout["terminated"] | reached,
            "truncated": rollout["truncated"] & ~reached,
            **({"cut": cut} if cut.any() else {}),
        }
        return rollout_to_torch(batch)

    def observe(self, rollout: dict[str, np.ndarray], progress: float) -> None:
        """Store every rollout (HER's future goals need the replay's true timeline), and take
        an ACER iteration on those in which some env pursued a goal."""
        # HER reads each step's next achieved goal from replay, beyond the segment too
        rollout = {**rollout, "next_achieved_goal": next_values(rollout, "achieved_goal")}
        if rollout["pursuing"].any():
            self.learn(rollout, progress)
        else:
            self.remember(rollout)

    def sample_replay(self) -> dict:
        if self.p.goal_reward != "her":
            return super().sample_replay()
        sample, timeline, valid = self.replay.sample_timeline(
            self.replay_rng, ("next_achieved_goal", "terminated", "truncated"), self.future_rollouts)
        ended = timeline["terminated"] | timeline["truncated"]
        goals = her_relabel(sample["goal"], timeline["next_achieved_goal"], ended, valid, sample["actions"].shape[1],
                            self.p.her_relabel_prob, self.replay_rng)
        return self.goal_batch(sample, goals)
