import numpy as np
import pytest

from novelty_pursuit.envs.goal_env import FETCH_GOAL_BOUNDS, GoalEnvAdapter, make_goal_env, read_goal_reward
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


@pytest.mark.parametrize("env, threshold, reward_range", [
    ("gym:FetchReach-v4", 0.05, (-1.0, 0.0)),  # pays -(d > 0.05)
    ("fetch-reach-spheres", 0.05, (-1.0, 0.0)),  # FetchReach's goal reward, for pi_g's goals
    ("gym:PointMaze_UMaze-v3", 0.45, (0.0, 1.0)),  # pays (d <= 0.45): nine times Fetch's, and positive
    ("gym:AntMaze_UMaze-v5", 0.45, (0.0, 1.0)),
])
def test_the_success_threshold_and_reward_range_are_read_from_the_envs_own_reward(env, threshold, reward_range):
    adapter = GoalEnvAdapter(env)
    try:
        assert adapter.goal_space.threshold == pytest.approx(threshold, abs=1e-9)
        assert adapter.reward_range == reward_range
        if env.startswith("gym:"):  # a goal env's step reward is its goal reward for the desired goal
            assert adapter.task_reward_range == reward_range
        # the test that ends pi_g's pursuit is the one its reward pays for, on either side of it
        centre = (adapter.goal_space.low + adapter.goal_space.high) / 2
        step = np.zeros_like(centre)
        step[0] = 1.0
        inside, outside = centre + 0.999 * threshold * step, centre + 1.001 * threshold * step
        paid = adapter.compute_reward(np.stack([inside, outside]), np.stack([centre, centre]))
        assert paid.tolist() == [reward_range[1], reward_range[0]]
    finally:
        adapter.close()


def sparse(eps, success=0.0, failure=-1.0, norm=2):
    return lambda a, g, info: np.where(np.linalg.norm(a - g, ord=norm, axis=-1) <= eps, success, failure)


LOW, HIGH = np.zeros(3), np.ones(3)


def test_a_hand_built_sparse_reward_gives_its_threshold_and_range_and_a_declared_one_must_agree():
    threshold, reward_range = read_goal_reward(sparse(0.3, 1.0, 0.0), LOW, HIGH)
    assert threshold == pytest.approx(0.3, abs=1e-12) and reward_range == (0.0, 1.0)
    assert read_goal_reward(sparse(0.3), LOW, HIGH, declared=0.3)[0] == 0.3  # the declared bits, when they agree
    with pytest.raises(NoveltyPursuitError, match="names distance_threshold 0.05, but its compute_reward pays "
                                                  "success within 0.3") as err:
        read_goal_reward(sparse(0.3), LOW, HIGH, declared=0.05)
    assert "\n" not in str(err.value)


def test_a_dense_reward_takes_the_declared_threshold_and_without_one_is_refused_in_one_line():
    def dense(a, g, info):
        return -np.linalg.norm(a - g, axis=-1)

    threshold, (lo, hi) = read_goal_reward(dense, LOW, HIGH, declared=0.05)
    assert threshold == 0.05 and hi == 0.0 and lo == pytest.approx(-np.sqrt(3))  # two opposite corners
    with pytest.raises(NoveltyPursuitError, match="dense reward.*reward_type") as err:
        read_goal_reward(dense, LOW, HIGH, env="gym:Dense-v0")
    assert "\n" not in str(err.value)


@pytest.mark.parametrize("reward, message", [
    (lambda a, g, info: np.zeros(len(a)), "at every distance"),
    (sparse(0.3, norm=np.inf), "by direction"),  # a box, not a ball: no Euclidean threshold
    (lambda a, g, info: np.where(np.abs(np.linalg.norm(a - g, axis=-1) - 0.5) < 0.1, 0.0, -1.0), "elsewhere"),
    (lambda a, g, info: np.zeros(1), "not vectorised"),
])
def test_rewards_that_no_distance_threshold_describes_are_refused_in_one_line(reward, message):
    with pytest.raises(NoveltyPursuitError, match=message) as err:
        read_goal_reward(reward, LOW, HIGH)
    assert "\n" not in str(err.value)
