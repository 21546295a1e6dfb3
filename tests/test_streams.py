"""The run's random streams (streams.py): within a family each draws from its own entry, so
that one stream's draws never depend on another's; the one shared entry is the documented one."""

from novelty_pursuit.run import streams


def test_evaluating_more_often_leaves_a_run_s_training_as_it_was(corridor):
    """Evaluations draw from their own stream (and envs): how often a run evaluates changes
    none of its training episodes, and novelty-pursuit's pi_g, pi_e and RND draw apart too."""
    from novelty_pursuit import ACERConfig, TrainConfig, train

    def episodes(method, interval):
        config = TrainConfig(env=corridor, method=method, steps=2400, seed=3, max_episode_steps=30,
                             eval_interval=interval, eval_episodes=2, final_eval_episodes=2,
                             learner=ACERConfig(replay_start=160))
        result = train(config, progress=False)
        return [(e.step, e.env_index, e.episode_return) for e in result.episodes], len(result.evaluations)

    for method in ("vanilla", "novelty-pursuit"):
        (often, n_often), (rarely, n_rarely) = episodes(method, 400), episodes(method, 1200)
        assert n_often > n_rarely and len(often) > 10 and often == rarely, method


def test_an_evaluation_s_stream_depends_on_its_step_and_not_on_the_others():
    a, b = streams.rng(3, streams.EVALUATION, 1000), streams.rng(3, streams.EVALUATION, 2000)
    assert a.integers(1 << 30) != b.integers(1 << 30)
    assert streams.rng(3, streams.ACTIONS).integers(1 << 30) == streams.rng(3, streams.ACTIONS).integers(1 << 30)
