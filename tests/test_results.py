"""The kept reproductions (results/index.md): git keeps a kept folder's runs, what reuse reads,
and leaves out what is large or machine-bound; a top-level runs/ stays ignored."""

import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _ignored(path: str) -> bool:
    done = subprocess.run(["git", "check-ignore", "-q", "--no-index", path], cwd=ROOT)
    return done.returncode == 0


@pytest.mark.skipif(shutil.which("git") is None or not (ROOT / ".git").exists(), reason="not a git checkout")
def test_git_keeps_a_kept_folders_runs_but_not_their_checkpoints():
    run = "results/explore-x/runs/novelty-pursuit/seed-0"
    assert not _ignored(f"{run}/config.json") and not _ignored(f"{run}/result.json")
    assert _ignored(f"{run}/checkpoints/final.pt") and _ignored(f"{run}/tensorboard/events.out.tfevents.1")
    assert _ignored("results/explore-x/.lock")
    assert _ignored("runs/table1/runs/random/seed-0/result.json")  # a machine's own grids stay out
