"""Novelty-pursuit against random actions on PointMaze layouts with walls, from a fixed start and from random starts.

    .venv/bin/python benchmarks/walls_explore.py --out runs/walls [--layouts u-maze pillar two-rooms]
        [--starts fixed random] [--seeds 3] [--steps N] [--workers 2]

Each layout is a ``maze_map`` given to ``gym:PointMaze_UMaze-v3`` (``--env-kwargs``), so every
run has the U-maze's horizon (300 steps) and its default budget (1,000 episodes, 300K steps).
``fixed`` puts the ball's start in the layout's ``r`` cell every episode; ``random`` drops the
``r`` so PointMaze starts it in a random free cell, which spreads random actions evenly by
construction (docs/goal-envs.md). Every run is ``explore`` on the library, written to
``OUT/LAYOUT-START/METHOD/seed-S`` and reused when its ``result.json`` and settings are there
(written since the goal envs' numbers last changed),
so a stopped grid continues. Prints per layout and start: the entropy of the visited voxels
per seed for both methods, their means, the seeds' spread and pi_g's share of goals reached.
"""

from __future__ import annotations

import argparse
import json
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ENV = "gym:PointMaze_UMaze-v3"
HORIZON = 300  # its registered episode limit, which every layout keeps
# 1 wall, 0 free, "r" the fixed start, "g" PointMaze's desired goal (explore does not pursue it)
LAYOUTS = {
    "u-maze": [[1, 1, 1, 1, 1], [1, "r", 0, 0, 1], [1, 1, 1, 0, 1], [1, "g", 0, 0, 1], [1, 1, 1, 1, 1]],
    "pillar": [[1, 1, 1, 1, 1, 1, 1], [1, "r", 0, 0, 0, 0, 1], [1, 0, 0, 0, 0, 0, 1], [1, 0, 0, 1, 1, 0, 1],
               [1, 0, 0, 1, 1, 0, 1], [1, 0, 0, 0, 0, "g", 1], [1, 1, 1, 1, 1, 1, 1]],
    "two-rooms": [[1, 1, 1, 1, 1, 1, 1], [1, "r", 0, 1, 0, 0, 1], [1, 0, 0, 1, 0, 0, 1], [1, 0, 0, 0, 0, 0, 1],
                  [1, 0, 0, 1, 0, 0, 1], [1, 0, 0, 1, 0, "g", 1], [1, 1, 1, 1, 1, 1, 1]],
}
METHODS = ("random", "novelty-pursuit")


def env_kwargs(layout: str, start: str) -> dict:
    """The layout's map; with random starts its ``r`` cell becomes a free one (the U-maze's
    random starts are PointMaze_UMaze-v3 as registered, whose map is the same)."""
    if (layout, start) == ("u-maze", "random"):
        return {}
    return {"maze_map": [[0 if (c == "r" and start == "random") else c for c in row] for row in LAYOUTS[layout]]}


def run_one(layout: str, start: str, method: str, seed: int, steps: int | None, run_dir: str) -> dict:
    from novelty_pursuit.config import GoalExploreConfig
    from novelty_pursuit.goal_exploration import explore_goal_env

    config = GoalExploreConfig(env=ENV, env_kwargs=env_kwargs(layout, start), method=method,
                               seed=seed, steps=steps)
    return explore_goal_env(config, run_dir, force=True, progress=False).summary()


def finished(run_dir: Path, layout: str, start: str, method: str, seed: int, steps: int | None) -> dict | None:
    """The summary of a finished run of these settings with the goal envs' current numbers, else None."""
    from novelty_pursuit.config import GOAL_EXPLORE_EPISODES
    from novelty_pursuit.version import numbers_current

    try:
        config = json.loads((run_dir / "config.json").read_text())
        result = json.loads((run_dir / "result.json").read_text())
    except (OSError, ValueError):
        return None
    wanted = {"env": ENV, "env_kwargs": env_kwargs(layout, start), "method": method, "seed": seed,
              "steps": steps or GOAL_EXPLORE_EPISODES * HORIZON}  # config.json records the budget that ran
    if not numbers_current("goal-envs", config.get("version")) or any(config.get(k) != v for k, v in wanted.items()):
        return None
    return result


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder of the runs; finished runs in it are reused")
    parser.add_argument("--layouts", nargs="+", default=list(LAYOUTS), choices=list(LAYOUTS))
    parser.add_argument("--starts", nargs="+", default=["fixed", "random"], choices=["fixed", "random"])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=None,
                        help="default: explore's (1,000 episodes); rounded up to whole cycles of 4 episodes")
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    if args.seeds <= 0 or args.workers <= 0 or (args.steps is not None and args.steps <= 0):
        print("walls_explore: error: seeds, workers and steps must be positive", file=sys.stderr)
        return 2
    out = Path(args.out)
    cells = [(layout, start, method, seed) for layout in args.layouts for start in args.starts
             for method in METHODS for seed in range(args.seeds)]
    results, todo = {}, []
    for cell in cells:
        run_dir = out / f"{cell[0]}-{cell[1]}" / cell[2] / f"seed-{cell[3]}"
        done = finished(run_dir, *cell, args.steps)
        if done is not None:
            results[cell] = done
        else:
            todo.append((*cell, args.steps, str(run_dir)))
    with ProcessPoolExecutor(args.workers) as pool:  # the slow runs (novelty-pursuit's) first
        todo.sort(key=lambda t: t[2] != "novelty-pursuit")
        for task, summary in zip(todo, pool.map(run_one, *zip(*todo)) if todo else []):
            results[task[:4]] = summary
            print(f"{task[0]} {task[1]} {task[2]} seed {task[3]}: entropy {summary['entropy']:.3f}", flush=True)
    for layout in args.layouts:
        for start in args.starts:
            print(_table(layout, start, args.seeds, results))
    return 0


def _table(layout: str, start: str, seeds: int, results: dict) -> str:
    import numpy as np

    rows = [f"\n{layout}, {start} start ({ENV}, {results[(layout, start, 'random', 0)]['steps']:,} steps a run)",
            "| method | entropy per seed | mean | spread (max - min) | voxels visited per seed | goals reached |",
            "|---|---|---|---|---|---|"]
    means = {}
    for method in METHODS:
        runs = [results[(layout, start, method, s)] for s in range(seeds)]
        h = np.array([r["entropy"] for r in runs])
        means[method] = (h.mean(), h.max() - h.min())
        goals = ", ".join(f"{r['goal_successes']}/{r['goal_attempts']}" for r in runs) if method != "random" else "-"
        rows.append(f"| {method} | {', '.join(f'{v:.3f}' for v in h)} | {h.mean():.3f} | {h.max() - h.min():.3f} | "
                    f"{', '.join(str(r['visited_voxels']) for r in runs)} | {goals} |")
    gap = means["novelty-pursuit"][0] - means["random"][0]
    rows.append(f"novelty-pursuit - random: {gap:+.3f} nats (spreads {means['novelty-pursuit'][1]:.3f} and "
                f"{means['random'][1]:.3f})")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
