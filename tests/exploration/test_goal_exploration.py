import json

import numpy as np
import pytest

pytest.importorskip("gymnasium_robotics")

from novelty_pursuit.learners.ddpg import DDPGConfig  # noqa: E402
from novelty_pursuit.config import ExploreConfig  # noqa: E402
from novelty_pursuit.run.driver import explore  # noqa: E402


def _config(method="novelty-pursuit", seed=0):
    return ExploreConfig(env="gym:FetchReach-v4", method=method, steps=1200, seed=seed,
                             learner=DDPGConfig(n_batches=2, hidden=32))


def test_same_seed_same_visits_and_queue_goals_lie_in_the_goal_space():
    first = explore(_config(), progress=False)
    again = explore(_config(), progress=False)
    np.testing.assert_array_equal(first.visits, again.visits)
    assert first.visits.sum() == 1200 and first.visits.shape == (10, 12, 4)
    bounds = first.summary()["goal_space"]  # the histogram's fixed bounds, in the JSON beside the bin size
    assert bounds["low"] == pytest.approx([1.0, 0.45, 0.45]) and bounds["high"] == pytest.approx([1.5, 1.05, 0.65])
    assert first.goal_attempts > 0  # goals from the queue once it held the first episodes' states
    low, high = np.array([1.0, 0.45, 0.45]), np.array([1.5, 1.05, 0.65])  # A.3's table box
    assert np.all((first.queue_goals >= low) & (first.queue_goals <= high))
    # one entry per voxel: no two queued goals share one
    keys = {tuple(np.floor((g - low) / 0.05).astype(int)) for g in first.queue_goals}
    assert len(keys) == len(first.queue_goals)


def test_random_pursues_no_goal_and_the_folder_holds_the_visits(tmp_path):
    result = explore(_config("random"), out_dir=tmp_path / "r", progress=False)
    assert result.goal_attempts == 0 and result.visits.sum() == 1200
    rows = (tmp_path / "r" / "visits.csv").read_text().splitlines()
    assert rows[0] == "x,y,z,visits" and sum(int(r.split(",")[-1]) for r in rows[1:]) == 1200
    assert (tmp_path / "r" / "visits.png").stat().st_size > 0


def test_the_default_budget_is_episodes_of_the_envs_horizon_and_is_recorded(tmp_path, monkeypatch):
    import json

    import novelty_pursuit.config as config

    assert ExploreConfig(env="gym:FetchReach-v4").resolved(horizon=50).steps == config.GOAL_EXPLORE_EPISODES * 50 == 50_000
    assert ExploreConfig(env="gym:FetchReach-v4", steps=300).resolved(horizon=50).steps == 300
    monkeypatch.setattr(config, "GOAL_EXPLORE_EPISODES", 4)  # a short default: 2 cycles of 2 envs
    result = explore(ExploreConfig(env="gym:FetchReach-v4", method="random"), out_dir=tmp_path / "d", progress=False)
    assert result.visits.sum() == 4 * 50  # FetchReach's horizon
    assert json.loads((tmp_path / "d" / "config.json").read_text())["steps"] == 200  # the budget that ran


def test_table1_on_a_goal_env_runs_explore_s_methods_over_voxels_and_reuses_them(tmp_path):
    """``reproduce table1`` takes every env the registry holds: on a goal env its rows are
    random and novelty-pursuit, over the goal space's voxels, with no gap closed (no set of
    reachable voxels) and no Figure 7 (no map); finished runs are reused."""
    from novelty_pursuit.grids.reproduce import format_table1, reproduce_table1

    out = tmp_path / "t1"
    rows = reproduce_table1(out, seeds=1, steps=200, workers=1, env="gym:FetchReach-v4", progress=False)
    assert [r["method"] for r in rows] == ["random", "novelty-pursuit"]
    assert all(r["visit_unit"] == "voxels" and r["visited_cells"] > 0 for r in rows)
    assert not (out / "figure7.png").exists() and "no gap closed" in format_table1(rows)
    result = out / "runs" / "random" / "seed-0" / "summary.json"
    assert json.loads(result.read_text())["steps"] == 200
    stamp = result.stat().st_mtime_ns
    again = reproduce_table1(out, seeds=1, steps=200, workers=1, env="gym:FetchReach-v4", progress=False)
    assert [r["entropy_mean"] for r in again] == [r["entropy_mean"] for r in rows]  # (gap closed: nan)
    assert result.stat().st_mtime_ns == stamp
