"""The novelty tracker is one part for every env: it queues states by the env's queue key,
offers only valid goals where the goal space is bounded, and trains the estimator on every
fresh state once."""

import numpy as np

from novelty_pursuit.envs.goal_env import GoalSpace
from novelty_pursuit.envs.task import CellSpace
from novelty_pursuit.pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.pursuit.novelty import GoalNovelty, VisitCounts
from novelty_pursuit.pursuit.novelty_tracker import NoveltyTracker


def test_on_a_grid_every_cell_is_offered_keyed_by_itself():
    cells = np.array([[0, 0], [1, 0], [1, 0], [2, 1]])
    counts = VisitCounts(3, 2)
    tracker = NoveltyTracker(counts, NoveltyQueue(10, 0.5), CellSpace((3, 2)))
    tracker.observe({"achieved_goal": cells})
    assert sorted(map(tuple, tracker.queue.goals)) == [(0, 0), (1, 0), (2, 1)]  # one entry a cell
    assert counts.counts.sum() == 4 and counts.counts[0, 1] == 2  # the estimator saw all four
    visits = np.zeros(CellSpace((3, 2)).visit_shape, np.int64)
    np.add.at(visits, CellSpace((3, 2)).visit_index(cells), 1)
    assert visits.tolist() == [[1, 2, 0], [0, 0, 1]]  # [y, x]


def test_a_bounded_goal_space_offers_only_its_goals_but_rnd_learns_from_all():
    space = GoalSpace(np.zeros(2), np.ones(2), threshold=0.05, bin_size=0.25)
    rnd = GoalNovelty(seed=0, learning_rate=5e-4, space=space)
    tracker = NoveltyTracker(rnd, NoveltyQueue(10, 0.5), space)
    goals = np.array([[0.1, 0.1], [0.9, 0.6], [1.5, 0.5], [-0.2, 0.3]], np.float32)  # two outside
    tracker.observe({"achieved_goal": goals})
    assert sorted(map(tuple, tracker.queue.goals)) == [(0, 0), (3, 2)]  # voxels of the two inside
    assert all(space.contains(s["achieved_goal"]) for s in tracker.queue.states())
    assert rnd.rnd.obs_stats.count > 3.9  # all four trained RND
    tracker.observe({"achieved_goal": goals[2:]})  # none inside: nothing offered, RND still learns
    assert len(tracker.queue) == 2 and rnd.rnd.obs_stats.count > 5.9
    assert space.visit_shape == (4, 4) and [v.tolist() for v in space.visit_index(goals)] == [[0, 3, 3, 0],
                                                                                             [0, 2, 2, 1]]
