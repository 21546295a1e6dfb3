"""Goal pursuit (Section 4.2, Algorithm 1): each episode an env is given a goal drawn from the
queue; the goal reacher acts towards it until the achieved goal is within the success
threshold, and uniform random actions take the rest of the episode, past the exploration
boundary. Before the queue holds states every action is random (Algorithm 1 starts the
queue with randomly collected states).

Two forms, one idea: ``GoalPursuit`` for discrete actions, a turn of T steps in which an
episode may end and draw its next goal at any step (the mazes, SuperMarioBros, MiniGrid), with
pi_g's ACER policy or the planning oracle (``ShortestPathReacher``) as reacher; and
``GoalPursuitActor`` for continuous actions, a turn of one whole episode per env (the goal
envs), with pi_g's DDPG as reacher.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from novelty_pursuit.run.collect import sample_categorical
from novelty_pursuit.pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.pursuit.planner import ShortestPathPlanner

if TYPE_CHECKING:
    from novelty_pursuit.learners.agents import ReplayDDPG
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.learners.ddpg import DDPG


@dataclass
class GoalOutcome:
    """How one episode's pursuit of its goal ended (pi_g's diagnostics)."""

    reached: bool
    distance_left: float  # d(ag, g) when the episode ended; 0 if the goal was reached
    queue_novelty: float  # mean novelty of the queue's entries at the episode's end


class GoalPursuit:
    """Per-env goal state of Algorithm 1: pursue the episode's goal with ``reach``, then act
    uniformly at random once it is reached (or while there is no goal yet)."""

    def __init__(self, num_envs: int, n_actions: int, queue: NoveltyQueue, reach, epsilon: float, distance,
                 rng: np.random.Generator):
        self.queue, self.reach, self.rng = queue, reach, rng
        self.epsilon, self.distance, self.n_actions = epsilon, distance, n_actions
        self.goals = np.zeros((num_envs, 2), np.int64)
        self.pursuing = np.zeros(num_envs, bool)
        self.has_goal = np.zeros(num_envs, bool)  # this episode was given a goal (reached: has_goal & ~pursuing)
        self.attempts = 0
        self.successes = 0
        self.outcomes: list[GoalOutcome | None] = []  # per ended episode, in the collector's order

    def new_goal(self, i: int) -> None:
        if len(self.queue):
            self.goals[i] = self.queue.sample(self.rng)
            self.pursuing[i] = self.has_goal[i] = True
            self.attempts += 1
        else:
            self.pursuing[i] = self.has_goal[i] = False

    def act(self, obs: dict[str, np.ndarray]):
        probs = np.full((len(self.goals), self.n_actions), 1.0 / self.n_actions)
        if self.pursuing.any():
            probs[self.pursuing] = self.reach({k: v[self.pursuing] for k, v in obs.items()},
                                              self.goals[self.pursuing])
        actions = sample_categorical(probs, self.rng)
        return actions, probs, {"goal": self.goals.copy(), "pursuing": self.pursuing.copy()}

    def after_step(self, obs, terminated, truncated, final_obs) -> None:
        ended = terminated | truncated
        achieved = np.where(ended[:, None], final_obs["achieved_goal"], obs["achieved_goal"])
        distance = self.distance(achieved, self.goals)
        reached = self.pursuing & (distance < self.epsilon)
        self.successes += int(reached.sum())
        self.pursuing &= ~reached
        if ended.any():
            novelty = float(self.queue.errors.mean()) if len(self.queue) else math.nan
            for i in np.flatnonzero(ended):
                done = not self.pursuing[i]
                # an unknown distance (no experienced path yet) is written as nan
                left = 0.0 if done else float(distance[i]) if np.isfinite(distance[i]) else math.nan
                self.outcomes.append(GoalOutcome(done, left, novelty) if self.has_goal[i] else None)
                self.new_goal(i)

    def drain_outcomes(self) -> list[GoalOutcome | None]:
        outcomes, self.outcomes = self.outcomes, []
        return outcomes


class ShortestPathReacher:
    """The planning oracle as a goal reacher: a one-hot behaviour distribution on a
    shortest-path action."""

    def __init__(self, planner: ShortestPathPlanner, n_actions: int):
        self.planner = planner
        self.n_actions = n_actions

    def __call__(self, obs: dict[str, np.ndarray], goals: np.ndarray) -> np.ndarray:
        actions = self.planner.actions(obs["achieved_goal"], obs["direction"], goals)
        return np.eye(self.n_actions)[actions]


class GoalPursuitActor:
    """pi_g towards each env's goal until it is within eps, then uniform random actions.

    With a ``leader`` (pi_e, ``pi_e_leads``; ours, not the paper's) an episode with a goal
    first follows the leader's deterministic policy for a number of steps drawn uniformly
    in 0..``lead_max``, so the pursuit starts from a state the leader reaches, with what it
    caught on the way."""

    def __init__(self, ddpg: DDPG | None, adapter: GoalEnvAdapter, rng: np.random.Generator,
                 leader: ReplayDDPG | None = None, lead_max: int = 0, lead_rng: np.random.Generator | None = None):
        self.ddpg, self.adapter, self.rng = ddpg, adapter, rng
        self.leader, self.lead_max, self.lead_rng = leader, lead_max, lead_rng
        self.goals: np.ndarray | None = None  # [E, g]; None: no goal this episode
        self.has_goal = self.reached = None
        self.lead = self.t = self.draw = None

    def start(self, goals: np.ndarray, has_goal: np.ndarray, draw=None) -> None:
        """An episode in each env; ``draw(first obs [k, o]) -> goals [k, g]`` fills ``goals``
        where ``has_goal`` at its first step."""
        self.goals, self.has_goal, self.draw = goals, has_goal, draw
        self.reached = np.zeros(len(goals), bool)
        self.t = 0
        self.lead = self.lead_rng.integers(0, self.lead_max + 1, len(goals)) * has_goal \
            if self.leader is not None and self.lead_max > 0 else np.zeros(len(goals), np.int64)

    def __call__(self, obs, achieved, desired) -> np.ndarray:
        if self.draw is not None:  # the goals, from the episodes' first states (MEGA's cut-off reads them)
            if self.has_goal.any():
                self.goals[self.has_goal] = self.draw(obs[self.has_goal])
            self.draw = None
        u = self.adapter.max_u
        action = self.rng.uniform(-u, u, (len(obs), self.adapter.action_dim))
        leading = self.t < self.lead
        self.t += 1
        # a goal counts as reached once pi_g has it in hand, not while the leader passes it
        self.reached |= self.has_goal & ~leading & (self.adapter.goal_space.distance(achieved, self.goals)
                                                    <= self.adapter.goal_space.threshold)
        pursuing = self.has_goal & ~self.reached & ~leading
        if self.ddpg is not None and pursuing.any():
            action[pursuing] = self.ddpg.act(obs[pursuing], self.goals[pursuing], explore=True)
        if leading.any():
            action[leading] = self.leader.act(obs[leading], np.zeros((int(leading.sum()), 0)), explore=False)
        return action
