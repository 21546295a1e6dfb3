"""The experienced distance's cost as pi_g's replay pays it, against a one-goal-at-a-time search.

    .venv/bin/python benchmarks/experience_distance.py [--cycles 100] [--dims 10 12 4] [--repeats 2]

pi_g's shaping over experienced paths (Eq. 3 with d the experienced distance: the grid mazes'
pi_g, explore's on a goal env) asks ``goal_distance.ExperienceDistance`` for d(ag, g) of every
sampled transition, twice per batch, and the graph gains edges after every cycle, which drops
the cached searches. This replays that pattern on random walks in a box of voxels (default
FetchReach's 480 at 0.05 m, which the walks may leave): per cycle 4 episodes of 50 steps
observed, then 40 batches of 256 transitions whose goals are achieved goals of the same
episodes (HER's relabelling). The reference is the search the class ran until 0.9.0, written
out here: a breadth-first search in Python per goal, looked up pair by pair. Both must give the
same distances; it prints each one's seconds and the ratio, alternating them ``--repeats``
times on one thread, and exits 1 if the distances differ.
"""

from __future__ import annotations

import argparse
import time
from collections import deque

import numpy as np


class OneGoalSearch:
    """0.8.1's ExperienceDistance: a Python breadth-first search per goal, looked up pair by pair."""

    def __init__(self):
        self.index, self.into, self.to_goal = {}, [], {}

    def node(self, key):
        if key not in self.index:
            self.index[key] = len(self.index)
            self.into.append(set())
            self.to_goal.clear()
        return self.index[key]

    def observe(self, a, b):
        a, b = a.reshape(-1, a.shape[-1]), b.reshape(-1, a.shape[-1])
        moved = np.any(a != b, axis=1)
        for src, dst in set(zip(map(tuple, a[moved].tolist()), map(tuple, b[moved].tolist()))):
            i, j = self.node(src), self.node(dst)
            if i not in self.into[j]:
                self.into[j].add(i)
                self.to_goal.clear()
        for key in map(tuple, a[~moved].tolist()):
            self.node(key)

    def distances_to(self, goal):
        if goal not in self.to_goal:
            dist = np.full(len(self.index), np.inf)
            dist[goal] = 0.0
            frontier = deque([goal])
            while frontier:
                j = frontier.popleft()
                for i in self.into[j]:
                    if dist[i] == np.inf:
                        dist[i] = dist[j] + 1.0
                        frontier.append(i)
            self.to_goal[goal] = dist
        return self.to_goal[goal]

    def __call__(self, achieved, goal):
        out = np.empty(len(achieved))
        for k, (src, dst) in enumerate(zip(map(tuple, achieved.tolist()), map(tuple, goal.tolist()))):
            i, j = self.index.get(src), self.index.get(dst)
            out[k] = 0.0 if src == dst else np.inf if i is None or j is None else self.distances_to(j)[i]
        return out


def workload(dims, cycles: int, seed: int = 0):
    """Per cycle: the episodes' voxels [4, 51, len(dims)] and 40 batches of 256 transitions
    (achieved, next achieved, goal)."""
    rng = np.random.default_rng(seed)
    dims = np.asarray(dims)
    for _ in range(cycles):
        start = rng.integers(0, dims, size=(4, 1, len(dims)))  # unclipped, as achieved goals leave the box
        walk = start + np.cumsum(rng.integers(-1, 2, size=(4, 50, len(dims))), axis=1)
        episodes = np.concatenate([start, walk], axis=1)
        batches = []
        for _ in range(40):
            e, t = rng.integers(0, 4, 256), rng.integers(0, 50, 256)
            future = t + 1 + (rng.random(256) * (50 - t)).astype(int)
            batches.append((episodes[e, t], episodes[e, t + 1], episodes[e, future]))
        yield episodes, batches


def replay(distance, cycles) -> tuple[float, list[np.ndarray]]:
    outputs, start = [], time.perf_counter()
    for episodes, batches in cycles:
        distance.observe(episodes[:, :-1], episodes[:, 1:])
        for achieved, next_achieved, goal in batches:  # Eq. 3: d(ag_t, g) - d(ag_{t+1}, g)
            outputs.append(distance(achieved, goal))
            outputs.append(distance(next_achieved, goal))
    return time.perf_counter() - start, outputs


def main(argv=None) -> int:
    import torch

    from novelty_pursuit.pursuit.goal_distance import ExperienceDistance

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cycles", type=int, default=100)  # 20K steps
    parser.add_argument("--dims", type=int, nargs="+", default=[10, 12, 4])
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    cycles = list(workload(args.dims, args.cycles))
    for repeat in range(args.repeats):
        old_s, old = replay(OneGoalSearch(), cycles)
        new_s, new = replay(ExperienceDistance(), cycles)
        same = all(np.array_equal(a, b) for a, b in zip(old, new))
        print(f"repeat {repeat}: one goal at a time {old_s:.2f} s, ExperienceDistance {new_s:.2f} s, "
              f"ratio {new_s / old_s:.2f}, distances {'identical' if same else 'DIFFER'}", flush=True)
        if not same:
            return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
