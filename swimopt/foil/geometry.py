"""Foil geometry: closed polygons of straight panels in the body frame.

Conventions (used by every other module of :mod:`swimopt.foil`):

* Lengths in metres (or any consistent unit: the panel method is scale-free).
* The body frame has its x-axis along the chord, from the leading edge (LE) towards the trailing
  edge (TE); the TE is node 0 (and node N, the polygon is closed).
* Nodes run **counter-clockwise**: TE -> upper surface -> LE -> lower surface -> TE. Panel ``j``
  goes from node ``j`` to node ``j+1``; its unit tangent points along that direction and its unit
  outward normal is the tangent turned by -90 degrees. Panel 0 is the upper TE panel and panel
  N-1 the lower TE panel (panels "1" and "N" of the paper, Sect. 4).
* Points are handled as complex numbers ``x + i y`` internally.

Foils built from a conformal map of a circle (Joukowski, Karman-Trefftz) carry that map
(:class:`ConformalMap`), which gives the exact steady circulation and surface speed used by the
validation suite.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from scipy.interpolate import CubicSpline

from .._validation import check_array, check_positive, check_real, check_size, read_text
from ..errors import InvalidParameterError

__all__ = [
    "MAX_PANELS",
    "ConformalMap",
    "Foil",
    "circle_foil",
    "ellipse_foil",
    "foil_from_coordinates",
    "joukowski_foil",
    "karman_trefftz_foil",
    "load_foil",
    "naca4",
]

#: the most panels of a foil: the panel method's influence matrices are N x N (128 MB
#: each at 4,000; 1e6 panels ran out of memory). Raise it
#: (``swimopt.foil.geometry.MAX_PANELS = ...``) for a finer body.
MAX_PANELS = 4000


def _check_panels(value: object) -> int:
    return check_size(
        "n_panels", value, low=8, high=MAX_PANELS, setting="swimopt.foil.geometry.MAX_PANELS"
    )


@dataclass(frozen=True, kw_only=True)
class ConformalMap:
    """The Karman-Trefftz map of a circle onto a foil (Joukowski for ``n = 2``).

    ``(z - n b)/(z + n b) = ((zeta - b)/(zeta + b))**n`` maps the circle ``|zeta - mu| = a`` through
    ``zeta = b`` onto a foil with its TE at ``z = n b``; the foil in the body frame is
    ``z_body = scale * z + shift``.

    Parameters
    ----------
    mu
        Centre of the circle (complex).
    a
        Radius of the circle, ``a = |b - mu|``.
    b
        Critical point of the map (real, > 0).
    n
        Exponent, ``n = 2 - tau/pi`` with ``tau`` the TE angle (rad).
    scale, shift
        Real scale and complex shift onto the body frame.
    """

    mu: complex
    a: float
    b: float
    n: float
    scale: float
    shift: complex

    @property
    def theta_te(self) -> float:
        """Circle angle of the TE point ``zeta = b`` (rad)."""
        return float(np.angle(self.b - self.mu))

    def zeta(self, theta: np.ndarray) -> np.ndarray:
        """Points of the circle at angles ``theta`` (rad)."""
        return self.mu + self.a * np.exp(1j * np.asarray(theta, dtype=float))

    def z(self, zeta: np.ndarray) -> np.ndarray:
        """Body-frame foil points of circle points ``zeta``."""
        zeta = np.asarray(zeta, dtype=complex)
        n, b = self.n, self.b
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.exp(n * np.log((zeta - b) / (zeta + b)))
            z = n * b * (1 + r) / (1 - r)
        return self.scale * z + self.shift

    def dz_dzeta(self, zeta: np.ndarray) -> np.ndarray:
        """Derivative of the body-frame map (complex)."""
        zeta = np.asarray(zeta, dtype=complex)
        n, b = self.n, self.b
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.exp(n * np.log((zeta - b) / (zeta + b)))
            d = 4 * n**2 * b**2 * r / ((1 - r) ** 2 * (zeta**2 - b**2))
        return self.scale * d

    def exact_circulation(self, alpha: float, speed: float = 1.0) -> float:
        """Exact steady circulation (counter-clockwise positive, m^2/s) with the Kutta condition.

        The free stream of magnitude ``speed`` comes at angle ``alpha`` (rad) to the body x-axis.
        ``Gamma = 4 pi a' U sin(theta_te - alpha)`` with ``a' = scale * a``: the map tends to the
        identity far away, so the circulation of the circle flow is that of the foil flow.
        """
        return float(4 * np.pi * self.scale * self.a * speed * np.sin(self.theta_te - alpha))

    def exact_surface_speed(
        self, theta: np.ndarray, alpha: float, speed: float = 1.0
    ) -> np.ndarray:
        """Exact steady surface speed (m/s) at circle angles ``theta`` (Kutta condition at TE)."""
        theta = np.asarray(theta, dtype=float)
        a = self.scale * self.a
        gamma = self.exact_circulation(alpha, speed)
        e = np.exp(1j * theta)
        # dF/dzeta' in the scaled circle plane zeta' = scale * zeta (so dz/dzeta' = dz_dzeta/scale):
        # F = U (e^{-i alpha} s + a^2 e^{i alpha}/s) - i Gamma/(2 pi) log s, s = zeta' - scale mu.
        s = a * e
        dF = speed * (np.exp(-1j * alpha) - a**2 * np.exp(1j * alpha) / s**2) - 1j * gamma / (
            2 * np.pi * s
        )
        dz = self.dz_dzeta(self.zeta(theta)) / self.scale
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.abs(dF) / np.abs(dz)


@dataclass(frozen=True, kw_only=True)
class Foil:
    """A closed foil polygon in the body frame.

    Parameters
    ----------
    nodes
        ``(N+1, 2)`` array of node coordinates (m), counter-clockwise, starting and ending at the
        trailing edge. Clockwise input is rejected (use :func:`foil_from_coordinates`, which
        reorders).
    name
        A label for plots and reports.
    conformal
        The conformal map the foil was built from, if any.
    node_parameter
        For conformal foils, the circle angle (rad) of each node; else ``None``.
    """

    nodes: np.ndarray
    name: str = "foil"
    conformal: ConformalMap | None = None
    node_parameter: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        # real (a complex array lost its imaginary part), finite, at most MAX_PANELS panels
        nodes = check_array("nodes", self.nodes).copy()
        if nodes.ndim != 2 or nodes.shape[1] != 2 or nodes.shape[0] < 9:
            raise InvalidParameterError(
                "nodes", f"array of shape {nodes.shape}", "an (N+1, 2) array with N >= 8 panels"
            )
        _check_panels(nodes.shape[0] - 1)
        if np.hypot(*(nodes[0] - nodes[-1])) > 1e-12 * np.ptp(nodes[:, 0]):
            raise InvalidParameterError(
                "nodes", "open polygon", "closed: the last node equal to the first (the TE)"
            )
        nodes[-1] = nodes[0]
        z = nodes[:, 0] + 1j * nodes[:, 1]
        lengths = np.abs(np.diff(z))
        scale = float(np.max(np.abs(z - z[0])))
        if scale <= 0 or np.min(lengths) <= 1e-12 * scale:
            raise InvalidParameterError(
                "nodes", f"panel of length {np.min(lengths):.3g}", "panels of nonzero length"
            )
        area = 0.5 * float(np.sum(nodes[:-1, 0] * nodes[1:, 1] - nodes[1:, 0] * nodes[:-1, 1]))
        if area <= 0:
            raise InvalidParameterError(
                "nodes", f"polygon of signed area {area:.3g}", "counter-clockwise (area > 0)"
            )
        if _self_intersects(z):
            raise InvalidParameterError("nodes", "self-intersecting polygon", "a simple polygon")
        nodes.setflags(write=False)
        object.__setattr__(self, "nodes", nodes)
        if self.node_parameter is not None:
            par = np.array(self.node_parameter, dtype=float)
            par.setflags(write=False)
            object.__setattr__(self, "node_parameter", par)

    # --- derived panel data -------------------------------------------------------------------
    @property
    def n_panels(self) -> int:
        """Number of panels N."""
        return self.nodes.shape[0] - 1

    @property
    def z_nodes(self) -> np.ndarray:
        """Nodes as complex numbers, shape ``(N+1,)``."""
        return self.nodes[:, 0] + 1j * self.nodes[:, 1]

    @property
    def midpoints(self) -> np.ndarray:
        """Control points (panel midpoints), complex, shape ``(N,)``."""
        z = self.z_nodes
        return 0.5 * (z[:-1] + z[1:])

    @property
    def panel_lengths(self) -> np.ndarray:
        """Panel lengths (m), shape ``(N,)``."""
        return np.abs(np.diff(self.z_nodes))

    @property
    def tangents(self) -> np.ndarray:
        """Unit tangents (complex), shape ``(N,)``."""
        dz = np.diff(self.z_nodes)
        return dz / np.abs(dz)

    @property
    def normals(self) -> np.ndarray:
        """Unit outward normals (complex), the tangents turned by -90 degrees."""
        return -1j * self.tangents

    @property
    def perimeter(self) -> float:
        """Perimeter L (m)."""
        return float(np.sum(self.panel_lengths))

    @property
    def trailing_edge(self) -> complex:
        """TE point (complex, m)."""
        return complex(self.z_nodes[0])

    @property
    def leading_edge_index(self) -> int:
        """Index of the node farthest from the TE (the LE)."""
        return int(np.argmax(np.abs(self.z_nodes - self.z_nodes[0])))

    @property
    def leading_edge(self) -> complex:
        """LE point (complex, m): the node farthest from the TE."""
        return complex(self.z_nodes[self.leading_edge_index])

    @property
    def chord(self) -> float:
        """Chord (m): distance from the LE to the TE."""
        return float(abs(self.trailing_edge - self.leading_edge))

    @property
    def area(self) -> float:
        """Enclosed area (m^2)."""
        x, y = self.nodes[:, 0], self.nodes[:, 1]
        return 0.5 * float(np.sum(x[:-1] * y[1:] - x[1:] * y[:-1]))

    @property
    def centroid(self) -> tuple[float, float]:
        """Centroid of the enclosed area (m)."""
        x, y = self.nodes[:, 0], self.nodes[:, 1]
        cross = x[:-1] * y[1:] - x[1:] * y[:-1]
        a = 0.5 * np.sum(cross)
        cx = np.sum((x[:-1] + x[1:]) * cross) / (6 * a)
        cy = np.sum((y[:-1] + y[1:]) * cross) / (6 * a)
        return float(cx), float(cy)

    @property
    def te_bisector(self) -> complex:
        """Unit vector (complex) along the bisector of the TE angle, pointing downstream."""
        t_up = -self.tangents[0]  # from the upper surface towards the TE
        t_lo = self.tangents[-1]  # from the lower surface towards the TE
        d = t_up + t_lo
        return complex(d / abs(d))

    @cached_property
    def _box(self) -> tuple[float, float, float, float]:
        """Bounding box ``(x_min, x_max, y_min, y_max)`` of the nodes (m), computed once."""
        x, y = self.nodes[:, 0], self.nodes[:, 1]
        return float(x.min()), float(x.max()), float(y.min()), float(y.max())

    def contains(self, points: np.ndarray) -> np.ndarray:
        """Whether complex ``points`` lie strictly inside the polygon (even-odd rule), vectorized.

        A bounding-box test first, so that only the few points near the body meet the O(N) test.
        """
        points = np.asarray(points, dtype=complex).ravel()
        inside = np.zeros(points.shape, dtype=bool)
        if points.size == 0:
            return inside
        x, y = self.nodes[:, 0], self.nodes[:, 1]
        x_min, x_max, y_min, y_max = self._box
        px_all, py_all = points.real, points.imag
        box = (px_all >= x_min) & (px_all <= x_max) & (py_all >= y_min) & (py_all <= y_max)
        idx = np.flatnonzero(box)
        if idx.size == 0:
            return inside
        px, py = points.real[idx, None], points.imag[idx, None]
        x0, y0, x1, y1 = x[None, :-1], y[None, :-1], x[None, 1:], y[None, 1:]
        cond = (y0 > py) != (y1 > py)
        with np.errstate(divide="ignore", invalid="ignore"):
            xcross = x0 + (py - y0) * (x1 - x0) / (y1 - y0)
        crossings = np.sum(cond & (px < xcross), axis=1)
        inside[idx] = (crossings % 2) == 1
        return inside

    def to_dict(self) -> dict:
        """Plain-data summary (JSON-serializable)."""
        cx, cy = self.centroid
        return {
            "name": self.name,
            "n_panels": self.n_panels,
            "chord": self.chord,
            "area": self.area,
            "perimeter": self.perimeter,
            "centroid": [cx, cy],
            "nodes": self.nodes.tolist(),
        }


def _self_intersects(z: np.ndarray) -> bool:
    """Whether any two non-adjacent edges of the closed polygon ``z`` cross.

    Vectorized O(N^2) work in blocks of rows, so that memory stays bounded for large N.
    """
    a, b = z[:-1], z[1:]
    n = a.size

    def orient(p: np.ndarray, q: np.ndarray, r: np.ndarray) -> np.ndarray:
        return np.sign(((q - p) * np.conj(r - p)).imag)

    cols = np.arange(n)
    for start in range(0, n, 256):  # blocks of edges i against all edges j
        ai, bi = a[start : start + 256, None], b[start : start + 256, None]
        rows = np.arange(start, start + ai.shape[0])[:, None]
        o1 = orient(ai, bi, a[None, :])
        o2 = orient(ai, bi, b[None, :])
        o3 = orient(a[None, :], b[None, :], ai)
        o4 = orient(a[None, :], b[None, :], bi)
        cross = (o1 * o2 < 0) & (o3 * o4 < 0)
        # only non-adjacent pairs j >= i + 2; the first and last edges share the TE node
        cross &= cols[None, :] >= rows + 2
        cross &= ~((rows == 0) & (cols[None, :] == n - 1))
        if np.any(cross):
            return True
    return False


# --- constructors ------------------------------------------------------------------------------
_SPACINGS = ("circle", "cosine", "uniform")


def _check_spacing(spacing: str, allowed: tuple[str, ...]) -> str:
    if spacing not in allowed:
        raise InvalidParameterError("spacing", spacing, f"one of {allowed}")
    return spacing


def _conformal_foil(
    *, n: float, epsilon: float, kappa: float, n_panels: int, chord: float, spacing: str, name: str
) -> Foil:
    b = 1.0
    mu = complex(-epsilon * b, kappa * b)
    a = abs(b - mu)
    raw = ConformalMap(mu=mu, a=a, b=b, n=n, scale=1.0, shift=0.0)
    theta_dense = raw.theta_te + np.linspace(0.0, 2 * np.pi, 4097)
    z_dense = raw.z(raw.zeta(theta_dense))
    z_dense[0] = z_dense[-1] = n * b
    z_le = z_dense[np.argmax(np.abs(z_dense - n * b))]
    scale = chord / abs(n * b - z_le)
    shift = -scale * z_le.real
    cmap = ConformalMap(mu=mu, a=a, b=b, n=n, scale=scale, shift=complex(shift, 0.0))
    if spacing == "circle":
        theta = cmap.theta_te + np.linspace(0.0, 2 * np.pi, n_panels + 1)
        z = cmap.z(cmap.zeta(theta))
        z[0] = z[-1] = scale * n * b + shift
        nodes = np.column_stack([z.real, z.imag])
        return Foil(nodes=nodes, name=name, conformal=cmap, node_parameter=theta)
    # resample the dense contour and keep the circle angle of every node for exact references
    zd = cmap.z(cmap.zeta(theta_dense))
    zd[0] = zd[-1] = scale * n * b + shift
    nodes, s_new, s_dense = _resample(np.column_stack([zd.real, zd.imag]), n_panels, spacing)
    theta = np.interp(s_new, s_dense, theta_dense)
    return Foil(nodes=nodes, name=name, conformal=cmap, node_parameter=theta)


def joukowski_foil(
    *,
    epsilon: float = 0.1,
    kappa: float = 0.0,
    n_panels: int = 128,
    chord: float = 1.0,
    spacing: str = "circle",
) -> Foil:
    """A Joukowski foil (cusped TE), the body of the paper.

    The circle ``|zeta - mu| = a`` with ``mu = -epsilon + i kappa`` through ``zeta = 1`` is mapped
    by ``z = zeta + 1/zeta`` and scaled to the chord. The thickness ratio is about ``1.30 epsilon``
    and the camber ratio about ``kappa/2``.

    Parameters
    ----------
    epsilon
        Thickness parameter, in (0, 1).
    kappa
        Camber parameter, in [-1, 1].
    n_panels
        Number of panels N (>= 8).
    chord
        Chord (m).
    spacing
        ``"circle"`` (uniform in the circle angle: dense at LE and TE), ``"cosine"`` (cosine
        in arc length on each surface) or ``"uniform"`` (uniform in arc length).
    """
    return karman_trefftz_foil(
        epsilon=epsilon,
        kappa=kappa,
        te_angle_deg=0.0,
        n_panels=n_panels,
        chord=chord,
        spacing=spacing,
        name="joukowski",
    )


def karman_trefftz_foil(
    *,
    epsilon: float = 0.1,
    kappa: float = 0.0,
    te_angle_deg: float = 10.0,
    n_panels: int = 128,
    chord: float = 1.0,
    spacing: str = "circle",
    name: str = "karman-trefftz",
) -> Foil:
    """A Karman-Trefftz foil with a finite TE angle ``te_angle_deg`` (degrees, in [0, 90)).

    See :func:`joukowski_foil` for the other parameters; ``te_angle_deg = 0`` is the Joukowski foil.
    """
    epsilon = check_real("epsilon", epsilon, low=0.0, high=1.0, low_open=True, high_open=True)
    kappa = check_real("kappa", kappa, low=-1.0, high=1.0)
    tau = check_real("te_angle_deg", te_angle_deg, low=0.0, high=90.0, high_open=True)
    n_panels = _check_panels(n_panels)
    chord = check_positive("chord", chord)
    spacing = _check_spacing(spacing, _SPACINGS)
    return _conformal_foil(
        n=2.0 - tau / 180.0,
        epsilon=epsilon,
        kappa=kappa,
        n_panels=n_panels,
        chord=chord,
        spacing=spacing,
        name=name,
    )


def circle_foil(*, radius: float = 1.0, n_panels: int = 64) -> Foil:
    """A circle of ``radius`` (m) as a regular polygon with nodes on the circle.

    Node 0 is at angle ``pi/N`` so that no control point sits on the x-axis; the circle has no TE
    and is only meant for non-shedding runs and the steady solver without Kutta condition.
    """
    radius = check_positive("radius", radius)
    n_panels = _check_panels(n_panels)
    th = np.linspace(0.0, 2 * np.pi, n_panels + 1) + np.pi / n_panels
    z = radius * np.exp(1j * th)
    z[-1] = z[0]
    return Foil(nodes=np.column_stack([z.real, z.imag]), name="circle", node_parameter=th)


def ellipse_foil(*, semi_major: float = 1.0, semi_minor: float = 0.5, n_panels: int = 200) -> Foil:
    """An ellipse with axes along x (``semi_major``) and y (``semi_minor``), nodes on the ellipse.

    Nodes are uniform in the eccentric angle, starting at ``(semi_major, 0)``.
    """
    a = check_positive("semi_major", semi_major)
    b = check_positive("semi_minor", semi_minor)
    n_panels = _check_panels(n_panels)
    th = np.linspace(0.0, 2 * np.pi, n_panels + 1)
    nodes = np.column_stack([a * np.cos(th), b * np.sin(th)])
    nodes[-1] = nodes[0]
    return Foil(nodes=nodes, name="ellipse", node_parameter=th)


def naca4(code: str, *, n_panels: int = 160, chord: float = 1.0, spacing: str = "cosine") -> Foil:
    """A NACA 4-digit section with a closed (sharp) TE.

    The thickness polynomial uses ``-0.1036 x^4`` (instead of ``-0.1015``) so that the TE closes,
    as the panel method needs a single TE point.

    Parameters
    ----------
    code
        Four digits ``"MPTT"``, e.g. ``"0012"``, ``"2412"``.
    n_panels
        Number of panels (even, >= 8).
    chord
        Chord (m).
    spacing
        ``"cosine"`` (nodes at ``x = (1 - cos beta)/2``, dense at LE and TE) or ``"uniform"`` in x.
    """
    if not (isinstance(code, str) and len(code) == 4 and code.isdigit()):
        raise InvalidParameterError("code", code, "a string of four digits, e.g. '0012'")
    n_panels = _check_panels(n_panels)
    if n_panels % 2:
        raise InvalidParameterError("n_panels", n_panels, "even")
    chord = check_positive("chord", chord)
    spacing = _check_spacing(spacing, ("cosine", "uniform"))
    m, p, t = int(code[0]) / 100, int(code[1]) / 10, int(code[2:]) / 100
    if t <= 0:
        raise InvalidParameterError("code", code, "a nonzero thickness (last two digits)")
    if m > 0 and not 0 < p < 1:
        raise InvalidParameterError("code", code, "a camber position digit in 1..9 when cambered")
    nh = n_panels // 2
    beta = np.linspace(0.0, np.pi, nh + 1)
    x = 0.5 * (1 - np.cos(beta)) if spacing == "cosine" else beta / np.pi
    yt = 5 * t * (0.2969 * np.sqrt(x) - 0.1260 * x - 0.3516 * x**2 + 0.2843 * x**3 - 0.1036 * x**4)
    if m > 0:
        yc = np.where(
            x < p, m / p**2 * (2 * p * x - x**2), m / (1 - p) ** 2 * (1 - 2 * p + 2 * p * x - x**2)
        )
        dyc = np.where(x < p, 2 * m / p**2 * (p - x), 2 * m / (1 - p) ** 2 * (p - x))
    else:
        yc = np.zeros_like(x)
        dyc = np.zeros_like(x)
    th = np.arctan(dyc)
    xu, yu = x - yt * np.sin(th), yc + yt * np.cos(th)
    xl, yl = x + yt * np.sin(th), yc - yt * np.cos(th)
    # counter-clockwise: TE -> upper -> LE -> lower -> TE
    xs = np.concatenate([xu[::-1], xl[1:]])
    ys = np.concatenate([yu[::-1], yl[1:]])
    ys[0] = ys[-1] = 0.5 * (ys[0] + ys[-1])
    xs[0] = xs[-1] = 1.0
    return Foil(nodes=chord * np.column_stack([xs, ys]), name=f"NACA {code}")


def _resample(nodes: np.ndarray, n_panels: int, spacing: str):
    """Re-panel a closed contour (TE first) through a cubic spline in arc length.

    The spline is not periodic so that the TE stays a corner. Returns the new nodes, their arc
    length positions and the arc length of the input nodes.
    """
    seg = np.hypot(*np.diff(nodes, axis=0).T)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    spline = CubicSpline(s, nodes, axis=0)
    i_le = int(np.argmax(np.hypot(*(nodes - nodes[0]).T)))
    s_le, s_end = s[i_le], s[-1]
    n_up = n_panels // 2
    n_lo = n_panels - n_up
    if spacing == "uniform":
        s_new = np.linspace(0.0, s_end, n_panels + 1)
    else:
        up = s_le * 0.5 * (1 - np.cos(np.linspace(0.0, np.pi, n_up + 1)))
        lo = s_le + (s_end - s_le) * 0.5 * (1 - np.cos(np.linspace(0.0, np.pi, n_lo + 1)))
        s_new = np.concatenate([up, lo[1:]])
    new = spline(s_new)
    new[-1] = new[0] = nodes[0]
    return new, s_new, s


def foil_from_coordinates(
    xy: np.ndarray, *, name: str = "foil", n_panels: int | None = None, spacing: str = "cosine"
) -> Foil:
    """A foil from a closed list of points starting at the TE, either orientation.

    Parameters
    ----------
    xy
        ``(M, 2)`` points (m); the first is the TE; the last may repeat it.
    name
        Label.
    n_panels
        If given, re-panel through a cubic spline with ``spacing`` (``"cosine"`` or ``"uniform"``
        in arc length on each surface); else use the points as nodes.
    """
    pts = check_array("xy", xy).copy()  # real and finite (complex points are refused)
    if pts.ndim != 2 or pts.shape[1] != 2 or pts.shape[0] < 8:
        raise InvalidParameterError("xy", f"array of shape {pts.shape}", "an (M, 2) array, M >= 8")
    if np.hypot(*(pts[0] - pts[-1])) > 1e-9 * np.ptp(pts[:, 0]):
        pts = np.vstack([pts, pts[:1]])
    area = 0.5 * np.sum(pts[:-1, 0] * pts[1:, 1] - pts[1:, 0] * pts[:-1, 1])
    if area < 0:
        pts = pts[::-1].copy()
    if n_panels is not None:
        n_panels = _check_panels(n_panels)
        spacing = _check_spacing(spacing, ("cosine", "uniform"))
        pts, _, _ = _resample(pts, n_panels, spacing)
    return Foil(nodes=pts, name=name)


def load_foil(
    path: str | Path,
    *,
    name: str | None = None,
    n_panels: int | None = None,
    spacing: str = "cosine",
) -> Foil:
    """Load a foil from a coordinate file.

    The format of ``validation/u2diif_pitch/von_mises.txt``: a first line with the number of points
    and the index of the LE point, then one ``x y`` pair per line from the TE over one surface to
    the LE and back along the other. A file without the header line (two columns throughout) is
    also accepted.
    """
    path = Path(path)
    if not path.is_file():
        raise InvalidParameterError("path", str(path), "an existing coordinate file")
    rows = [ln.split() for ln in read_text("path", path).splitlines() if ln.strip()]
    if not rows:
        raise InvalidParameterError("path", str(path), "a file of 'x y' lines (it is empty)")
    try:
        data = np.array([[float(v) for v in r[:2]] for r in rows])
    except (ValueError, IndexError):
        raise InvalidParameterError("path", str(path), "a file of 'x y' lines") from None
    first = rows[0]
    if len(first) >= 2 and float(first[0]).is_integer() and int(float(first[0])) == len(rows) - 1:
        data = data[1:]
    return foil_from_coordinates(data, name=name or path.stem, n_panels=n_panels, spacing=spacing)
