"""The learners' update at float32 and at bfloat16 autocast (``--precision``, ``--ddpg-precision``),
per network, on this machine.

    .venv/bin/python benchmarks/precision.py [--repeats 5] [--threads 1]

One update each, at the batch a run gives it: ACER on SuperMarioBros' Nature CNN (8 envs x
20 steps, Table 3's Mario column) and on the mazes' MazeNet (4 x 20), a DDPG update (batch
256, the sphere task's sizes), RND's update on Mario's frames and on a maze's one-hot cells.
The two precisions alternate, ``--repeats`` times after a warm-up, and the median of each is
printed with their ratio: measured in one run, since these machines are noisy. bfloat16 pays
where the processor has bfloat16 matrix units (AMX, AVX-512 BF16); where it has AVX2 alone,
PyTorch emulates it and it is slower (``torch.backends.cpu.get_cpu_capability()`` is printed).
"""

from __future__ import annotations

import argparse
import statistics
import time


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()

    import numpy as np
    import torch

    from novelty_pursuit.learners.acer import ACER, ACERConfig
    from novelty_pursuit.learners.ddpg import DDPG, DDPGConfig
    from novelty_pursuit.learners.networks import MazeNet, PixelNet
    from novelty_pursuit.pursuit.novelty import RND

    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)

    def acer_batch(n: int, t: int, image: tuple, actions: int) -> dict:
        def obs(steps: int) -> dict:
            return {"image": torch.as_tensor(rng.integers(0, 8, (n, steps, *image)), dtype=torch.uint8),
                    "achieved_goal": torch.as_tensor(rng.integers(0, 15, (n, steps, 2))),
                    "direction": torch.as_tensor(rng.integers(0, 4, (n, steps)))}
        probs = torch.softmax(torch.as_tensor(rng.standard_normal((n, t, actions)), dtype=torch.float32), -1)
        final = obs(t)
        return {"obs": obs(t + 1), "actions": torch.as_tensor(rng.integers(0, actions, (n, t))),
                "rewards": torch.as_tensor(rng.standard_normal((n, t)), dtype=torch.float32),
                "behaviour_probs": probs, "terminated": torch.zeros(n, t, dtype=torch.bool),
                "truncated": torch.as_tensor(rng.random((n, t)) < 0.05), "final_obs": final}

    def acer(network, n: int, t: int, image: tuple, actions: int):
        batch = acer_batch(n, t, image, actions)

        def make(precision: str):
            learner = ACER(network(), ACERConfig(precision=precision, num_envs=n, rollout_length=t))
            return lambda: learner.update(batch, 1e-4)
        return make

    def ddpg(precision: str):
        learner = DDPG(29, 3, 4, 1.0, DDPGConfig(precision=precision), 0.98, (-1.0, 0.0), np.random.default_rng(0))
        learner.observe_inputs(rng.standard_normal((512, 29)), rng.standard_normal((512, 3)))
        batch = {k: torch.as_tensor(rng.standard_normal((256, d)), dtype=torch.float32)
                 for k, d in (("obs", 29), ("next_obs", 29), ("goal", 3), ("action", 4), ("reward", 1))}
        batch["reward"] = batch["reward"][:, 0]
        return lambda: learner.update(batch)

    def rnd(inputs: str, obs: dict, grid=None):
        def make(precision: str):
            estimator = RND(0, inputs=inputs, grid=grid, precision=precision)
            return lambda: estimator.update(obs)
        return make

    frames = {"image": rng.integers(0, 255, (160, 84, 84, 4), dtype=np.uint8), "achieved_goal": np.zeros((160, 2))}
    cells = {"achieved_goal": rng.integers(0, 17, (80, 2))}
    benches = {
        "ACER, Nature CNN (Mario, 8 x 20)": acer(lambda: PixelNet(7, [255, 15]), 8, 20, (84, 84, 4), 7),
        "ACER, MazeNet (mazes, 4 x 20)": acer(lambda: MazeNet(4, 16.0), 4, 20, (7, 7, 3), 4),
        "DDPG, 3 x 256 MLPs (batch 256)": ddpg,
        "RND on frames (Mario, 160)": rnd("frame", frames),
        "RND on one-hot cells (mazes, 80)": rnd("position-onehot", cells, (17, 17)),
    }
    print(f"torch {torch.__version__}, CPU capability {torch.backends.cpu.get_cpu_capability()}, "
          f"{args.threads} thread(s), median of {args.repeats}")
    print("| update | fp32 ms | bf16 ms | bf16 / fp32 |\n|---|---|---|---|")
    for name, make in benches.items():
        steps = {p: make(p) for p in ("fp32", "bf16")}
        times: dict[str, list[float]] = {p: [] for p in steps}
        for p, step in steps.items():
            step()  # warm-up: first-use costs are not the update's
        for _ in range(args.repeats):
            for p, step in steps.items():
                start = time.perf_counter()
                step()
                times[p].append(time.perf_counter() - start)
        fp32, bf16 = (statistics.median(times[p]) * 1000 for p in ("fp32", "bf16"))
        print(f"| {name} | {fp32:.1f} | {bf16:.1f} | {bf16 / fp32:.2f} |")


if __name__ == "__main__":
    main()
