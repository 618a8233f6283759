"""`mjx` and `warp`: MuJoCo XLA, with the JAX implementation or MuJoCo Warp (NVIDIA GPUs)."""

from __future__ import annotations

import contextlib
import copy
import io

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import mjx

from skaterl.sim.base import Backend, Measurements, SimState, is_diverged


class MjxBackend(Backend):
    name = "mjx"
    impl = "jax"

    def __init__(self, model: mujoco.MjModel, n_substeps: int):
        super().__init__(model, n_substeps)
        self.mjx_model = mjx.put_model(model, impl=self.impl)

    def _new_data(self) -> mjx.Data:
        return mjx.make_data(self.mjx_model, impl=self.impl)

    def _wrap(self, data: mjx.Data) -> SimState:
        measurements = Measurements(qpos=data.qpos, qvel=data.qvel, sensordata=data.sensordata,
                                    time=data.time)
        return SimState(physics=data, measurements=measurements,
                        diverged=is_diverged(data.qpos, data.qvel, self.bounded_qpos))

    def _model(self, params) -> mjx.Model:
        params = self.check_params(params)
        if not params:
            return self.mjx_model
        return self.mjx_model.replace(**{
            name: jnp.asarray(value, getattr(self.mjx_model, name).dtype)
            for name, value in params.items()})

    def init(self, qpos, qvel, ctrl, params=None) -> SimState:
        data = self._new_data()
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


# -- MuJoCo Warp ---------------------------------------------------------------------------
_G = mujoco.mjtGeom
# The most contacts each of MuJoCo Warp's primitive colliders writes for one geom pair (the
# length of the contact arrays it returns); any other pair goes through its convex collider,
# bounded by MuJoCo's own per-pair limit.
_CONTACTS_PER_PAIR = {
    frozenset({_G.mjGEOM_PLANE, _G.mjGEOM_SPHERE}): 1,
    frozenset({_G.mjGEOM_PLANE, _G.mjGEOM_CAPSULE}): 2,
    frozenset({_G.mjGEOM_PLANE, _G.mjGEOM_ELLIPSOID}): 1,
    frozenset({_G.mjGEOM_PLANE, _G.mjGEOM_CYLINDER}): 4,
    frozenset({_G.mjGEOM_PLANE, _G.mjGEOM_BOX}): 8,
    frozenset({_G.mjGEOM_SPHERE}): 1,
    frozenset({_G.mjGEOM_SPHERE, _G.mjGEOM_CAPSULE}): 1,
    frozenset({_G.mjGEOM_SPHERE, _G.mjGEOM_CYLINDER}): 1,
    frozenset({_G.mjGEOM_SPHERE, _G.mjGEOM_BOX}): 1,
    frozenset({_G.mjGEOM_CAPSULE}): 2,
    frozenset({_G.mjGEOM_CAPSULE, _G.mjGEOM_BOX}): 2,
    frozenset({_G.mjGEOM_BOX}): 8,
}
_EQUALITY_ROWS = {int(mujoco.mjtEq.mjEQ_CONNECT): 3, int(mujoco.mjtEq.mjEQ_WELD): 6,
                  int(mujoco.mjtEq.mjEQ_JOINT): 1, int(mujoco.mjtEq.mjEQ_TENDON): 1}


def _contact_rows(condim: int, elliptic: bool) -> int:
    if condim == 1:
        return 1
    return condim if elliptic else 2 * (condim - 1)


def _candidate_pairs(model: mujoco.MjModel):
    """Geom pairs that MuJoCo may collide: contype/conaffinity-compatible geoms of different
    (weld) bodies, plus explicit <pair>s, less <exclude>s. The parent-child filter is left out,
    so this can only over-count."""
    excluded = {frozenset((int(a), int(b))) for a, b in
                zip(model.exclude_signature >> 16, model.exclude_signature & 0xFFFF)}
    weld = model.body_weldid[model.geom_bodyid]
    pairs = []
    for i in range(model.ngeom):
        for j in range(i + 1, model.ngeom):
            compatible = ((model.geom_contype[i] & model.geom_conaffinity[j])
                          or (model.geom_contype[j] & model.geom_conaffinity[i]))
            bodies = frozenset((int(model.body_weldid[model.geom_bodyid[i]]),
                                int(model.body_weldid[model.geom_bodyid[j]])))
            if compatible and weld[i] != weld[j] and bodies not in excluded:
                pi, pj = model.geom_priority[i], model.geom_priority[j]
                condim = (model.geom_condim[i] if pi > pj else model.geom_condim[j] if pj > pi
                          else max(model.geom_condim[i], model.geom_condim[j]))
                pairs.append((i, j, int(condim)))
    pairs += [(int(model.pair_geom1[k]), int(model.pair_geom2[k]), int(model.pair_dim[k]))
              for k in range(model.npair)]
    return pairs


def world_capacity(model: mujoco.MjModel) -> tuple[int, int]:
    """(contacts, constraint rows) one world of `model` can need at most: every candidate geom
    pair touching with its collider's most contact points, every limit active, every
    friction-loss and equality row. The skate scene: 54 contacts, 200 rows."""
    elliptic = model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    contacts = rows = 0
    for i, j, condim in _candidate_pairs(model):
        types = frozenset({_G(int(model.geom_type[i])), _G(int(model.geom_type[j]))})
        n = _CONTACTS_PER_PAIR.get(types, mujoco.mjMAXCONPAIR)
        contacts += n
        rows += n * _contact_rows(condim, elliptic)
    rows += int(np.sum(model.jnt_limited)) + int(np.sum(model.tendon_limited))
    rows += int(np.sum(model.dof_frictionloss > 0)) + int(np.sum(model.tendon_frictionloss > 0))
    rows += sum(_EQUALITY_ROWS.get(int(t), 6) for t in model.eq_type)
    return contacts, rows


def warp_model(model: mujoco.MjModel) -> mujoco.MjModel:
    """`model` as MuJoCo Warp takes it. Warp refuses the disable-autoreset flag the scenes set;
    like MJX it never resets a world by itself, so a NaN stays visible there too."""
    model = copy.deepcopy(model)
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
    return model


class WarpBackend(MjxBackend):
    """MJX on MuJoCo Warp (NVIDIA GPUs; MuJoCo Warp's CPU kernels with `device="cpu"`, which
    is slow and only for checking this backend without a GPU).

    MuJoCo Warp holds contacts in one buffer for the whole batch and constraint rows per world.
    Both are sized from `world_capacity(model)`: `nworld` worlds (the largest batch stepped in
    one call; the paper's 8192 by default) with every contact they could ever have, so neither
    buffer can overflow; `naconmax` / `njmax` override the sizes. If they are set too small,
    every world that loses contacts or constraint rows to an overflow is flagged `diverged`
    (and MuJoCo Warp prints which buffer to raise): wrong physics never passes silently.
    """

    name = "warp"
    impl = "warp"

    def __init__(self, model: mujoco.MjModel, n_substeps: int, nworld: int = 8192,
                 naconmax: int | None = None, njmax: int | None = None,
                 device: str | None = None):
        Backend.__init__(self, model, n_substeps)
        for name, value in (("nworld", nworld), ("naconmax", naconmax), ("njmax", njmax)):
            if value is not None and (not isinstance(value, int) or value < 1):
                raise ValueError(f"{name} must be a positive integer, got {value!r}")
        contacts, rows = world_capacity(model)
        self.naconmax = naconmax or nworld * contacts
        self.njmax = njmax or rows
        self.device = jax.devices(device)[0] if device else None
        import warp
        from mujoco.mjx.third_party import mujoco_warp
        warp.config.log_level = warp.LOG_WARNING  # no line per kernel module loaded
        with contextlib.redirect_stdout(io.StringIO()):
            warp.init()                       # nor the start-up banner
        overflow = mujoco_warp.OverflowType
        # Overflows that lose contacts or constraint rows. Reaching the solver's iteration
        # limit is not one of them (C MuJoCo reaches it as often, and silently).
        self._lost = int(overflow.ALL & ~(overflow.ITERATIONS | overflow.LS_ITERATIONS))
        self._warp_model = warp_model(model)
        mjx_model = mjx.put_model(self._warp_model, device=self.device, impl=self.impl)
        self.mjx_model = mjx_model.replace(opt=mjx_model.opt.replace(
            _impl=mjx_model.opt._impl.replace(warn_overflow=self._lost)))
        data = mjx.make_data(self._warp_model, device=self.device, impl=self.impl,
                             naconmax=self.naconmax, njmax=self.njmax)
        # Uncommitted, so that pmap may place it on every device it runs on: jax >= 0.12
        # refuses an array closed over by a pmapped function and committed to one device.
        self._data = jax.tree.map(lambda x: jax.device_put(np.asarray(x)), data)

    def _new_data(self) -> mjx.Data:
        return self._data

    def _wrap(self, data: mjx.Data) -> SimState:
        state = super()._wrap(data)
        lost = (data._impl.overflow & self._lost) != 0     # sticky until the world restarts
        return state.replace(diverged=state.diverged | lost)
