"""Once, at 0.11.1: give each finished run kept in results/ its completion record (complete.json,
``run_dir.write_record``), which runs write themselves since. A run folder is finished as the
versions that wrote it judged (config.json and summary.json or result.json, readable); one with an
empty file (a run cut short on a full disk, say) gets no record and reads as unfinished.

    python benchmarks/record_kept_runs.py results
"""
import json
import sys
from pathlib import Path

from novelty_pursuit.run.run_dir import RECORD, UNRECORDED, write_record


def main(root: str) -> None:
    recorded, skipped = 0, []
    for config in sorted(Path(root).rglob("config.json")):
        run = config.parent
        if (run / RECORD).exists():
            continue
        summary = run / "summary.json" if (run / "summary.json").is_file() else run / "result.json"
        try:
            json.loads(config.read_text())
            json.loads(summary.read_text())
        except (OSError, ValueError):
            skipped.append(f"{run} (no readable summary)")
            continue
        empty = [p.name for p in run.rglob("*") if p.is_file() and p.stat().st_size == 0
                 and p.relative_to(run).parts[0] not in UNRECORDED]
        if empty:
            skipped.append(f"{run} (empty: {', '.join(empty)})")
            continue
        write_record(run)
        recorded += 1
    print(f"recorded {recorded} run(s); left without a record: {len(skipped)}")
    for line in skipped:
        print(f"  {line}")


if __name__ == "__main__":
    main(sys.argv[1])
