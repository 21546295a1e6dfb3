"""Novelty-pursuit against random actions on PointMaze layouts with walls, from a fixed start and from random starts.

    .venv/bin/python benchmarks/walls_explore.py --out runs/walls [--layouts u-maze pillar two-rooms [s-bend]]
        [--starts fixed random] [--methods random novelty-pursuit [novelty-pursuit-min-density]
        [novelty-pursuit-her]] [--seeds 3] [--steps N] [--workers 2]
        [--force]

Each layout is a ``maze_map`` given to ``gym:PointMaze_UMaze-v3`` (``--env-kwargs``), so every
run has the U-maze's horizon (300 steps) and its default budget (1,000 episodes, 300K steps).
``fixed`` puts the ball's start in the layout's ``r`` cell every episode; ``random`` drops the
``r`` so PointMaze starts it in a random free cell, which spreads random actions evenly by
construction (docs/methods.md). Every run is ``explore`` on the library, run as
``reproduce``'s grids run (``grid.run_all``: worker processes, one folder lock) into
``OUT/runs/LAYOUT-START/METHOD/seed-S`` and reused when finished with the same settings since
the goal envs' numbers last changed, so a stopped grid continues. Prints per layout and start:
the entropy of the visited voxels per seed for each method, their means, the seeds' spread and
pi_g's share of goals reached; writes the same as ``OUT/walls.csv`` and ``OUT/walls.md`` (which
``novelty-pursuit report`` reads) and draws ``OUT/walls.png`` (each seed's entropy per layout).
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
    # one corridor of 17 cells that turns back on itself twice; added after the shaping
    # became the default (0.9.0) to test it on a layout it was not chosen on; run where --layouts names it
    "s-bend": [[1, 1, 1, 1, 1, 1, 1], [1, "r", 0, 0, 0, 0, 1], [1, 1, 1, 1, 1, 0, 1], [1, 0, 0, 0, 0, 0, 1],
               [1, 0, 1, 1, 1, 1, 1], [1, 0, 0, 0, 0, "g", 1], [1, 1, 1, 1, 1, 1, 1]],
}
DEFAULT_LAYOUTS = ("u-maze", "pillar", "two-rooms")
METHODS = ("random", "novelty-pursuit")  # and, where --methods names them, reproduce table1's goal-env variants


def env_kwargs(layout: str, start: str) -> dict:
    """The layout's map; with random starts its ``r`` cell becomes a free one (the U-maze's
    random starts are PointMaze_UMaze-v3 as registered, whose map is the same)."""
    if (layout, start) == ("u-maze", "random"):
        return {}
    return {"maze_map": [[0 if (c == "r" and start == "random") else c for c in row] for row in LAYOUTS[layout]]}


def configs(layouts, starts, methods, seeds: int, steps: int | None) -> dict:
    """{("LAYOUT-START/METHOD", seed): explore's config} for ``grid.run_all``."""
    from novelty_pursuit.config import GOAL_EXPLORE_EPISODES, ExploreConfig
    from novelty_pursuit.variants import with_variant

    steps = steps or GOAL_EXPLORE_EPISODES * HORIZON  # explore's default, named so that reuse compares it
    return {(f"{layout}-{start}/{method}", seed): with_variant(ExploreConfig(
        env=ENV, env_kwargs=env_kwargs(layout, start), seed=seed, steps=steps), method)
        for layout in layouts for start in starts for method in methods for seed in range(seeds)}


def main(argv: list[str] | None = None) -> int:
    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.grids.grid import run_all, run_explore
    from novelty_pursuit.grids.reproduce import goal_env_table1_rows

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", required=True, help="folder of the runs; finished runs in it are reused")
    parser.add_argument("--layouts", nargs="+", default=list(DEFAULT_LAYOUTS), choices=list(LAYOUTS))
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
                          run_explore, args.workers, not args.no_progress, "walls",
                          slow_first=lambda key: "novelty-pursuit" not in key[0], force=args.force)
    except NoveltyPursuitError as exc:
        print(f"walls_explore: error: {exc}", file=sys.stderr)
        return 2
    rows = table_rows(args.layouts, args.starts, args.methods, args.seeds, results)
    text = format_table(rows)
    print(text)
    try:
        from novelty_pursuit.grids.tables import write_rows_csv

        write_rows_csv(rows, Path(args.out) / "walls.csv")
        (Path(args.out) / "walls.md").write_text(text + "\n")
        plot_entropy(rows, Path(args.out) / "walls.png")
    except OSError as exc:
        print(f"walls_explore: error: cannot write the tables into {args.out}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    return 0


def table_rows(layouts, starts, methods, seeds: int, results: dict) -> list[dict]:
    """One row per layout, start and method: the entropy of each seed's visited voxels, its
    mean and spread (max - min), and against random's row of the same layout and start the
    difference of the means and whether it exceeds both rows' spreads (the test the goal-env
    figures ask for)."""
    import numpy as np

    rows = []
    for layout in layouts:
        for start in starts:
            cell = {}
            for method in methods:
                runs = [results[(f"{layout}-{start}/{method}", s)] for s in range(seeds)]
                h = np.array([r["entropy"] for r in runs])
                pursued = method != "random"  # random actions pursue no goals
                cell[method] = {
                    "layout": layout, "start": start, "method": method, "seeds": seeds, "steps": runs[0]["steps"],
                    "entropy_mean": float(h.mean()), "entropy_spread": float(h.max() - h.min()),
                    "entropy_per_seed": " ".join(f"{v:.4f}" for v in h),
                    "voxels_per_seed": " ".join(str(r["visited_voxels"]) for r in runs),
                    "goals_reached": sum(r["goal_successes"] for r in runs) if pursued else "",
                    "goals_drawn": sum(r["goal_attempts"] for r in runs) if pursued else "",
                    "goal_share_per_seed": " ".join(f"{r['goal_successes'] / max(r['goal_attempts'], 1):.3f}"
                                                    for r in runs) if pursued else ""}
            random = cell.get("random")
            for row in cell.values():
                beside = random is not None and row is not random
                gap = row["entropy_mean"] - random["entropy_mean"] if beside else float("nan")
                row["minus_random"] = gap
                row["beyond_spreads"] = (str(gap > max(row["entropy_spread"], random["entropy_spread"])).lower()
                                         if beside else "")
                rows.append(row)
    return rows


def format_table(rows: list[dict]) -> str:
    lines = [f"PointMaze with walls ({ENV}'s horizon, {rows[0]['steps']:,} steps a run, {rows[0]['seeds']} seeds)",
             "| layout | start | method | entropy per seed | mean | spread | minus random | beyond both spreads | "
             "voxels visited per seed | pi_g's goals reached per seed |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        gap = f"{r['minus_random']:+.3f}" if r["beyond_spreads"] else "-"
        share = ", ".join(f"{float(v):.0%}" for v in r["goal_share_per_seed"].split()) or "-"
        lines.append(f"| {r['layout']} | {r['start']} | {r['method']} | "
                     f"{', '.join(f'{float(v):.3f}' for v in r['entropy_per_seed'].split())} | "
                     f"{r['entropy_mean']:.3f} | {r['entropy_spread']:.3f} | {gap} | {r['beyond_spreads'] or '-'} | "
                     f"{r['voxels_per_seed'].replace(' ', ', ')} | {share} |")
    return "\n".join(lines)


def plot_entropy(rows: list[dict], path: Path) -> None:
    """Each seed's entropy (dots) and the mean (bar) per layout and method, a panel per start."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    starts = list(dict.fromkeys(r["start"] for r in rows))
    layouts = list(dict.fromkeys(r["layout"] for r in rows))
    methods = list(dict.fromkeys(r["method"] for r in rows))
    fig, axes = plt.subplots(1, len(starts), figsize=(3.4 + 2.2 * len(layouts) * len(starts), 4), dpi=120,
                             squeeze=False, sharey=True)
    width = 0.8 / len(methods)
    for ax, start in zip(axes[0], starts):
        for m, method in enumerate(methods):
            for x, layout in enumerate(layouts):
                row = next((r for r in rows if (r["layout"], r["start"], r["method"]) == (layout, start, method)), None)
                if row is None:
                    continue
                at = x - 0.4 + width * (m + 0.5)
                ax.bar(at, row["entropy_mean"], width * 0.9, color=f"C{m}", alpha=0.5, label=method if x == 0 else None)
                seeds = [float(v) for v in row["entropy_per_seed"].split()]
                ax.scatter([at] * len(seeds), seeds, s=10, color=f"C{m}", zorder=3)
        ax.set_xticks(range(len(layouts)), layouts)
        ax.set_title(f"{start} start")
        ax.grid(alpha=0.3, axis="y")
    low = min(float(v) for r in rows for v in r["entropy_per_seed"].split())
    axes[0][0].set_ylim(low - 0.5, None)
    axes[0][0].set_ylabel("entropy of visited voxels (nats)")
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1))  # outside: bars fill the panel
    fig.suptitle(f"PointMaze with walls, {rows[0]['steps']:,} steps, {rows[0]['seeds']} seeds")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
