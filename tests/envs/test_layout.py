import math

import pytest

from novelty_pursuit.envs import PAPER_MAZES, LayoutError, load_layout, parse_layout, resolve_maze
from novelty_pursuit.envs.layout import LAYOUT_DIR, shortest_distances


def test_empty_room_matches_the_paper():
    layout = load_layout(LAYOUT_DIR / "empty-room.txt")
    assert (layout.width, layout.height) == (19, 19)  # 17x17 inside the wall
    assert len(layout.reachable_cells()) == 289
    assert math.log(len(layout.reachable_cells())) == pytest.approx(5.666, abs=5e-4)  # Section 5.1
    assert layout.start == (1, 1) and layout.exit == (17, 17)
    assert resolve_maze("empty-room")[1] == 190  # A.3


def test_four_rooms_layout():
    layout = load_layout(LAYOUT_DIR / "four-rooms.txt")
    assert (layout.width, layout.height) == (19, 19)
    assert layout.start == (1, 1) and layout.exit == (17, 17)
    assert resolve_maze("four-rooms")[1] == 500  # A.3
    # The cross of walls at x = 9 and y = 9 has exactly four doors.
    doors = [(x, y) for x in range(1, 18) for y in range(1, 18) if (x == 9 or y == 9) and not layout.walls[y, x]]
    assert sorted(doors) == [(4, 9), (9, 4), (9, 13), (13, 9)]
    assert len(layout.reachable_cells()) == 17 * 17 - 33 + 4
    # Start and exit lie in different rooms: closing the doors cuts the exit off.
    closed = layout.walls.copy()
    for x, y in doors:
        closed[y, x] = True
    assert layout.exit in shortest_distances(layout.walls, layout.start)
    assert layout.exit not in shortest_distances(closed, layout.start)


@pytest.mark.parametrize(
    "text, message",
    [
        ("", "layout is empty"),
        ("#####\n#S.G#\n####\n", "line 3: row has 4 characters but line 1 has 5"),
        ("#####\n#SxG#\n#####\n", "line 2, column 3: unknown character 'x'"),
        ("#####\n#S.G.\n#####\n", "line 2, column 5: the outer border must be wall"),
        ("#####\n#..G#\n#####\n", "no start 'S'"),
        ("#####\n#S..#\n#####\n", "no exit 'G'"),
        ("#####\n#S.G#\n#S..#\n#####\n", "line 3: a second start 'S' (the first is on line 2)"),
        ("#####\n#S.G#\n#..G#\n#####\n", "line 3: a second exit 'G' (the first is on line 2)"),
        ("#####\n#S#G#\n#####\n", "line 2: the exit 'G' cannot be reached from the start 'S' on line 2"),
    ],
)
def test_malformed_layouts_name_the_problem_and_line(text, message):
    with pytest.raises(LayoutError, match=None) as info:
        parse_layout(text, source="bad.txt")
    assert message in str(info.value)
    assert str(info.value).startswith("bad.txt")
    assert "\n" not in str(info.value)


def test_missing_layout_file(tmp_path):
    with pytest.raises(LayoutError, match="cannot read maze layout"):
        load_layout(tmp_path / "nope.txt")


def test_every_paper_maze_parses():
    for spec in PAPER_MAZES.values():
        assert load_layout(LAYOUT_DIR / spec.layout_file).name == spec.name


def test_a_custom_mazes_step_limit_and_budget_follow_its_size(tmp_path):
    import gymnasium as gym

    import novelty_pursuit  # noqa: F401  (registers the ids)
    from novelty_pursuit.envs import resolve_maze
    from novelty_pursuit.registry import default_steps
    from novelty_pursuit.envs.layout import LAYOUT_DIR, shortest_distances

    limits = {}
    for name in ("serpentine", "spiral", "comb", "corridor-rooms"):
        env = f"maze:{LAYOUT_DIR / (name + '.txt')}"
        layout, limit = resolve_maze(env)
        farthest = max(shortest_distances(layout.walls, layout.start).values())
        assert limit >= max(190, 5 * farthest) and limit % 10 == 0 and limit - 10 < max(190, 5 * farthest)
        assert default_steps(env) >= 1000 * limit and default_steps(env) % 50_000 == 0
        limits[name] = limit
    assert limits["spiral"] > limits["serpentine"] > limits["comb"] == 190  # longer paths, longer episodes
    assert default_steps("empty-room") == 200_000 and resolve_maze("four-rooms")[1] == 500  # the paper's stay
    env = gym.make("NoveltyPursuit/Maze-v0", layout=str(LAYOUT_DIR / "spiral.txt"))  # no max_steps needed
    assert env.unwrapped.max_steps == limits["spiral"]


def test_a_maze_s_adapter_is_made_once_and_again_when_its_file_changes(tmp_path):
    import os

    from novelty_pursuit.registry import discrete_task

    path = tmp_path / "room.txt"
    path.write_text("#####\n#S..#\n#..G#\n#####\n")
    first = discrete_task(f"maze:{path}")
    assert discrete_task(f"maze:{path}") is first  # config, budget, envs and evaluator share one
    path.write_text("######\n#S...#\n#...G#\n######\n")
    os.utime(path, ns=(first_ns := path.stat().st_mtime_ns, first_ns + 10**9))  # a later edit, whatever the clock
    second = discrete_task(f"maze:{path}")
    assert second is not first and second.layout.width == 6
