"""Policy/Q networks (A.4).

The paper follows OpenAI baselines' ACER: one torso shared by the policy head and the Q
head. For the mazes the torso is a small CNN over minigrid's 7x7x3 egocentric image (the
Nature CNN of baselines does not fit a 7x7 input), joined with the agent's coordinates and,
for the goal-conditioned policy pi_g(s, g) of Section 4.2, the goal's coordinates.

With ``observe_direction`` the torso also gets the facing direction, one-hot. The paper
feeds only the image and coordinates (A.3), but minigrid's egocentric 7x7 view does not
show which way the agent faces where no wall is in sight (most of an open 17x17 room), and
without it pi_g barely learns to reach goals (docs/methods.md gives the measurement).
"""

from __future__ import annotations

import numpy as np
import torch
from torch import nn

# How pi_g's network sees the desired goal: its coordinates, g - ag, or both.
GOAL_INPUTS = ("absolute", "relative", "both")
# Largest values of minigrid's (object, colour, state) encoding; scales the image to [0, 1].
_IMAGE_SCALE = (10.0, 5.0, 2.0)


def mlp(in_dim: int, out_dim: int, hidden: int, layers: int) -> nn.Sequential:
    """``layers`` ReLU layers of ``hidden`` units, then a linear output: DDPG's actor and critic
    (baselines' 3 x 256) and RND's predictor heads (its extra layers; none for the target)."""
    modules: list[nn.Module] = []
    for _ in range(layers):
        modules += [nn.Linear(in_dim, hidden), nn.ReLU()]
        in_dim = hidden
    return nn.Sequential(*modules, nn.Linear(in_dim, out_dim))


class _ACERNet(nn.Module):
    """What ACER asks of a network: ``(logits, q)`` from the torso's hidden features, or the
    policy head alone for acting; ``_hidden`` is each network's own."""

    def forward(self, obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        hidden = self._hidden(obs)
        return self.policy_head(hidden), self.q_head(hidden)

    def policy_logits(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        """The policy head alone: acting needs no Q values."""
        return self.policy_head(self._hidden(obs))

    def _goal_features(self, obs: dict[str, torch.Tensor], achieved: torch.Tensor) -> list[torch.Tensor]:
        """pi_g's view of the desired goal, scaled as the achieved goal: g, g - ag, or both."""
        if not self.goal_conditioned:
            return []
        goal = obs["goal"].float() / self.coordinate_scale
        return ([goal] if self.goal_input in ("absolute", "both") else []) + \
            ([goal - achieved] if self.goal_input in ("relative", "both") else [])  # "the goal lies that way"


class MazeNet(_ACERNet):
    """Outputs ``(logits, q)``, both ``[batch, n_actions]``, from an observation dict.

    ``obs["image"]`` is uint8 ``[B, 7, 7, 3]``, ``obs["achieved_goal"]`` the (x, y) cell
    ``[B, 2]``; with ``goal_conditioned`` the dict also holds ``obs["goal"]`` ``[B, 2]``.
    Coordinates are divided by ``coordinate_scale`` (the grid's largest index).
    """

    def __init__(
        self,
        n_actions: int,
        coordinate_scale: float,
        goal_conditioned: bool = False,
        observe_direction: bool = True,
        hidden: int = 256,
        goal_input: str = "absolute",
    ):
        super().__init__()
        if goal_input not in GOAL_INPUTS:
            raise ValueError(f"unknown goal input {goal_input!r}; known: {', '.join(GOAL_INPUTS)}")
        self.goal_conditioned = goal_conditioned
        self.goal_input = goal_input
        self.observe_direction = observe_direction
        self.register_buffer("image_scale", torch.tensor(_IMAGE_SCALE), persistent=False)
        self.coordinate_scale = float(coordinate_scale)
        # 7x7 -> 6x6 -> 3x3 -> 2x2 -> 1x1, as in the minigrid starter models.
        self.cnn = nn.Sequential(
            nn.Conv2d(3, 16, 2), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(16, 32, 2), nn.ReLU(),
            nn.Conv2d(32, 64, 2), nn.ReLU(),
            nn.Flatten(),
        )
        # The image arrives as [B, 7, 7, 3] permuted to NCHW, i.e. channels-last in memory;
        # oneDNN with channels-last weights takes it without reordering (same numbers, ~15%
        # faster for the tiny acting batches).
        self.cnn.to(memory_format=torch.channels_last)
        self.register_buffer("direction_codes", torch.eye(4), persistent=False)  # one-hot rows
        goal_width = (4 if goal_input == "both" else 2) if goal_conditioned else 0
        extra = 2 + goal_width + (4 if observe_direction else 0)
        self.torso = nn.Sequential(nn.Linear(64 + extra, hidden), nn.ReLU())
        self.policy_head = nn.Linear(hidden, n_actions)
        self.q_head = nn.Linear(hidden, n_actions)

    def _hidden(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        image = obs["image"].float() / self.image_scale
        achieved = obs["achieved_goal"].float() / self.coordinate_scale
        features = [self.cnn(image.permute(0, 3, 1, 2)), achieved, *self._goal_features(obs, achieved)]
        if self.observe_direction:
            features.append(self.direction_codes[obs["direction"].long()])
        return self.torso(torch.cat(features, dim=-1))


class PixelNet(_ACERNet):
    """baselines' Nature CNN for ACER on frames (A.4, Table 3's SuperMarioBros column): three
    convolutions (32 8x8 stride 4, 64 4x4 stride 2, 64 3x3 stride 1) over the uint8
    ``[B, 84, 84, k]`` stack scaled to [0, 1], then 512 units. The policies read the raw
    frames alone (Section 5: "a Mario agent with raw image inputs"); only pi_g's network also
    reads its desired goal (Section 4.2), as ``goal_input`` says: g, g - ag (ag from
    ``obs["achieved_goal"]``, the achieved goal), or both, each axis divided by its largest value.
    Outputs ``(logits, q)``."""

    def __init__(self, n_actions: int, coordinate_high, goal_conditioned: bool = False, frames: int = 4,
                 size: int = 84, hidden: int = 512, goal_input: str = "absolute"):
        super().__init__()
        if goal_input not in GOAL_INPUTS:
            raise ValueError(f"unknown goal input {goal_input!r}; known: {', '.join(GOAL_INPUTS)}")
        self.goal_conditioned, self.goal_input = goal_conditioned, goal_input
        self.register_buffer("coordinate_scale", torch.as_tensor(np.maximum(coordinate_high, 1), dtype=torch.float32),
                             persistent=False)
        self.cnn = nn.Sequential(
            nn.Conv2d(frames, 32, 8, stride=4), nn.ReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.ReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.ReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            width = self.cnn(torch.zeros(1, frames, size, size)).shape[1]  # 3,136 at 84 x 84
        dims = len(coordinate_high)
        goal_width = ((2 if goal_input == "both" else 1) * dims) if goal_conditioned else 0
        self.torso = nn.Sequential(nn.Linear(width + goal_width, hidden), nn.ReLU())
        self.policy_head = nn.Linear(hidden, n_actions)
        self.q_head = nn.Linear(hidden, n_actions)

    def _hidden(self, obs: dict[str, torch.Tensor]) -> torch.Tensor:
        frames = obs["image"].float().permute(0, 3, 1, 2) / 255.0
        features = [self.cnn(frames)]
        if self.goal_conditioned:
            features += self._goal_features(obs, obs["achieved_goal"].float() / self.coordinate_scale)
        return self.torso(torch.cat(features, dim=-1))


def build_model(envs_or_env, observe_direction: bool = True, goal_conditioned: bool = False,
                goal_input: str = "absolute") -> nn.Module:
    """The network that fits a (vector) env's spaces: MazeNet for minigrid's 7x7x3 view,
    PixelNet (Nature CNN) for stacked frames."""
    obs_space = getattr(envs_or_env, "single_observation_space", envs_or_env.observation_space)
    act_space = getattr(envs_or_env, "single_action_space", envs_or_env.action_space)
    image_shape = obs_space["image"].shape
    if image_shape == (7, 7, 3):
        return MazeNet(int(act_space.n), float(obs_space["achieved_goal"].high.max()), goal_conditioned,
                       observe_direction, goal_input=goal_input)
    return PixelNet(int(act_space.n), obs_space["achieved_goal"].high, goal_conditioned, frames=image_shape[-1],
                    size=image_shape[0], goal_input=goal_input)


def obs_to_torch(obs: dict[str, np.ndarray]) -> dict[str, torch.Tensor]:
    return {k: torch.as_tensor(v) for k, v in obs.items()}


def to_device(batch, device: torch.device):
    """A tensor, or the tensors of nested dicts, on ``device`` (``--device``); a tensor already
    there is itself, not a copy, so a CPU run computes exactly as without this."""
    if isinstance(batch, dict):
        return {k: to_device(v, device) for k, v in batch.items()}
    return batch.to(device)


def device_of(module: nn.Module) -> torch.device:
    return next(module.parameters()).device


# The arithmetic of a learner's updates (and RND's): float32, or bfloat16 autocast with float32
# master weights, optimiser state and loss reductions (docs/performance.md, "Precision").
PRECISIONS = ("fp32", "bf16")


def autocast(precision: str, device: torch.device):
    """The context of a forward pass at ``precision``: none for fp32 (the runs before bf16
    existed, bit for bit), else bfloat16 autocast on ``device``'s kind (cpu or cuda)."""
    import contextlib

    if precision == "fp32":
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)


def for_precision(module: nn.Module, precision: str) -> nn.Module:
    """``module`` with its convolutions' weights channels-last under bf16 (the images arrive
    channels-last: [B, H, W, C] permuted to NCHW), where bfloat16 kernels want them; as it is
    under fp32."""
    if precision != "fp32":
        for layer in module.modules():
            if isinstance(layer, nn.Conv2d):
                layer.to(memory_format=torch.channels_last)
    return module
