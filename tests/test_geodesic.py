"""The geodesic field's two solvers (compiled bucket-queue Dijkstra and scipy) agree."""

import numpy as np
import pytest

import abc_env
from abc_env.agents.field_kernel import compiled_fields
from abc_env.agents.geodesic import GeodesicField
from abc_env.random_scenarios import random_scenario

needs_numba = pytest.mark.skipif(compiled_fields is None, reason="numba not installed")


@needs_numba
@pytest.mark.parametrize("neighbours", [16, 32])
def test_compiled_and_scipy_fields_are_identical(neighbours):
    scenario = random_scenario(12, 6, 3, width=400, height=300)
    compiled = GeodesicField(scenario, spacing=3.0, neighbours=neighbours, solver="compiled")
    reference = GeodesicField(scenario, spacing=3.0, neighbours=neighbours, solver="scipy")
    assert compiled.solver == "compiled" and reference.solver == "scipy"
    np.testing.assert_array_equal(compiled.residual_grids, reference.residual_grids)


@needs_numba
def test_compiled_field_handles_a_walled_off_goal():
    # Four walls close a box around robot 0's goal: the outside cannot reach it and
    # gets the finite "far" length in both solvers.
    walls = (
        [[100.0, 100.0], [220.0, 100.0], [220.0, 110.0], [100.0, 110.0]],
        [[100.0, 210.0], [220.0, 210.0], [220.0, 220.0], [100.0, 220.0]],
        [[100.0, 110.0], [110.0, 110.0], [110.0, 210.0], [100.0, 210.0]],
        [[210.0, 110.0], [220.0, 110.0], [220.0, 210.0], [210.0, 210.0]],
    )
    scenario = abc_env.Scenario(
        width=320.0, height=320.0, starts=[[160.0, 160.0], [40.0, 40.0]],
        goals=[[160.0, 170.0], [280.0, 300.0]], obstacles=walls, name="walled",
    )  # fmt: skip
    compiled = GeodesicField(scenario, spacing=4.0, solver="compiled")
    reference = GeodesicField(scenario, spacing=4.0, solver="scipy")
    np.testing.assert_array_equal(compiled.residual_grids, reference.residual_grids)
    assert np.isfinite(compiled.residual_grids).all()
    assert compiled.distance(np.array([[20.0, 20.0]]), 0)[0] > 1000.0  # walled off: far


def test_solver_is_validated():
    scenario = abc_env.load_scenario("paper_o2")
    with pytest.raises(ValueError, match="solver"):
        GeodesicField(scenario, solver="fast")


_CACHE_PROBE = """
import abc_env
from abc_env.agents.field_kernel import compiled_fields
from abc_env.agents.geodesic import GeodesicField
GeodesicField(abc_env.load_scenario("paper_o2"), spacing=8.0, solver="compiled")
print(sum(compiled_fields.stats.cache_hits.values()),
      sum(compiled_fields.stats.cache_misses.values()))
"""


@needs_numba
def test_compiled_solver_is_loaded_from_numba_s_disk_cache_in_a_new_process():
    # The first release's kernel was a closure over another dispatcher, which numba
    # cannot key in its disk cache: every process recompiled it (~2 s). The second of
    # two fresh processes must load it from the cache.
    import subprocess
    import sys

    runs = [
        subprocess.run([sys.executable, "-c", _CACHE_PROBE], capture_output=True, text=True,
                       check=True).stdout.split()
        for _ in range(2)
    ]  # fmt: skip
    hits, misses = map(int, runs[1])
    assert (hits, misses) == (1, 0), runs
