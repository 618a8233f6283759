"""Physics backends behind one interface: `make_backend(name, model, n_substeps)`."""

from __future__ import annotations

import contextlib
import importlib.util
import io
import sys

# `mujoco.mjx` prints "Failed to import warp" on every install without MuJoCo Warp; import it
# once here with that line swallowed (the `warp` backend explains itself when asked for).
if importlib.util.find_spec("warp") is None and "mujoco.mjx" not in sys.modules:
    with contextlib.redirect_stdout(io.StringIO()):
        import mujoco.mjx  # noqa: F401

import jax  # noqa: E402
import mujoco  # noqa: E402

from skaterl.sim.base import Backend, Measurements, SimState

BACKENDS = ("cpu", "mjx", "warp")


class BackendUnavailableError(RuntimeError):
    pass


def _has_nvidia_gpu() -> bool:
    try:
        return any(d.platform == "gpu" for d in jax.devices())
    except RuntimeError:
        return False


def warp_unavailable_reason(device: str | None = None) -> str | None:
    """Why the `warp` backend cannot run here (on `device`: None for the GPU, or "cpu" for
    MuJoCo Warp's CPU kernels), or None if it can."""
    if importlib.util.find_spec("warp") is None:
        return "MuJoCo Warp needs warp-lang, which is not installed (pip install 'skaterl[gpu]')"
    if device not in (None, "cpu"):
        return f"device {device!r} is not one of None (the GPU) or 'cpu'"
    if device is None and not _has_nvidia_gpu():
        return (f"it needs an NVIDIA GPU and JAX sees only "
                f"{sorted({d.platform for d in jax.devices()})} (device='cpu' runs MuJoCo "
                "Warp's CPU kernels, slowly, to check the backend)")
    return None


def available_backends() -> tuple[str, ...]:
    return tuple(b for b in BACKENDS if b != "warp" or warp_unavailable_reason() is None)


def batch_options(name: str, nworld: int) -> dict:
    """`make_backend` options for batches of up to `nworld` worlds (warp sizes its buffers)."""
    return {"nworld": int(nworld)} if name == "warp" else {}


def make_backend(name: str, model: mujoco.MjModel, n_substeps: int, **options) -> Backend:
    """`cpu` (C MuJoCo; options: nthread, world_models), `mjx`, or `warp` (options: nworld,
    the largest batch stepped at once, which sizes its buffers; naconmax, njmax to override
    them; device="cpu" for MuJoCo Warp's CPU kernels)."""
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; choose one of {', '.join(BACKENDS)}")
    if name == "cpu":
        from skaterl.sim.cpu import CpuBackend
        return CpuBackend(model, n_substeps, **options)
    if name == "warp":
        reason = warp_unavailable_reason(options.get("device"))
        if reason is not None:
            raise BackendUnavailableError(
                f"backend 'warp' is unavailable: {reason}; available here: "
                f"{', '.join(available_backends())}")
        from skaterl.sim.mjx_backend import WarpBackend
        return WarpBackend(model, n_substeps, **options)
    if model.opt.noslip_iterations > 0:      # MJX steps on without it, silently
        raise ValueError(f"noslip_iterations = {model.opt.noslip_iterations}: the mjx backend has "
                         "no noslip solver; use 0 (env.noslip_iterations) or the cpu or warp "
                         "backend")
    from skaterl.sim.mjx_backend import MjxBackend
    return MjxBackend(model, n_substeps, **options)


__all__ = ["BACKENDS", "Backend", "BackendUnavailableError", "Measurements", "SimState",
           "available_backends", "batch_options", "make_backend", "warp_unavailable_reason"]
