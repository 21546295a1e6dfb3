"""ACER's trajectory replay, of the rollouts ``collect.RolloutCollector`` returns.

A rollout is a flat dict of NumPy arrays with leading dims ``[N envs, T steps]``
(``[N, T+1]`` for observations); nested observation keys are spelt ``"obs/image"``,
``"final_obs/achieved_goal"``. Flat dicts let the replay buffer store any extra field a method
adds (a goal, an intrinsic reward) without knowing about it.
"""

from __future__ import annotations

import numpy as np
import torch

Rollout = dict[str, np.ndarray]


class TrajectoryReplay:
    """ACER's replay (as in baselines): a ring of whole rollouts; a sample takes, for each
    env index, that env's trajectory from a uniformly drawn stored rollout.

    A slot of the ring can also hold a rollout by reference to another replay's newest one
    (``borrow``): pi_e learns from every rollout of pi_g, which pi_g's replay already stores,
    so pi_e's replay points at them instead of keeping a copy of its own. A slot's data lie at
    a position of the storage that only its own rollouts take, reused as the ring turns, so
    the storage fills only as far as the most rollouts of its own it has held at once (about
    half, as the turns alternate; NumPy backs large arrays with 2 MiB pages, so positions left
    between written ones would still take memory). Without borrowing, slot and position are
    the same."""

    def __init__(self, capacity_transitions: int, example: Rollout):
        n, t = example["actions"].shape
        self.capacity = max(1, capacity_transitions // (n * t))
        self.transitions_per_rollout = n * t
        self._storage = {k: np.zeros((self.capacity, *v.shape), v.dtype) for k, v in example.items()}
        self._next = 0
        self._size = 0
        self._init_lending(claimed=0)

    def _init_lending(self, claimed: int) -> None:
        self.added = 0  # rollouts ever added to the ring, borrowed ones included
        self._at = np.full(self.capacity, -1, np.int64)  # per slot: its storage position, -1 if borrowed or empty
        self._at[:claimed] = np.arange(claimed)
        self._claimed = claimed  # positions [0, claimed) have held data
        self._free: list[int] = []  # positions that a borrowed rollout's slot gave up
        self._lender: TrajectoryReplay | None = None
        self._lent = np.full(self.capacity, -1, np.int64)  # per slot: the lender's rollout number, or -1
        self._lent_at = np.zeros(self.capacity, np.int64)  # per slot: where the lender holds it

    def __getstate__(self) -> dict:
        """A resume point keeps the storage positions that have held data, not the zeros
        beyond them (a run's early resume points, and pi_e's half that borrowing leaves)."""
        claimed = self._claimed
        return {**self.__dict__, "_storage": {k: v[:claimed] for k, v in self._storage.items()},
                "_stored_positions": claimed}

    def __setstate__(self, state: dict) -> None:
        claimed = state.pop("_stored_positions")
        stored, state["_storage"] = state["_storage"], {}
        for key, values in stored.items():
            state["_storage"][key] = np.zeros((state["capacity"], *values.shape[1:]), values.dtype)
            state["_storage"][key][:claimed] = values
        self.__dict__.update(state)

    @property
    def num_transitions(self) -> int:
        return self._size * self.transitions_per_rollout

    def add(self, rollout: Rollout) -> None:
        slot = self._next
        at = self._at[slot]
        if at < 0:
            at = self._free.pop() if self._free else self._claimed
            self._claimed = max(self._claimed, at + 1)
        for key, store in self._storage.items():
            store[at] = rollout[key]
        self._at[slot], self._lent[slot] = at, -1
        self._advance()

    def borrow(self, lender: TrajectoryReplay) -> None:
        """Store ``lender``'s newest rollout by reference. It stays valid while it is in this
        ring: the lender must add at least as many rollouts to a ring at least as large
        (pi_g's replay: one per pi_g turn, as pi_e's borrows one); ``_gather`` checks it."""
        if self._lender is None:
            if lender.capacity < self.capacity or not set(self._storage) <= set(lender._storage):
                raise ValueError("a replay borrows from a ring at least as large that stores its keys")
            self._lender = lender
        elif lender is not self._lender:
            raise ValueError("a replay borrows from one lender only")
        if lender._size == 0:
            raise ValueError("the lender holds no rollout to borrow")
        slot = self._next
        if self._at[slot] >= 0:
            self._free.append(int(self._at[slot]))
        self._at[slot] = -1
        self._lent[slot] = lender.added - 1
        self._lent_at[slot] = lender._at[(lender._next - 1) % lender.capacity]
        self._advance()

    def _advance(self) -> None:
        self._next = (self._next + 1) % self.capacity
        self._size = min(self._size + 1, self.capacity)
        self.added += 1

    def newest_is(self, rollout: Rollout) -> bool:
        """Whether the newest stored rollout (one of its own) took ``rollout``'s actions with
        its behaviour probabilities: the check that a borrower is lent the right one."""
        if self._size == 0:
            return False
        at = self._at[(self._next - 1) % self.capacity]
        return at >= 0 and all(np.array_equal(self._storage[k][at], rollout[k]) for k in ("actions", "behaviour_probs"))

    def sample(self, rng: np.random.Generator) -> Rollout:
        return self._gather(self._draw_slots(rng))

    def _draw_slots(self, rng: np.random.Generator) -> np.ndarray:
        if self._size == 0:
            raise ValueError("cannot sample from an empty replay buffer")
        n = next(iter(self._storage.values())).shape[1]
        return rng.integers(0, self._size, size=n)

    def _gather(self, slots: np.ndarray) -> Rollout:
        envs = np.arange(len(slots))
        at = self._at[slots]
        sample = {k: store[np.maximum(at, 0), envs] for k, store in self._storage.items()}
        borrowed = self._lent[slots] >= 0
        if borrowed.any():
            lender = self._lender
            if (lender.added - 1 - self._lent[slots[borrowed]] >= lender.capacity).any():
                raise RuntimeError("a borrowed rollout was overwritten in its lender's ring")
            lent_at = self._lent_at[slots[borrowed]]
            for key in sample:
                sample[key][borrowed] = lender._storage[key][lent_at, envs[borrowed]]
        return sample

    def sample_timeline(self, rng: np.random.Generator, keys: tuple[str, ...],
                        future_rollouts: int) -> tuple[Rollout, dict[str, np.ndarray], np.ndarray]:
        """A replay sample plus, for each env, the ``keys`` of the rollouts stored after it
        (up to ``future_rollouts`` of them) joined into one timeline ``[N, (1 + F) * T, ...]``,
        and a mask of which timeline steps exist (the newest stored rollout ends it). Rollouts
        of one env index in consecutive ring slots are consecutive in time, so the future of
        a segment is the next slots'."""
        if self._lender is not None:
            raise ValueError("a replay that borrows rollouts has no timeline of its own")
        slots = self._draw_slots(rng)
        newest = (self._next - 1) % self.capacity
        ahead = (newest - slots) % self.capacity  # how many stored rollouts follow each slot
        offsets = np.arange(future_rollouts + 1)
        later = (slots[:, None] + offsets[None, :]) % self.capacity  # [N, 1 + F]
        exists = offsets[None, :] <= ahead[:, None]
        envs = np.arange(len(slots))[:, None]
        t = next(iter(self._storage.values())).shape[2]
        timeline = {}
        for key in keys:
            store = self._storage[key]
            at = self._at[later]
            values = store[np.maximum(at, 0), envs]  # [N, 1 + F, T, ...]
            values[at < 0] = 0  # slots not filled yet read as zeros, as they are stored
            timeline[key] = values.reshape(len(slots), -1, *values.shape[3:])
        valid = np.repeat(exists, t, axis=1)
        return self._gather(slots), timeline, valid


class FrameStackReplay(TrajectoryReplay):
    """``TrajectoryReplay`` for an image observation that is a stack of the last k frames
    (Mario's 84 x 84 x 4, whose reset repeats the first frame k times): it stores each
    rollout's first stack and then only each step's newest frame, and each ended step's final
    frame, and rebuilds the stacks on sampling, as baselines' ACER buffer does. A stack is
    k x larger than a frame, so a replay of them takes about 1/k of the memory (Mario: 2.5 MB a
    rollout of 8 x 20 steps, against 9.2 MB). Final observations come back exact where an
    episode ended (the only steps ACER and HER read them at)."""

    def __init__(self, capacity_transitions: int, example: Rollout):
        super().__init__(capacity_transitions, self._compact(example))

    def add(self, rollout: Rollout) -> None:
        super().add(self._compact(rollout))

    def _gather(self, slots: np.ndarray) -> Rollout:
        return self._expand(super()._gather(slots))

    @staticmethod
    def _compact(rollout: Rollout) -> Rollout:
        compact = {k: v for k, v in rollout.items() if k not in ("obs/image", "final_obs/image")}
        stacks = rollout["obs/image"]  # [N, T + 1, H, W, k]
        compact["obs/image_first"] = stacks[:, 0]
        compact["obs/image_frames"] = stacks[:, 1:, ..., -1]
        compact["final_obs/image_frames"] = rollout["final_obs/image"][..., -1]
        return compact

    @staticmethod
    def _expand(sample: Rollout) -> Rollout:
        first, frames = sample.pop("obs/image_first"), sample.pop("obs/image_frames")
        finals = sample.pop("final_obs/image_frames")
        n, t = frames.shape[:2]
        ended = sample["terminated"] | sample["truncated"]
        stacks = np.empty((n, t + 1, *first.shape[1:]), first.dtype)
        stacks[:, 0] = first
        for step in range(t):
            newest = frames[:, step, ..., None]
            stacks[:, step + 1, ..., :-1] = np.where(ended[:, step, None, None, None], newest,
                                                     stacks[:, step, ..., 1:])  # a reset repeats its first frame
            stacks[:, step + 1, ..., -1:] = newest
        sample["obs/image"] = stacks
        sample["final_obs/image"] = np.concatenate([stacks[:, :-1, ..., 1:], finals[..., None]], axis=-1)
        return sample


def next_values(rollout: Rollout, key: str) -> np.ndarray:
    """``key`` of the observation after each step ``[N, T, ...]``: the next observation, or
    the final one where an episode ended (the next stored one is already the reset's)."""
    obs, final = rollout[f"obs/{key}"][:, 1:], rollout[f"final_obs/{key}"]
    ended = rollout["terminated"] | rollout["truncated"]
    return np.where(ended.reshape(*ended.shape, *([1] * (obs.ndim - 2))), final, obs)


def rollout_to_torch(rollout: Rollout) -> dict:
    """Nest ``obs/*`` and ``final_obs/*`` into dicts of tensors, as ``ACER.update`` reads them."""
    batch: dict = {"obs": {}, "final_obs": {}}
    for key, value in rollout.items():
        tensor = torch.from_numpy(value)
        head, _, tail = key.partition("/")
        if tail:
            batch[head][tail] = tensor
        else:
            batch[key] = tensor
    return batch
