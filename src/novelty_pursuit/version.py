"""The package version, stored in every run's config.json, and per family of runs the
version in which its numbers last changed: ``reproduce`` reuses a finished run written by
that version or a later one (up to this one), so a version that changes one family's numbers
leaves the other families' finished runs valid."""

__version__ = "0.10.0"

# family -> the version whose changes last altered its numbers (benchmarks/run_hashes.py).
# 0.6.7 changes no number: the discrete envs' observations hold the achieved goal under
# ``achieved_goal``, as the goal envs' do, so a 0.6.6 resume state (whose replay holds it under
# the old key) is refused as another version's. 0.7.0 changes the sphere task's preset learner
# of pi_e to td3-nstep, which every run's config names (``pi_e_learner``): a run of either
# learner written since 0.6.0 keeps its numbers, so the Fetch family's stays. 0.8.0 changes the
# sphere task's novelty-pursuit to A.5's pi_g reward (Eq. 3 and the env's rewards), which every
# run's config names as well (``pi_g_reward``; one written before reads as HER's): the same holds.
# 0.8.1 returns that default to HER's reward, with which A.5 reports FetchReach's returns (Eq. 3
# is the row novelty-pursuit-eq3); every run keeps its numbers, as at 0.8.0. 0.9.0 makes explore's
# pi_g on a goal env add Eq. 3 over experienced paths to HER's reward (``pi_g_shaping``, which every
# explore config has named since 0.6.1; one written before reads as none): again no run's numbers move.
# 0.10.0 makes the paper's settings (paper.py) the defaults and ours the row novelty-pursuit-plus: every
# setting that changed is one a run's config names, so a finished run keeps its numbers under the row
# its config now reads as (a 0.9.0 novelty-pursuit run is a novelty-pursuit-plus run)
NUMBERS_SINCE = {
    "mazes": "0.6.0",  # bounded goal rewards (Eq. 3), the bonus on observations
    # 0.6.0: the policies on raw frames, bounded goal rewards, the bonus on frames; 0.6.5: an
    # evaluation's success is the flag (before, a return > 0: nearly every episode on Mario's score)
    "mario": "0.6.5",
    # the Fetch envs and the sphere task (50-step episodes, a declared distance_threshold): 0.6.1's
    # and 0.6.2's changes leave their train runs' bits as 0.6.0's (benchmarks/run_hashes.py)
    "fetch": "0.6.0",
    # other goal envs (PointMaze, AntMaze): 0.6.1 read the success threshold and reward range from
    # the env's reward and the mazes' "success" as test success; 0.6.2 keeps DDPG's updates per
    # environment step on episodes longer than 50 steps (DDPGConfig.schedule_horizon). 0.6.2's
    # per-step targets of explore's pi_g (goal_config.PI_G_DDPG) change explore on every goal env, the
    # Fetch envs too; no reproduce target reuses goal-env explore runs
    "goal-envs": "0.6.2",
    "minigrid": "0.6.3",  # minigrid:ID, new in 0.6.3
    "peers": "0.6.0",  # SB3's peers evaluated on their own generator
}


def version_tuple(version) -> tuple[int, ...]:
    """``"0.6.0"`` as ``(0, 6, 0)``; ``()`` (before every version) for anything else."""
    try:
        return tuple(int(part) for part in str(version).split("."))
    except ValueError:
        return ()


def numbers_current(family: str, version) -> bool:
    """Whether a run of ``family`` written by ``version`` has this version's numbers; a family
    with no entry (a kind of env added since) has them from this version on."""
    since = NUMBERS_SINCE.get(family, __version__)
    return version_tuple(since) <= version_tuple(version) <= version_tuple(__version__)
