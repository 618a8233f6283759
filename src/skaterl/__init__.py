"""skaterl: REEM-C push-skateboarding with massively parallel RL (MuJoCo, JAX, Brax PPO)."""

import os as _os
import sys as _sys

__version__ = "0.1.0"

# Headless rendering: MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first imported.
# Without a display, use EGL where an NVIDIA driver is present and OSMesa (software) otherwise.
if (_sys.platform.startswith("linux") and "MUJOCO_GL" not in _os.environ
        and not _os.environ.get("DISPLAY") and not _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ["MUJOCO_GL"] = "egl" if _os.path.exists("/proc/driver/nvidia") else "osmesa"


def _import_mjx_quietly():
    """`mujoco.mjx` prints "Failed to import warp" on every CPU install without MuJoCo Warp;
    import it once here with that line swallowed (the `warp` backend reports it properly)."""
    import contextlib
    import importlib.util
    import io
    if importlib.util.find_spec("warp") is None and "mujoco.mjx" not in _sys.modules:
        with contextlib.redirect_stdout(io.StringIO()):
            import mujoco.mjx  # noqa: F401


_import_mjx_quietly()
