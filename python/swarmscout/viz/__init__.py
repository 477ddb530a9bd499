"""Seeing a mission: animations (GIF/MP4), a self-contained HTML viewer, diagnostic plots.

>>> from swarmscout.recording import synthetic_recording
>>> from swarmscout.viz import animate
>>> animate(synthetic_recording(), "mission.gif")  # doctest: +SKIP
"""

from __future__ import annotations

from .animate import animate, ffmpeg_available, save_frame

__all__ = ["animate", "ffmpeg_available", "save_frame"]
