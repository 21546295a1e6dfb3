from collections import deque

import numpy as np
import pytest

from novelty_pursuit.envs import make_env, resolve_maze
from novelty_pursuit.pursuit.planner import ShortestPathPlanner


def env_bfs(env_name):
    """Shortest step counts from the start state to every cell, found by stepping the real env."""
    env = make_env(env_name)
    env.reset(seed=0)
    start = (tuple(int(v) for v in env.agent_pos), int(env.agent_dir))
    best = {start[0]: 0}
    seen = {start: 0}
    frontier = deque([start])
    while frontier:
        (pos, d) = state = frontier.popleft()
        for action in range(4):
            env.agent_pos, env.agent_dir = np.array(pos), d
            env.step_count = 0
            env.step(action)
            nxt = (tuple(int(v) for v in env.agent_pos), int(env.agent_dir))
            if nxt not in seen:
                seen[nxt] = seen[state] + 1
                best.setdefault(nxt[0], seen[nxt])
                frontier.append(nxt)
    return best


@pytest.mark.parametrize("name", ["empty-room", "four-rooms"])
def test_planner_reaches_every_cell_in_the_fewest_steps(name):
    layout, _ = resolve_maze(name)
    planner = ShortestPathPlanner(layout)
    shortest = env_bfs(name)
    assert set(shortest) == set(layout.reachable_cells())
    env = make_env(name, max_steps=10_000)
    for goal, steps in shortest.items():
        obs, _ = env.reset(seed=0)
        assert planner.steps_to(obs["achieved_goal"], obs["direction"], goal) == steps
        taken = 0
        while tuple(obs["achieved_goal"]) != goal:
            action = planner.actions(obs["achieved_goal"][None], np.array([obs["direction"]]), np.array([goal]))[0]
            obs, *_ = env.step(int(action))
            taken += 1
            assert taken <= steps
        assert taken == steps


def test_a_terminal_cell_is_walked_around_on_the_way_to_another_goal_and_still_reachable():
    from novelty_pursuit.envs.layout import parse_layout

    # a 3-wide room: the straight way from S to the far corner runs over the exit G
    layout = parse_layout("#######\n#S.G..#\n#.....#\n#.....#\n#######\n")
    plain, around = ShortestPathPlanner(layout), ShortestPathPlanner(layout, terminal=layout.exit)
    goal, start, east = (5, 1), layout.start, 0
    assert around.steps_to(start, east, goal) > plain.steps_to(start, east, goal)  # the detour costs steps
    pos, d = np.array(start), east
    for _ in range(around.steps_to(start, east, goal)):  # walk the plan with the planner's own model
        state = around._index(int(pos[0]), int(pos[1]), d)
        nxt = around.next_state[state][around.actions(pos[None], np.array([d]), np.array([goal]))[0]]
        pos, d = around._cell[nxt], int(nxt % 4)
        assert tuple(pos) != layout.exit
    assert tuple(pos) == goal
    assert around.steps_to(start, east, layout.exit) == plain.steps_to(start, east, layout.exit)  # the exit itself
