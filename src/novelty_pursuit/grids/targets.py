"""The reproduce targets, each declared once: the command line's ``reproduce`` subcommands,
their defaults and their rows come from here (``cli/parser.py``); the runs, tables and
figures are ``reproduce.py``'s and ``table2.py``'s."""

from __future__ import annotations

from dataclasses import dataclass

from novelty_pursuit.registry import SPHERES
from novelty_pursuit.variants import FIG4_CHOICES, FIG4_ROWS, SPHERE_FIG4_ROWS, TABLE1_CHOICES, TABLE1_ROWS

REUSED = "Finished runs in --out are reused."


@dataclass(frozen=True)
class Target:
    name: str
    help: str
    description: str
    seeds_help: str  # what a seed is a seed of, and the default
    steps_help: str
    seeds: int = 5
    steps: int | None = None  # None: each env's default budget (Table 3)
    env_help: str | None = "environment (default: empty-room, as the paper)"  # None: no --env (its levels)
    rows: tuple[str, ...] = ()  # what --methods may name (named variants included); (): no --methods
    default_rows: tuple[str, ...] | None = None  # None: every row
    sphere_rows: tuple[str, ...] | None = None  # the default rows on the four-sphere task, where they differ
    rows_help: str = ""
    acer: bool = True  # ACER's options set every run's learner
    device: bool = False  # --device sets every run's torch device

    def default_rows_on(self, env: str | None) -> tuple[str, ...]:
        """The rows run where ``--methods`` is not given."""
        if self.sphere_rows is not None and env == SPHERES:
            return self.sphere_rows
        return self.default_rows or self.rows


TARGETS = (
    Target("table1", "Table 1 (entropy of visited states) and Figure 7",
           "Run the six exploration variants for several seeds in parallel processes, print Table 1 beside the "
           f"paper's numbers and write table1.csv, table1.md and figure7.png. {REUSED}",
           "seeds per variant (default: 5, as the paper)", "steps per run (default: Table 3's, 200K)",
           rows=TABLE1_CHOICES, default_rows=TABLE1_ROWS,
           rows_help="comma-separated rows to run: the six variants of Section 5.1, ours (novelty-pursuit-plus), "
                     "the named variant bonus-achieved-goal and novelty-pursuit-min-density (MEGA's goal "
                     "selection, not the paper's) (default: these nine) and, on a goal env, novelty-pursuit-her (pi_g on HER's reward "
                     "alone, without the default's shaping over experienced paths)"),
    Target("fig7", "Figure 7: the queue against the true exploration boundary, from random data",
           "Run the random policy with RND and the queue alongside for several seeds, draw Figure 7 and report how "
           "well the queue matches the true boundary (A.2): the share of the queue's k most novel cells inside it, "
           "queued cells among the 10%% most visited, and the rank correlation of RND error and visit count. "
           + REUSED, "seeds (default: 5)", "random steps per run (default: 100000)", steps=100_000, acer=False),
    Target("fig3", "Figure 3: HER, shaping, distance and sparse goal rewards (pi_e's curves)",
           "Train novelty-pursuit on Empty Room with each goal reward for several seeds in parallel and plot pi_e's "
           f"evaluation return (mean ± std over seeds). {REUSED}",
           "seeds per curve (default: 5)", "steps per run (default: Table 3's)",
           env_help="empty-room (default), four-rooms or maze:PATH"),
    Target("fig4", "Figure 4: vanilla vs bonus vs novelty-pursuit on a maze",
           "Train vanilla, bonus and novelty-pursuit with the same budget for several seeds in parallel, plot their "
           f"evaluation returns and write the final returns as CSV. {REUSED}",
           "seeds per curve (default: 5)", "steps per run (default: Table 3's)",
           env_help="empty-room (default), four-rooms, maze:PATH, fetch-reach-spheres or minigrid:ID",
           rows=FIG4_CHOICES, default_rows=FIG4_ROWS, sphere_rows=SPHERE_FIG4_ROWS, device=True,
           rows_help="comma-separated rows to train: vanilla, bonus, novelty-pursuit and the named variant "
                     "bonus-achieved-goal (default: these four; on fetch-reach-spheres also novelty-pursuit-eq3, "
                     "pi_g on A.5's Eq. 3, and novelty-pursuit-pi-e-leads, pi_e leading pi_g's episodes, "
                     "ours), novelty-pursuit-min-density "
                     "(MEGA's goal selection, not the paper's) and, on fetch-reach-spheres, vanilla-paper-ddpg, "
                     "bonus-paper-ddpg and novelty-pursuit-paper-ddpg (A.5's DDPG as pi_e's learner)"),
    Target("table2", "Table 2 and Figure 5: vanilla vs bonus vs novelty-pursuit on SuperMarioBros",
           "Train vanilla, bonus and novelty-pursuit (pi_e reported) on SuperMarioBros levels with Table 3's Mario "
           "settings and one budget, print Table 2 beside the paper's and write table2.csv, table2.md and "
           f"figure5-LEVEL.png. {REUSED}",
           "seeds per method (default: 3, as the paper)",
           "steps per run (default: 60000 on this 2-core machine; the paper's is 18M)", seeds=3, env_help=None,
           rows=FIG4_ROWS, default_rows=("vanilla", "bonus", "novelty-pursuit"), acer=False, device=True,
           rows_help="comma-separated rows to train (default: the paper's three; ours, novelty-pursuit-plus, "
                     "is a fourth)"),
)
