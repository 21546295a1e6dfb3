"""ACER as an agent: the learner plus its trajectory replay, as every method uses it.

One ``learn`` call is ACER's iteration (Wang et al. Algorithm 1, as baselines runs it): an
update on the fresh rollout, then Poisson(replay_ratio) updates on replayed rollouts once
``replay_start`` transitions are stored. The rollout may come from another policy
(novelty-pursuit's pi_e learns from pi_g's rollouts); its stored behaviour probabilities
make the importance weights right.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from novelty_pursuit.buffers import Rollout, TrajectoryReplay, rollout_to_torch
from novelty_pursuit.learners.acer import ACER, ACERConfig
from novelty_pursuit.networks import obs_to_torch


class ReplayACER:
    def __init__(self, model, config: ACERConfig, replay_rng: np.random.Generator,
                 to_batch: Callable[[Rollout], dict] = rollout_to_torch):
        self.acer = ACER(model, config)
        self.config = config
        self.replay_rng = replay_rng
        self.to_batch = to_batch
        self.replay: TrajectoryReplay | None = None
        self.iterations = 0  # learn calls: one per rollout learnt from
        self.updates = 0  # gradient steps, replayed ones included
        self.last_stats: dict[str, float] = {}  # of the newest on-policy update, for logging

    def policy(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.acer.action_probs(obs_to_torch(obs)).numpy()

    def sample_replay(self) -> dict:
        return self.to_batch(self.replay.sample(self.replay_rng))

    def remember(self, rollout: Rollout) -> None:
        """Store ``rollout`` in replay without an update. The ring keeps every rollout of a
        run in time order, which HER's future goals rely on (``sample_timeline``)."""
        if self.replay is None:
            self.replay = TrajectoryReplay(self.config.buffer_size, rollout)
        self.replay.add(rollout)

    def learn(self, rollout: Rollout, progress: float) -> dict[str, float]:
        """One ACER iteration on ``rollout``; ``progress`` (fraction of the budget used)
        sets the linearly decayed learning rate."""
        lr = self.acer.learning_rate_at(progress)
        self.iterations += 1
        stats = self.acer.update(self.to_batch(rollout), lr)
        self.updates += 1
        self.remember(rollout)
        if self.config.replay_ratio > 0 and self.replay.num_transitions >= self.config.replay_start:
            for _ in range(self.replay_rng.poisson(self.config.replay_ratio)):
                self.acer.update(self.sample_replay(), lr)
                self.updates += 1
        self.last_stats = {**stats, "learning_rate": lr}
        return self.last_stats

    def state_dict(self) -> dict:
        return self.acer.state_dict()
