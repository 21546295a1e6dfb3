"""Algorithm 1's "store new states and update the predictor network": the novelty tracker
joins a novelty estimator (RND, or the counts oracle) and the priority queue of the most
novel states, for every env.

Once per turn of pi_g it is given the turn's fresh states (what the estimator scores: a maze's
image and achieved goal, a goal env's achieved goal): it refreshes the queued errors, so that
old and new errors come from the same predictor; offers the fresh states to the queue, keyed
by their achieved goal (a maze's cell, a goal env's voxel) and, where the env says so, only
those whose achieved goal is a valid goal (A.3: a goal env's goal space); then trains the
estimator on all of them, once (Eq. 1 on every fresh batch, no past data reused).
"""

from __future__ import annotations

import numpy as np

from novelty_pursuit.pursuit.goal_queue import NoveltyQueue

States = dict[str, np.ndarray]  # arrays [B, ...] of one batch of states


class NoveltyTracker:
    """States hold their achieved goal under ``achieved_goal`` (every env adapter's key);
    ``space``: the env's goal space, whose ``key`` is the queue's key of an achieved goal and,
    where it is ``bounded``, whose ``contains`` says which are valid goals."""

    def __init__(self, estimator, queue: NoveltyQueue, space):
        self.estimator, self.queue, self.space = estimator, queue, space

    def observe(self, states: States) -> None:
        self.queue.refresh(self.estimator.novelty)
        offered = states
        if self.space.bounded:
            inside = self.space.contains(states["achieved_goal"])
            offered = {k: v[inside] for k, v in states.items()} if inside.any() else None
        if offered is not None:
            self.queue.push(self.space.key(offered["achieved_goal"]), self.estimator.novelty(offered), offered)
        self.estimator.update(states)

    def pursued(self, reached) -> None:
        """Whether each pursued episode reached its goal; the queue's draws do not depend on it."""

    def choose(self, rng: np.random.Generator, obs: np.ndarray | None = None, n: int = 1) -> np.ndarray:
        """``n`` goals drawn from the queue, each its state's own achieved goal (a voxel keys a
        continuous goal); ``obs`` is not read (the queue's draw needs no state)."""
        return np.array([self.queue.sample_state(rng)["achieved_goal"] for _ in range(n)])
