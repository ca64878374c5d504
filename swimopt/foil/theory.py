"""Closed-form and semi-analytic references for validating the panel method.

None of these uses the panel method: they are thin-airfoil theory (Wagner, Theodorsen, Garrick),
potential flow past ellipses, and the spectral solution of the added-mass problem in the plane of
the conformal map (exact to round-off for the Joukowski and Karman-Trefftz foils).
"""

from __future__ import annotations

import numpy as np
from scipy import integrate, special

from .geometry import ConformalMap

__all__ = [
    "conformal_added_mass",
    "ellipse_added_mass",
    "garrick_heave_thrust",
    "jones_wagner",
    "theodorsen",
    "theodorsen_heave_lift",
    "theodorsen_pitch_lift",
    "wagner",
]


def theodorsen(k: float | np.ndarray) -> np.ndarray:
    """Theodorsen's function ``C(k) = H1(k)/(H1(k) + i H0(k))`` (Hankel functions of the 2nd kind).

    ``k = omega b/U`` is the reduced frequency on the half chord ``b``.
    """
    k = np.asarray(k, dtype=float)
    h1 = special.hankel2(1, k)
    h0 = special.hankel2(0, k)
    return h1 / (h1 + 1j * h0)


def jones_wagner(s: float | np.ndarray) -> np.ndarray:
    """R. T. Jones' approximation ``1 - 0.165 e^{-0.0455 s} - 0.335 e^{-0.3 s}`` of Wagner's."""
    s = np.asarray(s, dtype=float)
    return 1 - 0.165 * np.exp(-0.0455 * s) - 0.335 * np.exp(-0.3 * s)


def wagner(s: float | np.ndarray) -> np.ndarray:
    """Wagner's function: lift growth after an impulsive start, ``s`` in half chords travelled.

    From Theodorsen's function by the Fourier integral
    ``Phi(s) = 1/2 + (2/pi) int_0^inf (F(k) - 1/2)/k sin(k s) dk``
    (``C = F + i G``; the step response of the circulatory lift; ``Phi(0) = 1/2``), computed with
    QUADPACK's Fourier-integral routine. Accurate to about 1e-6.
    """
    s_arr = np.atleast_1d(np.asarray(s, dtype=float))
    out = np.empty_like(s_arr)

    def g(k: float) -> float:
        return (theodorsen(k).real - 0.5) / k

    for i, si in enumerate(s_arr):  # a handful of reference points; not inner work
        if si <= 0:
            out[i] = 0.5 if si == 0 else 0.0
            continue
        # split at k = 1: ordinary quadrature near the (integrable) 1/k singularity of the
        # integrand's limit, Fourier quadrature (QAWF) on the tail
        head, _ = integrate.quad(lambda k, s_=si: g(k) * np.sin(k * s_), 0.0, 1.0, limit=400)
        tail, _ = integrate.quad(g, 1.0, np.inf, weight="sin", wvar=si, limlst=200)
        out[i] = 0.5 + 2 / np.pi * (head + tail)
    return out if np.ndim(s) else out[0]


def theodorsen_heave_lift(k: float, h0_over_b: float) -> complex:
    """Complex lift-coefficient amplitude of the plunge ``h = h0 Re(e^{i w t})`` (up positive).

    ``CL = L/(rho U^2 b)`` with ``L = -pi rho b^2 h'' - 2 pi rho U b C(k) h'``, i.e.
    ``CL_hat = (h0/b) (pi k^2 - 2 pi i k C(k))``; the phase is relative to ``h``.
    """
    C = complex(theodorsen(k))
    return h0_over_b * (np.pi * k**2 - 2j * np.pi * k * C)


def theodorsen_pitch_lift(k: float, a: float) -> complex:
    """Complex lift-coefficient amplitude per unit pitch amplitude (rad), pivot at ``x = a b``.

    ``a`` is the pivot position from mid-chord in half chords (-1: LE, 0: mid-chord); ``alpha``
    nose up, ``CL = L/(rho U^2 b)`` with
    ``L = pi rho b^2 (U alpha' - a b alpha'') + 2 pi rho U b C(k) (U alpha + b (1/2 - a) alpha')``,
    i.e. ``CL_hat/alpha_hat = pi (i k + a k^2) + 2 pi C(k) (1 + (1/2 - a) i k)``.
    """
    C = complex(theodorsen(k))
    return np.pi * (1j * k + a * k**2) + 2 * np.pi * C * (1 + (0.5 - a) * 1j * k)


def garrick_heave_thrust(k: float, h0_over_c: float) -> float:
    """Garrick's (1936) mean thrust coefficient of a plate plunging with amplitude ``h0``.

    ``CT = 4 pi k^2 (h0/c)^2 (F^2 + G^2)``, ``k = omega c/(2 U)``, thrust on ``0.5 rho U^2 c``.
    (At ``k -> 0`` this is the leading-edge suction ``2 pi alpha_e^2`` averaged over a cycle.)
    """
    C = complex(theodorsen(k))
    return float(4 * np.pi * k**2 * h0_over_c**2 * abs(C) ** 2)


def ellipse_added_mass(semi_major: float, semi_minor: float, density: float = 1.0) -> dict:
    """Added masses of an ellipse with its major axis along x (per unit span).

    ``m_xx = rho pi b^2``, ``m_yy = rho pi a^2``, ``I_rr = rho pi (a^2 - b^2)^2 / 8``.
    """
    a, b = semi_major, semi_minor
    return {
        "m_xx": density * np.pi * b**2,
        "m_yy": density * np.pi * a**2,
        "I_rr": density * np.pi * (a**2 - b**2) ** 2 / 8,
    }


def conformal_added_mass(cmap: ConformalMap, density: float = 1.0, n_fourier: int = 4096) -> dict:
    """Translational added-mass tensor of the foil of a conformal map, solved in the circle plane.

    The body moving at velocity ``V`` (complex) sets the stream function ``psi = Im(conj(V) z)``
    on the contour; in the circle plane the exterior potential is ``F = sum_n d_n e^{-i n theta}``
    with ``d_n`` from the Fourier coefficients of ``psi`` on the circle, and the kinetic energy is
    ``T = rho/2 |oint phi d psi|`` (conformal invariance). Spectrally accurate for smooth maps;
    the cusp of the Joukowski foil is a corner of ``z(theta)`` but the data ``psi`` stay continuous.
    Returns ``m_xx``, ``m_yy``, ``m_xy`` (kg/m).
    """
    theta = cmap.theta_te + 2 * np.pi * np.arange(n_fourier) / n_fourier
    z = cmap.z(cmap.zeta(theta))
    z = np.where(np.isfinite(z), z, cmap.scale * cmap.n * cmap.b + cmap.shift)

    def energy(V: complex) -> float:
        psi = (np.conj(V) * z).imag
        p = np.fft.fft(psi) / n_fourier  # psi = sum_m p_m e^{i m (theta - theta_te)}
        m = np.fft.fftfreq(n_fourier, 1.0 / n_fourier)
        pos = m > 0
        # Im(sum_n d_n e^{-i n th}) = psi - p_0  =>  d_n = 2 i conj(p_n)
        d = 2j * np.conj(p[pos])
        mm = m[pos]
        # phi = Re F = Re sum d_n e^{-i n th}; psi - p0 = Im F; oint phi dpsi over a period:
        # with F_n = d_n e^{-i n th}: oint Re(F) d Im(F) = sum_n pi n |d_n|^2 * (-1)
        return 0.5 * density * float(np.sum(np.pi * mm * np.abs(d) ** 2))

    exx = energy(1.0)
    eyy = energy(1j)
    e45 = energy((1 + 1j) / np.sqrt(2))
    m_xx, m_yy = 2 * exx, 2 * eyy
    m_xy = 2 * e45 - 0.5 * (m_xx + m_yy)
    return {"m_xx": m_xx, "m_yy": m_yy, "m_xy": m_xy}
