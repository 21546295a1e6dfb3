"""The distance d(ag, g) between an achieved and a desired goal (Section 4.2).

d decides success (d < epsilon, Eq. 2) and is the potential of the shaping rewards (Eq. 3).
The paper names the l2 norm as an example; on a grid the l1 distance is the number of moves
in an open room. Behind walls both mislead: a cell next to the goal through a wall is "near"
while the path to it is long, so shaping on them rewards walking into the wall nearest the
goal (docs/methods.md, "pi_g behind walls").

``experience`` is the shortest-path distance in the graph of achieved-goal transitions the
agent has itself experienced (ag_t -> ag_{t+1} of every stored step): on a maze it is the
number of moves along a path the agent has walked, so it knows the walls without being told
the layout, and it equals the l1 distance in an open room once the room has been walked. A
goal is always a state from the queue, hence a visited one, so it lies in the graph; a state
may still have no experienced path to it (a cell never left, a one-way step), and then its
distance is unknown: ``inf``, which ``goal_rewards`` reads so that every reward stays bounded.
"""

from __future__ import annotations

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
    a pair with no experienced path is unknown, ``inf``. Distances to a goal come from a
    breadth-first search over the reversed edges (SciPy's, all of a call's goals in one),
    cached until the graph gains a node or an edge; ``farthest(g)`` is the largest finite
    distance to g, at most the graph's diameter.
    """

    def __init__(self):
        self._index: dict[tuple[int, ...], int] = {}
        self._into: list[set[int]] = []  # _into[j]: the nodes with an experienced edge to j
        self._forget()

    def __len__(self) -> int:
        return len(self._index)

    def _forget(self) -> None:
        """Drop what is derived from the graph: the searches and the reversed edges."""
        self._to_goal: dict[int, tuple[np.ndarray, float]] = {}
        self._reversed = None

    def __getstate__(self) -> dict:  # a resume state keeps the graph, not what is derived from it
        return {"_index": self._index, "_into": self._into}

    def __setstate__(self, state: dict) -> None:
        self._index, self._into = state["_index"], state["_into"]
        self._forget()

    def _node(self, key: tuple[int, ...]) -> int:
        node = self._index.get(key)
        if node is None:
            node = self._index[key] = len(self._index)
            self._into.append(set())
            self._forget()  # cached searches know neither the node nor its count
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
                self._forget()
        for key in map(tuple, a[~moved].tolist()):  # a state never left is still a node
            self._node(key)

    def _search(self, goals) -> None:
        """Cache every node's distance to each of ``goals`` (node ids) and the largest finite one."""
        missing = [int(j) for j in dict.fromkeys(goals) if j not in self._to_goal]
        if not missing:
            return
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import shortest_path

        if self._reversed is None:  # row j holds the nodes with an edge into j
            n = len(self._into)
            rows = np.repeat(np.arange(n), [len(into) for into in self._into])
            cols = np.fromiter((i for into in self._into for i in into), np.int64, count=len(rows))
            self._reversed = csr_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n))
        dist = shortest_path(self._reversed, directed=True, unweighted=True, indices=missing).reshape(len(missing), -1)
        farthest = np.where(np.isfinite(dist), dist, 0.0).max(axis=1).tolist()  # d(g, g) = 0 is finite
        self._to_goal.update(zip(missing, zip(dist, farthest)))

    def _nodes(self, keys: np.ndarray) -> np.ndarray:
        """Each key's node id, -1 for a key not in the graph."""
        return np.array([self._index.get(k, -1) for k in map(tuple, keys.tolist())], np.int64)

    def farthest(self, goal: np.ndarray) -> np.ndarray:
        """The largest finite distance to each goal (0 for a goal not in the graph)."""
        goal = np.asarray(goal)
        nodes = self._nodes(goal.reshape(-1, goal.shape[-1]))
        self._search(nodes[nodes >= 0].tolist())
        out = np.array([0.0 if j < 0 else self._to_goal[j][1] for j in nodes.tolist()])
        return out.reshape(goal.shape[:-1])

    def __call__(self, achieved: np.ndarray, goal: np.ndarray) -> np.ndarray:
        achieved, goal = np.asarray(achieved), np.asarray(goal)
        shape = np.broadcast_shapes(achieved.shape, goal.shape)
        a = np.broadcast_to(achieved, shape).reshape(-1, shape[-1])
        g = np.broadcast_to(goal, shape).reshape(-1, shape[-1])
        src, dst = self._nodes(a), self._nodes(g)
        out = np.full(len(a), np.inf)
        known = (src >= 0) & (dst >= 0)
        goals, inverse = np.unique(dst[known], return_inverse=True)
        self._search(goals.tolist())
        if len(goals):
            table = np.stack([self._to_goal[j][0] for j in goals.tolist()])  # [goals, nodes]
            out[known] = table[inverse.reshape(-1), src[known]]
        out[np.all(a == g, axis=1)] = 0.0  # d(g, g) = 0, in the graph or not
        return out.reshape(shape[:-1])


def make_distance(name: str) -> MetricDistance | ExperienceDistance:
    if name == "experience":
        return ExperienceDistance()
    if name in ("l1", "l2"):
        return MetricDistance(name)
    raise ValueError(f"unknown goal distance {name!r}; known: {', '.join(DISTANCES)}")
