import numpy as np
import pytest

from novelty_pursuit.buffers import RolloutCollector, TrajectoryReplay, sample_categorical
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
    assert rollout["obs/position"].shape == (2, 7, 2)
    assert rollout["obs/position"][0, :5, 0].tolist() == [1, 2, 3, 4, 1]  # reset after 4 steps
    assert rollout["truncated"][:, 3].tolist() == [True, True]
    assert tuple(rollout["final_obs/position"][0, 3]) == (5, 1)  # where env 0 was when time ran out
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
