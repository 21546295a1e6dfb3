"""``reproduce``: Table 1 and Figure 7 (Section 5.1), Figure 3 (5.2), Figure 4 (5.3): each target's
runs, its tables and figures; Table 2 and Figures 5, 6 and 8 (5.4) are ``table2.py``'s.

Every (variant, seed) run writes its own folder ``OUT/runs/VARIANT/seed-S``, run and reused as
``grid.run_all`` runs grids, so an interrupted reproduction continues where it stopped.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np

from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.config import ExploreConfig, TrainConfig
from novelty_pursuit.goal_config import check_pi_e_learner
from novelty_pursuit.learners.acer import ACERConfig
from novelty_pursuit.paper import family_of
from novelty_pursuit.variants import (FIG4_ROWS, NAMED_VARIANTS, TABLE1_CHOICES, TABLE1_ROWS, display, footnote_lines,
                                      is_peer, peer_label, row_note, variant_method, with_variant)
from novelty_pursuit.grids.grid import run_all, run_explore, run_train
from novelty_pursuit.run.measure import plot_visit_heatmap, read_result, read_visits_csv
from novelty_pursuit.options import check_number
from novelty_pursuit.registry import discrete_task, is_goal_env
from novelty_pursuit.run.run_dir import write_atomically, write_json
from novelty_pursuit.grids.tables import better_mode, write_final_returns, write_rows_csv
from novelty_pursuit.version import numbers_current

# Table 1 of the paper: Empty Room, 5 seeds, mean and standard deviation.
PAPER_TABLE1 = {
    "random": (5.129, 0.021),
    "bonus": (5.138, 0.085),
    "novelty-pursuit": (5.285, 0.073),
    "novelty-pursuit-planning-oracle": (5.513, 0.077),
    "novelty-pursuit-counts-oracle": (5.409, 0.059),
    "novelty-pursuit-oracles": (5.627, 0.001),
}
PAPER_MAX_ENTROPY = 5.666


def reproduce_table1(out_dir: str | Path, seeds: int = 5, steps: int | None = None, workers: int | None = None,
                     env: str = "empty-room", base: ExploreConfig | None = None,
                     methods: tuple[str, ...] = TABLE1_ROWS, progress: bool = True,
                     acer: ACERConfig | None = None, figure7_only: bool = False, force: bool = False,
                     backend: str = "local", address: str | None = None):
    """Run every variant for ``seeds`` seeds (reusing finished runs) and write
    ``table1.csv``, ``table1.md`` and ``figure7.png`` into ``out_dir``. Returns the rows.
    ``acer`` replaces ``base``'s ACER settings. ``figure7_only``: write Figure 7 from the
    random runs alone and return its numbers (``reproduce fig7``)."""
    check_number("seeds", seeds, 1, 1000, integer=True)
    goal_env = is_goal_env(env)
    if goal_env:  # explore's methods on a goal env (its voxels; pi_g is DDPG + HER)
        base, methods, steps = _goal_env_table1(env, base, methods, steps, acer)
    else:
        base = base or ExploreConfig()
        if acer is not None:
            base = dataclasses.replace(base, learner=acer)
    out = Path(out_dir)
    configs = {}
    for method in methods:
        for seed in range(seeds):
            config = with_variant(dataclasses.replace(base, env=env, seed=seed, steps=steps), method)
            config.validate()
            configs[(method, seed)] = config
    # an env without a map (a MiniGrid env that draws a layout per reset; a goal env's voxels)
    # has no boundary to compare the queue with and no maximum entropy to close a gap to
    mapped = not goal_env and discrete_task(env).layout is not None
    if figure7_only and not mapped:
        raise NoveltyPursuitError(f"Figure 7 compares the queue with the boundary of a maze's map; {env} has none")
    fast = ("random", "novelty-pursuit-oracles", "novelty-pursuit-planning-oracle")
    summaries = run_all(out, configs, run_explore, workers, progress, "table1",
                        slow_first=lambda key: key[0] in fast, force=force, backend=backend, address=address)
    randoms = [out / "runs" / "random" / f"seed-{s}" for s in range(seeds)]
    numbers = figure7(randoms, out / "figure7.png") if "random" in methods and mapped else None
    if figure7_only:
        return numbers
    # the peers that recorded their visits (benchmarks/peers.py) beside the explorers, as Figure 4 draws them
    peers = {} if goal_env else peer_runs(out, env, next(iter(configs.values())).resolved().steps, seeds)
    for summary in peers.values():
        if "entropy" in summary:
            summaries[(peer_label(summary["method"]), summary["seed"])] = summary
    labels = (*methods, *sorted({k[0] for k in summaries if is_peer(k[0])}))
    rows = table1_rows(summaries, labels, paper=env == "empty-room", mapped=mapped, family=family_of(env))
    write_table1(rows, out)
    return rows


def goal_env_table1_rows() -> tuple[str, ...]:
    """The rows of Table 1 that explore on a goal env can run: its methods and their named variants."""
    from novelty_pursuit.config import GOAL_ENV_METHODS

    return tuple(m for m in TABLE1_CHOICES if variant_method(m) in GOAL_ENV_METHODS)


def _goal_env_table1(env: str, base, methods: tuple[str, ...], steps: int | None, acer: ACERConfig | None):
    """Table 1 on a goal env: explore's config, its methods (random and novelty-pursuit; all
    of Table 1's rows by default become these two) and its default budget named, so that
    reuse compares it (explore's, 1,000 episodes of the env's horizon)."""
    from novelty_pursuit.envs.goal_env import GoalEnvAdapter
    from novelty_pursuit.config import GOAL_ENV_METHODS, GOAL_EXPLORE_EPISODES

    if acer is not None:
        raise NoveltyPursuitError(f"ACER's options: on {env} pi_g is DDPG + HER; give a base ExploreConfig of the env")
    methods = GOAL_ENV_METHODS if tuple(methods) == TABLE1_ROWS else tuple(methods)
    rows = goal_env_table1_rows()
    unknown = [m for m in methods if m not in rows]
    if unknown:
        raise NoveltyPursuitError(f"{', '.join(unknown)}: on a goal env Table 1's rows are {', '.join(rows)} "
                                  "(the oracles need a maze's map, bonus-achieved-goal ACER's actions)")
    base = base or ExploreConfig(env=env)
    if steps is None:
        adapter = GoalEnvAdapter(env, base.bin_size, base.env_kwargs)
        steps = GOAL_EXPLORE_EPISODES * adapter.horizon
        adapter.close()
    return base, methods, steps


def table1_rows(summaries: dict[tuple[str, int], dict], methods, paper: bool = True,
                mapped: bool = True, family: str = "mazes") -> list[dict]:
    """Table 1's rows; the paper's numbers beside them only for its maze (``paper``); without a
    map (``mapped``) the entropy is over the grid's cells and no gap is closed. Each row has its
    label as printed (ours marked) and its deviations from the paper's settings on ``family``."""
    h_max = next(iter(summaries.values()))["max_entropy"] if mapped else math.nan
    random_mean = np.mean([s["entropy"] for (m, _), s in summaries.items() if m == "random"] or [math.nan])
    unit = "voxels" if "visited_voxels" in next(iter(summaries.values())) else "cells"  # a goal env's, or a grid's
    rows = []
    for method in methods:
        values = np.array([s["entropy"] for (m, _), s in sorted(summaries.items()) if m == method])
        mean = float(values.mean())
        paper_mean, paper_std = PAPER_TABLE1.get(method, (math.nan, math.nan)) if paper else (math.nan, math.nan)
        paper_random = PAPER_TABLE1["random"][0]
        rows.append({
            "method": method, "label": display(method), "seeds": len(values), "entropy_mean": mean,
            "entropy_std": float(values.std()), "per_seed": " ".join(f"{v:.3f}" for v in values),
            "gap_closed": (mean - random_mean) / (h_max - random_mean) if h_max > random_mean else math.nan,
            "paper_mean": paper_mean, "paper_std": paper_std,
            "paper_gap_closed": (paper_mean - paper_random) / (PAPER_MAX_ENTROPY - paper_random),
            "max_entropy": h_max,
            "visited_cells": float(np.mean([s["visited_" + unit] for (m, _), s in summaries.items() if m == method])),
            "visit_unit": unit, "note": row_note(method, family),
        })
    return rows


def write_table1(rows: list[dict], out: Path) -> None:
    write_rows_csv(rows, out / "table1.csv")
    write_atomically(out / "table1.md", format_table1(rows) + "\n")
    write_json(out / "table1.json", {"rows": rows})


# why a table of an env without a map closes no gap, by what its visits count
NO_GAP = {"cells": "a new layout every episode: the entropy is over the grid's cells, with no map to take a maximum "
                   "from, so no gap closed",
          "voxels": "the entropy is over the goal space's voxels, of which no set is known to be reachable to take a "
                    "maximum from, so no gap closed"}


def format_table1(rows: list[dict]) -> str:
    unit = rows[0].get("visit_unit", "cells")
    head = (f"| method | entropy (here) | gap closed | entropy (paper) | gap closed (paper) | {unit} visited |\n"
            "|---|---|---|---|---|---|")
    body = [f"| {r.get('label', r['method'])} | {r['entropy_mean']:.3f} ± {r['entropy_std']:.3f} | "
            + (f"{100 * r['gap_closed']:.0f}% | " if math.isfinite(r["gap_closed"]) else "— | ")
            + (f"{r['paper_mean']:.3f} ± {r['paper_std']:.3f} | {100 * r['paper_gap_closed']:.0f}% | "
               if math.isfinite(r["paper_mean"]) else "— | — | ")
            + f"{r['visited_cells']:.0f} |" for r in rows]
    seeds = rows[0]["seeds"]
    paper = f" (paper {PAPER_MAX_ENTROPY})" if math.isfinite(rows[0]["paper_mean"]) else ""
    if not math.isfinite(rows[0]["max_entropy"]):
        return "\n".join([head, *body]) + f"\n{seeds} seed(s); {NO_GAP[unit]}" + row_notes(rows)
    foot = (f"\nmaximum entropy ln(reachable cells) = {rows[0]['max_entropy']:.3f}{paper}; "
            f"{seeds} seed(s); gap closed = (H - H_random) / (H_max - H_random)")
    return "\n".join([head, *body]) + foot + row_notes(rows)


def row_notes(rows: list[dict], key: str = "method") -> str:
    """The footnotes of a table's rows that are not the paper's settings, one line each."""
    return "".join(f"\n{line}" for line in footnote_lines((r.get("label", r[key]), r.get("note")) for r in rows))


def figure7(run_dirs: list[Path], path: Path) -> dict:
    """Figure 7 from the random runs: the first run's visit counts, true boundary and queue,
    and, over all runs, how well the queue matches the boundary (``measure.boundary_agreement``).
    Writes ``path`` and ``figure7.csv`` beside it; returns the means over runs."""
    summaries = [read_result(d) for d in run_dirs]
    cells = read_visits_csv(run_dirs[0] / "visits.csv")
    shape = (cells[:, 1].max() + 2, cells[:, 0].max() + 2)
    counts = np.zeros(shape, np.int64)
    reachable = np.zeros(shape, bool)
    counts[cells[:, 1], cells[:, 0]] = cells[:, 2]
    reachable[cells[:, 1], cells[:, 0]] = True
    first = summaries[0]
    goals = np.array(first["queue_goals"]) if first.get("queue_goals") else None
    keys = ("top_k_in_boundary", "queued_in_most_visited", "rank_correlation")
    per_run = [{"seed": s["seed"], **{k: s.get("boundary", {}).get(k) for k in (*keys, "boundary_size")}}
               for s in summaries]
    means = {k: float(np.mean([r[k] for r in per_run if r[k] is not None] or [math.nan])) for k in keys}
    lines = ["seed,boundary_size," + ",".join(keys)]
    lines += [f"{r['seed']},{r['boundary_size']}," + ",".join(str(r[k]) for k in keys) for r in per_run]
    write_atomically(path.with_suffix(".csv"), "\n".join(lines) + "\n")
    plot_visit_heatmap(counts, reachable, goals, path,
                       f"Figure 7: {first['method']} data on {first['env']}, {first['steps']} steps, "
                       f"seed {first['seed']}\nmean of {len(per_run)} seed(s): {means['top_k_in_boundary']:.0%} of the "
                       f"queue's k most novel in the true boundary,\n{means['queued_in_most_visited']:.1f} queued among "
                       f"the 10% most visited, rank corr. (novelty, visits) {means['rank_correlation']:+.2f}")
    return {**means, "seeds": len(per_run)}


def format_figure7(numbers: dict) -> str:
    return (f"Figure 7 over {numbers['seeds']} seed(s): {numbers['top_k_in_boundary']:.0%} of the queue's k most "
            f"novel cells lie in the true boundary (k its size); {numbers['queued_in_most_visited']:.1f} queued cells "
            f"among the 10% most visited; rank correlation of novelty and visit count "
            f"{numbers['rank_correlation']:+.2f}")


def train_configs(env: str, labels_and_configs, seeds: int, steps: int | None, acer: ACERConfig | None,
                  keep: tuple[str, ...] = ()) -> dict:
    """Each labelled config on ``env`` for each seed, with the env's preset (Mario's Table 3
    column) where the config leaves it; ``acer`` replaces ACER's settings whole; ``keep``: the
    preset's settings the caller chose itself (``with_preset``'s names)."""
    from novelty_pursuit.config import with_preset

    check_number("seeds", seeds, 1, 1000, integer=True)
    configs = {}
    for label, config in labels_and_configs:
        for seed in range(seeds):
            run = with_preset(dataclasses.replace(config, env=env, seed=seed, steps=steps), keep)
            if acer is not None:
                run = dataclasses.replace(run, learner=acer)
            if label in NAMED_VARIANTS:  # a named row's settings over the env's preset, as the CLI's --method
                run = with_variant(run, label, keep)
            run.validate()
            configs[(label, seed)] = run
    return configs


def reproduce_fig3(out_dir: str | Path, seeds: int = 5, steps: int | None = None, workers: int | None = None,
                   env: str = "empty-room", goal_rewards: tuple[str, ...] = ("her", "shaping", "distance", "sparse"),
                   progress: bool = True, acer: ACERConfig | None = None, force: bool = False,
                   backend: str = "local", address: str | None = None) -> list[dict]:
    """Figure 3: novelty-pursuit's pi_e on Empty Room with each way of training pi_g; ``acer``
    replaces Table 3's ACER settings in every run."""
    from novelty_pursuit.config import NoveltyPursuitConfig
    from novelty_pursuit.report.plotting import plot_grouped_curves

    out = Path(out_dir)
    configs = train_configs(env, [(g, TrainConfig(method="novelty-pursuit",
                                                   pursuit=NoveltyPursuitConfig(goal_reward=g)))
                                   for g in goal_rewards], seeds, steps, acer)
    summaries = run_all(out, configs, run_train, workers, progress, "fig3", force=force,
                        backend=backend, address=address)
    curves = curves_at_better_mode([out / "runs" / k[0] / f"seed-{k[1]}" for k in sorted(configs)],
                                   {(f"novelty-pursuit ({k[0]})", k[1]): v for k, v in summaries.items()}, "goal_reward")
    plot_grouped_curves(curves, out / "figure3.png", f"Figure 3: training pi_g on {env} (pi_e evaluated)")
    return write_final_returns(summaries, out / "figure3_final.csv", family_of(env, trains=True))


def reproduce_fig4(out_dir: str | Path, env: str = "empty-room", seeds: int = 5, steps: int | None = None,
                   workers: int | None = None, methods: tuple[str, ...] = FIG4_ROWS,
                   progress: bool = True, acer: ACERConfig | None = None, force: bool = False,
                   backend: str = "local", address: str | None = None,
                   device: str = "cpu", pi_e_learner: str | None = None) -> list[dict]:
    """Figure 4: vanilla vs bonus vs novelty-pursuit (pi_e) on a maze, same budget; ``acer``
    replaces Table 3's ACER settings in every run; ``pi_e_learner``: the sphere task's pi_e's
    learner (``SphereTaskConfig.pi_e_learner``; None: its preset);
    ``device``: every run's torch device."""
    from novelty_pursuit.report.plotting import plot_grouped_curves


    out = Path(out_dir)
    if is_goal_env(env):  # the four-sphere task: DDPG learners (goal_env_training.py)
        return _reproduce_fig4_goal_env(out, env, seeds, steps, workers, methods, progress, force, backend, address,
                                        device, pi_e_learner)
    check_pi_e_learner(env, pi_e_learner)
    configs = train_configs(env, [(m, with_variant(TrainConfig(env=env, device=device), m)) for m in methods], seeds,
                             steps, acer)
    summaries = run_all(out, configs, run_train, workers, progress, "fig4",
                        slow_first=lambda key: key[0] != "novelty-pursuit", force=force, backend=backend,
                        address=address)
    peers = peer_runs(out, env, next(iter(configs.values())).resolved().steps, seeds)
    for run_dir, summary in peers.items():
        summaries[(peer_label(summary["method"]), summary["seed"])] = summary
    curves = curves_at_better_mode([out / "runs" / k[0] / f"seed-{k[1]}" for k in sorted(configs)] + list(peers),
                                   summaries, "method")
    plot_grouped_curves(curves, out / "figure4.png", f"Figure 4: {env}")
    return write_final_returns(summaries, out / "figure4_final.csv", family_of(env, trains=True))


def curves_at_better_mode(run_dirs: list[Path], summaries: dict, group_by: str) -> dict[str, dict]:
    """Each label's evaluation curves in its better mode (``better_mode``), the mode named in
    the label: every policy is drawn as evaluated at its best, and says which that is."""
    from novelty_pursuit.report.plotting import grouped_curves

    labels = {k[0] for k in summaries}
    modes = {label: better_mode([s for k, s in summaries.items() if k[0] == label]) for label in labels}
    curves = grouped_curves(run_dirs, group_by, {label: mode for label, mode in modes.items() if mode})
    return {(f"{label}, {modes[label]}" if modes.get(label) else label): c for label, c in curves.items()}


def _reproduce_fig4_goal_env(out: Path, env: str, seeds: int, steps: int | None, workers: int | None,
                             methods: tuple[str, ...], progress: bool, force: bool, backend: str = "local",
                             address: str | None = None, device: str = "cpu", pi_e_learner: str | None = None) -> list[dict]:
    from novelty_pursuit.goal_config import SphereTaskConfig
    from novelty_pursuit.report.plotting import grouped_curves, plot_grouped_curves

    check_number("seeds", seeds, 1, 1000, integer=True)
    given = {**({} if steps is None else {"steps": steps}),
             **({} if pi_e_learner is None else {"task": SphereTaskConfig(pi_e_learner=pi_e_learner)})}
    keep = {"steps"} & set(given) | ({"task.pi_e_learner"} if pi_e_learner is not None else set())
    configs = {(m, seed): with_variant(TrainConfig(env=env, seed=seed, device=device, **given), m, keep=keep)
               for m in methods for seed in range(seeds)}
    for config in configs.values():
        config.validate()
    summaries = run_all(out, configs, run_train, workers, progress, "fig4",
                        slow_first=lambda key: key[0] != "novelty-pursuit", force=force, backend=backend,
                        address=address)
    runs = {(out / "runs" / k[0] / f"seed-{k[1]}").resolve(): k[0] for k in sorted(configs)}
    curves = grouped_curves(list(runs), "method", labels=runs)
    plot_grouped_curves(curves, out / "figure4.png", f"Figure 4: {env} (pi_e's test return)", return_range=(-1.0, 4.0))
    return write_final_returns(summaries, out / "figure4_final.csv", family_of(env, trains=True))


def peer_runs(out: Path, env: str, steps: int, seeds: int) -> dict[Path, dict]:
    """Finished runs of other libraries' algorithms (Stable-Baselines3's, Tianshou's) that
    ``benchmarks/peers.py`` wrote into ``out`` for this env, budget and seed range, with the
    peers' current numbers: {run folder: summary}."""
    peers = {}
    for run_dir in sorted(out.glob("runs/*/seed-*")):
        try:
            config = json.loads((run_dir / "config.json").read_text())
            summary = read_result(run_dir)
        except (OSError, ValueError):
            continue
        if config.get("peer") and (config.get("env"), config.get("steps")) == (env, steps) \
                and config.get("seed", seeds) < seeds and numbers_current("peers", config.get("version")):
            peers[run_dir] = summary
    return peers
