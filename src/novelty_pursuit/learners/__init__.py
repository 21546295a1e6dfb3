"""Learners, each with its config: ACER for discrete actions (mazes, MiniGrid, Mario), DDPG for
continuous ones (goal envs, A.5)."""

from novelty_pursuit.learners.acer import ACER, ACERConfig

__all__ = ["ACER", "ACERConfig"]
