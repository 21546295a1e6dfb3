"""Training runs: a config (data, the paper's values as defaults) and the loop that composes
an environment, a rollout collector, a learner and a replay buffer.

The loop is ACER's (Wang et al. Algorithm 1 as baselines runs it): collect T steps in N
envs, one on-policy update, store the rollout, then Poisson(replay_ratio) updates on replayed
rollouts once ``replay_start`` transitions are stored.
"""

from __future__ import annotations

import dataclasses
import math
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm.auto import tqdm

from novelty_pursuit.buffers import Episode, RolloutCollector, TrajectoryReplay, rollout_to_torch, sample_categorical
from novelty_pursuit.checkpoint import save_checkpoint
from novelty_pursuit.envs import make_vector_env, resolve_maze
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.acer import ACER, ACERConfig
from novelty_pursuit.networks import build_model, obs_to_torch
from novelty_pursuit.plotting import plot_learning_curve
from novelty_pursuit.run_dir import MetricsWriter, prepare_out_dir, read_metrics, write_json

METHODS = ("vanilla",)
# Table 3: total training steps. A custom maze gets Empty Room's budget.
PAPER_STEPS = {"empty-room": 200_000, "four-rooms": 500_000}
DEFAULT_STEPS = 200_000


@dataclass
class TrainConfig:
    env: str = field(default="empty-room", metadata={"help": "empty-room, four-rooms or maze:PATH"})
    method: str = field(default="vanilla", metadata={"help": "exploration method: " + ", ".join(METHODS)})
    steps: int | None = field(
        default=None, metadata={"help": "environment steps; default Table 3's (200K Empty Room, 500K Four Rooms)"}
    )
    seed: int = field(default=0, metadata={"help": "seed of networks, action sampling, replay and envs"})
    max_episode_steps: int | None = field(
        default=None, metadata={"help": "episode step limit; default A.3's (190 Empty Room, 500 Four Rooms)"}
    )
    torch_threads: int = field(default=1, metadata={"help": "PyTorch CPU threads (small nets run best on 1)"})
    checkpoint_interval: int = field(default=50_000, metadata={"help": "environment steps between checkpoints"})
    acer: ACERConfig = field(default_factory=ACERConfig)

    def resolved(self) -> TrainConfig:
        """A validated copy with the env's default step budget filled in."""
        self.validate()
        steps = self.steps if self.steps is not None else PAPER_STEPS.get(self.env, DEFAULT_STEPS)
        return dataclasses.replace(self, steps=steps)

    def validate(self) -> None:
        if self.method not in METHODS:
            raise NoveltyPursuitError(f"unknown method {self.method!r}; known: {', '.join(METHODS)}")
        resolve_maze(self.env, self.max_episode_steps)  # unknown env or malformed layout
        if self.steps is not None and self.steps <= 0:
            raise NoveltyPursuitError(f"steps must be positive, got {self.steps}")
        if self.torch_threads <= 0:
            raise NoveltyPursuitError(f"torch-threads must be positive, got {self.torch_threads}")
        if self.checkpoint_interval <= 0:
            raise NoveltyPursuitError(f"checkpoint-interval must be positive, got {self.checkpoint_interval}")
        self.acer.validate()

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)

    @classmethod
    def from_dict(cls, data: dict) -> TrainConfig:
        try:
            acer = ACERConfig(**data.get("acer", {}))
            return cls(**{**data, "acer": acer})
        except TypeError as exc:
            raise NoveltyPursuitError(f"config does not match this version of novelty-pursuit: {exc}") from None


@dataclass
class TrainResult:
    config: TrainConfig
    episodes: list[Episode]
    steps: int
    out_dir: Path | None

    def final_return(self, last: int = 20) -> float:
        """Mean return of the last ``last`` episodes (NaN before any episode ended)."""
        tail = [e.episode_return for e in self.episodes[-last:]]
        return float(np.mean(tail)) if tail else math.nan


def train(
    config: TrainConfig,
    out_dir: str | Path | None = None,
    force: bool = False,
    progress: bool = True,
) -> TrainResult:
    """Train ``config.method`` on ``config.env``; with ``out_dir``, write the run's files.

    ``out_dir`` gets ``config.json``, ``metrics.csv`` (step, episode_return,
    episode_length per finished episode), ``tensorboard/``, ``checkpoints/`` and
    ``learning_curve.png``. Bad input raises :class:`NoveltyPursuitError` before anything
    is written.
    """
    config = config.resolved()
    out = prepare_out_dir(out_dir, force) if out_dir is not None else None
    cfg = config.acer
    torch.set_num_threads(config.torch_threads)
    torch.manual_seed(config.seed)
    act_rng = np.random.default_rng([config.seed, 1])
    replay_rng = np.random.default_rng([config.seed, 2])

    envs = make_vector_env(config.env, cfg.num_envs, config.max_episode_steps)
    learner = ACER(build_model(envs, cfg.observe_direction), cfg)
    collector = RolloutCollector(envs, cfg.rollout_length, seed=config.seed)
    replay: TrajectoryReplay | None = None

    def act(obs: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
        probs = learner.action_probs(obs_to_torch(obs)).numpy()
        return sample_categorical(probs, act_rng), probs

    writer = None
    if out is not None:
        write_json(out / "config.json", config.to_dict())
        (out / "checkpoints").mkdir(exist_ok=True)
        writer = MetricsWriter(out)
    episodes: list[Episode] = []
    recent = deque(maxlen=20)
    next_checkpoint = config.checkpoint_interval
    bar = tqdm(total=config.steps, unit="step", unit_scale=True, disable=not progress, dynamic_ncols=True,
               desc=f"{config.method} {config.env}")
    try:
        iteration = 0
        while collector.env_steps < config.steps:
            rollout, finished = collector.collect(act)
            lr = learner.learning_rate_at(collector.env_steps / config.steps)
            stats = learner.update(rollout_to_torch(rollout), lr)
            iteration += 1
            if replay is None:
                replay = TrajectoryReplay(cfg.buffer_size, rollout)
            replay.add(rollout)
            if cfg.replay_ratio > 0 and replay.num_transitions >= cfg.replay_start:
                for _ in range(replay_rng.poisson(cfg.replay_ratio)):
                    learner.update(rollout_to_torch(replay.sample(replay_rng)), lr)

            episodes.extend(finished)
            recent.extend(e.episode_return for e in finished)
            bar.update(collector.env_steps - bar.n)
            if recent:
                bar.set_postfix(recent_return=f"{np.mean(recent):+.3f}", refresh=False)
            if writer is not None:
                for e in finished:
                    writer.episode(e.step, e.episode_return, e.episode_length)
                if iteration % 10 == 0:  # on-policy update stats
                    writer.scalars(collector.env_steps, {**stats, "learning_rate": lr}, "acer")
                if collector.env_steps >= next_checkpoint:
                    save_checkpoint(out / "checkpoints" / f"step_{collector.env_steps:08d}.pt",
                                    config.to_dict(), collector.env_steps, learner.state_dict())
                    next_checkpoint += config.checkpoint_interval
                    writer.flush()
    finally:
        bar.close()
        envs.close()
        if writer is not None:
            writer.close()
            save_checkpoint(out / "checkpoints" / "final.pt", config.to_dict(), collector.env_steps,
                            learner.state_dict())
            plot_learning_curve(read_metrics(out / "metrics.csv"), out / "learning_curve.png",
                                f"{config.method} ACER on {config.env}, seed {config.seed}")
    return TrainResult(config, episodes, collector.env_steps, out)
