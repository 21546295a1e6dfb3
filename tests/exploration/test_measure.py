import math

import numpy as np
import pytest

from novelty_pursuit.measure import max_entropy, true_boundary, visit_entropy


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
