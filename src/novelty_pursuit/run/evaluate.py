"""Every evaluation of a policy: the reported policy's during an ACER run (``Evaluator``), a goal
env's deterministic test episodes (``test_episodes``: the sphere task's pi_e, DDPG + HER's
tests), and a saved policy's (``evaluate``, the command)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch

from novelty_pursuit.run.collect import sample_categorical
from novelty_pursuit.run.checkpoint import load_checkpoint
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.envs import make_env, resolve_task
from novelty_pursuit.envs.layout import parse_layout
from novelty_pursuit.envs.maze import MazeEnv
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.networks import build_model, obs_to_torch
from novelty_pursuit.options import SEED_MAX, check_number
from novelty_pursuit.registry import MAZE_PREFIX, check_stored_env
from novelty_pursuit.run.measure import Evaluation
import novelty_pursuit.run.streams as streams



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


def checkpoint_env(config: TrainConfig, state: dict) -> MazeEnv:
    """The env a checkpoint's policy was trained on: a custom maze from the layout text the
    checkpoint stores (not from its file, which may have changed or be elsewhere)."""
    if config.env.startswith(MAZE_PREFIX) and "layout_text" in state:
        return MazeEnv(parse_layout(state["layout_text"], source=config.env[len(MAZE_PREFIX):]),
                       max_steps=config.max_episode_steps)
    return make_env(config.env, config.max_episode_steps)


def checkpoint_path(checkpoint: str | Path) -> Path:
    """The checkpoint a path names: a file, or a finished run's folder (``checkpoints/final.pt``)."""
    path = Path(checkpoint)
    if not path.is_dir():
        return path
    if (path / "checkpoints" / "final.pt").is_file():
        return path / "checkpoints" / "final.pt"
    raise NoveltyPursuitError(f"{path} is a folder, not a checkpoint; give a .pt file such as "
                              f"{path}/checkpoints/final.pt")


def load_policy(checkpoint: str | Path) -> tuple[TrainConfig, torch.nn.Module, int, MazeEnv]:
    """A maze checkpoint's settings, policy network, step and env (``checkpoint_env``)."""
    return _maze_policy(load_checkpoint(checkpoint_path(checkpoint)), checkpoint)


def _maze_policy(state: dict, checkpoint) -> tuple[TrainConfig, torch.nn.Module, int, MazeEnv]:
    config = TrainConfig.from_dict(state["config"])
    env = checkpoint_env(config, state)
    model = build_model(env, config.learner.observe_direction)
    try:
        model.load_state_dict(state["model"])
    except (RuntimeError, TypeError, AttributeError):
        raise NoveltyPursuitError(f"checkpoint {checkpoint} holds weights that do not fit its network") from None
    return config, model.eval(), int(state["step"]), env


def play(env, act, reset_seeds, succeeded=None) -> tuple[list[float], list[int], list[bool]]:
    """Returns, lengths and successes of one episode per reset seed, ``act(obs)`` choosing each
    action; ``succeeded(reward, terminated, info)`` of the last step says whether the episode
    succeeded (the env adapter's ``succeeded``; None: none is counted)."""
    returns, lengths, successes = [], [], []
    for reset_seed in reset_seeds:
        obs, _ = env.reset(seed=reset_seed)
        total, length, done = 0.0, 0, False
        while not done:
            obs, reward, terminated, truncated, info = env.step(act(obs))
            total, length, done = total + float(reward), length + 1, terminated or truncated
        returns.append(total)
        lengths.append(length)
        successes.append(succeeded is not None and succeeded(float(reward), terminated, info))
    return returns, lengths, successes


@torch.no_grad()
def play_episodes(model: torch.nn.Module, env, reset_seeds, rng: np.random.Generator,
                  greedy: bool = False, succeeded=None) -> tuple[list[float], list[int], list[bool]]:
    """``play`` with ``model``'s policy: sampled from pi with ``rng``, or ``greedy`` (argmax).
    Used by ``evaluate`` and by the periodic evaluations during training."""
    def act(obs) -> int:
        probs = torch.softmax(model(obs_to_torch({key: np.asarray(value)[None] for key, value in obs.items()}))[0],
                              -1).numpy()
        return int(probs.argmax()) if greedy else int(sample_categorical(probs, rng)[0])

    return play(env, act, reset_seeds, succeeded)


class Evaluator:
    """Runs the reported policy for a few episodes in its own env, with its own random
    stream, under no_grad: training state and training random streams are untouched. The
    stream is seeded by (seed, step), so an evaluation does not depend on earlier ones."""

    def __init__(self, config: TrainConfig):
        task = resolve_task(config.env, config.max_episode_steps, config.mario_reward)
        self.env, self.succeeded = task.make_env(), task.succeeded
        self.greedy, self.seed = config.eval_greedy, config.seed

    def __call__(self, model: torch.nn.Module, step: int, episodes: int) -> Evaluation:
        """The run's own mode, then the other one on the same reset seeds (each episode's
        reset reseeds the env, and greedy acting draws nothing, so neither changes the other)."""
        seeds = [self.seed * 1000 + k for k in range(episodes)]
        rng = streams.rng(self.seed, streams.EVALUATION, step)
        returns, lengths, successes = play_episodes(model, self.env, seeds, rng, self.greedy, self.succeeded)
        alternate, alternate_lengths, alternate_successes = play_episodes(model, self.env, seeds, rng,
                                                                          not self.greedy, self.succeeded)
        return Evaluation(step, returns, lengths, self.greedy, alternate, alternate_lengths, successes,
                          alternate_successes)


def test_episodes(collector, act, episodes: int, offsets: np.ndarray | None = None) -> dict[str, list]:
    """``episodes`` whole test episodes in ``collector``'s envs (``collect.EpisodeCollector``), its
    envs' count at a time, ``act(obs, achieved, desired)`` choosing the actions (a deterministic
    actor); ``offsets`` ``[episodes, 3]``: each episode's start moved by its gripper offset (the
    sphere task's perturbed starts). Each episode's return, spheres caught, success and start."""
    found = {"returns": [], "spheres": [], "success": [], "starts": []}
    n = len(collector.envs)
    for start in range(0, episodes, n):
        options = None if offsets is None else \
            [{"gripper_offset": offsets[k]} if k < len(offsets) else None for k in range(start, start + n)]
        batch, _ = collector.collect(act, options)
        for key, values in (("returns", batch["returns"]), ("spheres", batch["spheres"]),
                            ("success", batch["success"]), ("starts", batch["achieved"][:, 0])):
            found[key] += values.tolist()
    return {key: values[:episodes] for key, values in found.items()}


def _evaluate_goal_env(state: dict, episodes: int, seed: int) -> EvaluationResult:
    """A DDPG checkpoint of a goal env run: its deterministic actor for ``episodes`` episodes
    (DDPG + HER on the env's goals, or the sphere task's pi_e, which reads no goal)."""
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.learners.ddpg import DDPG

    her = state["kind"] == "ddpg-her"
    config = TrainConfig.from_dict(state["config"])
    adapter = GoalEnvAdapter(config.env, env_kwargs=config.env_kwargs)
    goal_dim = adapter.goal_dim if her else 0
    # acting only: the discount and the return range matter to the critic's targets, not here;
    # pi_e's networks are its learner's (twin critics with td3)
    ddpg = DDPG(adapter.obs_dim, goal_dim, adapter.action_dim, adapter.max_u,
                config.learner if her else config.pi_e_ddpg(), 0.98, (-1.0, 0.0),
                np.random.default_rng(seed))
    try:
        ddpg.load_state_dict(state["model"])
    except (RuntimeError, KeyError, TypeError):
        raise NoveltyPursuitError("checkpoint holds weights that do not fit its network") from None
    env = adapter.make()
    returns, lengths, _ = play(env, lambda obs: ddpg.act(obs["observation"][None], obs["desired_goal"][None] if her
                                                         else np.zeros((1, 0)), False)[0], range(seed, seed + episodes))
    env.close()
    adapter.close()
    return EvaluationResult(returns, lengths, int(state["step"]), greedy=True)


def evaluate(checkpoint: str | Path, episodes: int = 10, seed: int = 0, greedy: bool = False,
             env: str | None = None) -> EvaluationResult:
    """Mean episode return of the checkpoint's policy: sampled from pi (as it was trained),
    or ``greedy`` (argmax); a goal env's DDPG actor is deterministic. The checkpoint's env is
    made only where it names no module to import, or ``env`` names it too
    (``registry.check_stored_env``)."""
    check_number("episodes", episodes, 1, 10**6, integer=True)
    check_number("seed", seed, 0, SEED_MAX, integer=True)
    state = load_checkpoint(checkpoint_path(checkpoint))  # read once
    stored = state["config"].get("env") if isinstance(state.get("config"), dict) else None
    check_stored_env(stored, env, f"checkpoint {checkpoint}")
    if state.get("kind") == "explore":
        raise NoveltyPursuitError(f"{checkpoint} holds an exploration run's networks (explore); evaluate plays "
                                  "the policy a train run reports")
    if state.get("kind") in ("ddpg-her", "goal-env-pi_e"):
        return _evaluate_goal_env(state, episodes, seed)
    config, model, step, env = _maze_policy(state, checkpoint)
    returns, lengths, _ = play_episodes(model, env, [seed + k for k in range(episodes)],
                                        np.random.default_rng(seed), greedy)
    env.close()
    return EvaluationResult(returns, lengths, step, greedy)
