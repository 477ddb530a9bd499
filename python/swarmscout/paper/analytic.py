"""Analytic baselines of the model (docs/model.md section 9).

Pure numpy; every function is vectorised over its array arguments. Lengths are in
metres, times in seconds, speeds in metres per second, areas in square metres.

>>> round(float(ideal_mobile(0.0, 6)), 4)  # Eq. (1) at t = 0: the static value
0.2551
>>> round(float(static_border_corrected(6)), 3)
0.236
>>> round(float(reachability_bound(300.0)), 4)  # pi / 4
0.7854
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "clipped_disc_area",
    "ideal_mobile",
    "reachability_bound",
    "static_border_corrected",
    "static_eq1",
]


def ideal_mobile(
    t: ArrayLike,
    drones: ArrayLike,
    sensing_range: float = 500.0,
    mean_speed: float = 5.0,
    area_side: float = 4000.0,
) -> NDArray[np.float64]:
    """Detection probability of the ideal mobile network, the paper's Eq. (1).

    ``P_cm(t) = 1 - exp(-N (pi r^2 + 2 r E[V] t) / A)`` with ``A = L^2``.

    Args:
        t: elapsed time (s), scalar or array (broadcast with ``drones``).
        drones: number of drones N (count), scalar or array.
        sensing_range: sensing radius r (m).
        mean_speed: mean drone speed E[V] (m/s): V for a fixed speed, V_m / 2 for U[0, V_m].
        area_side: side L of the square area (m).

    Returns:
        The probability (dimensionless), as a numpy array (0-d for scalar input).

    >>> np.round(ideal_mobile([0.0, 300.0], 6), 4)
    array([0.2551, 0.5756])
    """
    t = np.asarray(t, dtype=float)
    n = np.asarray(drones, dtype=float)
    r = float(sensing_range)
    swept = math.pi * r * r + 2.0 * r * float(mean_speed) * t
    return -np.expm1(-n * swept / (float(area_side) ** 2))


def static_eq1(drones: ArrayLike, sensing_range: float = 500.0, area_side: float = 4000.0) -> NDArray[np.float64]:
    """Static random network by Eq. (1) at t = 0 (ignores the border).

    ``1 - exp(-N pi r^2 / A)``; arguments as in [`ideal_mobile`][swarmscout.paper.analytic.ideal_mobile].

    >>> np.round(static_eq1([6, 26], 500.0, 4000.0), 3)
    array([0.255, 0.721])
    """
    return ideal_mobile(0.0, drones, sensing_range=sensing_range, mean_speed=0.0, area_side=area_side)


def _quadrant_area(a: NDArray[np.float64], b: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
    """Signed area of the disc of radius r (centred at 0) inside [0, a] x [0, b] (m^2).

    For negative ``a`` or ``b`` the rectangle is [a, 0] (or [b, 0]) and the sign flips, so
    that the area of any axis-aligned rectangle is an inclusion-exclusion of four terms.
    """
    sign = np.sign(a) * np.sign(b)
    a = np.minimum(np.abs(a), r)
    b = np.minimum(np.abs(b), r)
    inside = a * a + b * b <= r * r  # the rectangle's far corner is in the disc
    # Otherwise: columns u in [0, u_star] are cut by v = b, the rest by the circle.
    u_star = np.sqrt(np.maximum((r - b) * (r + b), 0.0))
    u_star = np.minimum(u_star, a)

    def primitive(u: NDArray[np.float64]) -> NDArray[np.float64]:
        # integral_0^u sqrt(r^2 - s^2) ds for 0 <= u <= r; asin(u / r) written as an atan2 of
        # well-conditioned terms, as asin is ill-conditioned near u = r
        root = np.sqrt(np.maximum((r - u) * (r + u), 0.0))
        return 0.5 * (u * root + r * r * np.arctan2(u, root))

    cut = b * u_star + primitive(a) - primitive(u_star)
    return sign * np.where(inside, a * b, cut)


def clipped_disc_area(x: ArrayLike, y: ArrayLike, r: ArrayLike, area_side: float = 4000.0) -> NDArray[np.float64]:
    """Area of the disc of radius r around (x, y) that lies inside the square [0, L]^2 (m^2).

    Exact closed form (inclusion-exclusion of four disc-quadrant areas). The centre may
    lie anywhere, also outside the square. Vectorised: x, y, r broadcast together.

    >>> L = 4000.0
    >>> bool(np.isclose(clipped_disc_area(2000, 2000, 500, L), np.pi * 500**2))
    True
    >>> bool(np.isclose(clipped_disc_area(0, 0, 500, L), np.pi * 500**2 / 4))
    True
    >>> bool(np.isclose(clipped_disc_area(0, 2000, 500, L), np.pi * 500**2 / 2))
    True
    """
    x, y, r = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (x, y, r)))
    side = float(area_side)
    x0, x1 = -x, side - x  # the square relative to the centre
    y0, y1 = -y, side - y
    area = (
        _quadrant_area(x1, y1, r)
        - _quadrant_area(x0, y1, r)
        - _quadrant_area(x1, y0, r)
        + _quadrant_area(x0, y0, r)
    )
    return np.maximum(area, 0.0)


def _panel_nodes(side: float, breaks: list[float], nodes: int) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Gauss-Legendre nodes and weights on [0, side], one panel between consecutive breaks."""
    g, w = np.polynomial.legendre.leggauss(nodes)
    cuts = sorted({0.0, side, *(b for b in breaks if 0.0 < b < side)})
    xs, ws = [], []
    for lo, hi in zip(cuts[:-1], cuts[1:]):
        half = 0.5 * (hi - lo)
        xs.append(lo + half * (g + 1.0))
        ws.append(half * w)
    return np.concatenate(xs), np.concatenate(ws)


def static_border_corrected(
    drones: ArrayLike,
    sensing_range: float = 500.0,
    area_side: float = 4000.0,
    grid: int = 64,
) -> NDArray[np.float64]:
    """Detection probability of a static uniform random network, border-corrected.

    ``E_X[1 - (1 - a(X)/A)^N]`` for a target X uniform in the square, with ``a(X)`` the
    sensing disc around X clipped to the square ([`clipped_disc_area`][swarmscout.paper.analytic.clipped_disc_area]) and ``A = L^2``.
    Computed by tensor Gauss-Legendre quadrature over a quarter of the square (symmetry),
    with panels split where ``a`` has kinks (at r, L - r); ``grid`` is the number of nodes per
    panel and axis. With the default the paper's values agree to 1e-8 with grid = 400.

    Args:
        drones: number of drones N (count), scalar or array.
        sensing_range: sensing radius r (m).
        area_side: side L of the square (m).
        grid: Gauss-Legendre nodes per panel and axis (count).

    Returns:
        The probability (dimensionless), shaped like ``drones``.

    >>> np.round(static_border_corrected([6, 26]), 3)
    array([0.236, 0.682])
    """
    side = float(area_side)
    r = float(sensing_range)
    half = side / 2.0
    xs, ws = _panel_nodes(half, [r, side - r, r / math.sqrt(2.0)], grid)
    gx, gy = np.meshgrid(xs, xs, indexing="ij")
    weight = np.outer(ws, ws) / (half * half)  # uniform density on the quarter square
    frac = (clipped_disc_area(gx, gy, r, side) / (side * side)).ravel()
    weight = weight.ravel()
    n = np.asarray(drones, dtype=float)
    miss = np.power.outer(1.0 - frac, n)  # shape (points, *n.shape)
    return np.tensordot(weight, 1.0 - miss, axes=(0, 0))


def reachability_bound(
    t_d: ArrayLike,
    speed: float = 5.0,
    sensing_range: float = 500.0,
    area_side: float = 4000.0,
) -> NDArray[np.float64]:
    """Upper bound on p_detect(t_d) for drones that all leave from the centre.

    ``P(|X - centre| <= V t_d + r)`` for X uniform in the square, exact (the clipped disc
    area divided by L^2). Independent of the number of drones.

    Args:
        t_d: target duration (s), scalar or array.
        speed: maximum drone speed V (m/s).
        sensing_range: sensing radius r (m).
        area_side: side L of the square (m).

    >>> round(float(reachability_bound(300.0)), 6) == round(math.pi / 4, 6)
    True
    >>> float(reachability_bound(1e6))
    1.0
    """
    side = float(area_side)
    radius = float(speed) * np.asarray(t_d, dtype=float) + float(sensing_range)
    return np.minimum(clipped_disc_area(side / 2.0, side / 2.0, radius, side) / (side * side), 1.0)
