"""What a resume point costs: a short novelty-pursuit run, once with a resume point after its
last rollout and once without; prints the size of ``resume.pt``, the seconds to write and to
load it (on Mario the load replays every emulator's buttons since its reset), and each run's
peak RSS (the difference is what writing the resume point adds). A resume point keeps the
replay positions that have held data (0.4.0's first ones kept the whole allocation, 1,554 MiB
on Mario whatever the step), so it grows with the run: to pi_g's full replay and half of
pi_e's (pi_e borrows pi_g's rollouts), once the rings are full.

    .venv/bin/python benchmarks/resume_point.py [--env mario-1-1] [--steps 640]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")


def one_run(env: str, steps: int, out: str, resume_point: bool) -> dict:
    import resource

    from novelty_pursuit.run.checkpoint import load_resume_state
    from novelty_pursuit.config import with_preset
    from novelty_pursuit.run.acer_training import ACERRun
    from novelty_pursuit.run.driver import TrainConfig, train

    config = with_preset(TrainConfig(env=env, method="novelty-pursuit", steps=steps, seed=0, eval_interval=10**9,
                                     eval_episodes=1, final_eval_episodes=1,
                                     checkpoint_interval=steps - 1 if resume_point else 10**9))
    import importlib

    train_module = importlib.import_module("novelty_pursuit.run.driver")  # the package's name 'train' is the function

    written = {}
    save = train_module._save_state

    def timed_save(path, state):
        start = time.perf_counter()
        save(path, state)
        written.update(seconds=time.perf_counter() - start, bytes=path.stat().st_size)
        keep = path.with_name("kept.pt")  # the finished run deletes resume.pt
        os.replace(path, keep)

    train_module._save_state = timed_save
    train(config, out, progress=False)
    row = {"resume_point": resume_point, "peak_rss_mib": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024}
    if resume_point:
        start = time.perf_counter()
        load_resume_state(Path(out) / "checkpoints" / "kept.pt", ACERRun)
        row.update(write_s=written["seconds"], size_mib=written["bytes"] / 2**20,
                   load_s=time.perf_counter() - start)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--env", default="mario-1-1")
    parser.add_argument("--steps", type=int, default=640)
    parser.add_argument("--child", choices=("with", "without"), help=argparse.SUPPRESS)
    parser.add_argument("--out", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.child:
        print(json.dumps(one_run(args.env, args.steps, args.out, args.child == "with")))
        return
    rows = []
    for child in ("without", "with"):  # each in its own process: its own peak RSS
        with tempfile.TemporaryDirectory() as tmp:
            done = subprocess.run([sys.executable, __file__, "--env", args.env, "--steps", str(args.steps),
                                   "--child", child, "--out", str(Path(tmp) / "run")], check=True,
                                  capture_output=True, text=True)
            rows.append(json.loads(done.stdout.strip().splitlines()[-1]))
    without, with_ = rows
    print(f"{args.env}, novelty-pursuit, {args.steps} steps, Table 3's preset: resume.pt {with_['size_mib']:.0f} MiB, "
          f"written in {with_['write_s']:.1f} s, loaded in {with_['load_s']:.1f} s; peak RSS "
          f"{without['peak_rss_mib']:.0f} MiB without a resume point, {with_['peak_rss_mib']:.0f} MiB with one")


if __name__ == "__main__":
    main()
