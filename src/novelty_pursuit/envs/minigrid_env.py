"""Any registered MiniGrid env (``--env minigrid:ID``, e.g. ``minigrid:MiniGrid-MultiRoom-N6-v0``)
as the discrete-action methods see an env (``task.py``): minigrid's 7x7x3 partial view and the
agent's direction, as on the mazes (A.3), and the agent's cell as the achieved goal
(``achieved_goal``); the env's own actions (minigrid's seven), reward (1 - 0.9 t/T on reaching its
goal, else 0) and step limit.

Many MiniGrid envs draw a new layout at every reset: their visit entropy is over the grid's
cells, with no known map, so no maximum to close a gap to, and the oracles (which plan on or
count a map) are refused. ``minigrid:ID@SEED`` fixes the layout: every reset is the reset of
seed SEED, so the agent starts in one grid whose walls are the map (``Layout``: the cells
holding a wall; doors, keys and the like count as floor), its reachable cells the maximum
entropy's, and the counts oracle applies. The planning oracle plans with minigrid's moves
(turn left, turn right, forward; no backward) on grids without doors, which it cannot open,
and around the goal square, whose entry ends the episode.
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np

from novelty_pursuit.envs.layout import Layout
from novelty_pursuit.envs.task import DiscreteTask, episode_limit
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.options import SEED_MAX
from novelty_pursuit.registry import MINIGRID_PREFIX

MINIGRID_MOVES = ("left", "right", "forward")  # minigrid's actions 0, 1, 2; 3-6 pick up, drop, toggle, done


def parse_name(env: str) -> tuple[str, int | None]:
    """``minigrid:ID`` or ``minigrid:ID@SEED`` as (ID, SEED or None)."""
    name = env[len(MINIGRID_PREFIX):]
    env_id, at, seed = name.rpartition("@") if "@" in name else (name, "", "")
    if not env_id:
        raise NoveltyPursuitError(f"{env}: name a MiniGrid env after minigrid:, e.g. minigrid:MiniGrid-FourRooms-v0")
    if not at:
        return env_id, None
    if not seed.isdigit() or int(seed) > SEED_MAX:  # every reset is seeded with it: NumPy's range
        raise NoveltyPursuitError(f"{env}: the layout seed after @ must be an integer in [0, {SEED_MAX}], "
                                  f"got {seed[:30]!r}")
    return env_id, int(seed)


def _make(env_id: str, max_steps: int | None = None, render_mode: str | None = None) -> gym.Env:
    import minigrid  # noqa: F401  (registers the MiniGrid ids)

    kwargs = {} if max_steps is None else {"max_steps": int(max_steps)}
    try:
        env = gym.make(env_id, render_mode=render_mode, **kwargs)
    except (gym.error.Error, ValueError) as exc:  # ValueError: no id gymnasium can parse
        raise NoveltyPursuitError(f"unknown MiniGrid env {env_id!r} ({exc})") from None
    from minigrid.minigrid_env import MiniGridEnv

    if not isinstance(env.unwrapped, MiniGridEnv):
        env.close()
        raise NoveltyPursuitError(f"{env_id} is not a MiniGrid env (minigrid:ID takes MiniGrid-...-v0 ids)")
    return env


class MiniGridAgentEnv(gym.Wrapper):
    """A MiniGrid env with the observations of ``maze.MazeEnv``: ``image`` (7x7x3), ``direction``
    and ``achieved_goal`` (the agent's cell); ``layout_seed`` makes every reset that seed's reset."""

    def __init__(self, env_id: str, max_steps: int | None = None, layout_seed: int | None = None,
                 render_mode: str | None = None):
        super().__init__(_make(env_id, max_steps, render_mode))
        grid = self.env.unwrapped
        view = self.env.observation_space["image"].shape
        if view != (7, 7, 3):
            raise NoveltyPursuitError(f"{env_id}'s view is {view}, not minigrid's 7x7x3 that the policies read")
        self.layout_seed = layout_seed
        self.observation_space = gym.spaces.Dict({
            "image": self.env.observation_space["image"],
            "direction": gym.spaces.Discrete(4),
            "achieved_goal": gym.spaces.Box(0, max(grid.width, grid.height) - 1, (2,), np.int64),
        })

    def _observe(self, obs: dict) -> dict:
        return {"image": obs["image"], "direction": int(obs["direction"]),
                "achieved_goal": np.asarray(self.env.unwrapped.agent_pos, np.int64)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        if self.layout_seed is not None:  # one layout: the same reset every episode
            seed = self.layout_seed
        obs, info = self.env.reset(seed=seed, options=options)
        return self._observe(obs), info

    def step(self, action):
        obs, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(obs), reward, terminated, truncated, info

    def observe_at(self, cell: tuple[int, int], direction: int) -> dict:
        """The observation of the agent standing in ``cell`` facing ``direction`` (it stays there)."""
        grid = self.env.unwrapped
        grid.agent_pos, grid.agent_dir = cell, direction
        return self._observe(grid.gen_obs())


def grid_layout(env: MiniGridAgentEnv, name: str) -> tuple[Layout, bool, bool]:
    """The map of a fixed layout, read after a reset: walls where minigrid's grid holds a
    wall, the agent's start, its goal square as the exit (the start where it has none); and
    whether the grid holds doors, and a goal square."""
    grid = env.unwrapped.grid
    walls = np.zeros((grid.height, grid.width), bool)
    goal, doors = None, False
    for y in range(grid.height):
        for x in range(grid.width):
            cell = grid.get(x, y)
            kind = None if cell is None else cell.type
            walls[y, x] = kind == "wall"
            doors |= kind == "door"
            if kind == "goal":
                goal = (x, y)
    start = tuple(int(v) for v in env.unwrapped.agent_pos)
    return Layout(walls, start, goal or start, name), doors, goal is not None


def minigrid_task(env: str, max_steps: int | None = None, mario_reward=None) -> DiscreteTask:
    """The adapter of ``minigrid:ID`` (a new layout each reset) or ``minigrid:ID@SEED`` (one)."""
    env_id, layout_seed = parse_name(env)
    probe = MiniGridAgentEnv(env_id, max_steps, layout_seed)
    try:
        probe.reset(seed=layout_seed if layout_seed is not None else 0)
        unwrapped = probe.unwrapped
        limit = episode_limit(int(unwrapped.max_steps), max_steps)
        layout, doors, goal = grid_layout(probe, env) if layout_seed is not None else (None, False, False)
        grid = (unwrapped.width, unwrapped.height)
    finally:
        probe.close()
    return DiscreteTask(env, limit, grid, functools.partial(MiniGridAgentEnv, env_id, limit, layout_seed),
                        layout=layout, planner_moves=None if layout is None or doors else MINIGRID_MOVES,
                        planner_avoids_exit=goal)
