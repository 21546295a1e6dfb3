import numpy as np
import pytest

from novelty_pursuit.learners.buffers import TrajectoryReplay
from novelty_pursuit.run.collect import RolloutCollector, sample_categorical
from novelty_pursuit.envs import MazeAction, make_vector_env


def test_sample_categorical_matches_the_probabilities():
    rng = np.random.default_rng(0)
    probs = np.tile([0.1, 0.0, 0.6, 0.3], (200_000, 1))
    counts = np.bincount(sample_categorical(probs, rng), minlength=4) / len(probs)
    assert counts[1] == 0.0  # a zero-probability action is never drawn
    assert counts == pytest.approx([0.1, 0.0, 0.6, 0.3], abs=0.005)


def test_collector_records_rollouts_episodes_and_truncation_observations(corridor):
    envs = make_vector_env(corridor, num_envs=2, max_steps=4)
    collector = RolloutCollector(envs, rollout_length=6, seed=0)
    mu = np.full((2, 4), 0.25, np.float32)
    # Env 0 always moves forward (exit after 5 moves); env 1 always turns (truncated at 4).
    rollout, episodes = collector.collect(lambda obs: (np.array([MazeAction.forward, MazeAction.turn_left]), mu))
    assert rollout["obs/achieved_goal"].shape == (2, 7, 2)
    assert rollout["obs/achieved_goal"][0, :5, 0].tolist() == [1, 2, 3, 4, 1]  # reset after 4 steps
    assert rollout["truncated"][:, 3].tolist() == [True, True]
    assert tuple(rollout["final_obs/achieved_goal"][0, 3]) == (5, 1)  # where env 0 was when time ran out
    assert rollout["rewards"][1].tolist() == pytest.approx([-0.25] * 6)
    assert [(e.env_index, e.step, e.episode_length) for e in episodes] == [(0, 8, 4), (1, 8, 4)]
    assert episodes[0].episode_return == pytest.approx(-1.0)
    assert np.array_equal(rollout["behaviour_probs"], np.broadcast_to(mu, (6, 2, 4)).transpose(1, 0, 2))
    assert collector.env_steps == 12


def _rollout(value, n=2, steps=3):
    return {"actions": np.full((n, steps), value), "obs/x": np.full((n, steps + 1, 1), value)}


def test_replay_keeps_the_newest_rollouts_and_samples_per_env():
    replay = TrajectoryReplay(capacity_transitions=3 * 2 * 3, example=_rollout(0))
    assert replay.capacity == 3
    for value in range(5):
        replay.add(_rollout(value))
    assert replay.num_transitions == 18
    rng = np.random.default_rng(0)
    seen = set()
    for _ in range(200):
        sample = replay.sample(rng)
        assert sample["actions"].shape == (2, 3) and sample["obs/x"].shape == (2, 4, 1)
        for row in sample["actions"]:
            assert len(set(row)) == 1  # one whole trajectory per env row
        seen.update(sample["actions"][:, 0].tolist())
    assert seen == {2, 3, 4}  # rollouts 0 and 1 were evicted


def test_empty_replay_cannot_be_sampled():
    with pytest.raises(ValueError):
        TrajectoryReplay(100, _rollout(0)).sample(np.random.default_rng(0))


def _acting(value, n=2, steps=3, extra=False, width=1):
    rollout = {"actions": np.full((n, steps), value), "behaviour_probs": np.full((n, steps, 2), value / 10),
               "obs/x": np.full((n, steps + 1, width), value)}
    return {**rollout, "goal": np.full((n, steps), -value)} if extra else rollout


def test_a_borrowing_replay_samples_what_a_copying_one_samples_and_writes_nothing_it_borrows():
    """pi_e's replay: pi_g's rollouts by reference, its own copied; alternating
    turns, rings of 4 rollouts through several wraps. Same draws, same samples, and the
    borrowed slots of its storage stay zero (never written)."""
    lender = TrajectoryReplay(4 * 2 * 3, _acting(0, extra=True))
    copying, borrowing = TrajectoryReplay(4 * 2 * 3, _acting(0)), TrajectoryReplay(4 * 2 * 3, _acting(0))
    rngs = np.random.default_rng(7), np.random.default_rng(7)
    for value in range(1, 12):
        if value % 2:  # pi_g's turn: it stores its rollout, pi_e takes it in
            lender.add(_acting(value, extra=True))
            copying.add(_acting(value))
            assert lender.newest_is(_acting(value)) and not lender.newest_is(_acting(value + 1))
            borrowing.borrow(lender)
        else:
            copying.add(_acting(value))
            borrowing.add(_acting(value))
        for _ in range(3):
            a, b = copying.sample(rngs[0]), borrowing.sample(rngs[1])
            assert a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)
    written = np.unique(borrowing._storage["actions"])
    assert set(written.tolist()) <= {0} | set(range(2, 12, 2))  # only pi_e's own rollouts were written
    assert not borrowing._storage["actions"][2:].any()  # into the first 2 of 4 positions: 2 own ones at a time


def test_a_borrowed_rollout_overwritten_in_its_lender_is_refused_not_misread():
    lender = TrajectoryReplay(2 * 2 * 3, _acting(0))
    replay = TrajectoryReplay(2 * 2 * 3, _acting(0))
    lender.add(_acting(1))
    replay.borrow(lender)
    lender.add(_acting(2))
    lender.add(_acting(3))  # the ring of 2 has dropped rollout 1
    with pytest.raises(RuntimeError, match="overwritten"):
        replay.sample(np.random.default_rng(0))
    with pytest.raises(ValueError, match="at least as large"):
        TrajectoryReplay(4 * 2 * 3, _acting(0)).borrow(lender)


def test_a_pickled_replay_keeps_only_what_it_stored_and_samples_as_before():
    import pickle

    lender = TrajectoryReplay(40 * 2 * 3, _acting(0, width=100))
    replay = TrajectoryReplay(40 * 2 * 3, _acting(0, width=100))
    for value in range(1, 7):
        lender.add(_acting(value, width=100))
        replay.borrow(lender) if value % 2 else replay.add(_acting(value, width=100))
    lender2, replay2 = pickle.loads(pickle.dumps((lender, replay)))
    assert replay2._lender is lender2  # the reference survives, to the copy
    assert len(pickle.dumps(lender)) < 0.3 * len(pickle.dumps(lender._storage))  # 6 of its 40 positions
    assert all(v.shape == w.shape for v, w in zip(replay2._storage.values(), replay._storage.values()))
    a, b = replay.sample(np.random.default_rng(1)), replay2.sample(np.random.default_rng(1))
    assert all(np.array_equal(a[k], b[k]) for k in a)
    replay2.add(_acting(9, width=100))  # and it goes on storing where it was
    assert replay2._claimed == 4
