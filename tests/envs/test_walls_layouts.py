"""benchmarks/walls_explore.py: its PointMaze layouts start the ball where they say, and a
finished run is reused only for its own settings (``grid.run_all``)."""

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


def test_the_u_mazes_random_starts_are_the_registered_env_and_finished_runs_are_reused(tmp_path, benchmark_module,
                                                                                        capsys):
    walls = benchmark_module("walls_explore")
    assert walls.env_kwargs("u-maze", "random") == {}
    grid = ["--out", str(tmp_path), "--layouts", "pillar", "--starts", "fixed", "--methods", "random",
            "--seeds", "1", "--workers", "1", "--no-progress"]
    assert walls.main([*grid, "--steps", "1200"]) == 0
    result = tmp_path / "runs" / "pillar-fixed" / "random" / "seed-0" / "result.json"
    written = result.stat().st_mtime_ns
    assert "| random |" in capsys.readouterr().out
    # explore's config.json carries the goal space beside the settings: still the same run
    assert walls.main([*grid, "--steps", "1200"]) == 0
    assert result.stat().st_mtime_ns == written
    # another budget in the same folder is refused in one line, the finished run kept
    assert walls.main([*grid, "--steps", "2400"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("walls_explore: error:") and "steps" in err and err.count("\n") == 1
    assert result.stat().st_mtime_ns == written
