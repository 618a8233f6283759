"""`mjx` and `warp`: MuJoCo XLA, with the JAX implementation or MuJoCo Warp (NVIDIA GPUs)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from skaterl.sim.base import Backend, Measurements, SimState, is_diverged


class MjxBackend(Backend):
    name = "mjx"
    impl = "jax"

    def __init__(self, model: mujoco.MjModel, n_substeps: int, **data_sizes):
        super().__init__(model, n_substeps)
        self.data_sizes = data_sizes
        self.mjx_model = mjx.put_model(model, impl=self.impl)

    def _wrap(self, data: mjx.Data) -> SimState:
        measurements = Measurements(qpos=data.qpos, qvel=data.qvel, sensordata=data.sensordata,
                                    time=data.time)
        return SimState(physics=data, measurements=measurements,
                        diverged=is_diverged(data.qpos, data.qvel))

    def _model(self, params) -> mjx.Model:
        params = self.check_params(params)
        if not params:
            return self.mjx_model
        return self.mjx_model.replace(**{name: jnp.asarray(value, getattr(self.mjx_model, name).dtype)
                                         for name, value in params.items()})

    def init(self, qpos, qvel, ctrl, params=None) -> SimState:
        data = mjx.make_data(self.mjx_model, impl=self.impl, **self.data_sizes)
        data = data.replace(qpos=jnp.asarray(qpos, data.qpos.dtype),
                            qvel=jnp.asarray(qvel, data.qvel.dtype),
                            ctrl=jnp.asarray(ctrl, data.ctrl.dtype))
        return self._wrap(mjx.forward(self._model(params), data))

    def step(self, state: SimState, ctrl, params=None) -> SimState:
        model = self._model(params)
        data = state.physics.replace(ctrl=jnp.asarray(ctrl, state.physics.ctrl.dtype))
        data = jax.lax.fori_loop(0, self.n_substeps, lambda _, d: mjx.step(model, d), data)
        return self._wrap(data)

    def add_qvel(self, state: SimState, dqvel) -> SimState:
        data = state.physics
        return self._wrap(data.replace(qvel=data.qvel + jnp.asarray(dqvel, data.qvel.dtype)))


class WarpBackend(MjxBackend):
    """MJX on MuJoCo Warp. Contact and constraint buffers are per world; the defaults hold
    this project's scenes (≤ 40 contacts with the robot and the board in them)."""

    name = "warp"
    impl = "warp"
