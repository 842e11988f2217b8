"""A GIF of a plan's replay, from MuJoCo's offscreen renderer.

Headless machines need an OpenGL backend chosen before MuJoCo is imported:
``MUJOCO_GL=egl`` (Debian: libegl1, libegl-mesa0; software rendering by Mesa)
or ``MUJOCO_GL=osmesa`` (libosmesa6, plus PyOpenGL).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np
from PIL import Image

from furniplan.errors import ConfigError
from furniplan.geometry.assembly import Assembly
from furniplan.plan import Plan
from furniplan.sim.arms import plan_geometry
from furniplan.sim.cell import Cell


@dataclass(frozen=True)
class VideoSettings:
    """A replay video's frames per second, plan seconds per second of video, and size
    in pixels."""

    fps: float = 10.0
    speed: float = 2.0
    width: int = 480
    height: int = 360


def render_replay(
    plan: Plan,
    assembly: Assembly,
    path: str | Path,
    video: VideoSettings = VideoSettings(),  # noqa: B008 - frozen, safe as a default
) -> int:
    """Write the replay of ``plan`` as an animated GIF at ``path``; returns the frame
    count. Parts are drawn as their meshes."""
    fps, speed, width, height = video.fps, video.speed, video.width, video.height
    path = Path(path)
    if path.suffix.lower() != ".gif":
        raise ConfigError(f"{path}: only .gif videos are written (no video encoder is installed)")
    placed = {s.part for s in plan.steps}
    parts = [p for p in assembly.parts if p.name in placed]
    cell = Cell(
        plan,
        parts,
        plan_geometry(plan),
        {p.name: (p.mesh,) for p in parts},
    )
    model, data = cell.scene.model, cell.scene.data
    try:
        renderer = mujoco.Renderer(model, height, width)
    except Exception as exc:  # the backend's own error says what is missing
        raise ConfigError(
            f"MuJoCo cannot render here ({exc}); set MUJOCO_GL=egl or MUJOCO_GL=osmesa"
        ) from exc
    camera = mujoco.MjvCamera()
    camera.lookat[:] = (0.0, 0.0, 0.25)
    camera.distance, camera.azimuth, camera.elevation = 2.4, 60.0, -25.0
    frames = []
    for t in np.arange(0.0, plan.duration_s + 1e-9, speed / fps):
        cell.set_time(float(t))
        renderer.update_scene(data, camera=camera)
        frames.append(Image.fromarray(renderer.render()))
    renderer.close()
    if not frames:
        raise ConfigError("the plan has no motion to render")
    frames[0].save(path, save_all=True, append_images=frames[1:], duration=int(1000 / fps), loop=0)
    return len(frames)
