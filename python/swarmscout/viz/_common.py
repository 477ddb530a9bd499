"""Shared pieces of the viewers: frame selection, the coverage raster, the colours."""

from __future__ import annotations

import math

import numpy as np

from ..recording import Recording

#: Consistent colours across the animation, the HTML viewer and the diagnostic plots.
COLORS = {
    "bs": "#d62728",
    "drone": "#1f77b4",
    "target": "#ff7f0e",
    "detected": "#e31a1c",
    "route": "#e7298a",
    "coverage": "#2ca02c",
    "unreachable": "#9e9e9e",
    "ideal": "#000000",
    "detect": "#1f77b4",
    "notify": "#d62728",
}
#: The hop-count palette: Okabe and Ito's colour-blind-safe qualitative colours (Color Universal
#: Design, 2008), one per hop count, ``(name, hex)``; black and yellow, the two hardest to see as
#: thin lines on white, come last. Hop counts beyond the palette share its last colour.
HOP_PALETTE = (
    ("blue", "#0072b2"),
    ("orange", "#e69f00"),
    ("bluish green", "#009e73"),
    ("reddish purple", "#cc79a7"),
    ("sky blue", "#56b4e9"),
    ("vermilion", "#d55e00"),
    ("black", "#000000"),
    ("yellow", "#f0e442"),
)


def hop_colors(levels: int) -> list[tuple[str, str]]:
    """``(name, hex)`` of hop counts 1 to ``levels`` (at most the palette's length: the last
    colour stands for that many hops or more)."""
    return list(HOP_PALETTE[: max(1, min(levels, len(HOP_PALETTE)))])


def hop_cmap(levels: int):
    """A discrete colour map of ``levels`` hop counts (1 = linked to the BS), one
    ``HOP_PALETTE`` colour each (used with a ``BoundaryNorm`` of ``levels`` bins); the counts
    beyond the palette share its last colour (its "N+" entry), so ``levels`` is at most the
    palette's length."""
    from matplotlib import colors

    hexes = [h for _, h in HOP_PALETTE]
    # sized by the palette, not by the hop counts of the input
    return colors.ListedColormap(hexes[: max(1, min(levels, len(hexes)))], name="hops")


def select_frames(rec: Recording, max_frames: int = 300, every: int | None = None) -> np.ndarray:
    """Frame indices to render: every ``every``-th frame, or evenly spread to at most ``max_frames``.

    The last frame and the detection and notification frames are always included.
    """
    n = rec.n_frames
    step = every if every else max(1, math.ceil(n / max(max_frames, 2)))
    frames = set(range(0, n, step)) | {n - 1}
    for t in (rec.t_detect, rec.t_notify):
        if math.isfinite(t):
            frames.add(min(int(np.searchsorted(rec.times, t - 1e-9)), n - 1))  # first frame showing it
    return np.array(sorted(frames), dtype=np.int64)


def sensing_radius(rec: Recording) -> float:
    """Ground footprint of the sensing disc (m)."""
    r, h = float(rec.scenario.get("sensing_range", 500.0)), float(rec.scenario.get("altitude", 0.0) or 0.0)
    return math.sqrt(max(r * r - h * h, 0.0))


def bs_radius(rec: Recording) -> float:
    """Ground footprint of the drone-BS link range (m)."""
    r = rec.scenario.get("bs_range") or rec.scenario.get("comm_range", 1000.0)
    h = float(rec.scenario.get("altitude", 0.0) or 0.0)
    return math.sqrt(max(float(r) ** 2 - h * h, 0.0))


def coverage_first_time(rec: Recording, cells: int = 160, path_step: float | None = None) -> np.ndarray:
    """(cells, cells) raster: the time each cell centre first fell inside a sensing disc (inf: never).

    Row ``iy``, column ``ix``: the cell centred at ``((ix+0.5) L/cells, (iy+0.5) L/cells)``.
    Each drone's path is cut into chords of at most ``path_step`` metres (default r/10), and the
    entry time into each chord's swept disc (a capsule) is solved exactly.
    """
    side, r = rec.area_side, sensing_radius(rec)
    first = np.full((cells, cells), np.inf)
    stamp_coverage(first, rec.positions, rec.times, side, r, path_step)
    return first


def stamp_coverage(first: np.ndarray, positions: np.ndarray, times: np.ndarray, side: float, r: float,
                   path_step: float | None = None, *, start: bool = True) -> None:
    """Lower ``first`` (the raster of [`coverage_first_time`][swarmscout.viz._common.coverage_first_time]) to the
    time each cell centre first fell inside a sensing disc of radius ``r`` along the paths
    ``positions`` (frames, drones, 2) at ``times``: stamping a path piece by piece, frame pair
    by frame pair, gives the same raster every time it is done so (``start=False``: the first
    positions are already stamped, as the end of the piece before)."""
    cells = first.shape[0]
    step = path_step or r / 10.0
    c = (np.arange(cells) + 0.5) * side / cells
    for i in range(positions.shape[1]):
        p = positions[:, i]
        along = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(p, axis=0).T))])
        keys = np.unique(np.concatenate([
            np.searchsorted(along, np.arange(0.0, along[-1] + step, step)), [0, len(p) - 1]
        ]).clip(0, len(p) - 1))
        if start:
            _stamp_point(first, c, p[keys[0]], times[keys[0]], r, side / cells)
        for a, b in zip(keys[:-1], keys[1:]):
            _stamp_capsule(first, c, p[a], p[b], times[a], times[b], r, side / cells)


def _window(c: np.ndarray, lo: float, hi: float) -> slice:
    return slice(int(np.searchsorted(c, lo)), int(np.searchsorted(c, hi, side="right")))


def _stamp_point(first: np.ndarray, c: np.ndarray, p: np.ndarray, t: float, r: float, cell: float) -> None:
    sx, sy = _window(c, p[0] - r, p[0] + r), _window(c, p[1] - r, p[1] + r)
    inside = (c[sx][None, :] - p[0]) ** 2 + (c[sy][:, None] - p[1]) ** 2 <= r * r
    sub = first[sy, sx]
    sub[inside] = np.minimum(sub[inside], t)


def _stamp_capsule(first: np.ndarray, c: np.ndarray, a: np.ndarray, b: np.ndarray,
                   ta: float, tb: float, r: float, cell: float) -> None:
    lo, hi = np.minimum(a, b) - r, np.maximum(a, b) + r
    sx, sy = _window(c, lo[0], hi[0]), _window(c, lo[1], hi[1])
    wx = a[0] - c[sx][None, :]
    wy = a[1] - c[sy][:, None]
    d = b - a
    dd = float(d @ d)
    ww = wx * wx + wy * wy
    if dd == 0.0:
        s = np.where(ww <= r * r, 0.0, np.inf)
    else:
        wd = wx * d[0] + wy * d[1]
        disc = wd * wd - dd * (ww - r * r)
        root = (-wd - np.sqrt(np.maximum(disc, 0.0))) / dd
        s = np.where(ww <= r * r, 0.0, np.where((disc >= 0) & (root >= 0) & (root <= 1), root, np.inf))
    t = ta + s * (tb - ta)
    sub = first[sy, sx]
    np.minimum(sub, t, out=sub)


def covered_fraction(first: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Fraction of the raster covered by each time in ``times``."""
    flat = np.sort(first.ravel())
    return np.searchsorted(flat, np.asarray(times) + 1e-9, side="right") / flat.size


def hop_levels(rec: Recording) -> int:
    """Largest hop count in the recording (at least 1), for a shared colour scale."""
    return max(1, int(rec.hops.max(initial=1)))
