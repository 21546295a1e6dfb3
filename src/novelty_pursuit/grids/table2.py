"""``reproduce table2``: Table 2 and Figures 5, 6 and 8 (Section 5.4, A.2): vanilla, bonus and
novelty-pursuit (pi_e) on SuperMarioBros levels, run as ``reproduce``'s other grids."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from novelty_pursuit.config import TrainConfig
from novelty_pursuit.errors import NoveltyPursuitError
from novelty_pursuit.grids.grid import run_all, run_train
from novelty_pursuit.run.measure import read_visits_csv
from novelty_pursuit.registry import MARIO_LEVELS
from novelty_pursuit.grids.reproduce import curves_at_better_mode, train_configs
from novelty_pursuit.grids.tables import final_return_rows, write_rows_csv
from novelty_pursuit.run.run_dir import write_atomically, write_json
from novelty_pursuit.variants import display, footnote_lines, with_variant


# Table 2 of the paper: final return, mean ± std over 3 seeds, after 18M steps
PAPER_TABLE2 = {
    "1-1": {"novelty-pursuit": (36.02, 8.19), "bonus": (17.74, 7.84), "vanilla": (8.43, 0.14)},
    "1-2": {"novelty-pursuit": (33.30, 6.13), "bonus": (33.19, 1.53), "vanilla": (29.64, 2.02)},
    "1-3": {"novelty-pursuit": (8.14, 0.55), "bonus": (0.20, 0.14), "vanilla": (-0.07, 0.01)},
}
TABLE2_STEPS = 60_000  # this machine's default budget (2 CPU cores); the paper's is 18M (Table 3)


def reproduce_table2(out_dir: str | Path, levels: tuple[str, ...] = ("1-1", "1-2", "1-3"), seeds: int = 3,
                     steps: int | None = TABLE2_STEPS, workers: int | None = None,
                     methods: tuple[str, ...] = ("vanilla", "bonus", "novelty-pursuit"), progress: bool = True,
                     force: bool = False, backend: str = "local", address: str | None = None,
                     settings: dict | None = None, map_episodes: int = 40) -> list[dict]:
    """Table 2 and Figure 5: vanilla, bonus and novelty-pursuit (pi_e) on SuperMarioBros levels,
    Table 3's Mario settings, the same budget each; ``table2.csv``/``.md`` beside the paper's
    numbers, ``figure5-LEVEL.png`` (pi_e's evaluation return against steps) and Figure 6/8's
    trajectories per level. ``settings``: TrainConfig fields for every run (``eval_episodes``,
    ``max_episode_steps``, ...); ``map_episodes``: tries of the level picture's scripted run."""
    from novelty_pursuit.envs.mario import TILE
    from novelty_pursuit.report.plotting import plot_grouped_curves

    unknown = [level for level in levels if level not in MARIO_LEVELS]
    if unknown:
        raise NoveltyPursuitError(f"unknown level {unknown[0]!r}; known: {', '.join(MARIO_LEVELS)}")
    out = Path(out_dir)
    configs = {}
    for level in levels:
        templates = [(m, with_variant(TrainConfig(**(settings or {})), m)) for m in methods]
        chosen = tuple(f"run.{name}" for name in settings or {})  # the caller's, not the preset's
        for (method, seed), config in train_configs(f"mario-{level}", templates, seeds, steps, None, chosen).items():
            configs[(f"{level}/{method}", seed)] = config
    summaries = run_all(out, configs, run_train, workers, progress, "table2",
                        slow_first=lambda key: not key[0].endswith("novelty-pursuit"), force=force, backend=backend,
                        address=address)
    rows = []
    for level in levels:
        level_runs = {k: v for k, v in summaries.items() if k[0].startswith(f"{level}/")}
        picture, flag_x = _level_picture(out, level, map_episodes)
        for row in final_return_rows({(k[0].split("/", 1)[1], k[1]): v for k, v in level_runs.items()}, "mario"):
            runs = [v for k, v in level_runs.items() if k[0] == f"{level}/{row['label']}"]
            farthest = [TILE * r["farthest_cell_x"] for r in runs]
            paper = PAPER_TABLE2[level].get(row["label"], (math.nan, math.nan))
            reading = next(c.mario_reward for k, c in configs.items() if k[0] == f"{level}/{row['label']}")
            rows.append({"level": level, "method": row["label"], "seeds": row["seeds"],
                         "steps": runs[0]["steps"], "reward": reading, "final_return_mean": row["final_return_mean"],
                         "final_return_std": row["final_return_std"], "per_seed": row["per_seed"],
                         "farthest_x_pos": max(farthest), "farthest_x_pos_mean": float(np.mean(farthest)),
                         "level_share": max(farthest) / flag_x if flag_x else math.nan,
                         "paper_mean": paper[0], "paper_std": paper[1], "label": row["row"], "note": row["note"]})
        curves = curves_at_better_mode([out / "runs" / k[0] / f"seed-{k[1]}" for k in sorted(level_runs)],
                                       {(k[0].split("/", 1)[1], k[1]): v for k, v in level_runs.items()}, "method")
        plot_grouped_curves(curves, out / f"figure5-{level}.png",
                            f"Figure 5: SuperMarioBros-{level}, {rows[-1]['steps']:,} steps (paper: 18M)",
                            return_range=None)
        _plot_trajectories(out, level, [m for m in ("vanilla", "bonus", "novelty-pursuit") if m in methods],
                           rows[-1]["steps"], picture)
    _write_table2(rows, out)
    return rows


# The paper draws 1-3's trajectories in Figure 6 and those of 1-1 and 1-2 in Figure 8 (A.2)
TRAJECTORY_FIGURE = {"1-1": 8, "1-2": 8, "1-3": 6}


def _level_picture(out: Path, level: str, map_episodes: int) -> tuple[np.ndarray, int | None]:
    """The level's picture and the flag's x_pos (``envs.mario.level_map``), made once per
    reproduction folder and kept as ``mario-map-LEVEL.png`` and ``.json``."""
    from PIL import Image

    from novelty_pursuit.envs.mario import level_map

    picture_path, facts_path = out / f"mario-map-{level}.png", out / f"mario-map-{level}.json"
    try:
        return np.asarray(Image.open(picture_path).convert("RGB")), json.loads(facts_path.read_text())["flag_x_pos"]
    except (OSError, ValueError, KeyError):
        picture, flag_x = level_map(level, map_episodes)
        Image.fromarray(picture).save(picture_path)
        write_json(facts_path, {"level": level, "flag_x_pos": flag_x})
        return picture, flag_x


def _plot_trajectories(out: Path, level: str, methods: list[str], steps: int, picture: np.ndarray) -> None:
    """Figure 6 / 8 for one level: seed 0's visited tiles of each method (every env step of
    the run, so the same number of samples per method) over the level's picture."""
    from novelty_pursuit.envs.mario import GRID, TILE
    from novelty_pursuit.report.plotting import plot_positions_over_level

    visits = {}
    for method in methods:
        counts = np.zeros(GRID[::-1], np.int64)
        cells = read_visits_csv(out / "runs" / level / method / "seed-0" / "visits.csv")
        counts[cells[:, 1], cells[:, 0]] = cells[:, 2]
        visits[method] = counts
    number = TRAJECTORY_FIGURE[level]
    plot_positions_over_level(picture, visits, TILE, out / f"figure{number}-{level}.png",
                              f"Figure {number}: SuperMarioBros-{level}, positions visited in {steps:,} steps, seed 0")


def _write_table2(rows: list[dict], out: Path) -> None:
    write_rows_csv(rows, out / "table2.csv")
    write_atomically(out / "table2.md", format_table2(rows) + "\n")


def format_table2(rows: list[dict]) -> str:
    lines = ["| level | method | seeds | steps | reward | final return (pi_e), mean ± std | farthest x_pos (mean over "
             "seeds) | of the way to the flag | paper (18M steps) |", "|---|---|---|---|---|---|---|---|---|"]

    def share(r: dict) -> str:
        return "—" if math.isnan(r["level_share"]) else f"{r['level_share']:.0%}"

    lines += [f"| {r['level']} | {r.get('label') or display(r['method'])} | {r['seeds']} | {r['steps']:,} | {r.get('reward', 'clip')} | "
              f"{r['final_return_mean']:+.2f} ± "
              f"{r['final_return_std']:.2f} | {r['farthest_x_pos']} ({r['farthest_x_pos_mean']:.0f}) | {share(r)} | "
              f"{r['paper_mean']:.2f} ± {r['paper_std']:.2f} |" for r in rows]
    lines.append("x_pos: the left edge of the farthest 16-pixel tile any env step of the runs reached; of the way to "
                 "the flag: that x_pos over the flag's (where the level picture's scripted run reached it; — where "
                 "it did not); reward: the reading of SuperMarioBros' reward (docs/environments.md: score is Section 5's, "
                 "Table 2's scale)")
    lines += footnote_lines((r.get("label") or display(r["method"]), r.get("note")) for r in rows)
    return "\n".join(lines)
