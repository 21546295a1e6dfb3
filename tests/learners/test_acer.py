"""Each piece of ACER's loss against a small case computed by hand."""

import numpy as np
import pytest
import torch

from novelty_pursuit.learners.buffers import rollout_to_torch
from novelty_pursuit.learners.acer import (
    ACER, ACERConfig, policy_objective, retrace_targets, trust_region_projection,
)
from novelty_pursuit.learners.networks import MazeNet


def t(values, dtype=torch.float32):
    return torch.tensor(values, dtype=dtype)


def test_retrace_over_a_trajectory_with_a_terminal_step():
    # gamma 0.5; the episode terminates at t = 1, so step 0's target ends there and step 2
    # bootstraps from V(s_3) = 4.
    rewards, q_taken = t([[1.0, 2.0, 3.0]]), t([[1.0, 2.0, 1.0]])
    values, rho_bar = t([[0.5, 1.0, 1.5, 4.0]]), t([[1.0, 0.5, 1.0]])
    ends = t([[False, True, False]], torch.bool)
    q_ret = retrace_targets(rewards, q_taken, values, rho_bar, ends, torch.zeros(1, 3), gamma=0.5)
    # t=2: 3 + 0.5*4 = 5.  t=1: 2 (terminal).  t=0: 1 + 0.5*(0.5*(2 - 2) + 1.0) = 1.5.
    assert q_ret.tolist() == [[1.5, 2.0, 5.0]]


def test_retrace_weights_the_correction_by_rho_bar():
    rewards, q_taken = t([[0.0, 1.0]]), t([[0.0, 3.0]])
    values, ends = t([[0.0, 2.0, 10.0]]), t([[False, False]], torch.bool)
    q_ret = retrace_targets(rewards, q_taken, values, t([[1.0, 0.25]]), ends, torch.zeros(1, 2), gamma=0.5)
    # t=1: 1 + 0.5*10 = 6.  t=0: 0 + 0.5*(0.25*(6 - 3) + 2) = 1.375.
    assert q_ret.tolist() == [[1.375, 6.0]]


def test_retrace_bootstraps_from_the_final_observation_after_truncation():
    rewards, q_taken = t([[1.0, 2.0, 3.0]]), t([[1.0, 2.0, 1.0]])
    values, rho_bar = t([[0.5, 1.0, 1.5, 4.0]]), t([[1.0, 0.5, 1.0]])
    ends = t([[False, True, False]], torch.bool)
    end_values = t([[0.0, 3.0, 0.0]])  # V(final obs) of the truncated episode
    q_ret = retrace_targets(rewards, q_taken, values, rho_bar, ends, end_values, gamma=0.5)
    # t=1: 2 + 0.5*3 = 3.5.  t=0: 1 + 0.5*(0.5*(3.5 - 2) + 1) = 1.875.
    assert q_ret.tolist() == [[1.875, 3.5, 5.0]]


def test_truncated_importance_weight_and_bias_correction():
    # Two actions; pi = (0.5, 0.5), mu = (0.04, 0.96): rho = (12.5, 0.5208).
    probs = t([[0.5, 0.5]]).requires_grad_(True)
    mu, actions = t([[0.04, 0.96]]), torch.tensor([0])
    q, q_ret = t([[2.0, 0.0]]), t([3.0])  # V = 1, so Q_ret - V = 2 and Q - V = (1, -1)
    loss, parts = policy_objective(probs, mu, actions, q, q_ret, truncation_c=10.0, entropy_coef=0.0)
    log_half = np.log(0.5 + 1e-6)
    # loss_f = -min(10, 12.5) * 2 * log pi(a0) = -20 log 0.5
    assert parts["loss_f"].item() == pytest.approx(-20 * log_half, rel=1e-5)
    # loss_bc: only a0 has rho > c: [1 - 10/12.5]_+ * pi(a0) * (Q(a0) - V) = 0.2 * 0.5 * 1
    assert parts["loss_bc"].item() == pytest.approx(-0.1 * log_half, rel=1e-4)
    (grad,) = torch.autograd.grad(loss, probs)
    # d/dpi(a0) = -(20 + 0.1) / pi(a0); a1 has no weight (rho < c, not the taken action).
    assert grad[0, 0].item() == pytest.approx(-20.1 / 0.5, rel=1e-4)
    assert grad[0, 1].item() == pytest.approx(0.0, abs=1e-6)


def test_no_truncation_when_rho_is_below_c():
    probs = t([[0.5, 0.5]])
    _, parts = policy_objective(probs, t([[0.25, 0.75]]), torch.tensor([0]), t([[2.0, 0.0]]), t([3.0]), 10.0, 0.0)
    # rho(a0) = 2: weight 2, and no bias correction.
    assert parts["loss_f"].item() == pytest.approx(-2 * 2 * np.log(0.5 + 1e-6), rel=1e-5)
    assert parts["loss_bc"].item() == pytest.approx(0.0, abs=1e-9)


def test_entropy_term_of_the_objective():
    probs = t([[0.25, 0.75]])
    loss, parts = policy_objective(probs, probs, torch.tensor([0]), t([[1.0, 1.0]]), t([1.0]), 10.0, 0.1)
    entropy = -(0.25 * np.log(0.25) + 0.75 * np.log(0.75))
    assert parts["entropy"].item() == pytest.approx(entropy, rel=1e-4)
    assert loss.item() == pytest.approx(-0.1 * entropy, rel=1e-4)  # zero advantage


def test_trust_region_leaves_a_small_step_alone():
    g, k = t([[2.0, 0.0]]), t([[-1.0, -1.0]])
    assert torch.equal(trust_region_projection(g, k, delta=1.0), g)  # k.g = -2 <= delta


def test_trust_region_projects_onto_the_constraint():
    g, k = t([[-2.0, -1.0]]), t([[-1.0, -1.0]])
    projected = trust_region_projection(g, k, delta=1.0)
    # k.g = 3 > 1: g - (3 - 1)/2 * k = (-1, 0), and then k.g' = delta exactly.
    assert projected[0].tolist() == pytest.approx([-1.0, 0.0], abs=1e-5)
    assert (projected * k).sum().item() == pytest.approx(1.0, abs=1e-5)


def _bandit_batch(n=4, steps=5, rewarded_action=2):
    """One-state batches: the rewarded action earns 1, the others 0, all episodes 1 step long."""
    rng = np.random.default_rng(0)
    actions = rng.integers(0, 4, size=(n, steps))
    return {
        "obs/image": np.ones((n, steps + 1, 7, 7, 3), np.uint8),
        "obs/achieved_goal": np.ones((n, steps + 1, 2), np.int64),
        "final_obs/image": np.zeros((n, steps, 7, 7, 3), np.uint8),
        "final_obs/achieved_goal": np.zeros((n, steps, 2), np.int64),
        "obs/direction": np.zeros((n, steps + 1), np.int64),
        "final_obs/direction": np.zeros((n, steps), np.int64),
        "actions": actions,
        "rewards": (actions == rewarded_action).astype(np.float32),
        "behaviour_probs": np.full((n, steps, 4), 0.25, np.float32),
        "terminated": np.ones((n, steps), bool),
        "truncated": np.zeros((n, steps), bool),
    }


@pytest.mark.parametrize("trust_region", [True, False])
def test_updates_move_the_policy_and_q_towards_the_rewarded_action(trust_region):
    torch.manual_seed(0)
    # torch's RMSProp (ours): TF1's, whose mean square starts at 1, takes far more than 60 steps here
    acer = ACER(MazeNet(4, coordinate_scale=18), ACERConfig(entropy_coef=0.01, trust_region=trust_region,
                                                            rmsprop_form="torch"))
    batch = rollout_to_torch(_bandit_batch())
    obs = {k: v[:1, 0] for k, v in batch["obs"].items()}
    before = acer.action_probs(obs)[0, 2].item()
    for _ in range(60):
        acer.update(batch, learning_rate=1e-3)
    assert acer.action_probs(obs)[0, 2].item() > max(0.5, before + 0.2)
    q = acer.model(obs)[1][0]
    assert q.argmax().item() == 2 and q[2].item() == pytest.approx(1.0, abs=0.2)


def test_average_network_follows_the_model_by_polyak_averaging():
    torch.manual_seed(0)
    acer = ACER(MazeNet(4, coordinate_scale=18), ACERConfig(average_decay=0.9))
    before = [p.clone() for p in acer.average_model.parameters()]
    acer.update(rollout_to_torch(_bandit_batch()), learning_rate=1e-3)
    for old, avg, new in zip(before, acer.average_model.parameters(), acer.model.parameters()):
        assert torch.allclose(avg, 0.9 * old + 0.1 * new, atol=1e-6)
    assert not any(p.requires_grad for p in acer.average_model.parameters())


def test_config_rejects_bad_numbers():
    from novelty_pursuit.errors import NoveltyPursuitError

    for bad in ({"gamma": 1.0}, {"num_envs": 0}, {"learning_rate": -1.0}, {"lr_schedule": "cosine"},
                {"replay_ratio": -1.0}):
        with pytest.raises(NoveltyPursuitError):
            ACERConfig(**bad).validate()


def test_acting_switches_onednn_off_only_inside_and_computes_the_same_policy():
    model = MazeNet(4, 16.0)
    acer = ACER(model, ACERConfig())
    seen = []
    original = model.policy_logits
    model.policy_logits = lambda obs: (seen.append(torch.backends.mkldnn.enabled), original(obs))[1]
    rng = np.random.default_rng(0)
    obs = {"image": torch.as_tensor(rng.integers(0, 6, (4, 7, 7, 3), dtype=np.uint8)),
           "achieved_goal": torch.as_tensor(rng.integers(1, 16, (4, 2))),
           "direction": torch.as_tensor(rng.integers(0, 4, (4,)))}
    probs = acer.action_probs(obs)
    assert seen == [False]
    assert torch.backends.mkldnn.enabled  # training's large batches keep oneDNN
    with torch.no_grad():
        reference = torch.softmax(original(obs), -1)  # oneDNN on
    torch.testing.assert_close(probs, reference, rtol=0, atol=1e-6)


def test_tf1_rmsprop_matches_tensorflow_1s_update_rule():
    """TF1: ms starts at 1, ms <- a ms + (1 - a) g^2, w <- w - lr g / sqrt(ms + eps); torch's
    first step is a sign step of about 10 lr where TF1's is about lr g."""
    import torch

    from novelty_pursuit.learners.acer import TF1RMSprop

    lr, alpha, eps = 7e-4, 0.99, 1e-5
    w = torch.nn.Parameter(torch.tensor([1.0, -2.0]))
    opt = TF1RMSprop([w], lr=lr, alpha=alpha, eps=eps)
    ms, expected = torch.ones(2), torch.tensor([1.0, -2.0])
    for g in (torch.tensor([1e-3, -0.5]), torch.tensor([2e-3, 0.25])):
        w.grad = g.clone()
        opt.step()
        ms = alpha * ms + (1 - alpha) * g**2
        expected = expected - lr * g / torch.sqrt(ms + eps)
    torch.testing.assert_close(w.detach(), expected)

    v = torch.nn.Parameter(torch.tensor([1.0]))
    torch_opt = torch.optim.RMSprop([v], lr=lr, alpha=alpha, eps=eps)
    v.grad = torch.tensor([0.1])
    torch_opt.step()
    assert abs(1.0 - float(v.detach())) == pytest.approx(10 * lr, rel=0.01)  # a sign step of 10 lr ...
    u = torch.nn.Parameter(torch.tensor([1.0]))
    u.grad = torch.tensor([0.1])
    TF1RMSprop([u], lr=lr, alpha=alpha, eps=eps).step()
    assert abs(1.0 - float(u.detach())) == pytest.approx(0.1 * lr, rel=0.01)  # ... where TF1 takes lr g


def test_a_cut_bootstraps_the_final_observation_even_where_truncations_do_not():
    """HER's per-step goals cut the trace without an episode end; the cut must bootstrap
    V(s_{t+1}, g_t) whatever ``bootstrap_truncated`` says of time limits."""
    rollout = {**_bandit_batch(), "terminated": np.zeros((4, 5), bool)}
    rollout["final_obs/image"] = np.random.default_rng(0).integers(0, 6, rollout["final_obs/image"].shape, np.uint8)
    flags = np.zeros_like(rollout["truncated"])
    flags[:, 1] = True

    def q_ret(bootstrap_truncated: bool, cut: bool, truncated: bool) -> float:
        torch.manual_seed(1)
        acer = ACER(MazeNet(4, coordinate_scale=18), ACERConfig(bootstrap_truncated=bootstrap_truncated))
        batch = {**rollout, "truncated": flags if truncated else np.zeros_like(flags), **({"cut": flags} if cut else {})}
        return acer.update(rollout_to_torch(batch), 1e-4)["mean_q_ret"]

    cut = q_ret(False, cut=True, truncated=False)
    assert cut == pytest.approx(q_ret(True, cut=False, truncated=True), rel=1e-6)  # the same bootstrap
    assert cut != pytest.approx(q_ret(False, cut=False, truncated=True), rel=1e-3)  # not 0 as for time limits here
    assert cut != pytest.approx(q_ret(False, cut=False, truncated=False), rel=1e-3)  # not through the cut
