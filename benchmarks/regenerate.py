"""The 1.0 regeneration: every target of docs/reproducing.md, one folder each, run in order by
family (the mazes, the goal envs, Mario) and resumable: a finished run is reused, so the
script started again after a machine went goes on where it stopped.

    .venv/bin/python benchmarks/regenerate.py --family mazes --out /work/regen
    .venv/bin/python benchmarks/regenerate.py --list

Each target is the commands a user would type (``reproduce ...``, ``benchmarks/peers.py``,
``benchmarks/walls_explore.py``) into ``OUT/TARGET``. Before they run, the target's finished
runs kept in ``results/TARGET`` (by an earlier session, whole or in part) are copied in; the
commands' own reuse check (the same ``config.json``, numbers unchanged since
``version.NUMBERS_SINCE``, a complete record) decides whether they are kept. After the
commands, ``MANIFEST`` is written: the commands, this version and commit, the machine, seeds,
steps, the runs' versions and their summed wall time. Copy a finished folder into ``results/``
with ``--keep RESULTS`` (checkpoints, TensorBoard events and locks left out).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "src"))

from novelty_pursuit.report.results import TARGETS, Target  # noqa: E402


def commit() -> str:
    """The commit this script's tree is at, and whether files differ from it."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "src", "benchmarks"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    return head + (" (with uncommitted changes)" if dirty else "")


def run_summaries(folder: Path) -> list[dict]:
    """Every finished run's version and wall time under ``folder/runs`` (any depth: walls_explore nests)."""
    from novelty_pursuit.run.measure import read_result

    found = []
    for record in sorted(folder.glob("runs/**/complete.json")):
        config = json.loads((record.parent / "config.json").read_text())
        found.append({"version": config.get("version", "?"),
                      "wall_time_s": float(read_result(record.parent).get("wall_time_s") or 0.0)})
    return found


def write_manifest(target: Target, folder: Path, elapsed: float) -> None:
    from novelty_pursuit.grids.grid import machine_description
    from novelty_pursuit.version import __version__

    runs = run_summaries(folder)
    versions = Counter(r["version"] for r in runs)
    lines = [f"target: {target.name}", f"what: {target.what}", f"family: {target.family}",
             *(f"command: python {' '.join(c)} --out results/{target.name}" for c in target.commands),
             f"version: {__version__}", f"commit: {commit()}", f"machine: {machine_description()}",
             f"seeds: {target.seeds}", f"steps: {target.steps or 'the env default (Table 3; a maze: its rule)'}",
             f"runs: {len(runs)} ({', '.join(f'{n} written by {v}' for v, n in sorted(versions.items()))})",
             f"wall time: {sum(r['wall_time_s'] for r in runs) / 3600:.2f} h of runs (one core each), "
             f"{elapsed / 60:.1f} min for this regeneration's commands"]
    (folder / "MANIFEST").write_text("\n".join(lines) + "\n")


def carry_on(target: Target, folder: Path) -> None:
    """The finished runs of this target that an earlier session kept in ``results/NAME`` (``keep``,
    whole or in part), copied in where missing, so a regeneration on a fresh machine goes on."""
    kept = ROOT / "results" / target.name / "runs"
    for record in sorted(kept.glob("**/complete.json")):
        dst = folder / "runs" / record.parent.relative_to(kept)
        if not dst.exists():
            shutil.copytree(record.parent, dst)


def regenerate(target: Target, out: Path) -> bool:
    folder = out / target.name
    folder.mkdir(parents=True, exist_ok=True)
    carry_on(target, folder)
    start = time.perf_counter()
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "SDL_VIDEODRIVER": "dummy"}
    for command in target.commands:
        argv = [sys.executable, *command, "--out", str(folder)]
        print(f"[{time.strftime('%H:%M:%S')}] {target.name}: {' '.join(command)}", flush=True)
        if subprocess.run(argv, cwd=ROOT, env=env).returncode != 0:
            print(f"{target.name}: failed", flush=True)
            return False
    write_manifest(target, folder, time.perf_counter() - start)
    print(f"[{time.strftime('%H:%M:%S')}] {target.name}: done", flush=True)
    return True


SKIP = shutil.ignore_patterns("*.pt", "events.out.tfevents.*", ".lock", ".lock.*", "*.tmp")


def keep(folder: Path, results: Path) -> None:
    """``folder`` into ``results/NAME`` less checkpoints, events and locks (as git ignores them);
    a target still running (no MANIFEST) keeps only its finished runs, so that none is lost
    when the machine goes (``carry_on`` takes them up again)."""
    from novelty_pursuit.run.run_dir import is_complete

    dst = results / folder.name
    if not (folder / "MANIFEST").is_file():
        if (dst / "MANIFEST").is_file():
            return  # a finished target is not replaced by a part of one
        finished = [r.parent for r in sorted(folder.glob("runs/**/complete.json")) if is_complete(r.parent)]
        for run in finished:
            if not (dst / run.relative_to(folder)).exists():
                shutil.copytree(run, dst / run.relative_to(folder), ignore=SKIP)
        print(f"{dst}: {len(finished)} finished runs kept (the target is still running)")
    else:
        if dst.exists():
            shutil.rmtree(dst)
        shutil.copytree(folder, dst, ignore=SKIP)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--family", choices=sorted({t.family for t in TARGETS}))
    parser.add_argument("--only", nargs="+", choices=[t.name for t in TARGETS])
    parser.add_argument("--out", type=Path, default=Path("runs/regen"))
    parser.add_argument("--keep", type=Path, help="copy the targets into this results folder: a finished one "
                                                  "(with its MANIFEST) whole, one still running its finished runs")
    parser.add_argument("--list", action="store_true")
    args = parser.parse_args()
    chosen = [t for t in TARGETS if (not args.family or t.family == args.family) and (not args.only or t.name in args.only)]
    if args.list:
        for t in chosen:
            print(f"{t.name} ({t.family}): " + " ; ".join(" ".join(c) for c in t.commands))
        return 0
    if args.keep:
        for t in chosen:
            if (args.out / t.name).is_dir():
                keep(args.out / t.name, args.keep)
        return 0
    failed = [t.name for t in chosen if not regenerate(t, args.out)]
    print("failed: " + ", ".join(failed) if failed else "all done", flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
