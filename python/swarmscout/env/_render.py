"""Frames of an environment's episode: the decision instants so far drawn with the viewer's
scene ([`swarmscout.viz.animate.MissionScene`][swarmscout.viz.animate.MissionScene])."""

from __future__ import annotations

import math
import os
from typing import Any

import numpy as np

from ..recording import Recording


class History:
    """The full state of one mission at each decision instant of its episode."""

    def __init__(self, scenario: dict[str, Any], seed: int, run: int) -> None:
        self.scenario, self.seed, self.run = scenario, seed, run
        self.snaps: list[dict[str, Any]] = []
        self.record: dict[str, Any] = {}
        #: Steps so far, and whether every one of them played back the planner's headings.
        self.steps = 0
        self.by_planner = True

    def add(self, snap: dict[str, Any], record: dict[str, Any], by_planner: bool | None = None) -> None:
        """Keep the state after a reset (``by_planner`` None) or a step (whether its headings
        were the planner's, every drone's)."""
        self.snaps.append(snap)
        self.record = record
        if by_planner is not None:
            self.steps += 1
            self.by_planner &= by_planner

    def steered_by(self) -> str:
        """Who chose the headings of this episode: ``"the <planner> planner"`` when every
        step so far played back the planner's headings, ``"the agents"`` otherwise."""
        if not self.steps:
            return "no step yet"
        return f"steered by the {self.scenario.get('planner', '?')} planner" if self.by_planner else "steered by the agents"

    def title(self) -> str:
        return (f"{self.steered_by()}, {len(self.snaps[-1]['x'])} drones, seed {self.seed} run {self.run}")

    def recording(self) -> Recording:
        s = self.snaps
        links = [x["links"] for x in s]
        offsets = np.r_[0, np.cumsum([len(x) for x in links])]
        rec = self.record
        t_detect = float(rec["t_detect"][0])
        t_notify = float(rec["t_notify"][0])
        start = s[-1]["target_start"]
        return Recording(
            scenario=self.scenario, seed=self.seed, run=self.run,
            times=np.array([x["time"] for x in s]),
            positions=np.stack([np.stack([x["x"], x["y"]], -1) for x in s]),
            headings=np.stack([x["heading"] for x in s]),
            decision_frames=np.arange(len(s)),
            hops=np.stack([x["hops"] for x in s]).astype(np.int32),
            link_offsets=offsets,
            links=np.concatenate(links) if links else np.zeros((0, 2), np.int64),
            target=np.array(s[-1]["target"]),
            target_start=start,
            t_detect=start + t_detect if math.isfinite(t_detect) else math.nan,
            detector=int(rec["detector"][0]),
            t_notify=start + t_notify if math.isfinite(t_notify) else math.nan,
            immediate=bool(rec["immediate"][0]),
            knowers=np.stack([x["knows"] for x in s]),
        )


class Frames:
    """The frames of one environment's episodes, drawn into one figure per episode: the
    layers that do not change (area, base station, colour bar, legend, title) drawn once, the
    drones, links, trails, coverage and clock redrawn over them (matplotlib's Agg canvas), the
    coverage raster stamped one decision period at a time."""

    def __init__(self, dpi: int = 80) -> None:
        self.dpi = dpi
        self.history: History | None = None
        self.scene: Any = None
        self.stamped = 0
        self.title = ""
        self.background: Any = None

    def _cover_pixels(self, scene: Any, side: float) -> None:
        """The frame's pixels inside the area and the coverage cell under each (rows top
        down, as the canvas buffer holds them)."""
        from matplotlib import colors

        from ..viz._common import COLORS

        height = scene.fig.canvas.get_width_height()[1]
        (x0, y0), (x1, y1) = scene.ax.transData.transform([(0.0, 0.0), (side, side)])
        cols = np.arange(int(np.ceil(x0)), int(np.floor(x1)))
        rows = np.arange(int(np.ceil(height - y1)), int(np.floor(height - y0)))
        cells = scene.first.shape[0]
        cx = np.clip(((cols + 0.5 - x0) / (x1 - x0) * cells).astype(int), 0, cells - 1)
        cy = np.clip(((height - rows - 0.5 - y0) / (y1 - y0) * cells).astype(int), 0, cells - 1)
        self.window = (slice(rows[0], rows[-1] + 1), slice(cols[0], cols[-1] + 1), np.ix_(cy, cx))
        # alpha 0.22 in 1/256ths: pixel = (pixel * 200 + colour * 56) >> 8
        self.tint = (np.array(colors.to_rgb(COLORS["coverage"])) * 255.0 * 56).astype(np.uint16)

    def _paint_coverage(self, buf: np.ndarray, covered: np.ndarray) -> None:
        """Tint the covered cells' pixels with the coverage colour (alpha 0.22, as drawn in
        the animations)."""
        rows, cols, cells = self.window
        region = buf[rows, cols, :3]
        tinted = ((region.astype(np.uint16) * 200 + self.tint) >> 8).astype(np.uint8)
        np.copyto(region, tinted, where=covered[cells][..., None])

    def close(self) -> None:
        if self.scene is not None:
            import matplotlib.pyplot as plt

            plt.close(self.scene.fig)
        self.scene, self.history, self.background = None, None, None

    def frame(self, history: History) -> np.ndarray:
        """The last decision instant of ``history`` as an (H, W, 3) uint8 image."""
        from ..viz._common import HOP_PALETTE, stamp_coverage
        from ..viz.animate import MissionScene

        rec = history.recording()
        if history is not self.history or self.scene is None:
            self.close()
            self.scene = MissionScene(rec, dpi=self.dpi, levels=len(HOP_PALETTE))
            self.history, self.stamped, self.title = history, 1, ""
            self.scene.first = np.full(self.scene.first.shape, np.inf)
            stamp_coverage(self.scene.first, rec.positions[:1], rec.times[:1], rec.area_side, self.scene.r)
        scene = self.scene
        scene.rec = rec
        while self.stamped < rec.n_frames:  # the path of each decision period, once
            k = self.stamped
            stamp_coverage(scene.first, rec.positions[k - 1:k + 1], rec.times[k - 1:k + 1], rec.area_side, scene.r,
                           start=False)
            self.stamped += 1
        canvas = scene.fig.canvas
        dynamic = [a for a in scene.draw(rec.n_frames - 1) if a is not scene.cov] + [scene.events]
        title = history.title()
        if title != self.title:
            scene.ax.set_title(title, fontsize=11)
            scene.cov.set_visible(False)  # painted into the frame below, not resampled by matplotlib
            for a in dynamic:
                a.set_animated(True)
            canvas.draw()
            scene.fig.set_layout_engine("none")  # the layout is fixed from now on
            self.background = canvas.copy_from_bbox(scene.fig.bbox)
            self.title = title
            self._cover_pixels(scene, rec.area_side)
        canvas.restore_region(self.background)
        self._paint_coverage(np.asarray(canvas.buffer_rgba()), scene.first <= rec.times[-1])
        for a in dynamic:
            scene.ax.draw_artist(a)
        return np.asarray(canvas.buffer_rgba())[..., :3].copy()


def show(image: np.ndarray, state: dict[str, Any]) -> None:
    """Show ``image`` in a window when there is a display and an interactive matplotlib
    backend; on a headless machine do nothing."""
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        return
    import matplotlib
    import matplotlib.pyplot as plt

    if matplotlib.get_backend().lower() in ("agg", "pdf", "ps", "svg", "cairo", "template"):
        return
    if state.get("broken"):
        return
    try:
        if "im" not in state:
            fig, ax = plt.subplots()
            ax.set_axis_off()
            state["im"] = ax.imshow(image)
            plt.show(block=False)
        else:
            state["im"].set_data(image)
        plt.pause(0.001)
    except Exception:  # noqa: BLE001 - a window that cannot open must not stop the episode
        state["broken"] = True


class Rendering:
    """What the single-mission environments share: the episode's record and its frames. Needs
    ``self._m`` (a [`Missions`][swarmscout.env._common.Missions] of one mission), ``self._history``,
    ``self._window`` and ``self.render_mode``."""

    _m: Any
    _history: History | None
    _window: dict[str, Any]
    render_mode: str | None

    def record(self) -> Any:
        """The episode's record so far: one row of ``simulate``'s table."""
        from .. import engine

        return engine.frame(self._m.v.record(0))

    def _remember(self, stepped: bool = False) -> None:
        if self._history is not None:
            by_planner = bool(self._m.by_planner[0]) if stepped else None
            self._history.add(self._m.v.snapshot(0), self._m.v.record(0), by_planner)

    def render(self) -> np.ndarray | None:
        """An RGB frame (H, W, 3) of the last decision instant (``rgb_array``); ``human``
        shows it in a window when there is a display, and does nothing otherwise."""
        from ..errors import ActionError

        if self.render_mode is None:
            import gymnasium

            gymnasium.logger.warn("render() without a render_mode: pass render_mode='rgb_array' or 'human'")
            return None
        if self._history is None or not self._history.snaps:
            raise ActionError("render: no episode yet", "call reset() first")
        frames = self.__dict__.setdefault("_frames", Frames())
        image = frames.frame(self._history)
        if self.render_mode == "human":
            show(image, self._window)
            return None
        return image

    def close(self) -> None:
        """Closes the window of ``human`` rendering, if one was opened, and the figure."""
        self._window.clear()
        frames = self.__dict__.pop("_frames", None)
        if frames is not None:
            frames.close()

    def __getstate__(self) -> dict[str, Any]:
        """Copies and pickles carry the episode (the engine's state, the frames' history),
        not the figure or the window (the copy draws its own)."""
        state = self.__dict__.copy()
        state.pop("_frames", None)
        state["_window"] = {}
        return state
