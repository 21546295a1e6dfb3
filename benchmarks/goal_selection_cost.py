"""What goal selection costs per step: novelty-pursuit's queue (RND scores, trains on and
rescores it) against MEGA's density (a KDE fit per turn, candidates scored per episode), in one
run of this script, the two alternating so that the machine's load falls on both alike.

    .venv/bin/python benchmarks/goal_selection_cost.py [--env empty-room] [--steps 20000] [--repeats 2]

Prints, per goal selection, the run's steps/s, and the milliseconds per 1,000 environment steps
spent where the two differ: observing each turn's states (RND's update and the queue's refresh
and push, or keeping the achieved goals and refitting the KDE) and drawing goals (the queue's
softmax, or scoring the candidates); the ratio of the runs' wall times. Explore's budget, seed 0;
pi_g learns as in any run, so the rest of a step's cost is the same for both.
"""

from __future__ import annotations

import argparse
import dataclasses
import time
from collections import defaultdict


def timed(cls, name: str, totals: dict, label: str) -> None:
    """Wrap ``cls.name`` so that its calls add their seconds to ``totals[label]``."""
    original = getattr(cls, name)

    def wrapper(self, *args, **kwargs):
        start = time.perf_counter()
        try:
            return original(self, *args, **kwargs)
        finally:
            totals[label] += time.perf_counter() - start

    setattr(cls, name, wrapper)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="empty-room")
    parser.add_argument("--steps", type=int, default=20_000)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()

    from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig
    from novelty_pursuit.run.exploration import explore
    from novelty_pursuit.pursuit.goal_queue import NoveltyQueue
    from novelty_pursuit.pursuit.goal_selection import MinDensityGoals
    from novelty_pursuit.pursuit.novelty_tracker import NoveltyTracker

    totals: dict[str, float] = defaultdict(float)
    timed(NoveltyTracker, "observe", totals, "observe")
    timed(NoveltyQueue, "sample", totals, "draw")
    timed(MinDensityGoals, "observe", totals, "observe")
    timed(MinDensityGoals, "choose", totals, "draw")
    runs: dict[str, list[dict]] = defaultdict(list)
    base = ExploreConfig(env=args.env, steps=args.steps)
    for _ in range(args.repeats):
        for selection in ("novelty", "min-density"):
            totals.clear()
            config = dataclasses.replace(base, pursuit=NoveltyPursuitConfig(goal_selection=selection))
            start = time.perf_counter()
            result = explore(config, progress=False)
            runs[selection].append({"wall": time.perf_counter() - start, "entropy": result.entropy,
                                    **{k: v for k, v in totals.items()}})
    print(f"{args.env}, {args.steps} steps, seed 0, {args.repeats} runs each (alternating)")
    print("| goal selection | steps/s | observe, ms per 1K steps | draw goals, ms per 1K steps | entropy |")
    print("|---|---|---|---|---|")
    for selection, rs in runs.items():
        wall = sum(r["wall"] for r in rs) / len(rs)
        per_k = {k: 1000 * sum(r.get(k, 0.0) for r in rs) / len(rs) / (args.steps / 1000) for k in ("observe", "draw")}
        print(f"| {selection} | {args.steps / wall:.0f} | {per_k['observe']:.1f} | {per_k['draw']:.1f} | "
              f"{rs[0]['entropy']:.3f} |")
    ratio = sum(r["wall"] for r in runs["min-density"]) / sum(r["wall"] for r in runs["novelty"])
    print(f"wall time, min-density / novelty: {ratio:.2f}")


if __name__ == "__main__":
    main()
