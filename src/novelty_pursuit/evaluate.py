"""Run a saved policy for a number of episodes."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from novelty_pursuit.buffers import sample_categorical
from novelty_pursuit.checkpoint import load_checkpoint
from novelty_pursuit.envs import make_env
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.networks import build_model, obs_to_torch

if TYPE_CHECKING:
    from novelty_pursuit.train import TrainConfig


@dataclass
class EvaluationResult:
    returns: list[float]
    lengths: list[int]
    checkpoint_step: int
    greedy: bool

    @property
    def mean(self) -> float:
        return float(np.mean(self.returns))

    @property
    def std(self) -> float:
        return float(np.std(self.returns))


def load_policy(checkpoint: str | Path) -> tuple[TrainConfig, torch.nn.Module, int]:
    from novelty_pursuit.train import TrainConfig  # train imports this module

    state = load_checkpoint(checkpoint)
    config = TrainConfig.from_dict(state["config"])
    model = build_model(make_env(config.env, config.max_episode_steps), config.acer.observe_direction)
    try:
        model.load_state_dict(state["model"])
    except (RuntimeError, TypeError, AttributeError):
        raise NoveltyPursuitError(f"checkpoint {checkpoint} holds weights that do not fit its network") from None
    return config, model.eval(), int(state["step"])


@torch.no_grad()
def play_episodes(model: torch.nn.Module, env, reset_seeds, rng: np.random.Generator,
                  greedy: bool = False) -> tuple[list[float], list[int]]:
    """Returns and lengths of one episode per reset seed, acting with ``model``'s policy:
    sampled from pi with ``rng``, or ``greedy`` (argmax). Used by ``evaluate`` and by the
    periodic evaluations during training."""
    returns, lengths = [], []
    for reset_seed in reset_seeds:
        obs, _ = env.reset(seed=reset_seed)
        total, length, done = 0.0, 0, False
        while not done:
            batch = obs_to_torch({key: np.asarray(value)[None] for key, value in obs.items()})
            probs = torch.softmax(model(batch)[0], -1).numpy()
            action = int(probs.argmax()) if greedy else int(sample_categorical(probs, rng)[0])
            obs, reward, terminated, truncated, _ = env.step(action)
            total += float(reward)
            length += 1
            done = terminated or truncated
        returns.append(total)
        lengths.append(length)
    return returns, lengths


def evaluate(checkpoint: str | Path, episodes: int = 10, seed: int = 0, greedy: bool = False) -> EvaluationResult:
    """Mean episode return of the checkpoint's policy: sampled from pi (as it was trained),
    or ``greedy`` (argmax)."""
    if episodes <= 0:
        raise NoveltyPursuitError(f"episodes must be positive, got {episodes}")
    config, model, step = load_policy(checkpoint)
    env = make_env(config.env, config.max_episode_steps)
    returns, lengths = play_episodes(model, env, [seed + k for k in range(episodes)], np.random.default_rng(seed),
                                     greedy)
    env.close()
    return EvaluationResult(returns, lengths, step, greedy)
