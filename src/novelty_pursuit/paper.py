"""The paper's stated settings, in one place, each with the sentence it comes from; and ours.

The rows named after the paper's methods (``random``, ``vanilla``, ``bonus``,
``novelty-pursuit`` and the three oracles) run ``PAPER``'s settings: they are the configs'
defaults (``config.py``, ``goal_config.py``, ``learners/acer.py``) and the env presets
(``registry.env_preset``), and ``tests/test_paper.py`` reads a run's saved config back against
this table for each family. ``novelty-pursuit-plus`` (ours) runs every ``Setting.ours`` instead,
on the family it applies to; ``docs/methods.md`` is generated from this module
(``python -m novelty_pursuit.report.methods``), and a test fails when it is stale.

A setting's ``key`` names where a config holds it: ``part.field`` (``acer.entropy_coef``,
``pursuit.rnd_inputs``, ``ddpg.target_update``) or a field of the config itself
(``pi_g_shaping``).
"""

from __future__ import annotations

from dataclasses import dataclass

# The families whose settings differ: the ACER mazes (the paper's two, custom layouts and
# MiniGrid, which take the nearest family's settings), SuperMarioBros (Table 3's third column),
# explore on a goal env (FetchReach, PointMaze, any gym:ID) and Figure 4's sphere task.
FAMILIES = ("mazes", "mario", "goal-envs", "spheres")
FAMILY_NAMES = {"mazes": "the mazes (Empty Room, Four Rooms, maze:PATH, minigrid:ID)",
                "mario": "SuperMarioBros (mario-1-1, mario-1-2, mario-1-3)",
                "goal-envs": "explore on a goal env (gym:ID: FetchReach, PointMaze, ...)",
                "spheres": "train on the four-sphere task (fetch-reach-spheres, Figure 4 right)"}
SAME = object()  # ours keeps the paper's value


@dataclass(frozen=True)
class Setting:
    key: str
    paper: object
    cite: str  # the section, table or sentence it comes from; "silent: ..." where the paper gives none
    ours: object = SAME
    why: str = ""  # one line: what ours does instead, and the measurement behind it

    @property
    def deviates(self) -> bool:
        return self.ours is not SAME and self.ours != self.paper


# What every ACER family shares (Table 3 and baselines' ACER, A.5)
_ACER = (
    Setting("learner.rollout_length", 20, "Table 3: rollout length 20"),
    Setting("learner.gamma", 0.95, "Table 3: discount factor 0.95"),
    Setting("learner.rmsprop_form", "tf1", "A.5: baselines' ACER, RMSProp as TensorFlow 1 computes it",
            "torch", "torch's RMSProp: TF1's learns too slowly on the mazes' small gradients"),
    Setting("learner.observe_direction", False, "A.3: 'we only use the image and coordination information'",
            True, "the maze policies also read the facing direction"),
    Setting("pursuit.rnd_learning_rate", 5e-4, "A.5: the predictor's learning rate 0.0005, Adam"),
    Setting("pursuit.goal_entropy_coef", 0.10, "Table 3: entropy coefficient 0.10 (pi_g)"),
    Setting("pursuit.goal_distance", "l2", "Section 4.2: d is 'some distance measure (e.g. l2-norm)'",
            "experience", "d is the shortest path over the transitions pi_g has experienced"),
    Setting("pursuit.goal_input", "absolute", "Section 4.2: pi_g reads the goal's coordinates",
            "both", "pi_g reads g and g - ag"),
    Setting("pursuit.temperature", 0.5, "silent: footnote 4 samples goals by a softmax over novelty; "
            "the temperature over standardised novelty is ours"),
    Setting("pursuit.her_relabel_prob", 0.8, "silent: HER's future strategy with k = 4 (Andrychowicz et al.)"),
)

PAPER: dict[str, tuple[Setting, ...]] = {
    "mazes": (
        *_ACER,
        Setting("learner.num_envs", 4, "Table 3: 4 parallel environments"),
        Setting("learner.learning_rate", 7e-4, "Table 3: learning rate 0.0007"),
        Setting("learner.lr_schedule", "linear", "Table 3: linear schedule"),
        Setting("learner.entropy_coef", 0.10, "Table 3: entropy coefficient 0.10",
                0.01, "pi_e and the baselines at 0.01: 0.10 keeps them near uniform under -1/190 a step"),
        Setting("learner.buffer_size", 200_000, "A.5: baselines' ACER, 50,000 transitions per env (4 envs)",
                50_000, "replay of 50,000 transitions, all envs together"),
        Setting("learner.replay_start", 40_000, "A.5: baselines' ACER, replay after 10,000 per env (4 envs)",
                10_000, "replay after 10,000 transitions, all envs together"),
        Setting("pursuit.queue_size", 100, "Table 3: size of priority queue 100"),
        Setting("pursuit.goal_reward", "her", "A.5: 'reported episode returns ... are based on ... HER for "
                "others' (A.5's other sentence, Eq. 3, is the row novelty-pursuit-eq3)",
                "shaping", "pi_g learns from Eq. 3's shaping (and the env's rewards)"),
        Setting("pursuit.rnd_inputs", "image+position", "A.4: RND's networks are similar to the policy's (a CNN "
                "on the image, with the coordinates)", "position-onehot",
                "RND scores the agent's cell, one one-hot vector per coordinate"),
        Setting("pursuit.bonus_inputs", "observation", "Section 5, A.4: the bonus is RND on the observation"),
        Setting("pursuit.bonus_coef", 0.1, "A.5: beta 0.1 for Empty Room and Four Rooms"),
        Setting("pursuit.env_reward_weight", 1.0, "A.5: the weight for environment rewards is 1 (2 on Mario)"),
    ),
    "mario": (
        *_ACER,
        Setting("learner.num_envs", 8, "Table 3: 8 parallel environments"),
        Setting("learner.learning_rate", 2.5e-4, "Table 3: learning rate 0.00025"),
        Setting("learner.lr_schedule", "constant", "Table 3: constant schedule"),
        Setting("learner.entropy_coef", 0.10, "Table 3: entropy coefficient 0.10"),
        Setting("learner.buffer_size", 400_000, "A.5: baselines' ACER, 50,000 transitions per env (8 envs)",
                50_000, "replay of 50,000 transitions, all envs together"),
        Setting("learner.replay_start", 80_000, "A.5: baselines' ACER, replay after 10,000 per env (8 envs)",
                10_000, "replay after 10,000 transitions, all envs together"),
        Setting("pursuit.queue_size", 20, "Table 3: size of priority queue 20"),
        Setting("pursuit.goal_reward", "shaping", "A.5: 'reward shaping on SuperMarioBros' (Eq. 3)"),
        Setting("pursuit.rnd_inputs", "frame", "A.4: RND's CNN on the frames; silent on the stack, so the "
                "newest frame as Burda et al. score Mario", "position-onehot",
                "RND scores Mario's 16-pixel tile, one one-hot vector per coordinate"),
        Setting("pursuit.bonus_inputs", "observation", "Section 5, A.4: the bonus is RND on the observation"),
        Setting("pursuit.env_reward_weight", 2.0, "A.5: the weight for environment rewards is 2 on SuperMarioBros"),
    ),
    "goal-envs": (
        Setting("pi_g_shaping", "none", "A.5: 'HER for others': pi_g learns from HER's reward alone",
                "experience", "Eq. 3 over experienced paths between voxels added to HER's reward"),
        Setting("pursuit.rnd_inputs", "observation", "A.4: RND is an MLP on the observation, as the policy's",
                "position", "RND scores the achieved goal's coordinates"),
        Setting("pursuit.queue_size", 100, "A.5: 'the size of the priority queue is also 100'"),
        Setting("pursuit.rnd_learning_rate", 5e-4, "A.5: the predictor's learning rate 0.0005, Adam"),
        Setting("learner.num_envs", 4, "A.5: 4 parallel environments for DDPG"),
        Setting("learner.actor_lr", 5e-4, "A.5: baselines' HER 'except that the actor learning rate is 0.0005'"),
        Setting("learner.action_l2", 1.0, "A.5: baselines' HER, action_l2 1.0"),
        Setting("learner.target_update", "cycle", "A.5: baselines' HER, targets moved once per cycle",
                "step", "pi_g's targets move after every gradient step"),
    ),
    "spheres": (
        Setting("task.pi_g_reward", "her", "A.5: 'reported episode returns ... HER for others' (Eq. 3 is the row "
                "novelty-pursuit-eq3)"),
        Setting("task.pi_e_learner", "paper", "A.5: baselines' HER DDPG for every learner", "td3-nstep",
                "pi_e learns with TD3, Q capped by the spheres left and 3-step returns"),
        Setting("task.pi_e_action_l2", 1.0, "A.5: baselines' HER, action_l2 1.0", 0.02,
                "pi_e's action penalty scaled to the task's -0.02 a step (with 1.0 pi_e keeps still)"),
        Setting("pursuit.rnd_inputs", "observation", "A.4: RND is an MLP on the observation, as the policy's",
                "position", "RND scores the gripper's coordinates"),
        Setting("pursuit.queue_size", 100, "A.5: 'the size of the priority queue is also 100'"),
        Setting("pursuit.bonus_coef", 0.01, "A.5: beta 0.01 for FetchReach"),
        Setting("pursuit.bonus_inputs", "observation", "Section 5, A.4: the bonus is RND on the observation"),
        Setting("pursuit.env_reward_weight", 1.0, "A.5: the weight for environment rewards is 1"),
        Setting("learner.num_envs", 4, "A.5: 4 parallel environments for DDPG"),
        Setting("learner.actor_lr", 5e-4, "A.5: baselines' HER 'except that the actor learning rate is 0.0005'"),
        Setting("learner.target_update", "cycle", "A.5: baselines' HER, targets moved once per cycle"),
    ),
}

# Where the paper is silent or reads two ways: the reading the paper's rows take, and the row
# that takes the other (or the option that does, where no table shows it)
READINGS = (
    ("pi_g's reward for Table 1 and Figure 4 on the mazes", "HER (A.5's 'reported ... HER for others')",
     "row novelty-pursuit-eq3: Eq. 3 on l2 plus the env's rewards (A.5's 'trained by combining the shaping "
     "rewards defined in Equation 3 and environment rewards')"),
    ("whether HER is combined with the env's reward", "combined, weight 1 (A.5: 'the weight for environment "
     "rewards is 1 for all environments')", "--env-reward-weight 0"),
    ("whether Table 1's budget includes pi_e's half", "no: explore runs pi_g alone for the whole budget "
     "(Table 1 measures the exploring policy)", "train's runs split the budget (A.5)"),
    ("epsilon on the mazes", "d(ag, g) < 1: the goal's cell (Section 4.2's threshold)", "--goal-epsilon"),
    ("RND on Mario's newest frame or its stack", "the newest frame (Burda et al. on Mario)", "--rnd-inputs"),
    ("Mario's reward", "score (Section 5: 'based on the score ... clipped into -1 and +1 except +50')",
     "--mario-reward clip (A.3's 'external reward clipping')"),
    ("the softmax temperature (footnote 4)", "0.5 over standardised novelty", "--temperature"),
    ("envs the paper never ran (MiniGrid, custom mazes, PointMaze, any gym:ID)",
     "the nearest family's settings: the mazes' for ACER envs, FetchReach's for goal envs", "each setting's option"),
)

# the paper's method and ours on every family; the other named rows of ours (variants.py) apply
# ours' settings and then their own
PAPER_ROWS = ("random", "vanilla", "bonus", "novelty-pursuit", "novelty-pursuit-planning-oracle",
              "novelty-pursuit-counts-oracle", "novelty-pursuit-oracles")
OURS = "novelty-pursuit-plus"
OURS_MARK = " (ours)"


def paper_settings(family: str) -> dict:
    return {s.key: s.paper for s in PAPER[family]}


def ours_settings(family: str) -> dict:
    """novelty-pursuit-plus's changes to the paper's settings on ``family``."""
    return {s.key: s.ours for s in PAPER[family] if s.deviates}


def family_of(env: str, trains: bool = False) -> str:
    """The settings family of a run on ``env`` (``trains``: a train run, not explore)."""
    from novelty_pursuit.registry import env_kind, is_goal_env, is_mario

    if is_mario(env):
        return "mario"
    if is_goal_env(env):
        return "spheres" if trains and env_kind(env).trains == "ddpg" else "goal-envs"
    return "mazes"


def config_family(config) -> str:
    """A config's family: a dataclass or a saved config's dict."""
    env = config.get("env") if isinstance(config, dict) else config.env
    # the sphere task's train runs have its task part
    trains = config.get("task") is not None if isinstance(config, dict) else getattr(config, "task", None) is not None
    return family_of(str(env), trains)


def value_at(config, key: str):
    """The value a config (dataclass or dict) holds at ``key`` (``part.field`` or ``field``)."""
    holder = config
    for name in key.split("."):
        holder = holder.get(name) if isinstance(holder, dict) else getattr(holder, name, None)
        if holder is None:
            return None
    return holder


# what the paper's stated settings do here that the paper does not report; the numbers are
# results/'s (the README's headline and docs/reproducing.md's claims, generated from its folders)
FINDINGS = (
    "The mazes' pi_g (A.3's observation, A.5's TF1 RMSProp, baselines' replay sizes, g's coordinates) "
    "reaches few of its goals on Empty Room (results/table1-empty-room: the README's headline), so "
    "`novelty-pursuit` and the counts oracle explore about as random actions do, where the paper has them "
    "close 29% and 52% of the gap; ours' settings reach most goals. `benchmarks/paper_pi_g.py` adds ours' "
    "settings to the paper's row one at a time and all but one.",
)
