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

    def add(self, snap: dict[str, Any], record: dict[str, Any]) -> None:
        self.snaps.append(snap)
        self.record = record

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


def frame(history: History, dpi: int = 80) -> np.ndarray:
    """The last decision instant of ``history`` as an (H, W, 3) uint8 image."""
    import matplotlib.pyplot as plt

    from ..viz.animate import MissionScene

    rec = history.recording()
    scene = MissionScene(rec, dpi=dpi)
    try:
        scene.draw(rec.n_frames - 1)
        scene.fig.canvas.draw()
        return np.asarray(scene.fig.canvas.buffer_rgba())[..., :3].copy()
    finally:
        plt.close(scene.fig)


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

    def _remember(self) -> None:
        if self._history is not None:
            self._history.add(self._m.v.snapshot(0), self._m.v.record(0))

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
        image = frame(self._history)
        if self.render_mode == "human":
            show(image, self._window)
            return None
        return image

    def close(self) -> None:
        """Closes the window of ``human`` rendering, if one was opened."""
        self._window.clear()
