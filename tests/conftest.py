import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # minigrid imports pygame; no display here
# the key that signs resume points: the tests' own, not the user's ~/.config (checkpoint.py)
os.environ.setdefault("NOVELTY_PURSUIT_KEY", os.path.join(__import__("tempfile").mkdtemp(), "resume.key"))

import pytest  # noqa: E402

CORRIDOR = "########\n#S....G#\n########\n"


def run_fingerprint(out):
    """A training run folder's final parameters (the reported policy's and pi_g's) hashed, and
    its metrics.csv: what an uninterrupted and a resumed run must share."""
    import hashlib

    from novelty_pursuit.run.checkpoint import load_checkpoint

    state = load_checkpoint(out / "checkpoints" / "final.pt")
    digest = hashlib.sha256()
    for key in ("model", "pi_g_model"):
        for _, tensor in sorted(state[key].items()):
            digest.update(tensor.numpy().tobytes())
    return digest.hexdigest(), (out / "metrics.csv").read_bytes()


@pytest.fixture
def fingerprint():
    return run_fingerprint


def load_benchmark(name):
    """``benchmarks/NAME.py`` as a module: the scripts are not a package. Registered in
    ``sys.modules`` so that worker processes find the functions a script hands them."""
    import importlib.util
    import sys
    from pathlib import Path

    path = Path(__file__).resolve().parents[1] / "benchmarks" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


@pytest.fixture
def benchmark_module():
    return load_benchmark


@pytest.fixture
def corridor(tmp_path):
    """A 1x6 corridor: the shortest path to the exit is 5 forward moves."""
    path = tmp_path / "corridor.txt"
    path.write_text(CORRIDOR)
    return f"maze:{path}"


@pytest.fixture
def interrupt_grid(tmp_path):
    """Start ``reproduce table1`` of 4 long novelty-pursuit runs on one worker as a terminal's
    foreground command would (SIGINT at its default: a shell's background job ignores it),
    press Ctrl-C (SIGINT to its process group) once a run has started, and return
    ``(returncode, stderr, seconds to exit, out)``."""
    import signal
    import subprocess
    import sys
    import time

    def run(*extra: str, start_timeout: float = 120):
        out = tmp_path / "grid"
        proc = subprocess.Popen(
            [sys.executable, "-m", "novelty_pursuit.cli", "reproduce", "table1", "--seeds", "4", "--methods",
             "novelty-pursuit", "--steps", "200000", "--workers", "1", "--no-progress", "--out", str(out), *extra],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env={**os.environ, "SDL_VIDEODRIVER": "dummy"},
            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL), start_new_session=True)
        deadline = time.time() + start_timeout
        while not list(out.glob("runs/*/seed-*/.lock")) and time.time() < deadline:
            time.sleep(0.2)
        time.sleep(1.0)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        start = time.time()
        _, err = proc.communicate(timeout=90)
        return proc.returncode, err, time.time() - start, out

    return run
