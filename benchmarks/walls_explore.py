"""Novelty-pursuit against random actions on PointMaze layouts with walls, from a fixed start and from random starts.

    .venv/bin/python benchmarks/walls_explore.py --out runs/walls [--layouts u-maze pillar two-rooms]
        [--starts fixed random] [--methods random novelty-pursuit [novelty-pursuit-min-density]
        [novelty-pursuit-experience-shaping]] [--seeds 3] [--steps N] [--workers 2]
        [--force]

Each layout is a ``maze_map`` given to ``gym:PointMaze_UMaze-v3`` (``--env-kwargs``), so every
run has the U-maze's horizon (300 steps) and its default budget (1,000 episodes, 300K steps).
``fixed`` puts the ball's start in the layout's ``r`` cell every episode; ``random`` drops the
``r`` so PointMaze starts it in a random free cell, which spreads random actions evenly by
construction (docs/goal-envs.md). Every run is ``explore`` on the library, run as
``reproduce``'s grids run (``grid.run_all``: worker processes, one folder lock) into
``OUT/runs/LAYOUT-START/METHOD/seed-S`` and reused when finished with the same settings since
the goal envs' numbers last changed, so a stopped grid continues. Prints per layout and start:
the entropy of the visited voxels per seed for each method, their means, the seeds' spread and
pi_g's share of goals reached.
"""

from __future__ import annotations

import argparse
import sys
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
METHODS = ("random", "novelty-pursuit")  # and, where --methods names them, reproduce table1's goal-env variants


def env_kwargs(layout: str, start: str) -> dict:
    """The layout's map; with random starts its ``r`` cell becomes a free one (the U-maze's
    random starts are PointMaze_UMaze-v3 as registered, whose map is the same)."""
    if (layout, start) == ("u-maze", "random"):
        return {}
    return {"maze_map": [[0 if (c == "r" and start == "random") else c for c in row] for row in LAYOUTS[layout]]}


def configs(layouts, starts, methods, seeds: int, steps: int | None) -> dict:
    """{("LAYOUT-START/METHOD", seed): explore's config} for ``grid.run_all``."""
    from novelty_pursuit.goal_config import GoalExploreConfig, GOAL_EXPLORE_EPISODES
    from novelty_pursuit.variants import with_variant

    steps = steps or GOAL_EXPLORE_EPISODES * HORIZON  # explore's default, named so that reuse compares it
    return {(f"{layout}-{start}/{method}", seed): with_variant(GoalExploreConfig(
        env=ENV, env_kwargs=env_kwargs(layout, start), seed=seed, steps=steps), method)
        for layout in layouts for start in starts for method in methods for seed in range(seeds)}


def main(argv: list[str] | None = None) -> int:
    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.grid import run_all, run_explore
    from novelty_pursuit.reproduce import goal_env_table1_rows

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder of the runs; finished runs in it are reused")
    parser.add_argument("--layouts", nargs="+", default=list(LAYOUTS), choices=list(LAYOUTS))
    parser.add_argument("--starts", nargs="+", default=["fixed", "random"], choices=["fixed", "random"])
    parser.add_argument("--methods", nargs="+", default=list(METHODS), choices=list(goal_env_table1_rows()))
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=None,
                        help="default: explore's (1,000 episodes); rounded up to whole cycles of 4 episodes")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--force", action="store_true", help="replace finished runs of other settings in --out")
    parser.add_argument("--no-progress", action="store_true")
    args = parser.parse_args(argv)
    if args.seeds <= 0 or args.workers <= 0 or (args.steps is not None and args.steps <= 0):
        print("walls_explore: error: seeds, workers and steps must be positive", file=sys.stderr)
        return 2
    try:
        results = run_all(Path(args.out), configs(args.layouts, args.starts, args.methods, args.seeds, args.steps),
                          run_explore, "result.json", args.workers, not args.no_progress, "walls",
                          slow_first=lambda key: "novelty-pursuit" not in key[0], force=args.force)
    except NoveltyPursuitError as exc:
        print(f"walls_explore: error: {exc}", file=sys.stderr)
        return 2
    for layout in args.layouts:
        for start in args.starts:
            print(_table(f"{layout}-{start}", args.methods, args.seeds, results))
    return 0


def _table(cell: str, methods, seeds: int, results: dict) -> str:
    import numpy as np

    layout, start = cell.rsplit("-", 1)
    rows = [f"\n{layout}, {start} start ({ENV}, {results[(f'{cell}/{methods[0]}', 0)]['steps']:,} steps a run)",
            "| method | entropy per seed | mean | spread (max - min) | voxels visited per seed | goals reached |",
            "|---|---|---|---|---|---|"]
    means = {}
    for method in methods:
        runs = [results[(f"{cell}/{method}", s)] for s in range(seeds)]
        h = np.array([r["entropy"] for r in runs])
        means[method] = (h.mean(), h.max() - h.min())
        goals = ", ".join(f"{r['goal_successes']}/{r['goal_attempts']}" for r in runs) if method != "random" else "-"
        rows.append(f"| {method} | {', '.join(f'{v:.3f}' for v in h)} | {h.mean():.3f} | {h.max() - h.min():.3f} | "
                    f"{', '.join(str(r['visited_voxels']) for r in runs)} | {goals} |")
    if set(METHODS) <= set(means):
        gap = means["novelty-pursuit"][0] - means["random"][0]
        rows.append(f"novelty-pursuit - random: {gap:+.3f} nats (spreads {means['novelty-pursuit'][1]:.3f} and "
                    f"{means['random'][1]:.3f})")
    return "\n".join(rows)


if __name__ == "__main__":
    sys.exit(main())
