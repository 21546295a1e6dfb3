"""Bad numbers: every numeric option is checked in one place (options.py)."""

import dataclasses

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.goal_config import SphereTaskConfig
from novelty_pursuit.learners.ddpg import DDPGConfig
from novelty_pursuit.config import ExploreConfig, NoveltyPursuitConfig
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.options import numeric_fields
from novelty_pursuit.run.driver import TrainConfig

BAD = [
    (("--seed", "-1"), "--seed must be in [0, 4294967295], got -1"),
    (("--seed", "99999999999999999999999"), "--seed must be in [0, 4294967295]"),
    (("--steps", "99999999999999999999999"), "--steps must be in [1, 1000000000000]"),
    (("--hyperparams", "learning_rate=inf"), "--hyperparams learning_rate must be a finite number, got inf"),
    (("--hyperparams", "entropy_coef=nan"), "--hyperparams entropy_coef must be a finite number, got nan"),
    (("--rnd-learning-rate", "inf"), "--rnd-learning-rate must be a finite number"),
    (("--bonus-coef", "inf"), "--bonus-coef must be a finite number"),
    (("--temperature", "inf"), "--temperature must be a finite number"),
    (("--temperature", "0"), "--temperature must be positive"),
    (("--hyperparams", "gamma=1"), "--hyperparams gamma must be in [0, 1)"),
    (("--hyperparams", "buffer_size=100000000000"), "--hyperparams buffer_size must be in [1, 10000000]"),
]


@pytest.mark.parametrize("command", ["train", "explore"])
@pytest.mark.parametrize(("args", "message"), BAD)
def test_bad_numbers_are_one_line_errors_and_write_nothing(tmp_path, capsys, command, args, message):
    out = tmp_path / "out"
    assert main([command, "--out", str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_evaluate_bad_seed(tmp_path, capsys):
    assert main(["evaluate", "--checkpoint", str(tmp_path / "x.pt"), "--seed", "-1"]) == 2
    assert "--seed must be in [0, 4294967295], got -1" in capsys.readouterr().err


@pytest.mark.parametrize("cls", [TrainConfig, ExploreConfig, NoveltyPursuitConfig, ACERConfig, DDPGConfig,
                                 SphereTaskConfig])
def test_every_numeric_option_declares_its_range(cls):
    # a new option without a range fails here, so it cannot escape the checks
    missing = [f.name for f, _ in numeric_fields(cls) if "range" not in f.metadata]
    assert missing == []


def test_defaults_pass_and_an_integer_field_refuses_a_fraction():
    TrainConfig().validate()
    with pytest.raises(Exception, match="--queue-size must be an integer"):
        dataclasses.replace(NoveltyPursuitConfig(), queue_size=2.5).validate()


GOAL_ENV_BAD = [
    (("--env", "gym:NoSuchEnv-v0"), "unknown gymnasium environment 'NoSuchEnv-v0'"),
    (("--env", "gym:CartPole-v1"), "has no dict observations with observation, achieved_goal"),
    (("--env", "gym:FetchReach-v4", "--hyperparams", "polyak=2"), "--hyperparams polyak must be in [0, 1], got 2"),
    (("--env", "gym:FetchReach-v4", "--hyperparams", "actor_lr=nan"), "--hyperparams actor_lr must be a finite number"),
    (("--env", "gym:FetchReach-v4", "--hyperparams", "entropy_coef=0.5"), "NAME one of DDPG's hyperparameters"),
    (("--env", "gym:FetchReach-v4", "--method", "bonus"), "--method bonus: on gym:FetchReach-v4"),
    (("--env", "gym:FetchReach-v4", "--checkpoint-interval", "2000"),
     "--checkpoint-interval: on gym:FetchReach-v4 train runs DDPG + HER on the env's own goals (its one method, ddpg+her), "
     "keeps no resume point"),
    (("--env", "empty-room", "--hyperparams", "batch_size=64"), "NAME one of ACER's hyperparameters"),
    (("--env", "fetch-reach-spheres", "--method", "random"), "unknown method 'random'"),
    (("--env", "fetch-reach-spheres", "--hyperparams", "entropy_coef=0.5"), "NAME one of DDPG's"),
]


@pytest.mark.parametrize(("args", "message"), GOAL_ENV_BAD)
def test_goal_env_bad_input_is_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    import importlib.util

    if importlib.util.find_spec("gymnasium_robotics") is None:  # not imported here: its notice is the CLI's to hide
        pytest.skip("the fetch extra is not installed")
    out = tmp_path / "out"
    assert main(["train", "--out", str(out), "--no-progress", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and message in err[0], err
    assert not out.exists()


def test_a_benchmarks_field_values_take_each_fields_type():
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.options import field_values

    values = field_values(DDPGConfig, ["gamma=0.98", "schedule_horizon=0", "twin_critics=false", "target_update=cycle"])
    assert values == {"gamma": 0.98, "schedule_horizon": 0, "twin_critics": False, "target_update": "cycle"}
    assert type(values["schedule_horizon"]) is int  # gamma's default is None: its type comes from the hint
    with pytest.raises(KeyError):
        field_values(DDPGConfig, ["no_such_field=1"])
    with pytest.raises(ValueError):
        field_values(DDPGConfig, ["n_batches=many"])
    with pytest.raises(ValueError):  # not read as False
        field_values(DDPGConfig, ["twin_critics=ture"])


def test_one_config_per_command_takes_the_env_s_defaults_and_refuses_another_env_s_settings():
    """``TrainConfig`` and ``ExploreConfig`` serve every env: a setting left out is the env's kind's
    (the sphere task's evaluations and task part, DDPG + HER's budget and no pursuit, a goal env's
    DDPG and A.5's pursuit values), and a setting of another kind of env is one line naming the
    run that would not read it."""
    from novelty_pursuit.errors import NoveltyPursuitError
    from novelty_pursuit.goal_config import GOAL_PURSUIT

    maze, spheres, her = TrainConfig(), TrainConfig(env="fetch-reach-spheres"), TrainConfig(env="gym:FetchReach-v4")
    assert (maze.method, maze.eval_interval, maze.eval_episodes, maze.checkpoint_interval) == ("vanilla", 10_000, 5,
                                                                                                 50_000)
    assert maze.task is None and isinstance(maze.learner, ACERConfig)
    assert (spheres.method, spheres.steps, spheres.eval_interval, spheres.eval_episodes,
            spheres.checkpoint_interval) == ("novelty-pursuit", 50_000, 5_000, 8, 10_000)
    assert spheres.task == SphereTaskConfig() and isinstance(spheres.learner, DDPGConfig)
    assert spheres.pursuit == NoveltyPursuitConfig(**GOAL_PURSUIT)
    assert (her.method, her.steps, her.pursuit, her.task) == ("ddpg+her", 10_000, None, None)
    goal = ExploreConfig(env="gym:FetchReach-v4")
    assert isinstance(goal.learner, DDPGConfig) and goal.pursuit.rnd_inputs == "observation" and goal.bin_size == 0.05
    assert isinstance(ExploreConfig().learner, ACERConfig) and ExploreConfig().bin_size is None
    for config, says in ((TrainConfig(bin_size=0.1), "--bin-size: a run with ACER on empty-room reads no such"),
                         (TrainConfig(task=SphereTaskConfig()), "task: a run with ACER on empty-room"),
                         (TrainConfig(env="gym:FetchReach-v4", eval_interval=5), "--eval-interval: DDPG \\+ HER"),
                         (TrainConfig(env="fetch-reach-spheres", overlap=True), "--overlap: a run with DDPG"),
                         (ExploreConfig(env="gym:FetchReach-v4", vector_env="subprocess"), "--vector-env"),
                         (ExploreConfig(env="four-rooms", shaping_bin_size=0.1), "--shaping-bin-size"),
                         (TrainConfig(env="fetch-reach-spheres", learner=ACERConfig()),
                          "the learner part is DDPGConfig, not ACERConfig")):
        with pytest.raises(NoveltyPursuitError, match=says):
            config.validate()
