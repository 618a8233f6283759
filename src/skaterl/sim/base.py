"""The physics-backend interface: (state, ctrl) → next state, with the same `Measurements`.

A backend steps one world; batching comes from `jax.vmap` (and `pmap`) around it, so the same
jitted task and PPO code run on every backend. Sensor data are MuJoCo's: computed during the
last physics substep (at most one `sim_dt` old), identically on every backend.
"""

from __future__ import annotations

import abc
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
from flax import struct


@struct.dataclass
class Measurements:
    """What a task may read: generalised positions/velocities and MJCF sensor values."""

    qpos: jax.Array          # (nq,)
    qvel: jax.Array          # (nv,)
    sensordata: jax.Array    # (nsensordata,)
    time: jax.Array          # () simulated seconds


@struct.dataclass
class SimState:
    """One world: the backend's own physics pytree plus the common view of it."""

    physics: Any
    measurements: Measurements
    diverged: jax.Array      # () bool: qpos or qvel not finite; reset this world


def is_diverged(qpos: jax.Array, qvel: jax.Array) -> jax.Array:
    return ~(jnp.all(jnp.isfinite(qpos)) & jnp.all(jnp.isfinite(qvel)))


class Backend(abc.ABC):
    """Steps `n_substeps` physics steps of `model` per call, holding `ctrl` constant."""

    name: str

    def __init__(self, model: mujoco.MjModel, n_substeps: int):
        if not isinstance(n_substeps, int) or n_substeps < 1:
            raise ValueError(f"n_substeps must be a positive integer, got {n_substeps!r}")
        self.model = model
        self.n_substeps = n_substeps

    @property
    def dt(self) -> float:
        """Control period (s): n_substeps × the model's timestep."""
        return self.n_substeps * float(self.model.opt.timestep)

    @abc.abstractmethod
    def init(self, qpos: jax.Array, qvel: jax.Array, ctrl: jax.Array) -> SimState:
        """A world at (qpos, qvel) with actuator inputs `ctrl`, sensors evaluated there."""

    @abc.abstractmethod
    def step(self, state: SimState, ctrl: jax.Array) -> SimState:
        """Advances one control period."""

    def sensor(self, measurements: Measurements, name: str) -> jax.Array:
        """The slice of `sensordata` that belongs to MJCF sensor `name`."""
        sensor = self.model.sensor(name)
        start = int(sensor.adr[0])
        return measurements.sensordata[start:start + int(sensor.dim[0])]
