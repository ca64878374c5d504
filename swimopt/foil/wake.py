"""Velocities induced by the shed point vortices: direct and fast (FMM) summation.

The kernel is desingularized with a Gaussian (Lamb-Oseen) core of radius ``delta``: a vortex of
circulation ``Gamma`` (counter-clockwise positive, m^2/s) at ``z0`` induces::

    u + i v = i Gamma (z - z0) (1 - exp(-|z - z0|^2 / delta^2)) / (2 pi |z - z0|^2),

which is the point-vortex velocity up to a relative ``exp(-r^2/delta^2)``: below round-off
(< 2.4e-16) beyond ``r = 6 delta``. That is what makes the fast summation exact up to the FMM's own
precision: the far field is the singular kernel (summed by the FMM), the near field within
``6 delta`` is corrected pair by pair (found with a k-d tree).

Fast summation: ``pyfmmlib.lfmm2dparttarg`` (the 2-D Laplace FMM of FMMLIB2D) with real charges
``Gamma``; it returns the field ``grad(Gamma log r)`` from which the vortex velocity is the
field turned by +90 degrees. With ``iprec = 3`` (the default here) the FMM's error is about
1e-11 of the largest induced velocity (``iprec = 4``: 1e-14, about 1.5 times slower at 1e4);
:func:`wake_velocity` chooses it above ``fmm_threshold`` vortices, where it is faster than direct
summation. The accuracy is tested against :func:`direct_velocity` in
``tests/foil/test_wake.py``.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ._ckernel import kernel_velocity, vortex_kernel

__all__ = [
    "COMPILED_FMM_THRESHOLD",
    "FMM_THRESHOLD",
    "FarWakeExpansion",
    "HeldMutualInduction",
    "at_cluster_velocity",
    "cluster_velocity",
    "direct_velocity",
    "fmm_velocity",
    "point_velocity",
    "wake_velocity",
]

_TWO_PI = 2.0 * np.pi
#: Beyond this many core radii the Gaussian core differs from the point vortex by < 2.4e-16.
_CUTOFF = 6.0
#: Above this many sources (vortices) the FMM is used by default.
FMM_THRESHOLD = 800
#: With the compiled direct sum, ``"auto"`` uses the FMM above this many vortices only: 2,240
#: vortices on themselves (the 70 s maneuver's wake) took 13 ms compiled against 21 ms of
#: CPU in ``lfmm2dparttarg`` at ``iprec=3`` (measured, issue 22); the direct cost grows as
#: ``K^2``, the FMM's about as ``K``, so they cross near 3,000.
COMPILED_FMM_THRESHOLD = 3000
_CHUNK = 1 << 16  # pairs per block: fits the caches (measured fastest)

try:  # pyfmmlib is a declared dependency, but keep the direct path usable without it
    import pyfmmlib as _pyfmmlib
except ImportError:  # pragma: no cover
    _pyfmmlib = None


def direct_velocity(
    targets: np.ndarray, sources: np.ndarray, gamma: np.ndarray, delta: float
) -> np.ndarray:
    """Velocity (complex ``u + i v``) at ``targets`` by direct O(T M) summation, chunked in memory.

    A target coinciding with a source gets no velocity from it (the self term of a vortex is zero).
    By the compiled loop of ``swimopt.foil._ckernel`` where a C compiler is present (about
    3x faster, the same sum to round-off), else in numpy: real arithmetic throughout (complex
    temporaries are several times slower in numpy).
    """
    targets = np.atleast_1d(np.asarray(targets, dtype=complex))
    if sources.size == 0 or targets.size == 0:
        return np.zeros(targets.shape, dtype=complex)
    kernel = vortex_kernel()
    if kernel is not None:
        return kernel_velocity(
            kernel, targets, np.asarray(sources, dtype=complex), gamma, delta, _CUTOFF
        )
    out = np.zeros(targets.shape, dtype=complex)
    sx, sy = sources.real, sources.imag
    g = gamma / _TWO_PI
    inv_d2 = 1.0 / delta**2
    step = max(1, _CHUNK // sources.size)
    for start in range(0, targets.size, step):  # chunks bound memory; the work is vectorized
        tz = targets[start : start + step]
        dx = np.subtract.outer(tz.real, sx)
        dy = np.subtract.outer(tz.imag, sy)
        r2 = dx * dx
        r2 += dy * dy
        # a coincident pair (r = 0, the self term) has dx = dy = 0 and a finite f: no velocity
        np.maximum(r2, 1e-300, out=r2)
        f = np.divide(-1.0, r2)  # the point vortex, -1/r^2 ...
        near = np.flatnonzero(r2 < (_CUTOFF * delta) ** 2)
        if near.size:  # ... times (1 - exp(-r^2/delta^2)), which is 1 to round-off beyond 6 delta
            rn = r2.ravel()[near]
            f.ravel()[near] = np.expm1(-rn * inv_d2) / rn
        f *= g
        # u + i v = sum g i dz (1 - e)/r^2 = sum (-dy + i dx) g (1 - e)/r^2
        out.real[start : start + step] = np.einsum("ij,ij->i", dy, f)
        out.imag[start : start + step] = -np.einsum("ij,ij->i", dx, f)
    return out


def fmm_velocity(
    targets: np.ndarray,
    sources: np.ndarray,
    gamma: np.ndarray,
    delta: float,
    *,
    include_sources: bool = True,
    iprec: int = 3,
) -> tuple[np.ndarray, np.ndarray | None]:
    """Velocities at ``targets`` and (optionally) at the ``sources`` themselves by the FMM.

    Returns ``(v_targets, v_sources)``; ``v_sources`` is ``None`` if ``include_sources`` is False.
    The near field within ``6 delta`` is corrected to the Gaussian-core kernel exactly.
    """
    if _pyfmmlib is None:  # pragma: no cover
        raise ImportError("pyfmmlib is needed for the fast wake summation")
    targets = np.atleast_1d(np.asarray(targets, dtype=complex))
    src = np.ascontiguousarray(np.vstack([sources.real, sources.imag]))
    tgt = np.ascontiguousarray(np.vstack([targets.real, targets.imag]))
    if tgt.shape[1] == 0:
        tgt = src[:, :1].copy()
    charge = np.ascontiguousarray(gamma.astype(complex))
    dummy_vec = np.zeros((2, src.shape[1]))
    nt = tgt.shape[1]
    ier, _, fld, _, _, fldt, _ = _pyfmmlib.lfmm2dparttarg(
        iprec=iprec,
        source=src,
        ifcharge=1,
        charge=charge,
        ifdipole=0,
        dipstr=charge,
        dipvec=dummy_vec,
        ifpot=0,
        iffld=1 if include_sources else 0,
        ifhess=0,
        ntarget=nt,
        target=tgt,
        ifpottarg=0,
        pottarg=np.zeros(nt, complex),
        iffldtarg=1,
        fldtarg=np.zeros((2, nt), complex),
        ifhesstarg=0,
        hesstarg=np.zeros((3, nt), complex),
    )
    if ier != 0:
        raise RuntimeError(f"pyfmmlib lfmm2dparttarg failed with ier={ier}")

    def to_velocity(f: np.ndarray) -> np.ndarray:
        # pyfmmlib returns f = grad(sum Gamma log r) = sum Gamma (dx, dy)/r^2 (checked against
        # direct summation in the tests); the vortex velocity is
        # sum Gamma (-dy, dx)/(2 pi r^2) = (-f_y, f_x)/(2 pi)
        return (-f[1].real + 1j * f[0].real) / _TWO_PI

    tree = cKDTree(np.column_stack([sources.real, sources.imag]))
    rc = _CUTOFF * delta
    v_t = to_velocity(fldt)[: targets.size] if targets.size else np.zeros(0, complex)
    if targets.size:
        _near_correction_targets(v_t, targets, sources, gamma, delta, tree=tree, rc=rc)
    v_s = None
    if include_sources:
        v_s = to_velocity(fld)
        pairs = tree.query_pairs(rc, output_type="ndarray")
        if pairs.size:
            i, j = pairs[:, 0], pairs[:, 1]
            dz = sources[i] - sources[j]
            corr = _correction(dz, delta)  # velocity at i from a unit vortex at j, minus singular
            np.add.at(v_s, i, corr * gamma[j])
            np.add.at(v_s, j, -corr * gamma[i])
    return v_t, v_s


def _correction(dz: np.ndarray, delta: float) -> np.ndarray:
    """Gaussian-core kernel minus the singular kernel for separations ``dz`` (nonzero)."""
    r2 = dz.real**2 + dz.imag**2
    with np.errstate(divide="ignore", invalid="ignore"):
        c = -1j * dz * np.exp(-r2 / delta**2) / (_TWO_PI * r2)
    c[r2 == 0] = 0.0
    return c


def _near_correction_targets(
    v: np.ndarray,
    targets: np.ndarray,
    sources: np.ndarray,
    gamma: np.ndarray,
    delta: float,
    *,
    tree: cKDTree,
    rc: float,
) -> None:
    """Add to ``v`` the Gaussian cores' correction of the sources within ``rc`` of each
    target (``tree``: a KD-tree of the sources)."""
    lists = tree.query_ball_point(np.column_stack([targets.real, targets.imag]), rc)
    counts = np.fromiter((len(x) for x in lists), dtype=np.intp, count=len(lists))
    if counts.sum() == 0:
        return
    ti = np.repeat(np.arange(targets.size), counts)
    sj = np.concatenate([np.asarray(x, dtype=np.intp) for x in lists if len(x)])
    dz = targets[ti] - sources[sj]
    np.add.at(v, ti, _correction(dz, delta) * gamma[sj])


def wake_velocity(
    targets: np.ndarray,
    sources: np.ndarray,
    gamma: np.ndarray,
    delta: float,
    *,
    method: str = "auto",
    fmm_threshold: int = FMM_THRESHOLD,
) -> tuple[np.ndarray, np.ndarray]:
    """Velocities induced by the vortices at ``targets`` and at the vortices themselves.

    Parameters
    ----------
    targets
        Complex target points (m).
    sources
        Complex vortex positions (m).
    gamma
        Circulations (m^2/s).
    delta
        Core radius (m).
    method
        ``"direct"``, ``"fmm"`` or ``"auto"`` (FMM above ``fmm_threshold`` vortices, and
        with the compiled direct sum of ``swimopt.foil._ckernel`` above
        :data:`COMPILED_FMM_THRESHOLD`).

    Returns
    -------
    (v_targets, v_sources)
        Complex velocities ``u + i v`` (m/s).
    """
    m = sources.size
    use_fmm = method == "fmm" or (
        method == "auto"
        and m > fmm_threshold
        and (m > COMPILED_FMM_THRESHOLD or vortex_kernel() is None)
    )
    if m == 0:
        return np.zeros(np.size(targets), complex), np.zeros(0, complex)
    if use_fmm:
        # include_sources=True (the default): the source velocities are not None
        return fmm_velocity(targets, sources, gamma, delta)  # type: ignore[return-value]
    targets = np.atleast_1d(np.asarray(targets, dtype=complex))
    both = direct_velocity(np.concatenate([targets, sources]), sources, gamma, delta)
    return both[: targets.size], both[targets.size :]


def point_velocity(z: complex, sources: np.ndarray, gamma: np.ndarray, delta: float) -> complex:
    """Velocity at one point ``z`` (the wake-panel midpoint, in the iteration): no chunking and
    no near-field bookkeeping, the Gaussian factor computed for all sources (the compiled loop
    of :func:`direct_velocity` where present)."""
    kernel = vortex_kernel()
    if kernel is not None and sources.size:
        return complex(
            kernel_velocity(kernel, np.array([z], dtype=complex), sources, gamma, delta, _CUTOFF)[0]
        )
    dx = z.real - sources.real
    dy = z.imag - sources.imag
    r2 = dx * dx + dy * dy
    np.maximum(r2, 1e-300, out=r2)
    f = -np.expm1(-r2 / delta**2) / r2
    f *= gamma
    return complex(-(dy @ f), dx @ f) / _TWO_PI


class FarWakeExpansion:
    """The velocity of distant free vortices near a centre ``z0`` as a Taylor (local) expansion.

    For vortices at ``|z_k - z0| >= R`` (beyond the Gaussian cores' reach of the targets, so
    point vortices) the conjugate velocity ``u - i v = sum Gamma_k / (2 pi i (z - z_k))`` is
    analytic in ``|z - z0| < R`` and equals ``sum_p c_p (z - z0)^p`` with
    ``c_p = -sum_k Gamma_k / (2 pi i (z_k - z0)^(p+1))``. At ``|z - z0| <= rho R`` the truncation
    after ``order`` terms errs by a relative ``rho^(order+1)/(1 - rho)``: 1e-15 for ``rho = 1/2``
    and ``order = 50``. Built once (O(order K)), evaluated at any point near ``z0`` in O(order):
    a coupled step that re-evaluates the flow with trial poses pays the far wake once.

    Parameters
    ----------
    z0
        Centre (complex, m).
    sources, gamma
        The distant vortices (complex positions, m) and circulations (m^2/s).
    order
        Highest power kept.
    """

    def __init__(self, z0: complex, sources: np.ndarray, gamma: np.ndarray, *, order: int = 50):
        self.z0 = complex(z0)
        inv = 1.0 / (np.asarray(sources) - self.z0)
        w = np.asarray(gamma) / (-2j * np.pi) * inv
        coeffs = np.empty(order + 1, complex)
        for p in range(order + 1):  # c_p = sum w_k inv_k^p, w_k = -Gamma_k / (2 pi i (z_k - z0))
            coeffs[p] = w.sum()
            w = w * inv
        self.coeffs = coeffs

    def velocity(self, z: np.ndarray) -> np.ndarray:
        """Velocity ``u + i v`` (complex, m/s) at points ``z`` near the centre: the powers of
        ``z - z0`` by one cumulative product, then one matrix-vector product (two numpy calls
        instead of a Horner loop over the terms; the same to round-off)."""
        d = np.asarray(z) - self.z0
        flat = d.ravel()
        order = self.coeffs.size - 1
        powers = np.cumprod(np.broadcast_to(flat[:, None], (flat.size, order)), axis=1)
        out = self.coeffs[0] + powers @ self.coeffs[1:]
        return np.conj(out).reshape(d.shape)


class HeldMutualInduction:
    """The free vortices' mutual induction with the bulk of the old wake held between refreshes.

    Every ``every`` steps (and whenever there are fewer than ``min_vortices``) the mutual
    induction of all ``K`` vortices is summed in full (:func:`wake_velocity`: direct or FMM) and
    the part the *bulk* exerts on itself is kept: the bulk are the vortices more than ``active``
    sheddings old at that refresh. In the steps in between, a vortex's velocity is

    * for a bulk vortex: the held bulk-on-bulk velocity plus the exact induction of the
      *active* vortices (the rest: those shed near the body since ``active`` steps before the
      refresh), summed directly;
    * for an active vortex: the exact induction of all vortices, summed directly.

    So everything near the body (the young wake, rolling up fast) is exact at every step, and the
    only approximation is the slowly changing interaction of the far, old wake with itself, held
    for at most ``every - 1`` steps. Its effect on the swimmer, measured against the exact
    summation, is stated at :func:`~swimopt.foil.free_swimming.simulate_free`
    (``far_wake_every``).
    Cost between refreshes: ``2 K (active + every)`` kernel evaluations instead of the full
    ``K^2`` (or an FMM). Vortices are identified by their index: the wake only grows by
    appending (the solver never removes a vortex).

    Inertial frame: positions (complex, m), circulations (m^2/s), velocities (complex, m/s).

    Parameters
    ----------
    delta
        Gaussian core radius (m).
    every
        Steps between full summations (1: exact at every step).
    active
        Sheddings (steps) during which a vortex is summed exactly at every step.
    min_vortices
        Below this many vortices every step is summed in full.
    method, fmm_threshold
        Of the full summation (:func:`wake_velocity`).
    """

    def __init__(
        self,
        delta: float,
        *,
        every: int = 8,
        active: int = 96,
        min_vortices: int = 400,
        method: str = "auto",
        fmm_threshold: int = FMM_THRESHOLD,
    ) -> None:
        self.delta = float(delta)
        self.every = int(every)
        self.active = int(active)
        self.min_vortices = int(min_vortices)
        self.method = method
        self.fmm_threshold = fmm_threshold
        self.n_bulk = 0  # bulk vortices of the held velocities (0: nothing held)
        self.held = np.zeros(0, complex)
        self.age = 0  # steps since the refresh
        self.full_sums = 0

    def state(self) -> dict[str, np.ndarray]:
        """What a checkpoint must store to continue bit for bit (see :meth:`restore`)."""
        return {
            "held_velocity": self.held.copy(),
            "held_scalars": np.array([self.n_bulk, self.age, self.full_sums]),
        }

    def restore(self, state: dict[str, np.ndarray]) -> None:
        """Continue from :meth:`state`."""
        self.held = np.asarray(state["held_velocity"], dtype=complex).copy()
        self.n_bulk, self.age, self.full_sums = (int(x) for x in state["held_scalars"])

    def velocity(self, z: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """Mutual-induction velocity (complex, m/s) of each vortex at positions ``z`` (m)."""
        K = z.size
        if K < self.min_vortices or self.n_bulk == 0 or self.age + 1 >= self.every:
            _, v = wake_velocity(
                np.zeros(0, complex),
                z,
                gamma,
                self.delta,
                method=self.method,
                fmm_threshold=self.fmm_threshold,
            )
            self.full_sums += 1
            nb = K - self.active
            if K < self.min_vortices or nb <= 0 or self.every <= 1:
                self.n_bulk, self.held, self.age = 0, np.zeros(0, complex), 0
                return v
            # the bulk's velocity on itself: the full sum less the active vortices' share
            self.held = v[:nb] - direct_velocity(z[:nb], z[nb:], gamma[nb:], self.delta)
            self.n_bulk, self.age = nb, 0
            return v
        self.age += 1
        nb = self.n_bulk
        v = np.empty(K, complex)
        d = self.delta
        v[:nb] = self.held + cluster_velocity(z[:nb], z[nb:], gamma[nb:], d)
        v[nb:] = at_cluster_velocity(z[nb:], z[:nb], gamma[:nb], d)
        v[nb:] += direct_velocity(z[nb:], z[nb:], gamma[nb:], d)
        return v


def _cluster(points: np.ndarray, delta: float) -> tuple[complex, float, float]:
    """Centre and radius of a cluster of points, and the distance from the centre beyond which
    the cluster's expansions hold to round-off: twice the radius (series ratio 1/2, 50 terms)
    and beyond the Gaussian cores' reach (``6 delta`` clear of the cluster)."""
    c = complex(np.mean(points))
    r = float(np.max(np.abs(points - c)))
    return c, r, max(2.0 * r, r + _CUTOFF * delta) * (1 + 1e-12) + 1e-300


def cluster_velocity(
    targets: np.ndarray, sources: np.ndarray, gamma: np.ndarray, delta: float, *, order: int = 50
) -> np.ndarray:
    """Velocity at ``targets`` of a compact cluster of vortices ``sources``: the targets
    beyond twice the cluster's radius through its multipole expansion about its centre
    (``u - i v = sum_p a_p / (2 pi i (z - c)^(p+1))``, ``a_p = sum_k Gamma_k (z_k - c)^p``,
    relative truncation error ``2^-(order+1)``), the others by :func:`direct_velocity`.
    Equal to :func:`direct_velocity` to about 1e-15 relative; faster when most targets are
    far from the cluster."""
    out = np.zeros(targets.shape, complex)
    if sources.size == 0 or targets.size == 0:
        return out
    c, r, r_far = _cluster(sources, delta)
    far = np.abs(targets - c) >= r_far
    near = ~far
    if near.any():
        out[near] = direct_velocity(targets[near], sources, gamma, delta)
    if far.any():
        scale = max(r, 1e-300)
        zeta = (sources - c) / scale
        a = np.empty(order + 1, complex)
        w = gamma.astype(complex)
        for p in range(order + 1):  # a_p / scale^p
            a[p] = w.sum()
            w = w * zeta
        u = scale / (targets[far] - c)
        acc = np.full(u.shape, a[-1])
        for coef in a[-2::-1]:  # Horner in u = scale / (z - c)
            acc = acc * u + coef
        out[far] = np.conj(acc * u / (scale * 2j * np.pi))
    return out


def at_cluster_velocity(
    targets: np.ndarray, sources: np.ndarray, gamma: np.ndarray, delta: float
) -> np.ndarray:
    """Velocity at a compact cluster of ``targets`` of vortices ``sources``: those beyond
    twice the cluster's radius through a :class:`FarWakeExpansion` about its centre, the others
    by :func:`direct_velocity`. Equal to :func:`direct_velocity` to about 1e-15 relative."""
    out = np.zeros(targets.shape, complex)
    if sources.size == 0 or targets.size == 0:
        return out
    c, _, r_far = _cluster(targets, delta)
    far = np.abs(sources - c) >= r_far
    near = ~far
    if near.any():
        out += direct_velocity(targets, sources[near], gamma[near], delta)
    if far.any():
        out += FarWakeExpansion(c, sources[far], gamma[far]).velocity(targets)
    return out
