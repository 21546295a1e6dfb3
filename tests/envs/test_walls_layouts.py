"""benchmarks/walls_explore.py: its PointMaze layouts start the ball where they say, and a
finished run is reused only for its own settings."""

import json

import pytest

pytest.importorskip("gymnasium_robotics")


@pytest.mark.parametrize("layout", ["pillar", "two-rooms"])
def test_a_fixed_start_is_the_r_cell_and_random_starts_spread_over_free_cells(layout, benchmark_module):
    from novelty_pursuit.envs.goal_env import make_goal_env

    walls = benchmark_module("walls_explore")
    fixed = make_goal_env(walls.ENV, **walls.env_kwargs(layout, "fixed"))
    maze = fixed.unwrapped.maze
    r_cell = next((i, j) for i, row in enumerate(walls.LAYOUTS[layout]) for j, c in enumerate(row) if c == "r")
    starts = {tuple(int(v) for v in maze.cell_xy_to_rowcol(fixed.reset(seed=s)[0]["achieved_goal"]))
              for s in range(6)}
    assert starts == {r_cell}
    assert fixed.spec.max_episode_steps == walls.HORIZON
    fixed.close()
    spread = make_goal_env(walls.ENV, **walls.env_kwargs(layout, "random"))
    cells = {tuple(int(v) for v in spread.unwrapped.maze.cell_xy_to_rowcol(spread.reset(seed=s)[0]["achieved_goal"]))
             for s in range(20)}
    spread.close()
    assert len(cells) > 3
    free = {(i, j) for i, row in enumerate(walls.LAYOUTS[layout]) for j, c in enumerate(row) if c != 1}
    assert cells <= free  # the walls stay: only the r cell became free


def test_the_u_mazes_random_starts_are_the_registered_env_and_reuse_checks_settings(tmp_path, benchmark_module):
    from novelty_pursuit.version import NUMBERS_SINCE

    walls = benchmark_module("walls_explore")
    assert walls.env_kwargs("u-maze", "random") == {}
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    config = {"env": walls.ENV, "env_kwargs": walls.env_kwargs("pillar", "fixed"), "method": "random", "seed": 1,
              "steps": 1200, "version": NUMBERS_SINCE["goal-envs"]}
    (run_dir / "config.json").write_text(json.dumps(config))
    (run_dir / "result.json").write_text(json.dumps({"entropy": 1.0}))
    assert walls.finished(run_dir, "pillar", "fixed", "random", 1, 1200) == {"entropy": 1.0}
    assert walls.finished(run_dir, "pillar", "random", "random", 1, 1200) is None  # another start
    assert walls.finished(run_dir, "pillar", "fixed", "random", 2, 1200) is None  # another seed
    assert walls.finished(run_dir, "pillar", "fixed", "random", 1, None) is None  # the default budget
    (run_dir / "config.json").write_text(json.dumps({**config, "version": "0.5.0"}))
    assert walls.finished(run_dir, "pillar", "fixed", "random", 1, 1200) is None  # older numbers
