"""MEGA's goal selection (goal_selection.py): the least dense of the sampled achieved goals,
MEGA's value cut-off and its schedule, and min-density runs on a maze and a goal env."""

import numpy as np
import pytest

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.pursuit.goal_selection import CANDIDATES, MinDensityGoals, ValueCutoff


class _Cells:  # a grid's goal space: every achieved goal is a valid goal
    bounded = False


class _Box:  # a bounded goal space: x in [0, 1]
    bounded = True

    @staticmethod
    def contains(goals):
        return (goals[:, 0] >= 0) & (goals[:, 0] <= 1)


def _crowd_and_outliers(rng, crowd=900, outliers=100):
    """A crowd of achieved goals at one cell and a tenth of them spread far apart."""
    spread = np.stack([np.arange(outliers) * 3 + 20, np.zeros(outliers, np.int64)], axis=1)
    return np.concatenate([np.zeros((crowd, 2), np.int64), spread])


def test_the_least_dense_candidate_is_pursued_never_the_crowd():
    goals = MinDensityGoals(_Cells(), np.random.default_rng(0))
    kept = _crowd_and_outliers(np.random.default_rng(1))
    goals.observe({"achieved_goal": kept})
    assert len(goals) == len(kept)
    rng = np.random.default_rng(2)
    drawn = np.array([goals.sample(rng) for _ in range(30)])
    assert drawn.dtype == np.int64  # a cell, as the queue's goals are
    assert np.all(drawn[:, 0] >= 20)  # a lone outlier, never a goal of the crowd at (0, 0)
    assert len(set(map(tuple, drawn))) > 5  # and not always one: the candidates are drawn afresh
    assert goals.goals.shape == (30, 2) and np.all(goals.errors > -goals.log_density(np.zeros((1, 2)))[0])


def test_only_achieved_goals_inside_a_bounded_goal_space_become_candidates():
    goals = MinDensityGoals(_Box(), np.random.default_rng(0))
    inside = np.random.default_rng(1).uniform(0, 1, (50, 2))
    goals.observe({"achieved_goal": np.concatenate([inside, [[5.0, 0.0], [-3.0, 1.0]]])})
    assert len(goals) == 50
    chosen = goals.choose(np.random.default_rng(3), n=20)
    assert np.all((chosen[:, 0] >= 0) & (chosen[:, 0] <= 1))


def test_the_cutoff_passes_over_goals_pi_g_cannot_reach_and_takes_the_best_valued_if_none_pass():
    # pi_g's value (FetchReach's scale, -1 a step): the outliers are 20 steps away, the crowd 1
    def value(obs, g):
        return np.where(g[:, 0] >= 20, -20.0, -1.0)

    cutoff = ValueCutoff(value, (-1.0, 0.0), gamma=0.98, horizon=50)
    goals = MinDensityGoals(_Cells(), np.random.default_rng(0), cutoff)
    goals.observe({"achieved_goal": _crowd_and_outliers(None)})
    chosen = goals.choose(np.random.default_rng(4), obs=np.zeros((8, 3)), n=8)
    assert np.all(chosen[:, 0] == 0)  # the crowd: the only goals above the cut-off of -3

    def far(obs, g):  # no candidate within reach: the one valued most, the nearest outlier
        return -10.0 - g[:, 0].astype(float)

    goals.cutoff = ValueCutoff(far, (-1.0, 0.0), gamma=0.98, horizon=50)
    goals.observe({"achieved_goal": np.stack([np.arange(1, 200) * 2, np.zeros(199, np.int64)], axis=1)})
    rng = np.random.default_rng(5)
    candidates_seen = goals._kept[np.random.default_rng(5).integers(0, len(goals), (1, CANDIDATES))]
    chosen = goals.choose(rng, obs=np.zeros((1, 3)))
    assert chosen[0, 0] == candidates_seen[0, :, 0].min()


def test_the_cutoff_moves_as_mega_s_with_pi_g_s_success_and_reads_the_env_s_reward_scale():
    cutoff = ValueCutoff(lambda o, g: np.zeros(len(g)), (-1.0, 0.0), gamma=0.98, horizon=50)
    floor = -(1 - 0.98 ** 40) / (1 - 0.98)
    assert cutoff.cutoff == -3.0 and cutoff.floor == pytest.approx(floor)
    values = np.array([-30.0, -2.0])
    cutoff.record([True] * 9)
    cutoff.adapt(values)
    assert cutoff.cutoff == -3.0  # 10 pursued episodes make a verdict, not 9
    cutoff.record([True])
    cutoff.adapt(values)
    assert cutoff.cutoff == -4.0  # reached at least 70% of them: further goals are let in
    cutoff.record([False] * 10)
    cutoff.adapt(values)
    assert cutoff.cutoff == -3.0  # at most 30%: back, never above the start
    cutoff.record([False] * 10)
    cutoff.adapt(values)
    assert cutoff.cutoff == -3.0
    # PointMaze's reward, 1 at the goal and 0 elsewhere: Q = 0 is 'never arrives', -1/(1 - gamma) on MEGA's scale
    paid = ValueCutoff(lambda o, g: np.array([0.0, 1 / 0.02]), (0.0, 1.0), gamma=0.98, horizon=50)
    assert paid.values(None, np.zeros((2, 2))) == pytest.approx([-1 / 0.02, 0.0])


def test_min_density_runs_novelty_pursuit_on_a_maze_reproducibly_and_other_methods_refuse_it():
    import dataclasses

    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.run.driver import explore
    from novelty_pursuit.variants import with_variant

    # MEGA's selection is a row of ours: ours' settings with min-density
    config = with_variant(ExploreConfig(env="empty-room", steps=6000), "novelty-pursuit-min-density")
    first, again = explore(config, progress=False), explore(config, progress=False)
    np.testing.assert_array_equal(first.visits, again.visits)
    np.testing.assert_array_equal(first.queue_goals, again.queue_goals)
    assert first.goal_attempts > 10 and first.queue_goals.shape[1] == 2
    novelty = explore(with_variant(ExploreConfig(env="empty-room", steps=6000), "novelty-pursuit-plus"), progress=False)
    assert not np.array_equal(first.visits, novelty.visits)
    # its heatmap names the variant and its dots as MEGA's draws, not the queue's boundary
    assert (first.label, novelty.label) == ("novelty-pursuit-min-density", "novelty-pursuit-plus")
    assert "min-density" in first.goals_shown and "queue" in novelty.goals_shown
    for method in ("random", "bonus", "novelty-pursuit-counts-oracle"):
        with pytest.raises(NoveltyPursuitError, match="min-density"):
            dataclasses.replace(config, method=method).validate()


def test_min_density_on_a_goal_env_draws_goals_from_the_first_states_under_the_cutoff():
    pytest.importorskip("gymnasium_robotics")
    from novelty_pursuit.config import NoveltyPursuitConfig
    from novelty_pursuit.run.driver import explore
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.goal_config import GOAL_PURSUIT
    from novelty_pursuit.learners.ddpg import DDPGConfig

    config = ExploreConfig(env="gym:FetchReach-v4", steps=1200, learner=DDPGConfig(n_batches=2, hidden=32),
                               pursuit=NoveltyPursuitConfig(**GOAL_PURSUIT, goal_selection="min-density"),
                               pi_g_shaping="none")  # MEGA's sparse reward, whose value the cut-off reads
    first, again = explore(config, progress=False), explore(config, progress=False)
    np.testing.assert_array_equal(first.visits, again.visits)
    assert first.goal_attempts > 0
    low, high = np.array([1.0, 0.45, 0.45]), np.array([1.5, 1.05, 0.65])  # A.3's table box
    assert np.all((first.queue_goals >= low) & (first.queue_goals <= high))


def test_min_density_keeps_mega_s_value_cutoff():
    from novelty_pursuit.config import NoveltyPursuitConfig
    from novelty_pursuit.pursuit.goal_selection import goal_tracker

    cutoff = ValueCutoff(lambda obs, goals: np.zeros(len(goals)), (-1.0, 0.0), 0.98, 50)
    kept = goal_tracker(NoveltyPursuitConfig(goal_selection="min-density"), None, None, 0, cutoff)
    assert kept.cutoff is cutoff
