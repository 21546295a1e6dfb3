"""benchmarks/walls_explore.py: its PointMaze layouts start the ball where they say, a finished
run is reused only for its own settings (``grid.run_all``), and its table (against random's
row, and ``report``'s section of it) says what the runs say."""

import csv
import json

import pytest

pytest.importorskip("gymnasium_robotics")


@pytest.mark.parametrize("layout", ["pillar", "two-rooms", "s-bend"])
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
    result = tmp_path / "runs" / "pillar-fixed" / "random" / "seed-0" / "summary.json"
    written = result.stat().st_mtime_ns
    assert "| random |" in capsys.readouterr().out
    # the table as CSV and Markdown, and its figure; report reads them as a section of its own
    from novelty_pursuit.report.report import read_folder

    entropy = json.loads(result.read_text())["entropy"]
    (row,) = list(csv.DictReader((tmp_path / "walls.csv").open()))
    assert (row["layout"], row["start"], row["method"]) == ("pillar", "fixed", "random")
    assert float(row["entropy_mean"]) == pytest.approx(entropy) and float(row["entropy_spread"]) == 0
    assert (tmp_path / "walls.png").read_bytes()[:4] == b"\x89PNG" and "| pillar | fixed | random |" in \
        (tmp_path / "walls.md").read_text()
    (section,) = read_folder(tmp_path)
    assert section.key.startswith("walls:") and section.images == [tmp_path / "walls.png"]
    assert section.tables[0][1][:3] == ["pillar", "fixed", "random"] and f"{entropy:.3f}" in section.tables[0][1][4]
    # explore's config.json carries the goal space beside the settings: still the same run
    assert walls.main([*grid, "--steps", "1200"]) == 0
    assert result.stat().st_mtime_ns == written
    # another budget in the same folder is refused in one line, the finished run kept
    assert walls.main([*grid, "--steps", "2400"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("walls_explore: error:") and "steps" in err and err.count("\n") == 1
    assert result.stat().st_mtime_ns == written


def test_the_table_sets_each_method_against_randoms_mean_and_both_spreads(benchmark_module):
    walls = benchmark_module("walls_explore")

    def run(entropy, successes=0, attempts=0):
        return {"entropy": entropy, "steps": 300, "visited_voxels": 10, "goal_successes": successes,
                "goal_attempts": attempts}

    results = {("pillar-fixed/random", 0): run(7.0), ("pillar-fixed/random", 1): run(7.1),
               ("pillar-fixed/novelty-pursuit", 0): run(7.5, 3, 4), ("pillar-fixed/novelty-pursuit", 1): run(7.9, 1, 4),
               ("pillar-random/random", 0): run(7.0), ("pillar-random/random", 1): run(7.2),
               ("pillar-random/novelty-pursuit", 0): run(7.1, 2, 4), ("pillar-random/novelty-pursuit", 1): run(7.3, 0, 4)}
    rows = walls.table_rows(["pillar"], ["fixed", "random"], ["random", "novelty-pursuit"], 2, results)
    fixed, spread = rows[1], rows[3]
    assert rows[0]["beyond_spreads"] == "" and rows[0]["goals_drawn"] == ""  # random pursues no goals
    # +0.65 against spreads 0.4 and 0.1: beyond both; +0.1 against 0.2 and 0.2: not
    assert fixed["minus_random"] == pytest.approx(0.65) and fixed["beyond_spreads"] == "true"
    assert fixed["entropy_spread"] == pytest.approx(0.4) and fixed["goal_share_per_seed"] == "0.750 0.250"
    assert (fixed["goals_reached"], fixed["goals_drawn"]) == (4, 8)
    assert spread["minus_random"] == pytest.approx(0.1) and spread["beyond_spreads"] == "false"
    assert "| pillar | random | novelty-pursuit | 7.100, 7.300 |" in walls.format_table(rows)
