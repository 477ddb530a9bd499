"""Animate a recorded mission to GIF, MP4 or a self-contained HTML viewer."""

from __future__ import annotations

import math
import shutil
from collections.abc import Iterator
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import colors  # noqa: E402
from matplotlib.collections import EllipseCollection, LineCollection  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Circle, Patch, Rectangle  # noqa: E402

from ..errors import SwarmscoutError  # noqa: E402
from ..outputs import check_output  # noqa: E402
from ..recording import Recording  # noqa: E402
from ._common import COLORS, HOP_PALETTE, bs_radius, coverage_first_time, hop_cmap, hop_levels, select_frames, sensing_radius  # noqa: E402

FORMATS = (".gif", ".mp4", ".html")


def ffmpeg_available() -> bool:
    """Whether matplotlib can write MP4 (an ffmpeg binary, system or from imageio-ffmpeg)."""
    if shutil.which(matplotlib.rcParams["animation.ffmpeg_path"]) or shutil.which("ffmpeg"):
        return True
    try:  # imageio-ffmpeg ships a binary
        import imageio_ffmpeg

        matplotlib.rcParams["animation.ffmpeg_path"] = imageio_ffmpeg.get_ffmpeg_exe()
        return True
    except (ImportError, RuntimeError):
        return False


class MissionScene:
    """The matplotlib figure of one mission, redrawn frame by frame with [`draw`][swarmscout.viz.animate.MissionScene.draw]."""

    def __init__(self, rec: Recording, *, trail: float = 60.0, dpi: int = 80, cells: int = 160,
                 levels: int | None = None) -> None:
        self.rec, self.trail = rec, trail
        side, self.r = rec.area_side, sensing_radius(rec)
        self.first = coverage_first_time(rec, cells)
        most = levels or hop_levels(rec)  # hop counts on the colour bar (default: the recording's)
        self.levels = min(most, len(HOP_PALETTE))  # one colour per hop count; the last one for more
        self.cmap = hop_cmap(self.levels)
        self.norm = colors.BoundaryNorm(np.arange(0.5, self.levels + 1.5), self.levels, clip=True)
        self.fig, ax = plt.subplots(figsize=(7.2, 6.2), dpi=dpi, layout="constrained")
        self.ax = ax
        m = 0.03 * side
        ax.set(xlim=(-m, side + m), ylim=(-m, side + m), aspect="equal", xlabel="x (m)", ylabel="y (m)")
        ax.add_patch(Rectangle((0, 0), side, side, fill=False, lw=1.2, ec="black"))
        cov_cmap = colors.ListedColormap([COLORS["coverage"]]).with_extremes(bad=(0, 0, 0, 0))
        self.cov = ax.imshow(np.full(self.first.shape, np.nan), origin="lower", extent=(0, side, 0, side),
                             cmap=cov_cmap, vmin=0, vmax=1, alpha=0.22, interpolation="nearest", zorder=0)
        bs = rec.bs
        ax.add_patch(Circle(bs, bs_radius(rec), fill=False, ls="--", lw=1.0, ec=COLORS["bs"], alpha=0.7))
        ax.plot(*bs, marker="s", ms=9, color=COLORS["bs"], zorder=6)
        self.discs = EllipseCollection(2 * self.r, 2 * self.r, 0.0, units="xy", offsets=rec.positions[0],
                                       offset_transform=ax.transData, fc=COLORS["drone"], ec=COLORS["drone"],
                                       alpha=0.07, lw=0.6, zorder=1)
        ax.add_collection(self.discs)
        self.trails = LineCollection([], colors=COLORS["drone"], lw=0.9, alpha=0.45, zorder=2)
        self.links = LineCollection([], lw=1.6, zorder=3)
        ax.add_collection(self.trails)
        ax.add_collection(self.links)
        (self.route,) = ax.plot([], [], color=COLORS["route"], lw=5, alpha=0.9, solid_capstyle="round", zorder=2.5)
        self.drones = ax.scatter(*rec.positions[0].T, s=36, zorder=5, lw=0.5, ec="white")
        self.target = ax.scatter(*rec.target, marker="*", s=260, c=COLORS["target"], ec="black", lw=0.7, zorder=7)
        self.clock = ax.text(0.02, 0.975, "", transform=ax.transAxes, va="top", fontsize=12, family="monospace",
                             bbox=dict(fc="white", ec="0.7", alpha=0.85))
        self.events = ax.text(0.98, 0.025, "", transform=ax.transAxes, ha="right", va="bottom", fontsize=9.5,
                              bbox=dict(fc="white", ec="0.7", alpha=0.85))
        sm = plt.cm.ScalarMappable(norm=self.norm, cmap=self.cmap)
        cb = self.fig.colorbar(sm, ax=ax, shrink=0.75, ticks=range(1, self.levels + 1), pad=0.02)
        if most > self.levels:
            cb.set_ticklabels([str(h) for h in range(1, self.levels)] + [f"{self.levels}+"])
        cb.set_label("hops to the base station (grey: no route)")
        self.legend = ax.legend(handles=[
            Line2D([], [], marker="s", ls="", color=COLORS["bs"], label="base station (dashed: range)"),
            Line2D([], [], marker="o", ls="", mfc=COLORS["unreachable"], mec=COLORS["detected"], mew=2,
                   label="drone that knows"),
            Line2D([], [], marker="*", ls="", ms=12, color=COLORS["target"], mec="black", label="target"),
            Line2D([], [], color=COLORS["route"], lw=4, label="notification route"),
            Patch(fc=COLORS["coverage"], alpha=0.3, label="covered so far"),
        ], loc="upper right", fontsize=8, framealpha=0.85)
        n, dur = rec.n_drones, rec.times[-1]
        ax.set_title(f"{rec.scenario.get('planner', '?')} planner, {n} drones, seed {rec.seed} run {rec.run}, "
                     f"recorded to t = {dur:g} s", fontsize=11)

    def _hop_colors(self, hops: np.ndarray) -> np.ndarray:
        rgba = self.cmap(self.norm(np.maximum(hops, 1)))
        rgba[hops < 0] = colors.to_rgba(COLORS["unreachable"])
        return rgba

    def draw(self, frame: int) -> list:
        """Update every artist to ``frame``; returns them."""
        rec = self.rec
        t, p = rec.times[frame], rec.positions[frame]
        d = rec.decision_at_frame(frame)
        hops = rec.hops[d] if rec.n_decisions else np.full(rec.n_drones, -1)
        self.cov.set_data(np.where(self.first <= t, 1.0, np.nan))
        self.discs.set_offsets(p)
        lo = rec.frame_at(t - self.trail)
        stride = max(1, (frame - lo) // 60)
        idx = np.unique(np.r_[np.arange(lo, frame + 1, stride), frame])
        self.trails.set_segments(list(rec.positions[idx].transpose(1, 0, 2)) if len(idx) > 1 else [])
        pairs = rec.links_at(d) if rec.n_decisions else np.zeros((0, 2), int)
        near_bs = np.flatnonzero(hops == 1)
        segs = [p[pairs[:, 0]], p[pairs[:, 1]]]
        pair_level = np.maximum(hops[pairs[:, 0]], hops[pairs[:, 1]])  # linked drones: both -1 or both >= 1
        level = np.r_[pair_level, np.ones(len(near_bs), int)]  # drone-BS links are hop 1
        a = np.concatenate([segs[0], p[near_bs]])
        b = np.concatenate([segs[1], np.repeat(rec.bs[None], len(near_bs), 0)])
        self.links.set_segments(np.stack([a, b], 1))
        self.links.set_color(self._hop_colors(level))
        knows = rec.knowers[frame]
        self.drones.set_offsets(p)
        self.drones.set_facecolors(self._hop_colors(hops))
        self.drones.set_edgecolors(np.where(knows[:, None], colors.to_rgba(COLORS["detected"]), colors.to_rgba("white")))
        self.drones.set_linewidths(np.where(knows, 2.2, 0.5))
        present = rec.target_start <= t <= rec.target_end
        detected = math.isfinite(rec.t_detect) and t >= rec.t_detect
        self.target.set_visible(present)
        self.target.set_facecolor(COLORS["detected"] if detected else COLORS["target"])
        self.target.set_sizes([420 if detected else 260])
        lines = []
        if detected:
            lines.append(f"detected by drone {rec.detector} at t = {rec.t_detect:.1f} s")
        notified = math.isfinite(rec.t_notify) and t >= rec.t_notify
        if notified:
            kind = "immediately" if rec.immediate else "later"
            lines.append(f"BS notified {kind} at t = {rec.t_notify:.1f} s, {len(rec.route)} hop(s)")
            pn = rec.positions[rec.frame_at(rec.t_notify)]
            path = np.vstack([pn[rec.route], rec.bs[None]]) if len(rec.route) else np.zeros((0, 2))
            self.route.set_data(path[:, 0], path[:, 1])
            self.route.set_linewidth(9 if t - rec.t_notify < 0.05 * rec.times[-1] else 5)
        else:
            self.route.set_data([], [])
        self.events.set_text("\n".join(lines))
        self.events.set_visible(bool(lines))
        self.clock.set_text(f"t = {t:7.1f} s")
        return [self.cov, self.discs, self.trails, self.links, self.drones, self.target, self.route, self.clock]


    def render(self, frames: np.ndarray) -> Iterator[np.ndarray]:
        """Yield each frame as an (H, W, 3) uint8 image: static layers drawn once, the rest blitted."""
        dynamic = self.draw(int(frames[0])) + [self.events, self.legend]
        for a in dynamic:
            a.set_animated(True)
        canvas = self.fig.canvas
        canvas.draw()
        self.fig.set_layout_engine("none")  # freeze the layout: no per-frame constrained layout
        background = canvas.copy_from_bbox(self.fig.bbox)
        for f in frames:
            canvas.restore_region(background)
            for a in self.draw(int(f)) + [self.events, self.legend]:
                self.ax.draw_artist(a)
            yield np.asarray(canvas.buffer_rgba())[..., :3].copy()


def save_frame(rec: Recording, out_path: str | Path, t: float | None = None, *, trail: float = 60.0,
               dpi: int = 110) -> Path:
    """Save one frame (at time ``t``, default the notification or the end) as a PNG."""
    scene = MissionScene(rec, trail=trail, dpi=dpi)
    if t is None:
        t = rec.t_notify if math.isfinite(rec.t_notify) else rec.times[-1]
    frame = min(int(np.searchsorted(rec.times, t - 1e-9)), rec.n_frames - 1)  # first frame at or after t
    scene.draw(frame)
    scene.fig.savefig(out_path)
    plt.close(scene.fig)
    return Path(out_path)


def check_animation_options(out_path: str | Path, *, fps: int = 15, every: int | None = None,
                            max_frames: int | None = None, trail: float = 60.0, dpi: int = 80) -> Path:
    """The options of [`animate`][swarmscout.viz.animate.animate], checked before anything is simulated or rendered."""
    out = Path(out_path)
    suffix = out.suffix.lower()
    if suffix not in FORMATS:
        raise SwarmscoutError(f"cannot write `{out}`: unknown animation format `{suffix or '(none)'}`",
                              "use a file name ending in .gif, .mp4 or .html")
    if not out.parent.is_dir():
        raise SwarmscoutError(f"cannot write `{out}`: folder `{out.parent}` does not exist", "create it first, or write elsewhere")
    checks = (
        ("--fps", fps, isinstance(fps, int) and 1 <= fps <= 1000, "a whole number of frames per second from 1 to 1000"),
        ("--dpi", dpi, isinstance(dpi, int) and 10 <= dpi <= 600, "a whole number from 10 to 600"),
        ("--trail", trail, isinstance(trail, (int, float)) and math.isfinite(trail) and trail >= 0,
         "a finite number of seconds >= 0"),
        ("--max-frames", max_frames, max_frames is None or (isinstance(max_frames, int) and 2 <= max_frames <= 100_000),
         "a whole number from 2 to 100000"),
        ("every", every, every is None or (isinstance(every, int) and every >= 1), "a whole number >= 1"),
    )
    for name, value, ok, allowed in checks:
        if isinstance(value, bool) or not ok:
            raise SwarmscoutError(f"{name}: `{value}` is not allowed", f"{name} must be {allowed}")
    return out


def animate(rec: Recording, out_path: str | Path, *, fps: int = 15, every: int | None = None,
            max_frames: int | None = None, trail: float = 60.0, dpi: int = 80) -> Path:
    """Write ``rec`` as ``.gif`` (pillow), ``.mp4`` (ffmpeg, if installed) or ``.html`` (viewer).

    At most ``max_frames`` frames are rendered (default 300 for GIF/MP4, 1000 for HTML), or every
    ``every``-th frame; ``trail`` is the length of the drone trails (s).
    """
    out = check_animation_options(out_path, fps=fps, every=every, max_frames=max_frames, trail=trail, dpi=dpi)
    check_output(out, "-o/--output")
    suffix = out.suffix.lower()
    if suffix == ".html":
        from .html import write_html

        limit = max_frames or (1000 if every is None else math.ceil(rec.n_frames / every))
        return write_html(rec, out, max_frames=limit, fps=fps, trail=trail)
    if suffix == ".mp4" and not ffmpeg_available():
        raise SwarmscoutError("cannot write MP4: no ffmpeg encoder is installed",
                              "install ffmpeg (apt-get install ffmpeg, or pip install imageio-ffmpeg); "
                              "GIF (-o mission.gif) and HTML (-o mission.html) work without it")
    frames = select_frames(rec, max_frames or 300, every)
    scene = MissionScene(rec, trail=trail, dpi=dpi)
    try:
        images = scene.render(frames)
        (_write_gif if suffix == ".gif" else _write_mp4)(images, out, fps)
    finally:
        plt.close(scene.fig)
    return out


def _write_gif(images: Iterator[np.ndarray], out: Path, fps: int) -> None:
    from PIL import Image

    first = Image.fromarray(next(images))
    palette = first.quantize(colors=160, method=Image.Quantize.MEDIANCUT)
    quant = lambda im: im.quantize(palette=palette, dither=Image.Dither.NONE)  # noqa: E731
    rest = [quant(Image.fromarray(a)) for a in images]
    quant(first).save(out, save_all=True, append_images=rest, duration=int(round(1000 / fps)), loop=0)


def _write_mp4(images: Iterator[np.ndarray], out: Path, fps: int) -> None:
    import subprocess

    first = next(images)
    h, w = first.shape[:2]
    cmd = [matplotlib.rcParams["animation.ffmpeg_path"] if shutil.which(matplotlib.rcParams["animation.ffmpeg_path"])
           else "ffmpeg", "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{w}x{h}",
           "-r", str(fps), "-i", "-", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
           "-pix_fmt", "yuv420p", str(out)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        for a in [first, *images]:
            proc.stdin.write(np.ascontiguousarray(a).tobytes())
        proc.stdin.close()
    except BrokenPipeError:
        pass
    if proc.wait() != 0:
        raise SwarmscoutError(f"ffmpeg failed writing `{out}`: {proc.stderr.read().decode(errors='replace')[-400:]}",
                              "GIF (-o mission.gif) and HTML (-o mission.html) work without ffmpeg")
