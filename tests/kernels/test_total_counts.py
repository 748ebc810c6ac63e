"""The total-viewshed count kernel against summed viewsheds, also run without the JIT.

Rows longer than 255 observers (counters must not wrap), short rows joined
into one run and long rows on their own, one-way and two-way sight lines;
the horizon-bound sweep on the same grids (runs of 256 observers and a
shorter last one).
"""

import numpy as np
import pytest

from terrainnav.coverage import cell_counts
from terrainnav.terrain import Terrain
from terrainnav.visibility import VisibilityModel, viewshed


def _summed_viewsheds(t, m):
    h = np.where(t.valid, t.elevation, np.nan)
    out = np.zeros(t.shape, dtype=np.int64)
    for r, c in zip(*np.nonzero(t.valid)):
        out[r, c] = viewshed(h, r, c, cell_size=t.cell_size, **m.build_kwargs()).sum()
    return out


@pytest.mark.parametrize("shape, model", [
    ((4, 300), VisibilityModel("los", observer_height=2.0, max_range=3.0)),
    ((4, 300), VisibilityModel("los", observer_height=2.0, target_height=2.0, max_range=3.0)),
    ((7, 30), VisibilityModel("los", observer_height=5.0, target_height=1.0)),
    ((7, 30), VisibilityModel("los", observer_height=5.0, target_height=5.0)),
])
@pytest.mark.parametrize("method", ["offsets", "bounds"])
def test_counts_equal_summed_viewsheds(shape, model, method):
    rng = np.random.default_rng(sum(shape))
    z = rng.normal(size=shape).cumsum(axis=1) + rng.integers(0, 3, size=shape)
    z[1, 5] = np.nan
    t = Terrain.from_array(z)
    assert np.array_equal(cell_counts(t, model, method=method), _summed_viewsheds(t, model))
