"""Discrete-action ACER (Wang et al. 2017, "Sample Efficient Actor-Critic with Experience
Replay"), configured as the paper's Table 3.

The loss follows the reference implementation the paper used (OpenAI baselines' ACER):
- Retrace targets Q_ret (Wang et al. Eq. 5) with truncated weights rho_bar = min(1, rho);
- the truncated importance-weighted policy gradient min(c, rho_i) (Q_ret - V) plus the
  bias-correction term sum_a [1 - c/rho_a]_+ pi(a) (Q(a) - V) (Wang et al. Eq. 9);
- an entropy bonus and a Q regression to Q_ret;
- the efficient trust-region update (Wang et al. Section 3.3): the policy gradient with
  respect to the distribution statistics is projected so that its inner product with the
  gradient of KL(pi_avg || pi) is at most delta, pi_avg being a Polyak-averaged policy.

A rollout batch is a dict of tensors with leading dims ``[N envs, T steps]``; see
``update`` for the keys.
"""

from __future__ import annotations

import contextlib
import copy

import torch
import torch.nn.functional as F
from torch import nn

from novelty_pursuit.config import ACERConfig  # defined there; importable from here as before
from novelty_pursuit.networks import device_of, to_device

_EPS = 1e-6  # baselines ACER's eps inside logs and divisions


class TF1RMSprop(torch.optim.Optimizer):
    """RMSProp as TensorFlow 1's ``tf.train.RMSPropOptimizer`` computes it, which baselines'
    ACER (and so the paper, A.5) used: the mean square starts at 1, not 0, and epsilon sits
    inside the square root. ms <- alpha ms + (1 - alpha) g^2; w <- w - lr g / sqrt(ms + eps).

    torch's RMSprop starts at 0, so its first step is about lr * g / |g| * 10 (a sign step
    ten times the learning rate) where TF1's is about lr * g, and TF1's stays damped for the
    first few hundred updates while the mean square decays from 1 towards g^2."""

    def __init__(self, params, lr: float, alpha: float = 0.99, eps: float = 1e-5):
        super().__init__(params, {"lr": lr, "alpha": alpha, "eps": eps})

    @torch.no_grad()
    def step(self, closure=None):
        for group in self.param_groups:
            for p in group["params"]:
                if p.grad is None:
                    continue
                state = self.state[p]
                if not state:
                    state["square_avg"] = torch.ones_like(p, memory_format=torch.preserve_format)
                square_avg = state["square_avg"]
                square_avg.mul_(group["alpha"]).addcmul_(p.grad, p.grad, value=1 - group["alpha"])
                p.addcdiv_(p.grad, square_avg.add(group["eps"]).sqrt_(), value=-group["lr"])
        return None


@contextlib.contextmanager
def onednn(enabled: bool):
    """Switch PyTorch's oneDNN (MKL-DNN) CPU kernels on or off inside the block; numbers
    differ between the two only in the last bits."""
    before = torch.backends.mkldnn.enabled
    torch.backends.mkldnn.enabled = enabled
    try:
        yield
    finally:
        torch.backends.mkldnn.enabled = before


def retrace_targets(
    rewards: torch.Tensor,
    q_taken: torch.Tensor,
    values: torch.Tensor,
    rho_bar: torch.Tensor,
    episode_end: torch.Tensor,
    end_values: torch.Tensor,
    gamma: float,
) -> torch.Tensor:
    """Q_ret for every step of ``[N, T]`` trajectories (Wang et al. Eq. 5).

    ``values`` is ``[N, T+1]``: V(s_t) = sum_a pi(a|s_t) Q(s_t, a), the last column the
    bootstrap V(s_T). Going backwards, ``Q_ret = r_t + gamma * Q_ret`` and then
    ``Q_ret <- rho_bar_t (Q_ret - Q(s_t, a_t)) + V(s_t)`` for the step before. Where an
    episode ends at step t (``episode_end``), the trace is cut and ``end_values[:, t]`` is
    bootstrapped instead: 0 after termination, V(final obs) after a truncation.
    """
    steps = rewards.shape[1]
    q_ret = values[:, -1]
    targets = torch.empty_like(rewards)
    for t in reversed(range(steps)):
        q_ret = rewards[:, t] + gamma * torch.where(episode_end[:, t], end_values[:, t], q_ret)
        targets[:, t] = q_ret
        q_ret = rho_bar[:, t] * (q_ret - q_taken[:, t]) + values[:, t]
    return targets


def policy_objective(
    probs: torch.Tensor,
    behaviour_probs: torch.Tensor,
    actions: torch.Tensor,
    q: torch.Tensor,
    q_ret: torch.Tensor,
    truncation_c: float,
    entropy_coef: float,
) -> tuple[torch.Tensor, dict[str, torch.Tensor]]:
    """The ACER policy loss as a function of the policy's probabilities ``probs`` ``[B, A]``.

    ``q`` ``[B, A]`` and ``q_ret`` ``[B]`` are constants here. Returns the loss
    ``loss_f + loss_bc - entropy_coef * entropy`` (means over the batch) and its parts.
    """
    q = q.detach()
    values = (probs.detach() * q).sum(-1)
    rho = probs.detach() / (behaviour_probs + _EPS)
    rho_taken = rho.gather(1, actions[:, None]).squeeze(1)
    log_probs = torch.log(probs + _EPS)

    # Truncated importance sampling: min(c, rho_i) * (Q_ret - V) * grad log pi(a_i).
    advantage = q_ret.detach() - values
    loss_f = -(log_probs.gather(1, actions[:, None]).squeeze(1) * advantage * rho_taken.clamp(max=truncation_c)).mean()
    # Bias correction over all actions, active only where rho_a > c.
    correction = F.relu(1.0 - truncation_c / (rho + _EPS)) * probs.detach() * (q - values[:, None])
    loss_bc = -(log_probs * correction).sum(-1).mean()
    entropy = -(probs * log_probs).sum(-1).mean()
    loss = loss_f + loss_bc - entropy_coef * entropy
    return loss, {"loss_f": loss_f, "loss_bc": loss_bc, "entropy": entropy}


def trust_region_projection(grad: torch.Tensor, kl_grad: torch.Tensor, delta: float) -> torch.Tensor:
    """Wang et al. Eq. 12: ``g - max(0, (k.g - delta) / |k|^2) k`` row by row.

    ``grad`` is the ascent direction g of the policy objective with respect to the
    distribution statistics, ``kl_grad`` is k, the gradient of KL(pi_avg || pi).
    """
    scale = ((kl_grad * grad).sum(-1) - delta) / ((kl_grad * kl_grad).sum(-1) + _EPS)
    return grad - scale.clamp(min=0.0)[:, None] * kl_grad


class ACER:
    """Holds the network, its Polyak-averaged copy and the optimiser; ``update`` is one step."""

    def __init__(self, model: nn.Module, config: ACERConfig):
        config.validate()
        self.config = config
        self.model = model
        self.average_model = copy.deepcopy(model).requires_grad_(False)
        rmsprop = TF1RMSprop if config.rmsprop_form == "tf1" else torch.optim.RMSprop
        self.optimizer = rmsprop(model.parameters(), lr=config.learning_rate, alpha=config.rmsprop_alpha,
                                 eps=config.rmsprop_eps)

    @property
    def device(self) -> torch.device:
        return device_of(self.model)  # where the model was put (--device); inputs follow it

    @torch.inference_mode()
    def action_probs(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        obs = to_device(obs, self.device)
        policy_logits = getattr(self.model, "policy_logits", None)  # skips the Q head where the net can
        # oneDNN's per-call set-up is most of a forward pass on 4 observations (~2x slower than
        # PyTorch's own kernels here, docs/performance.md); training's large batches keep it.
        with onednn(self.config.acting_onednn):
            logits = policy_logits(obs) if policy_logits is not None else self.model(obs)[0]
        return torch.softmax(logits, dim=-1)

    def learning_rate_at(self, progress: float) -> float:
        """Table 3's schedule; ``progress`` is the fraction of the step budget used."""
        if self.config.lr_schedule == "linear":
            return self.config.learning_rate * max(0.0, 1.0 - progress)
        return self.config.learning_rate

    def update(self, batch: dict[str, torch.Tensor], learning_rate: float) -> dict[str, float]:
        """One ACER step on ``N`` trajectories of ``T`` steps.

        Keys: ``obs`` (dict of ``[N, T+1, ...]``), ``actions`` ``[N, T]``, ``rewards``
        ``[N, T]``, ``behaviour_probs`` ``[N, T, A]`` (mu), ``terminated`` and
        ``truncated`` ``[N, T]`` bool, and ``final_obs`` (dict of ``[N, T, ...]``, read
        only where ``truncated`` or ``cut``). Optional ``cut`` ``[N, T]`` bool: the trace is
        cut after step t without an episode end, bootstrapping V(final obs) whatever
        ``bootstrap_truncated`` says (HER's per-step goals: the goal changes at t + 1).
        """
        cfg = self.config
        batch = to_device(batch, self.device)
        actions = batch["actions"]
        n, steps = actions.shape
        flat_obs = {k: v.reshape(n * (steps + 1), *v.shape[2:]) for k, v in batch["obs"].items()}
        logits, q_all = self.model(flat_obs)
        probs_all = torch.softmax(logits, -1).reshape(n, steps + 1, -1)
        q_all = q_all.reshape(n, steps + 1, -1)
        probs, q = probs_all[:, :steps], q_all[:, :steps]
        n_actions = probs.shape[-1]

        with torch.no_grad():
            values = (probs_all * q_all).sum(-1)
            end_values = torch.zeros_like(batch["rewards"])
            truncated = batch["truncated"]
            ends = batch["terminated"] | truncated
            bootstrap = truncated if cfg.bootstrap_truncated else torch.zeros_like(truncated)
            if "cut" in batch:
                bootstrap, ends = (bootstrap | batch["cut"]) & ~batch["terminated"], ends | batch["cut"]
            if bool(bootstrap.any()):
                final = {k: v[bootstrap] for k, v in batch["final_obs"].items()}
                final_logits, final_q = self.model(final)
                end_values[bootstrap] = (torch.softmax(final_logits, -1) * final_q).sum(-1)
            q_taken = q.gather(2, actions[..., None]).squeeze(-1)
            rho_taken = (probs.gather(2, actions[..., None]).squeeze(-1)
                         / (batch["behaviour_probs"].gather(2, actions[..., None]).squeeze(-1) + _EPS))
            q_ret = retrace_targets(
                batch["rewards"], q_taken, values, rho_taken.clamp(max=1.0), ends, end_values, cfg.gamma,
            )
            flat_avg_obs = {k: v[:, :steps].reshape(n * steps, *v.shape[2:]) for k, v in batch["obs"].items()}
            average_probs = torch.softmax(self.average_model(flat_avg_obs)[0], -1)

        # Gradient of the policy objective with respect to the statistics pi(.|s).
        batch_size = n * steps
        flat_probs = probs.reshape(batch_size, n_actions)
        stats_leaf = flat_probs.detach().requires_grad_(True)
        loss_policy, parts = policy_objective(
            stats_leaf, batch["behaviour_probs"].reshape(batch_size, n_actions), actions.reshape(-1),
            q.reshape(batch_size, n_actions), q_ret.reshape(-1), cfg.truncation_c, cfg.entropy_coef,
        )
        (ascent,) = torch.autograd.grad(-loss_policy * batch_size, stats_leaf)
        if cfg.trust_region:
            kl_grad = -average_probs / (stats_leaf.detach() + _EPS)
            ascent = trust_region_projection(ascent, kl_grad, cfg.trust_region_delta)
        loss_q = 0.5 * (q_ret.detach() - q.gather(2, actions[..., None]).squeeze(-1)).pow(2).mean()

        surrogate = (flat_probs * (-ascent / batch_size)).sum() + cfg.q_coef * loss_q
        for group in self.optimizer.param_groups:
            group["lr"] = learning_rate
        self.optimizer.zero_grad(set_to_none=True)
        surrogate.backward()
        grad_norm = nn.utils.clip_grad_norm_(self.model.parameters(), cfg.max_grad_norm)
        self.optimizer.step()
        with torch.no_grad():
            for avg, param in zip(self.average_model.parameters(), self.model.parameters()):
                avg.lerp_(param, 1.0 - cfg.average_decay)

        stats = {k: float(v.detach()) for k, v in parts.items()}
        stats.update(loss_q=float(loss_q.detach()), grad_norm=float(grad_norm), mean_q_ret=float(q_ret.mean()))
        return stats

    def state_dict(self) -> dict:
        return {
            "model": self.model.state_dict(),
            "average_model": self.average_model.state_dict(),
            "optimizer": self.optimizer.state_dict(),
        }

    def load_state_dict(self, state: dict) -> None:
        self.model.load_state_dict(state["model"])
        self.average_model.load_state_dict(state["average_model"])
        self.optimizer.load_state_dict(state["optimizer"])
