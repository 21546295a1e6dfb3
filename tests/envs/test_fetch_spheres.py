"""The four-sphere FetchReach task of Section 5 / A.3."""

import numpy as np
import pytest

pytest.importorskip("gymnasium_robotics")

from novelty_pursuit.envs.fetch_spheres import SPHERES  # noqa: E402
from novelty_pursuit.envs.goal_env import make_goal_env  # noqa: E402


@pytest.fixture
def env():
    env = make_goal_env("fetch-reach-spheres")
    yield env
    env.close()


def _towards(obs, target):
    return np.r_[np.clip(10 * (target - obs["achieved_goal"]), -1, 1), 0.0]


def test_passes_gymnasiums_checker_and_lasts_fifty_steps(env):
    from gymnasium.utils.env_checker import check_env

    check_env(env.unwrapped, skip_render_check=True)
    env.reset(seed=0)
    for t in range(50):
        *_, terminated, truncated, _ = env.step(np.zeros(4))
        assert not terminated
    assert truncated


def test_idle_episode_returns_minus_one_and_the_flags_say_all_spheres_remain(env):
    obs, _ = env.reset(seed=0)
    assert obs["observation"].shape == (14,) and obs["observation"][-4:].tolist() == [1, 1, 1, 1]
    total = sum(env.step(np.zeros(4))[1] for _ in range(50))
    assert total == pytest.approx(-1.0)


def test_a_caught_sphere_pays_once_and_disappears(env):
    obs, _ = env.reset(seed=0)
    rewards, flags = [], []
    for _ in range(20):  # the nearest sphere (index 1, below the start) and then stay on it
        obs, reward, *_, info = env.step(_towards(obs, SPHERES[1]))
        rewards.append(reward)
        flags.append(obs["observation"][-4:].copy())
    caught = [i for i, r in enumerate(rewards) if r > 0]
    assert len(caught) == 1 and rewards[caught[0]] == 1.0  # +1 once, though the gripper stays there
    assert all(r == pytest.approx(-0.02) for i, r in enumerate(rewards) if i != caught[0])
    assert flags[caught[0]].tolist() == [1, 0, 1, 1] and info["spheres_left"] == 3
    unwrapped = env.unwrapped
    unwrapped._render_callback()  # what rendering draws: the caught sphere hidden, the others shown
    alpha = unwrapped.model.site_rgba[unwrapped._sphere_sites, 3]
    assert alpha.tolist() == [1.0, 0.0, 1.0, 1.0]
    obs, _ = env.reset(seed=1)
    assert obs["observation"][-4:].tolist() == [1, 1, 1, 1]  # every episode starts with four


def test_catching_all_four_returns_at_most_four(env):
    obs, _ = env.reset(seed=0)
    total, left = 0.0, np.ones(4, bool)
    for _ in range(50):
        targets = SPHERES[left] if left.any() else obs["achieved_goal"][None]
        target = targets[np.argmin(np.linalg.norm(targets - obs["achieved_goal"], axis=1))]
        obs, reward, *_, info = env.step(_towards(obs, target))
        total += reward
        left = obs["observation"][-4:] > 0
    assert info["is_success"] and not left.any()
    assert 3.0 < total <= 4.0 - 46 * 0.02 + 1e-9


def test_spheres_in_goal_adds_the_flags_to_the_achieved_goal_and_a_goal_needs_its_flags():
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter

    adapter = GoalEnvAdapter("fetch-reach-spheres", env_kwargs={"spheres_in_goal": True})
    env = adapter.make()
    try:
        assert adapter.goal_dim == 7
        assert adapter.goal_space.low.tolist() == [1.0, 0.45, 0.45, 0, 0, 0, 0]
        assert adapter.goal_space.high.tolist() == [1.5, 1.05, 0.65, 1, 1, 1, 1]
        obs, _ = env.reset(seed=0)
        assert obs["achieved_goal"][3:].tolist() == [1, 1, 1, 1] and obs["desired_goal"].shape == (7,)
        for _ in range(20):
            obs, reward, *_ = env.step(np.r_[np.clip(10 * (SPHERES[1] - obs["achieved_goal"][:3]), -1, 1), 0.0])
        assert obs["achieved_goal"][3:].tolist() == [1, 0, 1, 1]  # sphere 1 caught
        here_before = np.r_[obs["achieved_goal"][:3], 1, 1, 1, 1]  # the same place, all spheres still there
        rewards = adapter.compute_reward(np.stack([obs["achieved_goal"]] * 2),
                                         np.stack([obs["achieved_goal"], here_before]))
        assert rewards.tolist() == [0.0, -1.0]  # reached only with its flags
        key = adapter.goal_space.key(np.stack([obs["achieved_goal"], here_before]))
        assert (key[0] != key[1]).any()  # the queue keeps them apart
    finally:
        env.close()
        adapter.close()
    plain = GoalEnvAdapter("fetch-reach-spheres")
    assert plain.goal_dim == 3 and plain.goal_space.low.tolist() == [1.0, 0.45, 0.45]  # the paper's goal space
    plain.close()


def test_a_gripper_offset_moves_the_start_and_a_plain_reset_restores_fetchreach_s(env):
    """The perturbed starts of the second evaluation: the gripper begins near start + offset."""
    start = env.reset(seed=0)[0]["achieved_goal"]
    for offset in ([0.06, -0.06, 0.06], [-0.06, 0.06, -0.06]):
        moved = env.reset(options={"gripper_offset": np.array(offset)})[0]["achieved_goal"]
        assert np.allclose(moved - start, offset, atol=0.03)
        assert np.all(np.sign(moved - start) == np.sign(offset))
    assert np.array_equal(env.reset()[0]["achieved_goal"], start)


def test_the_perturbed_evaluation_varies_and_the_fixed_one_does_not(tmp_path):
    """The paper's evaluation of the sphere task is one trajectory 20 times (a fixed start, a
    deterministic pi_e); the perturbed one starts each episode elsewhere, seeded, after
    training: the same run gives the same perturbed returns, and the fixed ones are untouched."""
    from novelty_pursuit.config import TrainConfig
    from novelty_pursuit.goal_config import SphereTaskConfig
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.run.driver import train

    def run(jitter, name):
        config = TrainConfig(env="fetch-reach-spheres", method="vanilla", steps=400, eval_interval=400, eval_episodes=4,
                                 final_eval_episodes=8, task=SphereTaskConfig(eval_start_jitter=jitter), learner=DDPGConfig(n_batches=2, hidden=32))
        return train(config, tmp_path / name, progress=False)

    a, b, plain = run(0.08, "a"), run(0.08, "b"), run(0.0, "plain")
    assert len(set(a.evaluations[-1].returns)) == 1  # the paper's kind: one trajectory, repeated
    assert a.perturbed is not None and plain.perturbed is None
    assert a.perturbed.returns == b.perturbed.returns
    assert [e.returns for e in a.evaluations] == [e.returns for e in plain.evaluations]
    assert a.summary()["start_jitter"] == 0.08 and len(a.perturbed.returns) == 8
    fixed, moved = np.array(a.evaluations[-1].starts), np.array(a.perturbed.starts)
    assert len(np.unique(fixed, axis=0)) == 1 and len(np.unique(moved, axis=0)) == 8
    assert np.abs(moved - fixed[0]).max() < 0.08 + 0.03 and np.linalg.norm(moved - fixed[0], axis=1).mean() > 0.03
