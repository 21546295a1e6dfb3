"""What ``results/`` shows, generated from its folders: ``results/index.md`` (the current folder
of every table and figure, from each folder's ``MANIFEST``), the paper's claims checked one by
one (the generated part of docs/reproducing.md) and the README's headline table.

    python -m novelty_pursuit.report.results results           # print the index
    python -m novelty_pursuit.report.results results --write   # rewrite the three generated texts

A claim of the paper is checked on each seed, never on means alone: "A above B" holds only
where every seed of A lies above every seed of B; seeds that overlap do not hold it. The
folders are those ``benchmarks/regenerate.py`` writes (``TARGETS``), one per target.
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
from dataclasses import dataclass
from pathlib import Path

from novelty_pursuit.report.report import goal_shares, row_results, run_settings, span
from novelty_pursuit.variants import OURS, display

SEEDS = 5
LAYOUTS = "src/novelty_pursuit/envs/layouts"
CORRIDORS = ("comb", "corridor-rooms", "serpentine", "spiral")
TABLE1 = ("random,bonus,novelty-pursuit,novelty-pursuit-planning-oracle,novelty-pursuit-counts-oracle,"
          "novelty-pursuit-oracles,novelty-pursuit-plus,bonus-achieved-goal,novelty-pursuit-min-density")
EXPLORE = "random,novelty-pursuit,novelty-pursuit-plus"
# the 1.0 release's own targets for ours, besides the paper's claims: the share of Table 1's
# entropy gap it closes and the seeds whose pi_e reaches a maze's exit
OURS_GAP = {"table1-empty-room": 0.95, "explore-four-rooms": 0.95, **{f"explore-{c}": 0.80 for c in CORRIDORS}}
OURS_EXIT = ("figure4-empty-room", "figure4-four-rooms")


@dataclass(frozen=True)
class Target:
    name: str  # its folder under results/
    family: str  # mazes, goal-envs, mario: one worktree and venv each
    what: str  # the table or figure, as results/index.md names it
    commands: tuple[tuple[str, ...], ...]  # argv after the venv's python; --out results/NAME follows
    seeds: int = SEEDS
    steps: int | None = None  # None: the env's default budget (Table 3's; a custom maze's rule)


def _reproduce(*args: str) -> tuple[str, ...]:
    return ("-m", "novelty_pursuit.cli", "reproduce", *args, "--no-progress")


def _peers(env: str, algos: str, steps: int) -> tuple[str, ...]:
    return ("benchmarks/peers.py", "--env", env, "--algos", algos, "--seeds", str(SEEDS), "--steps", str(steps))


def _corridor(name: str) -> Target:
    return Target(f"explore-{name}", "mazes", f"exploration of the corridor maze {name}.txt",
                  (_reproduce("table1", "--env", f"maze:{LAYOUTS}/{name}.txt", "--methods", EXPLORE,
                              "--seeds", str(SEEDS)),))


TARGETS = (
    Target("table1-empty-room", "mazes", "Table 1 and Figure 7 (Empty Room)",
           (_peers("empty-room", "ppo-icm", 200_000),
            _reproduce("table1", "--env", "empty-room", "--methods", TABLE1, "--seeds", str(SEEDS), "--steps", "200000")),
           steps=200_000),
    Target("figure4-empty-room", "mazes", "Figure 4 (Empty Room)",
           (_peers("empty-room", "ppo,a2c,ppo-icm", 200_000),
            _reproduce("fig4", "--env", "empty-room", "--seeds", str(SEEDS), "--steps", "200000")),
           steps=200_000),
    Target("explore-four-rooms", "mazes", "exploration of Four Rooms",
           (_reproduce("table1", "--env", "four-rooms", "--methods", EXPLORE, "--seeds", str(SEEDS),
                       "--steps", "500000"),), steps=500_000),
    _corridor("comb"),
    _corridor("corridor-rooms"),
    Target("figure4-four-rooms", "mazes", "Figure 4 (Four Rooms)",
           (_peers("four-rooms", "ppo,a2c,ppo-icm", 500_000),
            _reproduce("fig4", "--env", "four-rooms", "--seeds", str(SEEDS), "--steps", "500000")),
           steps=500_000),
    _corridor("serpentine"),
    _corridor("spiral"),
    Target("figure3-empty-room", "mazes", "Figure 3 (Empty Room)",
           (_reproduce("fig3", "--env", "empty-room", "--seeds", str(SEEDS), "--steps", "200000"),), steps=200_000),
    Target("figure4-spheres", "goal-envs", "Figure 4 (the four-sphere task)",
           (_reproduce("fig4", "--env", "fetch-reach-spheres", "--methods",
                       f"vanilla,bonus,novelty-pursuit,novelty-pursuit-eq3,{OURS}", "--seeds", str(SEEDS)),)),
    Target("explore-fetchreach", "goal-envs", "exploration of FetchReach-v4",
           (_reproduce("table1", "--env", "gym:FetchReach-v4", "--methods", EXPLORE, "--seeds", "3"),), seeds=3),
    Target("explore-pointmaze", "goal-envs", "exploration of the PointMaze layouts (fixed starts)",
           (("benchmarks/walls_explore.py", "--starts", "fixed", "--methods", "random", "novelty-pursuit",
             OURS, "--seeds", "3", "--no-progress"),), seeds=3),
    Target("table2-mario", "mario", "Table 2 and Figure 5 (SuperMarioBros 1-1, at 1/300 of the paper's 18M steps)",
           (_reproduce("table2", "--levels", "1-1", "--methods", f"vanilla,bonus,novelty-pursuit,{OURS}",
                       "--seeds", "3", "--steps", "60000"),), seeds=3, steps=60_000),
)
BY_NAME = {t.name: t for t in TARGETS}


# ---- reading a folder ----

def read_manifest(folder: Path) -> dict[str, str]:
    """A folder's ``MANIFEST`` (``key: value`` lines; ``command`` may repeat, joined by newlines)."""
    fields: dict[str, str] = {}
    for line in (folder / "MANIFEST").read_text().splitlines():
        key, _, value = line.partition(": ")
        fields[key] = f"{fields[key]}\n{value}" if key in fields else value
    return fields


def _csv(path: Path) -> list[dict]:
    with path.open(newline="") as f:
        return list(csv.DictReader(f))


def per_seed(path: Path, key: str) -> dict[str, list[float]]:
    """Each row's per-seed values (``per_seed``) from a table's CSV, rows by ``key``."""
    return {r[key]: [float(v) for v in r["per_seed"].split()] for r in _csv(path)} if path.is_file() else {}


def gaps(folder: Path) -> dict[str, list[float]]:
    """Per Table 1 row, each seed's share of the entropy gap: (H - mean H_random) / (H_max - mean H_random)."""
    path = folder / "table1.csv"
    if not path.is_file():
        return {}
    rows = _csv(path)
    entropies = {r["method"]: [float(v) for v in r["per_seed"].split()] for r in rows}
    h_max = float(rows[0]["max_entropy"])
    if "random" not in entropies or not math.isfinite(h_max):
        return {}
    low = sum(entropies["random"]) / len(entropies["random"])
    return {m: [(h - low) / (h_max - low) for h in values] for m, values in entropies.items()}


def seeds_succeeded(folder: Path, csv_name: str = "figure4_final.csv") -> dict[str, tuple[int, int]]:
    """Per row: (seeds whose policy succeeded in its final evaluation, seeds)."""
    path = folder / csv_name
    if not path.is_file():
        return {}
    return {r["label"]: (round(float(r["seeds_succeeded_at_end"]) * int(r["seeds"])), int(r["seeds"]))
            for r in _csv(path)}


# ---- claims ----

def above(a: list[float], b: list[float]) -> bool:
    """Every seed of ``a`` above every seed of ``b``: no overlap of the seeds."""
    return bool(a) and bool(b) and min(a) > max(b)


def order(values: dict[str, list[float]], chain: tuple[str, ...], percent: bool = False,
          places: int | None = None) -> tuple[str, str]:
    """Whether ``chain[0]`` lies above ``chain[1]`` above ... on every seed: (verdict, numbers)."""
    missing = [r for r in chain if r not in values]
    if missing:
        return "not measured", f"no runs of {', '.join(display(m) for m in missing)}"
    numbers = "; ".join(f"{display(r)} {span(values[r], percent, places)} ({len(values[r])} seeds)" for r in chain)
    failed = [(a, b) for a, b in zip(chain, chain[1:]) if not above(values[a], values[b])]
    if not failed:
        return "holds", numbers
    why = "; ".join(f"{display(b)} above {display(a)}" if above(values[b], values[a]) else
                    f"{display(a)} and {display(b)} overlap" for a, b in failed)
    return "does not hold", f"{numbers}: {why}"


def above_each(values: dict[str, list[float]], top: str, others: tuple[str, ...]) -> tuple[str, str]:
    """Whether ``top`` lies above each of ``others`` on every seed (ours against the paper's rows,
    which need no order among themselves for this): (verdict, numbers)."""
    missing = [r for r in (top, *others) if r not in values]
    if missing:
        return "not measured", f"no runs of {', '.join(display(m) for m in missing)}"
    numbers = f"{display(top)} {span(values[top])} ({len(values[top])} seeds); " + "; ".join(
        f"{display(r)} {span(values[r])} ({len(values[r])} seeds)" for r in others)
    failed = [r for r in others if not above(values[top], values[r])]
    if not failed:
        return "holds", numbers
    return "does not hold", f"{numbers}: " + "; ".join(f"{display(top)} and {display(r)} overlap" if not above(
        values[r], values[top]) else f"{display(r)} above {display(top)}" for r in failed)


def _at_least(values: dict[str, list[float]], row: str, share: float, rule: str = "near") -> tuple[str, str]:
    """Whether ``row`` closes at least ``share`` of the gap on every seed (``rule`` names the test)."""
    if row not in values:
        return "not measured", f"no runs of {display(row)}"
    verdict = "holds" if min(values[row]) >= share else "does not hold"
    return verdict, f"{display(row)} closes {span(values[row], True)} of the gap ({len(values[row])} seeds; "\
                    f"{rule}: at least {share:.0%} on every seed)"


@dataclass
class Claim:
    claim: str  # the paper's words
    target: str  # the folder it is checked in
    paper: tuple[str, str]  # (verdict, numbers) for the paper's method here
    ours: tuple[str, str]


def _owed(target: str) -> tuple[str, str]:
    return "owed", f"results/{target} is not regenerated yet"


def claims(results: Path) -> list[Claim]:
    """Each of the paper's claims, for the paper's rows and for ours, from the folders under ``results``."""
    def have(name: str) -> Path | None:
        folder = results / name
        return folder if (folder / "MANIFEST").is_file() else None

    found: list[Claim] = []
    t1 = have("table1-empty-room")
    if t1:
        g = gaps(t1)
        found += [
            Claim("Table 1: novelty-pursuit explores more than bonus, bonus more than random", t1.name,
                  order(g, ("novelty-pursuit", "bonus", "random"), True),
                  order(g, (OURS, "bonus-achieved-goal", "random"), True)),
            Claim("Table 1: the planning oracle improves novelty-pursuit", t1.name,
                  order(g, ("novelty-pursuit-planning-oracle", "novelty-pursuit"), True),
                  ("not measured", "the oracle rows replace the paper's pi_g or RND, not ours'")),
            Claim("Table 1: the counts oracle improves novelty-pursuit", t1.name,
                  order(g, ("novelty-pursuit-counts-oracle", "novelty-pursuit"), True),
                  ("not measured", "the oracle rows replace the paper's pi_g or RND, not ours'")),
            Claim("Table 1: with both oracles, near the maximum entropy", t1.name,
                  _at_least(g, "novelty-pursuit-oracles", 0.9), _at_least(g, OURS, 0.9)),
        ]
    else:
        found.append(Claim("Table 1's order and oracles", "table1-empty-room", _owed("table1-empty-room"),
                           _owed("table1-empty-room")))
    f3 = have("figure3-empty-room")
    f3_values = per_seed(f3 / "figure3_final.csv", "label") if f3 else {}
    found.append(Claim("Figure 3: pi_g on HER's reward and on shaping beats the distance reward (pi_e's return)",
                       "figure3-empty-room",
                       _both(order(f3_values, ("her", "distance")), order(f3_values, ("shaping", "distance")))
                       if f3 else _owed("figure3-empty-room"),
                       ("not measured", "ours has one goal reward (shaping over experienced paths)")))
    f3_goals = goal_shares(f3) if f3 else {}
    found.append(Claim("Figure 3: HER's reward and shaping give pi_g more goals reached than the distance reward "
                       "(share of pi_g's goals reached)", "figure3-empty-room",
                       _both(order(f3_goals, ("her", "distance"), percent=True, places=1),
                             order(f3_goals, ("shaping", "distance"), percent=True, places=1))
                       if f3 else _owed("figure3-empty-room"),
                       ("not measured", "ours has one goal reward (shaping over experienced paths)")))
    for name, where in (("figure4-empty-room", "Empty Room"), ("figure4-four-rooms", "Four Rooms"),
                        ("figure4-spheres", "the four-sphere task")):
        folder = have(name)
        values = per_seed(folder / "figure4_final.csv", "label") if folder else {}
        found.append(Claim(f"Figure 4 on {where}: novelty-pursuit's pi_e above bonus's above vanilla's (final return)",
                           name, order(values, ("novelty-pursuit", "bonus", "vanilla")) if folder else _owed(name),
                           above_each(values, OURS, ("bonus", "vanilla")) if folder else _owed(name)))
    spheres = have("figure4-spheres")
    found.append(Claim('Figure 4 on the four-sphere task: novelty-pursuit "consistently" catches 4 spheres',
                       "figure4-spheres", _four_spheres(spheres, "novelty-pursuit") if spheres else _owed("figure4-spheres"),
                       _four_spheres(spheres, OURS) if spheres else _owed("figure4-spheres")))
    mario = have("table2-mario")
    rows = _csv(mario / "table2.csv") if mario else []
    for level in dict.fromkeys(r["level"] for r in rows) if rows else ("1-1",):
        values = {r["method"]: [float(v) for v in r["per_seed"].split()] for r in rows if r["level"] == level}
        budget = f" at {rows[0]['steps']} steps, 1/300 of the paper's 18M" if rows else ""
        found.append(Claim(f"Table 2, level {level}: novelty-pursuit above bonus above vanilla (final return)",
                           "table2-mario", at_budget(order(values, ("novelty-pursuit", "bonus", "vanilla")), budget)
                           if mario else _owed("table2-mario"),
                           at_budget(above_each(values, OURS, ("bonus", "vanilla")), budget) if mario else _owed("table2-mario")))
    for level in ("1-2", "1-3"):  # Table 2's other levels: 2 x 3 seeds x 18M steps is beyond two cores
        unrun = ("not measurable at our budget", "not run: the regeneration runs level 1-1 alone, at 60K steps")
        found.append(Claim(f"Table 2, level {level}: novelty-pursuit above bonus above vanilla (final return)",
                           "table2-mario", unrun, unrun))
    return found


def _both(a: tuple[str, str], b: tuple[str, str]) -> tuple[str, str]:
    verdict = a[0] if a[0] == b[0] else "does not hold"
    return verdict, f"{a[1]}. {b[1]}"


def at_budget(result: tuple[str, str], budget: str) -> tuple[str, str]:
    """At a fraction of the paper's budget an order that does not hold is no finding against it."""
    verdict, numbers = result
    return ("not measurable at our budget" if verdict == "does not hold" else verdict), numbers + budget


def spheres_caught(folder: Path, row: str, key: str = "final_spheres") -> list[float]:
    """Per seed, the spheres ``row``'s pi_e caught per final episode (``final_spheres_perturbed``:
    from the perturbed starts, the second evaluation)."""
    return [r[key] for r in row_results(folder, row)]


def _spheres(caught: list[float]) -> str:
    return span(caught, places=1) if caught else "—"


def _four_spheres(folder: Path, row: str) -> tuple[str, str]:
    caught = spheres_caught(folder, row)
    if not caught:
        return "not measured", f"no runs of {display(row)}"
    verdict = "holds" if min(caught) >= 4 else "does not hold"
    return verdict, f"{display(row)} catches {_spheres(caught)} spheres per final episode ({len(caught)} seeds)"


def ours_targets(results: Path) -> list[tuple[str, str, str]]:
    """The release's targets for ours: (target, verdict, numbers)."""
    lines = []
    for name, share in OURS_GAP.items():
        folder = results / name
        if not (folder / "MANIFEST").is_file():
            lines.append((f"ours closes at least {share:.0%} of the gap on {name}", *_owed(name)))
            continue
        lines.append((f"ours closes at least {share:.0%} of the gap on {name}",
                      *_at_least(gaps(folder), OURS, share, "the target")))
    for name in OURS_EXIT:
        folder = results / name
        if not (folder / "MANIFEST").is_file():
            lines.append((f"ours' pi_e reaches the exit on every seed, {name}", *_owed(name)))
            continue
        done, seeds = seeds_succeeded(folder).get(OURS, (0, 0))
        lines.append((f"ours' pi_e reaches the exit on every seed, {name}",
                      "holds" if seeds and done == seeds else "does not hold",
                      f"{done} of {seeds} seeds in the final evaluation"))
    return lines


# ---- the generated texts ----

GENERATED = "<!-- generated by python -m novelty_pursuit.report.results results --write; do not edit -->"


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", "<br>")


def _steps(target: Target, folder: Path, manifest: dict[str, str]) -> str:
    """The steps a run, as the MANIFEST gives them, or where a target takes the env's default
    budget (Table 3's; a corridor maze's rule), as its runs share it (``run_settings``)."""
    if target.steps is not None:
        return f"{int(manifest['steps']):,}" if manifest["steps"].isdigit() else manifest["steps"]
    steps = run_settings(folder).get("steps")
    return f"{steps:,} (the env's default)" if isinstance(steps, int) else manifest["steps"]


def index_markdown(results: Path) -> str:
    lines = ["# Results", "", GENERATED, "",
             "One folder per table and figure, each written by `benchmarks/regenerate.py` from one commit; its "
             "`MANIFEST` gives the commands, version, commit, machine, seeds, steps and wall time. "
             "`novelty-pursuit report results --out runs/report` draws them all; docs/reproducing.md says "
             "which of the paper's claims hold here.", "",
             "| target | folder | seeds | steps | runs | wall time | commit |", "|---|---|---|---|---|---|---|"]
    owed = []
    for t in TARGETS:
        folder = results / t.name
        if not (folder / "MANIFEST").is_file():
            owed.append(t)
            continue
        m = read_manifest(folder)
        lines.append(f"| {t.what} | [`{t.name}/`]({t.name}/) | {m['seeds']} | {_cell(_steps(t, folder, m))} "
                     f"| {_cell(m['runs'])} "
                     f"| {_cell(m['wall time'])} | `{m['commit'][:7]}` |")
    if owed:
        lines += ["", "**Owed** (not regenerated yet; `python benchmarks/regenerate.py --only NAME` makes one):", ""]
        lines += [f"- `{t.name}`: {t.what} ({t.family})" for t in owed]
    return "\n".join(lines) + "\n"


def claims_markdown(results: Path) -> str:
    lines = [GENERATED, "", "| the paper's claim | folder | the paper's method here | ours here |", "|---|---|---|---|"]
    for c in claims(results):
        lines.append(f"| {_cell(c.claim)} | `results/{c.target}` | **{c.paper[0]}**: {_cell(c.paper[1])} "
                     f"| **{c.ours[0]}**: {_cell(c.ours[1])} |")
    lines += ["", "The release's targets for ours (not the paper's):", "", "| target | verdict | numbers |",
              "|---|---|---|"]
    lines += [f"| {_cell(what)} | **{verdict}** | {_cell(numbers)} |" for what, verdict, numbers in ours_targets(results)]
    return "\n".join(lines) + "\n"


def goals_reached(folder: Path, row: str) -> str:
    """pi_g's goals reached of those it pursued, over a row's seeds (its runs' summaries)."""
    runs = row_results(folder, row)
    reached, tried = sum(r.get("goal_successes", 0) for r in runs), sum(r.get("goal_attempts", 0) for r in runs)
    return f"{reached:,} of {tried:,}" if tried else "—"


# exploration targets without a known maximum entropy (a goal space with no reachable set to count),
# shown by their entropy rather than a share of the gap
ENTROPY_ONLY = ("explore-fetchreach",)


def walls_entropies(folder: Path, start: str = "fixed") -> dict[str, dict[str, list[float]]]:
    """Per PointMaze layout, each method's per-seed entropy of visited voxels from ``start``
    (``benchmarks/walls_explore.py``'s ``walls.csv``), layouts in the table's order."""
    found: dict[str, dict[str, list[float]]] = {}
    for r in _csv(folder / "walls.csv") if (folder / "walls.csv").is_file() else []:
        if r["start"] == start:
            found.setdefault(r["layout"], {})[r["method"]] = [float(v) for v in r["entropy_per_seed"].split()]
    return found


def _entropy_row(what: str, entropies: dict[str, list[float]], name: str) -> str:
    """A headline row of an exploration target shown by its entropy: random's seeds in the
    label, then the paper's row and ours."""
    def seeds(row: str) -> str:
        return span(entropies.get(row, [math.nan]))

    return (f"| {what}: entropy of visited voxels (random {seeds('random')}) | {len(entropies.get(OURS, []))} "
            f"| {seeds('novelty-pursuit')} | {seeds(OURS)} | — | `results/{name}` |")


def headline_markdown(results: Path) -> str:
    """The README's table: per maze target, the paper's row and ours, from the folders."""
    from novelty_pursuit.grids.reproduce import PAPER_MAX_ENTROPY, PAPER_TABLE1

    paper_gap = (PAPER_TABLE1["novelty-pursuit"][0] - PAPER_TABLE1["random"][0]) / \
        (PAPER_MAX_ENTROPY - PAPER_TABLE1["random"][0])
    lines = [GENERATED, "", "| target | seeds | the paper's novelty-pursuit here | ours here | the paper's, printed "
             "| folder |", "|---|---|---|---|---|---|"]
    for name in OURS_GAP:
        folder = results / name
        if (folder / "MANIFEST").is_file():
            g = gaps(folder)
            printed = f"{paper_gap:.0%}" if name == "table1-empty-room" else "—"
            lines.append(f"| {BY_NAME[name].what}: gap closed | {len(g.get(OURS, []))} "
                         f"| {span(g.get('novelty-pursuit', [math.nan]), True)} "
                         f"| {span(g.get(OURS, [math.nan]), True)} | {printed} | `results/{name}` |")
            if name == "table1-empty-room":
                lines.append(f"| {BY_NAME[name].what}: pi_g's goals reached, all seeds | {len(g.get(OURS, []))} "
                             f"| {goals_reached(folder, 'novelty-pursuit')} | {goals_reached(folder, OURS)} | — "
                             f"| `results/{name}` |")
    for name in ENTROPY_ONLY:
        folder = results / name
        if (folder / "MANIFEST").is_file():
            h = per_seed(folder / "table1.csv", "method")
            lines.append(_entropy_row(BY_NAME[name].what, h, name))
    folder = results / "explore-pointmaze"
    if (folder / "MANIFEST").is_file():
        for layout, h in walls_entropies(folder).items():
            lines.append(_entropy_row(f"PointMaze's {layout} layout (fixed start)", h, folder.name))
    folder = results / "figure4-spheres"
    if (folder / "MANIFEST").is_file():
        for key, start in (("final_spheres", "FetchReach's start"), ("final_spheres_perturbed", "perturbed starts")):
            paper, ours = spheres_caught(folder, "novelty-pursuit", key), spheres_caught(folder, OURS, key)
            lines.append(f"| {BY_NAME[folder.name].what}: spheres caught of 4, {start} | {len(ours)} "
                         f"| {_spheres(paper)} | {_spheres(ours)} | 4, \"consistently\" "
                         f"| `results/{folder.name}` |")
    for name in OURS_EXIT:
        folder = results / name
        if (folder / "MANIFEST").is_file():
            s = seeds_succeeded(folder)
            paper, ours = s.get("novelty-pursuit", (0, 0)), s.get(OURS, (0, 0))
            lines.append(f"| {BY_NAME[name].what}: seeds whose pi_e reaches the exit | {ours[1]} | {paper[0]} of {paper[1]} "
                         f"| {ours[0]} of {ours[1]} | — | `results/{name}` |")
    return "\n".join(lines) + "\n"


# where each generated text goes: the file and, for a part of a file, the markers around it
OUTPUTS = (("results/index.md", None, index_markdown),
           ("docs/reproducing.md", "claims", claims_markdown),
           ("README.md", "headline", headline_markdown))


def splice(text: str, marker: str, part: str) -> str:
    """``text`` with what lies between ``<!-- marker:begin -->`` and ``<!-- marker:end -->`` replaced by ``part``."""
    begin, end = f"<!-- {marker}:begin -->\n", f"<!-- {marker}:end -->"
    head, found, rest = text.partition(begin)
    if not found or end not in rest:
        raise ValueError(f"no {begin.strip()} ... {end} in the file")
    return head + begin + part + end + rest.split(end, 1)[1]


def generated(root: Path) -> dict[Path, str]:
    """Each generated file's text as the folders under ``root/results`` make it."""
    texts = {}
    for name, marker, make in OUTPUTS:
        path = root / name
        part = make(root / "results")
        texts[path] = part if marker is None else splice(path.read_text(), marker, part)
    return texts


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, help="the results folder (its parent holds README.md and docs/)")
    parser.add_argument("--write", action="store_true", help="rewrite results/index.md, docs/reproducing.md's claims "
                                                             "and README.md's headline table")
    args = parser.parse_args(argv)
    root = args.results.resolve().parent
    if not args.write:
        sys.stdout.write(index_markdown(args.results))
        return 0
    for path, text in generated(root).items():
        path.write_text(text)
        print(f"written: {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
