import json

import pytest

from novelty_pursuit.her_training import HERConfig, train_her
from novelty_pursuit.learners.ddpg import DDPGConfig

pytest.importorskip("gymnasium_robotics")


def _config(seed=0):
    return HERConfig(env="gym:FetchReach-v4", steps=400, seed=seed,
                     ddpg=DDPGConfig(n_cycles=1, n_batches=3, n_test_rollouts=1, hidden=32))


def test_same_seed_same_curve_and_the_run_folder_holds_it(tmp_path):
    first = train_her(_config(), out_dir=tmp_path / "a", progress=False)
    again = train_her(_config(), out_dir=tmp_path / "b", progress=False)
    other = train_her(_config(seed=1), progress=False)
    assert [r["env_steps"] for r in first.curve] == [200, 400]  # 1 cycle of 4 envs x 50 steps per epoch
    strip = lambda curve: [{k: v for k, v in r.items() if k != "steps_per_s"} for r in curve]
    assert strip(first.curve) == strip(again.curve)
    assert strip(first.curve) != strip(other.curve)
    saved = json.loads((tmp_path / "a" / "result.json").read_text())
    assert saved["steps"] == 400 and len(saved["curve"]) == 2
    for name in ("config.json", "metrics.csv", "success.png", "final.pt"):
        assert (tmp_path / "a" / name).is_file()


def test_cycles_whose_td3_actor_skipped_every_step_report_no_actor_loss():
    """With TD3's delayed actor and one update a cycle, every other cycle updates no actor:
    the epoch's actor loss averages the cycles that report one."""
    import math

    config = HERConfig(env="gym:FetchReach-v4", steps=400, seed=0,
                       ddpg=DDPGConfig(n_cycles=2, n_batches=1, n_test_rollouts=1, hidden=32, twin_critics=True))
    row = train_her(config, progress=False).curve[0]
    assert math.isfinite(row["actor_loss"]) and math.isfinite(row["critic_loss"])
