import numpy as np
import pytest

from novelty_pursuit.envs import make_env
from novelty_pursuit.pursuit.novelty import RND, VisitCounts


def observations(cells):
    env = make_env("empty-room")
    env.reset(seed=0)
    images, positions = [], []
    for x, y in cells:
        env.agent_pos, env.agent_dir = np.array((x, y)), 0
        obs = env.gen_obs()
        images.append(obs["image"])
        positions.append(obs["achieved_goal"])
    return {"image": np.stack(images), "achieved_goal": np.stack(positions)}


def test_rnd_error_of_a_familiar_state_falls_below_unseen_states():
    rnd = RND(seed=0)
    familiar = observations([(2, 2), (3, 2), (2, 3)] * 27)  # 81 states, like one rollout
    unseen = observations([(15, 15), (16, 12), (12, 16), (9, 14), (14, 9)])
    before = rnd.novelty({k: v[:3] for k, v in familiar.items()}).mean()
    for _ in range(200):
        rnd.update(familiar)
    seen_error = rnd.novelty({k: v[:3] for k, v in familiar.items()}).max()
    assert seen_error < 0.2 * before
    assert seen_error < rnd.novelty(unseen).min()


def test_rnd_is_seeded():
    obs = observations([(5, 5), (6, 6)])
    assert np.array_equal(RND(seed=3).novelty(obs), RND(seed=3).novelty(obs))
    assert not np.array_equal(RND(seed=3).novelty(obs), RND(seed=4).novelty(obs))


def test_counts_novelty_decreases_with_visits():
    counts = VisitCounts(width=5, height=5)
    obs = {"achieved_goal": np.array([[1, 1], [1, 1], [1, 1], [2, 3]])}
    counts.update(obs)
    assert counts.counts[1, 1] == 3 and counts.counts[3, 2] == 1
    novelty = counts.novelty({"achieved_goal": np.array([[1, 1], [2, 3], [4, 4]])})
    np.testing.assert_allclose(novelty, [1 / 2, 1 / np.sqrt(2), 1.0])


def test_rnd_statistics_count_each_batch_once():
    rnd = RND(seed=0)
    batch = observations([(2, 2), (3, 2), (2, 3), (4, 4)] * 20)  # 80 states, one rollout
    rnd.novelty(batch)  # scoring before the first update does not count the batch
    rnd.update(batch)
    assert rnd.obs_stats.count == pytest.approx(80, abs=1e-3)
    rnd.update(batch)
    assert rnd.obs_stats.count == pytest.approx(160, abs=1e-3)


def test_rnd_weights_are_not_the_policy_networks_under_the_same_seed():
    import torch

    from novelty_pursuit.learners.networks import build_model

    torch.manual_seed(0)
    rnd = RND(seed=0)
    torch.manual_seed(0)
    policy = build_model(make_env("empty-room"))
    assert rnd.target.cnn[0].weight.shape == policy.cnn[0].weight.shape
    assert not torch.equal(rnd.target.cnn[0].weight, policy.cnn[0].weight)


def test_position_rnd_also_learns_familiar_cells_and_ignores_the_view():
    rnd = RND(seed=0, inputs="position")
    familiar = observations([(2, 2), (3, 2), (2, 3)] * 27)
    unseen = observations([(15, 15), (16, 12), (12, 16), (9, 14), (14, 9)])
    for _ in range(200):
        rnd.update(familiar)
    assert rnd.novelty({k: v[:3] for k, v in familiar.items()}).max() < rnd.novelty(unseen).min()
    turned = {**familiar, "image": familiar["image"][::-1].copy()}  # other views of the same cells
    np.testing.assert_array_equal(rnd.novelty(turned), rnd.novelty(familiar))


def test_onehot_features_are_one_one_hot_vector_per_coordinate():
    from novelty_pursuit.pursuit.novelty import rnd_features

    features = rnd_features({"achieved_goal": np.array([[1, 2], [4, 0]])}, "position-onehot", grid=(5, 3))
    expected = np.zeros((2, 8), np.float32)
    expected[0, [1, 5 + 2]] = 1.0
    expected[1, [4, 5 + 0]] = 1.0
    np.testing.assert_array_equal(features, expected)
    with pytest.raises(ValueError, match="grid"):
        RND(seed=0, inputs="position-onehot")


def test_onehot_rnd_ranks_a_busy_corner_below_rarely_seen_cells():
    # The corner is at the edge of the coordinate range, where 0.3.0's coordinate RND kept
    # busy cells queued (docs/methods.md, Figure 7); on one-hot inputs it has no edge.
    rnd = RND(seed=0, inputs="position-onehot", grid=(18, 18))
    corner = observations([(1, 1), (2, 1), (1, 2)] * 25)
    rare = observations([(9, 8), (8, 10), (12, 9), (10, 12), (14, 13)])
    for _ in range(150):
        rnd.update({k: np.concatenate([corner[k], rare[k][_ % 5:_ % 5 + 1]]) for k in corner})
    assert rnd.novelty({k: v[:3] for k, v in corner.items()}).max() < rnd.novelty(rare).min()
