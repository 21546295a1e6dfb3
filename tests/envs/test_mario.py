"""SuperMarioBros through our adapter: real levels on the real emulator, briefly."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("gym_super_mario_bros")

from novelty_pursuit.envs.mario import SIMPLE_MOVEMENT, MarioEnv, mario_reward  # noqa: E402

RIGHT, NOOP = SIMPLE_MOVEMENT.index(("right",)), SIMPLE_MOVEMENT.index(("NOOP",))


def test_passes_gymnasiums_checker_and_each_name_makes_its_level():
    from gymnasium.utils.env_checker import check_env

    env = MarioEnv("1-1")
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    assert obs.shape == (84, 84, 4) and obs.dtype == np.uint8 and env.action_space.n == 7
    np.testing.assert_array_equal(info["achieved_goal"], [info["x_pos"], info["y_pos"]])
    for level in ("1-2", "1-3"):
        made = gym.make(f"NoveltyPursuit/SuperMarioBros-{level}-v0")
        _, info = made.reset(seed=0)
        assert (info["world"], info["stage"]) == (1, int(level[-1]))
        made.close()


def run(env, actions, seed=0):
    """The steps of one episode under ``actions`` (fewer where it ends first)."""
    env.reset(seed=seed)
    steps = []
    for action in actions:
        steps.append(env.step(action))
        if steps[-1][2] or steps[-1][3]:
            break
    return steps


def test_same_seed_same_play_and_sticky_actions_repeat_the_last_buttons():
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 7, 60)
    env = MarioEnv("1-1")
    first = [(s[1], s[4]["x_pos"]) for s in run(env, actions, seed=3)]
    assert first == [(s[1], s[4]["x_pos"]) for s in run(env, actions, seed=3)]
    # with every frame sticky the buttons never change from the reset's no-op: Mario stays put
    stuck = MarioEnv("1-1", sticky_prob=1.0)
    assert {s[4]["x_pos"] for s in run(stuck, [RIGHT] * 20)} == {40}  # the start
    free = MarioEnv("1-1", sticky_prob=0.0)
    xs = [s[4]["x_pos"] for s in run(free, [RIGHT] * 20)]
    assert xs[-1] > xs[0] + 50


def test_recorded_transitions_progress_death_and_time_out():
    env = MarioEnv("1-1", sticky_prob=0.0, noop_max=0)
    steps = run(env, [RIGHT] * 200)
    assert all(s[1] == 1.0 and s[4]["frame_reward"] > 0 for s in steps[5:20])  # moving right pays
    ends = [i for i, s in enumerate(steps) if s[2]]
    assert ends, "running right into the first goomba ends the episode"
    death = steps[ends[0]]
    assert death[1] == -1.0 and death[4]["frame_reward"] < 0 and not death[3] and not death[4]["flag_get"]
    # raw rewards are the emulator's sums: the same play, unclipped
    raw = run(MarioEnv("1-1", sticky_prob=0.0, noop_max=0, reward="raw"), [RIGHT] * (ends[0] + 1))
    assert [s[1] for s in raw] == [s[4]["frame_reward"] for s in steps[: ends[0] + 1]]
    # standing still until the step limit: truncated, not terminated
    idle = run(MarioEnv("1-1", max_steps=30), [NOOP] * 30)
    assert idle[-1][3] and not idle[-1][2] and not any(s[3] for s in idle[:-1])
    assert min(s[1] for s in idle) == -1.0  # the clock's ticks cost, clipped to -1


def test_reward_reading_of_a3():
    assert mario_reward(7.0, False) == 1.0 and mario_reward(-23.0, False) == -1.0 and mario_reward(0.0, False) == 0.0
    assert mario_reward(3.0, True) == 50.0  # the flag's 50 in place of the clipped reward
    assert mario_reward(7.0, False, "raw") == 7.0
    with pytest.raises(ValueError):
        mario_reward(1.0, False, "log")


def test_an_unknown_level_and_a_mario_level_for_training_are_one_line_errors(capsys, tmp_path):
    from novelty_pursuit.cli import main

    assert main(["explore", "--env", "mario-1-4", "--steps", "10"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown environment 'mario-1-4'" in err and "mario-1-3" in err
    assert main(["train", "--env", "mario-1-1", "--steps", "10", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "not built yet" in err and not (tmp_path / "t").exists()
    with pytest.raises(ValueError, match="unknown level"):
        MarioEnv("1-4")
