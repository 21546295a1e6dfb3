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
    env = MarioEnv("1-1", sticky_prob=0.0, noop_max=0, reward="clip")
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
    idle = run(MarioEnv("1-1", max_steps=30, reward="clip"), [NOOP] * 30)
    assert idle[-1][3] and not idle[-1][2] and not any(s[3] for s in idle[:-1])
    assert min(s[1] for s in idle) == -1.0  # the clock's ticks cost, clipped to -1


def test_recorded_transitions_under_the_score_reading_a_coin_a_death_and_the_clock():
    jump = SIMPLE_MOVEMENT.index(("A",))
    env = MarioEnv("1-1", sticky_prob=0.0, noop_max=0, reward="score")
    env.reset(seed=0)
    steps, x = [], 0
    for _ in range(40):  # run right, jump under the first question block: its coin is worth 200
        steps.append(env.step(RIGHT if x < 232 else jump))
        x = steps[-1][4]["x_pos"]
    coin = [s for s in steps if s[4]["score_gain"] > 0]
    assert len(coin) == 1 and coin[0][4]["score_gain"] == 200 and coin[0][1] == 1.0 and coin[0][4]["coins"] == 1
    # every other step pays nothing, though it moved right (the clip reading pays those +1)
    assert all(s[1] == 0.0 for s in steps if s[4]["score_gain"] == 0) and steps[10][4]["frame_reward"] > 0
    death = run(MarioEnv("1-1", sticky_prob=0.0, noop_max=0, reward="score"), [RIGHT] * 200)
    assert death[-1][2] and death[-1][1] == -1.0 and not death[-1][4]["flag_get"]  # the goomba
    assert all(s[1] == 0.0 for s in death[:-1])
    idle = run(MarioEnv("1-1", max_steps=30, reward="score"), [NOOP] * 30)
    assert [s[1] for s in idle] == [0.0] * 30  # the clock's ticks cost nothing here


def test_reward_reading_of_a3():
    assert mario_reward(7.0, False, "clip") == 1.0 and mario_reward(-23.0, False, "clip") == -1.0
    assert mario_reward(0.0, False, "clip") == 0.0
    assert mario_reward(3.0, True, "clip") == 50.0  # the flag's 50 in place of the clipped reward
    assert mario_reward(7.0, False, "raw") == 7.0
    # Section 5's reading: the game score's rises, -1 on death, clipped into [-1, +1]; 50 for the flag
    assert mario_reward(7.0, False, "score", score_gain=0) == 0.0
    assert mario_reward(-23.0, False, "score", score_gain=1000) == 1.0
    assert mario_reward(-23.0, False, "score", score_gain=0, died=True) == -1.0
    assert mario_reward(-23.0, False, "score", score_gain=100, died=True) == 0.0
    assert mario_reward(3.0, True, "score", score_gain=5000) == 50.0
    with pytest.raises(ValueError):
        mario_reward(1.0, False, "log")


def test_section_5s_score_is_the_default_reading():
    from novelty_pursuit.config import TrainConfig

    assert MarioEnv("1-1").reward_mode == "score" and TrainConfig(env="mario-1-1").mario_reward == "score"
    saved = TrainConfig(env="mario-1-3", method="vanilla", mario_reward="clip").to_dict()
    assert TrainConfig.from_dict(saved).mario_reward == "clip"  # a run keeps the reading it ran with


def test_an_unknown_level_and_maze_only_options_are_one_line_errors(capsys, tmp_path):
    from novelty_pursuit.cli import main

    assert main(["explore", "--env", "mario-1-4", "--steps", "10"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown environment 'mario-1-4'" in err and "mario-1-3" in err
    for args, words in ((["--method", "novelty-pursuit-planning-oracle"], "has no map"),
                        (["--rnd-inputs", "image+position"], "7x7 view")):
        assert main(["explore", "--env", "mario-1-1", "--steps", "10", "--out", str(tmp_path / "e"), *args]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and words in err and not (tmp_path / "e").exists()
    # a Mario option on a maze
    assert main(["train", "--env", "four-rooms", "--mario-reward", "clip", "--out", str(tmp_path / "t")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "--mario-reward" in err and not (tmp_path / "t").exists()
    with pytest.raises(ValueError, match="unknown level"):
        MarioEnv("1-4")


def test_the_agents_observation_holds_marios_tile_as_achieved_goal():
    from gymnasium.utils.env_checker import check_env

    from novelty_pursuit.envs.mario import GRID, TILE, MarioAgentEnv, mario_cell

    env = MarioAgentEnv("1-1", max_steps=60)
    check_env(env, skip_render_check=True)
    obs, info = env.reset(seed=0)
    cells = [obs["achieved_goal"]]
    for _ in range(40):
        obs, _, terminated, truncated, info = env.step(RIGHT)
        assert obs["image"].shape == (84, 84, 4)
        np.testing.assert_array_equal(obs["achieved_goal"], [info["x_pos"] // TILE, info["y_pos"] // TILE])
        cells.append(obs["achieved_goal"])
        if terminated or truncated:
            break
    assert cells[-1][0] > cells[0][0]  # running right moves the achieved goal right
    np.testing.assert_array_equal(mario_cell(5000, 300), [GRID[0] - 1, GRID[1] - 1])  # clipped into the grid
    env.close()


def test_training_on_mario_takes_table_3s_column_unless_told_otherwise(tmp_path):
    import json

    from novelty_pursuit.cli import main

    out = tmp_path / "t"
    assert main(["train", "--env", "mario-1-2", "--method", "bonus", "--steps", "80", "--hyperparams", "num_envs=2",
                 "--max-episode-steps", "30", "--eval-episodes", "1", "--final-eval-episodes", "1",
                 "--out", str(out), "--no-progress"]) == 0
    config = json.loads((out / "config.json").read_text())
    assert config["learner"]["num_envs"] == 2  # given: kept
    assert (config["learner"]["learning_rate"], config["learner"]["lr_schedule"], config["learner"]["entropy_coef"]) == \
        (2.5e-4, "constant", 0.10)  # Table 3's SuperMarioBros column
    assert (config["pursuit"]["queue_size"], config["pursuit"]["env_reward_weight"]) == (20, 2.0)
    assert config["pursuit"]["bonus_coef"] == 0.1  # A.5: beta 0.1 on 1-2 (1.0 on 1-1 and 1-3)
    maze = tmp_path / "m"
    assert main(["train", "--env", "empty-room", "--steps", "80", "--out", str(maze), "--no-progress",
                 "--eval-episodes", "1", "--final-eval-episodes", "1"]) == 0
    assert json.loads((maze / "config.json").read_text())["learner"]["num_envs"] == 4  # no preset on a maze


def test_novelty_pursuit_on_mario_same_seed_same_numbers(tmp_path):
    from novelty_pursuit.config import TrainConfig, with_preset
    from novelty_pursuit.run.driver import train

    def run(name):
        config = with_preset(TrainConfig(env="mario-1-1", method="novelty-pursuit", steps=160, max_episode_steps=25,
                                         eval_episodes=1, final_eval_episodes=1))
        config.learner.num_envs, config.learner.replay_start = 2, 40  # replay updates begin within the run
        result = train(config, out_dir=tmp_path / name, progress=False)
        return result, (tmp_path / name / "metrics.csv").read_text()

    (first, metrics), (second, again) = run("a"), run("b")
    assert metrics == again and first.steps_by_policy == {"pi_g": 80, "pi_e": 80}
    for name in ("reported", "pi_g"):
        for a, b in zip(first.agents[name].acer.model.state_dict().values(),
                        second.agents[name].acer.model.state_dict().values()):
            assert torch_equal(a, b)


def torch_equal(a, b) -> bool:
    import torch

    return bool(torch.equal(a, b))


def test_the_level_map_is_the_emulators_frames_pasted_at_the_screens_level_x():
    from novelty_pursuit.envs.mario import import_smb, level_map

    picture, _ = level_map("1-1", max_episodes=1)
    assert picture.shape[0] == 240 and picture.shape[1] > 256  # the scripted run scrolled on
    nes = import_smb()(target=(1, 1))
    first = nes.reset()
    nes.close()
    # the screen starts at level x 0: the left 100 columns of the picture are the first frame's
    # (Mario's own sprite aside, who has moved by then)
    same = (picture[:, :100] == first[:, :100]).all(axis=-1)
    assert same[:, :30].mean() > 0.95 and same.mean() > 0.9


def test_reproduce_table2_writes_the_table_beside_the_papers_and_reuses_its_runs(tmp_path, capsys):
    import json

    from novelty_pursuit.cli import main
    from novelty_pursuit.envs.mario import TILE
    from novelty_pursuit.grids.table2 import PAPER_TABLE2, reproduce_table2

    out = tmp_path / "t2"
    kwargs = dict(levels=("1-3",), seeds=1, steps=320, workers=2, methods=("vanilla", "novelty-pursuit"),
                  progress=False, map_episodes=1,
                  settings={"max_episode_steps": 15, "eval_episodes": 1, "final_eval_episodes": 2})
    rows = reproduce_table2(out, **kwargs)
    assert [(r["level"], r["method"]) for r in rows] == [("1-3", "novelty-pursuit"), ("1-3", "vanilla")]
    for r in rows:
        assert (r["paper_mean"], r["paper_std"]) == PAPER_TABLE2["1-3"][r["method"]]
        summary = json.loads((out / "runs" / "1-3" / r["method"] / "seed-0" / "summary.json").read_text())
        visited = [int(line.split(",")[0]) for line in
                   (out / "runs" / "1-3" / r["method"] / "seed-0" / "visits.csv").read_text().splitlines()[1:]]
        assert r["farthest_x_pos"] == TILE * max(visited) == TILE * summary["farthest_cell_x"]
        assert r["steps"] == 320 and r["reward"] == "score"
    assert "| 1-3 | vanilla | 1 | 320 | score |" in (out / "table2.md").read_text()
    for name in ("table2.csv", "table2.md", "figure5-1-3.png", "figure6-1-3.png", "mario-map-1-3.png",
                 "mario-map-1-3.json"):
        assert (out / name).exists(), name
    stamp = (out / "runs" / "1-3" / "vanilla" / "seed-0" / "summary.json").stat().st_mtime_ns
    assert reproduce_table2(out, **kwargs) == rows  # finished runs reused: same table
    assert (out / "runs" / "1-3" / "vanilla" / "seed-0" / "summary.json").stat().st_mtime_ns == stamp
    assert main(["reproduce", "table2", "--levels", "1-4", "--out", str(tmp_path / "x")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unknown level '1-4'" in err and not (tmp_path / "x").exists()


def test_the_frame_replay_rebuilds_marios_stacks_exactly_where_they_are_read():
    from novelty_pursuit.learners.buffers import FrameStackReplay, TrajectoryReplay
    from novelty_pursuit.run.collect import RolloutCollector, sample_categorical
    from novelty_pursuit.envs import resolve_task

    envs = resolve_task("mario-1-1", max_steps=12).make_vector_env(3)  # short episodes: resets inside rollouts
    collector = RolloutCollector(envs, 10, seed=0)
    rng, uniform = np.random.default_rng(0), np.full((3, 7), 1 / 7)
    plain, frames = None, None
    for _ in range(4):
        rollout, _ = collector.collect(lambda obs: (sample_categorical(uniform, rng), uniform))
        plain = plain or TrajectoryReplay(300, rollout)
        frames = frames or FrameStackReplay(300, rollout)
        plain.add(rollout)
        frames.add(rollout)
    envs.close()
    a, b = plain.sample(np.random.default_rng(5)), frames.sample(np.random.default_rng(5))
    ended = a["terminated"] | a["truncated"]
    assert ended.any() and set(a) == set(b)
    np.testing.assert_array_equal(a["obs/image"], b["obs/image"])  # every stack, across resets too
    np.testing.assert_array_equal(a["final_obs/image"][ended], b["final_obs/image"][ended])
    for key in set(a) - {"obs/image", "final_obs/image"}:
        np.testing.assert_array_equal(a[key], b[key])
    stored = sum(v.nbytes for v in frames._storage.values())
    assert stored < 0.4 * sum(v.nbytes for v in plain._storage.values())


def test_a_pickled_level_plays_on_exactly_as_the_original_mid_episode_and_after_resets():
    import pickle

    env = MarioEnv("1-1")
    env.reset(seed=3)
    rng = np.random.default_rng(0)
    act = lambda: int(rng.choice(7, p=[.05, .3, .3, .15, .1, .05, .05]))  # noqa: E731  mostly right
    for _ in range(60):
        *_, terminated, truncated, _ = env.step(act())
        if terminated or truncated:
            env.reset()
    assert len(env._buttons_since_reset) > 30  # mid-episode: the emulator is far from the level's start
    copy = pickle.loads(pickle.dumps(env))  # nes-py's C state cannot be pickled: its buttons are replayed
    ends = 0
    for _ in range(250):
        a = act()
        x, y = env.step(a), copy.step(a)
        np.testing.assert_array_equal(x[0], y[0])
        assert x[1:4] == y[1:4] and (x[4]["x_pos"], x[4]["y_pos"]) == (y[4]["x_pos"], y[4]["y_pos"])
        if x[2] or x[3]:
            ends += 1
            np.testing.assert_array_equal(env.reset()[0], copy.reset()[0])
    assert ends >= 1
    env.close()
    copy.close()


MARIO_RUN = ["train", "--env", "mario-1-1", "--method", "novelty-pursuit", "--steps", "240", "--hyperparams", "num_envs=2",
             "--hyperparams", "rollout_length=20", "--checkpoint-interval", "80", "--max-episode-steps", "30",
             "--hyperparams", "replay_start=80", "--hyperparams", "replay_ratio=1", "--hyperparams", "buffer_size=400", "--eval-interval", "120",
             "--eval-episodes", "1", "--final-eval-episodes", "1", "--no-progress"]


@pytest.fixture(scope="module")
def uninterrupted_mario_run(tmp_path_factory):
    """One uninterrupted in-process run of ``MARIO_RUN``, shared by the resume tests."""
    from novelty_pursuit.cli import main
    from tests.conftest import run_fingerprint

    out = tmp_path_factory.mktemp("mario") / "whole"
    assert main([*MARIO_RUN, "--out", str(out)]) == 0
    return run_fingerprint(out)


@pytest.mark.parametrize("vector_env", ["sync", "subprocess"])
def test_a_mario_run_stopped_after_a_checkpoint_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch,
                                                                                      fingerprint, vector_env,
                                                                                      uninterrupted_mario_run):
    # the halted run's emulators step in this process or in worker processes (--vector-env): the
    # uninterrupted in-process run's numbers either way, through a resume point of its emulators
    import importlib

    from novelty_pursuit.cli import main

    train_module = importlib.import_module("novelty_pursuit.run.driver")
    args = MARIO_RUN
    save_state, saved = train_module._save_state, []

    def save_then_crash(path, state):  # the process dies right after its second resume point
        save_state(path, state)
        saved.append(path)
        if len(saved) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(train_module, "_save_state", save_then_crash)
    halted = tmp_path / "halted"
    assert main([*args, "--vector-env", vector_env, "--out", str(halted)]) != 0
    assert not (halted / "checkpoints" / "final.pt").exists()
    monkeypatch.setattr(train_module, "_save_state", save_state)
    assert main(["train", "--resume", "--out", str(halted), "--no-progress"]) == 0
    assert fingerprint(halted) == uninterrupted_mario_run
    assert not (halted / "checkpoints" / "resume.pt").exists()


def test_rnd_on_frames_learns_what_it_has_seen_and_not_another_level():
    from novelty_pursuit.pursuit.novelty import RND

    def frames(level):
        env = MarioEnv(level, sticky_prob=0.0, noop_max=0)
        obs, _ = env.reset(seed=0)
        stacks = [obs]
        for _ in range(31):
            stacks.append(env.step(RIGHT)[0])
        env.close()
        return {"image": np.stack(stacks), "achieved_goal": np.zeros((len(stacks), 2), np.int64)}

    seen, other = frames("1-1"), frames("1-3")
    rnd = RND(0, inputs="frame")
    for _ in range(40):
        rnd.update(seen)
    assert rnd.novelty(seen).mean() < 0.5 * rnd.novelty(other).mean()
