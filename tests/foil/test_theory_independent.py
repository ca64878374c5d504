"""swimopt.foil.theory (the references of the unsteady tests) against independent evaluations.

* Theodorsen's function ``C(k) = H1(k)/(H1(k) + i H0(k))`` (Hankel functions of the second kind)
  written here from ``scipy.special.hankel2`` and, separately, from ``H_n = J_n - i Y_n``; and the
  classical tabulated values (Theodorsen 1935; e.g. Bisplinghoff, Ashley & Halfman, Table 5-1).
* Wagner's function by a second integral representation (the cosine transform of ``G = Im C``,
  ``Phi(s) = 1 + (2/pi) int_0^inf G(k)/k cos(k s) dk``, where ``theory.wagner`` uses the sine
  transform of ``F = Re C``), and R. T. Jones' exponential approximation
  ``1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}``, quoted as accurate to about 1%: its
  algebraic-versus-exponential tail makes the largest difference (0.0096) near s = 80.
"""

from __future__ import annotations

import numpy as np
import pytest
from scipy import integrate, special

from swimopt.foil.theory import jones_wagner, theodorsen, wagner


def theodorsen_hankel(k):
    h1, h0 = special.hankel2(1, k), special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def theodorsen_bessel(k):
    h1 = special.jv(1, k) - 1j * special.yv(1, k)
    h0 = special.jv(0, k) - 1j * special.yv(0, k)
    return h1 / (h1 + 1j * h0)


def wagner_cosine(s):
    """``1 + (2/pi) int G(k)/k cos(k s) dk``: near k = 0 by adaptive quadrature, the tail by
    QUADPACK's Fourier routine."""

    def g(k):
        return theodorsen_bessel(k).imag / k

    head, _ = integrate.quad(lambda k: g(k) * np.cos(k * s), 0.0, 1.0, limit=400)
    tail, _ = integrate.quad(g, 1.0, np.inf, weight="cos", wvar=s, limlst=200)
    return 1.0 + 2.0 / np.pi * (head + tail)


def jones(s):
    return 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def test_theodorsen_against_hankel_and_bessel():
    k = np.array([0.01, 0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0])
    got = theodorsen(k)
    assert np.max(np.abs(got - theodorsen_hankel(k))) < 1e-13
    assert np.max(np.abs(got - theodorsen_bessel(k))) < 1e-12
    # the limits: quasi-steady C -> 1 as k -> 0, C -> 1/2 as k -> infinity
    assert abs(theodorsen(1e-6) - 1) < 1e-4
    assert abs(theodorsen(1e4) - 0.5) < 1e-4


@pytest.mark.parametrize(
    ("k", "F", "G"),
    [(0.1, 0.8319, -0.1723), (0.5, 0.5979, -0.1507), (1.0, 0.5394, -0.1003)],
)
def test_theodorsen_tabulated(k, F, G):
    C = complex(theodorsen(k))
    assert C.real == pytest.approx(F, abs=6e-5)
    assert C.imag == pytest.approx(G, abs=6e-5)


def test_wagner_against_cosine_representation():
    s = np.array([0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0])
    ref = np.array([wagner_cosine(si) for si in s])
    assert np.max(np.abs(wagner(s) - ref)) < 1e-7
    assert wagner(1e-6) == pytest.approx(0.5, abs=1e-3)


def test_wagner_against_jones():
    """R. T. Jones' approximation to its known accuracy: 1% everywhere, 0.7% up to 20 half
    chords; it is also what ``theory.jones_wagner`` evaluates."""
    s = np.concatenate([np.linspace(0.05, 20.0, 40), np.linspace(25.0, 200.0, 36)])
    d = np.abs(wagner(s) - jones(s))
    assert np.max(d) < 0.01
    assert np.max(d[s <= 20]) < 0.007
    assert np.max(np.abs(jones_wagner(s) - jones(s))) < 1e-15
