"""The scalar twins of numpy operations, and the probe that says whether they hold here."""

from __future__ import annotations

import numpy as np
import pytest

from abc_env.agents.objective import exact_kernels

pytestmark = pytest.mark.skipif(
    exact_kernels._numba is None, reason="the twins are compiled (numba, the fast extra)"
)


@pytest.mark.skipif(not exact_kernels.numpy_matches_the_twins(), reason="numpy differs here")
def test_the_twins_give_numpy_s_values_beyond_the_probe_s():
    rng = np.random.default_rng(2026)
    z = rng.normal(size=(2, 20000)) * 10.0 ** rng.uniform(-300, 300, size=(2, 20000))
    z[:, :6] = [[0.0, -0.0, 3.0, 0.0, 1e-320, 5e-324], [0.0, 2.0, -0.0, -7.0, 1e-310, 1.0]]
    a, b = z[0] + 1j * z[1], z[1][::-1] - 1j * z[0]
    angles = np.concatenate([rng.uniform(-1e4, 1e4, 20000), [0.0, np.pi, -np.pi / 2, 1e22]])
    got = exact_kernels._twins(a.real.copy(), a.imag.copy(), b.real.copy(), b.imag.copy(),
                               angles[: len(a)], np.empty((5, len(a))))  # fmt: skip
    with np.errstate(over="ignore", invalid="ignore"):
        product = a * b
    np.testing.assert_array_equal(got[0], np.abs(a))
    np.testing.assert_array_equal(got[1], product.real)
    np.testing.assert_array_equal(got[2], product.imag)
    np.testing.assert_array_equal(got[3], np.cos(angles[: len(a)]))
    np.testing.assert_array_equal(got[4], np.sin(angles[: len(a)]))


def test_the_probe_refuses_twins_that_differ(monkeypatch):
    twins = exact_kernels._twins

    def off_by_an_ulp(*arguments):
        out = twins(*arguments)
        out[3, 7] = np.nextafter(out[3, 7], np.inf)  # one cosine, one ulp off
        return out

    monkeypatch.setattr(exact_kernels, "_MATCHES", None)
    monkeypatch.setattr(exact_kernels, "_twins", off_by_an_ulp)
    assert exact_kernels.numpy_matches_the_twins() is False
