"""DDPG's actor step with the backward pass restricted to the actor's weights (what
``DDPG.update`` does) against a full backward that also computes the critic's weight gradients
(which the next critic step clears), in one run on this machine.

    .venv/bin/python benchmarks/ddpg_actor_step.py [--repeats 50] [--threads 1]

At the sizes of a run's learner (3 x 256 MLPs, batch 256): PointMaze's (obs 4, goal 2, action
2) and the four-sphere task's (obs 29, goal 3, action 4). The two alternate after a warm-up;
the medians, their ratio, whether the actor's gradients are bit-identical, and a whole
``DDPG.update`` (critic and actor step) with the share of it the restriction saves are printed.
"""

from __future__ import annotations

import argparse
import statistics
import time


def measure(dims: tuple[int, int, int], repeats: int) -> str:
    """One table row: the actor step both ways and a whole update, alternating."""
    import numpy as np
    import torch

    from novelty_pursuit.learners.ddpg import DDPG, DDPGConfig, actor_loss

    rng = np.random.default_rng(0)
    learner = DDPG(*dims, 1.0, DDPGConfig(), 0.98, (-1.0, 0.0), rng)
    inputs = learner._inputs(rng.standard_normal((256, dims[0])), rng.standard_normal((256, dims[1])))
    actor = list(learner.main.actor.parameters())
    batch = {k: torch.as_tensor(rng.standard_normal((256, d)), dtype=torch.float32)
             for k, d in (("obs", dims[0]), ("next_obs", dims[0]), ("goal", dims[1]), ("action", dims[2]))}
    batch["reward"] = -torch.as_tensor(rng.random(256) < 0.9, dtype=torch.float32)

    def step(restricted: bool) -> list:
        pi = learner.main.pi(inputs)
        loss = actor_loss(learner.main.q(inputs, pi), pi, 1.0, 1.0)
        learner.main.zero_grad(set_to_none=True)
        loss.backward(inputs=actor) if restricted else loss.backward()
        return [p.grad.clone() for p in actor]

    same = all(torch.equal(a, b) for a, b in zip(step(False), step(True)))
    runs = {"full": lambda: step(False), "own": lambda: step(True), "update": lambda: learner.update(batch)}
    times: dict[str, list[float]] = {k: [] for k in runs}
    for _ in range(repeats):
        for name, run in runs.items():
            start = time.perf_counter()
            run()
            times[name].append(time.perf_counter() - start)
    full, own, update = (statistics.median(times[k]) * 1000 for k in runs)
    return (f"| {dims} | {full:.2f} | {own:.2f} | {own / full:.2f} | {'identical' if same else 'DIFFER'} "
            f"| {update:.2f} | {(full - own) / (update + full - own):.0%} |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=50)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()

    import torch

    torch.set_num_threads(args.threads)
    print(f"torch {torch.__version__}, {args.threads} thread(s), median of {args.repeats}")
    print("| sizes (obs, goal, action) | full backward ms | actor's weights ms | ratio | actor's gradients "
          "| update ms | saved of an update |\n|---|---|---|---|---|---|---|")
    for dims in ((4, 2, 2), (29, 3, 4)):  # PointMaze's, the four-sphere task's
        print(measure(dims, args.repeats))


if __name__ == "__main__":
    main()
