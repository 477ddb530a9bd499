"""A self-contained HTML viewer of one recording: canvas + vanilla JS, data embedded as JSON.

The file needs no server and no network: open it in a browser. It has play/pause, a scrubber
(``#scrubber``), a speed selector, layer toggles and a clock, and exposes
``window.swarmscout = {frame, setFrame(i), nFrames}`` for tests. Opening it with the URL hash
``#selftest`` runs a small self test and writes its result as JSON into ``#selftest-result``.
"""

from __future__ import annotations

import html
import json
import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import SwarmscoutError
from ..outputs import check_output
from ..recording import Recording
from ._common import COLORS, bs_radius, coverage_first_time, hop_colors, hop_levels, select_frames, sensing_radius
from ._viewer_template import TEMPLATE

SPEEDS = (1, 2, 5, 10, 20, 50, 100, 200, 500, 1000)


def _num(v: float) -> float | None:
    return None if not math.isfinite(v) else round(float(v), 3)


def viewer_data(rec: Recording, *, max_frames: int = 1000, trail: float = 60.0, cells: int = 160) -> dict[str, Any]:
    """The JSON-ready data the viewer draws: subsampled frames, quantised positions, events."""
    frames = select_frames(rec, max_frames)
    side = rec.area_side
    scale = side / 20000.0  # positions quantised to 1/20000 of the side
    pos = np.rint(rec.positions[frames] / scale).astype(np.int64)
    heads = np.rint(np.degrees(rec.headings[frames]) % 360).astype(np.int64)
    dec_of_frame = np.array([rec.decision_at_frame(int(f)) for f in frames]) if rec.n_decisions else np.zeros(0, int)
    used, dec_index = np.unique(dec_of_frame, return_inverse=True)
    decisions = [{"hops": rec.hops[d].tolist(), "links": rec.links_at(int(d)).ravel().tolist()} for d in used]
    knows = rec.knowers[frames]
    know_from = [int(np.argmax(knows[:, i])) if knows[:, i].any() else -1 for i in range(rec.n_drones)]
    first = coverage_first_time(rec, cells)
    ftimes = rec.times[frames]
    first_frame = np.searchsorted(ftimes, first.ravel() - 1e-9, side="left")  # first shown frame with t >= cover
    first_frame = np.where(np.isfinite(first.ravel()), first_frame, -1)
    levels = hop_levels(rec)
    palette = hop_colors(levels)
    t_end = float(rec.times[-1])
    default_speed = min(SPEEDS, key=lambda s: abs(math.log(s / max(t_end / 40.0, 1e-9))))
    route_pos: list[float] = []
    if math.isfinite(rec.t_notify) and len(rec.route):
        pn = rec.positions[rec.frame_at(rec.t_notify)][rec.route]
        route_pos = [round(float(v), 2) for v in np.vstack([pn, rec.bs[None]]).ravel()]
    return {
        "title": f"{rec.scenario.get('planner', '?')} planner, {rec.n_drones} drones, seed {rec.seed} run {rec.run}",
        "side": side, "r": sensing_radius(rec), "bs": rec.bs.tolist(), "bsRange": bs_radius(rec),
        "n": rec.n_drones, "scale": scale, "times": [round(float(t), 3) for t in ftimes],
        "pos": pos.reshape(len(frames), -1).tolist(), "head": heads.tolist(),
        "dec": dec_index.tolist(), "decisions": decisions, "knowFrom": know_from,
        "cells": cells, "coverFrom": first_frame.tolist(), "trail": trail,
        "target": rec.target.tolist(), "targetStart": _num(rec.target_start), "targetEnd": _num(rec.target_end),
        "tDetect": _num(rec.t_detect), "detector": int(rec.detector), "tNotify": _num(rec.t_notify),
        "immediate": bool(rec.immediate), "route": rec.route.tolist(), "routePos": route_pos,
        "levels": levels, "palette": [h for _, h in palette], "paletteNames": [name for name, _ in palette],
        "colors": COLORS, "speeds": list(SPEEDS), "speed": default_speed,
    }


def render_html(rec: Recording, **kwargs: Any) -> str:
    """The viewer page as one string."""
    data = script_json(viewer_data(rec, **kwargs))
    title = html.escape(f"swarmscout mission: seed {rec.seed}, run {rec.run}")
    # one pass, so that neither filling can put a placeholder into the other
    return re.sub("__TITLE__|__DATA__", lambda m: title if m[0] == "__TITLE__" else data, TEMPLATE)


#: What JSON embedded in a ``<script>`` element must not hold as such: ``<`` and ``>`` (which
#: could end the element or open a comment, ``</script>``, ``<!--``), ``&``, and the two line
#: separators older JavaScript did not take in strings. JSON reads each ``\\uXXXX`` back as it was.
_SCRIPT_ESCAPES = {c: f"\\u{ord(c):04x}" for c in "<>&\u2028\u2029"}


def script_json(value: Any) -> str:
    """``value`` as JSON safe to put inside a ``<script>`` element, whatever its strings hold."""
    text = json.dumps(value, separators=(",", ":"), allow_nan=False)
    return text.translate(str.maketrans(_SCRIPT_ESCAPES))


def write_html(rec: Recording, out_path: str | Path, *, max_frames: int = 1000, fps: int = 15,
               trail: float = 60.0) -> Path:
    """Write the viewer of ``rec`` to ``out_path`` (``fps`` is unused: the viewer plays in sim time)."""
    out = Path(out_path)
    if out.suffix.lower() != ".html":
        raise SwarmscoutError(f"cannot write `{out}` as a viewer", "use a file name ending in .html")
    check_output(out, "-o/--output")
    out.write_text(render_html(rec, max_frames=max_frames, trail=trail), encoding="utf-8")
    return out
