"""Offscreen rendering of scenes: PNG pictures (headless: EGL or OSMesa, see skaterl/__init__)."""

from __future__ import annotations

import os
import pathlib

import imageio.v3 as iio
import mujoco
import numpy as np


class RenderError(RuntimeError):
    pass


def make_renderer(model: mujoco.MjModel, width: int = 960, height: int = 720) -> mujoco.Renderer:
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as err:   # the GL library is missing or cannot make a context
        backend = os.environ.get("MUJOCO_GL", "glfw")
        hint = ("install OSMesa (Debian/Ubuntu: apt install libosmesa6)" if backend == "osmesa"
                else "set MUJOCO_GL=osmesa (software) or MUJOCO_GL=egl (GPU)")
        raise RenderError(f"cannot render offscreen with MUJOCO_GL={backend}: {err}; {hint}") from err


def follow_camera(model: mujoco.MjModel, body: str = "base_link", distance: float = 2.8,
                  azimuth: float = 90.0, elevation: float = -12.0) -> mujoco.MjvCamera:
    """A camera that tracks `body` from the side (robot's left is away from the camera)."""
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
    camera.trackbodyid = model.body(body).id
    camera.distance, camera.azimuth, camera.elevation = distance, azimuth, elevation
    camera.lookat[:] = (0.0, 0.0, 0.6)
    return camera


def render_frame(renderer: mujoco.Renderer, data: mujoco.MjData,
                 camera: str | mujoco.MjvCamera) -> np.ndarray:
    option = mujoco.MjvOption()
    option.geomgroup[:] = (1, 1, 1, 0, 0, 0)   # floor, visual; hide collision boxes and sites
    renderer.update_scene(data, camera=camera, scene_option=option)
    return renderer.render()


def write_png(path: str | os.PathLike, frame: np.ndarray) -> pathlib.Path:
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, frame)
    return path
