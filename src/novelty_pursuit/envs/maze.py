"""The maze environments of Section 5 and A.3, built on minigrid.

Differences from a stock minigrid env, all from A.3:
- four actions: turn left, turn right, move forward, move backward (backward keeps the
  facing direction and steps into the cell behind, if it is free);
- the observation is minigrid's partial egocentric 7x7x3 image plus the agent's (x, y)
  coordinates ("achieved_goal", the achieved goal of Section 4.2) and its direction;
- reward -1/max_episode_steps every step and +1 on reaching the exit, so an episode
  return lies in [-1, +1].
"""

from __future__ import annotations

from enum import IntEnum
from pathlib import Path
from typing import Any

import numpy as np
from gymnasium import spaces
from minigrid.core.grid import Grid
from minigrid.core.mission import MissionSpace
from minigrid.core.world_object import Goal, Wall
from minigrid.minigrid_env import MiniGridEnv

from novelty_pursuit.options import check_number
from novelty_pursuit.envs.layout import Layout, default_episode_limit, load_layout

# minigrid's DIR_TO_VEC: 0 east, 1 south, 2 west, 3 north.
_DIR_TO_VEC = ((1, 0), (0, 1), (-1, 0), (0, -1))


# Egocentric views per maze layout, keyed by (x, y, direction); see MazeEnv.egocentric_view.
_VIEW_CACHE: dict[tuple, dict[tuple[int, int, int], np.ndarray]] = {}


class MazeAction(IntEnum):
    turn_left = 0
    turn_right = 1
    forward = 2
    backward = 3


class MazeEnv(MiniGridEnv):
    """A fixed maze: fixed start (facing east), fixed exit, time penalty, exit bonus."""

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 10}

    def __init__(
        self,
        layout: Layout | str | Path,
        max_steps: int | None = None,
        render_mode: str | None = None,
        agent_view_size: int = 7,
    ):
        self.layout = layout if isinstance(layout, Layout) else load_layout(layout)
        if max_steps is None:
            max_steps = default_episode_limit(self.layout)
        # the CLI's check of --max-episode-steps, for gym.make(..., max_steps=N) too: the time
        # penalty is 1/max_steps (A.3)
        check_number("max_steps", max_steps, 1, 10**7, integer=True)
        super().__init__(
            mission_space=MissionSpace(mission_func=lambda: "reach the exit"),
            width=self.layout.width,
            height=self.layout.height,
            max_steps=int(max_steps),
            see_through_walls=False,
            agent_view_size=agent_view_size,
            render_mode=render_mode,
        )
        self.action_space = spaces.Discrete(len(MazeAction))
        self.observation_space = spaces.Dict(
            {
                "image": spaces.Box(0, 255, (agent_view_size, agent_view_size, 3), dtype=np.uint8),
                "direction": spaces.Discrete(4),
                "achieved_goal": spaces.Box(
                    low=0, high=max(self.width, self.height) - 1, shape=(2,), dtype=np.int64
                ),
            }
        )
        self.time_penalty = 1.0 / self.max_steps
        self._walls = self.layout.walls.tolist()  # [y][x] -> bool, for step's lookups
        self._layout_key = (self.layout.walls.tobytes(), self.layout.walls.shape, self.layout.exit, agent_view_size)

    def _gen_grid(self, width: int, height: int) -> None:
        self.grid = Grid(width, height)
        for y, x in zip(*np.nonzero(self.layout.walls)):
            self.grid.set(int(x), int(y), Wall())
        self.put_obj(Goal(), *self.layout.exit)
        self.agent_pos = self.layout.start
        self.agent_dir = 0
        self.mission = "reach the exit"

    def egocentric_view(self) -> np.ndarray:
        """minigrid's partial view (``gen_obs_grid`` + ``encode``), memoised: the maze never
        changes, so the view is a function of (x, y, direction) alone, and minigrid's
        Python-level rotation and occlusion were most of the cost of a step."""
        key = (int(self.agent_pos[0]), int(self.agent_pos[1]), int(self.agent_dir))
        cache = _VIEW_CACHE.setdefault(self._layout_key, {})
        view = cache.get(key)
        if view is None:
            grid, vis_mask = self.gen_obs_grid()
            view = cache[key] = grid.encode(vis_mask)
            view.flags.writeable = False
        return view

    def observe_at(self, cell: tuple[int, int], direction: int) -> dict[str, Any]:
        """The observation of the agent standing in ``cell`` facing ``direction`` (it stays there)."""
        self.agent_pos, self.agent_dir = cell, direction
        return self.gen_obs()

    def gen_obs(self) -> dict[str, Any]:
        return {
            "image": self.egocentric_view().copy(),
            "direction": int(self.agent_dir),
            "achieved_goal": np.asarray(self.agent_pos, dtype=np.int64),
        }

    def step(self, action):
        # Plain-int arithmetic and a wall lookup in the layout (the grid holds only walls and
        # the exit, which can be entered): the same moves as minigrid's grid query, without
        # its per-step NumPy temporaries.
        self.step_count += 1
        action = int(action)
        if action == MazeAction.turn_left:
            self.agent_dir = (self.agent_dir - 1) % 4
        elif action == MazeAction.turn_right:
            self.agent_dir = (self.agent_dir + 1) % 4
        elif action in (MazeAction.forward, MazeAction.backward):
            sign = 1 if action == MazeAction.forward else -1
            dx, dy = _DIR_TO_VEC[self.agent_dir]
            target = (int(self.agent_pos[0]) + sign * dx, int(self.agent_pos[1]) + sign * dy)
            if not self._walls[target[1]][target[0]]:
                self.agent_pos = target
        else:
            raise ValueError(f"unknown maze action {action!r}; expected 0..3")

        terminated = tuple(self.agent_pos) == self.layout.exit
        reward = -self.time_penalty + (1.0 if terminated else 0.0)
        truncated = not terminated and self.step_count >= self.max_steps
        if self.render_mode == "human":
            self.render()
        return self.gen_obs(), reward, terminated, truncated, {}
