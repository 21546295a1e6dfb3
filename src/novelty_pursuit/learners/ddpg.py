"""DDPG for goal-conditioned continuous control, as OpenAI baselines' HER runs it (A.5: "based on
the HER algorithm implemented in OpenAI baselines, except that the actor learning rate is
0.0005"). Each piece follows ``baselines/her/ddpg.py`` and ``actor_critic.py``:

- the actor pi(o, g) = max_u tanh(MLP) and the critic Q(o, g, u / max_u), 3 x 256 ReLU each;
- observations and goals clipped to +-clip_obs, then normalised by running statistics and
  clipped to +-5 (``Normalizer``, baselines' ``normalizer.py``);
- the critic regresses to y = clip(r + gamma Q'(o', g, pi'(o', g)), *return_range)
  (``critic_targets``), the actor minimises -Q(o, g, pi(o, g)) + action_l2 mean((pi / max_u)^2)
  (``actor_loss``); both with Adam;
- target networks move by Polyak averaging, once per cycle (``update_target``);
- options that are not the paper's, for pi_e on the sphere task: the targets moved after every
  gradient step instead (``target_update``), Q(s') bounded by what an episode can still collect
  from s' (``value_bound``, a batch's ``return_bound``), and n-step returns (``n_step``, a
  batch's ``discount``);
- acting: Gaussian noise of noise_eps * max_u, clipped, then with probability random_eps a
  uniformly random action (``act``).

A batch is a dict of tensors: ``obs``, ``goal``, ``action``, ``reward``, ``next_obs`` (HER's
relabelled goal is the same for both states of a transition).
"""

from __future__ import annotations

import copy
import dataclasses
import typing
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import nn

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.learners.networks import PRECISIONS, autocast, device_of, mlp, to_device
from novelty_pursuit.options import check, choice, number

TARGET_UPDATES = ("cycle", "step")
VALUE_BOUNDS = ("range", "state")


@dataclass
class DDPGConfig:
    """Baselines' HER defaults (``baselines/her/experiment/config.py``, DEFAULT_PARAMS), the
    paper's actor learning rate (A.5) and 4 parallel envs (A.5). On the command line each
    field is ``--hyperparams NAME=VALUE`` (held as ``ddpg_NAME`` where ACER's share names)."""

    FLAG_PREFIX: typing.ClassVar[str] = "ddpg_"
    HYPERPARAMS: typing.ClassVar[bool] = True

    num_envs: int = field(default=4, metadata=number("parallel environments (A.5: 4)", 1, 1024))
    hidden: int = field(default=256, metadata=number("units per hidden layer (baselines: 256)", 1, 65536))
    layers: int = field(default=3, metadata=number("hidden layers of actor and critic (baselines: 3)", 1, 16))
    actor_lr: float = field(default=5e-4, metadata=number(
        "actor Adam learning rate (A.5: 0.0005; baselines: 0.001)", 0, None, lo_open=True))
    critic_lr: float = field(default=1e-3, metadata=number(
        "critic Adam learning rate (baselines: 0.001)", 0, None, lo_open=True))
    polyak: float = field(default=0.95, metadata=number(
        "target networks keep this share of their weights per cycle (baselines: 0.95)", 0, 1))
    batch_size: int = field(default=256, metadata=number("transitions per update (baselines: 256)", 1, 10**6))
    buffer_size: int = field(default=10**6, metadata=number(
        "replay capacity in transitions (baselines: 10^6)", 1, 10**9))
    action_l2: float = field(default=1.0, metadata=number(
        "weight of the actor's quadratic action penalty (baselines: 1.0)", 0))
    clip_obs: float = field(default=200.0, metadata=number(
        "observations and goals are clipped to +-this before normalising (baselines: 200)", 0, None, lo_open=True))
    norm_clip: float = field(default=5.0, metadata=number(
        "normalised inputs are clipped to +-this (baselines: 5)", 0, None, lo_open=True))
    norm_eps: float = field(default=0.01, metadata=number(
        "smallest standard deviation of the normaliser (baselines: 0.01)", 0, None, lo_open=True))
    noise_eps: float = field(default=0.2, metadata=number(
        "std of the Gaussian action noise, a share of max_u (baselines: 0.2)", 0))
    random_eps: float = field(default=0.3, metadata=number(
        "chance of a uniformly random action while collecting (baselines: 0.3)", 0, 1))
    replay_k: int = field(default=4, metadata=number(
        "HER 'future': relabelled goals per real one, so a share k/(k+1) is relabelled (baselines: 4)", 0, 1000))
    n_cycles: int = field(default=10, metadata=number(
        "cycles per epoch (baselines: 50; its FetchReach preset: 10)", 1, 10**6))
    n_batches: int = field(default=40, metadata=number("updates per cycle (baselines: 40)", 1, 10**6))
    schedule_horizon: int = field(default=50, metadata=number(
        "the episode length that n_batches and polyak are sized for (baselines': FetchReach's 50); a cycle of "
        "episodes of T steps takes n_batches*T/H updates and moves the targets by polyak^(T/H), so that updates "
        "and the targets' pace per environment step stay baselines' on longer episodes (ours; docs/methods.md); "
        "0: per cycle whatever T, as baselines' code", 0, 10**6))
    n_test_rollouts: int = field(default=10, metadata=number(
        "test episodes per env after each epoch (baselines: 10)", 1, 10**6))
    gamma: float | None = field(default=None, metadata=number(
        "discount; default 1 - 1/T, T the episode length (baselines)", 0, 1, hi_open=True))
    twin_critics: bool = field(default=False, metadata={"help": (
        "TD3's changes to DDPG (Fujimoto et al. 2018; not the paper's): two critics and the smaller of their "
        "targets, target actions smoothed by noise 0.2 clipped at 0.5 (shares of max_u), the actor updated "
        "every second step (docs/methods.md)")})
    target_update: str = field(default="cycle", metadata=choice(
        "when the target networks move: 'cycle' (baselines: by polyak once per cycle) or 'step' (after every "
        "gradient step by step_polyak, as TD3; not the paper's: docs/methods.md)", TARGET_UPDATES))
    step_polyak: float = field(default=0.995, metadata=number(
        "with target_update=step: the share of their weights the targets keep per gradient step (TD3: "
        "0.995)", 0, 1))
    value_bound: str = field(default="range", metadata=choice(
        "the critic's targets clipped to 'range' (baselines: the returns the reward range allows) or also to "
        "'state': the next state's own bound on what an episode can still collect, where the env states one "
        "(the sphere task: one per sphere left; not the paper's: docs/methods.md)", VALUE_BOUNDS))
    precision: str = field(default="fp32", metadata=choice(
        "arithmetic of the DDPG updates and of RND beside them: fp32, or bf16, bfloat16 autocast of the forward "
        "passes with float32 weights, optimiser state and losses (docs/performance.md); acting stays float32",
        PRECISIONS))
    n_step: int = field(default=1, metadata=number(
        "a learner of the env's reward (the sphere task's pi_e, vanilla, bonus) regresses to n-step returns of "
        "the stored rewards, uncorrected for the behaviour policy (as D4PG; not the paper's: docs/methods.md); "
        "1: one-step, A.5's", 1, 1000))

    def validate(self) -> None:
        check(self)

    def discount(self, horizon: int) -> float:
        return self.gamma if self.gamma is not None else 1.0 - 1.0 / horizon

    def refuse_env_return_options(self, learner: str) -> None:
        """``value_bound`` "state" and ``n_step`` are of the env's own return; a goal-conditioned
        critic learns the goal reward, relabelled by HER."""
        if self.value_bound == "state":
            raise NoveltyPursuitError(f"value_bound=state bounds a learner of the env's own reward (the sphere "
                                      f"task's pi_e, vanilla and bonus); {learner} learns the goal reward")
        if self.n_step > 1:
            raise NoveltyPursuitError(f"n_step > 1 sums the env's own rewards (the sphere task's pi_e, vanilla and "
                                      f"bonus); {learner} learns the goal reward, relabelled by HER")

    def for_horizon(self, horizon: int) -> DDPGConfig:
        """The per-cycle schedule for episodes of ``horizon`` steps (``schedule_horizon``): the
        same settings where T is the schedule's own."""
        if self.schedule_horizon == 0 or horizon == self.schedule_horizon:
            return self
        scale = horizon / self.schedule_horizon
        return dataclasses.replace(self, n_batches=max(1, round(self.n_batches * scale)), polyak=self.polyak ** scale)

    def for_goal_reward(self) -> DDPGConfig:
        """This learner's settings for a goal-conditioned critic (pi_g beside pi_e): the options
        of the env's own return off."""
        return dataclasses.replace(self, value_bound="range", n_step=1)




class Normalizer:
    """Running mean and std per feature from sums (baselines' ``Normalizer``: the count starts
    at 1 and the sums at 0, std = sqrt(max(eps^2, E[x^2] - E[x]^2))); inputs clipped to
    +-``clip`` after normalising."""

    def __init__(self, size: int, eps: float = 0.01, clip: float = 5.0):
        self.eps, self.clip = eps, clip
        self.sum = np.zeros(size, np.float64)
        self.sumsq = np.zeros(size, np.float64)
        self.count = 1.0
        self.mean = np.zeros(size, np.float32)
        self.std = np.ones(size, np.float32)

    def update(self, x: np.ndarray) -> None:
        if self.sum.size == 0:  # a learner without goals (pi_e on the sphere task)
            return
        x = np.asarray(x, np.float64).reshape(-1, self.sum.size)
        self.sum += x.sum(0)
        self.sumsq += np.square(x).sum(0)
        self.count += len(x)
        self._recompute()

    def _recompute(self) -> None:
        mean = self.sum / self.count
        self.mean = mean.astype(np.float32)
        self.std = np.sqrt(np.maximum(self.eps**2, self.sumsq / self.count - mean**2)).astype(np.float32)

    def __call__(self, x: torch.Tensor) -> torch.Tensor:
        mean, std = torch.from_numpy(self.mean).to(x.device), torch.from_numpy(self.std).to(x.device)
        return ((x - mean) / std).clamp(-self.clip, self.clip)

    def state_dict(self) -> dict:
        # mean and std too: before the first update they are baselines' initial 0 and 1, which
        # the sums alone would not give back
        # (tensors, so that checkpoints load with torch's weights_only)
        return {"sum": torch.from_numpy(self.sum.copy()), "sumsq": torch.from_numpy(self.sumsq.copy()),
                "count": float(self.count), "mean": torch.from_numpy(self.mean.copy()),
                "std": torch.from_numpy(self.std.copy())}

    def load_state_dict(self, state: dict) -> None:
        def array(value, dtype):
            return torch.as_tensor(value).numpy().astype(dtype)

        self.sum, self.sumsq = array(state["sum"], np.float64), array(state["sumsq"], np.float64)
        self.count = float(state["count"])
        self.mean, self.std = array(state["mean"], np.float32), array(state["std"], np.float32)


class ActorCritic(nn.Module):
    """Baselines' ``ActorCritic``: the actor and critic read the normalised (o, g); the critic
    also the action scaled to [-1, 1]."""

    def __init__(self, obs_dim: int, goal_dim: int, action_dim: int, max_u: float, hidden: int, layers: int,
                 twin: bool = False):
        super().__init__()
        self.max_u = max_u
        self.actor = mlp(obs_dim + goal_dim, action_dim, hidden, layers)
        self.critic = mlp(obs_dim + goal_dim + action_dim, 1, hidden, layers)
        # TD3's second critic (DDPGConfig.twin_critics), made last so that DDPG's draw no other weights
        self.critic2 = mlp(obs_dim + goal_dim + action_dim, 1, hidden, layers) if twin else None

    def pi(self, inputs: torch.Tensor) -> torch.Tensor:
        return self.max_u * torch.tanh(self.actor(inputs))

    def q(self, inputs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.critic(torch.cat([inputs, action / self.max_u], dim=-1)).squeeze(-1)

    def q2(self, inputs: torch.Tensor, action: torch.Tensor) -> torch.Tensor:
        return self.critic2(torch.cat([inputs, action / self.max_u], dim=-1)).squeeze(-1)


def critic_targets(reward: torch.Tensor, next_q: torch.Tensor, gamma: float,
                   return_range: tuple[float, float]) -> torch.Tensor:
    """y = clip(r + gamma Q'(s', pi'(s')), lo, hi). For rewards in [-1, 0] baselines clips to
    [-1/(1 - gamma), 0], the range of any discounted return; ``return_range`` states it."""
    return (reward + gamma * next_q).clamp(*return_range)


def actor_loss(q_pi: torch.Tensor, pi: torch.Tensor, action_l2: float, max_u: float) -> torch.Tensor:
    """-E[Q(s, pi(s))] + action_l2 E[(pi(s) / max_u)^2] (the mean runs over batch and action
    dimensions, as baselines' ``tf.reduce_mean``)."""
    return -q_pi.mean() + action_l2 * (pi / max_u).pow(2).mean()


def return_range(reward_range: tuple[float, float], gamma: float) -> tuple[float, float]:
    """The discounted returns that rewards in ``reward_range`` can add up to: [lo, hi] / (1 - gamma)
    for lo <= 0 <= hi (baselines' clip_return 1/(1 - gamma) with positive returns clipped at 0
    is the case [-1, 0])."""
    lo, hi = reward_range
    horizon = 1.0 / (1.0 - gamma)
    return (min(lo, 0.0) * horizon, max(hi, 0.0) * horizon)


class DDPG:
    """The learner: ``act`` for collecting and testing, ``update`` for one gradient step on a
    batch, ``update_target`` once per cycle, ``observe_inputs`` to feed the normalisers."""

    def __init__(self, obs_dim: int, goal_dim: int, action_dim: int, max_u: float, config: DDPGConfig,
                 gamma: float, reward_range: tuple[float, float], rng: np.random.Generator, device: str = "cpu"):
        self.config, self.gamma, self.rng = config, gamma, rng
        self.clip_range = return_range(reward_range, gamma)
        self.max_u, self.action_dim = max_u, action_dim
        self.obs_norm = Normalizer(obs_dim, config.norm_eps, config.norm_clip)
        self.goal_norm = Normalizer(goal_dim, config.norm_eps, config.norm_clip)
        self.main = ActorCritic(obs_dim, goal_dim, action_dim, max_u, config.hidden, config.layers,
                                config.twin_critics).to(device)
        self.target = copy.deepcopy(self.main).requires_grad_(False)
        self.actor_opt = torch.optim.Adam(self.main.actor.parameters(), lr=config.actor_lr)
        critics = [*self.main.critic.parameters(), *(self.main.critic2.parameters() if config.twin_critics else ())]
        self.critic_opt = torch.optim.Adam(critics, lr=config.critic_lr)
        self.updates = 0

    @property
    def device(self) -> torch.device:
        return device_of(self.main)  # where the networks were put (--device); inputs follow them

    def _inputs(self, obs, goal) -> torch.Tensor:
        clip, device = self.config.clip_obs, self.device
        obs = torch.as_tensor(obs, dtype=torch.float32, device=device).clamp(-clip, clip)
        goal = torch.as_tensor(goal, dtype=torch.float32, device=device).clamp(-clip, clip)
        return torch.cat([self.obs_norm(obs), self.goal_norm(goal)], dim=-1)

    def observe_inputs(self, obs: np.ndarray, goal: np.ndarray) -> None:
        """Baselines updates its statistics from HER-relabelled transitions of each stored
        episode batch (``store_episode``), clipped as the network sees them."""
        clip = self.config.clip_obs
        self.obs_norm.update(np.clip(obs, -clip, clip))
        self.goal_norm.update(np.clip(goal, -clip, clip))

    @torch.no_grad()
    def act(self, obs: np.ndarray, goal: np.ndarray, explore: bool) -> np.ndarray:
        action = self.main.pi(self._inputs(obs, goal)).cpu().numpy().astype(np.float64)
        if not explore:
            return action
        noise = self.config.noise_eps * self.max_u * self.rng.standard_normal(action.shape)
        action = np.clip(action + noise, -self.max_u, self.max_u)
        random = self.rng.uniform(-self.max_u, self.max_u, action.shape)
        replace = self.rng.random(len(action)) < self.config.random_eps
        action[replace] = random[replace]
        return action

    @torch.no_grad()
    def value(self, obs: np.ndarray, goal: np.ndarray) -> np.ndarray:
        """Q(o, g, pi(o, g)): the critic's value of the actor's own action (MEGA's goal cut-off)."""
        inputs = self._inputs(obs, goal)
        return self.main.q(inputs, self.main.pi(inputs)).cpu().numpy()

    def update(self, batch: dict[str, torch.Tensor]) -> dict[str, float]:
        batch = to_device(batch, self.device)
        inputs = self._inputs(batch["obs"], batch["goal"])
        twin = self.config.twin_critics
        precision = self.config.precision  # forward passes at it, losses and targets in float32
        with torch.no_grad():
            next_inputs = self._inputs(batch["next_obs"], batch["goal"])
            with autocast(precision, self.device):
                next_pi = self.target.pi(next_inputs)
                if twin:  # TD3: smoothed target action, the smaller of the two target critics
                    u = self.max_u
                    next_pi = (next_pi + (0.2 * u * torch.randn_like(next_pi)).clamp(-0.5 * u, 0.5 * u)).clamp(-u, u)
                    next_q = torch.minimum(self.target.q(next_inputs, next_pi), self.target.q2(next_inputs, next_pi))
                else:
                    next_q = self.target.q(next_inputs, next_pi)
            next_q = next_q.float()
            if "return_bound" in batch:  # DDPGConfig.value_bound "state": no more than s' can still collect
                next_q = torch.minimum(next_q, batch["return_bound"])
            # an n-step batch (DDPGConfig.n_step) states the discount of its bootstrap per transition
            y = critic_targets(batch["reward"], next_q, batch.get("discount", self.gamma), self.clip_range)
        with autocast(precision, self.device):
            q = self.main.q(inputs, batch["action"])
            q2 = self.main.q2(inputs, batch["action"]) if twin else None
        critic_loss = (y - q.float()).pow(2).mean()
        if twin:
            critic_loss = critic_loss + (y - q2.float()).pow(2).mean()
        self.critic_opt.zero_grad(set_to_none=True)
        critic_loss.backward()
        self.critic_opt.step()

        stats = {"critic_loss": float(critic_loss.detach())}
        if not twin or self.updates % 2 == 0:  # TD3 updates the actor every second step
            with autocast(precision, self.device):
                pi = self.main.pi(inputs)
                q_pi = self.main.q(inputs, pi)
            loss = actor_loss(q_pi.float(), pi.float(), self.config.action_l2, self.max_u)
            self.actor_opt.zero_grad(set_to_none=True)
            # the actor's weights alone: the critic's gradients would only be cleared before its next step
            loss.backward(inputs=list(self.main.actor.parameters()))
            self.actor_opt.step()
            stats["actor_loss"] = float(loss.detach())
        self.updates += 1
        if self.config.target_update == "step":
            self._move_target(self.config.step_polyak)
        return stats

    def update_target(self) -> None:
        """The once-per-cycle Polyak step (baselines); nothing where the targets move every
        gradient step (``target_update`` "step")."""
        if self.config.target_update == "cycle":
            self._move_target(self.config.polyak)

    @torch.no_grad()
    def _move_target(self, polyak: float) -> None:
        for target, main in zip(self.target.parameters(), self.main.parameters()):
            target.mul_(polyak).add_(main, alpha=1.0 - polyak)

    def state_dict(self) -> dict:
        return {"main": self.main.state_dict(), "target": self.target.state_dict(),
                "actor_opt": self.actor_opt.state_dict(), "critic_opt": self.critic_opt.state_dict(),
                "obs_norm": self.obs_norm.state_dict(), "goal_norm": self.goal_norm.state_dict(),
                "updates": self.updates}

    def load_state_dict(self, state: dict) -> None:
        self.main.load_state_dict(state["main"])
        self.target.load_state_dict(state["target"])
        self.actor_opt.load_state_dict(state["actor_opt"])
        self.critic_opt.load_state_dict(state["critic_opt"])
        self.obs_norm.load_state_dict(state["obs_norm"])
        self.goal_norm.load_state_dict(state["goal_norm"])
        self.updates = state["updates"]


__all__ = ["DDPG", "DDPGConfig", "Normalizer", "actor_loss", "critic_targets", "return_range"]
