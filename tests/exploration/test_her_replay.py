import numpy as np

from novelty_pursuit.learners.her_replay import EpisodeReplay


def _replay(episodes=3, horizon=5):
    replay = EpisodeReplay(capacity=episodes * horizon, horizon=horizon, obs_dim=1, goal_dim=1, action_dim=1)
    for e in range(episodes):
        steps = np.arange(horizon + 1, dtype=np.float32)
        # achieved goal = 100 * episode + step: the value names where it came from
        replay.add(steps[None, :, None] + 100 * e, (steps + 100 * e)[None, :, None],
                   np.full((1, horizon, 1), -1.0, np.float32), np.zeros((1, horizon, 1), np.float32))
    return replay


def _reward(achieved, goal):
    return -(np.abs(achieved - goal).sum(-1) > 0.5).astype(np.float32)


def test_relabelled_goals_come_from_later_in_the_same_episode_never_across_its_end():
    replay = _replay()
    batch = replay.sample(5000, np.random.default_rng(0), replay_k=4, compute_reward=_reward)
    relabelled = batch["goal_t"] >= 0
    assert 0.75 < relabelled.mean() < 0.85  # k = 4: a share 4/5
    goal = batch["goal"][relabelled, 0]
    episode, t, goal_t = batch["episode"][relabelled], batch["t"][relabelled], batch["goal_t"][relabelled]
    np.testing.assert_array_equal(goal // 100, episode)  # the episode's own achieved goals
    assert np.all(goal_t >= t + 1) and np.all(goal_t <= replay.horizon)
    np.testing.assert_array_equal(goal % 100, goal_t)
    assert np.all(batch["goal"][~relabelled, 0] == -1.0)  # the rest keep their desired goal


def test_the_last_transition_is_relabelled_with_the_next_achieved_goal_and_rewarded():
    replay = _replay()
    batch = replay.sample(5000, np.random.default_rng(1), replay_k=4, compute_reward=_reward)
    last = (batch["t"] == replay.horizon - 1) & (batch["goal_t"] >= 0)
    assert last.any()
    np.testing.assert_array_equal(batch["goal_t"][last], replay.horizon)
    assert np.all(batch["reward"][last] == 0.0)  # the goal is the state it reached: success
    # every future goal t' is drawn: t' = t + 1 (reached, reward 0) and later ones (reward -1)
    first = (batch["t"] == 0) & (batch["goal_t"] >= 0)
    assert set(batch["goal_t"][first]) == set(range(1, replay.horizon + 1))
    np.testing.assert_array_equal(batch["reward"][first] == 0.0, batch["goal_t"][first] == 1)


def test_the_ring_overwrites_the_oldest_whole_episode():
    replay = _replay(episodes=3, horizon=5)
    replay.size  # 3 episodes fit
    more = np.arange(6, dtype=np.float32)[None, :, None] + 300
    replay.add(more, more, np.full((1, 5, 1), -1.0, np.float32), np.zeros((1, 5, 1), np.float32))
    assert replay.num_episodes == 3 and replay.stored == 4
    assert sorted(replay.achieved[:, 0, 0] // 100) == [1, 2, 3]


def test_n_step_sums_the_episodes_own_discounted_rewards_and_stops_at_its_end():
    import pytest

    horizon, gamma = 5, 0.5
    replay = EpisodeReplay(capacity=2 * horizon, horizon=horizon, obs_dim=1, goal_dim=0, action_dim=1)
    for e in range(2):
        obs = (np.arange(horizon + 1, dtype=np.float32) + 100 * e)[None, :, None]
        rewards = (np.arange(horizon, dtype=np.float32) + 1 + 10 * e)[None]  # episode 1 pays 11..15
        replay.add(obs, np.zeros((1, horizon + 1, 0)), np.zeros((1, horizon, 0)), np.zeros((1, horizon, 1)), rewards)
    one = replay.sample(400, np.random.default_rng(3), 0, None)
    batch = replay.sample(400, np.random.default_rng(3), 0, None, n_step=3, gamma=gamma)
    np.testing.assert_array_equal(batch["t"], one["t"])  # the same draw as one-step
    for e, t, r, nxt, d in zip(batch["episode"], batch["t"], batch["reward"], batch["next_obs"][:, 0],
                               batch["discount"]):
        steps = min(3, horizon - t)
        assert r == pytest.approx(sum(gamma ** k * (t + k + 1 + 10 * e) for k in range(steps)))
        assert nxt == t + steps + 100 * e and d == pytest.approx(gamma ** steps)
    assert {int(t) for t in batch["t"]} == set(range(horizon))  # the end of the episode cuts some sums
    with pytest.raises(ValueError, match="n-step"):
        _replay().sample(4, np.random.default_rng(0), 4, _reward, n_step=3, gamma=gamma)
