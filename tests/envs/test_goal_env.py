import numpy as np
import pytest

from novelty_pursuit.envs.goal_env import FETCH_GOAL_BOUNDS, GoalEnvAdapter, make_goal_env
from novelty_pursuit.errors import NoveltyPursuitError

pytest.importorskip("gymnasium_robotics")


@pytest.fixture(scope="module")
def fetch():
    adapter = GoalEnvAdapter("gym:FetchReach-v4")
    yield adapter
    adapter.close()


def test_fetch_reach_adapter_states_the_goal_space_of_the_gripper(fetch):
    assert (fetch.obs_dim, fetch.goal_dim, fetch.action_dim, fetch.horizon, fetch.max_u) == (10, 3, 4, 50, 1.0)
    assert fetch.goal_space.threshold == 0.05  # FetchReach's distance_threshold, the paper's epsilon
    np.testing.assert_array_equal(fetch.goal_space.low, FETCH_GOAL_BOUNDS[0])  # A.3's table box
    env = fetch.make()
    obs, _ = env.reset(seed=0)
    assert fetch.goal_space.contains(obs["achieved_goal"][None])[0]  # the gripper starts above the table
    env.close()


def test_the_adapters_goal_reward_is_the_envs_own_on_real_steps(fetch):
    env = fetch.make()
    obs, _ = env.reset(seed=1)
    for _ in range(5):
        obs, reward, *_ = env.step(env.action_space.sample())
        assert fetch.compute_reward(obs["achieved_goal"][None], obs["desired_goal"][None])[0] == reward
    # relabelled with the state's own achieved goal, it is a success
    assert fetch.compute_reward(obs["achieved_goal"][None], obs["achieved_goal"][None])[0] == 0.0
    env.close()


def test_queue_keys_are_voxels_of_the_bin_size(fetch):
    low = fetch.goal_space.low
    goals = np.array([low + 0.001, low + 0.049, low + [0.051, 0.0, 0.0]])
    keys = fetch.goal_space.key(goals)
    assert keys[0].tolist() == keys[1].tolist() == [0, 0, 0] and keys[2].tolist() == [1, 0, 0]
    assert fetch.goal_space.bins == (10, 12, 4)


@pytest.mark.parametrize("env, message", [("gym:NoSuchEnv-v0", "unknown gymnasium environment"),
                                          ("gym:CartPole-v1", "achieved_goal")])
def test_envs_that_are_not_goal_envs_are_refused_in_one_line(env, message):
    with pytest.raises(NoveltyPursuitError, match=message) as err:
        GoalEnvAdapter(env)
    assert "\n" not in str(err.value)


def test_make_goal_env_accepts_ids_with_and_without_the_prefix():
    for name in ("gym:FetchReach-v4", "FetchReach-v4"):
        env = make_goal_env(name)
        assert env.spec.id == "FetchReach-v4"
        env.close()


def test_an_unbounded_goal_other_than_fetch_reachs_gets_the_range_random_episodes_reach():
    push = GoalEnvAdapter("gym:FetchPush-v4")  # the object on the table, below A.3's box
    env = push.make()
    obs, _ = env.reset(seed=3)
    assert push.goal_space.contains(obs["achieved_goal"][None])[0]
    assert push.goal_space.low[2] < 0.42 < push.goal_space.high[2]
    again = GoalEnvAdapter("gym:FetchPush-v4")  # seeded: the same bounds every time
    np.testing.assert_array_equal(push.goal_space.low, again.goal_space.low)
    for a in (push, again):
        a.close()
    env.close()
