import math

import mujoco
import numpy as np
import pytest

from conftest import quat_roll, quat_yaw, step_for
from skaterl.models import scene
from skaterl.specs import reemc
from skaterl.specs import skateboard as board

SPEC = board.DEFAULT
RIDER_LOAD = 75.0   # kg on the deck centre: a rider's weight, rigidly carried (issue 13)


@pytest.fixture(scope="module")
def ridden_board() -> mujoco.MjModel:
    """The board scene with a 75 kg load fixed at the deck centre (low, so it cannot tip)."""
    spec = scene.build_spec("board")
    rider = spec.body(board.DECK_BODY).add_body(name="rider_load")
    rider.explicitinertial = True
    rider.mass, rider.ipos = RIDER_LOAD, (0.0, 0.0, 0.0)
    rider.fullinertia = (3.0, 3.0, 3.0, 0.0, 0.0, 0.0)
    return spec.compile()


def _rolling(model, speed=1.0):
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    data.qvel[0] = speed
    for wheel in board.WHEELS:
        data.qvel[model.joint(f"{wheel}_wheel_spin").dofadr[0]] = speed / SPEC.wheel_radius
    return model, data


def _coast_deceleration(model, seconds=3.0):
    """Deck deceleration (m/s²) fitted over a coast from 1 m/s, while it still rolls."""
    model, data = _rolling(model, 1.0)
    speeds = []
    for _ in range(int(round(seconds / model.opt.timestep))):
        mujoco.mj_step(model, data)
        speeds.append(data.qvel[0])
    speeds = np.array(speeds)
    t = np.arange(1, len(speeds) + 1) * model.opt.timestep
    rolling = (t > 0.1) & (speeds > 0.05)
    return -np.polyfit(t[rolling], speeds[rolling], 1)[0], data


def _lean_torque(model, data, torque):
    deck = model.body(board.DECK_BODY).id

    def apply(_):
        data.xfrc_applied[deck, 3] = torque
    return apply


def _hanger_in_deck(model, data, truck):
    deck = data.xmat[model.body(board.DECK_BODY).id].reshape(3, 3)
    hanger = data.xmat[model.body(f"{truck}_truck").id].reshape(3, 3)
    return deck.T @ hanger


def _steer(model, data, truck):
    """Hanger yaw relative to the deck (rad), positive = wheels point left."""
    rel = _hanger_in_deck(model, data, truck)
    return math.atan2(-rel[0, 1], rel[1, 1])


def _lean_over_truck(model, data, truck):
    """Roll of the deck relative to the hanger (rad), > 0 = right edge down."""
    rel = _hanger_in_deck(model, data, truck)
    return -math.atan2(rel[2, 1], rel[1, 1])


def test_board_dimensions_and_mass_are_a_real_street_deck(board_scene):
    model = board_scene.model
    half = model.geom_size[model.geom(board.DECK_GEOM).id]
    assert 2 * half[0] == pytest.approx(0.80) and 2 * half[1] == pytest.approx(0.21)
    assert model.body_subtreemass[model.body(board.DECK_BODY).id] == pytest.approx(SPEC.mass)
    assert 2.0 < SPEC.mass < 4.0
    assert SPEC.deck_top_height == pytest.approx(0.092, abs=0.01)


def test_ridden_board_coasts_down_at_c_rr_times_g(ridden_board):
    """A 75 kg rider on the board: deceleration ≈ c_rr·g (rolling resistance c_rr·N per wheel)."""
    decel, data = _coast_deceleration(ridden_board)
    assert decel == pytest.approx(SPEC.rolling_resistance * 9.81, rel=0.2)
    assert 0.6 < data.qvel[0] < 0.9                    # still rolling after 3 s
    assert abs(data.qpos[1]) < 1e-3 and abs(quat_yaw(data.qpos[3:7])) < 1e-3


def test_bare_board_brakes_with_the_torque_calibrated_at_the_ridden_load(board_scene):
    """The wheel friction loss is the ridden load's rolling resistance, whatever the board
    carries (MuJoCo has no cheap load-proportional form): bare, the board stops in ~0.5 s."""
    decel, data = _coast_deceleration(board_scene.model, seconds=1.0)
    spin_inertia = SPEC.wheel_mass * SPEC.wheel_radius ** 2 / 2
    force = 4 * SPEC.wheel_frictionloss / SPEC.wheel_radius
    expected = force / (SPEC.mass + 4 * spin_inertia / SPEC.wheel_radius ** 2)
    assert decel == pytest.approx(expected, rel=0.1)
    assert abs(data.qvel[0]) < 1e-3 and abs(data.qpos[1]) < 1e-3     # stopped, straight


def test_wheel_friction_loss_is_c_rr_at_a_quarter_of_robot_plus_board(board_scene):
    model = board_scene.model
    assert SPEC.ridden_load == pytest.approx(reemc.total_mass() + SPEC.mass, abs=0.1)
    per_wheel = SPEC.rolling_resistance * SPEC.ridden_load * 9.81 / 4
    for wheel in board.WHEELS:
        dof = model.joint(f"{wheel}_wheel_spin").dofadr[0]
        assert model.dof_frictionloss[dof] == pytest.approx(per_wheel * SPEC.wheel_radius)


@pytest.mark.parametrize("torque", (-5.0, 5.0))
def test_tilted_deck_turns_toward_the_lean(ridden_board, torque):
    model, data = _rolling(ridden_board, 1.0)
    step_for(model, data, 1.0, _lean_torque(model, data, torque))
    lean = quat_roll(data.qpos[3:7])              # > 0: right edge down (about +x)
    assert abs(lean) > 0.01
    yaw_rate = data.qvel[5]
    assert np.sign(yaw_rate) == -np.sign(lean)    # left edge down (lean < 0) turns left
    front, rear = _steer(model, data, "front"), _steer(model, data, "rear")
    assert front == pytest.approx(-rear, rel=0.1)
    # Lean-to-steer from the kingpin geometry: tan σ = tan λ · sin γ, γ the lean over the truck.
    assert front == pytest.approx(SPEC.steer_angle(-_lean_over_truck(model, data, "front")),
                                  rel=0.05)
    # Kinematic bicycle: yaw rate = v · 2 tan σ / wheelbase.
    assert yaw_rate == pytest.approx(data.qvel[0] * 2 * math.tan(front) / SPEC.wheelbase,
                                     rel=0.15)


def test_the_ridden_deck_rolls_more_than_the_trucks_law_for_its_turn(ridden_board):
    """The law holds over the hangers (above), but the loaded wheels sink into the soft contact
    and the hangers tilt with the deck: over the ground the deck rolls ~1.2 × the lean the law
    gives its turn (a rider's deck, t3's, ~1.5 ×: `reward.turn_lean_factor`)."""
    for torque in (-10.0, 10.0):
        model, data = _rolling(ridden_board, 1.0)
        step_for(model, data, 1.0, _lean_torque(model, data, torque))
        roll = quat_roll(data.qpos[3:7])
        law = -float(SPEC.lean_for_turn(data.qvel[5], np.linalg.norm(data.qvel[:2]), np))
        assert 0.75 < law / roll < 0.87                  # 0.82
        assert _lean_over_truck(model, data, "front") == pytest.approx(law, rel=0.05)


def test_trucks_recentre_when_the_deck_is_released(board_scene):
    """The bare board (a rigid 75 kg load on the deck sits above the pivot axes, an inverted
    pendulum that only a balancing rider holds up): the bushings bring the hangers back."""
    model, data = _rolling(board_scene.model, 1.0)
    step_for(model, data, 0.5, _lean_torque(model, data, 1.2))
    pivots = [model.joint(f"{t}_truck_pivot").qposadr[0] for t in board.TRUCKS]
    assert min(abs(data.qpos[pivots])) > 0.003     # 0.0042 rad; from ~2 N·m a wheel lifts
    step_for(model, data, 1.0, _lean_torque(model, data, 0.0))
    assert max(abs(data.qpos[pivots])) < 5e-4
    assert abs(data.qvel[5]) < 2e-3


def test_board_does_not_tip_over_by_itself(board_scene):
    model = board_scene.model
    data = scene.home_data(board_scene)
    step_for(model, data, 5.0)
    assert abs(quat_roll(data.qpos[3:7])) < 1e-3
    assert data.qpos[2] == pytest.approx(SPEC.deck_centre_height, abs=2e-3)
    assert np.linalg.norm(data.qpos[:2]) < 1e-3   # and does not creep away


def test_wheels_only_touch_the_floor(board_scene):
    model = board_scene.model
    floor = model.geom("floor").id
    feet_bits = 2   # feet and deck-top contact bit
    for wheel in board.WHEELS:
        g = model.geom(f"{wheel}_wheel").id
        assert model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE
        assert model.geom_condim[g] == 3      # sliding only: the hinge carries rolling resistance
        assert model.geom_conaffinity[g] & model.geom_contype[floor]
        assert not (model.geom_conaffinity[g] & feet_bits) and model.geom_contype[g] == 0


def test_rolling_resistance_randomisation_scales_the_wheel_friction_loss(skate_scene):
    """`wheel_rolling_scale` multiplies the wheel hinges' friction loss (the rolling
    resistance) and nothing else's; the wheel contacts keep their friction."""
    import jax

    from skaterl.tasks import config as task_config
    from skaterl.tasks import randomize

    model = skate_scene.model
    index = randomize.ModelIndex.of(model)
    dr = task_config.base_config().domain_randomization
    wheels = [model.joint(f"{w}_wheel_spin").dofadr[0] for w in board.WHEELS]
    assert sorted(index.wheel_dofs) == sorted(wheels)
    others = np.setdiff1d(np.arange(model.nv), wheels)
    low, high = dr.friction.wheel_rolling_scale
    scales = []
    for seed in range(8):
        params = randomize.sample_params(model, index, dr, jax.random.PRNGKey(seed))
        loss = np.asarray(params["dof_frictionloss"])
        scale = loss[wheels] / model.dof_frictionloss[wheels]
        np.testing.assert_allclose(scale, scale[0], rtol=1e-6)        # one board, one scale
        np.testing.assert_allclose(loss[others], model.dof_frictionloss[others], rtol=1e-6)
        wheel_geoms = [model.geom(f"{w}_wheel").id for w in board.WHEELS]
        np.testing.assert_allclose(np.asarray(params["geom_friction"])[wheel_geoms],
                                   model.geom_friction[wheel_geoms], rtol=1e-6)
        scales.append(scale[0])
    assert low <= min(scales) < max(scales) <= high
