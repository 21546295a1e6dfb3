"""Learners as agents: each learner with its replay, as every method uses it. ``ReplayACER``
(discrete actions: mazes) and ``ReplayDDPG`` (continuous: Fetch) share one shape: ``learn`` or
``store`` + ``learn`` on the experience of a rollout or cycle, ``state_dict`` for checkpoints.

ReplayACER:

One ``learn`` call is ACER's iteration (Wang et al. Algorithm 1, as baselines runs it): an
update on the fresh rollout, then Poisson(replay_ratio) updates on replayed rollouts once
``replay_start`` transitions are stored. The rollout may come from another policy
(novelty-pursuit's pi_e learns from pi_g's rollouts); its stored behaviour probabilities
make the importance weights right.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from typing import Protocol, runtime_checkable

import numpy as np

from novelty_pursuit.learners.buffers import FrameStackReplay, Rollout, TrajectoryReplay, rollout_to_torch
from novelty_pursuit.run.collect import sample_categorical
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.her_replay import EpisodeReplay, to_torch
from novelty_pursuit.learners.acer import ACER, ACERConfig
from novelty_pursuit.learners.ddpg import DDPG
from novelty_pursuit.learners.networks import obs_to_torch


@runtime_checkable
class Learner(Protocol):
    """What every method asks of a learner: actions for a batch of observations,
    learning from the experience just collected (and its replay), and its state for
    checkpoints. ``ReplayACER`` (discrete actions) and ``ReplayDDPG`` (continuous) are the
    two; pi_g is a learner with the goal in its input and a goal reward, pi_e a learner on
    the environment's rewards from the same experience. The arguments differ with the
    action space (ACER samples from its policy and returns the behaviour probabilities its
    importance weights need; DDPG acts towards a goal with or without exploration noise)."""

    last_stats: dict[str, float]  # of the newest learn call: what the run's loop logs

    def act(self, obs, *args): ...

    def learn(self, *args) -> dict[str, float]: ...

    def state_dict(self) -> dict: ...


class ReplayACER:
    def __init__(self, model, config: ACERConfig, replay_rng: np.random.Generator,
                 to_batch: Callable[[Rollout], dict] = rollout_to_torch, frame_stack: bool = False):
        self.acer = ACER(model, config)
        self.frame_stack = frame_stack  # images are stacks of frames: store each frame once (FrameStackReplay)
        self.config = config
        self.replay_rng = replay_rng
        self.to_batch = to_batch
        self.replay: TrajectoryReplay | None = None
        self.iterations = 0  # learn calls: one per rollout learnt from
        self.updates = 0  # gradient steps, replayed ones included
        self.last_stats: dict[str, float] = {}  # of the newest on-policy update, for logging

    def policy(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.acer.action_probs(obs_to_torch(obs)).cpu().numpy()

    def frozen(self) -> ReplayACER:
        """An actor of the policy as it is now: ``act`` on a copy of the network, so that envs
        can collect with it while this learner goes on updating (``TrainConfig.overlap``)."""
        actor = copy.copy(self)
        actor.acer = copy.copy(self.acer)
        actor.acer.model = copy.deepcopy(self.acer.model)
        return actor

    def act(self, obs: dict[str, np.ndarray], rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """Actions sampled from pi (one ``rng`` draw per env) and the probabilities they came
        from, which the rollout stores as the behaviour policy mu."""
        probs = self.policy(obs)
        return sample_categorical(probs, rng), probs

    def sample_replay(self) -> dict:
        return self.to_batch(self.replay.sample(self.replay_rng))

    def remember(self, rollout: Rollout, stored_in: TrajectoryReplay | None = None) -> None:
        """Store ``rollout`` in replay without an update. The ring keeps every rollout of a
        run in time order, which HER's future goals rely on (``sample_timeline``).
        ``stored_in``: a replay whose newest rollout this is, borrowed instead of copied."""
        if self.replay is None:
            kind = FrameStackReplay if self.frame_stack else TrajectoryReplay
            self.replay = kind(self.config.buffer_size, rollout)
        if stored_in is None:
            self.replay.add(rollout)
        else:
            self.replay.borrow(stored_in)

    def learn(self, rollout: Rollout, progress: float, stored_in: TrajectoryReplay | None = None) -> dict[str, float]:
        """One ACER iteration on ``rollout``; ``progress`` (fraction of the budget used)
        sets the linearly decayed learning rate. ``stored_in``: as ``remember``'s."""
        lr = self.acer.learning_rate_at(progress)
        self.iterations += 1
        stats = self.acer.update(self.to_batch(rollout), lr)
        self.updates += 1
        self.remember(rollout, stored_in)
        if self.config.replay_ratio > 0 and self.replay.num_transitions >= self.config.replay_start:
            for _ in range(self.replay_rng.poisson(self.config.replay_ratio)):
                self.acer.update(self.sample_replay(), lr)
                self.updates += 1
        self.last_stats = {**stats, "learning_rate": lr}
        return self.last_stats

    def state_dict(self) -> dict:
        return self.acer.state_dict()


def check_value_bound(config, adapter) -> None:
    """``DDPGConfig.value_bound`` "state" needs an env that states its return bound per state."""
    if config.value_bound == "state" and not adapter.has_return_bound:
        raise NoveltyPursuitError(f"--ddpg-value-bound state: {adapter.env_id} states no bound on what an episode can "
                                  "still collect from a state (the sphere task does)")


class ReplayDDPG:
    """DDPG with its replay of whole episodes, per cycle as baselines' HER (``her/her.py``):
    ``store`` the cycle's episodes and feed the normalisers HER transitions of them, then
    ``learn``: ``n_batches`` updates and one Polyak step (or one after each update,
    ``target_update``). With ``compute_reward`` the goals are relabelled (HER, k =
    ``replay_k``), plus ``env_reward_weight`` times the env's stored rewards; without, the
    learner uses the env's stored rewards (pi_e, vanilla and bonus on the sphere task)."""

    # DDPGConfig.value_bound "state": obs -> the most an episode can still collect, plus what a
    # bonus can add (class attributes: resume points written before them load unbounded, as written)
    return_bound: Callable[[np.ndarray], np.ndarray] | None = None
    bound_slack = np.float32(0.0)

    def __init__(self, ddpg: DDPG, replay: EpisodeReplay, replay_rng: np.random.Generator,
                 compute_reward: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                 env_reward_weight: float = 0.0, shaping=None):
        self.ddpg, self.replay, self.rng = ddpg, replay, replay_rng
        self.compute_reward, self.env_reward_weight = compute_reward, env_reward_weight
        self.shaping = shaping  # a shaping term added to the goal reward (goal_rewards.VoxelShaping)
        self.replay_k = ddpg.config.replay_k if compute_reward is not None else 0
        self.last_stats: dict[str, float] = {}  # of the newest learn call, for logging

    @classmethod
    def for_env(cls, adapter, config, gamma: float, reward_range: tuple[float, float],
                act_rng: np.random.Generator, replay_rng: np.random.Generator, goal_conditioned: bool = True,
                env_reward_weight: float = 0.0, device: str = "cpu", shaping=None,
                bound_slack: float = 0.0, goal_reward=None) -> ReplayDDPG:
        """A learner sized for ``adapter``'s env (``envs.goal_env.GoalEnvAdapter``): goal-conditioned
        with HER on the env's ``compute_reward`` (pi_g, DDPG + HER; ``goal_reward`` in its place,
        e.g. ``goal_rewards.no_goal_reward`` beside Eq. 3's shaping), or reading the observation
        alone and learning from the env's rewards (pi_e on the sphere task). ``bound_slack``: what
        rewards beside the env's (a bonus) can add to the return bound of ``value_bound`` "state"."""
        goal_dim = adapter.goal_dim if goal_conditioned else 0
        config = config.for_horizon(adapter.horizon)
        ddpg = DDPG(adapter.obs_dim, goal_dim, adapter.action_dim, adapter.max_u, config, gamma, reward_range, act_rng,
                    device)
        replay = EpisodeReplay(config.buffer_size, adapter.horizon, adapter.obs_dim, goal_dim, adapter.action_dim)
        learner = cls(ddpg, replay, replay_rng, (goal_reward or adapter.compute_reward) if goal_conditioned else None,
                      env_reward_weight, shaping)
        if goal_conditioned:
            config.refuse_env_return_options("a goal-conditioned critic")
        check_value_bound(config, adapter)
        if config.value_bound == "state":
            learner.return_bound, learner.bound_slack = adapter.return_bound, np.float32(bound_slack)
        return learner

    def act(self, obs: np.ndarray, goal: np.ndarray, explore: bool) -> np.ndarray:
        return self.ddpg.act(obs, goal, explore)

    def store(self, obs, achieved, desired, actions, rewards=None) -> None:
        slots = self.replay.add(obs, achieved, desired, actions, rewards)
        if self.shaping is not None:  # the graph knows the stored moves before any is sampled
            self.shaping.observe(achieved)
        stats = self.replay.sample(len(obs) * self.replay.horizon, self.rng, self.replay_k, self.compute_reward, slots,
                                   self.env_reward_weight, self.shaping)
        self.ddpg.observe_inputs(stats["obs"], stats["goal"])

    def _batch(self) -> dict:
        config = self.ddpg.config
        batch = self.replay.sample(config.batch_size, self.rng, self.replay_k, self.compute_reward,
                                   env_reward_weight=self.env_reward_weight, shaping=self.shaping,
                                   n_step=config.n_step, gamma=self.ddpg.gamma)
        if self.return_bound is not None:
            batch["return_bound"] = self.return_bound(batch["next_obs"]) + self.bound_slack
        return to_torch(batch)

    def learn(self) -> dict[str, float]:
        losses = [self.ddpg.update(self._batch()) for _ in range(self.ddpg.config.n_batches)]
        self.ddpg.update_target()
        # each loss over the updates that report it (TD3's skipped actor steps report none)
        keys = dict.fromkeys(k for l in losses for k in l)
        self.last_stats = {k: float(np.mean([l[k] for l in losses if k in l])) for k in keys}
        return self.last_stats

    def state_dict(self) -> dict:
        return self.ddpg.state_dict()
