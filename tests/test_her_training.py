import json

import pytest

from novelty_pursuit.config import TrainConfig
from novelty_pursuit.run.driver import train
from novelty_pursuit.learners.ddpg import DDPGConfig

pytest.importorskip("gymnasium_robotics")


def _config(seed=0):
    return TrainConfig(env="gym:FetchReach-v4", steps=400, seed=seed,
                     learner=DDPGConfig(n_cycles=1, n_batches=3, n_test_rollouts=1, hidden=32))


def test_same_seed_same_curve_and_the_run_folder_holds_it(tmp_path):
    first = train(_config(), out_dir=tmp_path / "a", progress=False)
    again = train(_config(), out_dir=tmp_path / "b", progress=False)
    other = train(_config(seed=1), progress=False)
    assert [r["env_steps"] for r in first.curve] == [200, 400]  # 1 cycle of 4 envs x 50 steps per epoch
    strip = lambda curve: [{k: v for k, v in r.items() if k != "steps_per_s"} for r in curve]
    assert strip(first.curve) == strip(again.curve)
    assert strip(first.curve) != strip(other.curve)
    saved = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert saved["steps"] == 400 and len(saved["curve"]) == 2
    # every run's layout: the summary, and the final checkpoint in checkpoints/
    assert not (tmp_path / "a" / "result.json").exists() and not (tmp_path / "a" / "final.pt").exists()
    for name in ("config.json", "metrics.csv", "success.png", "checkpoints/final.pt"):
        assert (tmp_path / "a" / name).is_file()


def test_cycles_whose_td3_actor_skipped_every_step_report_no_actor_loss():
    """With TD3's delayed actor and one update a cycle, every other cycle updates no actor:
    the epoch's actor loss averages the cycles that report one."""
    import math

    config = TrainConfig(env="gym:FetchReach-v4", steps=400, seed=0,
                       learner=DDPGConfig(n_cycles=2, n_batches=1, n_test_rollouts=1, hidden=32, twin_critics=True))
    row = train(config, progress=False).curve[0]
    assert math.isfinite(row["actor_loss"]) and math.isfinite(row["critic_loss"])


def test_the_test_success_is_what_each_env_reports_and_else_the_goal_test():
    import numpy as np

    from novelty_pursuit.envs.goal_env import GoalEnvAdapter, GoalSpace
    from novelty_pursuit.run.collect import episode_succeeded

    space = GoalSpace(np.zeros(2), np.ones(2), 0.45)
    near, far = np.array([0.5, 0.5]), np.array([0.9, 0.9])
    assert episode_succeeded({"is_success": 1.0}, far, near, space)  # Fetch's word, whatever the distance
    assert not episode_succeeded({"success": False}, near, near, space)  # the mazes' word
    assert episode_succeeded({}, np.array([0.8, 0.5]), near, space) and not episode_succeeded({}, far, near, space)
    # PointMaze says "success", never "is_success": read as Fetch's alone, every episode failed
    adapter = GoalEnvAdapter("gym:PointMaze_UMaze-v3")
    env = adapter.make()
    obs, _ = env.reset(seed=0)
    obs, reward, *_, info = env.step(np.zeros(2))
    env.close()
    adapter.close()
    assert "success" in info and "is_success" not in info
    assert episode_succeeded(info, obs["achieved_goal"], obs["desired_goal"], space) == (reward == 1.0)
