"""DDPG + HER on gymnasium-robotics' FetchReach-v4: ours (``novelty_pursuit.run.her_training``,
baselines' HER settings, A.5) beside Stable-Baselines3's DDPG + ``HerReplayBuffer`` configured
as close to the same as SB3 allows, for the same seeds and steps, on this machine.

Both: 4 envs, 3 x 256 MLPs, batch 256, buffer 10^6, gamma 0.98, Polyak 0.95 (SB3's tau 0.05),
HER "future" with k = 4, 40 updates per 200 environment steps, Gaussian action noise 0.2, and
every 2,000 steps a test of 40 deterministic episodes. What SB3 cannot match: one learning
rate for actor and critic (1e-3), no random actions, no input normalisation, no target
clipping, no action penalty, and updates from the first 200 transitions on.

    .venv/bin/python benchmarks/her_fetch_reach.py --seeds 3 --steps 10000

prints test success against steps per seed and method, then steps/s (tests included) and the
ratio ours / SB3 measured in the same run. Needs the bench extra (``pip install -e .[bench,fetch]``).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import torch

TEST_EVERY = 2000
TEST_EPISODES = 40


def ours(seed: int, steps: int) -> tuple[list[tuple[int, float]], float]:
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.run.driver import train

    start = time.perf_counter()
    result = train(TrainConfig(env="gym:FetchReach-v4", steps=steps, seed=seed), progress=False)
    wall = time.perf_counter() - start
    return [(row["env_steps"], row["test_success"]) for row in result.curve], steps / wall


def sb3(seed: int, steps: int) -> tuple[list[tuple[int, float]], float]:
    import gymnasium as gym
    import gymnasium_robotics
    from stable_baselines3 import DDPG, HerReplayBuffer
    from stable_baselines3.common.callbacks import BaseCallback
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.noise import NormalActionNoise

    gym.register_envs(gymnasium_robotics)
    envs = make_vec_env("FetchReach-v4", n_envs=4, seed=seed)
    tests = make_vec_env("FetchReach-v4", n_envs=4, seed=seed + 1_000_000)
    curve: list[tuple[int, float]] = []

    class Test(BaseCallback):
        def _on_step(self) -> bool:
            if self.num_timesteps % TEST_EVERY == 0:
                successes = []
                for _ in range(TEST_EPISODES // 4):
                    obs, done = tests.reset(), np.zeros(4, bool)
                    while not done.all():
                        action, _ = self.model.predict(obs, deterministic=True)
                        obs, _, dones, infos = tests.step(action)
                        for i in np.nonzero(dones & ~done)[0]:
                            successes.append(float(infos[i].get("is_success", 0.0)))
                        done |= dones
                curve.append((self.num_timesteps, float(np.mean(successes))))
            return True

    model = DDPG("MultiInputPolicy", envs, learning_rate=1e-3, buffer_size=10**6, batch_size=256, tau=0.05,
                 gamma=0.98, train_freq=50, gradient_steps=40, learning_starts=200,
                 action_noise=NormalActionNoise(np.zeros(4), 0.2 * np.ones(4)),
                 replay_buffer_class=HerReplayBuffer,
                 replay_buffer_kwargs={"n_sampled_goal": 4, "goal_selection_strategy": "future"},
                 policy_kwargs={"net_arch": [256, 256, 256]}, seed=seed, device="cpu")
    start = time.perf_counter()
    model.learn(total_timesteps=steps, callback=Test())
    wall = time.perf_counter() - start
    envs.close()
    tests.close()
    return curve, steps / wall


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seeds", type=int, default=3)
    parser.add_argument("--steps", type=int, default=10_000)
    parser.add_argument("--only", choices=("ours", "sb3"), default=None, help="run one side only")
    args = parser.parse_args()
    torch.set_num_threads(1)
    speeds: dict[str, list[float]] = {"ours": [], "sb3": []}
    reached: dict[str, int] = {"ours": 0, "sb3": 0}
    for seed in range(args.seeds):
        for name, run in (("ours", ours), ("sb3", sb3)):  # interleaved: both see the same machine load
            if args.only and name != args.only:
                continue
            curve, speed = run(seed, args.steps)
            speeds[name].append(speed)
            reached[name] += any(s >= 0.95 for _, s in curve)
            first = next((t for t, s in curve if s >= 0.95), None)
            print(f"{name:4s} seed {seed}: " + "  ".join(f"{t}:{s:.2f}" for t, s in curve)
                  + f"  | >= 0.95 at {first if first else 'never'}; {speed:.0f} steps/s", flush=True)
    for name, values in speeds.items():
        if values:
            print(f"{name}: {reached[name]}/{len(values)} seeds reach 0.95 within {args.steps} steps; "
                  f"{np.mean(values):.0f} steps/s (tests included)")
    if speeds["ours"] and speeds["sb3"]:
        print(f"steps/s ratio ours / SB3: {np.mean(speeds['ours']) / np.mean(speeds['sb3']):.2f}")


if __name__ == "__main__":
    main()
