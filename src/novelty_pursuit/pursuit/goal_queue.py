"""The bounded priority queue of novel states and goal selection from it (Section 4.1).

Entries are keyed by the state's achieved goal (its (x, y) cell on a maze): within a batch
only the most novel sample of a cell is offered, and a state whose cell is already queued
replaces that entry (its error is fresh, the queue having just been refreshed), so the queue holds up to ``capacity`` distinct
goals rather than many copies of one cell. When full, a newcomer enters only if it is more
novel than the least novel entry, which it evicts.

Goals are drawn from a softmax over the entries' novelty, not greedily (footnote 4). The
novelty values are standardised first (z = (e - mean) / std over the queue), so the
temperature means the same thing whatever the scale of RND errors at this point of
training: with temperature 1, an entry one standard deviation above another is e times as
likely to be chosen.
"""

from __future__ import annotations

import numpy as np


class NoveltyQueue:
    def __init__(self, capacity: int = 100, temperature: float = 1.0):
        if capacity <= 0:
            raise ValueError(f"queue size must be positive, got {capacity}")
        if temperature <= 0:
            raise ValueError(f"temperature must be positive, got {temperature}")
        self.capacity = capacity
        self.temperature = temperature
        self._entries: dict[tuple, tuple[float, dict[str, np.ndarray]]] = {}

    def __len__(self) -> int:
        return len(self._entries)

    @property
    def goals(self) -> np.ndarray:
        """The queued achieved goals ``[len, goal_dim]`` (``[0, 0]`` before the first push)."""
        if not self._entries:
            return np.zeros((0, 0), np.int64)
        return np.array([key for key in self._entries], dtype=np.int64).reshape(len(self), -1)

    @property
    def errors(self) -> np.ndarray:
        return np.array([e for e, _ in self._entries.values()], dtype=np.float64)

    def states(self) -> list[dict[str, np.ndarray]]:
        """The stored state of each entry, aligned with ``goals`` and ``errors``."""
        return [state for _, state in self._entries.values()]

    def push(self, goals: np.ndarray, errors: np.ndarray, states: dict[str, np.ndarray]) -> None:
        """Offer a batch of states (their achieved goals ``[B, d]``, novelty ``[B]`` and
        observations) to the queue."""
        outclassed = False  # once one newcomer fails to enter, the less novel rest cannot either
        offered: set[tuple] = set()
        for i in np.argsort(-errors, kind="stable"):  # most novel first
            key = tuple(int(v) for v in goals[i])
            if key in offered:  # a less novel sample of a cell this batch already offered
                continue
            offered.add(key)
            error = float(errors[i])
            if key in self._entries or len(self._entries) < self.capacity:
                self._entries[key] = (error, {k: v[i] for k, v in states.items()})
                continue
            if outclassed:
                continue
            weakest = min(self._entries, key=lambda k: self._entries[k][0])
            if error <= self._entries[weakest][0]:
                outclassed = True
                continue
            del self._entries[weakest]
            self._entries[key] = (error, {k: v[i] for k, v in states.items()})

    def refresh(self, novelty_fn) -> None:
        """Recompute every entry's novelty with the current estimator (errors go stale as
        the predictor learns)."""
        if not self._entries:
            return
        keys = list(self._entries)
        states = {k: np.stack([self._entries[key][1][k] for key in keys]) for k in self._entries[keys[0]][1]}
        errors = novelty_fn(states)
        self._entries = {key: (float(e), self._entries[key][1]) for key, e in zip(keys, errors)}

    def probabilities(self) -> np.ndarray:
        errors = self.errors
        spread = errors.std()
        z = (errors - errors.mean()) / spread if spread > 0 else np.zeros_like(errors)
        logits = z / self.temperature
        p = np.exp(logits - logits.max())
        return p / p.sum()

    def _draw(self, rng: np.random.Generator) -> tuple:
        """The key of one entry drawn from the softmax over standardised novelty."""
        if not self._entries:
            raise ValueError("cannot sample a goal from an empty queue")
        keys = list(self._entries)
        return keys[rng.choice(len(keys), p=self.probabilities())]

    def sample_state(self, rng: np.random.Generator) -> dict[str, np.ndarray]:
        """The stored state of one entry drawn as ``sample`` draws it: where the key is a
        voxel of a continuous goal space, the goal to pursue is the state's own achieved goal."""
        return self._entries[self._draw(rng)][1]

    def sample(self, rng: np.random.Generator) -> np.ndarray:
        """One goal drawn from the softmax over standardised novelty."""
        return np.array(self._draw(rng), dtype=np.int64)
