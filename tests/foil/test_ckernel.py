"""The compiled Gaussian-core vortex sum (swimopt/foil/_ckernel.py) against independent sums.

References: the closed-form velocity of a point vortex (far from the cores), the Lamb-Oseen
kernel evaluated pair by pair in Python, and the numpy path of ``direct_velocity``."""

from __future__ import annotations

import cmath
import math

import numpy as np
import pytest

from swimopt.foil import _ckernel, wake

pytestmark = pytest.mark.skipif(_ckernel.vortex_kernel() is None, reason="no C compiler")


def _pairwise(targets, sources, gamma, delta):
    """The Lamb-Oseen sum written pair by pair (Python floats), the self term skipped."""
    out = []
    for t in targets:
        v = 0j
        for s, g in zip(sources, gamma, strict=True):
            d = t - s
            r2 = abs(d) ** 2
            if r2 > 0:
                v += 1j * g * d * (1 - math.exp(-r2 / delta**2)) / (2 * math.pi * r2)
        out.append(v)
    return np.array(out)


def _cloud(n, seed):
    rng = np.random.default_rng(seed)
    z = rng.normal(size=n) * 0.05 + 1j * rng.normal(size=n) * 0.02
    return z, rng.normal(size=n) * 1e-3


def test_kernel_matches_pairwise_sum_with_cores_and_self_terms():
    z, g = _cloud(61, 1)  # not a multiple of the 4 SIMD lanes: the tail too
    delta = 0.02  # many pairs inside the cores and beyond the 6-delta cutoff alike
    ref = _pairwise(z, z, g, delta)
    got = _ckernel.kernel_velocity(_ckernel.vortex_kernel(), z, z, g, delta, 6.0)
    assert np.max(np.abs(got - ref)) <= 1e-13 * np.max(np.abs(ref))


def test_kernel_far_field_is_the_point_vortex():
    # one vortex of circulation 0.3 m^2/s at 1+2i, targets 50 core radii away: u - i v =
    # Gamma / (2 pi i (z - z0)) (closed form)
    z0, gam, delta = 1 + 2j, 0.3, 0.01
    t = z0 + 0.5 * np.exp(1j * np.linspace(0, 2 * np.pi, 7, endpoint=False))
    got = _ckernel.kernel_velocity(_ckernel.vortex_kernel(), t, np.array([z0]), np.array([gam]),
                                   delta, 6.0)  # fmt: skip
    ref = np.array([(gam / (2j * math.pi * (x - z0))).conjugate() for x in t])
    assert np.allclose(got, ref, rtol=1e-14, atol=0)
    assert abs(got[0]) == pytest.approx(gam / (2 * math.pi * 0.5), rel=1e-14)


def test_direct_velocity_same_with_and_without_the_kernel(monkeypatch):
    z, g = _cloud(700, 2)
    t = z[:90] + 0.001 * cmath.exp(0.3j)
    compiled = wake.direct_velocity(t, z, g, 0.018)
    single = wake.point_velocity(complex(t[5]), z, g, 0.018)
    monkeypatch.setenv("SWIMOPT_FOIL_KERNEL", "numpy")
    _ckernel.vortex_kernel.cache_clear()
    try:
        assert _ckernel.vortex_kernel() is None
        plain = wake.direct_velocity(t, z, g, 0.018)
        single_plain = wake.point_velocity(complex(t[5]), z, g, 0.018)
    finally:
        monkeypatch.delenv("SWIMOPT_FOIL_KERNEL")
        _ckernel.vortex_kernel.cache_clear()
    scale = np.max(np.abs(plain))
    assert np.max(np.abs(compiled - plain)) <= 1e-13 * scale
    assert abs(single - single_plain) <= 1e-13 * scale
