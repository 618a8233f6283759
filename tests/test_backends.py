"""The three physics backends behind one interface: equivalence, divergence, batching, errors."""

import copy

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from skaterl import sim
from skaterl.sim import cpu as cpu_backend
from skaterl.sim.mjx_backend import world_capacity
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config

N_SUBSTEPS = task_config.n_substeps(task_config.base_config())   # the tasks' control step: 4
N_CONTROL_STEPS = 10          # 40 physics steps
N_WORLDS = 3

_S = mujoco.mjtSensor
_POSITION_SENSORS = {int(_S.mjSENS_FRAMEPOS), int(_S.mjSENS_FRAMEQUAT),
                     int(_S.mjSENS_SUBTREECOM), int(_S.mjSENS_JOINTPOS)}
_VELOCITY_SENSORS = {int(_S.mjSENS_FRAMELINVEL), int(_S.mjSENS_FRAMEANGVEL), int(_S.mjSENS_GYRO),
                     int(_S.mjSENS_VELOCIMETER), int(_S.mjSENS_SUBTREELINVEL)}


def _sensor_columns(model, types):
    return np.concatenate([np.arange(model.sensor_adr[i], model.sensor_adr[i] + model.sensor_dim[i])
                           for i in range(model.nsensor) if model.sensor_type[i] in types])


def _controls(model, seed=0):
    """Home-pose servo targets plus a smooth, world-specific wobble (rad)."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0, 2 * np.pi, (N_WORLDS, 1, model.nu))
    t = np.arange(N_CONTROL_STEPS)[None, :, None] * 0.02
    wobble = 0.05 * np.sin(2 * np.pi * 1.5 * t + phase)
    return model.key("home").ctrl[None, None] + wobble      # (worlds, steps, nu)


_JITTED = {}


def _jitted(backend):
    """One compiled (init, step) pair per backend object: MJX compiles take a minute."""
    if backend not in _JITTED:
        _JITTED[backend] = (jax.jit(jax.vmap(backend.init)), jax.jit(jax.vmap(backend.step)))
    return _JITTED[backend]


def _rollout(backend, model, controls, params=None):
    key = model.key("home")
    qpos = jnp.tile(jnp.asarray(key.qpos), (N_WORLDS, 1))
    init, step = _jitted(backend)
    state = init(qpos, jnp.zeros((N_WORLDS, model.nv)), jnp.asarray(controls[:, 0]), params)
    trajectory = []
    for k in range(controls.shape[1]):
        state = step(state, jnp.asarray(controls[:, k]), params)
        trajectory.append(jax.device_get(state))
    return trajectory


def _position_error_m(model, qpos_a, qpos_b):
    """|Δqpos| with wheel angles turned into rolled distance (rad × wheel radius)."""
    err = np.abs(np.asarray(qpos_a, float) - np.asarray(qpos_b, float))
    for wheel in board.WHEELS:
        adr = model.joint(f"{wheel}_wheel_spin").qposadr[0]
        err[..., adr] *= board.DEFAULT.wheel_radius
    return err


@pytest.fixture(scope="module")
def model(skate_scene):
    return skate_scene.model


@pytest.fixture(scope="module")
def mjx_backend(model):
    return sim.make_backend("mjx", model, N_SUBSTEPS)


@pytest.fixture(scope="module")
def cpu_trajectory(model):
    return _rollout(sim.make_backend("cpu", model, N_SUBSTEPS), model, _controls(model))


def _assert_agree(model, reference, other):
    """Positions agree to 2 cm / 0.02 rad at every step of the 40, velocities to 0.15 (m/s,
    rad/s) RMS, foot support forces to 20 % of body weight on average.

    Why these: MJX runs float32 with its own collision code (boxes as convex polytopes, a
    different contact-point set on the feet) and solver; measured here the gap grows to
    about 1 cm by step 50 (4 ms steps), the same in float64, and does not shrink with
    pyramidal cones or without friction loss. The feet are statically indeterminate supports,
    so forces and impulsive velocities differ more than the motion does. Real mistakes are
    larger (at 4 ms steps): 4 instead of 5 substeps gave 5 cm, another control sequence 13 cm,
    reversed actuator order 1.6 m after 50 steps. Wheel angles count as rolled distance
    (rad × radius).
    """
    positions = _sensor_columns(model, _POSITION_SENSORS)
    velocities = _sensor_columns(model, _VELOCITY_SENSORS)
    touch = _sensor_columns(model, {int(_S.mjSENS_TOUCH)})
    wheel_dofs = [model.joint(f"{w}_wheel_spin").dofadr[0] for w in board.WHEELS]
    weight = model.body_subtreemass[0] * 9.81
    velocity_errors, support_errors = [], []
    for a, b in zip(reference, other):
        assert _position_error_m(model, a.measurements.qpos, b.measurements.qpos).max() < 0.02
        sa, sb = np.asarray(a.measurements.sensordata), np.asarray(b.measurements.sensordata)
        assert np.abs(sa[:, positions] - sb[:, positions]).max() < 0.02
        qvel_err = np.abs(np.asarray(a.measurements.qvel) - np.asarray(b.measurements.qvel))
        qvel_err[:, wheel_dofs] *= board.DEFAULT.wheel_radius
        velocity_errors += [qvel_err.ravel(), np.abs(sa[:, velocities] - sb[:, velocities]).ravel()]
        support_errors.append(np.abs(sa[:, touch].sum(1) - sb[:, touch].sum(1)))
        np.testing.assert_allclose(a.measurements.time, b.measurements.time, atol=1e-5)
    assert np.sqrt(np.mean(np.square(np.concatenate(velocity_errors)))) < 0.15
    assert np.mean(support_errors) < 0.2 * weight


@pytest.mark.xdist_group("mjx-step")          # one worker compiles MJX's step for both
def test_cpu_and_mjx_agree_for_the_first_40_physics_steps(model, mjx_backend, cpu_trajectory):
    mjx_trajectory = _rollout(mjx_backend, model, _controls(model))
    _assert_agree(model, cpu_trajectory, mjx_trajectory)
    # The wobble moves the robot: the comparison is not of two resting states.
    moved = _position_error_m(model, cpu_trajectory[-1].measurements.qpos,
                              np.tile(model.key("home").qpos, (N_WORLDS, 1)))
    assert moved.max() > 5e-3


def _warp_device():
    """Where the warp backend is checked: on the GPU when there is one, otherwise on MuJoCo
    Warp's CPU kernels (the same collision, constraint and solver code, run by LLVM)."""
    if sim.warp_unavailable_reason() is None:
        return None
    reason = sim.warp_unavailable_reason("cpu")
    if reason is not None:
        pytest.skip(f"warp backend not checked: {reason}")
    print(f"warp backend checked on its CPU kernels: {sim.warp_unavailable_reason()}")
    return "cpu"


@pytest.fixture(scope="module")
def warp_backend(model):
    return sim.make_backend("warp", model, N_SUBSTEPS, nworld=N_WORLDS, device=_warp_device())


def _randomised_params(model):
    """Per-world deck mass, floor friction and wheel friction loss (rolling resistance), as
    domain randomisation hands them over."""
    deck = model.body(board.DECK_BODY).id
    mass = np.tile(model.body_mass, (N_WORLDS, 1)).astype(np.float32)
    mass[:, deck] *= np.array([1.0, 1.5, 0.6], np.float32)
    friction = np.tile(model.geom_friction, (N_WORLDS, 1, 1)).astype(np.float32)
    friction[:, 0, 0] = [1.0, 0.5, 0.8]
    frictionloss = np.tile(model.dof_frictionloss, (N_WORLDS, 1)).astype(np.float32)
    wheels = [model.joint(f"{w}_wheel_spin").dofadr[0] for w in board.WHEELS]
    frictionloss[:, wheels] *= np.array([[1.0], [1.6], [0.8]], np.float32)
    return {"body_mass": jnp.asarray(mass), "geom_friction": jnp.asarray(friction),
            "dof_frictionloss": jnp.asarray(frictionloss)}


def test_warp_agrees_with_cpu_for_the_first_40_physics_steps(model, warp_backend,
                                                             cpu_trajectory):
    _assert_agree(model, cpu_trajectory, _rollout(warp_backend, model, _controls(model)))


def test_warp_takes_per_world_params_like_cpu(model, warp_backend):
    params = _randomised_params(model)
    cpu = _rollout(sim.make_backend("cpu", model, N_SUBSTEPS), model, _controls(model), params)
    warp = _rollout(warp_backend, model, _controls(model), params)
    _assert_agree(model, cpu, warp)
    deck = model.joint(board.DECK_JOINT).qposadr[0]
    assert len({round(float(x), 5) for x in warp[-1].measurements.qpos[:, deck + 2]}) > 1


def test_warp_buffers_hold_every_contact_the_scene_can_make(model):
    """Candidate pairs × the most points each collider writes: floor against 2 feet and the
    deck (boxes, 8) and 4 wheels (spheres, 1); both feet against the deck (box-box, 8): 44
    contacts. Rows: 3 per (condim-3) contact, plus 14 joint limits and 16 friction-loss rows
    (12 leg joints, 4 wheel hinges): 162."""
    assert world_capacity(model) == (44, 162)
    data = mujoco.MjData(model)
    data.qpos[:] = model.key("home").qpos
    mujoco.mj_forward(model, data)
    assert 0 < data.ncon <= 44 and data.nefc <= 162


@pytest.mark.parametrize("sizes", ({"njmax": 20}, {"naconmax": 5}))
def test_warp_flags_worlds_that_lose_constraints_to_small_buffers(model, sizes):
    backend = sim.make_backend("warp", model, N_SUBSTEPS, nworld=N_WORLDS,
                               device=_warp_device(), **sizes)
    trajectory = _rollout(backend, model, _controls(model)[:, :1])
    assert np.asarray(trajectory[0].diverged).all()


@pytest.mark.xdist_group("mjx-step")
@pytest.mark.parametrize("name", ("cpu", "mjx"))
def test_a_diverged_world_is_flagged_and_does_not_poison_the_batch(name, model, mjx_backend):
    backend = mjx_backend if name == "mjx" else sim.make_backend("cpu", model, N_SUBSTEPS)
    key = model.key("home")
    qpos = np.tile(key.qpos, (N_WORLDS, 1))
    qvel = np.zeros((N_WORLDS, model.nv))
    qvel[1, 6] = np.nan                                      # one world's state is broken
    ctrl = jnp.tile(jnp.asarray(key.ctrl), (N_WORLDS, 1))
    init, step = _jitted(backend)
    # The arguments of `_rollout`'s calls (no params), so that MJX's compiled step is reused.
    state = init(jnp.asarray(qpos), jnp.asarray(qvel), ctrl, None)
    for _ in range(3):
        state = step(state, ctrl, None)
    diverged = np.asarray(state.diverged)
    assert diverged.tolist() == [False, True, False]
    healthy = np.asarray(state.measurements.qpos)[[0, 2]]
    assert np.all(np.isfinite(healthy))
    np.testing.assert_allclose(healthy[0], healthy[1], atol=1e-6)   # same start, same result


def test_a_wheel_turned_past_the_state_bound_is_not_diverged_a_joint_flung_there_is(model):
    """The wheels' spin hinges are unlimited: 1000 rad is 27 m rolled, a long ride, not a
    blow-up; every other qpos entry stays held to MAX_STATE, and non-finite is always out."""
    from skaterl.sim import base
    backend = sim.make_backend("cpu", model, N_SUBSTEPS)
    bounded = backend.bounded_qpos
    wheels = [model.joint(f"{w}_wheel_spin").qposadr[0] for w in board.WHEELS]
    assert not bounded[wheels].any() and bounded.sum() == model.nq - len(wheels)
    qpos, qvel = jnp.asarray(model.key("home").qpos), jnp.zeros(model.nv)
    rolled = qpos.at[jnp.asarray(wheels)].set(40.0 / board.DEFAULT.wheel_radius)   # 40 m
    assert not bool(base.is_diverged(rolled, qvel, bounded))
    assert bool(base.is_diverged(rolled, qvel))                  # without the mask it was
    assert bool(base.is_diverged(qpos.at[0].set(2 * base.MAX_STATE), qvel, bounded))
    assert bool(base.is_diverged(rolled.at[wheels[0]].set(jnp.inf), qvel, bounded))


def test_cpu_backend_runs_inside_jit_vmap_and_scan_with_per_world_models(model):
    worlds = [model, _with_deck_mass(model, 3.0), _with_deck_mass(model, 6.0)]
    backend = sim.make_backend("cpu", model, N_SUBSTEPS, world_models=worlds)
    key = model.key("home")
    qpos = jnp.tile(jnp.asarray(key.qpos), (N_WORLDS, 1))
    qvel = jnp.zeros((N_WORLDS, model.nv)).at[:, 0].set(0.5)    # pelvis shoved forward
    ctrl = jnp.tile(jnp.asarray(key.ctrl), (N_WORLDS, 1))

    @jax.jit
    def unroll(qpos, qvel):
        state = jax.vmap(backend.init)(qpos, qvel, ctrl)
        step = jax.vmap(backend.step)
        return jax.lax.scan(lambda s, _: (step(s, ctrl), s.measurements.qpos[:, 0]),
                            state, None, length=10)

    final, xs = unroll(qpos, qvel)
    assert xs.shape == (10, N_WORLDS)
    # Each world equals plain C MuJoCo stepping with its own model; the backend starts every
    # control step's solver cold (zero warm start), which keeps the batch deterministic.
    for world, world_model in enumerate(worlds):
        data = mujoco.MjData(world_model)
        # The same float32-rounded inputs the jitted code received.
        data.qpos[:], data.qvel[:] = np.asarray(qpos[world]), np.asarray(qvel[world])
        data.ctrl[:] = np.asarray(ctrl[world])
        for _ in range(10):
            data.qacc_warmstart[:] = 0.0
            for _ in range(N_SUBSTEPS):
                mujoco.mj_step(world_model, data)
        np.testing.assert_allclose(np.asarray(final.measurements.qpos[world]), data.qpos,
                                   atol=1e-6)
    decks = np.asarray(final.measurements.qpos[:, model.joint(board.DECK_JOINT).qposadr[0]])
    assert len({round(float(x), 6) for x in decks}) == N_WORLDS    # the models differ


def _with_deck_mass(model, mass):
    randomised = copy.deepcopy(model)
    randomised.body_mass[randomised.body(board.DECK_BODY).id] = mass
    return randomised


def test_double_precision_state_survives_the_float32_round_trip():
    rng = np.random.default_rng(1)
    x = rng.normal(size=1000) * 10.0 ** rng.integers(-3, 4, size=1000)
    hi, lo = cpu_backend._split(x)
    assert hi.dtype == lo.dtype == np.float32
    np.testing.assert_allclose(cpu_backend._join(hi, lo), x, rtol=1e-13, atol=0)


def test_unknown_backend_is_a_clear_error(model):
    with pytest.raises(ValueError, match="unknown backend 'gpu'; choose one of cpu, mjx, warp"):
        sim.make_backend("gpu", model, N_SUBSTEPS)


def test_warp_without_a_gpu_is_a_clear_error(model):
    if sim.warp_unavailable_reason() is None:
        pytest.skip("a GPU with MuJoCo Warp is present")
    with pytest.raises(sim.BackendUnavailableError, match="backend 'warp' is unavailable: .*; "
                                                          "available here: cpu, mjx"):
        sim.make_backend("warp", model, N_SUBSTEPS)
    with pytest.raises(sim.BackendUnavailableError, match="device 'tpu' is not one of"):
        sim.make_backend("warp", model, N_SUBSTEPS, device="tpu")


@pytest.mark.parametrize("bad", ({"nworld": 0}, {"njmax": -3}, {"naconmax": 2.5}))
def test_warp_buffer_sizes_must_be_positive_integers(model, bad):
    if sim.warp_unavailable_reason("cpu") is not None:
        pytest.skip(sim.warp_unavailable_reason("cpu"))
    name = next(iter(bad))
    with pytest.raises(ValueError, match=f"{name} must be a positive integer"):
        sim.make_backend("warp", model, N_SUBSTEPS, device=_warp_device(), **bad)


@pytest.mark.parametrize("bad", (0, -1, 2.5))
def test_substeps_must_be_a_positive_integer(model, bad):
    with pytest.raises(ValueError, match="n_substeps must be a positive integer"):
        sim.make_backend("cpu", model, bad)


def test_cpu_params_give_each_world_the_model_with_those_fields(model):
    """Per-world `params` (domain randomisation) step exactly like a model edited by hand."""
    key = model.key("home")
    backend = sim.make_backend("cpu", model, N_SUBSTEPS)
    friction = np.tile(model.geom_friction, (N_WORLDS, 1, 1)).astype(np.float32)
    friction[1] *= 0.3
    mass = np.tile(model.body_mass, (N_WORLDS, 1)).astype(np.float32)
    mass[2] *= 1.2
    params = {"geom_friction": jnp.asarray(friction), "body_mass": jnp.asarray(mass)}
    qpos = jnp.tile(jnp.asarray(key.qpos, jnp.float32), (N_WORLDS, 1))
    ctrl = jnp.tile(jnp.asarray(key.ctrl, jnp.float32), (N_WORLDS, 1))
    init, step = jax.jit(jax.vmap(backend.init)), jax.jit(jax.vmap(backend.step))
    state = init(qpos, jnp.zeros((N_WORLDS, model.nv)), ctrl, params)
    for _ in range(N_CONTROL_STEPS):
        state = step(state, ctrl, params)
    for world in range(N_WORLDS):
        edited = copy.deepcopy(model)
        edited.geom_friction[:], edited.body_mass[:] = friction[world], mass[world]
        data = mujoco.MjData(edited)
        data.qpos[:], data.ctrl[:] = np.asarray(qpos[world]), np.asarray(ctrl[world])
        for k in range(N_CONTROL_STEPS * N_SUBSTEPS):
            if k % N_SUBSTEPS == 0:
                data.qacc_warmstart[:] = 0.0
            mujoco.mj_step(edited, data)
        np.testing.assert_allclose(state.measurements.qpos[world], data.qpos, atol=1e-6)
    assert float(jnp.abs(state.measurements.qpos[0] - state.measurements.qpos[2]).max()) > 1e-3


def test_cpu_params_that_change_mid_run_reach_only_the_worlds_they_change(model):
    """The backend writes a world's model only when its values change (an episode restart):
    a change must still reach that world, and going back must restore the base model."""
    key = model.key("home")
    backend = sim.make_backend("cpu", model, N_SUBSTEPS)
    base = np.tile(model.geom_friction, (N_WORLDS, 1, 1)).astype(np.float32)
    slippery = base.copy()
    slippery[1, :, 0] = 0.2
    schedule = [base, slippery, slippery, base]          # world 1 changes twice, others never
    qpos = jnp.tile(jnp.asarray(key.qpos, jnp.float32), (N_WORLDS, 1))
    ctrl = jnp.tile(jnp.asarray(key.ctrl, jnp.float32) + 0.2, (N_WORLDS, 1))
    init, step = jax.jit(jax.vmap(backend.init)), jax.jit(jax.vmap(backend.step))
    state = init(qpos, jnp.zeros((N_WORLDS, model.nv)), ctrl, {"geom_friction": base})
    for friction in schedule:
        state = step(state, ctrl, {"geom_friction": jnp.asarray(friction)})
    for world in range(N_WORLDS):
        edited = copy.deepcopy(model)
        data = mujoco.MjData(edited)
        data.qpos[:], data.ctrl[:] = np.asarray(qpos[world]), np.asarray(ctrl[world])
        for friction in schedule:
            edited.geom_friction[:] = friction[world]
            data.qacc_warmstart[:] = 0.0
            for _ in range(N_SUBSTEPS):
                mujoco.mj_step(edited, data)
        np.testing.assert_allclose(state.measurements.qpos[world], data.qpos, atol=1e-6)
    assert float(jnp.abs(state.measurements.qpos[0] - state.measurements.qpos[1]).max()) > 1e-6


def test_params_outside_the_randomisable_fields_are_refused(model):
    backend = sim.make_backend("cpu", model, N_SUBSTEPS)
    with pytest.raises(ValueError, match="cannot be randomised.*geom_friction"):
        backend.check_params({"opt_timestep": jnp.zeros(1)})
    with pytest.raises(ValueError, match="shape"):
        backend.check_params({"body_mass": jnp.zeros(3)})
