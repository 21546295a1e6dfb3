"""docs/methods.md, generated from the one source of the paper's settings (``paper.py``) and the
named rows (``variants.py``): ``python -m novelty_pursuit.report.methods > docs/methods.md``; a
test fails when the page is stale."""

from __future__ import annotations

from novelty_pursuit.paper import FAMILIES, FAMILY_NAMES, FINDINGS, OURS, OURS_MARK, PAPER, PAPER_ROWS, READINGS
from novelty_pursuit.variants import NAMED_VARIANTS, OURS_VARIANTS, variant_note


def methods_markdown() -> str:
    """docs/methods.md: every setting of the paper's rows with its citation, and ours' deviations."""

    def shown(value) -> str:
        return f"`{value}`"

    lines = ["# Methods: the paper's settings and ours", "",
             "Generated from `src/novelty_pursuit/paper.py` by",
             "`python -m novelty_pursuit.report.methods > docs/methods.md`;",
             "a test fails when this page is stale.", "",
             "The rows named after the paper's methods (" + ", ".join(f"`{r}`" for r in PAPER_ROWS) + ") run the",
             "settings below, which are the configs' defaults: `--method novelty-pursuit` and",
             "`method=\"novelty-pursuit\"` run the paper's method. Our best settings are the row",
             f"`{OURS}`, marked \"(ours)\" wherever a table, CSV, legend or report prints it; its deviations",
             "are the column *ours*, one line each.", ""]
    for family in FAMILIES:
        lines += [f"## {FAMILY_NAMES[family]}", "", "| setting | the paper | source | ours | why ours |",
                  "|---|---|---|---|---|"]
        for s in PAPER[family]:
            ours = (shown(s.ours), s.why) if s.deviates else ("same", "")
            lines.append(f"| `{s.key}` | {shown(s.paper)} | {s.cite} | {ours[0]} | {ours[1]} |")
        lines.append("")
    lines += ["## Where the paper is silent or reads two ways", "",
              "| question | the paper's rows | the other reading |", "|---|---|---|"]
    lines += [f"| {q} | {ours} | {other} |" for q, ours, other in READINGS]
    lines += ["", "## Where the paper's settings fail here", ""]
    lines += [f"- {finding}" for finding in FINDINGS]
    lines += ["", "## The named rows", "",
              "Each is a method and settings; rows of ours are marked \"(ours)\" in every table.", "",
              "| row | method | what it changes |", "|---|---|---|"]
    for label, (method, _) in NAMED_VARIANTS.items():
        mark = OURS_MARK if label in OURS_VARIANTS else ""
        lines.append(f"| `{label}`{mark} | `{method}` | {variant_note(label)} |")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    print(methods_markdown(), end="")
