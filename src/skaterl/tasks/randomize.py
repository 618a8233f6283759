"""Domain randomisation: per-world `MjModel` field overrides, sampled at each episode start.

Each switch in `config.domain_randomization` adds fields to the overrides; the backends apply
them to that world only (see `skaterl.sim.base.RANDOMISABLE_FIELDS`). MuJoCo mixes the sliding
friction of two geoms by taking the larger, so the ground μ is written to the floor and the
soles alike (foot–floor contact then has exactly that μ), and the grip-tape μ to the deck top.
Wheel rolling resistance is the friction loss of the wheel hinges (`models/skateboard.py`), so
`wheel_rolling_scale` scales `dof_frictionloss` of those four dofs.
"""

from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from skaterl.specs import reemc
from skaterl.specs import skateboard as board



@dataclasses.dataclass(frozen=True)
class ModelIndex:
    """Ids of what randomisation touches, taken from the compiled model once."""

    floor_geom: int
    sole_geoms: np.ndarray
    deck_geom: int | None
    wheel_dofs: np.ndarray
    robot_bodies: np.ndarray
    board_bodies: np.ndarray
    truck_joints: np.ndarray
    truck_dofs: np.ndarray

    @classmethod
    def of(cls, model: mujoco.MjModel) -> ModelIndex:
        def body_ids(root_name):
            try:
                root = model.body(root_name).id
            except KeyError:
                return np.zeros(0, int)
            return np.flatnonzero(model.body_rootid == root)

        def geom(name):
            try:
                return model.geom(name).id
            except KeyError:
                return None

        def dof(joint_name):
            joint = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, joint_name)
            return None if joint < 0 else int(model.jnt_dofadr[joint])

        soles = [geom(f"{side}_foot") for side in ("left", "right")]
        wheels = [dof(f"{name}_wheel_spin") for name in board.WHEELS]
        trucks = [model.joint(f"{t}_truck_pivot").id for t in board.TRUCKS
                  if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, f"{t}_truck_pivot") >= 0]
        return cls(floor_geom=geom("floor"),
                   sole_geoms=np.array([g for g in soles if g is not None]),
                   deck_geom=geom(board.DECK_GEOM),
                   wheel_dofs=np.array([d for d in wheels if d is not None], int),
                   robot_bodies=body_ids(reemc.BASE_LINK.name),
                   board_bodies=body_ids(board.DECK_BODY), truck_joints=np.array(trucks, int),
                   truck_dofs=np.array([model.jnt_dofadr[j] for j in trucks], int))


def _uniform(rng, bounds, shape=()):
    low, high = bounds
    return jax.random.uniform(rng, shape, minval=low, maxval=high)


def sample_params(model: mujoco.MjModel, index: ModelIndex, config, rng: jax.Array,
                  truck_factor=None) -> dict:
    """One world's overrides; empty when every switch is off (the base model is used).
    `truck_factor` multiplies the drawn truck stiffness and the truck damping (the training
    curriculum's stiff start; the damping keeps the spring's time constant, without which the
    explicit spring of a light hanger diverges at the 5 ms step)."""
    params = {}
    keys = iter(jax.random.split(rng, 8))
    if config.friction.enabled:
        friction = jnp.asarray(model.geom_friction)
        ground = _uniform(next(keys), config.friction.ground)
        friction = friction.at[index.floor_geom, 0].set(ground)
        friction = friction.at[index.sole_geoms, 0].set(ground)
        if index.deck_geom is not None:
            friction = friction.at[index.deck_geom, 0].set(
                _uniform(next(keys), config.friction.grip_tape))
        params["geom_friction"] = friction
        if index.wheel_dofs.size:
            scale = _uniform(next(keys), config.friction.wheel_rolling_scale)
            params["dof_frictionloss"] = jnp.asarray(model.dof_frictionloss).at[
                index.wheel_dofs].multiply(scale)
    mass_scale = jnp.ones(model.nbody)
    if config.robot_masses.enabled:
        mass_scale = mass_scale.at[index.robot_bodies].set(
            _uniform(next(keys), config.robot_masses.scale, index.robot_bodies.shape))
    if config.board_mass.enabled and index.board_bodies.size:
        mass_scale = mass_scale.at[index.board_bodies].set(
            _uniform(next(keys), config.board_mass.scale))
    if config.robot_masses.enabled or config.board_mass.enabled:
        params["body_mass"] = jnp.asarray(model.body_mass) * mass_scale
        params["body_inertia"] = jnp.asarray(model.body_inertia) * mass_scale[:, None]
    if index.truck_joints.size and (config.truck_stiffness.enabled or truck_factor is not None):
        scale = (_uniform(next(keys), config.truck_stiffness.scale)
                 if config.truck_stiffness.enabled else 1.0)
        scale = scale * (1.0 if truck_factor is None else truck_factor)
        params["jnt_stiffness"] = (jnp.asarray(model.jnt_stiffness)
                                   .at[index.truck_joints].multiply(scale))
        if truck_factor is not None:
            params["dof_damping"] = (jnp.asarray(model.dof_damping)
                                     .at[index.truck_dofs].multiply(truck_factor))
    if config.actuator_gains.enabled:
        scale = _uniform(next(keys), config.actuator_gains.kp_scale, (model.nu,))
        kp = jnp.asarray(model.actuator_gainprm[:, 0]) * scale
        params["actuator_gainprm"] = jnp.asarray(model.actuator_gainprm).at[:, 0].set(kp)
        params["actuator_biasprm"] = jnp.asarray(model.actuator_biasprm).at[:, 1].set(-kp)
    return params
