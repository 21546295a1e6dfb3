"""gymnasium registration of the envs the registry names (``registry.py``), and the
discrete-action envs' construction by name: one env, or copies stepped together."""

from __future__ import annotations

import functools
import math

import gymnasium as gym
from gymnasium.vector import VectorEnv

from novelty_pursuit.envs.layout import LAYOUT_DIR, Layout, LayoutError, default_episode_limit, load_layout, parse_layout
from novelty_pursuit.envs.maze import MazeAction, MazeEnv
from novelty_pursuit.envs.task import DiscreteTask, episode_limit
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.registry import (FETCH_SPHERES_ID, MAZE_PREFIX, MARIO_NAMES, MARIO_REWARD, PAPER_MAZES,
                                      discrete_task, is_goal_env, known_names)

for _spec in PAPER_MAZES.values():
    if _spec.gym_id not in gym.registry:
        gym.register(
            _spec.gym_id,
            entry_point="novelty_pursuit.envs.maze:MazeEnv",
            kwargs={"layout": str(LAYOUT_DIR / _spec.layout_file), "max_steps": _spec.max_steps},
        )
if "NoveltyPursuit/Maze-v0" not in gym.registry:
    gym.register("NoveltyPursuit/Maze-v0", entry_point="novelty_pursuit.envs.maze:MazeEnv")
if FETCH_SPHERES_ID not in gym.registry:
    gym.register(FETCH_SPHERES_ID, entry_point="novelty_pursuit.envs.fetch_spheres:FetchReachSpheresEnv",
                 max_episode_steps=50)
for _name, _gym_id in MARIO_NAMES.items():
    if _gym_id not in gym.registry:
        gym.register(_gym_id, entry_point="novelty_pursuit.envs.mario:MarioEnv", kwargs={"level": _name[len("mario-"):]})


def resolve_maze(env: str, max_steps: int | None = None) -> tuple[Layout, int]:
    """The layout and step limit behind an environment name; unknown names are an error."""
    if env in PAPER_MAZES:
        spec = PAPER_MAZES[env]
        layout = load_layout(LAYOUT_DIR / spec.layout_file)
        limit = spec.max_steps
    elif env.startswith(MAZE_PREFIX):
        layout = load_layout(env[len(MAZE_PREFIX):])
        limit = default_episode_limit(layout)
    else:
        if env in MARIO_NAMES:
            raise NoveltyPursuitError(f"{env} is a SuperMarioBros level, not a maze: it has no layout")
        if is_goal_env(env):
            raise NoveltyPursuitError(
                f"{env} is a goal env with continuous actions; this command runs ACER on the mazes and "
                "SuperMarioBros: on a goal env use explore, train or reproduce fig4 (DDPG, docs/methods.md)")
        raise NoveltyPursuitError(f"unknown environment {env!r}; known: {known_names()}")
    return layout, episode_limit(limit, max_steps)


def resolve_task(env: str, max_steps: int | None = None, mario_reward: str = MARIO_REWARD) -> DiscreteTask:
    """The adapter (``task.py``) of a discrete-action env by CLI name, as its registry entry
    makes it; unknown names are an error. ``mario_reward``: SuperMarioBros' reward reading
    (``envs/mario.py``, ``mario_reward``)."""
    return discrete_task(env, max_steps, mario_reward)


def maze_task(env: str, max_steps: int | None = None, mario_reward: str = MARIO_REWARD) -> DiscreteTask:
    """A maze's adapter: its layout (the oracles plan on it) and step limit (A.3)."""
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
    "PAPER_MAZES", "DiscreteTask", "Layout", "LayoutError", "MazeAction", "MazeEnv", "describe_envs",
    "load_layout", "make_env", "make_vector_env", "parse_layout", "resolve_maze", "resolve_task",
]
