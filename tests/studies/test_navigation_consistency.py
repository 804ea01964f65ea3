"""Monte-Carlo consistency of the navigation filter (docs/navigation.md §8): 50 seeds of the sensors along one
40-s spiral, the average NEES and NIS at each sampled time after 10 s against their 95 % chi-square bounds.

The heading's NEES (n_x = 1) and the NIS of the AHRS, the DVL and the acoustic fix lie within the two-sided bounds
at >= 90 % of the times. The position's NEES (n_x = 3) and the depth's NIS lie below the upper bound at >= 90 %
of the times (the position filter is not optimistic); they also lie below the lower one: it is conservative, as
docs/navigation.md §8 reports."""
from functools import lru_cache

import pytest

from qauv.studies.sensing.consistency import monte_carlo


@lru_cache(maxsize=1)
def shares():
    return monte_carlo(range(50), 40.0)


@pytest.mark.slow
@pytest.mark.parametrize("quantity", ["heading", "ahrs", "dvl", "usbl"])
def test_within_the_two_sided_bounds(quantity):
    share = shares()[quantity]
    assert share.inside >= 0.9, f"{quantity}: {share}"


@pytest.mark.slow
@pytest.mark.parametrize("quantity", ["position", "depth"])
def test_the_position_filter_is_never_optimistic(quantity):
    share = shares()[quantity]
    assert share.above <= 0.1, f"{quantity}: {share}"
