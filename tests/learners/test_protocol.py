"""The learner protocol (agents.Learner) that every method composes."""
def test_both_learners_meet_the_learner_protocol():
    """pi_g and pi_e of every method are Learners: ACER on the mazes, DDPG on goal envs."""
    import numpy as np

    from novelty_pursuit.agents import Learner, ReplayACER, ReplayDDPG
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.learners.ddpg import DDPGConfig
    from novelty_pursuit.her_replay import EpisodeReplay
    from novelty_pursuit.learners.ddpg import DDPG
    from novelty_pursuit.networks import MazeNet

    acer = ReplayACER(MazeNet(4, 5.0), ACERConfig(), np.random.default_rng(0))
    ddpg = ReplayDDPG(DDPG(3, 2, 2, 1.0, DDPGConfig(hidden=8, layers=1), 0.98, (-1.0, 0.0), np.random.default_rng(0)),
                      EpisodeReplay(100, 5, 3, 2, 2), np.random.default_rng(1))
    assert isinstance(acer, Learner) and isinstance(ddpg, Learner)
    obs = {"image": np.zeros((3, 7, 7, 3), np.uint8), "achieved_goal": np.ones((3, 2), np.int64),
           "direction": np.zeros(3, np.int64)}
    actions, probs = acer.act(obs, np.random.default_rng(2))
    assert actions.shape == (3,) and np.allclose(probs.sum(1), 1.0)
    assert not isinstance(object(), Learner)
