import numpy as np
import pytest
import torch

from novelty_pursuit.learners.ddpg import DDPG, DDPGConfig, Normalizer, actor_loss, critic_targets, return_range


def test_critic_targets_clip_to_the_return_range_of_sparse_rewards():
    gamma = 0.98
    lo, hi = return_range((-1.0, 0.0), gamma)
    assert (lo, hi) == pytest.approx((-50.0, 0.0))  # baselines: [-1/(1 - gamma), 0]
    reward = torch.tensor([-1.0, 0.0, -1.0, 0.0])
    next_q = torch.tensor([-10.0, 3.0, -80.0, -2.0])
    y = critic_targets(reward, next_q, gamma, (lo, hi))
    # by hand: -1 - 9.8 = -10.8; 0 + 2.94 -> 0 (positive clipped); -1 - 78.4 -> -50; 0 - 1.96
    np.testing.assert_allclose(y.numpy(), [-10.8, 0.0, -50.0, -1.96], rtol=1e-6)


def test_positive_rewards_clip_to_their_own_return_range():
    assert return_range((-0.02, 1.0), 0.98) == pytest.approx((-1.0, 50.0))


def test_actor_loss_is_minus_q_plus_the_action_penalty_averaged_over_batch_and_dims():
    q_pi = torch.tensor([2.0, -1.0])
    pi = torch.tensor([[0.5, -1.0], [0.0, 2.0]])
    # -mean(q) = -0.5; mean((pi / 2)^2) = (0.0625 + 0.25 + 0 + 1) / 4 = 0.328125
    assert float(actor_loss(q_pi, pi, action_l2=1.0, max_u=2.0)) == pytest.approx(-0.5 + 0.328125)
    assert float(actor_loss(q_pi, pi, action_l2=0.0, max_u=2.0)) == pytest.approx(-0.5)


def test_normalizer_follows_baselines_sums_with_a_count_starting_at_one():
    norm = Normalizer(2, eps=0.01, clip=5.0)
    x = np.array([[1.0, 10.0], [3.0, 10.0]])
    norm.update(x)
    # count 1 + 2 = 3: mean = (4/3, 20/3); var = sumsq/3 - mean^2 = (10/3 - 16/9, 200/3 - 400/9)
    np.testing.assert_allclose(norm.mean, [4 / 3, 20 / 3], rtol=1e-6)
    np.testing.assert_allclose(norm.std, np.sqrt([10 / 3 - 16 / 9, 200 / 3 - 400 / 9]), rtol=1e-5)
    constant = Normalizer(1, eps=0.01)
    constant.update(np.zeros((4, 1)))
    assert constant.std[0] == pytest.approx(0.01)  # never below eps
    far = norm(torch.tensor([[1e6, -1e6]]))
    assert far.tolist() == [[5.0, -5.0]]


def _ddpg(seed=0, **changes):
    torch.manual_seed(seed)  # the networks' initialisation, whatever ran before
    config = DDPGConfig(hidden=16, layers=2, **changes)
    return DDPG(3, 2, 2, 1.0, config, 0.98, (-1.0, 0.0), np.random.default_rng(seed))


def test_acting_without_exploration_is_the_deterministic_actor_inside_the_bounds():
    ddpg = _ddpg()
    obs, goal = np.random.default_rng(1).normal(size=(5, 3)), np.zeros((5, 2))
    a, b = ddpg.act(obs, goal, explore=False), ddpg.act(obs, goal, explore=False)
    np.testing.assert_array_equal(a, b)
    noisy = ddpg.act(np.repeat(obs[:1], 2000, 0), np.zeros((2000, 2)), explore=True)
    assert np.abs(noisy).max() <= 1.0
    # random_eps 0.3 of the actions are uniform over the box, so far from the actor's action
    # more often than Gaussian noise 0.2 alone would put them: exactly, for this actor action,
    # 0.3 P(max_i |u_i - a_i| > 0.5) with u uniform, plus the noise's small share
    far = np.abs(noisy - a[0]).max(axis=1) > 0.5
    inside = np.prod([max(0.0, min(1.0, x + 0.5) - max(-1.0, x - 0.5)) / 2.0 for x in a[0]])
    assert 0.3 * (1.0 - inside) - 0.03 < far.mean() < 0.3 * (1.0 - inside) + 0.06


def test_polyak_update_moves_the_target_by_one_minus_polyak():
    ddpg = _ddpg()
    before = [p.clone() for p in ddpg.target.parameters()]
    with torch.no_grad():
        for p in ddpg.main.parameters():
            p.add_(1.0)
    ddpg.update_target()
    for old, new, main in zip(before, ddpg.target.parameters(), ddpg.main.parameters()):
        torch.testing.assert_close(new, 0.95 * old + 0.05 * main)


def test_an_update_lowers_the_critic_error_on_its_batch_and_state_round_trips():
    ddpg = _ddpg()
    rng = np.random.default_rng(0)
    batch = {"obs": torch.tensor(rng.normal(size=(64, 3)), dtype=torch.float32),
             "next_obs": torch.tensor(rng.normal(size=(64, 3)), dtype=torch.float32),
             "goal": torch.tensor(rng.normal(size=(64, 2)), dtype=torch.float32),
             "action": torch.tensor(rng.uniform(-1, 1, size=(64, 2)), dtype=torch.float32),
             "reward": -torch.ones(64)}
    first = ddpg.update(batch)["critic_loss"]
    for _ in range(30):
        last = ddpg.update(batch)["critic_loss"]
    assert last < first
    copy = _ddpg(seed=5)
    copy.load_state_dict(ddpg.state_dict())
    obs, goal = rng.normal(size=(4, 3)), rng.normal(size=(4, 2))
    np.testing.assert_array_equal(copy.act(obs, goal, explore=False), ddpg.act(obs, goal, explore=False))


def test_twin_critics_regress_both_to_the_smaller_target_and_move_the_actor_every_second_step(monkeypatch):
    from novelty_pursuit.learners import ddpg as module

    rng = np.random.default_rng(0)
    batch = {"obs": torch.tensor(rng.normal(size=(32, 3)), dtype=torch.float32),
             "next_obs": torch.tensor(rng.normal(size=(32, 3)), dtype=torch.float32),
             "goal": torch.tensor(rng.normal(size=(32, 2)), dtype=torch.float32),
             "action": torch.tensor(rng.uniform(-1, 1, size=(32, 2)), dtype=torch.float32),
             "reward": torch.zeros(32)}
    plain = _ddpg()
    assert plain.main.critic2 is None
    twin = _ddpg(twin_critics=True)
    # the first critic and the actor are DDPG's own weights: the second is made after them
    for a, b in zip([*plain.main.actor.parameters(), *plain.main.critic.parameters()],
                    [*twin.main.actor.parameters(), *twin.main.critic.parameters()]):
        torch.testing.assert_close(a, b)
    with torch.no_grad():  # the second target critic says -20 everywhere, far below the first
        last = twin.target.critic2[-1]
        last.weight.zero_()
        last.bias.fill_(-20.0)
    seen = []
    original = module.critic_targets
    monkeypatch.setattr(module, "critic_targets", lambda r, q, g, rr: seen.append(q) or original(r, q, g, rr))
    actor = [p.clone() for p in twin.main.actor.parameters()]
    twin.update(batch)  # update 0: critics and actor
    moved = [not torch.equal(a, p) for a, p in zip(actor, twin.main.actor.parameters())]
    actor = [p.clone() for p in twin.main.actor.parameters()]
    twin.update(batch)  # update 1: critics only
    assert any(moved) and all(torch.equal(a, p) for a, p in zip(actor, twin.main.actor.parameters()))
    torch.testing.assert_close(seen[0], torch.full((32,), -20.0))  # min(Q1', Q2') = Q2'
    critic2 = [p.clone() for p in twin.main.critic2.parameters()]
    twin.update(batch)
    assert not all(torch.equal(a, p) for a, p in zip(critic2, twin.main.critic2.parameters()))


def _batch(n=32, seed=0):
    rng = np.random.default_rng(seed)
    return {"obs": torch.tensor(rng.normal(size=(n, 3)), dtype=torch.float32),
            "next_obs": torch.tensor(rng.normal(size=(n, 3)), dtype=torch.float32),
            "goal": torch.tensor(rng.normal(size=(n, 2)), dtype=torch.float32),
            "action": torch.tensor(rng.uniform(-1, 1, size=(n, 2)), dtype=torch.float32),
            "reward": torch.zeros(n)}


def test_targets_move_after_every_gradient_step_with_target_update_step():
    for how in ("cycle", "step"):
        ddpg = _ddpg(target_update=how, step_polyak=0.9)
        before = [p.clone() for p in ddpg.target.parameters()]
        ddpg.update(_batch())
        after = [p.clone() for p in ddpg.target.parameters()]
        if how == "cycle":  # baselines: only update_target moves them, by polyak 0.95
            assert all(torch.equal(a, b) for a, b in zip(before, after))
        else:
            for old, new, main in zip(before, after, ddpg.main.parameters()):
                torch.testing.assert_close(new, 0.9 * old + 0.1 * main)
        ddpg.update_target()
        moved = [not torch.equal(a, b) for a, b in zip(after, ddpg.target.parameters())]
        assert any(moved) == (how == "cycle")  # the per-cycle step is not taken twice


def test_a_state_bound_caps_the_next_states_value_before_discounting():
    # Q' says 10 everywhere, Q says 0; reward 0, gamma 0.98, returns allowed up to 50
    losses = {}
    for bound in (None, 0.0, 2.0):
        ddpg = DDPG(3, 2, 2, 1.0, DDPGConfig(hidden=16, layers=2), 0.98, (-1.0, 1.0), np.random.default_rng(0))
        with torch.no_grad():
            for net, value in ((ddpg.target.critic, 10.0), (ddpg.main.critic, 0.0)):
                net[-1].weight.zero_()
                net[-1].bias.fill_(value)
        batch = _batch()
        if bound is not None:
            batch["return_bound"] = torch.full((32,), bound)
        losses[bound] = ddpg.update(batch)["critic_loss"]
    assert losses[None] == pytest.approx(9.8 ** 2, rel=1e-5)  # y = 0.98 x 10
    assert losses[0.0] == pytest.approx(0.0, abs=1e-10) and losses[2.0] == pytest.approx(1.96 ** 2, rel=1e-5)


def test_an_n_step_batch_bootstraps_with_its_own_discount():
    ddpg = DDPG(3, 2, 2, 1.0, DDPGConfig(hidden=16, layers=2), 0.98, (-1.0, 1.0), np.random.default_rng(0))
    with torch.no_grad():  # Q' says 10 everywhere, Q says 0
        for net, value in ((ddpg.target.critic, 10.0), (ddpg.main.critic, 0.0)):
            net[-1].weight.zero_()
            net[-1].bias.fill_(value)
    batch = {**_batch(), "discount": torch.tensor([0.5, 0.25]).repeat(16)}
    # y = 0.5 x 10 and 0.25 x 10, half the batch each
    assert ddpg.update(batch)["critic_loss"] == pytest.approx((25.0 + 6.25) / 2, rel=1e-5)


def test_the_cycle_schedule_keeps_baselines_pace_per_environment_step_on_longer_episodes():
    fetch = DDPGConfig()
    assert fetch.for_horizon(50) is fetch  # FetchReach's 50 steps: baselines' schedule as written
    maze = fetch.for_horizon(300)  # PointMaze's U-maze: a cycle is 6 times as many steps
    assert maze.n_batches == 240
    # per environment step, the targets keep what baselines' keep on FetchReach: 0.95 per 4 x 50 steps
    assert maze.polyak ** (1 / (4 * 300)) == pytest.approx(fetch.polyak ** (1 / (4 * 50)))
    assert DDPGConfig(schedule_horizon=0).for_horizon(300) == DDPGConfig(schedule_horizon=0)
    assert DDPGConfig(n_batches=1).for_horizon(20).n_batches == 1  # never below one update


def test_a_learner_built_for_an_env_takes_the_horizons_updates_per_cycle():
    from novelty_pursuit.learners.agents import ReplayDDPG
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter

    counts = {}
    for schedule in (50, 0):
        adapter = GoalEnvAdapter("gym:PointMaze_UMaze-v3")
        try:
            cfg = DDPGConfig(hidden=16, layers=1, batch_size=8, n_batches=4, schedule_horizon=schedule)
            agent = ReplayDDPG.for_env(adapter, cfg, 0.98, adapter.reward_range, np.random.default_rng(0),
                                       np.random.default_rng(1))
            rng = np.random.default_rng(2)
            T = adapter.horizon
            agent.store(rng.normal(size=(1, T + 1, adapter.obs_dim)), rng.normal(size=(1, T + 1, 2)),
                        rng.normal(size=(1, T, 2)), rng.uniform(-1, 1, (1, T, 2)))
            agent.learn()
            counts[schedule] = agent.ddpg.updates
        finally:
            adapter.close()
    assert counts == {50: 24, 0: 4}  # T = 300: 4 x 300 / 50
