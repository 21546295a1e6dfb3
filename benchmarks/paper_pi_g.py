"""Which of ours' settings the paper's pi_g needs on a maze: the paper's row of Table 1 with ours'
ACER and input settings added one at a time, and all of them less one at a time.

    .venv/bin/python benchmarks/paper_pi_g.py --out runs/paper-pi-g [--env empty-room] [--seeds 0 1]
        [--steps 100000] [--workers 2]

The paper's row (docs/methods.md) is ``explore --method novelty-pursuit`` with its defaults: A.5's
TF1 RMSProp, A.3's observation (image and coordinates), baselines' replay sizes (50,000 and 10,000
transitions per env) and pi_g reading g's coordinates. Ours (novelty-pursuit-plus) changes these
four, among others: torch's RMSProp, the facing direction in the observation, 50,000 and 10,000
transitions in all, and pi_g reading g - ag beside g. Each run is ``explore`` on the library, its
result written to ``OUT/NAME-seed-S.json`` and reused when there, so a stopped grid continues.
Prints per setting the entropy of the visited cells per seed and pi_g's goals reached.
"""

from __future__ import annotations

import argparse
import json
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

# ours' settings, each a set of option values on top of the paper's row
OURS = {
    "torch RMSProp": {"acer": {"rmsprop_form": "torch"}},
    "facing direction": {"acer": {"observe_direction": True}},
    "ours' replay sizes": {"acer": {"buffer_size": 50_000, "replay_start": 10_000}},
    "g - ag beside g": {"pursuit": {"goal_input": "both"}},
}


def settings() -> dict[str, dict]:
    def merged(names):
        out = {"acer": {}, "pursuit": {}}
        for name in names:
            for part, values in OURS[name].items():
                out[part].update(values)
        return out

    rows = {"paper's row": merged(())}
    rows.update({f"+ {name}": merged((name,)) for name in OURS})
    rows.update({f"all four - {name}": merged(n for n in OURS if n != name) for name in OURS})
    rows["all four"] = merged(OURS)
    return rows


def run_one(job) -> dict:
    env, steps, seed, overrides, path = job
    if Path(path).exists():
        return json.loads(Path(path).read_text())
    import dataclasses

    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.run.driver import explore

    config = ExploreConfig(env=env, method="novelty-pursuit", steps=steps, seed=seed)
    config = dataclasses.replace(config, learner=dataclasses.replace(config.learner, **overrides["acer"]),
                                 pursuit=dataclasses.replace(config.pursuit, **overrides["pursuit"]))
    result = explore(config, progress=False)
    row = {"entropy": float(result.entropy), "goal_successes": int(result.goal_successes),
           "goal_attempts": int(result.goal_attempts)}
    tmp = Path(path).with_suffix(".tmp")
    tmp.write_text(json.dumps(row))
    tmp.replace(path)  # whole or absent: a stopped grid never reuses half a file
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--env", default="empty-room")
    parser.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    parser.add_argument("--steps", type=int, default=100_000)
    parser.add_argument("--workers", type=int, default=2)
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    rows = settings()
    def path(name, seed):
        slug = "".join(c if c.isalnum() else "_" for c in name)
        return str(args.out / f"{slug}-seed-{seed}.json")

    jobs = {(name, seed): (args.env, args.steps, seed, overrides, path(name, seed))
            for name, overrides in rows.items() for seed in args.seeds}
    with ProcessPoolExecutor(args.workers) as pool:
        results = dict(zip(jobs, pool.map(run_one, jobs.values())))
    print(f"{args.env}, {args.steps} steps, seeds {' '.join(map(str, args.seeds))}: entropy per seed "
          "(goals reached / drawn)")
    for name in rows:
        cells = [f"{results[name, s]['entropy']:.3f} ({results[name, s]['goal_successes']}/"
                 f"{results[name, s]['goal_attempts']})" for s in args.seeds]
        print(f"{name:32s} " + "  ".join(cells))


if __name__ == "__main__":
    main()
