"""Output folders, interruptions, concurrent runs, resuming a run."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest

from novelty_pursuit.cli import main
from novelty_pursuit.run.evaluate import evaluate, load_policy
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.run.run_dir import LOCK, RunLock

TINY = ("--steps", "160", "--max-episode-steps", "20", "--hyperparams", "replay_start=80", "--eval-interval", "80",
        "--no-progress")
# PYTHONFAULTHANDLER: a child that hangs dumps every thread's stack on SIGABRT (communicate below)
ENV = {**os.environ, "SDL_VIDEODRIVER": "dummy", "PYTHONFAULTHANDLER": "1"}


def _as_in_a_terminal() -> None:
    # A shell's background job (nohup ... &) starts with SIGINT ignored, and Python then
    # installs no KeyboardInterrupt handler; a terminal's foreground command has the default.
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli(*args, **kwargs) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "novelty_pursuit.cli", *args], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=ENV, preexec_fn=_as_in_a_terminal, **kwargs)


def communicate(proc: subprocess.Popen, timeout: float) -> tuple[str, str]:
    """``proc.communicate``; a child still running after ``timeout`` is aborted and the test fails
    with the stacks it was in (faulthandler), so that a hang says where it hung."""
    try:
        return proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        proc.send_signal(signal.SIGABRT)
        _, err = proc.communicate()
        pytest.fail(f"still running {timeout:g} s later; its stacks:\n{err[-6000:]}")


def one_line(capsys) -> str:
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1, err
    return err[0]


@pytest.fixture
def run(tmp_path, corridor):
    out = tmp_path / "run"
    assert main(["train", "--env", corridor, "--out", str(out), *TINY]) == 0
    return out


def test_plot_to_an_unwritable_place_is_one_line(run, capsys):
    assert main(["plot", str(run), "--out", "/proc/x.png"]) == 2
    assert "cannot write /proc/x.png" in one_line(capsys)


def test_plot_names_a_folder_without_config_and_counts_a_folder_once(run, tmp_path, capsys):
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "metrics.csv").write_text((run / "metrics.csv").read_text())
    assert main(["plot", str(bare), "--out", str(tmp_path / "a.png")]) == 2
    assert "has no config.json" in one_line(capsys)
    assert main(["plot", str(run), str(run), "--out", str(tmp_path / "b.png")]) == 0
    assert "1 runs" in capsys.readouterr().out


def test_reproduce_refuses_a_folder_of_the_users_files(tmp_path, capsys):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "table1.csv").write_text("my numbers\n")
    (out / "figure7.png").write_bytes(b"my picture")
    args = ["reproduce", "table1", "--seeds", "1", "--steps", "160", "--methods", "random", "--workers", "1",
            "--no-progress", "--out", str(out)]
    assert main(args) == 2
    assert "pass --force" in one_line(capsys)
    assert (out / "table1.csv").read_text() == "my numbers\n" and sorted(p.name for p in out.iterdir()) == [
        "figure7.png", "table1.csv"]
    assert main([*args, "--force"]) == 0
    assert (out / "table1.csv").read_text() != "my numbers\n"


def test_reproduce_refuses_to_replace_finished_runs_of_other_settings(tmp_path, capsys):
    out = tmp_path / "r"
    args = ["reproduce", "table1", "--seeds", "1", "--methods", "random", "--workers", "1", "--no-progress",
            "--out", str(out)]
    assert main([*args, "--steps", "160"]) == 0
    before = (out / "runs" / "random" / "seed-0" / "summary.json").read_text()
    capsys.readouterr()
    assert main([*args, "--steps", "240"]) == 2
    line = one_line(capsys)
    assert "finished run of other settings" in line and "steps 160 (wanted 240)" in line
    assert (out / "runs" / "random" / "seed-0" / "summary.json").read_text() == before
    assert main([*args, "--steps", "240", "--force"]) == 0
    assert json.loads((out / "runs" / "random" / "seed-0" / "summary.json").read_text())["steps"] == 240


def test_ctrl_c_stops_a_reproduction_promptly_and_keeps_nothing_half_done(interrupt_grid):
    code, err, seconds, out = interrupt_grid()
    assert code == 130 and seconds < 30
    assert err.strip().splitlines()[-1].startswith("novelty-pursuit: interrupted; kept 0 finished run(s) of 4")
    assert not list(out.glob("runs/*/seed-*/summary.json"))  # nothing reads as finished
    assert len(list(out.glob("runs/*/seed-*"))) <= 1  # the queued runs never started


@pytest.mark.parametrize("vector_env", ["sync", "subprocess"])
def test_ctrl_c_during_train_leaves_no_final_checkpoint(tmp_path, corridor, capsys, vector_env):
    out = tmp_path / "t"
    proc = cli("train", "--env", corridor, "--method", "novelty-pursuit", "--steps", "200000",
               "--checkpoint-interval", "480", "--vector-env", vector_env, "--no-progress", "--out", str(out),
               start_new_session=True)
    deadline = time.time() + 120
    while not (out / "checkpoints" / "resume.pt").exists() and time.time() < deadline:
        time.sleep(0.2)
    assert (out / "checkpoints" / "resume.pt").exists(), communicate(proc, 1)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = communicate(proc, 60)
    assert proc.returncode == 130
    assert len(err.strip().splitlines()) == 1 and "train --resume --out" in err  # no worker's traceback
    assert not (out / "checkpoints" / "final.pt").exists() and (out / "checkpoints" / "resume.pt").exists()
    assert main(["evaluate", "--checkpoint", str(out)]) == 2
    assert "is a folder, not a checkpoint" in one_line(capsys)


def test_one_writer_per_folder_and_a_stale_lock_is_taken_over(tmp_path, corridor, capsys):
    out = tmp_path / "busy"
    out.mkdir()
    with RunLock(out):  # a live process (this one) holds it
        assert main(["train", "--env", corridor, "--out", str(out), *TINY]) == 2
        assert "is in use by process" in one_line(capsys)
        assert main(["explore", "--env", corridor, "--out", str(out), *TINY[:4], "--no-progress"]) == 2
        assert "is in use by process" in one_line(capsys)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / LOCK).write_text(json.dumps({"pid": dead.pid, "host": os.uname().nodename}))
    assert main(["train", "--env", corridor, "--out", str(out), *TINY]) == 0  # a crashed run's lock
    assert not (out / LOCK).exists() and (out / "checkpoints" / "final.pt").exists()


def test_force_replaces_only_what_a_run_writes(run, corridor):
    mine = run / "checkpoints" / "my_model.pt"
    mine.write_bytes(b"mine")
    (run / "notes.txt").write_text("keep")
    assert main(["train", "--env", corridor, "--out", str(run), "--force", *TINY]) == 0
    assert mine.read_bytes() == b"mine" and (run / "notes.txt").read_text() == "keep"


def test_a_checkpoint_evaluates_the_maze_it_was_trained_on(tmp_path, monkeypatch):
    layout = tmp_path / "maze.txt"
    layout.write_text("#######\n#S...G#\n#######\n")
    out = tmp_path / "run"
    assert main(["train", "--env", f"maze:{layout}", "--out", str(out), *TINY]) == 0
    before = evaluate(out / "checkpoints" / "final.pt", episodes=3, seed=2)
    layout.write_text("###########\n#S.......G#\n###########\n")  # the file changes afterwards
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    after = evaluate(out / "checkpoints" / "final.pt", episodes=3, seed=2)
    assert after.returns == before.returns
    assert load_policy(out / "checkpoints" / "final.pt")[3].layout.walls.shape == (3, 7)
    layout.unlink()
    assert evaluate(out, episodes=3, seed=2).returns == before.returns  # a run folder names its final.pt


@pytest.fixture(scope="module")
def corridor_run(tmp_path_factory):
    """``(args, fingerprint)`` of one uninterrupted in-process novelty-pursuit run on the 1x6
    corridor, which the interrupted runs below must end equal to."""
    from tests.conftest import CORRIDOR, run_fingerprint

    root = tmp_path_factory.mktemp("corridor-run")
    (root / "corridor.txt").write_text(CORRIDOR)
    args = ("train", "--env", f"maze:{root / 'corridor.txt'}", "--method", "novelty-pursuit", "--steps", "2000",
            "--checkpoint-interval", "480", "--eval-interval", "1000", "--no-progress")
    assert main([*args, "--out", str(root / "whole")]) == 0
    return args, run_fingerprint(root / "whole")


def test_a_run_killed_at_half_its_steps_resumes_bit_identical(tmp_path, corridor_run, fingerprint):
    args, whole = corridor_run
    halted = tmp_path / "halted"
    proc = cli(*args, "--out", str(halted))
    deadline = time.time() + 300
    while not (halted / "checkpoints" / "step_00000960.pt").exists() and time.time() < deadline:
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)  # no handler runs: what a crash or an OOM kill does
    proc.wait()
    assert not (halted / "checkpoints" / "final.pt").exists()
    resumed = cli("train", "--resume", "--out", str(halted), "--no-progress")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    assert fingerprint(halted) == whole
    assert not (halted / "checkpoints" / "resume.pt").exists()


def test_envs_in_worker_processes_give_the_same_run_and_resume_to_it(tmp_path, corridor_run, fingerprint):
    # --vector-env subprocess steps the same envs with the same seeds in worker processes: the
    # numbers of the in-process run, also through a kill after a checkpoint and a resume
    args, whole = corridor_run
    halted = tmp_path / "halted"
    proc = cli(*args, "--vector-env", "subprocess", "--out", str(halted))
    deadline = time.time() + 300
    while not (halted / "checkpoints" / "resume.pt").exists() and time.time() < deadline:  # written whole
        time.sleep(0.02)
    proc.send_signal(signal.SIGKILL)  # its env workers see their pipes close and end
    proc.wait()
    assert not (halted / "checkpoints" / "final.pt").exists()
    resumed = cli("train", "--resume", "--out", str(halted), "--no-progress")
    assert resumed.wait(timeout=300) == 0, resumed.stderr.read()
    assert json.loads((halted / "config.json").read_text())["vector_env"] == "subprocess"
    assert fingerprint(halted) == whole


def test_resume_refuses_other_settings_and_a_finished_run(run, capsys):
    assert main(["train", "--resume", "--out", str(run), "--steps", "999"]) == 2
    assert "drop --steps" in one_line(capsys)
    assert main(["train", "--resume", "--out", str(run)]) == 2
    assert "has finished" in one_line(capsys)


def test_a_lock_from_another_host_is_kept_while_its_heartbeat_is_fresh(tmp_path, monkeypatch):
    """On a shared filesystem the holder's pid means nothing here: its heartbeat (the lock
    file's mtime) decides."""
    out = tmp_path / "shared"
    out.mkdir()
    (out / LOCK).write_text(json.dumps({"pid": 1, "host": "another-node"}))
    with pytest.raises(NoveltyPursuitError, match="in use by process 1 on another-node"):
        RunLock(out).acquire()
    old = time.time() - RunLock.stale_after_s - 1
    os.utime(out / LOCK, (old, old))  # that node died: no heartbeat since
    with RunLock(out):
        assert json.loads((out / LOCK).read_text())["host"] == os.uname().nodename
    assert not (out / LOCK).exists()


def _dead_pid() -> int:
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    return dead.pid


def test_a_lock_file_being_written_is_not_taken_for_a_stale_one(tmp_path):
    """An empty (unreadable) LOCK may be a writer between creating and filling it: it is busy
    until untouched for stale_after_s, never deleted at once."""
    (tmp_path / LOCK).write_text("")
    with pytest.raises(NoveltyPursuitError, match="in use"):
        RunLock(tmp_path).acquire()
    assert (tmp_path / LOCK).read_text() == ""
    # and this version's lock is whole whenever it is visible: linked from a file written before
    seen = []
    real_link = os.link
    monkeypatch = pytest.MonkeyPatch()
    monkeypatch.setattr(os, "link", lambda src, dst: (seen.append(open(src).read()), real_link(src, dst))[1])
    try:
        (tmp_path / LOCK).unlink()
        with RunLock(tmp_path):
            assert json.loads(seen[0])["pid"] == os.getpid()
    finally:
        monkeypatch.undo()


def test_two_takers_of_one_stale_lock_leave_one_holder(tmp_path, monkeypatch):
    """A judges the lock stale; before A removes it, B takes it over and holds it. A must not
    remove B's lock: it finds B alive and is refused."""
    (tmp_path / LOCK).write_text(json.dumps({"pid": _dead_pid(), "host": os.uname().nodename}))
    a, b = RunLock(tmp_path), RunLock(tmp_path)
    judged = RunLock._stale

    def stale_then_b_takes_over(self, holder):
        verdict = judged(self, holder)
        if self is a and not b.held:
            b.acquire()  # between A's verdict and A's removal
        return verdict

    monkeypatch.setattr(RunLock, "_stale", stale_then_b_takes_over)
    with pytest.raises(NoveltyPursuitError, match="in use by process"):
        a.acquire()
    assert b.held and not a.held
    b.release()  # removes the lock only if it is still B's own
    assert sorted(p.name for p in tmp_path.iterdir()) == []  # no lock, claim or temporary file left


def test_a_holder_whose_lock_was_taken_over_leaves_the_new_holder_s_lock(tmp_path):
    lock = RunLock(tmp_path).acquire()
    (tmp_path / LOCK).unlink()  # taken over while this holder stalled: another file now
    (tmp_path / LOCK).write_text(json.dumps({"pid": 1, "host": "another-node"}))
    lock.release()
    assert json.loads((tmp_path / LOCK).read_text())["host"] == "another-node"


def test_the_holder_touches_its_lock_while_it_runs(tmp_path, monkeypatch):
    monkeypatch.setattr(RunLock, "heartbeat_s", 0.05)
    with RunLock(tmp_path):
        old = time.time() - 1000
        os.utime(tmp_path / LOCK, (old, old))
        deadline = time.time() + 5
        while (tmp_path / LOCK).stat().st_mtime < old + 1 and time.time() < deadline:
            time.sleep(0.02)
        assert (tmp_path / LOCK).stat().st_mtime > time.time() - 5


def test_a_resume_state_round_trips_its_arrays_and_a_damaged_or_foreign_one_is_refused(tmp_path):
    import numpy as np
    import torch

    from novelty_pursuit.run.checkpoint import load_resume_state, save_resume_state
    from novelty_pursuit.run.loop import RunCounters, Schedule
    from novelty_pursuit.version import __version__

    state = RunCounters(Schedule(10), np.arange(300_000, dtype=np.int64).reshape(600, 500))  # out of band
    state.iteration = 7
    path = tmp_path / "resume.pt"
    save_resume_state(path, state)
    loaded = load_resume_state(path, RunCounters)
    np.testing.assert_array_equal(loaded.visits, state.visits)
    assert loaded.iteration == 7 and loaded.visits.flags.writeable  # a resumed run goes on counting
    loaded.visits[0, 0] += 1
    with pytest.raises(NoveltyPursuitError, match="not a novelty-pursuit resume state"):
        load_resume_state(path, dict)
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # a kill mid-copy, a full disk
    with pytest.raises(NoveltyPursuitError, match="corrupted"):
        load_resume_state(path, RunCounters)
    # a signed state of another version is refused; torch.save files (0.4.0's first) no longer load at all
    save_resume_state(path, state)
    signed = path.read_bytes()
    import novelty_pursuit.run.checkpoint as checkpoint

    old_version = checkpoint.__version__
    checkpoint.__version__ = "0.3.0"
    try:
        save_resume_state(path, state)
    finally:
        checkpoint.__version__ = old_version
    with pytest.raises(NoveltyPursuitError, match="another version"):
        load_resume_state(path, RunCounters)
    torch.save({"format": "novelty-pursuit-resume", "version": __version__, "state": state}, path)
    with pytest.raises(NoveltyPursuitError, match="not a signed resume point"):
        load_resume_state(path, RunCounters)
    path.write_bytes(signed)
    assert load_resume_state(path, RunCounters).iteration == 7


def test_a_resume_state_of_classes_since_moved_is_refused_in_one_line(tmp_path, monkeypatch):
    """A resume point signed by this user but written by an older version whose run state's
    class no longer exists where it was (0.6.4's ``train._State``) reads as another version's,
    not as a corrupted file."""
    import sys

    from novelty_pursuit.run.checkpoint import load_resume_state, save_resume_state
    from novelty_pursuit.run.loop import RunCounters, Schedule

    (tmp_path / "old_driver.py").write_text("from novelty_pursuit.run.loop import RunCounters\n"
                                            "class _State(RunCounters):\n    pass\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import old_driver

    save_resume_state(tmp_path / "resume.pt", old_driver._State(Schedule(10)))
    del old_driver._State  # the class moved away
    with pytest.raises(NoveltyPursuitError, match="written by another version of novelty-pursuit") as refused:
        load_resume_state(tmp_path / "resume.pt", RunCounters)
    assert "\n" not in str(refused.value)
    sys.modules.pop("old_driver")


def _first_use(path, results):
    import os

    os.environ["NOVELTY_PURSUIT_KEY"] = str(path)
    from novelty_pursuit.run.checkpoint import signing_key

    results.put(signing_key())


def test_runs_that_use_the_key_first_at_once_all_get_the_whole_same_key(tmp_path):
    import multiprocessing

    ctx = multiprocessing.get_context("fork")
    results = ctx.Queue()
    procs = [ctx.Process(target=_first_use, args=(tmp_path / "keys" / "resume.key", results)) for _ in range(8)]
    for proc in procs:
        proc.start()
    keys = [results.get(timeout=60) for _ in procs]
    for proc in procs:
        proc.join()
    assert all(proc.exitcode == 0 for proc in procs)
    assert len(set(keys)) == 1 and len(keys[0]) == 32 and keys[0] == (tmp_path / "keys" / "resume.key").read_bytes()
    assert [f.name for f in (tmp_path / "keys").iterdir()] == ["resume.key"]  # no temporary file left
    assert (tmp_path / "keys" / "resume.key").stat().st_mode & 0o077 == 0  # the user's alone


class _Payload:
    """A pickle that runs a command when loaded: what a swapped-in resume point could hold."""

    def __init__(self, marker):
        self.marker = str(marker)

    def __reduce__(self):
        import os

        return os.system, (f"touch {self.marker}",)


def _crafted(path, marker, form):
    """``path`` holding the payload, as 0.5.0's unsigned format, as 0.6.0's format signed
    under another key, or as a torch.save file (0.4.0's first resume points)."""
    import hashlib
    import hmac
    import pickle
    import struct

    import torch

    from novelty_pursuit.run.checkpoint import RESUME_MAGIC

    UNSIGNED_MAGIC = b"novelty-pursuit resume state, pickle 5 with out-of-band buffers\n"  # 0.5.0's

    head = pickle.dumps({"format": "novelty-pursuit-resume", "state": _Payload(marker)}, protocol=5)
    if form == "torch":
        torch.save({"state": _Payload(marker)}, path)
        return
    magic = UNSIGNED_MAGIC if form == "unsigned" else RESUME_MAGIC
    body = magic + struct.pack("<Q", len(head)) + head + struct.pack("<Q", 0)
    tag = hmac.new(b"another user's key, 32 bytes....", body, hashlib.sha256).digest() if form == "other-key" else b""
    path.write_bytes(body + tag)


@pytest.fixture(scope="module")
def interrupted_run(tmp_path_factory):
    """A finished run's folder without its final.pt and completion record: as if interrupted
    after its resume point."""
    from tests.test_cli import run_cli

    out = tmp_path_factory.mktemp("interrupted") / "run"
    assert run_cli("train", "--env", "empty-room", "--steps", "1600", "--checkpoint-interval", "800",
                   "--eval-interval", "800", "--eval-episodes", "1", "--final-eval-episodes", "1", "--out",
                   str(out), "--no-progress").returncode == 0
    (out / "checkpoints" / "final.pt").unlink()
    (out / "complete.json").unlink()
    return out


@pytest.mark.parametrize("form", ["unsigned", "other-key", "torch"])
def test_a_resume_point_that_would_run_code_is_refused_without_running_it(tmp_path, form, monkeypatch,
                                                                         interrupted_run):
    import shutil

    from novelty_pursuit.run.checkpoint import TRUST_ENV, load_resume_state
    from novelty_pursuit.run.loop import RunCounters
    from tests.test_cli import assert_one_line_error, run_cli

    out = tmp_path / "run"
    shutil.copytree(interrupted_run, out)
    marker = tmp_path / "payload-ran"
    _crafted(out / "checkpoints" / "resume.pt", marker, form)
    assert_one_line_error(run_cli("train", "--resume", "--out", str(out)), "can run code", TRUST_ENV)
    with pytest.raises(NoveltyPursuitError, match="resume state"):
        load_resume_state(out / "checkpoints" / "resume.pt", RunCounters)
    assert not marker.exists()
    if form == "other-key":  # trusted explicitly, a file signed elsewhere loads (and here runs its payload)
        monkeypatch.setenv(TRUST_ENV, "1")
        with pytest.raises(NoveltyPursuitError):
            load_resume_state(out / "checkpoints" / "resume.pt", RunCounters)
        assert marker.exists()


def test_a_killed_driver_leaves_no_live_worker(tmp_path):
    """SIGKILL the driver of a local grid: its pool workers end with it (they would otherwise
    write on into a folder whose lock names a dead process)."""
    import json
    import os
    import signal
    import subprocess
    import sys
    import time

    out = tmp_path / "grid"
    proc = subprocess.Popen([sys.executable, "-m", "novelty_pursuit.cli", "reproduce", "table1", "--seeds", "2",
                             "--methods", "novelty-pursuit", "--steps", "200000", "--workers", "2", "--no-progress",
                             "--out", str(out)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    deadline = time.time() + 120
    while len(list(out.glob("runs/*/seed-*/.lock"))) < 2 and time.time() < deadline:
        time.sleep(0.2)
    workers = [json.loads(p.read_text())["pid"] for p in out.glob("runs/*/seed-*/.lock")]
    assert len(workers) == 2 and proc.pid not in workers
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()

    def alive(pid):
        try:
            with open(f"/proc/{pid}/stat") as f:
                return f.read().split(")")[-1].split()[0] != "Z"  # a zombie has ended
        except FileNotFoundError:
            return False

    deadline = time.time() + 10
    while any(alive(pid) for pid in workers) and time.time() < deadline:
        time.sleep(0.1)
    assert not any(alive(pid) for pid in workers)


def test_reproduce_force_into_a_folder_a_run_holds_writes_nothing(tmp_path, corridor, capsys):
    out = tmp_path / "held"
    out.mkdir()
    (out / "mine.txt").write_text("a user's file")
    with RunLock(out):  # a train running there
        before = sorted(p.name for p in out.iterdir())
        assert main(["reproduce", "table1", "--env", corridor, "--out", str(out), "--force", "--seeds", "1",
                     "--steps", "200", "--methods", "random", "--no-progress"]) == 2
        assert "is in use by process" in one_line(capsys)
        assert sorted(p.name for p in out.iterdir()) == before  # no reproduction.json, no runs/
    # and a reproduce that would replace nothing of the user's still asks for --force once it is free
    assert main(["reproduce", "table1", "--env", corridor, "--out", str(out), "--seeds", "1", "--steps", "200",
                 "--methods", "random", "--no-progress"]) == 2
    assert "pass --force" in one_line(capsys)


def test_a_run_stopped_while_it_writes_its_final_files_resumes_to_the_uninterrupted_summary(
        tmp_path, corridor, monkeypatch, capsys):
    """Stopped between final.pt and summary.json (a Ctrl-C, a kill, a full disk): the run keeps
    its resume point, --resume finishes it, and its summary is the uninterrupted run's."""
    import novelty_pursuit.run.driver as driver

    settings = ["train", "--env", corridor, *TINY, "--checkpoint-interval", "80"]
    assert main([*settings, "--out", str(tmp_path / "whole")]) == 0
    real = driver.write_json

    def stop_at_the_summary(path, data):
        if path.name == "summary.json":
            raise KeyboardInterrupt
        real(path, data)

    monkeypatch.setattr(driver, "write_json", stop_at_the_summary)
    stopped = tmp_path / "stopped"
    assert main([*settings, "--out", str(stopped)]) == 130
    assert "train --resume" in capsys.readouterr().err
    assert (stopped / "checkpoints" / "final.pt").exists() and not (stopped / "summary.json").exists()
    monkeypatch.undo()
    assert main(["train", "--resume", "--out", str(stopped), "--no-progress"]) == 0

    def summary(out):
        return {k: v for k, v in json.loads((out / "summary.json").read_text()).items() if k != "wall_time_s"}

    assert summary(stopped) == summary(tmp_path / "whole")
    assert not (stopped / "checkpoints" / "resume.pt").exists()
