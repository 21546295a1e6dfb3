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
import typing
from dataclasses import dataclass, field

import torch
import torch.nn.functional as F
from torch import nn

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.networks import PRECISIONS, autocast, device_of, for_precision, to_device
from novelty_pursuit.options import check, choice, number

_EPS = 1e-6  # baselines ACER's eps inside logs and divisions

RMSPROP_FORMS = ("tf1", "torch")


@dataclass
class ACERConfig:
    """ACER settings; Table 3 of the paper where it gives them, baselines' ACER otherwise. On the
    command line each is ``--hyperparams NAME=VALUE``."""

    HYPERPARAMS: typing.ClassVar[bool] = True

    rollout_length: int = field(default=20, metadata=number("on-policy rollout length T (Table 3)", 1, 10**4))
    num_envs: int = field(default=4, metadata=number("parallel environments N (Table 3)", 1, 1024))
    learning_rate: float = field(default=7e-4, metadata=number("RMSProp learning rate (Table 3)", 0, None,
                                                               lo_open=True))
    lr_schedule: str = field(default="linear", metadata=choice(
        "'linear' decay to 0 over the run, or 'constant' (Table 3)", ("linear", "constant")))
    gamma: float = field(default=0.95, metadata=number("discount factor (Table 3)", 0, 1, hi_open=True))
    entropy_coef: float = field(default=0.10, metadata=number(
        "entropy bonus weight of pi_e and the baselines (Table 3; ours 0.01, since 0.10 keeps them near "
        "uniform under the mazes' -1/limit rewards: docs/methods.md); pi_g has its own", 0))
    q_coef: float = field(default=0.5, metadata=number("weight of the Q regression loss (baselines)", 0))
    truncation_c: float = field(default=10.0, metadata=number(
        "importance weight truncation c (baselines)", 0, None, lo_open=True))
    trust_region: bool = field(default=True, metadata={"help": "use the efficient trust-region update"})
    trust_region_delta: float = field(default=1.0, metadata=number(
        "trust-region bound delta (baselines)", 0, None, lo_open=True))
    average_decay: float = field(default=0.99, metadata=number(
        "Polyak decay of the average policy network (baselines)", 0, 1, hi_open=True))
    replay_ratio: float = field(default=4.0, metadata=number(
        "mean number of replay updates per on-policy update, Poisson (baselines)", 0, 1000))
    buffer_size: int = field(default=200_000, metadata=number(
        "replay capacity in transitions, all envs together (baselines' 50,000 per env at 4 envs; ours 50,000 "
        "all together; docs/methods.md)", 1, 10**7))
    replay_start: int = field(default=40_000, metadata=number(
        "transitions stored, all envs together, before replay updates begin (baselines' 10,000 per env at "
        "4 envs; ours 10,000 all together)", 0, 10**7))
    max_grad_norm: float = field(default=10.0, metadata=number("gradient norm clip (baselines)", 0, None,
                                                               lo_open=True))
    rmsprop_alpha: float = field(default=0.99, metadata=number("RMSProp smoothing constant (baselines)", 0, 1,
                                                               hi_open=True))
    rmsprop_eps: float = field(default=1e-5, metadata=number("RMSProp epsilon (baselines)", 0, None, lo_open=True))
    rmsprop_form: str = field(default="tf1", metadata=choice(
        "'tf1': TensorFlow 1's, as baselines' ACER ran it (A.5; mean square starts at 1, epsilon inside the "
        "root); 'torch': torch.optim.RMSprop (starts at 0, epsilon outside the root), ours: TF1's learns too "
        "slowly on the mazes' small gradients (docs/methods.md)", RMSPROP_FORMS))
    observe_direction: bool = field(
        default=False, metadata={"help": "the network also sees the facing direction (ours; A.3: the image and "
                                         "the coordinates alone)"}
    )
    bootstrap_truncated: bool = field(
        default=True,
        metadata={"help": "bootstrap Q_ret from V(final obs) at a time-limit truncation (baselines cuts it)"},
    )
    precision: str = field(default="fp32", metadata=choice(
        "arithmetic of the ACER updates and of RND: fp32, or bf16, bfloat16 autocast of the forward passes with "
        "float32 weights, optimiser state and losses, convolutions channels-last (pays on processors with "
        "bfloat16 matrix units, AMX or AVX-512 BF16; about 10x slower on AVX2 alone: docs/performance.md); "
        "acting stays float32", PRECISIONS))

    def validate(self) -> None:
        check(self)
        if self.buffer_size < self.rollout_length * self.num_envs:
            raise NoveltyPursuitError("buffer-size must hold at least one rollout (rollout-length x num-envs)")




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
        self.model = for_precision(model, config.precision)
        self.average_model = copy.deepcopy(self.model).requires_grad_(False)
        rmsprop = TF1RMSprop if config.rmsprop_form == "tf1" else torch.optim.RMSprop
        self.optimizer = rmsprop(model.parameters(), lr=config.learning_rate, alpha=config.rmsprop_alpha,
                                 eps=config.rmsprop_eps)
        self.switch_onednn = True  # acting switches oneDNN off (see action_probs)

    @property
    def device(self) -> torch.device:
        return device_of(self.model)  # where the model was put (--device); inputs follow it

    @torch.inference_mode()
    def action_probs(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        obs = to_device(obs, self.device)
        policy_logits = getattr(self.model, "policy_logits", None)  # skips the Q head where the net can
        # oneDNN's per-call set-up is most of a forward pass on 4 observations (~2x slower than
        # PyTorch's own kernels here, docs/performance.md); training's large batches keep it. The
        # switch is process-wide: a run that acts in a thread beside its updates leaves it alone
        # (switch_onednn False, TrainConfig.overlap), so that the updates' kernels never depend on timing.
        with onednn(False) if self.switch_onednn else contextlib.nullcontext():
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
        with autocast(cfg.precision, self.device):  # the losses below in float32
            logits, q_all = self.model(flat_obs)
        logits, q_all = logits.float(), q_all.float()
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
                with autocast(cfg.precision, self.device):
                    final_logits, final_q = self.model(final)
                end_values[bootstrap] = (torch.softmax(final_logits.float(), -1) * final_q.float()).sum(-1)
            q_taken = q.gather(2, actions[..., None]).squeeze(-1)
            rho_taken = (probs.gather(2, actions[..., None]).squeeze(-1)
                         / (batch["behaviour_probs"].gather(2, actions[..., None]).squeeze(-1) + _EPS))
            q_ret = retrace_targets(
                batch["rewards"], q_taken, values, rho_taken.clamp(max=1.0), ends, end_values, cfg.gamma,
            )
            flat_avg_obs = {k: v[:, :steps].reshape(n * steps, *v.shape[2:]) for k, v in batch["obs"].items()}
            with autocast(cfg.precision, self.device):
                average_logits = self.average_model(flat_avg_obs)[0]
            average_probs = torch.softmax(average_logits.float(), -1)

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
