import numpy as np
import pytest

from novelty_pursuit.pursuit.goal_queue import NoveltyQueue


def states(positions):
    positions = np.asarray(positions, np.int64)
    return {"achieved_goal": positions, "image": np.zeros((len(positions), 7, 7, 3), np.uint8)}


def offer(queue, positions, errors):
    queue.push(np.asarray(positions), np.asarray(errors, float), states(positions))


def test_entry_and_eviction_of_the_least_novel():
    queue = NoveltyQueue(capacity=3)
    offer(queue, [(1, 1), (2, 1), (3, 1)], [0.5, 0.1, 0.9])
    assert len(queue) == 3
    offer(queue, [(4, 1)], [0.05])  # less novel than every entry: stays out
    assert sorted(map(tuple, queue.goals)) == [(1, 1), (2, 1), (3, 1)]
    offer(queue, [(5, 1)], [0.3])  # evicts (2, 1), the least novel
    assert sorted(map(tuple, queue.goals)) == [(1, 1), (3, 1), (5, 1)]
    offer(queue, [(6, 1), (7, 1)], [2.0, 1.0])  # two newcomers evict the two weakest
    assert sorted(map(tuple, queue.goals)) == [(3, 1), (6, 1), (7, 1)]


def test_a_queued_cell_is_updated_not_duplicated():
    queue = NoveltyQueue(capacity=3)
    offer(queue, [(1, 1), (1, 1), (2, 2)], [0.5, 0.7, 0.2])
    assert len(queue) == 2
    goals = [tuple(g) for g in queue.goals]
    assert queue.errors[goals.index((1, 1))] == pytest.approx(0.7)  # the batch's most novel sample of the cell
    offer(queue, [(2, 2)], [0.01])  # a full-queue update of a queued cell is still taken
    assert queue.errors[[tuple(g) for g in queue.goals].index((2, 2))] == pytest.approx(0.01)


def test_the_most_novel_duplicate_of_a_batch_is_kept_whatever_the_order():
    for order in ([5.0, 0.1], [0.1, 5.0]):
        queue = NoveltyQueue(capacity=3)
        positions = [(1, 1), (1, 1)]
        images = np.zeros((2, 7, 7, 3), np.uint8)
        images[int(np.argmax(order)), 0, 0, 0] = 9  # mark the more novel sample's observation
        queue.push(np.asarray(positions), np.asarray(order), {"achieved_goal": np.asarray(positions), "image": images})
        assert queue.errors.tolist() == [5.0]
        assert next(iter(queue._entries.values()))[1]["image"][0, 0, 0] == 9


def test_refresh_recomputes_errors_with_the_estimator():
    queue = NoveltyQueue(capacity=5)
    offer(queue, [(1, 1), (2, 1)], [9.0, 9.0])
    queue.refresh(lambda s: s["achieved_goal"][:, 0].astype(float) * 10)
    assert sorted(queue.errors) == [10.0, 20.0]


def test_softmax_probabilities_are_exact():
    queue = NoveltyQueue(capacity=4, temperature=0.5)
    errors = np.array([1.0, 2.0, 3.0, 6.0])
    offer(queue, [(1, 1), (2, 1), (3, 1), (4, 1)], errors)
    order = np.argsort([tuple(g) for g in queue.goals], axis=0)[:, 0]
    z = (errors - errors.mean()) / errors.std()
    expected = np.exp(z / 0.5) / np.exp(z / 0.5).sum()
    np.testing.assert_allclose(queue.probabilities()[order], expected, rtol=1e-12)
    assert queue.probabilities().argmax() == list(map(tuple, queue.goals)).index((4, 1))


def test_sampling_follows_the_softmax_not_the_argmax():
    queue = NoveltyQueue(capacity=4, temperature=1.0)
    offer(queue, [(1, 1), (2, 1), (3, 1), (4, 1)], [1.0, 2.0, 3.0, 4.0])
    p = queue.probabilities()
    rng = np.random.default_rng(0)
    draws = 20_000
    goals = [tuple(g) for g in queue.goals]
    observed = np.bincount([goals.index(tuple(queue.sample(rng))) for _ in range(draws)], minlength=4)
    chi2 = ((observed - draws * p) ** 2 / (draws * p)).sum()
    assert chi2 < 16.27  # chi-square, 3 degrees of freedom, p = 0.001
    assert observed.min() > 0  # the least novel entry is drawn too: not greedy


def test_bad_settings_and_empty_queue():
    with pytest.raises(ValueError):
        NoveltyQueue(capacity=0)
    with pytest.raises(ValueError):
        NoveltyQueue(temperature=0)
    with pytest.raises(ValueError):
        NoveltyQueue().sample(np.random.default_rng(0))


def test_an_empty_queue_has_no_goals_rather_than_failing():
    queue = NoveltyQueue(capacity=3)
    assert queue.goals.shape == (0, 0) and queue.errors.shape == (0,) and queue.states() == []
