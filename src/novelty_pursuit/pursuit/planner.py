"""The planning oracle of Section 5.1: a perfect goal-reaching policy on a known layout.

It plans in the maze's true state space (x, y, facing direction) under its four actions,
so "shortest" counts turns as steps, exactly as the environment does. Distances to a goal
cell are computed once per goal by dynamic programming and cached.
"""

from __future__ import annotations

import numpy as np

from novelty_pursuit.envs.layout import Layout

# minigrid's direction vectors: 0 east, 1 south, 2 west, 3 north.
_DIR_TO_VEC = np.array([(1, 0), (0, 1), (-1, 0), (0, -1)], dtype=np.int64)
_UNREACHABLE = np.iinfo(np.int64).max // 4


class ShortestPathPlanner:
    """``backward``: the fourth action steps back (A.3's mazes); without it the moves are
    minigrid's first three (turn left, turn right, forward). ``terminal``: a cell whose entry
    ends the episode (minigrid's goal square), never crossed on the way to another goal."""

    def __init__(self, layout: Layout, backward: bool = True, terminal: tuple[int, int] | None = None):
        self.layout = layout
        self.terminal = terminal
        h, w = layout.walls.shape
        self.num_states = h * w * 4
        ys, xs, ds = np.meshgrid(np.arange(h), np.arange(w), np.arange(4), indexing="ij")
        ys, xs, ds = ys.ravel(), xs.ravel(), ds.ravel()
        moves = ((2, 1), (3, -1)) if backward else ((2, 1),)  # (action, sign): forward, backward
        nxt = np.empty((self.num_states, 2 + len(moves)), np.int64)
        nxt[:, 0] = self._index(xs, ys, (ds - 1) % 4)  # turn left
        nxt[:, 1] = self._index(xs, ys, (ds + 1) % 4)  # turn right
        for action, sign in moves:  # blocked by walls
            tx = np.clip(xs + sign * _DIR_TO_VEC[ds, 0], 0, w - 1)
            ty = np.clip(ys + sign * _DIR_TO_VEC[ds, 1], 0, h - 1)
            free = ~layout.walls[ty, tx]
            nxt[:, action] = np.where(free, self._index(tx, ty, ds), self._index(xs, ys, ds))
        self.next_state = nxt
        self._cell = np.stack([xs, ys], axis=1)
        self._cache: dict[tuple[int, int], np.ndarray] = {}

    def _index(self, x, y, d):
        return (y * self.layout.width + x) * 4 + d

    def distances_to(self, goal: tuple[int, int]) -> np.ndarray:
        """Steps from every (x, y, direction) state to the goal cell ``[num_states]``."""
        goal = (int(goal[0]), int(goal[1]))
        if goal not in self._cache:
            dist = np.full(self.num_states, _UNREACHABLE, np.int64)
            dist[(self._cell[:, 0] == goal[0]) & (self._cell[:, 1] == goal[1])] = 0
            blocked = None
            if self.terminal is not None and tuple(self.terminal) != goal:
                blocked = (self._cell[:, 0] == self.terminal[0]) & (self._cell[:, 1] == self.terminal[1])
            while True:  # Bellman-Ford over unit-cost actions: at most (#states) sweeps, ~60 here
                relaxed = np.minimum(dist, self.next_state_dist(dist) + 1)
                if blocked is not None:
                    relaxed[blocked] = _UNREACHABLE
                if np.array_equal(relaxed, dist):
                    break
                dist = relaxed
            self._cache[goal] = dist
        return self._cache[goal]

    def next_state_dist(self, dist: np.ndarray) -> np.ndarray:
        return dist[self.next_state].min(axis=1)

    def actions(self, positions: np.ndarray, directions: np.ndarray, goals: np.ndarray) -> np.ndarray:
        """A shortest-path action for each (position, direction, goal) row; ties go to the
        lowest action index. Where a goal is unreachable or reached, any action is optimal."""
        out = np.zeros(len(positions), np.int64)
        for i, (pos, d, goal) in enumerate(zip(positions, directions, goals)):
            dist = self.distances_to(tuple(goal))
            state = self._index(int(pos[0]), int(pos[1]), int(d))
            out[i] = int(np.argmin(dist[self.next_state[state]]))
        return out

    def steps_to(self, position, direction: int, goal) -> int:
        return int(self.distances_to(tuple(goal))[self._index(int(position[0]), int(position[1]), int(direction))])
