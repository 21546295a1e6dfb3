"""novelty-pursuit: efficient exploration by novelty-pursuit (Li & Chen).

Importing the package registers the mazes with gymnasium
(``gymnasium.make("NoveltyPursuit/EmptyRoom-v0")``).
"""

from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig, TrainConfig
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.envs import make_env, make_vector_env
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.evaluate import evaluate
from novelty_pursuit.run.driver import explore
from novelty_pursuit.goal_config import SphereTaskConfig
from novelty_pursuit.learners import ACER
from novelty_pursuit.run.measure import ExplorationResult, TrainResult
from novelty_pursuit.run.driver import train
from novelty_pursuit.variants import NAMED_VARIANTS, with_variant
from novelty_pursuit.version import __version__


__all__ = [
    "ACER", "ACERConfig", "NAMED_VARIANTS", "ExplorationResult", "ExploreConfig", "SphereTaskConfig",
    "NoveltyPursuitConfig", "NoveltyPursuitError", "TrainConfig", "TrainResult", "__version__", "evaluate", "explore",
    "make_env", "make_vector_env", "train", "with_variant",
]
