"""Novelty-pursuit's settings, the method's part of every run's config (A.5; what the paper leaves
open: docs/methods.md). Each numeric field declares its range (``options.number``), each choice
its choices (``options.choice``)."""

from __future__ import annotations

from dataclasses import dataclass, field

from novelty_pursuit.learners.networks import GOAL_INPUTS
from novelty_pursuit.options import check, choice, number
from novelty_pursuit.pursuit.bonus import BONUS_INPUTS
from novelty_pursuit.pursuit.goal_distance import DISTANCES
from novelty_pursuit.pursuit.goal_rewards import GOAL_REWARDS
from novelty_pursuit.pursuit.goal_selection import GOAL_SELECTIONS
from novelty_pursuit.pursuit.novelty import RND_INPUTS


@dataclass
class NoveltyPursuitConfig:
    """The parts of novelty-pursuit the paper fixes (A.5) or leaves open (docs/methods.md)."""

    goal_reward: str = field(default="her", metadata=choice(
        "pi_g's goal reward beside the env's: " + ", ".join(GOAL_REWARDS) + " (A.5 reports the mazes with her; "
        "shaping is Eq. 3, the row novelty-pursuit-eq3; Mario's preset: shaping); on a goal env her (A.5) or "
        "shaping: Eq. 3 with the Euclidean distance on the sphere task, over experienced paths between voxels "
        "added to HER's reward in explore", GOAL_REWARDS))
    queue_size: int = field(default=100, metadata=number("priority queue capacity (Table 3)", 1, 10**6))
    temperature: float = field(default=0.5, metadata=number(
        "softmax temperature over the queue's standardised novelty (footnote 4)", 0, None, lo_open=True))
    goal_selection: str = field(default="novelty", metadata=choice(
        "where pi_g's goals come from: novelty, the paper's (the queue's softmax over RND's prediction error, "
        "Section 4.1), or min-density, MEGA's (Pitis et al., 2020; not the paper's): the least dense of 100 "
        "achieved goals seen under a kernel density estimate, with MEGA's value cut-off where pi_g's value "
        "says whether it arrives (docs/methods.md)", GOAL_SELECTIONS))
    goal_epsilon: float = field(default=1.0, metadata=number(
        "success when d(ag, g) < epsilon (a cell)", 0, None, lo_open=True))
    goal_distance: str = field(default="l2", metadata=choice(
        "d(ag, g): " + ", ".join(DISTANCES) + " (l2: Section 4.2's example; 'experience': the shortest path "
        "over the experienced transitions, ours)", DISTANCES))
    goal_input: str = field(default="absolute", metadata=choice(
        "how pi_g's network sees g: " + ", ".join(GOAL_INPUTS) + " ('absolute' its coordinates, "
        "'relative' g - ag, 'both')", GOAL_INPUTS))
    goal_entropy_coef: float = field(default=0.10, metadata=number(
        "pi_g's entropy weight (Table 3), apart from ACER's --entropy-coef: pi_g's shaping rewards are "
        "of order 1 a step, the mazes' environment rewards of order 1/190 (docs/methods.md)", 0))
    env_reward_weight: float = field(default=1.0, metadata=number(
        "weight of env reward in pi_g's reward (A.5)", 0))
    her_relabel_prob: float = field(default=0.8, metadata=number(
        "with --goal-reward her: chance a replayed episode piece gets a future achieved goal (HER's k=4)", 0, 1))
    rnd_learning_rate: float = field(default=5e-4, metadata=number(
        "RND predictor Adam learning rate (A.5)", 0, None, lo_open=True))
    rnd_inputs: str = field(default="image+position", metadata=choice(
        "what RND scores: " + ", ".join(RND_INPUTS) + " ('image+position': what the policy sees, A.4; 'frame': a "
        "frame stack's newest frame through RND's CNN, A.4 on Mario; 'observation': a goal env's observation, "
        "A.4; 'position-onehot': the achieved goal, one one-hot vector per coordinate, ours; 'position': its "
        "coordinates)", RND_INPUTS + ("observation",)))
    bonus_coef: float = field(default=0.1, metadata=number("bonus method: weight beta of the RND bonus (A.5)", 0))
    bonus_inputs: str = field(default="observation", metadata=choice(
        "bonus method: what its RND reads: 'observation', the policy's (a maze's image and coordinates, A.3, "
        "A.4; SuperMarioBros' newest frame), the paper's bonus; or 'achieved-goal', novelty-pursuit's --rnd-inputs "
        "(ours, the named variant bonus-achieved-goal; before 0.6.0 the only bonus)", BONUS_INPUTS))

    def validate(self) -> None:
        check(self)
