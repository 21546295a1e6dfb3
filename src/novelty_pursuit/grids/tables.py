"""Tables of finished runs: rows as CSV, and the final-return table of Figures 3 and 4 and
Table 2, each label at its better evaluation mode (sampled or greedy, named)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from novelty_pursuit.run.measure import bootstrap_interval
from novelty_pursuit.variants import display, footnote_lines, row_note

from novelty_pursuit.run.run_dir import write_atomically


def write_rows_csv(rows: list[dict], path: Path) -> None:
    """Table rows (dicts with the same keys) as CSV: a header, floats as they are (their
    shortest exact form, so that a reader such as ``report`` rounds them once, not twice)."""
    fields = list(rows[0])
    lines = [",".join(fields)] + [",".join(csv_cell(r[f]) for f in fields) for r in rows]
    write_atomically(path, "\n".join(lines) + "\n")


def csv_cell(value) -> str:
    """A CSV cell: a text with a comma or quote (a row's note) quoted as csv reads it back."""
    text = repr(float(value)) if isinstance(value, float) else str(value)
    return '"' + text.replace('"', '""') + '"' if any(c in text for c in ',"\n') else text


def write_final_returns(summaries: dict, path: Path, family: str | None = None) -> list[dict]:
    """``final_return_rows`` written to ``path`` as CSV; ``family`` (``paper.FAMILIES``): each
    row's label as printed and its deviations from the paper's settings there."""
    rows = final_return_rows(summaries, family)
    write_rows_csv(rows, path)
    return rows


def better_mode(runs: list[dict]) -> str | None:
    """The evaluation mode (sampled, greedy) whose final return is higher on average over a
    label's runs, where every run has both; else None (one mode: the run's own)."""
    from novelty_pursuit.run.measure import EVAL_MODES

    modes = [m for m in EVAL_MODES if all(f"final_return_{m}" in s for s in runs)]
    if len(modes) < 2:
        return None
    return max(modes, key=lambda m: np.mean([s[f"final_return_{m}"] for s in runs]))


def final_return_rows(summaries: dict, family: str | None = None) -> list[dict]:
    """Per label: final evaluation return mean ± std over seeds, at the label's better
    evaluation mode where it has two (``evaluation`` names it; both means are kept), and the
    fraction of seeds whose reported policy succeeded, as its env defines success (a maze's
    exit, Mario's flag, a goal), in an evaluation (ever, and at the end)."""
    rows = []
    for label in dict.fromkeys(k[0] for k in sorted(summaries, key=lambda k: (k[0], k[1]))):
        runs = [s for k, s in summaries.items() if k[0] == label]
        mode = better_mode(runs)
        suffix = f"_{mode}" if mode else ""
        finals = np.array([s[f"final_return{suffix}"] for s in runs])
        low, high = bootstrap_interval(finals)
        rows.append({"label": label, "row": display(label), "seeds": len(runs), "evaluation": mode or "own",
                     "final_return_mean": float(finals.mean()),
                     "final_return_std": float(finals.std()),
                     "final_return_ci_low": low, "final_return_ci_high": high,
                     "final_episodes": int(min(s.get("final_episodes", 0) for s in runs)),
                     "seeds_succeeded": float(np.mean([s["ever_succeeded"] for s in runs])),
                     "seeds_succeeded_at_end": float(np.mean([s[f"final_success_rate{suffix}"] > 0 for s in runs]))})
        if mode:
            for m in ("sampled", "greedy"):
                rows[-1][f"final_return_{m}_mean"] = float(np.mean([s[f"final_return_{m}"] for s in runs]))
        if all("final_spheres" in s for s in runs):  # the four-sphere task: spheres caught per final episode
            spheres = np.array([s["final_spheres"] for s in runs])
            rows[-1].update(final_spheres_mean=float(spheres.mean()), final_spheres_std=float(spheres.std()))
            if all("final_return_perturbed" in s for s in runs):  # and from perturbed starts
                perturbed = np.array([s["final_return_perturbed"] for s in runs])
                caught = np.array([s["final_spheres_perturbed"] for s in runs])
                rows[-1].update(perturbed_return_mean=float(perturbed.mean()), perturbed_return_std=float(perturbed.std()),
                                perturbed_spheres_mean=float(caught.mean()), perturbed_spheres_std=float(caught.std()),
                                start_jitter=float(runs[0]["start_jitter"]))
        finals_text = " ".join(f"{v:+.3f}" for v in finals)
        rows[-1].update(per_seed=finals_text, note=row_note(label, family) if family else "")
    return rows


def row_notes(rows: list[dict]) -> list[str]:
    """A table's footnotes: one line per row that does not run the paper's settings."""
    return footnote_lines((r.get("row") or display(r["label"]), r.get("note")) for r in rows)


def format_final_returns(rows: list[dict]) -> str:
    if all("final_spheres_mean" in r for r in rows):
        return _format_sphere_returns(rows)
    def other(r: dict) -> str:
        if "final_return_sampled_mean" not in r:
            return "—"
        mode = "greedy" if r["evaluation"] == "sampled" else "sampled"
        return f"{r[f'final_return_{mode}_mean']:+.3f} ({mode})"

    lines = ["| run | evaluation | seeds | final return, mean ± std over seeds | 95% CI over seeds | the other mode "
             "| seeds that succeeded | succeeded at the end |", "|---|---|---|---|---|---|---|---|"]
    lines += [f"| {r.get('row') or display(r['label'])} | {r.get('evaluation', 'own')} | {r['seeds']} | "
              f"{r['final_return_mean']:+.3f} ± {r['final_return_std']:.3f} | "
              f"{r['final_return_ci_low']:+.3f} to {r['final_return_ci_high']:+.3f} | {other(r)} | "
              f"{r['seeds_succeeded']:.0%} | {r['seeds_succeeded_at_end']:.0%} |" for r in rows]
    lines.append(f"final evaluation: {rows[0]['final_episodes']} episodes per seed, each policy shown at its better "
                 "mode (sampled from pi, or greedy), the other mode's mean beside it; CI: percentile bootstrap of the "
                 "mean over seeds")
    return "\n".join(lines + row_notes(rows))


def _format_sphere_returns(rows: list[dict]) -> str:
    def perturbed(r: dict) -> str:
        if "perturbed_return_mean" not in r:
            return "— | —"
        return (f"{r['perturbed_return_mean']:+.3f} ± {r['perturbed_return_std']:.3f} | "
                f"{r['perturbed_spheres_mean']:.2f} ± {r['perturbed_spheres_std']:.2f}")

    lines = ["| method | seeds | final return, mean ± std over seeds | 95% CI over seeds | spheres caught per "
             "episode, mean ± std over seeds | from perturbed starts: final return | spheres |",
             "|---|---|---|---|---|---|---|"]
    lines += [f"| {r.get('row') or display(r['label'])} | {r['seeds']} | {r['final_return_mean']:+.3f} ± {r['final_return_std']:.3f} | "
              f"{r['final_return_ci_low']:+.3f} to {r['final_return_ci_high']:+.3f} | "
              f"{r['final_spheres_mean']:.2f} ± {r['final_spheres_std']:.2f} | {perturbed(r)} |" for r in rows]
    jitter = next((r["start_jitter"] for r in rows if "start_jitter" in r), None)
    lines.append(f"final evaluation: {rows[0]['final_episodes']} deterministic episodes of pi_e per seed from "
                 "FetchReach's start (the paper's kind: one trajectory repeated)"
                 + (f", and as many from starts with the gripper moved by a seeded offset in ±{jitter:.2f} m per axis"
                    if jitter is not None else ""))
    return "\n".join(lines + row_notes(rows))
