"""The 1.0 regeneration: every target of docs/reproducing.md, one folder each, run in order by
family (the mazes, the goal envs, Mario) and resumable: a finished run is reused, so the
script started again after a machine went goes on where it stopped.

    .venv/bin/python benchmarks/regenerate.py --family mazes --out /work/regen
    .venv/bin/python benchmarks/regenerate.py --list

Each target is the commands a user would type (``reproduce ...``, ``benchmarks/peers.py``,
``benchmarks/walls_explore.py``) into ``OUT/TARGET``. Before they run, finished runs of the
same settings kept in ``results/`` by an earlier release are copied in (``SEED_FROM``) and
rewritten once in 1.0's files (``migrate``); the commands' own reuse check (the same ``config.json``, numbers unchanged since
``version.NUMBERS_SINCE``, a complete record) decides whether they are kept, and a copied run
of other settings makes the command refuse, so nothing stale is kept silently. After the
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

from novelty_pursuit.report.results import OURS, TABLE1, TARGETS, Target  # noqa: E402

PEERS = ["sb3-ppo", "sb3-a2c", "tianshou-ppo-icm"]
# finished runs of the same settings kept in results/ by an earlier release: results/FOLDER -> rows
SEED_FROM = {
    "table1-empty-room": {"v0100/table1-empty-room": TABLE1.split(","), "v066/table1": ["tianshou-ppo-icm"]},
    "figure4-empty-room": {"v0100/fig4-empty-room": ["vanilla", "bonus", "novelty-pursuit", OURS],
                           "v066/fig4-empty-room": PEERS},
    "figure4-four-rooms": {"v066/fig4-four-rooms": PEERS},
}


def commit() -> str:
    """The commit this script's tree is at, and whether files differ from it."""
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no", "src", "benchmarks"], cwd=ROOT,
                           capture_output=True, text=True).stdout.strip()
    return head + (" (with uncommitted changes)" if dirty else "")


def run_summaries(folder: Path) -> list[dict]:
    """Every finished run's config and summary under ``folder/runs`` (any depth: walls_explore nests)."""
    found = []
    for record in sorted(folder.glob("runs/**/complete.json")):
        run = record.parent
        config = json.loads((run / "config.json").read_text())
        summary = next((json.loads((run / f).read_text()) for f in ("summary.json", "result.json")
                        if (run / f).is_file()), {})
        found.append({"run": str(run.relative_to(folder)), "version": config.get("version", "?"),
                      "wall_time_s": float(summary.get("wall_time_s") or 0.0)})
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


# ---- runs kept from before 1.0.0, rewritten once in 1.0's files (this goes with the regeneration) ----
# what a config.json of before 1.0.0 holds that 1.0's does not: a learner part named after its
# learner, and settings since dropped, each with the value every run of 1.0 has
LEARNER_PARTS = {"acer": "learner", "ddpg": "learner"}
DROPPED = {None: {"pi_g_reads_pi_e": False, "spheres_in_goal": False}, "learner": {"acting_onednn": False},
           "pursuit": {"her_future": "episode", "her_unit": "piece", "density_cutoff": "value"}}
# summary.json's names before 0.11.0, which said "exit" for every env's success
SUMMARY_RENAMED = {"final_exit_rate": "final_success_rate", "final_exit_rate_sampled": "final_success_rate_sampled",
                   "final_exit_rate_greedy": "final_success_rate_greedy", "reached_exit": "ever_succeeded"}


def current_config(config: dict, kind: str) -> dict:
    """A maze run's config of before 1.0.0 as 1.0 writes it, its version kept (the version that ran it)."""
    from novelty_pursuit.run.kinds import run_kind

    data = {LEARNER_PARTS.get(k, k): v for k, v in config.items()}
    for part, dropped in DROPPED.items():
        held = data if part is None else data.get(part) or {}
        for name, value in dropped.items():
            if name in held:
                if held[name] != value:
                    raise SystemExit(f"a kept run ran with {name} {held[name]!r}, which 1.0 cannot run")
                del held[name]
    return {**run_kind(kind, data["env"]).config.from_dict(data).to_dict(), "version": config["version"]}


def migrate(run: Path) -> bool:
    """Rewrite one finished run of before 1.0.0 in 1.0's files (config.json, summary.json for an
    exploration run's result.json, today's summary names) and its completion record; True if changed."""
    from novelty_pursuit.run.run_dir import is_complete, write_json, write_record

    if not is_complete(run):
        return False
    changed = False
    if (run / "result.json").is_file() and not (run / "summary.json").is_file():
        (run / "result.json").rename(run / "summary.json")
        changed = True
    summary = json.loads((run / "summary.json").read_text())
    if any(k in summary for k in SUMMARY_RENAMED):
        summary = {SUMMARY_RENAMED.get(k, k): v for k, v in summary.items()}
        write_json(run / "summary.json", summary)
        changed = True
    config = json.loads((run / "config.json").read_text())
    if not config.get("peer"):  # a peer's config is its own (benchmarks/peers.py)
        kind = "train" if "final_return" in summary else "explore"  # an exploration run's summary has none
        current = current_config(config, kind)
        if current != config:
            write_json(run / "config.json", current)
            changed = True
    if changed:
        write_record(run)
    return changed


def migrate_folder(folder: Path) -> int:
    return sum(migrate(record.parent) for record in sorted(folder.glob("runs/**/complete.json")))


def seed(target: Target, folder: Path) -> None:
    for source, rows in SEED_FROM.get(target.name, {}).items():
        for row in rows:
            src, dst = ROOT / "results" / source / "runs" / row, folder / "runs" / row
            if not src.is_dir():
                continue
            for run in sorted(src.glob("seed-*")):
                if not (dst / run.name).exists() and int(run.name.split("-")[1]) < target.seeds:
                    shutil.copytree(run, dst / run.name)
                    migrate(dst / run.name)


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
    seed(target, folder)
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
    """``folder`` into ``results/NAME`` less checkpoints, events and locks (results/README.md);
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
    migrated = migrate_folder(dst)
    if migrated:
        print(f"{dst}: {migrated} runs of before 1.0.0 rewritten in 1.0's files")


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
