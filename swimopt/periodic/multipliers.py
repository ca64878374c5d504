"""Floquet multipliers from a monodromy matrix, and how to compare two sets of them.

A leaf module (numpy only): both the collocation's :class:`PeriodicOrbit` and the
Floquet analysis use it, so neither imports the other to read its multipliers.
"""

from __future__ import annotations

import numpy as np

from .._validation import check_array, check_complex_array
from ..errors import InvalidParameterError

__all__ = ["floquet_multipliers", "multiplier_distance", "split_trivial"]


def floquet_multipliers(monodromy: np.ndarray) -> np.ndarray:
    """Eigenvalues of the monodromy matrix, sorted by decreasing modulus (complex)."""
    M = check_array("monodromy", monodromy, ndim=2)  # real, finite ([] gave a LinAlgError)
    if M.shape[0] != M.shape[1] or M.shape[0] == 0:
        raise InvalidParameterError(
            "monodromy", f"array of shape {M.shape}", "a square matrix, at least 1 x 1"
        )
    mu = np.linalg.eigvals(M).astype(complex)
    return mu[np.argsort(-np.abs(mu), kind="stable")]


def split_trivial(multipliers: np.ndarray, heading: bool) -> tuple[np.ndarray, complex | None]:
    """``(nontrivial, trivial)``: the trivial multiplier is the one closest to 1 when the
    state includes the heading (rotation symmetry), ``None`` otherwise."""
    mu = np.asarray(multipliers, dtype=complex)
    if not heading:
        return mu, None
    i = int(np.argmin(np.abs(mu - 1.0)))
    return np.delete(mu, i), complex(mu[i])


def multiplier_distance(a: np.ndarray, b: np.ndarray) -> float:
    """Max distance between two multiplier sets matched greedily (nearest pairs)."""
    xs, ys = list(check_complex_array("a", a).ravel()), list(check_complex_array("b", b).ravel())
    if len(xs) != len(ys):
        raise InvalidParameterError("multipliers", (len(xs), len(ys)), "sets of equal size")
    worst = 0.0
    for x in xs:
        j = int(np.argmin([abs(x - y) for y in ys]))
        worst = max(worst, abs(x - ys.pop(j)))
    return float(worst)
