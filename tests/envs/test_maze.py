import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from minigrid.core.constants import OBJECT_TO_IDX

import novelty_pursuit  # noqa: F401  (registers the gymnasium ids)
from novelty_pursuit.envs import MazeAction, make_env, make_vector_env

A = MazeAction


def step_all(env, actions):
    out = None
    for a in actions:
        out = env.step(a)
    return out


@pytest.mark.parametrize("gym_id", ["NoveltyPursuit/EmptyRoom-v0", "NoveltyPursuit/FourRooms-v0"])
def test_registered_and_passes_check_env(gym_id):
    env = gym.make(gym_id)
    check_env(env.unwrapped, skip_render_check=True)
    assert env.action_space == gym.spaces.Discrete(4)
    obs, _ = env.reset(seed=0)
    assert set(obs) == {"image", "direction", "achieved_goal"}
    assert obs["image"].shape == (7, 7, 3) and obs["image"].dtype == np.uint8


def test_custom_maze_through_gym_make(corridor):
    env = gym.make("NoveltyPursuit/Maze-v0", layout=corridor.removeprefix("maze:"), max_steps=30)
    check_env(env.unwrapped, skip_render_check=True)
    obs, _ = env.reset()
    assert tuple(obs["achieved_goal"]) == (1, 1)


def test_start_facing_east_forward_backward_and_walls():
    env = make_env("empty-room")
    obs, _ = env.reset(seed=0)
    assert tuple(obs["achieved_goal"]) == (1, 1) and obs["direction"] == 0
    obs, *_ = env.step(A.forward)
    assert tuple(obs["achieved_goal"]) == (2, 1)
    obs, *_ = env.step(A.backward)  # backward keeps the facing direction
    assert tuple(obs["achieved_goal"]) == (1, 1) and obs["direction"] == 0
    obs, *_ = env.step(A.backward)  # wall behind: no move
    assert tuple(obs["achieved_goal"]) == (1, 1)
    obs, *_ = env.step(A.turn_left)  # now facing north, into the wall
    assert obs["direction"] == 3
    obs, *_ = env.step(A.forward)
    assert tuple(obs["achieved_goal"]) == (1, 1)
    obs, *_ = env.step(A.backward)  # backward while facing north moves south
    assert tuple(obs["achieved_goal"]) == (1, 2) and obs["direction"] == 3


def test_turning_cycles_through_four_directions():
    env = make_env("empty-room")
    env.reset(seed=0)
    dirs = [env.step(A.turn_right)[0]["direction"] for _ in range(4)]
    assert dirs == [1, 2, 3, 0]
    dirs = [env.step(A.turn_left)[0]["direction"] for _ in range(4)]
    assert dirs == [3, 2, 1, 0]


def test_doors_and_inner_walls_of_four_rooms():
    env = make_env("four-rooms")
    env.reset(seed=0)
    obs = step_all(env, [A.forward] * 12)[0]
    assert tuple(obs["achieved_goal"]) == (8, 1)  # stopped by the wall at x = 9


def test_time_penalty_exit_reward_and_termination():
    env = make_env("empty-room")
    env.reset(seed=0)
    rewards = [env.step(A.forward)[1] for _ in range(16)]  # along the top wall to (17, 1)
    assert rewards == pytest.approx([-1 / 190] * 16)
    env.step(A.turn_right)
    for _ in range(15):
        _, reward, terminated, truncated, _ = env.step(A.forward)
        assert not terminated and not truncated
    obs, reward, terminated, truncated, _ = env.step(A.forward)
    assert tuple(obs["achieved_goal"]) == (17, 17)
    assert terminated and not truncated
    assert reward == pytest.approx(1 - 1 / 190)
    # The shortest episode return: 32 moves + 1 turn.
    assert sum(rewards) + reward - 16 / 190 == pytest.approx(1 - 33 / 190)


def test_step_limit_truncates_with_return_minus_one():
    env = make_env("empty-room")
    env.reset(seed=0)
    total = 0.0
    for t in range(1, 191):
        _, reward, terminated, truncated, _ = env.step(A.turn_left)
        total += reward
        assert not terminated
        assert truncated == (t == 190)
    assert total == pytest.approx(-1.0)


def test_custom_step_limit(corridor):
    env = make_env(corridor, max_steps=7)
    env.reset()
    truncs = [env.step(A.turn_left)[3] for _ in range(7)]
    assert truncs == [False] * 6 + [True]


def test_observation_is_egocentric_view_plus_coordinates():
    env = make_env("empty-room")
    obs, _ = env.reset(seed=0)
    wall, empty, goal = OBJECT_TO_IDX["wall"], OBJECT_TO_IDX["empty"], OBJECT_TO_IDX["goal"]
    # minigrid's view: the agent stands at column 3 of the bottom row (6) and looks "up".
    assert obs["image"][3, 5, 0] == empty  # facing east along the top row: floor ahead
    assert obs["image"][2, 6, 0] == wall  # the top wall is on the agent's left
    obs, *_ = env.step(A.turn_left)
    assert obs["image"][3, 5, 0] == wall  # facing north: the wall is straight ahead
    env.unwrapped.agent_pos, env.unwrapped.agent_dir = (17, 11), 1  # facing south, exit 6 cells ahead
    obs = env.unwrapped.gen_obs()
    assert obs["image"][3, 0, 0] == goal
    assert tuple(obs["achieved_goal"]) == (17, 11)


def test_vector_env_autoresets_and_keeps_final_observation(corridor):
    envs = make_vector_env(corridor, num_envs=2, max_steps=5)
    obs, _ = envs.reset(seed=0)
    for _ in range(4):
        obs, rewards, terminated, truncated, info = envs.step(np.array([A.forward, A.turn_left]))
    assert not truncated.any()
    obs, rewards, terminated, truncated, info = envs.step(np.array([A.forward, A.turn_left]))
    # Env 0 reached the exit at step 5, env 1 hit the 5-step limit; both were reset.
    assert terminated.tolist() == [True, False] and truncated.tolist() == [False, True]
    assert obs["achieved_goal"].tolist() == [[1, 1], [1, 1]]
    assert tuple(info["final_obs"][0]["achieved_goal"]) == (6, 1)
    assert tuple(info["final_obs"][1]["achieved_goal"]) == (1, 1)


@pytest.mark.parametrize("name", ["empty-room", "four-rooms"])
def test_memoised_view_equals_minigrids_own_for_every_state(name):
    from novelty_pursuit.envs import make_env, resolve_maze

    env = make_env(name)
    env.reset(seed=0)
    layout, _ = resolve_maze(name)
    for x, y in layout.reachable_cells():
        for direction in range(4):
            env.agent_pos, env.agent_dir = (x, y), direction
            for _ in range(2):  # first computed, then from the cache
                grid, vis_mask = env.gen_obs_grid()
                np.testing.assert_array_equal(env.gen_obs()["image"], grid.encode(vis_mask))


@pytest.mark.parametrize("name", ["empty-room", "four-rooms"])
def test_moves_agree_with_minigrids_grid_in_every_state(name):
    """``step`` looks walls up in the layout; minigrid's grid must agree for every move."""
    from novelty_pursuit.envs import resolve_maze

    env = make_env(name)
    env.reset(seed=0)
    layout, _ = resolve_maze(name)
    vectors = [(1, 0), (0, 1), (-1, 0), (0, -1)]
    for x, y in layout.reachable_cells():
        for direction in range(4):
            for action, sign in ((A.forward, 1), (A.backward, -1)):
                target = (x + sign * vectors[direction][0], y + sign * vectors[direction][1])
                cell = env.grid.get(*target)
                expected = target if cell is None or cell.can_overlap() else (x, y)
                env.agent_pos, env.agent_dir, env.step_count = (x, y), direction, 0
                obs, *_ = env.step(action)
                assert tuple(obs["achieved_goal"]) == expected, ((x, y), direction, action)
                assert obs["direction"] == direction
