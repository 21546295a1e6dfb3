"""Novelty estimators (Section 4.1): RND prediction error, and true visit counts (the oracle).

Both score a batch of observations (dicts of NumPy arrays ``[B, ...]``, keys ``image`` and
``achieved_goal``): a larger score is a more novel state. ``update`` takes each fresh batch once
(Algorithm 1 updates the predictor on the states it has just stored: no past data is reused).
"""

from __future__ import annotations

import functools

import numpy as np
import torch
from torch import nn

import novelty_pursuit.run.streams as streams
from novelty_pursuit.learners.networks import autocast, device_of, for_precision, mlp



class RunningMeanStd:
    """Per-feature running mean and variance (Chan et al.'s parallel update, as RND uses)."""

    def __init__(self, shape: tuple[int, ...]):
        self.mean = np.zeros(shape, np.float64)
        self.var = np.ones(shape, np.float64)
        self.count = 1e-4

    @classmethod
    def of(cls, x: np.ndarray) -> RunningMeanStd:
        stats = cls(x.shape[1:])
        stats.update(x)
        return stats

    def update(self, x: np.ndarray) -> None:
        batch_mean, batch_var, n = x.mean(0), x.var(0), x.shape[0]
        delta = batch_mean - self.mean
        total = self.count + n
        self.mean = self.mean + delta * n / total
        m2 = self.var * self.count + batch_var * n + delta**2 * self.count * n / total
        self.var = m2 / total
        self.count = total


RND_INPUTS = ("position-onehot", "position", "image+position", "frame")
# what RND may read besides: a goal env's observation vector (the bonus baseline's, bonus.py)
_VECTOR_INPUTS = ("observation",)


def rnd_features(obs: dict[str, np.ndarray], inputs: str = "image+position",
                  grid: tuple[int, ...] | None = None) -> np.ndarray:
    if inputs == "observation":
        return np.asarray(obs["observation"], np.float32)
    goal = obs["achieved_goal"]
    achieved = np.asarray(goal, np.float32)
    if inputs == "position":
        return achieved
    if inputs == "position-onehot":
        # one one-hot vector per coordinate of an integer goal (a maze's cell, a voxel):
        # coordinate a among grid[a] values, the vectors concatenated
        cells = np.asarray(goal, np.int64)
        rows = np.arange(len(cells))
        features = np.zeros((len(cells), sum(grid)), np.float32)
        offset = 0
        for axis, size in enumerate(grid):
            features[rows, offset + cells[:, axis]] = 1.0
            offset += size
        return features
    if inputs == "frame":  # the newest frame of a frame stack, as RND scores Atari and Mario
        return np.asarray(obs["image"][..., -1], np.float32).reshape(len(obs["image"]), -1)
    image = np.asarray(obs["image"], np.float32).reshape(len(obs["image"]), -1)
    return np.concatenate([image, achieved], axis=1)


class _RNDNet(nn.Module):
    """A small CNN over the (normalised) 7x7x3 image joined with the coordinates (A.4: RND
    uses a network like the policy's); ``extra_layers`` hidden layers on top for the
    predictor, which RND gives more capacity than the target."""

    def __init__(self, out_dim: int, extra_layers: int):
        super().__init__()
        self.cnn = nn.Sequential(
            nn.Conv2d(3, 16, 2), nn.LeakyReLU(),
            nn.Conv2d(16, 32, 2), nn.LeakyReLU(),
            nn.Flatten(),
        )
        # the predictor's extra layers; none for the target
        self.head = mlp(32 * 5 * 5 + 2, out_dim, 256, extra_layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        image = x[:, :-2].reshape(-1, 7, 7, 3).permute(0, 3, 1, 2)
        return self.head(torch.cat([self.cnn(image), x[:, -2:]], dim=1))


class _FrameRNDNet(nn.Module):
    """RND's own network for frames (Burda et al.; A.4: like the policy's, baselines' Nature
    CNN): three leaky-ReLU convolutions over one ``size`` x ``size`` frame, then for the
    predictor ``extra_layers`` hidden layers of 512, then the output."""

    def __init__(self, out_dim: int, extra_layers: int, size: int = 84):
        super().__init__()
        self.size = size
        self.cnn = nn.Sequential(
            nn.Conv2d(1, 32, 8, stride=4), nn.LeakyReLU(),
            nn.Conv2d(32, 64, 4, stride=2), nn.LeakyReLU(),
            nn.Conv2d(64, 64, 3, stride=1), nn.LeakyReLU(),
            nn.Flatten(),
        )
        with torch.no_grad():
            width = self.cnn(torch.zeros(1, 1, size, size)).shape[1]
        self.head = mlp(width, out_dim, 512, extra_layers)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.head(self.cnn(x.reshape(-1, 1, self.size, self.size)))


class _CoordinateRNDNet(nn.Module):
    """RND on the achieved goal alone (``in_dim`` features): a random MLP target (one hidden
    layer, leaky ReLU, so it is not a linear map the predictor could fit everywhere at
    once), the predictor with ``extra_layers`` more."""

    def __init__(self, out_dim: int, extra_layers: int, in_dim: int = 2, width: int = 256):
        super().__init__()
        self.net = nn.Sequential(nn.Linear(in_dim, width), nn.LeakyReLU(),
                                 *mlp(width, out_dim, width, extra_layers))

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.net(x)


class RND:
    """Random network distillation (Burda et al.; Eq. 1): novelty is the squared error of a
    trained predictor against a fixed random target, on observations normalised by running
    statistics and clipped to [-5, 5] as RND does. Adam, lr 5e-4 (A.5).

    ``inputs`` (docs/methods.md, "What RND scores"): ``image+position`` is what the policy
    sees (A.4); ``position`` the achieved goal's ``goal_dim`` coordinates (the
    observation's ``achieved_goal``); ``position-onehot`` the
    achieved goal as one one-hot vector per coordinate, which needs the ``grid`` of
    integer goals (a maze's (width, height); a goal env's voxel counts per axis); ``frame``
    the newest ``frame_size`` x ``frame_size`` frame of a frame stack (Mario), through RND's
    own CNN as Burda et al. score Atari and Mario; ``observation`` a goal env's observation
    vector of ``goal_dim`` numbers, through the MLP of ``position``."""

    def __init__(self, seed: int, learning_rate: float = 5e-4, out_dim: int = 64, inputs: str = "image+position",
                 grid: tuple[int, ...] | None = None, goal_dim: int = 2, frame_size: int = 84, device: str = "cpu",
                 precision: str = "fp32"):
        if inputs not in RND_INPUTS + _VECTOR_INPUTS:
            raise ValueError(f"unknown RND inputs {inputs!r}; known: {', '.join(RND_INPUTS)}")
        if inputs == "position-onehot" and grid is None:
            raise ValueError("RND on one-hot positions needs the grid of integer goals (a maze's width, height)")
        self.inputs, self.grid = inputs, grid
        if inputs == "image+position":
            net = _RNDNet
        elif inputs == "frame":
            net = functools.partial(_FrameRNDNet, size=frame_size)
        else:
            in_dim = sum(grid) if inputs == "position-onehot" else goal_dim
            net = functools.partial(_CoordinateRNDNet, in_dim=in_dim)
        generator_state = torch.random.get_rng_state()
        # The estimator's own stream: seeding torch with the run's seed itself would give the
        # target the very first convolution of the policy network built after it.
        torch.manual_seed(streams.torch_seed(seed, streams.RND))
        self.target = for_precision(net(out_dim, extra_layers=0).requires_grad_(False).to(device), precision)
        self.predictor = for_precision(net(out_dim, extra_layers=2).to(device), precision)
        self.precision = precision
        torch.random.set_rng_state(generator_state)
        self.optimizer = torch.optim.Adam(self.predictor.parameters(), lr=learning_rate)
        self.obs_stats: RunningMeanStd | None = None

    def _normalised(self, x: np.ndarray) -> torch.Tensor:
        """RND's input from its features ``x`` (``rnd_features``), normalised and clipped."""
        # Before the first update there are no statistics yet: the batch normalises itself
        # (without being counted; ``update`` counts every batch exactly once).
        stats = self.obs_stats or RunningMeanStd.of(x)
        z = (x - stats.mean) / np.sqrt(stats.var + 1e-8)
        return torch.from_numpy(np.clip(z, -5.0, 5.0).astype(np.float32)).to(device_of(self.predictor))

    def _errors(self, x: torch.Tensor) -> torch.Tensor:
        """The prediction error per state, in float32 whatever the forward passes' precision."""
        with autocast(self.precision, x.device):
            predicted, target = self.predictor(x), self.target(x)
        return (predicted.float() - target.float()).pow(2).mean(-1)

    @torch.no_grad()
    def novelty(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        x = self._normalised(rnd_features(obs, self.inputs, self.grid))
        return self._errors(x).cpu().numpy().astype(np.float64)

    def update(self, obs: dict[str, np.ndarray]) -> float:
        """One Adam step on this batch; the normalisation statistics take it in first."""
        x = rnd_features(obs, self.inputs, self.grid)
        if self.obs_stats is None:
            self.obs_stats = RunningMeanStd(x.shape[1:])
        self.obs_stats.update(x)
        loss = self._errors(self._normalised(x)).mean()
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        self.optimizer.step()
        return float(loss.detach())


class GoalNovelty:
    """RND on a goal env's states: on the observation vector (``observation``, A.4's MLP on what
    the policy reads), on the achieved goal's coordinates (``position``), or on its voxel as one one-hot vector per axis (``position-onehot``, as the
    mazes' cells, which removed the edge bias there, docs/methods.md; on FetchReach it
    measured mixed, docs/methods.md)."""

    def __init__(self, seed: int, learning_rate: float, space, inputs: str = "position", device: str = "cpu",
                 precision: str = "fp32", obs_dim: int | None = None):
        self.space, self.inputs = space, inputs
        dim = obs_dim if inputs == "observation" else len(space.low)
        self.rnd = RND(seed, learning_rate, inputs=inputs, grid=space.bins, goal_dim=dim, device=device,
                       precision=precision)

    def _features(self, obs: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        if self.inputs == "observation":  # A.4: RND an MLP on what the policy reads
            return {"observation": np.asarray(obs["observation"])}
        goals = np.asarray(obs["achieved_goal"])
        if self.inputs == "position":
            return {"achieved_goal": goals}
        return {"achieved_goal": self.space.voxel(goals)}

    def novelty(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        return self.rnd.novelty(self._features(obs))

    def update(self, obs: dict[str, np.ndarray]) -> None:
        self.rnd.update(self._features(obs))


class VisitCounts:
    """True visit counts of (x, y) cells (the counts oracle of Section 5.1): novelty is
    1/sqrt(n + 1), decreasing in the count n as a count-based bonus is."""

    def __init__(self, width: int, height: int):
        self.counts = np.zeros((height, width), np.int64)

    def novelty(self, obs: dict[str, np.ndarray]) -> np.ndarray:
        pos = np.asarray(obs["achieved_goal"])
        return 1.0 / np.sqrt(self.counts[pos[:, 1], pos[:, 0]] + 1.0)

    def update(self, obs: dict[str, np.ndarray]) -> None:
        pos = np.asarray(obs["achieved_goal"])
        np.add.at(self.counts, (pos[:, 1], pos[:, 0]), 1)
