"""An animation of the whole mission, rendered offscreen with MuJoCo's own renderer.

Frames are the simulation states recorded during the run (``StateRecorder``), replayed into
a fresh ``MjData`` after it, so rendering never slows the run being measured. Needs an
offscreen OpenGL: ``MUJOCO_GL=osmesa`` with the system's OSMesa library (Debian:
``libosmesa6``), or EGL; the command line sets ``MUJOCO_GL=osmesa`` when there is no display.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from numpy.typing import NDArray


class VideoUnavailableError(RuntimeError):
    """Offscreen rendering or video encoding is not available on this machine."""


@dataclass
class StateRecorder:
    """Keeps ``qpos`` every ``interval_s`` of simulated time (call ``maybe_record`` each step)."""

    interval_s: float = 0.25
    states: list[NDArray[np.float64]] = field(default_factory=list)
    _next_t: float = 0.0

    def maybe_record(self, t: float, qpos: NDArray[np.float64]) -> None:
        """Record ``qpos`` if the next frame time has come."""
        if t + 1e-9 >= self._next_t:
            self.states.append(qpos.copy())
            self._next_t = t + self.interval_s


@dataclass(frozen=True)
class VideoSettings:
    """Frame size [px], playback rate [frames/s] and the chase camera [m, deg]."""

    width: int = 640
    height: int = 360
    fps: int = 24
    distance_m: float = 5.5
    elevation_deg: float = -22.0
    azimuth_offset_deg: float = 140.0
    """Camera azimuth relative to the rover's initial heading (behind and to its left)."""


def _camera(model: mujoco.MjModel, body: int, heading: float, s: VideoSettings) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    cam.trackbodyid = body
    cam.distance = s.distance_m
    cam.elevation = s.elevation_deg
    cam.azimuth = math.degrees(heading) + s.azimuth_offset_deg
    return cam


def render_video(
    model: mujoco.MjModel,
    states: list[NDArray[np.float64]],
    out: Path,
    track_body: int,
    heading_rad: float,
    settings: VideoSettings | None = None,
    on_frame: Callable[[], None] | None = None,
) -> Path:
    """Render ``states`` (one ``qpos`` each) to an H.264 MP4 at ``out``; returns ``out``.
    ``on_frame()`` is called after each frame is written (a progress bar's tick)."""
    s = settings or VideoSettings()
    try:
        import imageio.v2 as imageio
    except ImportError as err:  # pragma: no cover - a declared dependency
        raise VideoUnavailableError(f"video encoding unavailable: {err}") from None
    try:
        renderer = mujoco.Renderer(model, s.height, s.width)
    except Exception as err:
        raise VideoUnavailableError(
            f"offscreen rendering unavailable ({err}); install OSMesa (Debian: libosmesa6) "
            "and set MUJOCO_GL=osmesa"
        ) from None
    data = mujoco.MjData(model)
    cam = _camera(model, track_body, heading_rad, s)
    try:
        with imageio.get_writer(
            out, fps=s.fps, codec="libx264", quality=7, macro_block_size=8
        ) as writer:
            append: Any = writer.append_data  # type: ignore[attr-defined]
            for qpos in states:
                data.qpos[:] = qpos
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, cam)
                append(renderer.render())
                if on_frame is not None:
                    on_frame()
    finally:
        renderer.close()
    return out
