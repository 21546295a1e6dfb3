import math

import numpy as np
import pytest

from novelty_pursuit.run.measure import max_entropy, true_boundary, visit_entropy


def test_entropy_of_known_distributions():
    assert visit_entropy(np.ones(289)) == pytest.approx(math.log(289))
    assert max_entropy(289) == pytest.approx(5.666, abs=5e-4)
    assert visit_entropy(np.array([[7, 0], [0, 0]])) == 0.0
    assert visit_entropy(np.array([1, 1, 2])) == pytest.approx(-(2 * 0.25 * math.log(0.25) + 0.5 * math.log(0.5)))
    assert visit_entropy(np.array([3, 3, 0, 0])) == pytest.approx(math.log(2))
    assert visit_entropy(np.zeros(4)) == 0.0


def test_true_boundary_is_the_least_visited_tenth_of_reachable_cells():
    counts = np.arange(1, 21).reshape(4, 5)
    reachable = np.ones_like(counts, bool)
    reachable[0, 0] = False  # a wall with count 1 is not part of the boundary
    mask = true_boundary(counts, reachable)
    assert sorted(counts[mask]) == [2, 3]  # 10% of 19 cells, rounded: 2


def test_boundary_agreement_of_a_perfect_and_of_an_inverted_queue():
    from novelty_pursuit.run.measure import boundary_agreement

    counts = np.arange(1, 101).reshape(10, 10)  # cell (x, y) visited 10 y + x + 1 times
    reachable = np.ones_like(counts, bool)
    ys, xs = np.divmod(np.arange(100), 10)
    cells = np.stack([xs, ys], axis=1)
    by_rarity = cells[np.argsort(counts.ravel())]
    novelty = 1.0 / counts  # a count-like estimate
    good = boundary_agreement(counts, reachable, by_rarity[:30], -np.arange(30.0), novelty)
    assert good["boundary_size"] == 10 and good["top_k_in_boundary"] == 1.0
    assert good["queued_in_most_visited"] == 0 and good["rank_correlation"] == pytest.approx(-1.0)
    bad = boundary_agreement(counts, reachable, by_rarity[::-1][:30], -np.arange(30.0), counts.astype(float))
    assert bad["top_k_in_boundary"] == 0.0 and bad["queued_in_most_visited"] == 10
    assert bad["rank_correlation"] == pytest.approx(1.0)


def test_reproduce_fig7_reports_the_boundary_numbers_of_every_seed(tmp_path, corridor):
    from novelty_pursuit.grids.reproduce import reproduce_table1

    numbers = reproduce_table1(tmp_path / "f7", seeds=2, steps=800, workers=1, env=corridor, methods=("random",),
                               progress=False, figure7_only=True)
    assert numbers["seeds"] == 2 and -1.0 <= numbers["rank_correlation"] <= 1.0
    rows = (tmp_path / "f7" / "figure7.csv").read_text().splitlines()
    assert rows[0].startswith("seed,boundary_size") and len(rows) == 3
    assert (tmp_path / "f7" / "figure7.png").stat().st_size > 1000
