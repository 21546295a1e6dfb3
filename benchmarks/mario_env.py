"""SuperMarioBros through ``envs/mario.py``: agent steps/s of one env (4 emulator frames a step)
and the returns, lengths and farthest x_pos of uniformly random episodes under A.3's reward
reading (clip), Section 5's (score) and the emulator's raw summed reward, all of the same
episodes (docs/mario.md).

    .venv/bin/python benchmarks/mario_env.py --level 1-1 --steps 2000 --seed 0

Needs the mario extra (``setup.sh`` installs it).
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--level", default="1-1")
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from novelty_pursuit.envs.mario import MarioEnv, mario_reward

    env = MarioEnv(args.level)
    rng = np.random.default_rng(args.seed)
    env.reset(seed=args.seed)
    episodes, ret, raw, score, length, farthest = [], 0.0, 0.0, 0.0, 0, 0
    start = time.perf_counter()
    for _ in range(args.steps):
        _, reward, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
        ret, raw, length, farthest = ret + reward, raw + info["frame_reward"], length + 1, max(farthest, info["x_pos"])
        score += mario_reward(info["frame_reward"], info["flag_get"], "score", score_gain=info["score_gain"],
                              died=terminated and not info["flag_get"])
        if terminated or truncated:
            end = "flag" if info["flag_get"] else "death" if terminated else "time-out"
            episodes.append((ret, score, raw, length, farthest, end))
            ret, raw, score, length, farthest = 0.0, 0.0, 0.0, 0, 0
            env.reset()
    wall = time.perf_counter() - start
    print(f"mario-{args.level}: {args.steps / wall:.0f} agent steps/s ({4 * args.steps / wall:.0f} emulator frames/s), "
          f"one env, random actions, seed {args.seed}")
    print("| episode | return (clip, A.3) | return (score, Section 5) | raw emulator return | length | farthest x_pos "
          "| end |")
    print("|---|---|---|---|---|---|---|")
    for i, (r, c, w, n, x, end) in enumerate(episodes):
        print(f"| {i} | {r:+.0f} | {c:+.0f} | {w:+.0f} | {n} | {x} | {end} |")


if __name__ == "__main__":
    main()
