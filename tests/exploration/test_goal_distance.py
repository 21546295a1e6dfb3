import numpy as np

from novelty_pursuit.envs import make_env
from novelty_pursuit.envs.layout import shortest_distances
from novelty_pursuit.pursuit.goal_distance import ExperienceDistance, metric_distance


def test_experience_distance_goes_around_a_wall():
    # a U: (1,1) -> (1,2) -> (2,2) -> (3,2) -> (3,1), with a wall at (2,1) between its ends
    cells = np.array([(1, 1), (1, 2), (2, 2), (3, 2), (3, 1)])
    d = ExperienceDistance()
    d.observe(cells[:-1], cells[1:])
    d.observe(cells[1:], cells[:-1])  # and back
    assert d(np.array([1, 1]), np.array([3, 1])) == 4  # the walked path, not l1's 2
    assert metric_distance(np.array([1, 1]), np.array([3, 1])) == 2
    assert d(np.array([3, 1]), np.array([3, 1])) == 0
    assert d(cells, np.array([3, 1])).tolist() == [4, 3, 2, 1, 0]


def test_experience_distance_is_directed_and_unknown_pairs_are_unknown():
    d = ExperienceDistance()
    d.observe(np.array([[1, 1], [2, 1]]), np.array([[2, 1], [3, 1]]))  # 1 -> 2 -> 3, never back
    assert d(np.array([1, 1]), np.array([3, 1])) == 2
    assert d(np.array([3, 1]), np.array([1, 1])) == np.inf  # no experienced way back
    assert d(np.array([9, 9]), np.array([1, 1])) == np.inf  # never seen
    assert d.farthest(np.array([3, 1])) == 2 and d.farthest(np.array([1, 1])) == 0
    d.observe(np.array([[3, 1]]), np.array([[1, 1]]))  # a new edge: cached searches are redone
    assert d(np.array([3, 1]), np.array([1, 1])) == 1
    assert d.farthest(np.array([1, 1])) == 2


def test_experience_distance_of_a_random_walk_equals_the_maze_path_length_where_walked():
    """On Four Rooms, after a long random walk, d(ag, g) is the true shortest path wherever
    the walk has been, through the doors: never less than it, equal once enough is walked."""
    env = make_env("four-rooms")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    d = ExperienceDistance()
    prev = env.gen_obs()["achieved_goal"]
    a, b = [], []
    for _ in range(60_000):
        obs, *_ = env.step(int(rng.integers(4)))
        a.append(prev)
        b.append(obs["achieved_goal"])
        prev = obs["achieved_goal"]
        if len(a) == 1000:
            d.observe(np.array(a), np.array(b))
            a, b = [], []
    goal = (10, 2)  # the top-right room, behind the wall from the start room
    truth = shortest_distances(env.layout.walls, goal)
    cells = np.array(list(truth))
    measured = d(cells, np.array(goal))
    exact = np.array([truth[tuple(c)] for c in cells])
    known = np.isfinite(measured)
    assert known.mean() > 0.9
    assert (measured[known] >= exact[known]).all()
    assert (measured[known] == exact[known]).mean() > 0.95
