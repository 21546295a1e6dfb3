"""benchmarks/peers.py: Stable-Baselines3's PPO trained as a user's ``learn()`` trains it, its
evaluations (greedy and sampled) on a generator of their own."""


import pytest
import torch

pytest.importorskip("stable_baselines3")


def test_the_evaluation_schedule_does_not_change_what_ppo_learns(tmp_path, benchmark_module):
    """A run that evaluates every 1,000 steps ends with the policy a plain ``learn()`` of its
    seed gives (evaluations draw from no generator training reads); each evaluation is
    recorded sampled and greedy."""
    import gymnasium as gym
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env

    from novelty_pursuit.envs import make_env
    from novelty_pursuit.run_dir import read_metrics

    peers = benchmark_module("peers")
    for interval in (1000,):
        out = tmp_path / f"every-{interval}"
        summary = peers.run_one("ppo", "empty-room", 0, 8192, interval, str(out))
        assert {"final_return_sampled", "final_return_greedy"} <= set(summary)
        rows = read_metrics(out / "metrics.csv")
        for phase in ("eval", "eval-greedy"):
            steps = {r["step"] for r in rows if r["phase"] == phase}
            assert len(steps) == -(-8192 // interval) + 1  # the periodic ones and the final one
    plain = PPO("MlpPolicy", make_vec_env(lambda: gym.wrappers.FlattenObservation(make_env("empty-room")), n_envs=4,
                                          seed=0), gamma=0.95, seed=0, verbose=0, device="cpu")
    plain.learn(total_timesteps=8192)
    for interval in (1000,):
        trained = PPO.load(tmp_path / f"every-{interval}" / "model.zip", device="cpu").policy.state_dict()
        assert all(torch.equal(trained[k], v) for k, v in plain.policy.state_dict().items())
