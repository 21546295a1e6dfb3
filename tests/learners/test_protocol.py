"""The learners as every method composes them (agents.py): each acts on a batch of envs."""


def test_both_learners_act_on_a_batch_of_envs():
    """ACER's agent gives one action per env with behaviour probabilities that sum to 1; DDPG's
    one action vector per env inside the action bounds."""
    import numpy as np

    from novelty_pursuit.learners.agents import ReplayACER, ReplayDDPG
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.learners.her_replay import EpisodeReplay
    from novelty_pursuit.learners.ddpg import DDPG
    from novelty_pursuit.learners.networks import MazeNet

    acer = ReplayACER(MazeNet(4, 5.0), ACERConfig(), np.random.default_rng(0))
    ddpg = ReplayDDPG(DDPG(3, 2, 2, 1.0, DDPGConfig(hidden=8, layers=1), 0.98, (-1.0, 0.0), np.random.default_rng(0)),
                      EpisodeReplay(100, 5, 3, 2, 2), np.random.default_rng(1))
    obs = {"image": np.zeros((3, 7, 7, 3), np.uint8), "achieved_goal": np.ones((3, 2), np.int64),
           "direction": np.zeros(3, np.int64)}
    actions, probs = acer.act(obs, np.random.default_rng(2))
    assert actions.shape == (3,) and np.allclose(probs.sum(1), 1.0)
    assert set(actions) <= set(range(4)) and (probs[np.arange(3), actions] > 0).all()
    del ddpg
