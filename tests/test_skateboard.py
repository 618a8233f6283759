import math

import mujoco
import numpy as np
import pytest

from conftest import quat_roll, quat_yaw, step_for
from skaterl.models import scene
from skaterl.specs import skateboard as board

SPEC = board.DEFAULT


def _rolling(board_scene, speed=1.0):
    model = board_scene.model
    data = scene.home_data(board_scene)
    data.qvel[0] = speed
    for wheel in board.WHEELS:
        data.qvel[model.joint(f"{wheel}_wheel_spin").dofadr[0]] = speed / SPEC.wheel_radius
    return model, data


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


def test_board_given_1_m_per_s_rolls_straight_and_slows_slowly(board_scene):
    model, data = _rolling(board_scene, 1.0)
    step_for(model, data, 3.0)
    speed = data.qvel[0]
    assert 0.7 < speed < 0.98                     # rolling friction, not a brake
    assert abs(data.qpos[1]) < 1e-3 and abs(quat_yaw(data.qpos[3:7])) < 1e-3
    # Coast-down deceleration ≈ rolling-resistance coefficient × g.
    decel = (1.0 - speed) / 3.0
    assert decel == pytest.approx(SPEC.rolling_resistance * 9.81, rel=0.35)


@pytest.mark.parametrize("torque", (-1.2, 1.2))
def test_tilted_deck_turns_toward_the_lean(board_scene, torque):
    model, data = _rolling(board_scene, 1.0)
    step_for(model, data, 1.0, _lean_torque(model, data, torque))
    lean = quat_roll(data.qpos[3:7])              # > 0: right edge down (about +x)
    assert abs(lean) > 0.005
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


def test_trucks_recentre_when_the_deck_is_released(board_scene):
    model, data = _rolling(board_scene, 1.0)
    step_for(model, data, 0.5, _lean_torque(model, data, 1.2))
    pivots = [model.joint(f"{t}_truck_pivot").qposadr[0] for t in board.TRUCKS]
    assert min(abs(data.qpos[pivots])) > 0.005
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
        assert model.geom_conaffinity[g] & model.geom_contype[floor]
        assert not (model.geom_conaffinity[g] & feet_bits) and model.geom_contype[g] == 0
