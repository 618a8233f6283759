"""`cpu`: C MuJoCo on all cores via `mujoco.rollout`, called from jitted JAX by `pure_callback`.

The world state is MuJoCo's full physics state vector (mjSTATE_FULLPHYSICS: time, qpos, qvel,
act, …). JAX arrays are float32 unless x64 is enabled, so the float64 state travels as two
float32 halves (hi + lo), which keeps MuJoCo's double precision across control steps. Under
`vmap` the callback receives the whole batch at once and rolls every world out in parallel;
worlds may carry their own (domain-randomised) `MjModel`.
"""

from __future__ import annotations

import copy
import functools
import os
import threading
import time
from typing import Sequence

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import rollout

from skaterl.sim.base import Backend, Measurements, SimState, is_diverged

_STATE_SPEC = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _split(x64: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    hi = x64.astype(np.float32)
    lo = (x64 - hi.astype(np.float64)).astype(np.float32)
    return hi, lo


def _join(hi, lo) -> np.ndarray:
    return np.asarray(hi, np.float64) + np.asarray(lo, np.float64)


def _state_offset(model: mujoco.MjModel, component: mujoco.mjtState) -> int:
    """Offset of one component inside the full physics state (components are in bit order)."""
    offset = 0
    bit = 1
    while bit < int(component):
        if bit & int(_STATE_SPEC):
            offset += mujoco.mj_stateSize(model, bit)
        bit <<= 1
    return offset


class CpuBackend(Backend):
    name = "cpu"

    def __init__(self, model: mujoco.MjModel, n_substeps: int, nthread: int | None = None,
                 world_models: Sequence[mujoco.MjModel] | None = None):
        super().__init__(model, n_substeps)
        self.nthread = nthread or os.cpu_count() or 1
        if self.nthread < 1:
            raise ValueError(f"nthread must be ≥ 1, got {nthread!r}")
        self.world_models = list(world_models) if world_models is not None else [model]
        for i, m in enumerate(self.world_models):
            if (m.nq, m.nv, m.nu, m.nsensordata) != (model.nq, model.nv, model.nu,
                                                     model.nsensordata):
                raise ValueError(f"world_models[{i}] has a different size signature than the "
                                 "base model; randomise parameters, not structure")
        self.nstate = mujoco.mj_stateSize(model, _STATE_SPEC)
        self._time = _state_offset(model, mujoco.mjtState.mjSTATE_TIME)
        self._qpos = _state_offset(model, mujoco.mjtState.mjSTATE_QPOS)
        self._qvel = _state_offset(model, mujoco.mjtState.mjSTATE_QVEL)
        self._rollout = rollout.Rollout(nthread=self.nthread)
        self._datas = [mujoco.MjData(model) for _ in range(self.nthread)]
        self._forward_data = mujoco.MjData(model)
        self._param_models: list[mujoco.MjModel] = []   # per-world copies that take `params`
        self._written: dict[str, np.ndarray] = {}        # what each of those copies holds
        self._lock = threading.Lock()   # pmap may call back from several device threads
        self.physics_seconds = 0.0      # wall time spent in `mujoco.rollout` (profiling)

    # -- host side ------------------------------------------------------------------------
    def _models_for(self, nbatch: int):
        if len(self.world_models) == 1:
            return self.world_models[0]
        if len(self.world_models) != nbatch:
            raise ValueError(f"cpu backend holds {len(self.world_models)} world models but was "
                             f"called on a batch of {nbatch} worlds")
        return self.world_models

    def _models_with(self, nbatch: int, names: tuple[str, ...], values: tuple[np.ndarray, ...]):
        """Per-world models with this step's parameter overrides written into them.

        A world's parameters change only when its episode restarts, so only the worlds whose
        values differ from what their model holds are written (one vectorised compare per
        field instead of `nbatch` writes)."""
        base = self._models_for(nbatch)
        if not names:
            return base
        while len(self._param_models) < nbatch:
            i = len(self._param_models)
            source = base if isinstance(base, mujoco.MjModel) else base[i]
            self._param_models.append(copy.deepcopy(source))
            self._written.clear()                   # new models: write every world once
        models = self._param_models[:nbatch]
        for name, value in zip(names, values):
            value = np.asarray(value, np.float64).reshape(nbatch, *getattr(self.model, name).shape)
            held = self._written.get(name)
            if held is None or held.shape[0] < nbatch:
                held = np.array([getattr(m, name) for m in self._param_models])
                self._written[name] = held
            changed = np.flatnonzero(np.any((value != held[:nbatch]).reshape(nbatch, -1), axis=1))
            for i in changed:
                getattr(models[i], name)[:] = value[i]
            held[changed] = value[changed]
        return models

    def _host_step(self, names, hi, lo, ctrl, *values):
        lead = np.shape(hi)[:-1]
        state = _join(hi, lo).reshape(-1, self.nstate)
        ctrl = np.asarray(ctrl, np.float64).reshape(state.shape[0], 1, -1)
        ctrl = np.repeat(ctrl, self.n_substeps, axis=1)
        with self._lock:
            models = self._models_with(state.shape[0], names, values)
            start = time.perf_counter()
            states, sensordata = self._rollout.rollout(
                models, self._datas, state, ctrl,
                initial_warmstart=np.zeros((state.shape[0], self.model.nv)))
            self.physics_seconds += time.perf_counter() - start
        new_hi, new_lo = _split(states[:, -1])
        return (new_hi.reshape(*lead, self.nstate), new_lo.reshape(*lead, self.nstate),
                sensordata[:, -1].astype(np.float32).reshape(*lead, self.model.nsensordata))

    def _host_init(self, names, qpos, qvel, ctrl, *values):
        lead = np.shape(qpos)[:-1]
        qpos = np.asarray(qpos, np.float64).reshape(-1, self.model.nq)
        qvel = np.asarray(qvel, np.float64).reshape(-1, self.model.nv)
        ctrl = np.asarray(ctrl, np.float64).reshape(-1, self.model.nu)
        states = np.empty((qpos.shape[0], self.nstate))
        sensordata = np.empty((qpos.shape[0], self.model.nsensordata), np.float32)
        data = self._forward_data
        with self._lock:
            models = self._models_with(qpos.shape[0], names, values)
            self._forward_all(models, data, qpos, qvel, ctrl, states, sensordata)
        hi, lo = _split(states)
        return (hi.reshape(*lead, self.nstate), lo.reshape(*lead, self.nstate),
                sensordata.reshape(*lead, self.model.nsensordata))

    @staticmethod
    def _forward_all(models, data, qpos, qvel, ctrl, states, sensordata):
        for i in range(qpos.shape[0]):
            model = models if isinstance(models, mujoco.MjModel) else models[i]
            mujoco.mj_resetData(model, data)
            data.qpos[:], data.qvel[:], data.ctrl[:] = qpos[i], qvel[i], ctrl[i]
            mujoco.mj_forward(model, data)
            mujoco.mj_getState(model, data, states[i], _STATE_SPEC)
            sensordata[i] = data.sensordata

    # -- traced side ----------------------------------------------------------------------
    def _result_shapes(self):
        return (jax.ShapeDtypeStruct((self.nstate,), jnp.float32),
                jax.ShapeDtypeStruct((self.nstate,), jnp.float32),
                jax.ShapeDtypeStruct((self.model.nsensordata,), jnp.float32))

    def _wrap(self, hi, lo, sensordata) -> SimState:
        state64 = hi.astype(jnp.float64) + lo if jax.config.jax_enable_x64 else hi + lo
        qpos = state64[self._qpos:self._qpos + self.model.nq]
        qvel = state64[self._qvel:self._qvel + self.model.nv]
        measurements = Measurements(qpos=qpos, qvel=qvel, sensordata=sensordata,
                                    time=state64[self._time])
        return SimState(physics=(hi, lo), measurements=measurements,
                        diverged=is_diverged(qpos, qvel, self.bounded_qpos))

    def _split_params(self, params):
        params = self.check_params(params)
        names = tuple(sorted(params))
        return names, tuple(jnp.asarray(params[n], jnp.float32) for n in names)

    def init(self, qpos, qvel, ctrl, params=None) -> SimState:
        names, values = self._split_params(params)
        out = jax.pure_callback(functools.partial(self._host_init, names), self._result_shapes(),
                                jnp.asarray(qpos), jnp.asarray(qvel), jnp.asarray(ctrl), *values,
                                vmap_method="broadcast_all")
        return self._wrap(*out)

    def step(self, state: SimState, ctrl, params=None) -> SimState:
        names, values = self._split_params(params)
        hi, lo = state.physics
        out = jax.pure_callback(functools.partial(self._host_step, names), self._result_shapes(),
                                hi, lo, jnp.asarray(ctrl, jnp.float32), *values,
                                vmap_method="broadcast_all")
        return self._wrap(*out)

    def add_qvel(self, state: SimState, dqvel) -> SimState:
        hi, lo = state.physics
        hi = hi.at[self._qvel:self._qvel + self.model.nv].add(jnp.asarray(dqvel, jnp.float32))
        return self._wrap(hi, lo, state.measurements.sensordata)
