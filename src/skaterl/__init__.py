"""skaterl: REEM-C push-skateboarding with massively parallel RL (MuJoCo, JAX, Brax PPO)."""

import os as _os
import sys as _sys

__version__ = "0.1.0"

# Headless rendering: MuJoCo picks its OpenGL backend from MUJOCO_GL when it is first imported.
# Without a display, use EGL where an NVIDIA driver is present and OSMesa (software) otherwise.
if (_sys.platform.startswith("linux") and "MUJOCO_GL" not in _os.environ
        and not _os.environ.get("DISPLAY") and not _os.environ.get("WAYLAND_DISPLAY")):
    _os.environ["MUJOCO_GL"] = "egl" if _os.path.exists("/proc/driver/nvidia") else "osmesa"

