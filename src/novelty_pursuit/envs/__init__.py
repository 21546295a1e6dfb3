"""Environment names, gymnasium registration and vectorised construction.

Names the CLI accepts: the paper's mazes (``empty-room``, ``four-rooms``), ``maze:PATH`` for
any ASCII layout file (see ``layout.py``), the four-sphere FetchReach task
(``fetch-reach-spheres``) and ``gym:ID`` for any goal-based gymnasium env (``goal_env.py``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import gymnasium as gym
from gymnasium.vector import VectorEnv

from novelty_pursuit.envs.layout import (LAYOUT_DIR, Layout, LayoutError, default_episode_limit, default_step_budget,
                                         load_layout, parse_layout)
from novelty_pursuit.envs.maze import MazeAction, MazeEnv
from novelty_pursuit.envs.task import DiscreteTask
from novelty_pursuit.errors import NoveltyPursuitError



@dataclass(frozen=True)
class MazeSpec:
    name: str
    gym_id: str
    layout_file: str
    max_steps: int  # A.3: 190 for Empty Room, 500 for Four Rooms
    steps: int  # Table 3: total training steps, 200K and 500K
    summary: str


PAPER_MAZES = {
    "empty-room": MazeSpec(
        "empty-room", "NoveltyPursuit/EmptyRoom-v0", "empty-room.txt", 190, 200_000,
        "17x17 open room, start top-left, exit bottom-right (Section 5, A.3)",
    ),
    "four-rooms": MazeSpec(
        "four-rooms", "NoveltyPursuit/FourRooms-v0", "four-rooms.txt", 500, 500_000,
        "17x17 four rooms joined by four doors, start top-left, exit bottom-right (A.3)",
    ),
}

for _spec in PAPER_MAZES.values():
    if _spec.gym_id not in gym.registry:
        gym.register(
            _spec.gym_id,
            entry_point="novelty_pursuit.envs.maze:MazeEnv",
            kwargs={"layout": str(LAYOUT_DIR / _spec.layout_file), "max_steps": _spec.max_steps},
        )
if "NoveltyPursuit/Maze-v0" not in gym.registry:
    gym.register("NoveltyPursuit/Maze-v0", entry_point="novelty_pursuit.envs.maze:MazeEnv")
# Section 5's MuJoCo task (envs/fetch_spheres.py; needs the fetch extra only when made)
FETCH_SPHERES_ID = "NoveltyPursuit/FetchReachSpheres-v0"
if FETCH_SPHERES_ID not in gym.registry:
    gym.register(FETCH_SPHERES_ID, entry_point="novelty_pursuit.envs.fetch_spheres:FetchReachSpheresEnv",
                 max_episode_steps=50)
# Goal envs by the names the CLI lists; any other goal env is gym:ID
GOAL_ENV_NAMES = {"fetch-reach-spheres": FETCH_SPHERES_ID}
# Section 5's SuperMarioBros levels (envs/mario.py; needs the mario extra only when made)
MARIO_LEVELS = ("1-1", "1-2", "1-3")
MARIO_REWARDS = ("clip", "score", "raw")  # the reward's readings (envs/mario.py, mario_reward)
MARIO_REWARD = "score"  # the default reading since 0.5.0 (0.4.0: clip); docs/mario.md, "The reward"
MARIO_MAX_STEPS = 800  # A.3
MARIO_STEPS = 18_000_000  # Table 3's training steps
MARIO_NAMES = {f"mario-{level}": f"NoveltyPursuit/SuperMarioBros-{level}-v0" for level in MARIO_LEVELS}
for _name, _gym_id in MARIO_NAMES.items():
    if _gym_id not in gym.registry:
        gym.register(_gym_id, entry_point="novelty_pursuit.envs.mario:MarioEnv", kwargs={"level": _name[len("mario-"):]})


def resolve_maze(env: str, max_steps: int | None = None) -> tuple[Layout, int]:
    """The layout and step limit behind an environment name; unknown names are an error."""
    if env in PAPER_MAZES:
        spec = PAPER_MAZES[env]
        layout = load_layout(LAYOUT_DIR / spec.layout_file)
        limit = spec.max_steps
    elif env.startswith("maze:"):
        layout = load_layout(env[len("maze:"):])
        limit = default_episode_limit(layout)
    else:
        if env in MARIO_NAMES:
            raise NoveltyPursuitError(f"{env} is a SuperMarioBros level, not a maze: it has no layout")
        if isinstance(env, str) and (env.startswith("gym:") or env in GOAL_ENV_NAMES):
            raise NoveltyPursuitError(
                f"{env} is a goal env with continuous actions; this command runs ACER on the mazes and "
                "SuperMarioBros: on a goal env use explore, train or reproduce fig4 (DDPG, docs/goal-envs.md)")
        known = ", ".join([*PAPER_MAZES, "maze:PATH", *GOAL_ENV_NAMES, "gym:ID", *MARIO_NAMES])
        raise NoveltyPursuitError(f"unknown environment {env!r}; known: {known}")
    return layout, _episode_limit(limit, max_steps)


def _episode_limit(default: int, max_steps: int | None) -> int:
    """An env's step limit: its own, or the user's ``max_steps`` (positive)."""
    if max_steps is None:
        return default
    if max_steps <= 0:
        raise NoveltyPursuitError(f"max episode steps must be positive, got {max_steps}")
    return max_steps


def default_steps(env: str) -> int:
    """An env's default step budget: Table 3's for the paper's mazes, else the rule of
    ``layout.default_step_budget`` (about 1,000 episodes, as the paper's budgets are)."""
    if env in PAPER_MAZES:
        return PAPER_MAZES[env].steps
    if env in MARIO_NAMES:
        return MARIO_STEPS
    layout, limit = resolve_maze(env)
    return default_step_budget(limit)


def resolve_task(env: str, max_steps: int | None = None, mario_reward: str = MARIO_REWARD) -> DiscreteTask:
    """The adapter (``task.py``) of a discrete-action env by CLI name; unknown names are an error.
    ``mario_reward``: SuperMarioBros' reward reading (``envs/mario.py``, ``mario_reward``)."""
    if env in MARIO_NAMES:
        from novelty_pursuit.envs import mario

        limit = _episode_limit(MARIO_MAX_STEPS, max_steps)
        return DiscreteTask(env, limit, mario.GRID, functools.partial(mario.MarioAgentEnv, env[len("mario-"):],
                                                                       max_steps=limit, reward=mario_reward),
                            network="nature-cnn", frame_stack=True)
    layout, limit = resolve_maze(env, max_steps)
    return DiscreteTask(env, limit, (layout.width, layout.height),
                        functools.partial(MazeEnv, layout, max_steps=limit), layout=layout)


def make_env(env: str, max_steps: int | None = None, render_mode: str | None = None) -> gym.Env:
    """One environment by CLI name (``empty-room``, ``four-rooms`` or ``maze:PATH``)."""
    return resolve_task(env, max_steps).make_env(render_mode)


def make_vector_env(env: str, num_envs: int, max_steps: int | None = None, kind: str = "sync") -> VectorEnv:
    """``num_envs`` copies stepped together (the paper uses 4, Table 3), in this process or
    (``kind="subprocess"``) one worker process each; see ``DiscreteTask.make_vector_env``:
    copy what you keep of its observations."""
    return resolve_task(env, max_steps).make_vector_env(num_envs, kind)


def describe_envs() -> list[dict]:
    """Rows for ``novelty-pursuit envs``: size, reachable cells, step limit, maximum entropy."""
    rows = []
    for spec in PAPER_MAZES.values():
        layout = load_layout(LAYOUT_DIR / spec.layout_file)
        cells = len(layout.reachable_cells())
        rows.append(
            {
                "name": spec.name,
                "gym_id": spec.gym_id,
                "size": f"{layout.width - 2}x{layout.height - 2}",
                "reachable_cells": cells,
                "max_steps": spec.max_steps,
                "max_entropy": math.log(cells),
                "summary": spec.summary,
            }
        )
    return rows


__all__ = [
    "PAPER_MAZES", "DiscreteTask", "Layout", "LayoutError", "MazeAction", "MazeEnv", "default_steps", "describe_envs",
    "load_layout", "make_env", "make_vector_env", "parse_layout", "resolve_maze", "resolve_task",
]
