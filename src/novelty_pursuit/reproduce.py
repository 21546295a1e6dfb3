"""``reproduce table1``: Table 1 (entropy of visited states, Section 5.1) and Figure 7.

Every (variant, seed) run writes its own folder ``OUT/runs/VARIANT/seed-S``; a folder that
already holds a ``result.json`` from the same settings is reused, so an interrupted
reproduction continues where it stopped. Runs go to a pool of worker processes.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.exploration import EXPLORE_METHODS, ExploreConfig, explore
from novelty_pursuit.measure import plot_visit_heatmap
from novelty_pursuit.run_dir import write_json

# Table 1 of the paper: Empty Room, 5 seeds, mean and standard deviation.
PAPER_TABLE1 = {
    "random": (5.129, 0.000),
    "bonus": (5.138, 0.038),
    "novelty-pursuit": (5.285, 0.070),
    "novelty-pursuit-planning-oracle": (5.513, 0.077),
    "novelty-pursuit-counts-oracle": (5.409, 0.059),
    "novelty-pursuit-oracles": (5.627, 0.001),
}
PAPER_MAX_ENTROPY = 5.666


def _run_one(config_dict: dict, run_dir: str) -> dict:
    from novelty_pursuit.learners.acer import ACERConfig
    from novelty_pursuit.exploration import NoveltyPursuitConfig

    config = ExploreConfig(**{**config_dict, "acer": ACERConfig(**config_dict["acer"]),
                              "pursuit": NoveltyPursuitConfig(**config_dict["pursuit"])})
    result = explore(config, run_dir, force=True, progress=False)
    return result.summary()


def _finished(run_dir: Path, config: ExploreConfig) -> dict | None:
    """The summary of a finished run with the same settings, else None."""
    try:
        summary = json.loads((run_dir / "result.json").read_text())
        saved = json.loads((run_dir / "config.json").read_text())
    except (OSError, ValueError):
        return None
    return summary if saved == json.loads(json.dumps(config.resolved().to_dict())) else None


def reproduce_table1(out_dir: str | Path, seeds: int = 5, steps: int | None = None, workers: int | None = None,
                     env: str = "empty-room", base: ExploreConfig | None = None,
                     methods: tuple[str, ...] = EXPLORE_METHODS, progress: bool = True) -> list[dict]:
    """Run every variant for ``seeds`` seeds (reusing finished runs) and write
    ``table1.csv``, ``table1.md`` and ``figure7.png`` into ``out_dir``. Returns the rows."""
    if seeds <= 0:
        raise NoveltyPursuitError(f"seeds must be positive, got {seeds}")
    if workers is not None and workers <= 0:
        raise NoveltyPursuitError(f"workers must be positive, got {workers}")
    base = base or ExploreConfig()
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise NoveltyPursuitError(f"output path {out} exists and is not a folder")
    configs = {}
    for method in methods:
        for seed in range(seeds):
            config = dataclasses.replace(base, env=env, method=method, seed=seed, steps=steps)
            config.validate()
            configs[(method, seed)] = config
    try:
        (out / "runs").mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise NoveltyPursuitError(f"cannot write to output folder {out}: {exc.strerror or exc}") from None

    summaries: dict[tuple[str, int], dict] = {}
    todo = []
    for key, config in configs.items():
        run_dir = out / "runs" / key[0] / f"seed-{key[1]}"
        done = _finished(run_dir, config)
        if done is not None:
            summaries[key] = done
        else:
            todo.append((key, config, run_dir))
    workers = workers or max(1, min(len(todo), os.cpu_count() or 1))
    bar = tqdm(total=len(configs), initial=len(summaries), unit="run", disable=not progress, desc="table1")
    # Longest runs first so the pool finishes together (learned pi_g and bonus are slowest).
    todo.sort(key=lambda item: item[0][0] in ("random", "novelty-pursuit-oracles",
                                              "novelty-pursuit-planning-oracle"))
    try:
        with ProcessPoolExecutor(max_workers=workers) as pool:
            futures = {pool.submit(_run_one, config.to_dict(), str(run_dir)): key for key, config, run_dir in todo}
            for future in as_completed(futures):
                summaries[futures[future]] = future.result()
                bar.update(1)
    finally:
        bar.close()

    rows = table1_rows(summaries, methods)
    write_table1(rows, out)
    random0 = out / "runs" / "random" / "seed-0"
    if (random0 / "result.json").exists():
        figure7(random0, out / "figure7.png")
    return rows


def table1_rows(summaries: dict[tuple[str, int], dict], methods) -> list[dict]:
    h_max = next(iter(summaries.values()))["max_entropy"]
    random_mean = np.mean([s["entropy"] for (m, _), s in summaries.items() if m == "random"] or [math.nan])
    rows = []
    for method in methods:
        values = np.array([s["entropy"] for (m, _), s in sorted(summaries.items()) if m == method])
        mean = float(values.mean())
        paper_mean, paper_std = PAPER_TABLE1.get(method, (math.nan, math.nan))
        paper_random = PAPER_TABLE1["random"][0]
        rows.append({
            "method": method, "seeds": len(values), "entropy_mean": mean, "entropy_std": float(values.std()),
            "gap_closed": (mean - random_mean) / (h_max - random_mean) if h_max > random_mean else math.nan,
            "paper_mean": paper_mean, "paper_std": paper_std,
            "paper_gap_closed": (paper_mean - paper_random) / (PAPER_MAX_ENTROPY - paper_random),
            "max_entropy": h_max,
            "visited_cells": float(np.mean([s["visited_cells"] for (m, _), s in summaries.items() if m == method])),
        })
    return rows


def write_table1(rows: list[dict], out: Path) -> None:
    fields = list(rows[0])
    lines = [",".join(fields)] + [",".join(f"{r[f]:.4f}" if isinstance(r[f], float) else str(r[f]) for f in fields)
                                  for r in rows]
    (out / "table1.csv").write_text("\n".join(lines) + "\n")
    (out / "table1.md").write_text(format_table1(rows) + "\n")
    write_json(out / "table1.json", {"rows": rows})


def format_table1(rows: list[dict]) -> str:
    head = ("| method | entropy (ours) | gap closed | entropy (paper) | gap closed (paper) | cells visited |\n"
            "|---|---|---|---|---|---|")
    body = [f"| {r['method']} | {r['entropy_mean']:.3f} ± {r['entropy_std']:.3f} | {100 * r['gap_closed']:.0f}% | "
            f"{r['paper_mean']:.3f} ± {r['paper_std']:.3f} | {100 * r['paper_gap_closed']:.0f}% | "
            f"{r['visited_cells']:.0f} |" for r in rows]
    seeds = rows[0]["seeds"]
    foot = (f"\nmaximum entropy ln(reachable cells) = {rows[0]['max_entropy']:.3f} (paper {PAPER_MAX_ENTROPY}); "
            f"{seeds} seed(s); gap closed = (H - H_random) / (H_max - H_random)")
    return "\n".join([head, *body]) + foot


def figure7(run_dir: Path, path: Path) -> None:
    """Figure 7 from one run folder: its visit counts, true boundary and queue."""
    summary = json.loads((run_dir / "result.json").read_text())
    rows = (run_dir / "visits.csv").read_text().splitlines()[1:]
    cells = np.array([[int(v) for v in row.split(",")] for row in rows])
    shape = (cells[:, 1].max() + 2, cells[:, 0].max() + 2)
    counts = np.zeros(shape, np.int64)
    reachable = np.zeros(shape, bool)
    counts[cells[:, 1], cells[:, 0]] = cells[:, 2]
    reachable[cells[:, 1], cells[:, 0]] = True
    goals = np.array(summary["queue_goals"]) if summary.get("queue_goals") else None
    plot_visit_heatmap(counts, reachable, goals, path,
                       f"Figure 7: {summary['method']} data on {summary['env']}, {summary['steps']} steps, "
                       f"seed {summary['seed']}")
