"""Exploration runs (Algorithm 1, Section 5.1): novelty-pursuit, its oracles and the baselines,
measured by the entropy of the positions the exploring policy visits.

A method is composed of parts:
- a novelty estimator (``novelty.py``): RND, or true counts for the counts oracle;
- goal selection from the priority queue (``goal_queue.py``);
- a goal reacher: the goal-conditioned ACER policy pi_g(s, g), or the shortest-path
  planner for the planning oracle (``planner.py``);
- after the goal is reached, uniform random actions until the episode ends.
The baselines are ``random`` (uniform actions; RND and the queue run alongside, without
acting, so the run can draw Figure 7 as the paper did from random data) and ``bonus``
(ACER on the environment reward plus the normalised RND bonus of ``bonus.py``).
"""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Any

import numpy as np
import torch

import novelty_pursuit.run.streams as streams
from novelty_pursuit.learners.agents import ReplayACER
from novelty_pursuit.pursuit.bonus import BonusReward, ExplorationBonus, bonus_rnd_inputs
from novelty_pursuit.learners.buffers import next_values
from novelty_pursuit.run.collect import RolloutCollector, sample_categorical
from novelty_pursuit.envs import DiscreteTask, make_env, resolve_task
from novelty_pursuit.pursuit.goal_distance import make_distance
from novelty_pursuit.pursuit.goal_policy import GoalConditionedLearner
from novelty_pursuit.pursuit.goal_pursuit import GoalOutcome, GoalPursuit, ShortestPathReacher
from novelty_pursuit.pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.run.checkpoint import save_checkpoint
from novelty_pursuit.run.loop import RunState, Schedule
from novelty_pursuit.config import ExploreConfig
from novelty_pursuit.run.measure import (ExplorationResult, plot_visit_heatmap, visit_counter, visit_entropy,
                                         write_visits_csv)
from novelty_pursuit.learners.networks import build_model
from novelty_pursuit.pursuit.novelty import RND, VisitCounts
from novelty_pursuit.pursuit.goal_selection import goal_tracker
from novelty_pursuit.pursuit.novelty_tracker import NoveltyTracker
from novelty_pursuit.run.run_dir import RUN_ARTIFACTS

STATS_EVERY = 10  # turns between TensorBoard rows of the learners' statistics (loss parts, grad norm, lr)
# the files an exploration run writes
EXPLORE_ARTIFACTS = (*RUN_ARTIFACTS, "visits.png")


# --- parts ---------------------------------------------------------------------------------


def fresh_states(rollout: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """What the novelty tracker scores of a rollout: each step's image and achieved goal (the
    maze's cell, Mario's tile, MiniGrid's cell), ``[N * T, ...]``."""
    return {k[len("obs/"):]: v[:, :-1].reshape(-1, *v.shape[2:]) for k, v in rollout.items()
            if k in ("obs/image", "obs/achieved_goal")}


def rollout_goals(rollout: dict[str, np.ndarray]) -> np.ndarray:
    """A rollout's achieved goals ``[N * T, 2]`` (its last step is the next rollout's first)."""
    return rollout["obs/achieved_goal"][:, :-1].reshape(-1, 2)


class Explorer:
    """What a method does in the environment, as the run's loop drives it (``loop.Side``): one
    rollout of T steps in its collector's vector envs a turn, ``act`` (and ``after_step``)
    while collecting, ``observe`` on the finished rollout; pi_e's rollouts are not its to learn
    from (pi_g learns from its own experience, Section 4.2). Before the queue holds states,
    pi_g's envs act at random (Algorithm 1 starts the queue with randomly collected states).
    ``policy_learner`` is the ACER agent whose behaviour is the method's own (vanilla, bonus),
    else None."""

    after_step = None
    queue: NoveltyQueue | None = None
    tracker: NoveltyTracker | None = None  # the novelty tracker, where the method keeps one
    policy_learner: ReplayACER | None = None
    learner: GoalConditionedLearner | None = None  # pi_g, where the method has one
    attempts = successes = 0

    def __init__(self, collector: RolloutCollector, name: str):
        self.collector, self.name = collector, name

    def act(self, obs):
        raise NotImplementedError

    def observe(self, rollout: dict[str, np.ndarray], progress: float) -> None:
        raise NotImplementedError

    def goal_outcomes(self) -> list[GoalOutcome | None] | None:
        """How each episode ended since the last call, for methods that pursue goals."""
        return None

    def collect(self):
        return self.collector.collect(self.act, self.after_step)

    def frozen_collect(self):
        """The next turn's collection, to run while this turn is learnt (``loop.run_turns``'
        overlap): a baseline acts with its policy as it is now, since it learns meanwhile;
        pi_g's pursuit acts as it is, since pi_g learns on its own turns alone and the turn
        learnt meanwhile is pi_e's."""
        if self.policy_learner is None:
            return self.collect
        actor, rng = self.policy_learner.frozen(), self.rng
        return lambda: self.collector.collect(lambda obs: actor.act(obs, rng))

    def learn(self, rollout, progress: float) -> None:
        self.observe(rollout, progress)

    def learn_from_other(self, rollout, progress: float) -> None:
        pass


class RandomExplorer(Explorer):
    def __init__(self, collector: RolloutCollector, name: str, rng: np.random.Generator,
                 tracker: NoveltyTracker | None):
        super().__init__(collector, name)
        n_actions = int(collector.envs.single_action_space.n)
        self.uniform = np.full((collector.num_envs, n_actions), 1.0 / n_actions)
        self.rng, self.tracker = rng, tracker
        self.queue = tracker.queue if tracker else None

    def act(self, obs):
        return sample_categorical(self.uniform, self.rng), self.uniform

    def observe(self, rollout, progress):
        if self.tracker is not None:  # passive: for Figure 7, as the paper drew it from random data
            self.tracker.observe(fresh_states(rollout))


class ACERExplorer(Explorer):
    """vanilla ACER (entropy regularisation only), or with ``bonus`` the bonus baseline."""

    def __init__(self, collector: RolloutCollector, name: str, learner: ReplayACER, rng: np.random.Generator,
                 bonus: BonusReward | None = None):
        super().__init__(collector, name)
        self.policy_learner, self.rng, self.bonus = learner, rng, bonus

    def act(self, obs):
        return self.policy_learner.act(obs, self.rng)

    def observe(self, rollout, progress):
        self.policy_learner.learn(self.bonus(rollout) if self.bonus else rollout, progress)


class NoveltyPursuitExplorer(Explorer):
    def __init__(self, collector: RolloutCollector, name: str, tracker: NoveltyTracker, pursuit: GoalPursuit,
                 learner: GoalConditionedLearner | None):
        super().__init__(collector, name)
        self.tracker, self.pursuit, self.learner = tracker, pursuit, learner
        self.queue = tracker.queue
        self.act, self.after_step = pursuit.act, pursuit.after_step

    @property
    def attempts(self):
        return self.pursuit.attempts

    @property
    def successes(self):
        return self.pursuit.successes

    def goal_outcomes(self):
        return self.pursuit.drain_outcomes()

    def observe(self, rollout, progress):
        self.tracker.observe(fresh_states(rollout))
        self.pursuit.distance.observe(rollout["obs/achieved_goal"][:, :-1], next_values(rollout, "achieved_goal"))
        if self.pursuit.attempts == 0:
            for i in range(len(self.pursuit.goals)):  # the first goals, once the queue holds random states
                self.pursuit.new_goal(i)
        if self.learner is not None:
            self.learner.observe(rollout, progress)


def make_explorer(config: ExploreConfig, collector: RolloutCollector, task: DiscreteTask, act_rng: np.random.Generator,
                  replay_rng: np.random.Generator, name: str | None = None) -> Explorer:
    """The parts of ``config.method`` on ``task``'s envs in ``collector``, composed (see the
    module docstring); ``name`` labels its episodes in metrics.csv (default: the method's)."""
    cfg, p, method = config.learner, config.pursuit, config.method
    envs, name = collector.envs, name or method
    n_actions = int(envs.single_action_space.n)

    def rnd(inputs: str = p.rnd_inputs) -> RND:
        return RND(config.seed, p.rnd_learning_rate, inputs=inputs, grid=task.grid, device=config.device,
                   precision=cfg.precision)

    if method in ("vanilla", "bonus"):
        learner = ReplayACER(build_model(envs, cfg.observe_direction).to(config.device), cfg, replay_rng,
                             frame_stack=task.frame_stack)
        bonus = BonusReward(ExplorationBonus(rnd(bonus_rnd_inputs(p, task)), p.bonus_coef, cfg.num_envs, cfg.gamma)) \
            if method == "bonus" else None
        return ACERExplorer(collector, name, learner, act_rng, bonus)
    counts_oracle = method in ("novelty-pursuit-counts-oracle", "novelty-pursuit-oracles")
    estimator = (lambda: VisitCounts(*task.grid)) if counts_oracle else rnd
    # the queue (the paper's), or MEGA's least dense achieved goal (goal_selection.py), which has no
    # cut-off here: pi_g's value under Eq. 3's shaping says how far it gets, not whether it arrives
    tracker = goal_tracker(p, estimator, task.goal_space, config.seed)
    if method == "random":
        return RandomExplorer(collector, name, act_rng, tracker)
    distance = make_distance(p.goal_distance)
    if method in ("novelty-pursuit-planning-oracle", "novelty-pursuit-oracles"):
        learner, reach = None, ShortestPathReacher(task.require_planner(), n_actions)
    else:
        learner = GoalConditionedLearner(envs, config, replay_rng, distance, task.episode_limit, task.frame_stack)
        reach = learner.goal_policy
    pursuit = GoalPursuit(cfg.num_envs, n_actions, tracker.queue, reach, p.goal_epsilon, distance, act_rng)
    return NoveltyPursuitExplorer(collector, name, tracker, pursuit, learner)


# --- the run ---------------------------------------------------------------------------------


class ExplorationRun(RunState):
    """An exploration run (``explore``, Section 5.1) as the one driver runs it: the explorer's
    turns alone on a schedule without evaluations, the achieved goals of every step counted. It
    keeps no resume point; its ``summary.json`` holds the measurement and the queue at the end
    (the estimated boundary), ``checkpoints/final.pt`` the explorer's networks."""

    artifacts = EXPLORE_ARTIFACTS
    resumable = False
    collector: Any
    explorer: Any

    def total_steps(self) -> int:
        return self.collector.env_steps

    def sides(self):
        return self.explorer, None

    @property
    def learners(self) -> dict:
        """The explorer's learners (pi_g, or a baseline's policy): their statistics go to TensorBoard,
        their networks to ``checkpoints/final.pt``."""
        found = {"pi_g": self.explorer.learner, "policy": self.explorer.policy_learner}
        return {tag: learner for tag, learner in found.items() if learner is not None}

    def postfix(self) -> dict:
        shown = {"entropy": f"{visit_entropy(self.visits):.3f}"}
        if self.explorer.attempts:
            shown["goals_reached"] = f"{self.explorer.successes}/{self.explorer.attempts}"
        return shown

    def close(self) -> None:
        self.collector.close()

    def summary(self, result: ExplorationResult) -> dict:
        listed = {k: None if v is None else v.tolist() for k, v in (("queue_goals", result.queue_goals),
                                                                     ("queue_errors", result.queue_errors))}
        return {**result.summary(), **listed}

    def finish(self, config, out: Path, result: ExplorationResult) -> None:
        # every checkpoint's "model": here the explorer's networks by learner (none for random)
        networks = {tag: learner.state_dict() for tag, learner in self.learners.items()}
        save_checkpoint(out / "checkpoints" / "final.pt", config.to_dict(), self.total_steps(),
                        {"kind": "explore", "model": networks})
        self.write_visits(result, out)

    def write_visits(self, result: ExplorationResult, out: Path) -> None:
        raise NotImplementedError


class DiscreteExploration(ExplorationRun):
    """Exploration on a discrete env: ACER's methods in vector envs."""

    @staticmethod
    def checked(config: ExploreConfig) -> ExploreConfig:
        return config.resolved()

    @staticmethod
    def env(config: ExploreConfig):
        return contextlib.nullcontext(resolve_task(config.env, config.max_episode_steps, config.mario_reward))

    def __init__(self, config: ExploreConfig, task: DiscreteTask):
        torch.manual_seed(config.seed)
        act_rng, replay_rng = streams.rng(config.seed, streams.ACTIONS), streams.rng(config.seed, streams.REPLAY)
        self.config, self.task, self.schedule = config, task, Schedule(config.steps, stats_every=STATS_EVERY)
        super().__init__(self.schedule, np.zeros(task.goal_space.visit_shape, np.int64))
        envs = task.make_vector_env(config.learner.num_envs, config.vector_env)
        self.collector = RolloutCollector(envs, config.learner.rollout_length, seed=config.seed)
        self.explorer = make_explorer(config, self.collector, task, act_rng, replay_rng)

    @property
    def count_visits(self):
        return visit_counter(self.task.goal_space, rollout_goals)

    def result(self, config: ExploreConfig, out, resumed_at: int, wall_time: float) -> ExplorationResult:
        reachable, queue, tracker = self.task.reachable(), self.explorer.queue, self.explorer.tracker
        novelty = cell_novelty(tracker.estimator, config.env, reachable) \
            if tracker and self.task.layout is not None else None
        return ExplorationResult(config, self.visits, self.explorer.attempts, self.explorer.successes, wall_time,
                                 queue.goals if queue is not None else None, reachable,
                                 queue.errors if queue is not None else None, novelty)

    def write_visits(self, result: ExplorationResult, out: Path) -> None:
        write_visits_csv(out / "visits.csv", result.visits, result.reachable)
        s = result.summary()
        plot_visit_heatmap(result.visits, result.reachable, result.queue_goals, out / "visits.png",
                           f"{result.label} on {s['env']}, seed {s['seed']}\nentropy {s['entropy']:.3f} "
                           f"of {s['max_entropy']:.3f}", result.goals_shown)


def cell_novelty(estimator, env: str, reachable: np.ndarray, chunk: int = 4096) -> np.ndarray:
    """The estimator's novelty of every reachable cell, the mean over its four facing
    directions' observations (the boundary is a set of cells; RND scores observations),
    scored ``chunk`` observations at a time so that a large maze needs little memory."""
    maze = make_env(env)
    maze.reset(seed=0)
    ys, xs = np.nonzero(reachable)
    scores = []
    cells = list(zip(xs, ys))
    per_chunk = max(1, chunk // 4)
    for start in range(0, len(cells), per_chunk):
        observations = []
        for x, y in cells[start:start + per_chunk]:
            observations += [maze.observe_at((int(x), int(y)), direction) for direction in range(4)]
        batch = {k: np.stack([o[k] for o in observations]) for k in ("image", "achieved_goal", "direction")}
        scores.append(estimator.novelty(batch).reshape(-1, 4).mean(axis=1))
    maze.close()
    novelty = np.full(reachable.shape, np.nan)
    if cells:
        novelty[ys, xs] = np.concatenate(scores)
    return novelty
