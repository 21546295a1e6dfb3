"""Rewards of the goal-conditioned exploration policy pi_g (Section 4.2) and HER relabelling.

The achieved goal ag of a maze state is its (x, y) cell; the desired goal g is a cell too.
Success is d(ag, g) < epsilon, d from ``goal_distance.py``; on a grid with epsilon = 1 that
means reaching g's cell.

Rewards for the transition s_t -> s_{t+1} (ag_t -> ag_{t+1}):
- ``shaping``   Eq. 3 as printed: d(ag_t, g) - d(ag_{t+1}, g). Undiscounted, its episode sum
  telescopes to d(ag_1, g) - d(ag_{T+1}, g) (A.1); but pi_g discounts with gamma < 1, and
  then a detour that first moves away from g costs more now than it returns later, so the
  optimal policy is no longer the sparse reward's wherever d disagrees with path length;
- ``potential`` Ng et al.'s potential-based shaping, which keeps the optimal policy under
  discounting: gamma * Phi(s_{t+1}) - Phi(s_t) with Phi = -d(ag, g), plus Eq. 2's success
  reward, which makes reaching g worth more than hovering near it (Phi(goal) = 0 and
  reaching g ends pi_g's episode, so the shaped and the sparse returns differ by Phi(s_0));
- ``distance``  -d(ag_{t+1}, g), which the paper shows (Figure 3) can mislead;
- ``sparse``    Eq. 2: 1 if d(ag_{t+1}, g) < epsilon else 0;
- ``her``       the sparse reward on goals relabelled with achieved ones (Andrychowicz et al.).
Reaching the goal ends pi_g's episode for learning (no bootstrap past it).

Bounded whatever the distance has seen. The experienced distance (``goal_distance.py``) is
unknown (``inf``) from a state with no experienced path to g yet (the last step of a
rollout into a new cell, an episode that ends in a fresh cell, a pit death on Mario), and
its graph is directed, so a step may lengthen a finite path by more than one move where the
way back was never walked. An unknown d(ag_{t+1}, g) is read as d(ag_t, g) + 1 (one move
further, the most a single move can add on a grid), the shaping term of Eq. 3 is clipped to
[-1, +1] (a move along a shortest path gains +1 exactly, as on the open grid), and the
distance reward is clipped to the farthest experienced distance to g (at most the graph's
diameter). ``potential`` takes the same reading of an unknown distance.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

GOAL_REWARDS = ("shaping", "potential", "her", "distance", "sparse")
Distance = Callable[[np.ndarray, np.ndarray], np.ndarray]


def goal_rewards(
    kind: str, achieved: np.ndarray, next_achieved: np.ndarray, goal: np.ndarray,
    distance: Distance, epsilon: float = 1.0, gamma: float = 0.95,
) -> tuple[np.ndarray, np.ndarray]:
    """``(reward, reached)`` for transitions ag_t -> ag_{t+1} under goal g (any leading dims);
    ``gamma`` is pi_g's discount, which ``potential`` needs."""
    d_next = distance(next_achieved, goal)
    reached = d_next < epsilon
    if kind in ("sparse", "her"):
        reward = reached.astype(np.float64)
        return reward, reached
    d_now = distance(achieved, goal)
    d_next = np.where(np.isinf(d_next), d_now + 1.0, d_next)  # unknown: one move further
    if kind == "shaping":
        with np.errstate(invalid="ignore"):  # inf - inf: neither distance known, no gain
            gain = d_now - d_next
        reward = np.clip(np.nan_to_num(gain, nan=0.0), -1.0, 1.0)
    elif kind == "potential":
        with np.errstate(invalid="ignore"):
            reward = np.nan_to_num(d_now - gamma * np.where(reached, 0.0, d_next), nan=0.0, posinf=1.0) + reached
    elif kind == "distance":
        reward = -np.minimum(d_next, distance_bound(distance, goal))
    else:
        raise ValueError(f"unknown goal reward {kind!r}; known: {', '.join(GOAL_REWARDS)}")
    return reward, reached


def distance_bound(distance: Distance, goal: np.ndarray) -> np.ndarray:
    """The largest distance the distance reward pays: the farthest experienced distance to g
    (``ExperienceDistance.farthest``); none for a metric distance, finite everywhere."""
    farthest = getattr(distance, "farthest", None)
    return farthest(goal) if farthest is not None else np.inf


def her_relabel(
    goals: np.ndarray, next_achieved: np.ndarray, episode_end: np.ndarray, valid: np.ndarray,
    segment_length: int, relabel_prob: float, rng: np.random.Generator,
) -> np.ndarray:
    """HER's "future" strategy for ACER's trajectory segments.

    ``next_achieved`` ``[N, L, d]`` and ``episode_end`` ``[N, L]`` are env ``n``'s timeline
    from the segment's first step on (the segment is the first ``segment_length`` steps;
    later ones, where ``valid``, let a future goal lie beyond the segment). Each episode
    piece of a segment keeps one goal, so ACER's multi-step Retrace targets stay coherent;
    with probability ``relabel_prob`` a piece's goal becomes ag_{k+1} for a step k drawn
    uniformly from the piece's first step to its episode's last stored step. A goal never
    comes from across an episode end. Returns the new goals ``[N, segment_length, d]``.
    """
    goals = goals.copy()
    n, length = episode_end.shape
    for i in range(n):
        t = 0
        while t < segment_length:
            # this piece's episode runs from t to the first end at or after t (or the data's end)
            ends = np.flatnonzero(episode_end[i, t:] & valid[i, t:])
            last_valid = t + int(valid[i, t:].sum()) - 1
            end = t + int(ends[0]) if len(ends) else last_valid
            if rng.random() < relabel_prob:
                k = int(rng.integers(t, end + 1))
                goals[i, t:min(end + 1, segment_length)] = next_achieved[i, k]
            t = end + 1
    return goals


def her_cuts(goals: np.ndarray, episode_end: np.ndarray) -> np.ndarray:
    """``[N, T]``: True after step t where g_{t+1} differs from g_t inside an episode. A
    Retrace target under g_t may not run on through a step learnt under another goal, so the
    trace stops there and bootstraps V(s_{t+1}, g_t) (ACER's ``cut``)."""
    changes = np.zeros(episode_end.shape, bool)
    changes[:, :-1] = (goals[:, 1:] != goals[:, :-1]).any(-1)
    return changes & ~episode_end


GOAL_ENV_SHAPINGS = ("none", "experience")
# pi_g's goal reward on a goal env: Eq. 2 as the env's compute_reward pays it (baselines' HER,
# A.5's DDPG), or Eq. 3 in its place (A.5: pi_g "is trained by combining the shaping rewards
# defined in Equation 3 and environment rewards")
GOAL_ENV_REWARDS = ("her", "shaping")


class EuclideanShaping:
    """Eq. 3 as printed on a continuous goal space: d(ag_t, g) - d(ag_{t+1}, g), d the goal
    space's Euclidean distance, pi_g's goal reward in place of the env's sparse one
    (``GOAL_ENV_REWARDS`` "shaping"). HER's relabelled goals get it the same way. Clipped to
    +- the goal space's diagonal (no step inside the space moves further), which bounds the
    critic's targets as A.5's clip does."""

    def __init__(self, space):
        self.distance = space.distance
        self.bound = float(np.linalg.norm(np.asarray(space.high) - np.asarray(space.low)))

    def observe(self, achieved: np.ndarray) -> None:
        """Nothing to learn: the distance is the metric's (``VoxelShaping`` learns its graph)."""

    def __call__(self, achieved: np.ndarray, next_achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
        gain = self.distance(achieved, goal) - self.distance(next_achieved, goal)
        return np.clip(gain, -self.bound, self.bound).astype(np.float32)


def no_goal_reward(next_achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
    """Eq. 2 left out: with ``EuclideanShaping`` the shaping is pi_g's whole goal reward."""
    return np.zeros(np.shape(goal)[:-1], np.float32)


class VoxelShaping:
    """Eq. 3's shaping on a continuous goal space, for pi_g behind walls (ours; the paper's
    continuous task, FetchReach, has none): the term d(ag_t, g) - d(ag_{t+1}, g) with d the
    experienced distance (``goal_distance.ExperienceDistance``) between voxels of side
    ``bin_size`` of the goal space, so that a move along an experienced path towards g gains and
    a move into the wall nearest g, which the Euclidean distance would reward, does not. It is
    added to the env's own goal reward, bounded as on the grid mazes ([-1, +1] a step; an
    unknown distance reads as one voxel further). The graph learns from the achieved goals of
    pi_g's episodes (``observe``), as the queue and RND do."""

    def __init__(self, low: np.ndarray, bin_size: float):
        from novelty_pursuit.pursuit.goal_distance import ExperienceDistance

        self.low, self.bin_size = np.asarray(low, np.float64), float(bin_size)
        self.distance = ExperienceDistance()

    def key(self, goals: np.ndarray) -> np.ndarray:
        return np.floor((np.asarray(goals, np.float64) - self.low) / self.bin_size).astype(np.int64)

    def observe(self, achieved: np.ndarray) -> None:
        """Episodes' achieved goals ``[E, T+1, g]``: each step's move between voxels."""
        keys = self.key(achieved)
        self.distance.observe(keys[:, :-1], keys[:, 1:])

    def __call__(self, achieved: np.ndarray, next_achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
        reward, _ = goal_rewards("shaping", self.key(achieved), self.key(next_achieved), self.key(goal),
                                 self.distance)
        return reward.astype(np.float32)
