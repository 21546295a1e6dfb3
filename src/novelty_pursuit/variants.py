"""The rows of reproduce's grids, and the named variants among them: a method plus settings,
reported as a row (and run folder) of its own by reproduce, report and sweep."""

from __future__ import annotations

import dataclasses

from novelty_pursuit.config import EXPLORE_METHODS
from novelty_pursuit.errors import NoveltyPursuitError


# the named variants that only the four-sphere task's runs can hold (GoalTrainConfig's settings)
_SPHERE_VARIANTS = {
    # pi_e leads each of pi_g's episodes for 0-25 steps before pi_g pursues its goal, and pi_g's
    # targets move after every gradient step as explore's do (ours, not the paper's: docs/goal-envs.md)
    # (measured with pi_g on HER's sparse reward, the default)
    "novelty-pursuit-pi-e-leads": ("novelty-pursuit", {"pi_e_leads": 25, "ddpg.target_update": "step",
                                                       "pi_g_reward": "her"}),
    # pi_g on A.5's Eq. 3 (Euclidean) and the env's rewards, where A.5 reports FetchReach with HER's
    # reward: the general recipe of A.5's first sentence on pi_g, 0.8.0's novelty-pursuit
    "novelty-pursuit-eq3": ("novelty-pursuit", {"pi_g_reward": "shaping"}),
    # the methods with A.5's DDPG for pi_e, where the task's preset is td3-nstep
    **{f"{method}-paper-ddpg": (method, {"pi_e_learner": "paper"}) for method in ("vanilla", "bonus",
                                                                                  "novelty-pursuit")},
}
# The settings are fields of the config's ``pursuit`` part (ACER envs hold novelty-pursuit's
# settings there), of the config itself, or ``part.field`` of another part, whichever holds them;
# a key ending in OPTIONAL is set only on the configs that have it.
OPTIONAL = "?"
NAMED_VARIANTS = {
    # the bonus baseline with RND on novelty-pursuit's achieved goal (ours; 0.5.0's bonus)
    "bonus-achieved-goal": ("bonus", {"bonus_inputs": "achieved-goal"}),
    # novelty-pursuit with MEGA's goal selection (Pitis et al., 2020; a peer, not the paper's), on a
    # goal env with MEGA's own sparse goal reward (HER's) and so its value cut-off
    "novelty-pursuit-min-density": ("novelty-pursuit", {"goal_selection": "min-density",
                                                        "pi_g_shaping" + OPTIONAL: "none"}),
    # explore on a goal env with pi_g on HER's reward alone, as A.5 reports the goal envs (the
    # default adds Eq. 3 over experienced paths, as the grid mazes shape pi_g: docs/goal-envs.md)
    "novelty-pursuit-her": ("novelty-pursuit", {"pi_g_shaping": "none"}),
    **_SPHERE_VARIANTS,
}
SPHERE_VARIANTS = tuple(_SPHERE_VARIANTS)


# the rows of reproduce's grids: the paper's methods, each named variant beside the method it varies;
# the default rows leave out MEGA's (a peer beyond the paper, run by naming it in --methods)
TABLE1_ROWS = ("random", "bonus", "bonus-achieved-goal", *EXPLORE_METHODS[2:])
FIG4_ROWS = ("vanilla", "bonus", "bonus-achieved-goal", "novelty-pursuit")
# the four-sphere task's: also pi_g on Eq. 3's shaping and our variant that leads pi_g with pi_e; A.5's DDPG
# rows run where named
SPHERE_FIG4_ROWS = (*FIG4_ROWS, "novelty-pursuit-eq3", "novelty-pursuit-pi-e-leads")
TABLE1_CHOICES = (*TABLE1_ROWS, "novelty-pursuit-min-density", "novelty-pursuit-her")
FIG4_CHOICES = (*FIG4_ROWS, "novelty-pursuit-min-density", *SPHERE_VARIANTS)


# a row trained by another library (benchmarks/peers.py); a figure's label may follow it with a mode
PEER_MARK = " (peer)"


def peer_label(method: str) -> str:
    return f"{method}{PEER_MARK}"


def is_peer(label) -> bool:
    return PEER_MARK in str(label)


def variant_method(label: str) -> str:
    """The method a row's label runs: a named variant's method, else the label itself."""
    return NAMED_VARIANTS[label][0] if isinstance(label, str) and label in NAMED_VARIANTS else label


def with_variant(config, label: str):
    """``config`` running ``label``: a method, or a named variant's method and settings."""
    if not isinstance(label, str) or label not in NAMED_VARIANTS:
        return dataclasses.replace(config, method=label)
    method, settings = NAMED_VARIANTS[label]
    config = dataclasses.replace(config, method=method)
    for key, value in settings.items():
        config = _with_setting(config, key, value, label)
    return config


def _placed(key: str, in_pursuit) -> tuple[str, str]:
    """Where a variant's setting lives: (part, field); part "" is the config itself. A plain
    name is the ``pursuit`` part's where that part has it (``in_pursuit(name)``)."""
    part, _, name = key.rpartition(".")
    return ("pursuit" if not part and in_pursuit(name) else part), name


def _with_setting(config, key: str, value, label: str):
    optional, key = key.endswith(OPTIONAL), key.removesuffix(OPTIONAL)
    pursuit = getattr(config, "pursuit", None)
    part, name = _placed(key, lambda n: pursuit is not None and hasattr(pursuit, n))
    holder = getattr(config, part, None) if part else config
    if holder is None or not hasattr(holder, name):
        if optional:
            return config
        raise NoveltyPursuitError(f"{label} is no row for {getattr(config, 'env', 'this env')}: its runs have no "
                                  f"setting {key}")
    if not part:
        return dataclasses.replace(config, **{name: value})
    return dataclasses.replace(config, **{part: dataclasses.replace(holder, **{name: value})})


def _saved_setting(config: dict, key: str):
    """A setting of a saved config, found as ``with_variant`` sets it (None if it has none)."""
    key = key.removesuffix(OPTIONAL)
    pursuit = config.get("pursuit")
    part, name = _placed(key, lambda n: isinstance(pursuit, dict) and n in pursuit)
    holder = config.get(part) if part else config
    return holder.get(name) if isinstance(holder, dict) else None


def _holds(config: dict, key: str, value) -> bool:
    saved = _saved_setting(config, key)
    return saved == value or (saved is None and key.endswith(OPTIONAL))


def variant_label(config: dict) -> str:
    """A saved config's row label: the named variant it runs, else its method."""
    for label, (method, settings) in NAMED_VARIANTS.items():
        if config.get("method") == method and all(_holds(config, k, v) for k, v in settings.items()):
            return label
    return str(config.get("method"))
