"""How often does pi_g reach its goals behind a PointMaze's walls, by the length of the way there?

    .venv/bin/python benchmarks/pi_g_reach.py [--env gym:PointMaze_UMaze-v3] [--steps 100000]
        [--seeds 0] [--env-kwargs JSON] [--ddpg target_update=cycle schedule_horizon=0 ...]

Runs ``explore --method novelty-pursuit`` on the env and records every goal pi_g pursues: the
cell its episode started in, the goal's cell, whether pi_g came within the env's threshold.
The way between two cells is the shortest path through the maze's free cells (4-neighbours,
from the env's own ``maze_map``), so a goal behind a wall counts as far. For comparison, the
same starts and goals are replayed with uniform random actions for one episode each (the
first 150 attempts). Prints, per seed, the share reached overall, per path length in cells
and per quarter of the run.
"""

from __future__ import annotations

import argparse
import collections
import json


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="gym:PointMaze_UMaze-v3")
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--seeds", type=int, nargs="+", default=[0])
    parser.add_argument("--env-kwargs", type=json.loads, default={})
    parser.add_argument("--random-attempts", type=int, default=150, help="attempts replayed with random actions")
    parser.add_argument("--ddpg", nargs="*", default=[], metavar="FIELD=VALUE",
                        help="DDPGConfig fields of pi_g, e.g. target_update=cycle schedule_horizon=0 (0.6.1's)")
    args = parser.parse_args()

    import numpy as np

    from novelty_pursuit.run import goal_exploration
    from novelty_pursuit.run.exploration import explore
    from novelty_pursuit.goal_config import GoalExploreConfig, PI_G_DDPG
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.options import field_values

    attempts = []  # (start, goal, reached) of every pursued goal
    collect = goal_exploration.GoalPursuitExplorer.collect

    def recording_collect(self):
        batch, episodes = collect(self)
        for i in np.nonzero(batch["has_goal"])[0]:
            attempts.append((batch["achieved"][i, 0].copy(), batch["goals"][i].copy(), bool(self.actor.reached[i])))
        return batch, episodes

    goal_exploration.GoalPursuitExplorer.collect = recording_collect
    extra = {**PI_G_DDPG, **field_values(DDPGConfig, args.ddpg)}  # an unknown field: KeyError
    for seed in args.seeds:
        attempts.clear()
        config = GoalExploreConfig(env=args.env, env_kwargs=args.env_kwargs, steps=args.steps, seed=seed,
                                   ddpg=DDPGConfig(**extra))
        result = explore(config, progress=False)
        env = _make(args.env, args.env_kwargs)
        maze = env.unwrapped.maze
        paths = [_cells_apart(maze, start, goal) for start, goal, _ in attempts]
        reached = np.array([r for _, _, r in attempts])
        threshold = result.summary()["goal_space"]["threshold"]  # the env's own, as pi_g's pursuit used
        rand = _random_reach(env, attempts[:args.random_attempts], threshold, seed)
        env.close()
        print(json.dumps({"seed": seed, "steps": args.steps, "ddpg": extra, "entropy": round(result.entropy, 4),
                          "reached": f"{int(reached.sum())}/{len(reached)}",
                          "by_path": _by(paths, reached), "quarters": _quarters(reached),
                          "random_actions": {"reached": f"{int(rand.sum())}/{len(rand)}",
                                             "by_path": _by(paths[:len(rand)], rand)}}))


def _make(env_id: str, env_kwargs: dict):
    from novelty_pursuit.envs.goal_env import make_goal_env

    env = make_goal_env(env_id, **env_kwargs)
    env.reset(seed=0)
    return env


def _cell(maze, xy):
    return tuple(int(v) for v in maze.cell_xy_to_rowcol(xy))


def _cells_apart(maze, start, goal) -> int:
    """Shortest path in free cells from ``start``'s cell to ``goal``'s (-1: none)."""
    grid = maze.maze_map
    a, b = _cell(maze, start), _cell(maze, goal)
    seen, todo = {a: 0}, collections.deque([a])
    while todo:
        r, c = todo.popleft()
        if (r, c) == b:
            return seen[b]
        for nr, nc in ((r + 1, c), (r - 1, c), (r, c + 1), (r, c - 1)):
            if (nr, nc) not in seen and 0 <= nr < len(grid) and 0 <= nc < len(grid[0]) and grid[nr][nc] != 1:
                seen[nr, nc] = seen[r, c] + 1
                todo.append((nr, nc))
    return -1


def _random_reach(env, attempts, threshold: float, seed: int):
    """Each attempt's start and goal, one episode of uniform random actions from a standstill."""
    import numpy as np

    rng = np.random.default_rng([seed, 99])
    hits = []
    for start, goal, _ in attempts:
        env.reset(seed=int(rng.integers(2**31)))
        env.unwrapped.point_env.set_state(np.asarray(start, np.float64), np.zeros(2))
        hit = False
        for _ in range(env.spec.max_episode_steps):
            obs, *_ = env.step(rng.uniform(-1.0, 1.0, 2))
            if np.linalg.norm(obs["achieved_goal"] - goal) <= threshold:
                hit = True
                break
        hits.append(hit)
    return np.array(hits)


def _by(paths, reached) -> dict:
    import numpy as np

    paths, reached = np.asarray(paths), np.asarray(reached)
    return {int(k): f"{reached[paths == k].mean():.2f} of {int((paths == k).sum())}" for k in np.unique(paths)}


def _quarters(reached) -> list[float]:
    n = len(reached)
    return [round(float(reached[q * n // 4:(q + 1) * n // 4].mean()), 2) for q in range(4)] if n >= 4 else []


if __name__ == "__main__":
    main()
