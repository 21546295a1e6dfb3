"""Does stepping SuperMarioBros' envs in subprocesses pay here? Agent steps/s of N envs under
uniform random actions, stepped in this process (gymnasium's ``SyncVectorEnv``, what training
uses) and in N worker processes (``AsyncVectorEnv``, shared memory), measured in one run,
alternating, with the ratio: 8 parallel envs run in subprocesses only where that pays.

    .venv/bin/python benchmarks/vector_envs.py [--env mario-1-1] [--num-envs 8] [--steps 400] [--rounds 2]

It times env stepping alone: in training the learner's forward pass and updates take the rest
of each step (docs/performance.md), so what subprocesses can save is at most the env share.
"""

from __future__ import annotations

import argparse
import os
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def steps_per_second(envs, steps: int, seed: int) -> float:
    import numpy as np

    rng = np.random.default_rng(seed)
    envs.reset(seed=seed)
    n = envs.num_envs
    start = time.perf_counter()
    for _ in range(steps):
        envs.step(rng.integers(envs.single_action_space.n, size=n))
    return steps * n / (time.perf_counter() - start)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="mario-1-1")
    parser.add_argument("--num-envs", type=int, default=8)
    parser.add_argument("--steps", type=int, default=400, help="vector steps per measurement")
    parser.add_argument("--rounds", type=int, default=2)
    args = parser.parse_args()

    from gymnasium.vector import AsyncVectorEnv, AutoresetMode

    from novelty_pursuit.envs import resolve_task

    task = resolve_task(args.env)
    sync = task.make_vector_env(args.num_envs)
    workers = AsyncVectorEnv([task.factory] * args.num_envs, autoreset_mode=AutoresetMode.SAME_STEP,
                             shared_memory=True, copy=False)
    rates = {"in-process": [], "subprocesses": []}
    try:
        for k in range(args.rounds):
            rates["in-process"].append(steps_per_second(sync, args.steps, k))
            rates["subprocesses"].append(steps_per_second(workers, args.steps, k))
    finally:
        sync.close()
        workers.close()
    best = {name: max(values) for name, values in rates.items()}
    print(f"{args.env}, {args.num_envs} envs, random actions, {os.cpu_count()} CPUs: "
          + ", ".join(f"{name} {rate:.0f} agent steps/s" for name, rate in best.items())
          + f" (best of {args.rounds}); subprocesses / in-process = {best['subprocesses'] / best['in-process']:.2f}")


if __name__ == "__main__":
    main()
