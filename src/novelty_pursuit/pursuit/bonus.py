"""The bonus baseline's exploration bonus (Section 5.3, A.5; Burda et al.'s RND bonus), one
definition for every env and learner.

The bonus of a transition s_t -> s_{t+1} is RND's prediction error b on the next state,
divided by a running standard deviation of its discounted sum (non-episodic, as RND and A.5
normalise it) and clipped at ``BONUS_CLIP`` standard deviations, so that an off-policy
critic knows the range of its returns (DDPG clips its targets to it); the reward the learner
sees is r + beta * that. RND is scored on the batch's next states before it learns from them,
once each (Eq. 1 on every fresh batch, no past data reused).

What RND reads (``bonus_inputs``): ``observation``, the paper's bonus, is the observation the
policy reads (A.4: RND's networks resemble the policy's): the maze's image and coordinates
(A.3), SuperMarioBros' newest frame (Burda et al. score Atari by it), a goal env's observation
vector. ``achieved-goal`` (ours, a named variant of its own: "bonus on the achieved goal") is
novelty-pursuit's own input, the achieved goal (a maze's cell, Mario's tile, the gripper's xyz),
which makes the bonus close to a count bonus over the goal space.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from novelty_pursuit.learners.buffers import next_values
from novelty_pursuit.pursuit.novelty import RunningMeanStd

if TYPE_CHECKING:
    from novelty_pursuit.config import NoveltyPursuitConfig
    from novelty_pursuit.envs.task import DiscreteTask

BONUS_INPUTS = ("observation", "achieved-goal")
BONUS_CLIP = 5.0  # normalised bonuses above this many standard deviations are cut


class IntrinsicRewardNormaliser:
    """RND's normalisation of the bonus: divide by a running standard deviation of the
    discounted intrinsic return, accumulated without episode boundaries (non-episodic)."""

    def __init__(self, num_envs: int, gamma: float):
        self.gamma = gamma
        self.returns = np.zeros(num_envs)
        self.stats = RunningMeanStd(())

    def __call__(self, bonus: np.ndarray) -> np.ndarray:  # bonus [N, T]
        discounted = np.empty_like(bonus)
        for t in range(bonus.shape[1]):
            self.returns = self.returns * self.gamma + bonus[:, t]
            discounted[:, t] = self.returns
        self.stats.update(discounted.reshape(-1))
        return bonus / np.sqrt(self.stats.var + 1e-8)


class ExplorationBonus:
    """beta * min(b / sigma, clip) for a batch of next states; RND learns from them after."""

    def __init__(self, estimator, beta: float, num_envs: int, gamma: float, clip: float = BONUS_CLIP):
        self.estimator, self.beta, self.clip = estimator, beta, clip
        self.normalise = IntrinsicRewardNormaliser(num_envs, gamma)

    def __call__(self, next_states: dict[str, np.ndarray], shape: tuple[int, int]) -> np.ndarray:
        """``next_states``: arrays ``[N * T, ...]`` of s_{t+1}, env-major; returns ``[N, T]``."""
        bonus = self.estimator.novelty(next_states).reshape(shape)
        self.estimator.update(next_states)
        return self.beta * np.minimum(self.normalise(bonus), self.clip)


class BonusReward:
    """The bonus baseline's reward on ACER's rollouts: r + the exploration bonus of each next
    state (``ExplorationBonus``)."""

    def __init__(self, bonus: ExplorationBonus):
        self.bonus = bonus

    def __call__(self, rollout: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        keys = [k[len("obs/"):] for k in rollout if k.startswith("obs/")]
        nxt = {k: next_values(rollout, k).reshape(-1, *rollout[f"obs/{k}"].shape[2:]) for k in keys}
        rewards = rollout["rewards"] + self.bonus(nxt, rollout["rewards"].shape)
        return {**rollout, "rewards": rewards.astype(np.float32)}


def bonus_rnd_inputs(p: NoveltyPursuitConfig, task: DiscreteTask) -> str:
    """What the bonus's RND reads: the policy's observation, RND's view of it per
    env (the maze's image and coordinates, a frame stack's newest frame), or with
    ``achieved-goal`` novelty-pursuit's own ``rnd_inputs``."""
    if p.bonus_inputs == "achieved-goal":
        return p.rnd_inputs
    return "frame" if task.frame_stack else "image+position"
