"""What novelty-pursuit needs from a goal-based gymnasium environment (``--env gym:ID``): the
adapter for envs whose observations are dicts with ``observation``, ``achieved_goal`` and
``desired_goal`` (gymnasium-robotics' Fetch tasks and any env built the same way).

The adapter states
- the achieved goal of a state: ``obs["achieved_goal"]`` (Fetch: the gripper's xyz);
- the goal space: its bounds (the env's own where ``achieved_goal`` is bounded; FetchReach's
  is unbounded, so ``FETCH_GOAL_BOUNDS``, A.3's table box; other unbounded goals get the
  range random episodes reach, widened), used to bin achieved goals into voxels;
- the distance d (Euclidean) and success threshold eps, read from the env's own
  ``compute_reward`` (``read_goal_reward``): the distance at which it stops paying success
  (Fetch's 0.05, PointMaze's and AntMaze's 0.45), so that the test which ends pi_g's pursuit is
  the one its reward pays for;
- the queue key of a goal: its voxel of side ``bin_size``;
- the goal reward: the env's own vectorised ``compute_reward(achieved, desired, info)``, and the
  range it pays in, read likewise (Fetch: [-1, 0]; the mazes: [0, 1]), which bounds the
  critic's targets (A.5's clip).
"""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from typing import ClassVar

import gymnasium as gym
import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.registry import DEFAULT_BIN_SIZE, gym_id
# A.3: "goals outside the table box (x 1.0-1.5, y 0.45-1.05, z 0.45-0.65) are resampled"
FETCH_GOAL_BOUNDS = (np.array([1.0, 0.45, 0.45]), np.array([1.5, 1.05, 0.65]))
BOUNDS_EPISODES = 10
PROBE_DISTANCES = 1025  # distances at which read_goal_reward asks compute_reward, per direction


def _register_robotics() -> None:
    # gymnasium-robotics prints a notice about its Adroit envs to stderr on import; none of
    # ours is an Adroit env, and a one-line error must stay one line
    try:
        with contextlib.redirect_stderr(io.StringIO()):
            import gymnasium_robotics
    except ImportError:  # Fetch is an extra; other goal envs may be registered without it
        return
    gym.register_envs(gymnasium_robotics)


def make_goal_env(env: str, **kwargs) -> gym.Env:
    """``gym.make`` of the id after ``gym:``, with a one-line error for an unknown id."""
    env_id = gym_id(env)
    _register_robotics()
    try:
        return gym.make(env_id, **kwargs)
    except (gym.error.Error, ValueError) as exc:  # ValueError: no id gymnasium can parse (gym:::)
        raise NoveltyPursuitError(f"unknown gymnasium environment {env_id!r} ({exc})") from None
    except ImportError as exc:  # gymnasium's module:id form names a module to import first
        raise NoveltyPursuitError(f"gymnasium environment {env_id!r}: cannot import its module ({exc})") from None
    except TypeError as exc:  # a keyword of --env-kwargs the env's constructor does not take
        raise NoveltyPursuitError(f"gymnasium environment {env_id!r} refuses its keyword arguments "
                                  f"{sorted(kwargs)} ({str(exc).split(' was raised')[0]})") from None


def _is_mujoco(env) -> bool:
    return type(getattr(env, "data", None)).__name__ == "MjData" and hasattr(env, "model")


def episode_boundary_state(env: gym.Env) -> dict:
    """What a MuJoCo goal env carries from one episode into the next: its random stream
    (the next reset's initial state and goal) and MuJoCo's whole integration state, the
    solver's warm start and the mocap bodies included. Fetch's reset sets qpos, qvel and time
    and runs mj_forward; on FetchReach, FetchPush and the sphere task the random stream alone
    was enough (measured), the integration state is kept for envs whose reset leaves more."""
    import mujoco

    u = env.unwrapped
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    physics = np.empty(mujoco.mj_stateSize(u.model, spec))
    mujoco.mj_getState(u.model, u.data, physics, spec)
    return {"np_random": u.np_random, "physics": physics}


def restore_episode_boundary_state(env: gym.Env, state: dict) -> None:
    """Put ``episode_boundary_state``'s record into a freshly made env of the same id."""
    import mujoco

    u = env.unwrapped
    u.np_random = state["np_random"]
    mujoco.mj_setState(u.model, u.data, state["physics"], mujoco.mjtState.mjSTATE_INTEGRATION)


def read_goal_reward(reward, low: np.ndarray, high: np.ndarray, declared: float | None = None,
                     env: str = "the env") -> tuple[float, tuple[float, float]]:
    """The success threshold and the reward range of a goal reward ``reward(achieved, desired,
    info)``, read from the reward itself: asked from the goal space's centre along each axis and
    one seeded direction, at distances 0 to the space's diagonal, a sparse reward pays its success
    value up to a distance and its failure value beyond, and the threshold is that distance,
    found by bisection. An env's declared ``distance_threshold`` must agree (and is then used
    as it is written, so that a float's last bit never moves pi_g's success test). A dense
    reward (no such step) takes the declared threshold, and without one it is refused in one line;
    so is a reward that pays the same everywhere, more for being farther, or differently by
    direction. The range is the least and the most it paid."""
    low, high = np.asarray(low, np.float64), np.asarray(high, np.float64)
    centre, diagonal = (low + high) / 2, float(np.linalg.norm(high - low))
    dim = len(centre)
    spoke = np.random.default_rng(0).normal(size=dim)
    directions = [*np.eye(dim), spoke / np.linalg.norm(spoke)]
    distances = np.linspace(0.0, diagonal, PROBE_DISTANCES)

    def pay(direction: np.ndarray, d: np.ndarray) -> np.ndarray:
        achieved = centre + np.asarray(d, np.float64)[:, None] * direction
        paid = np.asarray(reward(achieved, np.broadcast_to(centre, achieved.shape).copy(), None), np.float64)
        if paid.shape != (len(d),):
            raise NoveltyPursuitError(f"{env}'s compute_reward is not vectorised: {len(d)} goals gave rewards of shape "
                                      f"{paid.shape}; HER relabels goals in batches")
        return paid

    paid = [pay(u, distances) for u in directions]
    # + 0.0: a zero reward is +0.0 (Fetch pays -(d > eps), whose success is -0.0)
    lowest, highest = min(float(p.min()) for p in paid) + 0.0, max(float(p.max()) for p in paid) + 0.0
    if not np.isfinite([lowest, highest]).all() or lowest == highest:
        raise NoveltyPursuitError(f"{env}'s compute_reward pays {lowest:g} at every distance of an achieved goal from "
                                  "its desired goal: it says nothing of reaching a goal")
    if not all(set(np.unique(p)) <= {highest, lowest} for p in paid):
        if declared is None:
            raise NoveltyPursuitError(
                f"{env}'s compute_reward pays no success value up to a distance (a dense reward) and the env names no "
                "distance_threshold, so pi_g cannot tell a goal reached; use its sparse reward (e.g. --env-kwargs "
                "'{\"reward_type\": \"sparse\"}')")
        return float(declared), (lowest, highest)
    thresholds = []
    for u, p in zip(directions, paid):
        first_fail = int(np.argmax(p != highest))
        if p[0] != highest or np.any(p[first_fail:] == highest):
            raise NoveltyPursuitError(f"{env}'s compute_reward pays success ({highest:g}) elsewhere than up to a "
                                      "distance from the goal: no threshold of distance describes it")
        inside, outside = distances[first_fail - 1], distances[first_fail]
        for _ in range(60):  # to float64's resolution of the distance
            middle = 0.5 * (inside + outside)
            inside, outside = (middle, outside) if pay(u, np.array([middle]))[0] == highest else (inside, middle)
        thresholds.append(inside)
    threshold = float(np.median(thresholds))
    tolerance = 1e-6 * max(diagonal, 1.0)
    if max(thresholds) - min(thresholds) > tolerance:
        raise NoveltyPursuitError(f"{env}'s compute_reward pays success within {min(thresholds):g} to "
                                  f"{max(thresholds):g} by direction: the goal test here is a Euclidean distance")
    if declared is not None:
        if abs(float(declared) - threshold) > tolerance:
            raise NoveltyPursuitError(f"{env} names distance_threshold {float(declared):g}, but its compute_reward pays "
                                      f"success within {threshold:.6g}")
        threshold = float(declared)
    return threshold, (lowest, highest)


@dataclass
class GoalSpace:
    low: np.ndarray
    high: np.ndarray
    threshold: float
    bin_size: float = DEFAULT_BIN_SIZE

    def distance(self, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return np.linalg.norm(np.asarray(a) - np.asarray(b), axis=-1)

    def contains(self, goals: np.ndarray) -> np.ndarray:
        goals = np.asarray(goals)
        return np.all((goals >= self.low) & (goals <= self.high), axis=-1)

    def key(self, goals: np.ndarray) -> np.ndarray:
        """The voxel of each goal ``[B, d]`` (integer indices from the lower bound)."""
        return np.floor((np.asarray(goals) - self.low) / self.bin_size).astype(np.int64)

    def voxel(self, goals: np.ndarray) -> np.ndarray:
        """``key``, with goals outside the bounds in the nearest edge voxel (what the visit
        counts and one-hot RND inputs index)."""
        return np.clip(self.key(goals), 0, np.array(self.bins) - 1)

    bounded: ClassVar[bool] = True  # achieved goals outside the bounds are no valid goals (A.3)

    def visit_index(self, goals: np.ndarray) -> tuple[np.ndarray, ...]:
        return tuple(self.voxel(goals).T)

    @property
    def visit_shape(self) -> tuple[int, ...]:
        return self.bins

    def describe(self) -> dict:
        """The goal space as a run's config.json records it."""
        return {"low": self.low.tolist(), "high": self.high.tolist(), "threshold": self.threshold}

    @property
    def bins(self) -> tuple[int, ...]:
        return tuple(int(n) for n in np.ceil((self.high - self.low) / self.bin_size - 1e-9))


MAX_BINS_PER_AXIS = 10_000  # one-hot RND inputs hold one entry per bin of each axis
MAX_VOXELS = 10**6  # explore's visit histogram holds one entry per voxel


def check_bin_size(space: GoalSpace, env: str, max_voxels: int | None = None) -> None:
    """``--bin-size`` in the range the goal space allows: at most its widest side, at least the
    size that gives ``MAX_BINS_PER_AXIS`` bins along it, and with ``max_voxels`` (explore's
    histogram) at least the size that gives that many voxels; a one-line error else."""
    extent = space.high - space.low
    widest = float(extent.max())
    smallest = widest / MAX_BINS_PER_AXIS
    if max_voxels is not None:
        smallest = max(smallest, float(np.prod(extent) / max_voxels) ** (1.0 / len(extent)))
    too_many = max_voxels is not None and float(np.prod(np.array(space.bins, np.float64))) > max_voxels
    if not smallest <= space.bin_size <= widest or too_many:
        cap = f" and explore's histogram at most {max_voxels:,} voxels" if max_voxels is not None else ""
        raise NoveltyPursuitError(f"--bin-size {space.bin_size:g} on {env}: the goal space spans {widest:g} at its "
                                  f"widest{cap}, so the bin size must be in [{smallest:.3g}, {widest:g}]")


class GoalEnvAdapter:
    """The dimensions, goal space and goal reward of one goal-based env."""


    def __init__(self, env: str, bin_size: float = DEFAULT_BIN_SIZE, env_kwargs: dict | None = None):
        self.env_kwargs = dict(env_kwargs or {})  # the env's own options (the sphere task's spheres_in_goal)
        probe = make_goal_env(env, **self.env_kwargs)
        try:
            space = probe.observation_space
            if not isinstance(space, gym.spaces.Dict) or not {"observation", "achieved_goal",
                                                            "desired_goal"} <= set(space.spaces):
                raise NoveltyPursuitError(f"{env} has no dict observations with observation, achieved_goal and "
                                          "desired_goal; novelty-pursuit's goal space is the achieved goal")
            if not isinstance(probe.action_space, gym.spaces.Box):
                raise NoveltyPursuitError(f"{env} has {type(probe.action_space).__name__} actions; DDPG needs "
                                          "continuous (Box) actions")
            if not hasattr(probe.unwrapped, "compute_reward"):
                raise NoveltyPursuitError(f"{env} has no compute_reward(achieved_goal, desired_goal, info), "
                                          "which HER needs to relabel goals")
            self.env_id = env
            self.obs_dim = int(np.prod(space["observation"].shape))
            self.goal_dim = int(np.prod(space["achieved_goal"].shape))
            self.action_dim = int(np.prod(probe.action_space.shape))
            high = probe.action_space.high
            if not np.allclose(high, high.flat[0]) or not np.allclose(probe.action_space.low, -high):
                raise NoveltyPursuitError(f"{env}'s actions are not in a symmetric box [-u, u]")
            self.max_u = float(high.flat[0])
            self.horizon = int(probe.spec.max_episode_steps or 0)
            if self.horizon <= 0:
                raise NoveltyPursuitError(f"{env} has no episode limit (max_episode_steps); HER stores whole episodes")
            low, high = self._goal_bounds(probe, space["achieved_goal"])
            self._reward = probe.unwrapped.compute_reward
            threshold, self.reward_range = read_goal_reward(  # of the goal reward compute_reward gives (HER)
                self._reward, low, high, getattr(probe.unwrapped, "distance_threshold", None), env)
            self.goal_space = GoalSpace(low, high, threshold, bin_size)
            check_bin_size(self.goal_space, env)
        except NoveltyPursuitError:
            probe.close()
            raise
        self._probe = probe
        # of the env's own step rewards: a task may state them (the four-sphere task does); a goal
        # env's step reward is its goal reward for the desired goal
        self.task_reward_range = tuple(getattr(probe.unwrapped, "reward_bounds", self.reward_range))

    @staticmethod
    def _goal_bounds(env: gym.Env, space: gym.spaces.Box) -> tuple[np.ndarray, np.ndarray]:
        """The env's own bounds where finite; A.3's table box for FetchReach's gripper (the
        paper's setting, also the four-sphere task's); else, for any other unbounded goal
        (FetchPush's object rests on the table, below A.3's box), the range of the achieved
        goals of ``BOUNDS_EPISODES`` random episodes (seeded), widened by half of it on each side."""
        low, high = np.asarray(space.low, np.float64), np.asarray(space.high, np.float64)
        if np.all(np.isfinite(low)) and np.all(np.isfinite(high)):
            return low, high
        if hasattr(env.unwrapped, "goal_bounds"):  # an env that states its own (the sphere task)
            return tuple(np.asarray(b, np.float64).copy() for b in env.unwrapped.goal_bounds)
        if "FetchReach" in env.spec.id:
            return FETCH_GOAL_BOUNDS[0].copy(), FETCH_GOAL_BOUNDS[1].copy()
        rng = np.random.default_rng(0)
        env.action_space.seed(0)
        seen = []
        for episode in range(BOUNDS_EPISODES):
            obs, _ = env.reset(seed=episode)
            seen.append(obs["achieved_goal"])
            for _ in range(env.spec.max_episode_steps or 50):
                obs, *_ = env.step(rng.uniform(env.action_space.low, env.action_space.high))
                seen.append(obs["achieved_goal"])
        seen = np.asarray(seen, np.float64)
        lo, hi = seen.min(0), seen.max(0)
        margin = np.maximum(0.5 * (hi - lo), DEFAULT_BIN_SIZE)
        return lo - margin, hi + margin

    def compute_reward(self, achieved: np.ndarray, desired: np.ndarray) -> np.ndarray:
        return np.asarray(self._reward(achieved, desired, None), np.float32)

    @property
    def has_return_bound(self) -> bool:
        """Whether the env states, per observation, the most an episode can still collect
        (``return_bound``; the sphere task does)."""
        return hasattr(self._probe.unwrapped, "return_bound")

    def return_bound(self, obs: np.ndarray) -> np.ndarray:
        return np.asarray(self._probe.unwrapped.return_bound(obs), np.float32)

    @property
    def resumable(self) -> bool:
        """Whether a run's envs can be saved between episodes (``episode_boundary_state``)."""
        return _is_mujoco(self._probe.unwrapped)

    # pickled for --resume without its probe env: a loaded adapter makes a fresh one
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k not in ("_probe", "_reward")}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._probe = make_goal_env(self.env_id, **self.env_kwargs)
        self._reward = self._probe.unwrapped.compute_reward

    def make(self, **kwargs) -> gym.Env:
        return make_goal_env(self.env_id, **{**self.env_kwargs, **kwargs})

    def close(self) -> None:
        self._probe.close()


@contextlib.contextmanager
def open_adapter(env: str, bin_size: float, env_kwargs: dict | None = None, max_voxels: int | None = None, check=None):
    """A goal env's adapter, checked before anything is written (with ``max_voxels`` the voxel
    count of its goal space, with ``check(adapter)`` whatever else the run needs of it);
    closed after."""
    adapter = GoalEnvAdapter(env, bin_size, env_kwargs)
    try:
        if max_voxels is not None:
            check_bin_size(adapter.goal_space, env, max_voxels)
        if check is not None:
            check(adapter)
        yield adapter
    finally:
        adapter.close()
