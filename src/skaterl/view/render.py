"""Offscreen rendering of scenes: PNG pictures and video frames, headless where needed.

MuJoCo reads its OpenGL backend from MUJOCO_GL when `mujoco` is first imported, so importing
this module loads nothing: `gl_backend()` chooses when rendering starts. A MUJOCO_GL the user set
is used as it is; otherwise, on Linux, the first of glfw (only with a display), egl and osmesa
that makes a context in a probe process. Where none does, a `RenderError` says in one line what
to install.
"""

from __future__ import annotations

import atexit
import ctypes.util
import importlib
import math
import os
import pathlib
import subprocess
import sys
import weakref

INSTALL_HINT = ("install headless OpenGL, Debian/Ubuntu: sudo apt-get install -y libosmesa6 "
                "(or libegl1 libgl1-mesa-dri)")
_LIBRARY = {"egl": "EGL", "osmesa": "OSMesa"}   # what each backend loads (ctypes name)
_PROBE = ("import mujoco; c = mujoco.GLContext(8, 8); c.make_current(); "
          "mujoco.MjrContext(mujoco.MjModel.from_xml_string('<mujoco/>'), 150); c.free()")
_chosen: str | None = None
_open = weakref.WeakSet()          # renderers not yet closed


class RenderError(RuntimeError):
    pass


def _probe(backend: str) -> str | None:
    """None if MuJoCo makes an offscreen context with `backend` in a fresh process, else why."""
    library = _LIBRARY.get(backend)
    if library and ctypes.util.find_library(library) is None:
        return f"lib{library} not found"
    env = {**os.environ, "MUJOCO_GL": backend}
    env.pop("PYOPENGL_PLATFORM", None)
    try:
        done = subprocess.run([sys.executable, "-c", _PROBE], env=env, capture_output=True,
                              text=True, timeout=120, check=False)
    except subprocess.TimeoutExpired:
        return "no context within 120 s"
    if done.returncode == 0:
        return None
    lines = [ln for ln in done.stderr.strip().splitlines() if ln.strip()]
    return lines[-1].strip() if lines else f"exit status {done.returncode}"


def _candidates() -> tuple[str, ...]:
    if not sys.platform.startswith("linux"):
        return ()                                   # MuJoCo's own default (cgl, wgl, glfw)
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    return ("glfw",) * bool(display) + ("egl", "osmesa")


def gl_backend() -> str | None:
    """The OpenGL backend MuJoCo renders with here (None: MuJoCo's default on this platform),
    chosen once per process; raises RenderError naming what to install when there is none."""
    global _chosen
    if _chosen is not None:
        return _chosen
    user = os.environ.get("MUJOCO_GL")
    if user is not None:
        reason = _probe(user)
        if reason:
            raise RenderError(f"cannot render with MUJOCO_GL={user} ({reason}); "
                              f"{INSTALL_HINT}, or unset MUJOCO_GL")
        _chosen = user
        return user
    tried = {}
    for backend in _candidates():
        tried[backend] = _probe(backend)
        if tried[backend] is None:
            _use(backend)
            return backend
    if tried:
        why = "; ".join(f"{b}: {r}" for b, r in tried.items())
        raise RenderError(f"cannot render: no OpenGL for offscreen rendering here ({why}); "
                          f"{INSTALL_HINT}")
    return None


def _use(backend: str) -> None:
    """Makes `backend` the one MuJoCo renders with, also where `mujoco` is already imported."""
    global _chosen
    os.environ["MUJOCO_GL"] = backend
    if "mujoco" in sys.modules:
        from mujoco.rendering.classic import gl_context
        if getattr(gl_context, "_MUJOCO_GL", None) != backend:
            gl_context.GLContext = importlib.import_module(f"mujoco.{backend}").GLContext
    _chosen = backend


def make_renderer(model, width: int = 960, height: int = 720):
    """A `mujoco.Renderer` for `model`; RenderError (one line) when it cannot be made."""
    gl_backend()
    import mujoco
    most = (model.vis.global_.offwidth, model.vis.global_.offheight)
    if not (1 <= width <= most[0] and 1 <= height <= most[1]):
        raise RenderError(f"image size {width}×{height} is not allowed: width 1…{most[0]}, "
                          f"height 1…{most[1]} pixels (the scene's offscreen buffer)")
    try:
        renderer = mujoco.Renderer(model, height=height, width=width)
    except Exception as err:   # the GL library cannot make a context after all
        backend = os.environ.get("MUJOCO_GL", "default")
        raise RenderError(f"cannot render offscreen with MUJOCO_GL={backend}: {err}; "
                          f"{INSTALL_HINT}") from None
    if not _open:   # after EGL's own exit hook, so this runs first: close before EGL ends
        atexit.register(lambda: [r.close() for r in list(_open)])
    _open.add(renderer)
    return renderer


# -- cameras ------------------------------------------------------------------------------
CAMERA_VIEWS = {                 # azimuth relative to the robot's heading, elevation (deg)
    "follow": (-50.0, -15.0),    # from behind-left: the pushing left foot, the deck, both legs
    "follow-side": (90.0, -12.0),  # from the robot's right side (its left foot is hidden)
}
LOOKAT_HEIGHT = 0.7              # m: between the feet and the pelvis, so all of the rider shows


def follow_camera(model, view: str = "follow", body: str = "base_link", distance: float = 2.9):
    """A camera that follows `body` at a fixed angle to its heading (`CAMERA_VIEWS`); call
    `aim(camera, data, view)` before each frame."""
    import mujoco
    camera = mujoco.MjvCamera()
    camera.type = mujoco.mjtCamera.mjCAMERA_FREE
    camera.trackbodyid = model.body(body).id        # the body `aim` follows
    camera.distance = distance
    camera.azimuth, camera.elevation = CAMERA_VIEWS[view]
    return camera


def heading_deg(data, body_id: int) -> float:
    """Yaw of body `body_id` in the world (deg), from its rotation matrix."""
    xmat = data.xmat[body_id]
    return math.degrees(math.atan2(xmat[3], xmat[0]))


def aim(camera, data, view: str = "follow", smoothing: float = 0.1) -> None:
    """Points a follow camera at its body (at `LOOKAT_HEIGHT`) from `view`'s angle to the body's
    heading; the angle moves `smoothing` of the way per call, so the gait's sway does not shake
    the picture."""
    camera.lookat[:] = (*data.xpos[camera.trackbodyid][:2], LOOKAT_HEIGHT)
    azimuth = heading_deg(data, camera.trackbodyid) + CAMERA_VIEWS[view][0]
    camera.azimuth += smoothing * ((azimuth - camera.azimuth + 180.0) % 360.0 - 180.0)


def render_frame(renderer, data, camera):
    import mujoco
    option = mujoco.MjvOption()
    option.geomgroup[:] = (1, 1, 1, 0, 0, 0)   # floor, visual; hide collision boxes and sites
    renderer.update_scene(data, camera=camera, scene_option=option)
    return renderer.render()


def write_png(path: str | os.PathLike, frame) -> pathlib.Path:
    import imageio.v3 as iio
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    iio.imwrite(path, frame)
    return path


def write_mp4(path: str | os.PathLike, frames, fps: int) -> pathlib.Path:
    """An H.264 mp4 of RGB frames (n, height, width, 3 uint8), piped to imageio-ffmpeg's ffmpeg.
    It starts in its own session (safe from Ctrl-C, as imageio starts it) but with no Python
    pre-exec hook, so nothing runs between fork and exec in a process JAX has threads in."""
    import imageio_ffmpeg
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    _, height, width, _ = frames.shape
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-loglevel", "error",
           "-f", "rawvideo", "-pix_fmt", "rgb24", "-s", f"{width}x{height}", "-r", str(fps),
           "-i", "-", "-an", "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
           "-pix_fmt", "yuv420p", str(path)]
    done = subprocess.run(cmd, input=frames.tobytes(), capture_output=True,
                          start_new_session=True, check=False)
    if done.returncode:
        why = (done.stderr.decode(errors="replace").strip().splitlines() or ["?"])[-1]
        raise OSError(f"ffmpeg could not write {path}: {why}")
    return path
