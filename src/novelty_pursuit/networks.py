"""Policy/Q networks (A.4).

The paper follows OpenAI baselines' ACER: one torso shared by the policy head and the Q
head. For the mazes the torso is a small CNN over minigrid's 7x7x3 egocentric image (the
Nature CNN of baselines does not fit a 7x7 input), joined with the agent's coordinates and,
for the goal-conditioned policy pi_g(s, g) of Section 4.2, the goal's coordinates.
"""

from __future__ import annotations

import torch
from torch import nn

# Largest values of minigrid's (object, colour, state) encoding; scales the image to [0, 1].
_IMAGE_SCALE = (10.0, 5.0, 2.0)


class MazeNet(nn.Module):
    """Outputs ``(logits, q)``, both ``[batch, n_actions]``, from an observation dict.

    ``obs["image"]`` is uint8 ``[B, 7, 7, 3]``, ``obs["position"]`` the (x, y) cell
    ``[B, 2]``; with ``goal_conditioned`` the dict also holds ``obs["goal"]`` ``[B, 2]``.
    Coordinates are divided by ``coordinate_scale`` (the grid's largest index).
    """

    def __init__(
        self,
        n_actions: int,
        coordinate_scale: float,
        goal_conditioned: bool = False,
        hidden: int = 256,
    ):
        super().__init__()
        self.goal_conditioned = goal_conditioned
        self.register_buffer("image_scale", torch.tensor(_IMAGE_SCALE), persistent=False)
        self.coordinate_scale = float(coordinate_scale)
        # 7x7 -> 6x6 -> 3x3 -> 2x2 -> 1x1, as in the minigrid starter models.
        self.cnn = nn.Sequential(
            nn.Conv2d(3, 16, 2), nn.ReLU(), nn.MaxPool2d(2),
            nn.Conv2d(16, 32, 2), nn.ReLU(),
            nn.Conv2d(32, 64, 2), nn.ReLU(),
            nn.Flatten(),
        )
        extra = 4 if goal_conditioned else 2
        self.torso = nn.Sequential(nn.Linear(64 + extra, hidden), nn.ReLU())
        self.policy_head = nn.Linear(hidden, n_actions)
        self.q_head = nn.Linear(hidden, n_actions)

    def forward(self, obs: dict[str, torch.Tensor]) -> tuple[torch.Tensor, torch.Tensor]:
        image = obs["image"].float() / self.image_scale
        features = [self.cnn(image.permute(0, 3, 1, 2)), obs["position"].float() / self.coordinate_scale]
        if self.goal_conditioned:
            features.append(obs["goal"].float() / self.coordinate_scale)
        hidden = self.torso(torch.cat(features, dim=-1))
        return self.policy_head(hidden), self.q_head(hidden)
