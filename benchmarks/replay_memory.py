"""What pi_e's replay holds in memory once full, with pi_g's rollouts copied into it (0.4.0)
and borrowed from pi_g's replay (``TrajectoryReplay.borrow``): Mario's rollouts (8 envs x 20
steps of 84 x 84 x 4 stacks, stored as single frames), the turns alternating as in a run, both
rings filled twice over. Each way runs in its own process; prints the resident memory that
pi_g's and pi_e's replays add (VmRSS after filling, less before).

    .venv/bin/python benchmarks/replay_memory.py [--env mario-1-1] [--buffer-size 50000]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def rss_mib() -> float:
    with open("/proc/self/status") as f:
        return next(int(line.split()[1]) for line in f if line.startswith("VmRSS:")) / 1024


def fill(env: str, buffer_size: int, borrow: bool) -> dict:
    import numpy as np

    from novelty_pursuit.learners.buffers import FrameStackReplay, TrajectoryReplay
    from novelty_pursuit.run.collect import RolloutCollector
    from novelty_pursuit.config import TrainConfig, with_preset
    from novelty_pursuit.envs import resolve_task

    config = with_preset(TrainConfig(env=env, method="novelty-pursuit"))
    task = resolve_task(env)
    envs = task.make_vector_env(config.acer.num_envs)
    collector = RolloutCollector(envs, config.acer.rollout_length, seed=0)
    rng = np.random.default_rng(0)
    n_actions = int(envs.single_action_space.n)
    probs = np.full((config.acer.num_envs, n_actions), 1 / n_actions, np.float32)
    rollouts = [collector.collect(lambda obs: (rng.integers(0, n_actions, len(probs)), probs))[0] for _ in range(2)]
    envs.close()
    kind = FrameStackReplay if task.frame_stack else TrajectoryReplay
    before = rss_mib()
    pi_g, pi_e = kind(buffer_size, rollouts[0]), kind(buffer_size, rollouts[0])
    for turn in range(4 * pi_e.capacity):
        rollout = dict(rollouts[turn % 2], actions=rng.integers(0, n_actions, rollouts[0]["actions"].shape))
        if turn % 2 == 0:  # pi_g's turn: its replay stores it, pi_e's takes it in
            pi_g.add(rollout)
            pi_e.borrow(pi_g) if borrow else pi_e.add(rollout)
        else:
            pi_e.add(rollout)
    pi_e.sample(rng)
    return {"env": env, "pi_e_takes_pi_g_rollouts": "borrowed" if borrow else "copied",
            "rollouts_per_ring": pi_e.capacity, "replays_rss_mib": round(rss_mib() - before, 1)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="mario-1-1")
    parser.add_argument("--buffer-size", type=int, default=50_000, help="transitions per replay (Table 3: 50,000)")
    parser.add_argument("--one", choices=("copied", "borrowed"), help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        print(json.dumps(fill(args.env, args.buffer_size, args.one == "borrowed")))
        return
    rows = []
    for way in ("copied", "borrowed"):
        out = subprocess.run([sys.executable, __file__, "--env", args.env, "--buffer-size", str(args.buffer_size),
                              "--one", way], check=True, capture_output=True, text=True).stdout
        rows.append(json.loads(out.strip().splitlines()[-1]))
        print(json.dumps(rows[-1]))
    copied, borrowed = (r["replays_rss_mib"] for r in rows)
    print(f"pi_g's and pi_e's replays, full: {copied:.0f} MiB with copies, {borrowed:.0f} MiB borrowing "
          f"({borrowed / copied:.2f}x)")


if __name__ == "__main__":
    main()
