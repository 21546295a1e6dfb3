"""``reproduce --backend ray`` on a real local Ray instance (no mock)."""

import os
from pathlib import Path

import pytest

ray = pytest.importorskip("ray", reason="the ray extra is not installed (pip install -e '.[ray]')")

from novelty_pursuit.cli import main  # noqa: E402
from novelty_pursuit.config import ExploreConfig  # noqa: E402
from novelty_pursuit.errors import NoveltyPursuitError  # noqa: E402
from novelty_pursuit.grids.grid import run_all  # noqa: E402
from novelty_pursuit.grids.reproduce import reproduce_table1  # noqa: E402


@pytest.fixture(scope="module")
def ray_session():
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False, configure_logging=False)
    yield
    ray.shutdown()


def test_ray_gives_the_local_table_and_reuses_finished_runs(ray_session, tmp_path, corridor):
    args = dict(seeds=2, steps=320, workers=2, env=corridor, methods=("random", "novelty-pursuit"), progress=False)
    reproduce_table1(tmp_path / "local", **args)
    reproduce_table1(tmp_path / "ray", backend="ray", **args)
    assert (tmp_path / "ray" / "table1.csv").read_bytes() == (tmp_path / "local" / "table1.csv").read_bytes()
    results = sorted((tmp_path / "ray").glob("runs/*/seed-*/summary.json"))
    stamps = {p: p.stat().st_mtime_ns for p in results}
    lost = tmp_path / "ray" / "runs" / "random" / "seed-1" / "summary.json"
    lost.unlink()  # an interrupted grid: only this run is unfinished
    reproduce_table1(tmp_path / "ray", backend="ray", **args)
    assert lost.exists() and all(p.stat().st_mtime_ns == t for p, t in stamps.items() if p != lost)
    assert (tmp_path / "ray" / "table1.csv").read_bytes() == (tmp_path / "local" / "table1.csv").read_bytes()


def test_a_killed_worker_is_retried_and_a_run_that_always_fails_is_named(ray_session, tmp_path, corridor):
    flags = str(tmp_path)

    def runner(config_dict, run_dir):
        from novelty_pursuit.grids.grid import run_explore

        if config_dict["method"] == "random" and config_dict["seed"] == 0:
            flag = Path(flags) / "killed-once"
            if not flag.exists():
                flag.write_text("")
                os._exit(1)  # the worker dies in the middle of the grid
        if config_dict["method"] == "novelty-pursuit" and config_dict["seed"] == 1:
            raise RuntimeError("this run always fails")
        return run_explore(config_dict, run_dir)

    configs = {(m, s): ExploreConfig(env=corridor, method=m, seed=s, steps=320)
               for m in ("random", "novelty-pursuit") for s in (0, 1)}
    with pytest.raises(NoveltyPursuitError, match=r"1 run\(s\) failed.*novelty-pursuit seed 1.*always fails"):
        run_all(tmp_path / "grid", configs, runner, 2, False, "test", backend="ray")
    assert (tmp_path / "killed-once").exists()  # the first try of random seed 0 did die
    finished = sorted(f"{p.parent.parent.name}/{p.parent.name}" for p in (tmp_path / "grid").glob("runs/*/*/summary.json"))
    assert finished == ["novelty-pursuit/seed-0", "random/seed-0", "random/seed-1"]  # the retried one finished


def test_address_needs_the_ray_backend(tmp_path, capsys, corridor):
    assert main(["reproduce", "table1", "--env", corridor, "--seeds", "1", "--steps", "100", "--address",
                 "127.0.0.1:6379", "--out", str(tmp_path / "x"), "--no-progress"]) == 2
    assert "--backend ray" in capsys.readouterr().err
    assert not (tmp_path / "x").exists()


def test_ctrl_c_cancels_the_ray_grid_promptly_and_keeps_nothing_half_done(interrupt_grid, corridor):
    """As the local pool's test (tests/reliability): Ctrl-C reaches the driver's whole process
    group; the driver cancels the pending tasks, stops the running one and exits 130."""
    code, err, seconds, out = interrupt_grid("--env", corridor, "--backend", "ray", start_timeout=180)
    assert code == 130 and seconds < 60, err
    assert err.strip().splitlines()[-1].startswith("novelty-pursuit: interrupted; kept 0 finished run(s) of 4")
    assert "Token authentication" not in err  # Ray's notice about its local instance's default is not shown
    assert not list(out.glob("runs/*/seed-*/summary.json"))  # nothing reads as finished
    assert len(list(out.glob("runs/*/seed-*"))) <= 1  # one CPU: the queued runs never started


def test_an_address_where_nothing_listens_fails_in_one_line_within_the_timeout_and_writes_nothing(tmp_path, corridor):
    import socket
    import time

    from novelty_pursuit.grids.grid_ray import CONNECT_TIMEOUT
    from tests.test_cli import assert_one_line_error, run_cli_process as run_cli

    with socket.socket() as probe:  # a port nothing listens on
        probe.bind(("127.0.0.1", 0))
        port = probe.getsockname()[1]
    start = time.time()
    proc = run_cli("reproduce", "table1", "--env", corridor, "--seeds", "1", "--steps", "320", "--methods", "random",
                   "--backend", "ray", "--address", f"127.0.0.1:{port}", "--out", str(tmp_path / "grid"))
    assert_one_line_error(proc, f"127.0.0.1:{port}", "nothing answers")
    assert time.time() - start < CONNECT_TIMEOUT + 30  # interpreter start-up included
    assert not (tmp_path / "grid").exists()
