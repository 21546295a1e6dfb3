"""What novelty-pursuit's discrete-action methods (ACER's: the mazes, MiniGrid, SuperMarioBros)
need from an environment, stated once: the env adapter of the core.

An env's agent observations are dicts holding ``achieved_goal``, the **achieved goal** of the state
as an integer cell ``(x, y)`` of a ``grid`` (a maze's cell; Mario's 16-pixel tile). That cell
is what the queue de-duplicates on, what RND's one-hot input and the counts oracle index,
what pi_g is asked to reach (success: d(ag, g) < epsilon, in cells) and what the visit
entropy is taken over. ``layout`` is a maze's map, which only the oracles and the reachable
cells need; an env without one (Mario) counts every cell of its grid as reachable.

The continuous goal envs (FetchReach, ``gym:ID``) have their own adapter with the same role
(``goal_env.GoalEnvAdapter``: goal space, distance and threshold, voxel key). Both hold the
achieved goal under the observation's key ``achieved_goal``, as gymnasium-robotics' goal envs
do, and have a ``goal_space`` with ``key`` (the queue's key), ``bounded`` and ``contains``
(which achieved goals are valid goals), ``visit_index`` and ``visit_shape`` (the visit
counts): what the novelty tracker and the visit entropy need, the same on every env.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

import gymnasium as gym
import numpy as np
from gymnasium.vector import VectorEnv

from novelty_pursuit.envs.layout import Layout
from novelty_pursuit.envs.vector import make_vector
from novelty_pursuit.errors import NoveltyPursuitError


def episode_limit(default: int, max_steps: int | None) -> int:
    """An env's step limit: its own, or the user's ``max_steps`` (positive)."""
    if max_steps is None:
        return default
    if max_steps <= 0:
        raise NoveltyPursuitError(f"max episode steps must be positive, got {max_steps}")
    return max_steps


# the moves the planning oracle plans with (planner.py): A.3's four maze actions
MAZE_MOVES = ("left", "right", "forward", "backward")


@dataclass(frozen=True)
class CellSpace:
    """A discrete env's goal space: the integer cells (x, y) of a ``grid`` (a maze's cell,
    Mario's tile, MiniGrid's cell). Every achieved goal is a valid goal; the queue keys a state
    by its cell; visit counts are ``[height, width]``, indexed ``[y, x]``."""

    grid: tuple[int, int]
    bounded: ClassVar[bool] = False  # no achieved goal lies outside it

    def key(self, goals: np.ndarray) -> np.ndarray:
        return goals

    def visit_index(self, goals: np.ndarray) -> tuple[np.ndarray, ...]:
        return goals[:, 1], goals[:, 0]

    @property
    def visit_shape(self) -> tuple[int, int]:
        return self.grid[::-1]


@dataclass(frozen=True)
class DiscreteTask:
    name: str  # the CLI's name of the env
    episode_limit: int  # agent steps before truncation
    grid: tuple[int, int]  # (width, height): achieved goals are cells 0 <= x < width, 0 <= y < height
    factory: Callable[..., gym.Env]  # one env; picklable (a functools.partial), for --resume
    layout: Layout | None = None  # a maze's map: the oracles plan on it
    network: str = "maze"  # the policy torso that fits its observations: "maze" (7x7 view) or "nature-cnn"
    frame_stack: bool = False  # the image is a stack of the last frames (replay stores each frame once)
    # a run's state pickles whole for --resume (nes-py's emulator, whose state lives in C, by replaying
    # its buttons: envs/mario.py); an env that cannot be pickled so says False
    resumable: bool = True
    # the env's first actions as the planning oracle's moves (turns and steps through free cells);
    # None where they are not the env's moves or the map does not hold what blocks them
    planner_moves: tuple[str, ...] | None = MAZE_MOVES
    # the planner keeps out of the layout's exit on the way to other goals, since entering it ends
    # the episode (minigrid's goal square; the mazes' planning oracle, as measured, does not)
    planner_avoids_exit: bool = False
    # the info key that says an episode succeeded (Mario's flag_get); None: the env ends a
    # successful episode with a positive reward (a maze's exit, MiniGrid's goal square)
    success_key: str | None = None

    def succeeded(self, reward: float, terminated: bool, info: dict) -> bool:
        """Whether an episode whose last step gave ``reward``, ``terminated`` and ``info`` succeeded."""
        return bool(info.get(self.success_key)) if self.success_key else terminated and reward > 0

    @property
    def goal_space(self) -> CellSpace:
        return CellSpace(self.grid)

    def make_env(self, render_mode: str | None = None) -> gym.Env:
        return self.factory(render_mode=render_mode)

    def make_vector_env(self, num_envs: int, kind: str = "sync") -> VectorEnv:
        """``num_envs`` copies stepped together (4 on the mazes, Table 3), in this process
        (``sync``) or one worker process each (``subprocess``; ``envs/vector.py``).

        SAME_STEP autoreset: a finished env is reset inside ``step``; its last observation is
        in ``info["final_obs"]``, which ACER needs to bootstrap through a time-limit
        truncation. The returned observation arrays are reused by the next ``step``
        (``copy=False``): the rollout collector copies each one into its rollout."""
        return make_vector(self.factory, num_envs, kind)

    def reachable(self) -> np.ndarray:
        """bool ``[height, width]``: the cells an agent can stand on (a maze's floor; every
        cell of an env without a map)."""
        width, height = self.grid
        if self.layout is None:
            return np.ones((height, width), bool)
        reachable = np.zeros((height, width), bool)
        for x, y in self.layout.reachable_cells():
            reachable[y, x] = True
        return reachable

    def require_layout(self, what: str) -> Layout:
        from novelty_pursuit.errors import NoveltyPursuitError

        if self.layout is None:
            raise NoveltyPursuitError(f"{what} needs a maze's map; {self.name} has none")
        return self.layout

    def require_planner(self):
        """The planning oracle's planner on this env's map and moves (Section 5.1)."""
        from novelty_pursuit.errors import NoveltyPursuitError
        from novelty_pursuit.pursuit.planner import ShortestPathPlanner

        layout = self.require_layout("the planning oracle")
        if self.planner_moves is None:
            raise NoveltyPursuitError(f"the planning oracle plans on walls alone; {self.name}'s grid has doors, "
                                      "which its moves cannot open")
        return ShortestPathPlanner(layout, backward="backward" in self.planner_moves,
                                   terminal=layout.exit if self.planner_avoids_exit else None)
