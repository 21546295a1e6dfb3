"""The distance d(ag, g) between an achieved and a desired goal (Section 4.2).

d decides success (d < epsilon, Eq. 2) and is the potential of the shaping rewards (Eq. 3).
The paper names the l2 norm as an example; on a grid the l1 distance is the number of moves
in an open room. Behind walls both mislead: a cell next to the goal through a wall is "near"
while the path to it is long, so shaping on them rewards walking into the wall nearest the
goal (docs/exploration.md, "pi_g behind walls").

``experience`` is the shortest-path distance in the graph of achieved-goal transitions the
agent has itself experienced (ag_t -> ag_{t+1} of every stored step): on a maze it is the
number of moves along a path the agent has walked, so it knows the walls without being told
the layout, and it equals the l1 distance in an open room once the room has been walked. A
goal is always a state from the queue, hence a visited one, so it lies in the graph; a state
may still have no experienced path to it (a cell never left, a one-way step), and then its
distance is unknown: ``inf``, which ``goal_rewards`` reads so that every reward stays bounded.
"""

from __future__ import annotations

from collections import deque

import numpy as np

DISTANCES = ("l1", "l2", "experience")


def metric_distance(a: np.ndarray, b: np.ndarray, metric: str = "l1") -> np.ndarray:
    diff = np.asarray(a, np.float64) - np.asarray(b, np.float64)
    if metric == "l1":
        return np.abs(diff).sum(-1)
    if metric == "l2":
        return np.sqrt((diff**2).sum(-1))
    raise ValueError(f"unknown goal distance {metric!r}; known: {', '.join(DISTANCES)}")


class MetricDistance:
    """d = the l1 or l2 norm of ag - g; learns nothing from experience."""

    def __init__(self, metric: str = "l1"):
        if metric not in ("l1", "l2"):
            raise ValueError(f"unknown metric {metric!r}; known: l1, l2")
        self.metric = metric

    def __call__(self, achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
        return metric_distance(achieved, goal, self.metric)

    def observe(self, achieved: np.ndarray, next_achieved: np.ndarray) -> None:
        pass

    def farthest(self, goal: np.ndarray) -> np.ndarray:
        """No bound of its own: a metric distance is finite everywhere."""
        return np.full(np.shape(goal)[:-1], np.inf)


class ExperienceDistance:
    """d(ag, g) = the fewest experienced transitions leading from ag to g.

    Achieved goals are keyed by their integer coordinates (a maze cell). Edges are directed,
    as experienced: an env whose moves cannot be undone gets no path back. ``d(g, g) = 0``;
    a pair with no experienced path is unknown, ``inf``. Distances to a goal come from one
    breadth-first search over the reversed edges, cached until the graph gains an edge;
    ``farthest(g)`` is the largest finite distance to g, at most the graph's diameter.
    """

    def __init__(self):
        self._index: dict[tuple[int, ...], int] = {}
        self._into: list[set[int]] = []  # _into[j]: the nodes with an experienced edge to j
        self._to_goal: dict[int, np.ndarray] = {}

    def __len__(self) -> int:
        return len(self._index)

    def _node(self, key: tuple[int, ...]) -> int:
        node = self._index.get(key)
        if node is None:
            node = self._index[key] = len(self._index)
            self._into.append(set())
            self._to_goal.clear()  # cached searches know neither the node nor its count
        return node

    def observe(self, achieved: np.ndarray, next_achieved: np.ndarray) -> None:
        """Add the transitions ``achieved[i] -> next_achieved[i]`` (any leading dims)."""
        a = np.asarray(achieved).reshape(-1, np.shape(achieved)[-1])
        b = np.asarray(next_achieved).reshape(-1, a.shape[1])
        moved = np.any(a != b, axis=1)
        for src, dst in set(zip(map(tuple, a[moved].tolist()), map(tuple, b[moved].tolist()))):
            i, j = self._node(src), self._node(dst)
            if i not in self._into[j]:
                self._into[j].add(i)
                self._to_goal.clear()
        for key in map(tuple, a[~moved].tolist()):  # a state never left is still a node
            self._node(key)

    def _distances_to(self, goal: int) -> tuple[np.ndarray, float]:
        """Every node's distance to ``goal`` and the largest finite one."""
        found = self._to_goal.get(goal)
        if found is None:
            dist = np.full(len(self._index), np.inf)
            dist[goal] = 0.0
            frontier = deque([goal])
            while frontier:
                j = frontier.popleft()
                for i in self._into[j]:
                    if dist[i] == np.inf:
                        dist[i] = dist[j] + 1.0
                        frontier.append(i)
            found = self._to_goal[goal] = (dist, float(dist[np.isfinite(dist)].max()))
        return found

    def farthest(self, goal: np.ndarray) -> np.ndarray:
        """The largest finite distance to each goal (0 for a goal not in the graph)."""
        goal = np.asarray(goal)
        keys = goal.reshape(-1, goal.shape[-1]).tolist()
        out = np.array([0.0 if (j := self._index.get(tuple(k))) is None else self._distances_to(j)[1] for k in keys])
        return out.reshape(goal.shape[:-1])

    def __call__(self, achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
        achieved, goal = np.asarray(achieved), np.asarray(goal)
        shape = np.broadcast_shapes(achieved.shape, goal.shape)
        a = np.broadcast_to(achieved, shape).reshape(-1, shape[-1]).tolist()
        g = np.broadcast_to(goal, shape).reshape(-1, shape[-1]).tolist()
        out = np.empty(len(a))
        for k, (src, dst) in enumerate(zip(map(tuple, a), map(tuple, g))):
            if src == dst:
                out[k] = 0.0
                continue
            i, j = self._index.get(src), self._index.get(dst)
            out[k] = np.inf if i is None or j is None else self._distances_to(j)[0][i]
        return out.reshape(shape[:-1])


def make_distance(name: str) -> MetricDistance | ExperienceDistance:
    if name == "experience":
        return ExperienceDistance()
    if name in ("l1", "l2"):
        return MetricDistance(name)
    raise ValueError(f"unknown goal distance {name!r}; known: {', '.join(DISTANCES)}")
