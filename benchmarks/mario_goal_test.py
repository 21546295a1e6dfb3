"""SuperMarioBros' goal test: Mario in the goal's 16-pixel tile (ours), or within 3 pixels of
it in x and y (the authors' prototype), measured on the emulator's x_pos, y_pos.

    .venv/bin/python benchmarks/mario_goal_test.py [--level 1-1] [--episodes 40] [--seed 0]

Plays ``--episodes`` episodes of uniformly random SIMPLE_MOVEMENT actions (A.3's env: sticky
actions, 4 frames a step, at most 800 steps) and reports (1) how far Mario moves in one agent
step (a box 7 pixels wide is crossed without a step inside it when |dx| > 6); (2) for goals
drawn from the positions the first half of the episodes visited (as the queue draws visited
states), the share of the second half's episodes that pass each goal under each test. The
tests are read at agent steps, as pi_g reads its achieved goal.
"""

from __future__ import annotations

import argparse
import os

import numpy as np

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def positions(level: str, episodes: int, seed: int) -> list[np.ndarray]:
    from novelty_pursuit.envs.mario import MarioEnv

    env = MarioEnv(level)
    rng = np.random.default_rng(seed)
    out = []
    for k in range(episodes):
        _, info = env.reset(seed=seed * 1000 + k)
        xy, done = [(info["x_pos"], info["y_pos"])], False
        while not done:
            _, _, terminated, truncated, info = env.step(int(rng.integers(env.action_space.n)))
            xy.append((info["x_pos"], info["y_pos"]))
            done = terminated or truncated
        out.append(np.array(xy, np.int64))
    env.close()
    return out


TESTS = {
    "same 16-px tile (ours)": lambda p, g: (p // 16 == g // 16).all(-1),
    "|dx|, |dy| <= 3 px (prototype)": lambda p, g: (np.abs(p - g) <= 3).all(-1),
    "|dx|, |dy| <= 8 px": lambda p, g: (np.abs(p - g) <= 8).all(-1),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--level", default="1-1")
    parser.add_argument("--episodes", type=int, default=40)
    parser.add_argument("--goals", type=int, default=200)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    runs = positions(args.level, args.episodes, args.seed)
    steps = np.concatenate([np.abs(np.diff(r, axis=0)) for r in runs])
    moving = steps[steps[:, 0] > 0, 0]
    print(f"SuperMarioBros-{args.level}, {args.episodes} random episodes, {len(steps):,} agent steps")
    print(f"|dx| per agent step while moving: median {np.median(moving):.0f} px, 90th percentile "
          f"{np.percentile(moving, 90):.0f} px; steps with |dx| > 6: {np.mean(steps[:, 0] > 6):.0%} of all, "
          f"{np.mean(moving > 6):.0%} of those that move")
    half = len(runs) // 2
    visited = np.concatenate(runs[:half])
    rng = np.random.default_rng(args.seed)
    goals = visited[rng.integers(len(visited), size=args.goals)]
    later = runs[half:]
    print(f"goals: {args.goals} positions drawn from the first {half} episodes; share of the other "
          f"{len(later)} episodes that pass each goal at some agent step:")
    for name, test in TESTS.items():
        hit = np.mean([[test(r, g).any() for r in later] for g in goals])
        print(f"  {name:32s} {hit:.1%}")


if __name__ == "__main__":
    main()
