"""The one driver of every run (Sections 4.3, 5.1, 5.2, 5.3): a run's state, built by its
kind's run state (``run/kinds.py``) from the config and the env, runs the one loop of every
method (``loop.run_turns``) and ends in one result.

- ``train``: the reported policy's evaluations on a schedule, ending in a ``measure.TrainResult``:
  ACER on a discrete env (``acer_training.py``), Figure 4's methods with DDPG on the sphere task
  (``goal_env_training.py``), DDPG + HER on a goal env's own goals (``her_training.py``, no resume);
- ``explore``: the exploring policy's turns alone, a schedule without evaluations, ending in a
  ``measure.ExplorationResult`` (``exploration.py``, ``goal_exploration.py``).

The driver owns what every run shares: the folder (prepared, locked, or reopened to resume),
the progress bar, the resume points, the final files and ``summary.json``.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import torch
from tqdm.auto import tqdm

from novelty_pursuit.run.checkpoint import load_resume_state, refuse_other_version, save_resume_state
from novelty_pursuit.config import ExploreConfig, TrainConfig
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.registry import check_stored_env
from novelty_pursuit.run.kinds import kind_of_config
from novelty_pursuit.run.loop import Outputs, RunState, run_turns
from novelty_pursuit.run.measure import ExplorationResult, TrainResult
from novelty_pursuit.run.run_dir import RECORD, RunLock, is_complete, prepare_out_dir, write_json, write_record

_save_state = save_resume_state


def resume_config(out_dir: str | Path, kind: type = TrainConfig, env: str | None = None):
    """The settings of the interrupted run in ``out_dir`` (its ``config.json``), as a ``kind``
    (its ``TrainConfig``); an env there that names a module to import is refused unless ``env``
    names it too (``registry.check_stored_env``)."""
    out = Path(out_dir)
    try:
        data = json.loads((out / "config.json").read_text())
    except OSError:
        raise NoveltyPursuitError(f"{out} holds no run to resume (no config.json)") from None
    except ValueError:
        raise NoveltyPursuitError(f"{out}/config.json is corrupted") from None
    if not isinstance(data, dict):
        raise NoveltyPursuitError(f"{out}/config.json is corrupted (not a JSON object)")
    refuse_other_version(out, data.get("version"))
    check_stored_env(data.get("env"), env, f"{out}/config.json")
    return kind.from_dict(data)


def train(config: TrainConfig, out_dir: str | Path | None = None, force: bool = False,
          progress: bool = True, resume: bool = False) -> TrainResult:
    """Train ``config.method`` on ``config.env``; with ``out_dir``, write the run's files:
    ``config.json``, ``metrics.csv`` (step, phase, policy, episode_return, episode_length per
    finished training episode and per evaluation episode; DDPG + HER's: each epoch's test episodes),
    ``tensorboard/``, the final checkpoint (only once the run has finished), its figure and
    ``summary.json``. Bad input raises :class:`NoveltyPursuitError` before anything is written.
    ``resume``: continue the interrupted run in ``out_dir`` from its last resume point
    (``config`` must be its settings, ``resume_config``); it ends as the uninterrupted run
    would have, bit for bit."""
    return _run("train", config, out_dir, force, progress, resume)


def explore(config: ExploreConfig, out_dir: str | Path | None = None, force: bool = False,
            progress: bool = True) -> ExplorationResult:
    """Run ``config.method`` for ``config.steps`` environment steps and measure its visits (Section
    5.1), on any env (a maze, MiniGrid, SuperMarioBros, a goal env: ``ExploreConfig``). With ``out_dir``, writes ``config.json``, ``metrics.csv``
    (the exploring policy's episodes), ``tensorboard/``, ``summary.json`` (with the queue's goals at
    the end), ``visits.csv`` (the cells' or voxels' x, y, ... and visits), ``visits.png`` (Figure
    7's heatmap) and ``checkpoints/final.pt`` (the explorer's networks). Bad input raises
    :class:`NoveltyPursuitError` before anything is written."""
    return _run("explore", config, out_dir, force, progress, False)


def _run(command: str, config, out_dir, force: bool, progress: bool, resume: bool):
    state_type = kind_of_config(config, command).runner()  # the run state of its kind (run/kinds.py)
    config = state_type.checked(config)
    with state_type.env(config) as env:
        lock = RunLock(Path(out_dir)) if out_dir is not None else None
        try:
            if resume:
                out = _open_for_resume(out_dir, config, state_type, lock)
                state = load_resume_state(out / "checkpoints" / "resume.pt", state_type)
                _refuse_edited(out, config, state.config)
                (out / RECORD).unlink(missing_ok=True)  # the stopped run's, which its files fail: rewritten at the end
                torch.set_rng_state(state.torch_rng)
            else:
                out = prepare_out_dir(out_dir, force, state_type.artifacts, lock=lock) if out_dir is not None else None
                state = state_type(config, env)
            return _drive(config, state, out, progress, resume)
        finally:
            if lock is not None:
                lock.release()


def _open_for_resume(out_dir, config, state_type: type[RunState], lock: RunLock) -> Path:
    if out_dir is None:
        raise NoveltyPursuitError("--resume needs the --out folder of the run to continue")
    out = Path(out_dir)
    state_type.check_resumable(config)
    saved = state_type.checked(resume_config(out, type(config)))
    if json.loads(json.dumps(saved.to_dict())) != json.loads(json.dumps(config.to_dict())):
        raise NoveltyPursuitError(f"the settings differ from those of the run in {out}; --resume continues "
                                  "that run with its own settings")
    lock.acquire()
    try:
        if is_complete(out):  # its record holds (_drive)
            raise NoveltyPursuitError(f"the run in {out} has finished ({RECORD}); nothing to resume")
        if not (out / "checkpoints" / "resume.pt").is_file():
            raise NoveltyPursuitError(f"the run in {out} stopped before its first checkpoint (step "
                                      f"{config.checkpoint_interval}); start it again with --force")
    except NoveltyPursuitError:
        lock.release()
        raise
    return out


def _refuse_edited(out: Path, config, signed) -> None:
    """The signed resume point continues the run it was written by: a ``config.json`` edited since
    (another seed, more steps) would be recorded beside numbers it did not make."""
    ours, theirs = (json.loads(json.dumps(c.to_dict())) for c in (config, signed))
    differ = sorted(k for k in set(ours) | set(theirs) if ours.get(k) != theirs.get(k))
    if differ:
        raise NoveltyPursuitError(f"{out}/config.json disagrees with the run's signed resume point in "
                                  f"{', '.join(differ[:5])}; restore it, or start the run again with --force")


def _drive(config, state: RunState, out: Path | None, progress: bool, resume: bool):
    config = state.config  # as the run resolved it (explore's budget on a goal env: its horizon's episodes)
    torch.set_num_threads(config.torch_threads)
    resumed_at, earlier, start = state.total_steps(), state.wall_time, time.perf_counter()
    writer = state.open_outputs(out, config, resume)

    def save_state() -> None:
        state.wall_time = earlier + time.perf_counter() - start
        _save_state(out / "checkpoints" / "resume.pt", state)

    outputs = None
    if writer is not None:
        outputs = Outputs(writer, lambda: state.step_checkpoint(out, f"step_{state.total_steps():08d}.pt"),
                          save_state if state.resumable else None, state.learners)
    bar = tqdm(total=state.schedule.steps, initial=state.total_steps(), unit="step", unit_scale=True,
               disable=not progress, dynamic_ncols=True, desc=f"{config.method} {config.env}")
    finished = False
    try:
        explorer, pi_e = state.sides()
        evaluate = state.evaluate if state.schedule.eval_interval is not None else None  # explore: none
        run_turns(state, state.total_steps, explorer, pi_e, state.schedule, evaluate, state.count_visits,
                  outputs, bar, state.postfix, state.overlap)
        state.after_training(writer)
        finished = True
    finally:
        bar.close()
        state.close()
        if writer is not None:
            writer.close()
    result = state.result(config, out, resumed_at, earlier + time.perf_counter() - start)
    if out is not None and finished:  # only a finished run writes what reads as final
        state.finish(config, out, result)
        # its record last: the run reads as finished from then on; until then its resume point
        # stays, so a run stopped while it writes its final files (or on a full disk) resumes
        write_json(out / "summary.json", state.summary(result))
        write_record(out)  # the run is finished (run_dir.RECORD)
        (out / "checkpoints" / "resume.pt").unlink(missing_ok=True)
    return result
