"""SuperMarioBros (Section 5, A.3) as a gymnasium env: gym-super-mario-bros 7.4.0's levels on
the nes-py 8.2.1 emulator, with A.3's preprocessing, in one adapter of our own.

Why an adapter: both packages speak gym 0.26's API (``step`` returns four values, ``reset``
takes no ``seed`` through ``JoypadSpace``, so shimmy's ``GymV26Environment-v0`` fails on it),
and both read the emulator's memory as NumPy ``uint8`` scalars and do arithmetic on them,
which NumPy 2 refuses (``OverflowError``: the ROM header's ``16 * size`` and the RAM's
``x_hi * 0x100 + x_lo``). ``_allow_numpy2`` makes the ROM header and every RAM read Python
ints (the values are the same bytes; only the arithmetic changes from wrapping uint8 to
int), so the project keeps one NumPy for every env. We drive ``SuperMarioBrosEnv`` directly:
no ``gym.make``, no gym wrappers.

A.3's preprocessing, and where the paper is silent what the authors' prototype used (the
issue names it; baselines' Atari wrappers with ``episode_life`` off):
- actions: ``SIMPLE_MOVEMENT``'s 7 button combinations;
- sticky actions with probability 0.25, per emulator frame (as RND's ``StickyActionEnv``,
  which sits inside the frame skip: each frame repeats the previous frame's buttons with
  probability 0.25);
- max-and-skip: an agent step is 4 frames, the observation the pixel-wise max of the last two
  (baselines' ``MaxAndSkipEnv``), the reward summed over the 4;
- grey scale, 84 x 84 (baselines' ``WarpFrame``; PIL's bilinear resize here), a stack of the
  last 4 frames, channels last, uint8;
- up to 30 no-ops at reset (baselines' ``NoopResetEnv``: 1 to 30, drawn from the env's seed);
- at most 800 agent steps (truncation); the episode ends when Mario dies or reaches the
  flag (the single-level env's own end), so a death sends him back to the origin;
- reward: ``mario_reward`` (below).

``info`` carries the emulator's ``x_pos``, ``y_pos``, ``flag_get``, ``life``, ``time``, ...
and ``achieved_goal`` = (x_pos, y_pos), the goal space novelty-pursuit explores on Mario
(A.3: "the x, y coordinates of Mario").
"""

from __future__ import annotations

import contextlib
import functools
import io
import warnings

import gymnasium as gym
import numpy as np
from PIL import Image

from novelty_pursuit.envs.task import DiscreteTask, episode_limit
from novelty_pursuit.registry import MARIO_LEVELS as LEVELS
from novelty_pursuit.registry import MARIO_MAX_STEPS, MARIO_REWARD
from novelty_pursuit.registry import MARIO_REWARDS as REWARDS
# nes-py's JoypadSpace bits; SIMPLE_MOVEMENT of gym-super-mario-bros' actions.py
_BUTTONS = {"right": 0b10000000, "left": 0b01000000, "down": 0b00100000, "up": 0b00010000,
            "start": 0b00001000, "select": 0b00000100, "B": 0b00000010, "A": 0b00000001, "NOOP": 0}
SIMPLE_MOVEMENT = (("NOOP",), ("right",), ("right", "A"), ("right", "B"), ("right", "A", "B"), ("A",), ("left",))
_GREY = np.array([0.299, 0.587, 0.114], np.float32)  # ITU-R 601 luma, as OpenCV's RGB2GRAY


def mario_reward(frame_rewards: float, flag_get: bool, mode: str = MARIO_REWARD, flag_reward: float = 50.0,
                 score_gain: int = 0, died: bool = False) -> float:
    """An agent step's reward, read one of three ways (docs/environments.md, "The reward").

    ``clip`` (A.3: "external reward clipping (except that 50 for getting flag)"): the sign of
    the step's summed emulator reward (gym-super-mario-bros': x progress, the clock's ticks,
    -25 on death), as baselines' ``ClipRewardEnv``, and ``flag_reward`` in its place on the
    step that reaches the flag. ``score`` (Section 5: "based on the score given by the NES
    simulator [...] clipped into -1 and +1 except +50 for a flag"): +1 on a step whose game
    score rose (``score_gain``: coins, bricks, enemies), -1 on the step Mario dies, their sum
    clipped into [-1, +1], and ``flag_reward`` on the flag's step. ``raw``: the emulator's sum."""
    if mode == "raw":
        return float(frame_rewards)
    if mode not in REWARDS:
        raise ValueError(f"unknown Mario reward {mode!r}; known: {', '.join(REWARDS)}")
    if flag_get:
        return float(flag_reward)
    if mode == "score":
        return float(np.clip(float(score_gain > 0) - float(died), -1.0, 1.0))
    return float(np.sign(frame_rewards))


class _IntRAM:
    """The emulator's RAM with reads as Python ints (writes go through unchanged)."""

    def __init__(self, ram: np.ndarray):
        self._ram = ram

    def __getitem__(self, index):
        value = self._ram[index]
        return int(value) if np.ndim(value) == 0 else value.astype(np.int64)

    def __setitem__(self, index, value) -> None:
        self._ram[index] = value


def _allow_numpy2() -> None:
    """Patch nes-py's uint8 arithmetic once (see the module's docstring)."""
    import nes_py._rom as rom
    from nes_py.nes_env import NESEnv

    if getattr(NESEnv, "_novelty_pursuit_int_ram", False):
        return
    rom.ROM.header = property(lambda self: self.raw_data[:16].astype(np.int64))
    ram_buffer = NESEnv._ram_buffer
    NESEnv._ram_buffer = lambda self: _IntRAM(ram_buffer(self))
    NESEnv._novelty_pursuit_int_ram = True


def import_smb():
    try:
        # gym 0.26 prints an "unmaintained" notice to stderr on import, and warns; we use
        # none of gym itself, and a one-line error must stay one line
        with warnings.catch_warnings(), contextlib.redirect_stderr(io.StringIO()):
            warnings.simplefilter("ignore")
            _allow_numpy2()
            from gym_super_mario_bros.smb_env import SuperMarioBrosEnv
    except ImportError as exc:
        from novelty_pursuit.errors import NoveltyPursuitError

        raise NoveltyPursuitError(f"SuperMarioBros needs the mario extra (pip install -e \".[mario]\"): {exc}") from None
    return SuperMarioBrosEnv


class MarioEnv(gym.Env):
    metadata = {"render_modes": ["rgb_array"], "render_fps": 15}

    def __init__(self, level: str = "1-1", sticky_prob: float = 0.25, frame_skip: int = 4, max_steps: int = 800,
                 noop_max: int = 30, frame_stack: int = 4, size: int = 84, reward: str = MARIO_REWARD,
                 flag_reward: float = 50.0, render_mode: str | None = None):
        if level not in LEVELS:
            raise ValueError(f"unknown level {level!r}; known: {', '.join(LEVELS)}")
        if reward not in REWARDS:
            raise ValueError(f"unknown Mario reward {reward!r}; known: {', '.join(REWARDS)}")
        self._target = tuple(int(part) for part in level.split("-"))
        self.nes = import_smb()(target=self._target)
        self._buttons_since_reset: list[int] = []  # every emulator frame's buttons: the state, replayable
        self.level, self.sticky_prob, self.frame_skip, self.max_steps = level, sticky_prob, frame_skip, max_steps
        self.noop_max, self.frame_stack, self.size = noop_max, frame_stack, size
        self.reward_mode, self.flag_reward, self.render_mode = reward, flag_reward, render_mode
        self.buttons = np.array([sum(_BUTTONS[b] for b in combo) for combo in SIMPLE_MOVEMENT], np.uint8)
        self.action_space = gym.spaces.Discrete(len(SIMPLE_MOVEMENT))
        self.observation_space = gym.spaces.Box(0, 255, (size, size, frame_stack), np.uint8)
        self._stack = np.zeros((size, size, frame_stack), np.uint8)
        self._frame = None  # the last raw RGB frame, for render
        self._last_buttons = 0
        self._steps = 0
        self._score = 0  # the game score after the last step (the score reading pays its rises)

    def _preprocess(self, frame: np.ndarray) -> np.ndarray:
        grey = (frame.astype(np.float32) @ _GREY).astype(np.uint8)
        return np.asarray(Image.fromarray(grey).resize((self.size, self.size), Image.BILINEAR))

    def _push(self, frame: np.ndarray) -> np.ndarray:
        self._stack = np.roll(self._stack, -1, axis=-1)
        self._stack[..., -1] = self._preprocess(frame)
        return self._stack.copy()

    def _info(self, info: dict) -> dict:
        return {**info, "achieved_goal": np.array([info["x_pos"], info["y_pos"]], np.float32)}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        frame = self.nes.reset()
        info = self.nes._get_info()
        self._buttons_since_reset = []
        for _ in range(int(self.np_random.integers(1, self.noop_max + 1)) if self.noop_max else 0):
            frame, _, done, info = self.nes.step(0)
            self._buttons_since_reset.append(0)
            if done:  # cannot happen in 30 frames of the level's start; kept as NoopResetEnv does
                frame, info = self.nes.reset(), self.nes._get_info()
                self._buttons_since_reset = []
        self._last_buttons, self._steps, self._frame = 0, 0, frame
        self._score = int(info["score"])
        self._stack[:] = self._preprocess(frame)[..., None]  # the first stack repeats the first frame
        return self._stack.copy(), self._info(info)

    def step(self, action):
        wanted = int(self.buttons[int(action)])
        total, done, flag, last_two = 0.0, False, False, []
        for _ in range(self.frame_skip):
            buttons = self._last_buttons if self.np_random.random() < self.sticky_prob else wanted
            self._last_buttons = buttons
            frame, reward, done, info = self.nes.step(buttons)
            self._buttons_since_reset.append(buttons)
            total += reward
            flag |= bool(info["flag_get"])
            last_two = (last_two + [frame])[-2:]
            if done:
                break
        self._frame = last_two[-1]
        self._steps += 1
        obs = self._push(np.maximum(*last_two) if len(last_two) == 2 else last_two[0])
        gain, self._score = int(info["score"]) - self._score, int(info["score"])
        # a single level's episode ends only by the flag or by a death (the clock's end included)
        reward = mario_reward(total, flag, self.reward_mode, self.flag_reward, gain, died=bool(done) and not flag)
        truncated = not done and self._steps >= self.max_steps
        return obs, reward, bool(done), truncated, self._info({**info, "flag_get": flag, "frame_reward": total,
                                                               "score_gain": gain})

    def render(self):
        return None if self._frame is None else self._frame.copy()

    # nes-py's emulator lives in C memory and pickles as a bare pointer. The NES is
    # deterministic and every reset restores the same snapshot of the level's start, so the
    # emulator's state is the buttons of every frame since the last reset (at most
    # 30 + 4 x 800): a pickled env stores those and a loaded one plays them again (about 5 s
    # per env; ``train --resume``, docs/environments.md).
    def __getstate__(self) -> dict:
        return {k: v for k, v in self.__dict__.items() if k != "nes"}

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self.nes = import_smb()(target=self._target)
        self.nes.reset()
        for buttons in self._buttons_since_reset:
            self.nes.step(buttons)

    def close(self) -> None:
        self.nes.close()



# Mario's achieved goal as the ACER methods read it (``task.py``): his (x, y) in 16-pixel tiles,
# the NES's own metatile size, so a goal is "this block of the level" (A.3 names only the
# x, y coordinates; the prototype counted success inside a box around the goal). The grid
# covers 4,096 pixels of x (every level of world 1 is narrower) and the 256 of y.
TILE = 16
GRID = (4096 // TILE, 256 // TILE)


def mario_cell(x_pos, y_pos) -> np.ndarray:
    """The tile ``(x, y)`` of a pixel position, clipped into ``GRID`` (y_pos runs past 255
    while Mario falls into a pit)."""
    return np.array([min(max(int(x_pos) // TILE, 0), GRID[0] - 1), min(max(int(y_pos) // TILE, 0), GRID[1] - 1)],
                    np.int64)


class MarioAgentEnv(gym.Wrapper):
    """``MarioEnv`` with dict observations for the ACER methods: ``image`` (the 84 x 84 x 4
    stack) and ``achieved_goal`` (the achieved goal, ``mario_cell`` of ``info``'s x_pos, y_pos)."""

    def __init__(self, level: str = "1-1", max_steps: int = 800, render_mode: str | None = None, **kwargs):
        super().__init__(MarioEnv(level, max_steps=max_steps, render_mode=render_mode, **kwargs))
        self.observation_space = gym.spaces.Dict({
            "image": self.env.observation_space,
            "achieved_goal": gym.spaces.Box(0, np.array([GRID[0] - 1, GRID[1] - 1]), (2,), np.int64)})

    def _observe(self, frames: np.ndarray, info: dict) -> dict[str, np.ndarray]:
        return {"image": frames, "achieved_goal": mario_cell(info["x_pos"], info["y_pos"])}

    def reset(self, **kwargs):
        frames, info = self.env.reset(**kwargs)
        return self._observe(frames, info), info

    def step(self, action):
        frames, reward, terminated, truncated, info = self.env.step(action)
        return self._observe(frames, info), reward, terminated, truncated, info


def mario_task(env: str, max_steps: int | None = None, mario_reward: str = MARIO_REWARD) -> DiscreteTask:
    """A level's adapter (``mario-1-1`` ...): its tiles as the achieved goals' grid, A.3's step
    limit, Nature-CNN policies on the frame stack."""
    limit = episode_limit(MARIO_MAX_STEPS, max_steps)
    return DiscreteTask(env, limit, GRID, functools.partial(MarioAgentEnv, env[len("mario-"):], max_steps=limit,
                                                            reward=mario_reward),
                        network="nature-cnn", frame_stack=True, success_key="flag_get")


def level_map(level: str, max_episodes: int = 40, seed: int = 0) -> tuple[np.ndarray, int | None]:
    """A picture of a level (RGB ``[240, width]``, level pixels) assembled from the emulator's
    frames, for drawing visited positions over it (Figures 6 and 8), and the x_pos at which
    the scripted run reached the flag (None if it did not).

    A scripted Mario runs right with jumps of random lengths and, by a write to the RAM's star
    timer (0x079F) before every frame, cannot be hurt by enemies (pits still end a try); each
    frame is pasted at the screen's left edge in level pixels (RAM 0x071A page, 0x071C x), each
    column once. It stops at the first flag. Only the picture comes from this run: no agent
    is trained or measured on it."""
    nes = import_smb()(target=tuple(int(part) for part in level.split("-")))
    rng = np.random.default_rng(seed)
    width = GRID[0] * TILE
    canvas = np.zeros((240, width + 256, 3), np.uint8)
    filled = np.zeros(width + 256, bool)
    run = _BUTTONS["right"] | _BUTTONS["B"]
    flag_x = None
    try:
        for _ in range(max_episodes):
            nes.reset()
            jump, gap = int(rng.integers(10, 35)), int(rng.integers(2, 25))
            flag = False
            for frame_index in range(4000):
                nes.ram[0x079F] = 0x20
                buttons = run | (_BUTTONS["A"] if frame_index % (jump + gap) < jump else 0)
                frame, _, done, info = nes.step(buttons)
                left = nes.ram[0x071A] * 256 + nes.ram[0x071C]
                if 0 <= left <= width:
                    new = ~filled[left:left + 256]
                    canvas[:, left:left + 256][:, new] = frame[:, new]
                    filled[left:left + 256] = True
                flag = bool(info["flag_get"])
                if done or flag:
                    break
            if flag:
                flag_x = int(info["x_pos"])
                break
    finally:
        nes.close()
    return canvas[:, :int(np.flatnonzero(filled).max()) + 1], flag_x
