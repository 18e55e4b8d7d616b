"""Optional video of a run: offscreen frames, encoded to MP4 by whatever is installed.

Nothing here is required: without an offscreen OpenGL context (``MUJOCO_GL=egl`` or ``osmesa``)
or without an encoder (``ffmpeg`` on PATH, or ``imageio``) :meth:`OffscreenVideo.finish` reports
why no video was written instead of failing the run.
"""

from __future__ import annotations

import shutil
import subprocess
import warnings
from pathlib import Path
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from gaitlib.sim.errors import SimulationError

if TYPE_CHECKING:
    from gaitlib.sim.world import World


def write_mp4(path: Path, frames: list[np.ndarray], fps: float) -> None:
    """Encode RGB ``frames`` (H × W × 3, uint8) into ``path``.

    Raises:
        SimulationError: there are no frames or no encoder (ffmpeg or imageio) is available.
    """
    if not frames:
        raise SimulationError("no frames were rendered")
    height, width = frames[0].shape[:2]
    ffmpeg = shutil.which("ffmpeg")
    if ffmpeg is not None:
        cmd = [
            ffmpeg, "-y", "-loglevel", "error", "-f", "rawvideo", "-pix_fmt", "rgb24",
            "-s", f"{width}x{height}", "-r", f"{fps:g}", "-i", "-",
            "-pix_fmt", "yuv420p", "-vcodec", "libx264", str(path),
        ]  # fmt: skip
        proc = subprocess.run(cmd, input=b"".join(f.tobytes() for f in frames), capture_output=True)
        if proc.returncode != 0:
            raise SimulationError(f"ffmpeg failed: {proc.stderr.decode(errors='replace').strip()}")
        return
    try:
        import imageio.v2 as imageio
    except ImportError:
        raise SimulationError(
            "no MP4 encoder: install ffmpeg or `pip install imageio[ffmpeg]`"
        ) from None
    imageio.mimwrite(path, frames, fps=fps)


class OffscreenVideo:
    """Offscreen frames at 30 fps of a camera tracking the pelvis, encoded when the run ends."""

    FPS = 30.0

    def __init__(self, world: World, path: Path) -> None:
        self._world = world
        self._path = path
        self._frames: list[np.ndarray] = []
        self._next = 0.0
        self._reason: str | None = None
        self._renderer = None
        try:
            with warnings.catch_warnings():  # GLFW warns before failing without a display
                warnings.simplefilter("ignore")
                self._renderer = mujoco.Renderer(world.model, 480, 640)
        except Exception as err:  # no GL context: EGL/OSMesa/GLFW all raise differently
            self._reason = (
                f"no offscreen OpenGL context ({type(err).__name__}: {err}); "
                "set MUJOCO_GL=egl or osmesa"
            )
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self._camera.trackbodyid = world.pelvis
        self._camera.distance = 3.0
        self._camera.azimuth = -90.0  # from the robot's right, x to the right of the image
        self._camera.elevation = -10.0

    def maybe_capture(self, t: float) -> None:
        if self._renderer is None or t < self._next:
            return
        self._next += 1.0 / self.FPS
        self._renderer.update_scene(self._world.data, self._camera)
        self._frames.append(self._renderer.render().copy())

    def finish(self) -> dict:
        if self._renderer is None:
            return {"written": False, "reason": self._reason}
        self._renderer.close()
        try:
            write_mp4(self._path, self._frames, self.FPS)
        except SimulationError as err:
            return {"written": False, "reason": str(err)}
        return {"written": True, "path": str(self._path), "frames": len(self._frames)}
