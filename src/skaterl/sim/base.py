"""The physics-backend interface: (state, ctrl) → next state, with the same `Measurements`.

A backend steps one world; batching comes from `jax.vmap` (and `pmap`) around it, so the same
jitted task and PPO code run on every backend. Sensor data are MuJoCo's: computed during the
last physics substep (at most one `sim_dt` old), identically on every backend.

Domain randomisation reaches physics as `params`: a dict of `MjModel` field overrides for one
world, each the field's full array (e.g. `{"geom_friction": (ngeom, 3)}`). Only fields in
`RANDOMISABLE_FIELDS` are accepted; every backend applies them the same way.
"""

from __future__ import annotations

import abc
from typing import Any

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from flax import struct

RANDOMISABLE_FIELDS = ("geom_friction", "body_mass", "body_inertia", "jnt_stiffness",
                       "dof_damping", "dof_frictionloss", "actuator_gainprm", "actuator_biasprm")
Params = dict[str, jax.Array]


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
    diverged: jax.Array      # () bool: qpos or qvel not finite or beyond MAX_STATE; reset


# No body or joint here moves 1 km or 1000 m/s (rad/s) in an episode; a world beyond that has
# blown up without reaching inf (a stiff spring launching the board) and is reset as one. A
# wheel's spin is the exception: an unlimited hinge turns on as long as it rolls (a 27 mm wheel
# passes 1000 rad after ~24 m, which once reset every ride at 1 m/s after ~25 s).
MAX_STATE = 1e3


def bounded_qpos(model: mujoco.MjModel) -> np.ndarray:
    """(nq,) bool: the qpos entries held to MAX_STATE, all but unlimited hinges' angles."""
    bounded = np.ones(model.nq, bool)
    for j in range(model.njnt):
        if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_HINGE and not model.jnt_limited[j]:
            bounded[model.jnt_qposadr[j]] = False
    return bounded


def is_diverged(qpos: jax.Array, qvel: jax.Array, bounded=True) -> jax.Array:
    """Whether a state is not finite, or beyond MAX_STATE where `bounded` (a qpos mask)."""
    finite = jnp.all(jnp.isfinite(qpos)) & jnp.all(jnp.isfinite(qvel))
    within = (jnp.all(jnp.where(bounded, jnp.abs(qpos) < MAX_STATE, True))
              & jnp.all(jnp.abs(qvel) < MAX_STATE))
    return ~(finite & within)


class Backend(abc.ABC):
    """Steps `n_substeps` physics steps of `model` per call, holding `ctrl` constant."""

    name: str

    def __init__(self, model: mujoco.MjModel, n_substeps: int):
        if not isinstance(n_substeps, int) or n_substeps < 1:
            raise ValueError(f"n_substeps must be a positive integer, got {n_substeps!r}")
        self.model = model
        self.n_substeps = n_substeps
        self.bounded_qpos = bounded_qpos(model)

    @property
    def dt(self) -> float:
        """Control period (s): n_substeps × the model's timestep."""
        return self.n_substeps * float(self.model.opt.timestep)

    def check_params(self, params: Params | None) -> Params:
        """`params` as a plain dict, each a field of `RANDOMISABLE_FIELDS` in its full shape."""
        params = dict(params or {})
        for name, value in params.items():
            if name not in RANDOMISABLE_FIELDS:
                raise ValueError(f"model field {name!r} cannot be randomised; allowed: "
                                 f"{', '.join(RANDOMISABLE_FIELDS)}")
            want = getattr(self.model, name).shape
            if tuple(jnp.shape(value)[-len(want):]) != tuple(want):
                raise ValueError(f"params[{name!r}] has shape {jnp.shape(value)}, the model's "
                                 f"field is {want}")
        return params

    @abc.abstractmethod
    def init(self, qpos: jax.Array, qvel: jax.Array, ctrl: jax.Array,
             params: Params | None = None) -> SimState:
        """A world at (qpos, qvel) with actuator inputs `ctrl`, sensors evaluated there."""

    @abc.abstractmethod
    def step(self, state: SimState, ctrl: jax.Array, params: Params | None = None) -> SimState:
        """Advances one control period with this world's model `params` (None: the base model)."""

    @abc.abstractmethod
    def add_qvel(self, state: SimState, dqvel: jax.Array) -> SimState:
        """The same world with `dqvel` added to its generalised velocity (a shove)."""
