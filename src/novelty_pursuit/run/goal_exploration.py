"""Novelty-pursuit on a goal-based gymnasium env (``explore --env gym:ID``), Section 4 with
the adapter's goal space (``envs/goal_env.py``): the achieved goal (Fetch: the gripper's xyz)
is what RND scores, what the queue keeps (one entry per voxel) and what pi_g is asked to reach.

Each episode an env draws a goal from the queue (softmax over novelty, footnote 4); pi_g, a
DDPG + HER learner (A.5), acts towards it until the achieved goal is within the env's
threshold eps, and random actions take the rest of the episode, past the exploration
boundary. pi_g learns from its episodes stored whole with the pursued goal as desired goal;
HER relabels them. Before the queue holds states, and for ``random``, actions are uniform.

Only states whose achieved goal lies in the goal space are queued, so every goal drawn is
valid (A.3 resamples goals outside the table box; this never offers them). Exploration is
measured as Section 5.1 does on the mazes: the entropy of the visited distribution, here over
voxels of the goal space (``bin_size``; achieved goals outside the bounds count in the nearest
edge voxel), so the maximum is ln(number of voxels).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import torch

import novelty_pursuit.run.streams as streams
from novelty_pursuit.config import ExploreConfig
from novelty_pursuit.envs.goal_env import MAX_VOXELS, GoalEnvAdapter, open_adapter
from novelty_pursuit.pursuit.goal_pursuit import GoalOutcome, GoalPursuitActor
from novelty_pursuit.pursuit.goal_rewards import VoxelShaping
from novelty_pursuit.pursuit.goal_selection import ValueCutoff, goal_tracker
from novelty_pursuit.learners.agents import ReplayDDPG
from novelty_pursuit.run.collect import EpisodeCollector
from novelty_pursuit.run.exploration import STATS_EVERY, ExplorationRun
from novelty_pursuit.run.loop import Schedule
from novelty_pursuit.run.measure import ExplorationResult, visit_counter, write_visits_csv
from novelty_pursuit.pursuit.novelty import GoalNovelty
from novelty_pursuit.run.run_dir import open_run_outputs, save_png

class GoalPursuitExplorer:
    """Novelty-pursuit's explorer on a goal env, as the run's loop drives it (``loop.Side``):
    each turn every env draws a goal from the queue (softmax over novelty, footnote 4) and
    runs one whole episode, pi_g towards the goal and random actions past it (uniform
    actions throughout while the queue is empty, as Algorithm 1 starts the queue with randomly
    collected states, and for ``random``, which has no pi_g). RND,
    the queue and pi_g learn from pi_g's own turns (Section 4.1, Algorithm 1): pi_g stores its
    episodes with the pursued goals as desired goals (HER relabels them) and learns once a
    turn; pi_e's turns teach them nothing."""

    def __init__(self, collector: EpisodeCollector, adapter: GoalEnvAdapter, tracker, pi_g: ReplayDDPG | None,
                 act_rng: np.random.Generator, goal_rng: np.random.Generator, name: str,
                 leader: ReplayDDPG | None = None, lead_max: int = 0,
                 lead_rng: np.random.Generator | None = None):
        # ``tracker``: the novelty tracker, or MEGA's goal selection (goal_selection.goal_tracker);
        # only achieved goals inside the goal space are kept, so every goal drawn is valid (A.3)
        self.collector, self.adapter, self.tracker, self.pi_g = collector, adapter, tracker, pi_g
        self.queue = tracker.queue
        self.reads_observation = getattr(getattr(tracker, "estimator", None), "inputs", None) == "observation"
        self.actor = GoalPursuitActor(pi_g.ddpg if pi_g else None, adapter, act_rng, leader, lead_max, lead_rng)
        self.goal_rng, self.name = goal_rng, name
        self.attempts = self.successes = 0
        self._outcomes = None  # each env's GoalOutcome of the last turn (None: no goal)

    def collect(self):
        n = len(self.collector.envs)
        has_goal = np.full(n, self.pi_g is not None and len(self.queue) > 0)
        goals = np.zeros((n, self.adapter.goal_dim), np.float32)
        self.actor.start(goals, has_goal, lambda first: self.tracker.choose(self.goal_rng, first, len(first)))
        batch, episodes = self.collector.collect(self.actor)
        self.attempts += int(has_goal.sum())
        self.successes += int(self.actor.reached[has_goal].sum())
        self.tracker.pursued(self.actor.reached[has_goal])
        left = self.adapter.goal_space.distance(batch["achieved"][:, -1], goals)
        novelty = float(self.queue.errors.mean()) if len(self.queue) else math.nan
        self._outcomes = [GoalOutcome(bool(reached), 0.0 if reached else float(d), novelty) if given else None
                          for given, reached, d in zip(has_goal, self.actor.reached, left)]
        return {**batch, "goals": goals, "has_goal": has_goal}, episodes

    def learn(self, batch, progress: float) -> None:
        states = {"achieved_goal": batch["achieved"][:, :-1].reshape(-1, self.adapter.goal_dim)}
        if self.reads_observation:  # RND on the observation (A.4): the states carry it
            states["observation"] = batch["obs"][:, :-1].reshape(len(states["achieved_goal"]), -1)
        self.tracker.observe(states)
        has_goal = batch["has_goal"]
        if has_goal.any():
            pursued = np.repeat(batch["goals"][has_goal][:, None], self.adapter.horizon, axis=1)
            self.pi_g.store(batch["obs"][has_goal], batch["achieved"][has_goal], pursued,
                            batch["actions"][has_goal], batch["rewards"][has_goal])
            self.pi_g.learn()

    def learn_from_other(self, batch, progress: float) -> None:
        """Nothing: RND, the queue and pi_g's updates follow pi_g's own steps alone, on every env
        (Section 4.1, Algorithm 1)."""

    def goal_outcomes(self):
        outcomes, self._outcomes = self._outcomes, None
        return outcomes


class GoalExploration(ExplorationRun):
    """Exploration on a goal env: pi_g a DDPG + HER learner, one whole episode per env a turn."""

    @staticmethod
    def env(config: ExploreConfig):
        return open_adapter(config.env, config.bin_size, config.env_kwargs, max_voxels=MAX_VOXELS)

    def __init__(self, config: ExploreConfig, adapter: GoalEnvAdapter):
        config = config.resolved(adapter.horizon)  # the budget in the env's episodes
        torch.manual_seed(config.seed)
        act_rng = streams.rng(config.seed, streams.GOAL_ACTIONS)
        replay_rng = streams.rng(config.seed, streams.GOAL_REPLAY)
        goal_rng = streams.rng(config.seed, streams.GOALS)
        cfg, p, space, T = config.learner, config.pursuit, adapter.goal_space, adapter.horizon
        pursue = config.method == "novelty-pursuit"
        shaping, reward_range = None, adapter.reward_range
        if config.pi_g_shaping == "experience":  # Eq. 3 over experienced paths between voxels: +-1 a step
            shaping = VoxelShaping(space.low, config.shaping_bin_size or space.threshold)
            reward_range = (reward_range[0] - 1.0, reward_range[1] + 1.0)
        goal_policy = ReplayDDPG.for_env(adapter, cfg, cfg.discount(T), reward_range, act_rng,
                                         replay_rng, device=config.device, shaping=shaping) if pursue else None
        cutoff = ValueCutoff(goal_policy.ddpg.value, adapter.reward_range, goal_policy.ddpg.gamma, T) \
            if pursue and shaping is None else None  # a shaped value is no reachability (goal_selection.py)
        tracker = goal_tracker(p, lambda: GoalNovelty(config.seed, p.rnd_learning_rate, space, p.rnd_inputs,
                                                      config.device, cfg.precision, adapter.obs_dim),
                               space, config.seed, cutoff)
        self.config, self.adapter, self.schedule = config, adapter, Schedule(config.steps, stats_every=STATS_EVERY)
        super().__init__(self.schedule, np.zeros(space.visit_shape, np.int64))
        self.collector = EpisodeCollector(adapter, cfg.num_envs, config.seed)
        self.explorer = GoalPursuitExplorer(self.collector, adapter, tracker, goal_policy, act_rng, goal_rng,
                                            config.method)

    @property
    def count_visits(self):
        return visit_counter(self.adapter.goal_space,
                             lambda batch: batch["achieved"][:, :-1].reshape(-1, self.adapter.goal_dim))

    @property
    def learners(self) -> dict:
        return {"pi_g": self.explorer.pi_g} if self.explorer.pi_g is not None else {}

    def open_outputs(self, out, config: ExploreConfig, resume: bool):
        return open_run_outputs(out, {**config.to_dict(), "goal_space": self.adapter.goal_space.describe()}, None)

    def result(self, config: ExploreConfig, out, resumed_at: int, wall_time: float) -> ExplorationResult:
        queue = self.explorer.queue
        queued = np.array([s["achieved_goal"] for s in queue.states()]) if len(queue) else None
        return ExplorationResult(config, self.visits, self.explorer.attempts, self.explorer.successes, wall_time,
                                 queued, goal_space=self.adapter.goal_space.describe())

    def write_visits(self, result: ExplorationResult, out: Path) -> None:
        write_visits_csv(out / "visits.csv", result.visits, result.visits > 0, grid=False)
        _plot_visits(result, self.adapter.goal_space, out / "visits.png")


def _plot_visits(result: ExplorationResult, space, path: Path) -> None:
    """The visited achieved goals seen from above (voxel counts summed over the last axis of
    a 3-D goal space), the queue's goals as dots: Figure 7's picture for a continuous space."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    counts = result.visits.sum(axis=tuple(range(2, result.visits.ndim))) if result.visits.ndim > 2 \
        else result.visits.reshape(result.visits.shape[0], -1)
    fig, ax = plt.subplots(figsize=(5.2, 4.4))
    extent = (space.low[0], space.low[0] + counts.shape[0] * space.bin_size,
              space.low[1], space.low[1] + counts.shape[1] * space.bin_size) if counts.shape[1] > 1 else None
    image = ax.imshow(np.log10(counts.T + 1.0), origin="lower", cmap="viridis", extent=extent, aspect="auto")
    fig.colorbar(image, ax=ax, label="log10(visits + 1)")
    if result.queue_goals is not None and len(result.queue_goals) and extent is not None:
        ax.scatter(result.queue_goals[:, 0], result.queue_goals[:, 1], s=12, color="white", edgecolors="black",
                   linewidths=0.5, label=result.goals_shown)
        ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.1), fontsize=8, frameon=False)
    s = result.summary()
    ax.set_title(f"{result.label} on {s['env']}, seed {s['seed']}, {s['steps']} steps\n"
                 f"entropy {s['entropy']:.3f} of {s['max_entropy']:.3f}, {s['visited_voxels']}/{s['voxels']} voxels",
                 fontsize=8)  # a named variant's label on a gym:ID is long
    ax.set_xlabel("achieved goal x")
    ax.set_ylabel("achieved goal y")
    fig.tight_layout()
    save_png(fig, path, dpi=110)
    plt.close(fig)
