"""The bonus baseline (bonus.py): RND on the observation the policy reads, one definition for
the ACER and DDPG families, and the achieved-goal variant as a row of its own."""

import numpy as np
import pytest

from novelty_pursuit.pursuit.bonus import BONUS_CLIP, ExplorationBonus
from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig
from novelty_pursuit.config import TrainConfig
from novelty_pursuit.variants import with_variant
from novelty_pursuit.envs import resolve_task
from novelty_pursuit.run.collect import RolloutCollector
from novelty_pursuit.run.exploration import make_explorer
from novelty_pursuit.pursuit.novelty import RND


def _bonus_estimator(env: str, **pursuit):
    config = ExploreConfig(env=env, method="bonus", pursuit=NoveltyPursuitConfig(**pursuit)).resolved()
    task = resolve_task(config.env, config.max_episode_steps)
    collector = RolloutCollector(task.make_vector_env(config.learner.num_envs, "sync"), config.learner.rollout_length, 0)
    try:
        explorer = make_explorer(config, collector, task, np.random.default_rng(0), np.random.default_rng(1))
    finally:
        collector.close()
    return explorer.bonus.bonus.estimator


def test_the_bonus_reads_the_policys_observation_and_the_variant_the_achieved_goal():
    assert _bonus_estimator("empty-room").inputs == "image+position"  # A.3's image and coordinates
    # the variant's RND reads novelty-pursuit's own rnd_inputs: ours' one-hot cell
    assert _bonus_estimator("empty-room", bonus_inputs="achieved-goal",
                            rnd_inputs="position-onehot").inputs == "position-onehot"
    variant = with_variant(ExploreConfig(), "bonus-achieved-goal")
    assert (variant.method, variant.pursuit.bonus_inputs, variant.pursuit.rnd_inputs) == (
        "bonus", "achieved-goal", "position-onehot")
    goal = with_variant(TrainConfig(env="fetch-reach-spheres"), "bonus-achieved-goal")
    assert (goal.method, goal.pursuit.bonus_inputs) == ("bonus", "achieved-goal")
    # ours' achieved goal on a goal env is its coordinates; A.5's beta 0.01 there
    assert (goal.pursuit.rnd_inputs, goal.pursuit.bonus_coef) == ("position", 0.01)


def test_on_observations_two_views_of_one_cell_are_two_states_for_the_bonus():
    """The paper's bonus scores observations: after one cell is seen facing one way, the same
    cell facing another way is still novel; to the achieved-goal variant it is the same state."""
    def views(direction, cell=(2, 8), n=40):  # beside the west wall: facing it or away from it
        from novelty_pursuit.envs import make_env

        env = make_env("empty-room")
        env.reset(seed=0)
        env.agent_pos, env.agent_dir = np.array(cell), direction
        obs = env.gen_obs()
        return {"image": np.repeat(obs["image"][None], n, 0),
                "achieved_goal": np.repeat(obs["achieved_goal"][None], n, 0)}

    seen, turned = views(0), views(2)
    assert not np.array_equal(seen["image"][0], turned["image"][0])
    ratios = {}
    for inputs in ("image+position", "position-onehot"):
        rnd = RND(0, inputs=inputs, grid=(17, 17))
        for _ in range(150):
            rnd.update(seen)
        ratios[inputs] = rnd.novelty(turned).mean() / rnd.novelty(seen).mean()
    assert ratios["image+position"] > 3.0
    assert ratios["position-onehot"] == pytest.approx(1.0)


def test_the_bonus_scores_next_states_before_learning_from_them_and_is_clipped():
    rnd, twin = RND(0, inputs="observation", goal_dim=3), RND(0, inputs="observation", goal_dim=3)
    bonus = ExplorationBonus(rnd, beta=0.5, num_envs=2, gamma=0.9)
    rng = np.random.default_rng(0)
    for _ in range(3):
        states = {"observation": rng.normal(size=(8, 3)).astype(np.float32)}
        expected = twin.novelty(states).reshape(2, 4)  # scored before its update, as the bonus must
        twin.update(states)
        got = bonus(states, (2, 4))
        assert got.shape == (2, 4) and np.all(got >= 0)
        assert np.allclose(got / 0.5, np.minimum(expected / np.sqrt(bonus.normalise.stats.var + 1e-8), BONUS_CLIP))
    familiar = {"observation": np.zeros((8, 3), np.float32)}
    for _ in range(300):  # one state over and over: its bonus and the running std shrink
        bonus(familiar, (2, 4))
    new = {"observation": np.full((8, 3), 3.0, np.float32)}
    assert bonus(new, (2, 4)).max() == pytest.approx(0.5 * BONUS_CLIP)  # far beyond 5 std: clipped


def test_the_sphere_tasks_bonus_reads_its_observation_and_its_reward_is_r_plus_the_bonus(tmp_path):
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.run.goal_env_training import GoalRun

    adapter = GoalEnvAdapter("fetch-reach-spheres")
    try:
        for inputs, kind in (("observation", "observation"), ("achieved-goal", "achieved_goal")):
            state = GoalRun(with_variant(TrainConfig(env="fetch-reach-spheres", steps=400), "bonus" if inputs == "observation"
                                            else "bonus-achieved-goal"), adapter)
            side = state.explorer
            batch, _ = side.collect()
            rewards = side._rewards(batch)
            assert rewards.shape == batch["rewards"].shape
            assert np.all(rewards >= batch["rewards"]) and np.any(rewards > batch["rewards"])
            estimator = side.bonus.estimator
            reads = estimator.inputs if isinstance(estimator, RND) else "achieved_goal"
            assert reads == kind
            state.collector.close()
            state.tester.close()
    finally:
        adapter.close()
