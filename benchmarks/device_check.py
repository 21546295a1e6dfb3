"""One short training run per device, side by side in one process: steps/s on the CPU and on
CUDA (where this machine has it), and that the CUDA run finishes with finite returns. The
check to run when a GPU is lent (docs/performance.md, "--device"); on a machine without CUDA
it prints the CPU row and says so.

    .venv/bin/python benchmarks/device_check.py [--env mario-1-1] [--method novelty-pursuit] [--steps 4000]
"""

from __future__ import annotations

import argparse
import json
import os
import time

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def one_run(env: str, method: str, steps: int, device: str) -> dict:
    import torch

    from novelty_pursuit.config import TrainConfig, with_preset
    from novelty_pursuit.run.driver import train

    config = with_preset(TrainConfig(env=env, method=method, steps=steps, seed=0, device=device,
                                     eval_interval=10**9, eval_episodes=1, final_eval_episodes=2))
    if device.startswith("cuda"):
        torch.cuda.reset_peak_memory_stats()
    start = time.perf_counter()
    result = train(config, progress=False)
    wall = time.perf_counter() - start
    row = {"env": env, "method": method, "device": device, "steps": result.steps, "wall_s": round(wall, 1),
           "steps_per_s": round(result.steps / wall, 1), "final_return": result.evaluations[-1].mean}
    if device.startswith("cuda"):
        row["gpu"] = torch.cuda.get_device_name(0)
        row["peak_gpu_mib"] = round(torch.cuda.max_memory_allocated() / 2**20)
    return row


def main() -> None:
    import torch

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="mario-1-1")
    parser.add_argument("--method", default="novelty-pursuit")
    parser.add_argument("--steps", type=int, default=4000)
    args = parser.parse_args()
    rows = [one_run(args.env, args.method, args.steps, "cpu")]
    print(json.dumps(rows[-1]))
    if not torch.cuda.is_available():
        print(f"no CUDA device here (torch {torch.__version__}): the CPU row only")
        return
    rows.append(one_run(args.env, args.method, args.steps, "cuda"))
    print(json.dumps(rows[-1]))
    print(f"{args.method} on {args.env}, {args.steps} steps: cuda / cpu steps/s = "
          f"{rows[1]['steps_per_s'] / rows[0]['steps_per_s']:.2f}")


if __name__ == "__main__":
    main()
