"""Where pi_g's goals come from: novelty-pursuit's queue (Section 4.1, the paper's), or the
least dense achieved goal (MEGA: Pitis et al., "Maximum Entropy Gain Exploration for Long
Horizon Multi-goal Reinforcement Learning", 2020), a peer of the queue and not the paper's.

MEGA's goal selection, as its code (``mrl``'s ``DensityAchievedGoalCuriosity`` with
``RawKernelDensity``, ``train_mega.py``'s defaults) runs it:
- every achieved goal seen is kept (``CAPACITY`` at most, the oldest overwritten);
- after each turn a Gaussian kernel density estimate is fitted to ``KDE_SAMPLES`` of them,
  drawn uniformly, each axis standardised by the sample's mean and standard deviation (+1e-4),
  bandwidth ``BANDWIDTH`` in those units (MEGA's rule: 0.1 on normalised goals);
- each episode ``CANDIDATES`` achieved goals are drawn uniformly from those kept and the least
  dense is pursued;
- where pi_g has a value for goals (a goal env's DDPG critic on its sparse goal reward), a
  candidate whose value from the episode's first state, Q(s0, g, pi(s0, g)), is below a
  cut-off is passed over (if all are, the one pi_g values most is taken); the cut-off starts
  at -3 on the reward scale [-1, 0] and, every 10 pursued episodes, moves 1 lower where pi_g
  reached at least 70% of their goals and 1 higher where at most 30%, within
  [-(1 - r^(0.8 T)) / (1 - r), -3] (r = min(gamma, 0.99), T the horizon). On the discrete
  envs pi_g's value is that of Eq. 3's shaping (its return is the distance gained, not
  whether it arrives) and the planning oracle has none: no cut-off there, MEGA's "no Q
  cutoff" ablation; likewise on a goal env with ``--goal-reward shaping`` (``pi_g_shaping`` experience) (explore's
  default; the row novelty-pursuit-min-density keeps MEGA's sparse reward and its cut-off).

Everything else (pi_g, random actions past the goal, pi_e) is novelty-pursuit's; no RND runs.
"""

from __future__ import annotations

import collections
import math

import numpy as np

import novelty_pursuit.run.streams as streams
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.pursuit.goal_queue import NoveltyQueue
from novelty_pursuit.pursuit.novelty_tracker import NoveltyTracker

GOAL_SELECTIONS = ("novelty", "min-density")
CANDIDATES = 100  # train_mega.py's num_sampled_ags
KDE_SAMPLES = 10_000
BANDWIDTH = 0.1
CAPACITY = 1_000_000  # MEGA draws from its replay's achieved goals (1M transitions)
SHOWN = 100  # the latest goals drawn, which a run's result shows where the queue's would be


def check_goal_selection(selection: str, method: str, methods: tuple[str, ...]) -> None:
    """min-density chooses pi_g's goals; only ``methods`` pursue goals that it can choose."""
    if selection == "min-density" and method not in methods:
        raise NoveltyPursuitError(f"--goal-selection min-density chooses the goals novelty-pursuit pursues; "
                                  f"{method} has none to choose (it runs with {', '.join(methods)})")


def goal_tracker(pursuit, estimator, space, seed: int, value=None):
    """What the run's explorer observes states with and draws goals from: the novelty tracker
    (``estimator()``'s novelty, the queue) or, with ``goal_selection`` min-density, MEGA's
    ``MinDensityGoals`` (``value``: pi_g's ``ValueCutoff``, or None)."""
    if pursuit.goal_selection == "min-density":
        return MinDensityGoals(space, streams.rng(seed, streams.DENSITY), value)
    return NoveltyTracker(estimator(), NoveltyQueue(pursuit.queue_size, pursuit.temperature), space)


class ValueCutoff:
    """MEGA's cut-off of goals pi_g's value says it cannot reach (module docstring).
    ``value(obs [k, o], goals [k, g]) -> Q [k]`` on the env's reward scale ``reward_range``,
    rescaled to [-1, 0] per step so that the cut-off's units are MEGA's."""

    def __init__(self, value, reward_range: tuple[float, float], gamma: float, horizon: int,
                 start: float = -3.0, window: int = 10, success_band: tuple[float, float] = (0.3, 0.7)):
        self.value = value
        lo, hi = reward_range
        self.offset, self.scale = hi / (1.0 - gamma), max(hi - lo, 1e-8)
        r = min(gamma, 0.99)
        self.floor = -(1.0 - r ** (0.8 * horizon)) / (1.0 - r)
        self.start, self.success_band = start, success_band
        self.lowest = self.cutoff = max(start, self.floor)
        self.outcomes: collections.deque = collections.deque(maxlen=window)

    def values(self, obs: np.ndarray, goals: np.ndarray) -> np.ndarray:
        return (np.asarray(self.value(obs, goals), np.float64) - self.offset) / self.scale

    def record(self, reached) -> None:
        """Whether each pursued episode's goal was reached."""
        self.outcomes.extend(bool(r) for r in reached)

    def adapt(self, values: np.ndarray) -> None:
        if len(self.outcomes) < self.outcomes.maxlen:
            return
        self.lowest = max(self.floor, min(float(values.min()), self.lowest))
        rate = float(np.mean(self.outcomes))
        if rate >= self.success_band[1]:
            self.cutoff = max(self.lowest, self.cutoff - 1.0)
            self.outcomes.clear()
        elif rate <= self.success_band[0]:
            self.cutoff = max(min(self.start, self.cutoff + 1.0), self.floor)
            self.outcomes.clear()


class MinDensityGoals:
    """MEGA's goal selection in the queue's place: it observes each turn's states as the
    novelty tracker does (keeping their achieved goals, only those inside a bounded goal space,
    as the queue keeps only valid goals) and draws goals (``sample``, ``choose``). ``goals``/``errors``: the latest goals drawn and their rarity (-log density),
    shown where the queue's entries would be."""

    def __init__(self, space, rng: np.random.Generator, cutoff: ValueCutoff | None = None):
        self.space, self.rng, self.cutoff = space, rng, cutoff
        self._kept: np.ndarray | None = None
        self._size = self._next = 0
        self._kde = self._mean = self._std = None
        self._shown: collections.deque = collections.deque(maxlen=SHOWN)

    @property
    def queue(self) -> MinDensityGoals:  # what draws the goals, in the queue's place
        return self

    @property
    def estimator(self) -> MinDensityGoals:  # what scores states, in the novelty estimator's place
        return self

    def novelty(self, states: dict[str, np.ndarray]) -> np.ndarray:
        """A state's rarity: -log density of its achieved goal."""
        return -self.log_density(states["achieved_goal"])

    def __len__(self) -> int:
        return self._size

    def observe(self, states: dict[str, np.ndarray]) -> None:
        goals = np.asarray(states["achieved_goal"])
        if self.space.bounded:
            goals = goals[self.space.contains(goals)]
        if not len(goals):
            return
        if self._kept is None:
            self._kept = np.zeros((CAPACITY, goals.shape[1]), goals.dtype)
        goals = goals[-CAPACITY:]  # a ring: the oldest overwritten
        at = (self._next + np.arange(len(goals))) % CAPACITY
        self._kept[at] = goals
        self._next = int((at[-1] + 1) % CAPACITY)
        self._size = min(CAPACITY, self._size + len(goals))
        self._fit()

    def pursued(self, reached) -> None:
        """Whether each pursued episode reached its goal: what MEGA's cut-off moves by."""
        if self.cutoff is not None:
            self.cutoff.record(reached)

    def _fit(self) -> None:
        from sklearn.neighbors import KernelDensity

        sample = self._kept[self.rng.integers(0, self._size, KDE_SAMPLES)].astype(np.float64)
        self._mean, self._std = sample.mean(0), sample.std(0) + 1e-4
        self._kde = KernelDensity(kernel="gaussian", bandwidth=BANDWIDTH).fit((sample - self._mean) / self._std)

    def log_density(self, goals: np.ndarray) -> np.ndarray:
        return self._kde.score_samples((np.asarray(goals, np.float64) - self._mean) / self._std)

    def choose(self, rng: np.random.Generator, obs: np.ndarray | None = None, n: int = 1) -> np.ndarray:
        """``n`` goals, each the least dense of ``CANDIDATES`` drawn from the achieved goals kept;
        with a cut-off, from ``obs`` (each episode's first observation, ``[n, o]``)."""
        if not self._size:
            raise ValueError("cannot choose a goal before any achieved goal was seen")
        candidates = self._kept[rng.integers(0, self._size, (n, CANDIDATES))]
        density = self.log_density(candidates.reshape(n * CANDIDATES, -1)).reshape(n, CANDIDATES)
        scores = density
        if self.cutoff is not None and obs is not None:
            values = self.cutoff.values(np.repeat(obs, CANDIDATES, axis=0),
                                        candidates.reshape(n * CANDIDATES, -1)).reshape(n, CANDIDATES)
            self.cutoff.adapt(values)
            unreachable = values < self.cutoff.cutoff
            # MEGA's ranking: any candidate above the cut-off before any below it; among those
            # below, the one pi_g values most
            scores = np.where(unreachable, math.inf, scores)
            none = unreachable.all(axis=1)
            scores[none] = -values[none]
        best = scores.argmin(axis=1)
        chosen = candidates[np.arange(n), best]
        for goal, score in zip(chosen, -density[np.arange(n), best]):
            self._shown.append((goal, float(score)))
        return chosen

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        return self.choose(rng)[0]

    @property
    def goals(self) -> np.ndarray:
        if not self._shown:
            return np.zeros((0, 0), np.int64)
        return np.stack([g for g, _ in self._shown])

    @property
    def errors(self) -> np.ndarray:
        return np.array([e for _, e in self._shown], np.float64)

    def states(self) -> list[dict[str, np.ndarray]]:
        return [{"achieved_goal": g} for g, _ in self._shown]
