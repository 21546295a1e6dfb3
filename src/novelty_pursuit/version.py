"""The package version, stored in every run's config.json, and for each kind of env's runs
(``registry.EnvKind.numbers``: the runs whose numbers change together) the version in which
their numbers last changed: ``reproduce`` reuses a finished run written by that version or a
later one (up to this one), so a version that changes the mazes' numbers leaves Mario's
finished runs valid. CHANGELOG.md says which version changed what."""

__version__ = "1.0.0"

# numbers -> the version whose changes last altered them (benchmarks/run_hashes.py holds every
# later version to them); a setting added since, with its default the old behaviour, keeps them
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


def numbers_current(numbers: str, version) -> bool:
    """Whether a run of ``numbers`` (an ``EnvKind.numbers``) written by ``version`` has this
    version's numbers; a key with no entry (a kind of env added since) has them from this
    version on."""
    since = NUMBERS_SINCE.get(numbers, __version__)
    return version_tuple(since) <= version_tuple(version) <= version_tuple(__version__)
