import dataclasses

import numpy as np
import pytest

from novelty_pursuit.pursuit.goal_distance import ExperienceDistance, MetricDistance, metric_distance
from novelty_pursuit.pursuit.goal_rewards import goal_rewards, her_relabel

L1 = MetricDistance("l1")


def test_distances():
    assert metric_distance(np.array([1, 1]), np.array([4, 5]), "l1") == 7
    assert metric_distance(np.array([1, 1]), np.array([4, 5]), "l2") == pytest.approx(5.0)


@pytest.mark.parametrize("metric", ["l1", "l2"])
def test_shaping_rewards_telescope(metric):
    # A.1: sum_t d(ag_t, g) - d(ag_{t+1}, g) = d(ag_1, g) - d(ag_{T+1}, g)
    rng = np.random.default_rng(0)
    moves = np.array([(1, 0), (-1, 0), (0, 1), (0, -1), (0, 0)])  # a maze's moves: one cell at most
    path = np.cumsum(moves[rng.integers(5, size=40)], axis=0) + 9
    goal = np.array([3, 14])
    reward, _ = goal_rewards("shaping", path[:-1], path[1:], np.broadcast_to(goal, path[:-1].shape),
                             MetricDistance(metric))
    assert reward.sum() == pytest.approx(metric_distance(path[0], goal, metric) - metric_distance(path[-1], goal, metric))


def discounted(rewards, gamma):
    return float(sum(gamma**t * r for t, r in enumerate(rewards)))


def walk(*cells):
    cells = np.array(cells)
    return cells[:-1], cells[1:]


def test_potential_shaping_is_the_sparse_return_plus_the_start_potential():
    """Ng et al.: with gamma * Phi(s') - Phi(s), Phi = -d, a path's discounted return is the
    sparse reward's plus d(ag_0, g) minus gamma^T d(ag_T, g): on paths that reach the goal,
    both rank alike (shorter first)."""
    gamma, goal = 0.95, np.array([5, 1])
    paths = {
        "direct": walk((1, 1), (2, 1), (3, 1), (4, 1), (5, 1)),
        "detour": walk((1, 1), (1, 2), (2, 2), (3, 2), (4, 2), (5, 2), (5, 1)),
        "hover": walk((1, 1), (2, 1), (3, 1), (4, 1), (4, 2), (4, 1), (4, 2)),
    }
    returns = {}
    for name, (a, b) in paths.items():
        g = np.broadcast_to(goal, a.shape)
        shaped, _ = goal_rewards("potential", a, b, g, L1, gamma=gamma)
        sparse, reached = goal_rewards("sparse", a, b, g, L1, gamma=gamma)
        left = 0.0 if reached.any() else gamma ** len(a) * float(L1(b[-1], goal))
        assert discounted(shaped, gamma) == pytest.approx(discounted(sparse, gamma) + 4 - left)
        returns[name] = discounted(shaped, gamma)
    assert returns["direct"] > returns["detour"] > returns["hover"]


def test_eq3_under_discounting_prefers_staying_by_a_wall_to_the_detour_around_it():
    """Why Eq. 3 as printed traps pi_g: the goal is 2 cells away through a wall, the path 22
    moves (10 away from it first). Discounted, Eq. 3 values the detour below standing still;
    the potential form values the detour, which reaches the goal, above it."""
    gamma, goal = 0.95, np.array([3, 1])
    down = [(1, y) for y in range(1, 12)]
    detour = walk(*down, (2, 11), *[(3, y) for y in range(11, 0, -1)])
    stay = walk(*[(1, 1)] * (len(detour[0]) + 1))
    ret = {}
    for kind in ("shaping", "potential"):
        for name, (a, b) in (("detour", detour), ("stay", stay)):
            rewards, _ = goal_rewards(kind, a, b, np.broadcast_to(goal, a.shape), L1, gamma=gamma)
            ret[kind, name] = discounted(rewards, gamma)
    assert len(detour[0]) == 22
    assert ret["shaping", "detour"] < ret["shaping", "stay"] == 0.0
    assert ret["potential", "detour"] > ret["potential", "stay"]


def test_sparse_distance_and_reached():
    achieved = np.array([[1, 1], [2, 1]])
    nxt = np.array([[2, 1], [3, 1]])
    goal = np.array([[2, 1], [2, 1]])
    reward, reached = goal_rewards("sparse", achieved, nxt, goal, L1)
    assert reward.tolist() == [1.0, 0.0] and reached.tolist() == [True, False]
    reward, _ = goal_rewards("distance", achieved, nxt, goal, L1)
    assert reward.tolist() == [0.0, -1.0]
    reward, _ = goal_rewards("shaping", achieved, nxt, goal, L1)
    assert reward.tolist() == [1.0, -1.0]
    reward, _ = goal_rewards("potential", achieved, nxt, goal, L1, gamma=0.9)
    assert reward.tolist() == pytest.approx([1.0 + 1.0, 0.0 - 0.9 * 1.0])  # reaching: Phi(goal) = 0, +1 success
    with pytest.raises(ValueError):
        goal_rewards("magic", achieved, nxt, goal, L1)


def timeline(ends, length):
    positions = np.stack([np.arange(length) + 100, np.zeros(length, int)], axis=1)[None]  # unique per step
    episode_end = np.zeros((1, length), bool)
    episode_end[0, ends] = True
    return positions, episode_end


def test_her_never_takes_a_goal_from_another_episode():
    length, segment = 30, 10
    positions, episode_end = timeline([3, 17], length)  # episodes: 0-3, 4-17, 18-29(ongoing)
    valid = np.ones((1, length), bool)
    goals = np.full((1, segment, 2), -1)
    rng = np.random.default_rng(0)
    seen_first, seen_second = set(), set()
    for _ in range(300):
        new = her_relabel(goals, positions, episode_end, valid, segment, 1.0, rng)[0]
        first, second = new[:4, 0], new[4:, 0]
        assert len(set(first)) == 1 and len(set(second)) == 1  # one goal per episode piece
        assert 100 <= first[0] <= 103  # ag_{k+1} for k in the first episode (steps 0-3)
        assert 104 <= second[0] <= 117  # from the second episode, possibly beyond the segment
        seen_first.add(first[0])
        seen_second.add(second[0])
    assert seen_first == {100, 101, 102, 103}  # the last step's achieved goal is a candidate
    assert seen_second == set(range(104, 118))


def test_her_stops_at_the_newest_stored_step_and_respects_the_probability():
    length, segment = 20, 10
    positions, episode_end = timeline([], length)
    valid = np.zeros((1, length), bool)
    valid[0, :12] = True  # only two steps stored beyond the segment
    goals = np.full((1, segment, 2), -1)
    rng = np.random.default_rng(1)
    for _ in range(100):
        new = her_relabel(goals, positions, episode_end, valid, segment, 1.0, rng)[0]
        assert 100 <= new[0, 0] <= 111
    kept = sum((her_relabel(goals, positions, episode_end, valid, segment, 0.25, rng) == -1).all()
               for _ in range(2000))
    assert 0.70 < kept / 2000 < 0.80


def test_her_cuts_where_the_goal_changes_inside_an_episode_only():
    from novelty_pursuit.pursuit.goal_rewards import her_cuts

    goals = np.array([[[1, 1], [1, 1], [2, 1], [3, 3], [3, 3]]])
    ends = np.array([[False, False, True, False, False]])
    # 1 -> 2 after step 1 is a cut; 2 -> 3 after step 2 is an episode end, not a cut
    assert her_cuts(goals, ends).tolist() == [[False, True, False, False, False]]


def _one_way_loop() -> ExperienceDistance:
    """A -> B in one move, back from B to A only around a loop of five moves."""
    d = ExperienceDistance()
    loop = np.array([(1, 1), (2, 1), (2, 2), (2, 3), (1, 3), (1, 2), (1, 1)])  # A=(1,1), B=(2,1)
    d.observe(loop[:-1], loop[1:])
    return d


def test_a_step_whose_way_back_was_never_walked_costs_one_move_not_the_loop():
    d, a, b = _one_way_loop(), np.array([[1, 1]]), np.array([[2, 1]])
    assert d(b, a[0]) == 5  # the experienced path lengthened by 5 in one move
    reward, reached = goal_rewards("shaping", a, b, a, d)
    assert reward.tolist() == [-1.0] and not reached.any()
    back, reached = goal_rewards("shaping", np.array([[1, 2]]), a, a, d)
    assert back.tolist() == [1.0] and reached.all()


def test_a_step_into_a_cell_with_no_path_to_the_goal_reads_as_one_move_further():
    d = _one_way_loop()
    g = np.array([[2, 2]])
    fresh = np.array([[9, 9]])  # a new cell, never left: no experienced path from it
    d.observe(np.array([[2, 2]]), fresh)
    for kind in ("shaping", "distance", "potential"):
        reward, _ = goal_rewards(kind, np.array([[2, 2]]), fresh, g, d)  # at g, then out of it
        assert np.isfinite(reward).all()
    shaping, _ = goal_rewards("shaping", np.array([[1, 1]]), fresh, g, d)
    assert shaping.tolist() == [-1.0]
    unknown_both, _ = goal_rewards("shaping", fresh, fresh + 1, g, d)
    assert unknown_both.tolist() == [0.0]
    distance, _ = goal_rewards("distance", np.array([[1, 1]]), fresh, g, d)
    assert distance.tolist() == [-3.0]  # d(ag_t, g) + 1
    lost, _ = goal_rewards("distance", fresh, fresh + 1, g, d)
    assert lost.tolist() == [-5.0] == [-float(d.farthest(g[0]))]  # nothing known: the farthest distance to g


def _diameter(d: ExperienceDistance) -> float:
    keys = np.array(list(d._index))
    finite = [d(keys, k)[np.isfinite(d(keys, k))].max() for k in keys]
    return float(max(finite))


def test_goal_rewards_stay_bounded_on_any_experienced_graph():
    """Rollouts of a walk on a grid with one-way cells, observed a rollout at a time as pi_g
    sees them (the last step of a rollout leads to a cell not yet left): every shaping term
    lies in [-1, +1] and every distance reward in [-diameter, 0]."""
    rng = np.random.default_rng(0)
    d = ExperienceDistance()
    cell = np.array([5, 5])
    shaping, distance, seen = [], [], [cell]
    for _ in range(60):
        path = [cell]
        for _ in range(20):
            move = [(1, 0), (-1, 0), (0, 1), (0, 1)][rng.integers(4)]  # down more often: many one-way steps
            path.append(np.clip(path[-1] + move, 0, 12))
        path = np.array(path)
        d.observe(path[:-1], path[1:])
        seen += list(path)
        goals = np.array(seen)[rng.integers(len(seen), size=len(path) - 1)]
        shaping += goal_rewards("shaping", path[:-1], path[1:], goals, d)[0].tolist()
        nxt = np.clip(path[1:] + rng.integers(-1, 2, path[1:].shape), 0, 13)  # now and then a cell never seen
        distance += goal_rewards("distance", path[:-1], nxt, goals, d)[0].tolist()
        shaping += goal_rewards("shaping", path[:-1], nxt, goals, d)[0].tolist()
        cell = path[-1]
    shaping, distance = np.array(shaping), np.array(distance)
    assert np.abs(shaping).max() <= 1.0 and (shaping == -1.0).any() and (shaping == 1.0).any()
    assert np.isfinite(distance).all() and distance.min() >= -_diameter(d) and distance.max() <= 0.0


def test_voxel_shaping_follows_the_walked_path_around_a_wall_not_the_straight_line():
    from novelty_pursuit.pursuit.goal_rewards import VoxelShaping

    # a U walked in a continuous plane of unit voxels: up the left arm, across the top, down the
    # right arm; the two arms' bottoms are side by side (a wall between them was never crossed)
    path = [(0.5, 0.5), (0.5, 1.5), (0.5, 2.5), (1.5, 2.5), (2.5, 2.5), (2.5, 1.5), (2.5, 0.5)]
    shaping = VoxelShaping(np.zeros(2), 1.0)
    shaping.observe(np.array([path + path[::-1]], np.float32))
    goal = np.array([2.6, 0.4])  # the right arm's bottom, the voxel of path[-1]
    start = np.array([0.5, 0.5])
    up, into_wall = np.array([0.5, 1.5]), np.array([1.5, 0.5])  # along the U; towards the goal through the wall
    assert shaping(start, up, goal) == 1.0  # the experienced path to the goal shortens by one voxel
    assert shaping(start, into_wall, goal) == -1.0  # never walked there: one voxel further, not nearer
    # a move inside one voxel gains nothing, and every step's term lies in [-1, +1]
    assert shaping(start, start + 0.3, goal) == 0.0
    rng = np.random.default_rng(0)
    a, b = rng.uniform(0, 3, (2, 500, 2))
    terms = shaping(a, b, np.broadcast_to(goal, a.shape))
    assert terms.dtype == np.float32 and terms.min() >= -1.0 and terms.max() <= 1.0


def test_pi_g_samples_the_env_reward_plus_the_shaping_term():
    from novelty_pursuit.pursuit.goal_rewards import VoxelShaping
    from novelty_pursuit.learners.her_replay import EpisodeReplay

    T = 4
    replay = EpisodeReplay(100, T, 1, 2, 1)
    achieved = np.array([[[0.5, 0.5], [0.5, 1.5], [0.5, 2.5], [1.5, 2.5], [2.5, 2.5]]], np.float32)
    replay.add(np.zeros((1, T + 1, 1)), achieved, np.broadcast_to(achieved[:, -1:], (1, T, 2)), np.zeros((1, T, 1)))
    shaping = VoxelShaping(np.zeros(2), 1.0)
    shaping.observe(achieved)

    def sparse(ag, g):
        return (np.linalg.norm(ag - g, axis=-1) <= 0.45).astype(np.float32)

    batch = replay.sample(64, np.random.default_rng(1), 0, sparse, shaping=shaping)  # the desired goal kept
    last = batch["t"] == T - 1
    # every step walks one voxel along the path to the desired goal: +1, and the last one also pays success
    np.testing.assert_array_equal(batch["reward"], np.where(last, 2.0, 1.0))
    plain = replay.sample(64, np.random.default_rng(1), 0, sparse)
    np.testing.assert_array_equal(plain["reward"], last.astype(np.float32))


def test_ours_shapes_pi_g_over_experienced_paths_and_the_paper_row_and_the_her_row_do_not():
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.variants import TABLE1_CHOICES, TABLE1_ROWS, variant_label, with_variant

    # the paper's row: HER's reward alone, as A.5 reports the goal envs; ours shapes it over experienced paths
    assert ExploreConfig(env="gym:FetchReach-v4").pi_g_shaping == "none"
    ours = with_variant(ExploreConfig(env="gym:PointMaze_UMaze-v3"), "novelty-pursuit-plus")
    assert ours.pi_g_shaping == "experience"
    label = "novelty-pursuit-her"
    config = with_variant(ExploreConfig(env="gym:PointMaze_UMaze-v3"), label)
    assert (config.method, config.pi_g_shaping) == ("novelty-pursuit", "none")
    assert config.pursuit.rnd_inputs == ours.pursuit.rnd_inputs != ExploreConfig(env="gym:FetchReach-v4").pursuit.rnd_inputs  # ours' rest
    config.validate()
    # a saved run of each is reported as its row
    assert variant_label(ExploreConfig.from_dict(config.to_dict()).to_dict()) == label
    assert variant_label(ours.to_dict()) == "novelty-pursuit-plus"
    assert variant_label(ExploreConfig(env="gym:PointMaze_UMaze-v3").to_dict()) == "novelty-pursuit"
    # random has no pi_g: its config is the same whatever the default, so its finished runs stay reused
    random = ExploreConfig(env="gym:FetchReach-v4", method="random")
    assert (random.pi_g_shaping, random.shaping_bin_size) == ("none", None)
    assert with_variant(ExploreConfig(env="gym:FetchReach-v4", shaping_bin_size=0.1), "random") == random
    assert label in TABLE1_CHOICES and label not in TABLE1_ROWS  # run where --methods names it
    # a grid maze's pi_g is shaped already (Eq. 3): its runs have no such setting to vary
    with pytest.raises(NoveltyPursuitError, match=f"{label} is no row for four-rooms"):
        with_variant(ExploreConfig(env="four-rooms"), label)


def test_megas_row_keeps_its_sparse_goal_reward_on_a_goal_env_and_applies_on_a_maze():
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.config import ExploreConfig
    from novelty_pursuit.variants import variant_label, with_variant

    label = "novelty-pursuit-min-density"
    goal = with_variant(ExploreConfig(env="gym:FetchReach-v4"), label)
    assert (goal.pursuit.goal_selection, goal.pi_g_shaping) == ("min-density", "none")  # MEGA's value cut-off
    maze = with_variant(ExploreConfig(env="four-rooms"), label)  # no pi_g_shaping there: the rest applies
    assert maze.pursuit.goal_selection == "min-density"
    assert variant_label(goal.to_dict()) == variant_label(maze.to_dict()) == label
    # with the shaping it is no longer MEGA's row but ours
    shaped = dataclasses.replace(goal, pi_g_shaping="experience")
    assert variant_label(shaped.to_dict()) == "novelty-pursuit-plus"
