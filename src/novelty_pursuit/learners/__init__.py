"""Learners: ACER for discrete actions (mazes, Mario)."""

from novelty_pursuit.learners.acer import ACER, ACERConfig

__all__ = ["ACER", "ACERConfig"]
