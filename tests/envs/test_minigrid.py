"""``--env minigrid:ID``: any registered MiniGrid env through one env file and one registry
entry. The agent's cell is the achieved goal; ``@SEED`` fixes the layout, which then is a map
for the oracles and the maximum entropy; the refusals are one line."""

import numpy as np
import pytest

pytest.importorskip("minigrid")

from novelty_pursuit.registry import discrete_task, kind_of  # noqa: E402

MULTIROOM = "minigrid:MiniGrid-MultiRoom-N6-v0"
FOUR_ROOMS = "minigrid:MiniGrid-FourRooms-v0@3"


def test_the_achieved_goal_is_the_agent_s_cell_and_the_actions_are_minigrid_s():
    task = discrete_task(MULTIROOM)
    env = task.make_env()
    obs, _ = env.reset(seed=4)
    assert env.action_space.n == 7 and task.episode_limit == env.unwrapped.max_steps
    for action in [2, 2, 1, 2, 2, 0, 2, 5, 2, 2]:  # forward, turns, toggle
        assert env.observation_space.contains(obs)
        assert tuple(obs["achieved_goal"]) == tuple(env.unwrapped.agent_pos)
        assert obs["direction"] == env.unwrapped.agent_dir
        obs, *_ = env.step(action)
    env.close()
    assert kind_of(MULTIROOM).numbers == "minigrid" and not kind_of(MULTIROOM).continuous


def _walls(env, seed):
    env.reset(seed=seed)
    grid = env.unwrapped.grid
    return np.array([[grid.get(x, y) is not None and grid.get(x, y).type == "wall" for x in range(grid.width)]
                     for y in range(grid.height)]), tuple(env.unwrapped.agent_pos)


def test_a_layout_seed_fixes_every_reset_and_its_walls_are_the_map():
    drawn = discrete_task(MULTIROOM).make_env()
    assert not np.array_equal(_walls(drawn, 0)[0], _walls(drawn, 1)[0])  # a new layout per reset
    assert discrete_task(MULTIROOM).layout is None
    task = discrete_task(FOUR_ROOMS)
    fixed = task.make_env()
    first, start = _walls(fixed, 0)
    for seed in (1, 2, 77):
        assert np.array_equal(_walls(fixed, seed)[0], first) and _walls(fixed, seed)[1] == start
    assert np.array_equal(task.layout.walls, first) and task.layout.start == start
    assert task.reachable().sum() == len(task.layout.reachable_cells()) < first.size


def test_the_planning_oracle_walks_minigrid_s_moves_to_its_goal():
    task = discrete_task(FOUR_ROOMS)
    planner = task.require_planner()
    env = task.make_env()
    obs, _ = env.reset()
    cells = task.layout.reachable_cells()
    goal = max(cells, key=lambda c: abs(c[0] - task.layout.start[0]) + abs(c[1] - task.layout.start[1]))
    steps = planner.steps_to(obs["achieved_goal"], obs["direction"], goal)
    for _ in range(steps):
        action = planner.actions(obs["achieved_goal"][None], np.array([obs["direction"]]), np.array([goal]))[0]
        assert action in (0, 1, 2)  # turn left, turn right, forward: minigrid has no backward
        obs, *_ = env.step(action)
    assert tuple(obs["achieved_goal"]) == goal


@pytest.mark.parametrize("env, method, message", [
    (MULTIROOM, "novelty-pursuit-counts-oracle", "has no map"),
    ("minigrid:MiniGrid-MultiRoom-N6-v0@1", "novelty-pursuit-planning-oracle", "doors"),
    ("minigrid:MiniGrid-Nope-v0", "random", "unknown MiniGrid env"),
    ("minigrid:MiniGrid-FourRooms-v0@x", "random", "layout seed"),
    ("minigrid:CartPole-v1", "random", "not a MiniGrid env"),
])
def test_what_a_minigrid_env_cannot_do_is_refused_in_one_line(tmp_path, capsys, env, method, message):
    from novelty_pursuit.cli import main

    assert main(["explore", "--env", env, "--method", method, "--steps", "400", "--out", str(tmp_path / "run"),
                 "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert message in err and err.count("\n") == 1
    assert not (tmp_path / "run").exists()


def test_explore_and_train_run_on_a_minigrid_env_and_a_fixed_layout_closes_a_gap(tmp_path, capsys):
    from novelty_pursuit.cli import main

    assert main(["explore", "--env", FOUR_ROOMS, "--method", "novelty-pursuit-counts-oracle", "--steps", "2000",
                 "--out", str(tmp_path / "explore"), "--no-progress"]) == 0
    import json

    summary = json.loads((tmp_path / "explore" / "summary.json").read_text())
    layout = discrete_task(FOUR_ROOMS).layout
    assert summary["reachable_cells"] == len(layout.reachable_cells())
    assert 0 < summary["entropy"] <= summary["max_entropy"] == pytest.approx(np.log(summary["reachable_cells"]))
    assert main(["train", "--env", MULTIROOM, "--method", "novelty-pursuit", "--steps", "800", "--hyperparams", "replay_start=400", "--eval-interval", "400", "--eval-episodes", "1", "--final-eval-episodes", "2", "--out",
                 str(tmp_path / "train"), "--no-progress"]) == 0
    assert "reached the goal" in capsys.readouterr().out


def test_a_minigrid_run_stopped_after_a_checkpoint_resumes_to_the_uninterrupted_result(tmp_path, monkeypatch,
                                                                                         fingerprint):
    import importlib

    from novelty_pursuit.cli import main

    run = ["train", "--env", MULTIROOM, "--method", "novelty-pursuit", "--steps", "480", "--checkpoint-interval",
           "160", "--hyperparams", "replay_start=160", "--hyperparams", "replay_ratio=1", "--eval-interval", "240", "--eval-episodes", "1",
           "--final-eval-episodes", "1", "--no-progress"]
    assert main([*run, "--out", str(tmp_path / "whole")]) == 0
    train_module = importlib.import_module("novelty_pursuit.run.driver")
    save_state, saved = train_module._save_state, []

    def save_then_crash(path, state):
        save_state(path, state)
        saved.append(path)
        if len(saved) == 2:
            raise KeyboardInterrupt

    monkeypatch.setattr(train_module, "_save_state", save_then_crash)
    assert main([*run, "--out", str(tmp_path / "halted")]) != 0
    monkeypatch.setattr(train_module, "_save_state", save_state)
    assert main(["train", "--resume", "--out", str(tmp_path / "halted"), "--no-progress"]) == 0
    assert fingerprint(tmp_path / "halted") == fingerprint(tmp_path / "whole")


def test_table1_on_a_layout_per_reset_gives_the_entropy_without_a_gap_or_figure_7(tmp_path):
    import math

    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.grids.reproduce import format_table1, reproduce_table1

    rows = reproduce_table1(tmp_path / "t1", env=MULTIROOM, seeds=1, steps=800, workers=1,
                            methods=("random",), progress=False)
    assert rows[0]["entropy_mean"] > 0 and math.isnan(rows[0]["gap_closed"]) and math.isnan(rows[0]["max_entropy"])
    assert "| random |" in format_table1(rows) and "no gap closed" in format_table1(rows)
    assert not (tmp_path / "t1" / "figure7.png").exists()
    from novelty_pursuit.cli import main

    assert main(["report", str(tmp_path / "t1"), "--out", str(tmp_path / "report")]) == 0
    report = (tmp_path / "report" / "report.md").read_text()
    assert "| random |" in report and "nan" not in report and "no gap closed" in report
    with pytest.raises(NoveltyPursuitError, match="has none"):
        reproduce_table1(tmp_path / "t1", env=MULTIROOM, seeds=1, steps=800, workers=1, methods=("random",),
                         progress=False, figure7_only=True)
