"""Each reward term on hand-built measurements with a known answer."""

import jax.numpy as jnp
import numpy as np
import pytest

from skaterl.tasks import rewards as R

STANCE, SWING = -1.0, 1.0


def f(x):
    return float(x)


def test_tracking_is_one_on_target_and_exp_minus_one_at_sigma():
    sigma = 0.25
    assert f(R.linvel_tracking(jnp.array([0.5, 0.0]), jnp.array([0.5, 0.0]), sigma)) == 1.0
    off = jnp.array([0.5 + np.sqrt(sigma), 0.0])
    assert f(R.linvel_tracking(jnp.array([0.5, 0.0]), off, sigma)) == pytest.approx(np.exp(-1))
    assert f(R.yaw_rate_tracking(0.2, 0.2 + np.sqrt(sigma), sigma)) == pytest.approx(np.exp(-1))


def test_deck_slip_is_zero_when_foot_rides_with_deck_and_grows_quadratically():
    deck = jnp.array([0.8, 0.1])
    assert f(R.right_foot_slip_on_deck(deck, deck)) == 0.0
    one = f(R.right_foot_slip_on_deck(deck, deck + jnp.array([0.1, 0.0])))
    two = f(R.right_foot_slip_on_deck(deck, deck + jnp.array([0.2, 0.0])))
    assert one == pytest.approx(0.01)
    assert two == pytest.approx(4 * one)


def test_foot_rotation_on_deck_compares_roll_pitch_rates_only():
    deck = jnp.array([0.3, -0.2])
    assert f(R.right_foot_rotation_on_deck(deck, deck)) == 0.0
    rocking = deck + jnp.array([0.0, 0.5])
    assert f(R.right_foot_rotation_on_deck(deck, rocking)) == pytest.approx(0.25)


def test_right_foot_speed_pays_only_on_deck_and_is_capped():
    v = jnp.array([0.6, 0.0, 0.0])
    assert f(R.right_foot_speed_on_deck(v, jnp.array(True), 1.0)) == pytest.approx(0.36)
    assert f(R.right_foot_speed_on_deck(v, jnp.array(False), 1.0)) == 0.0
    assert f(R.right_foot_speed_on_deck(3 * v, jnp.array(True), 1.0)) == 1.0


def test_simple_penalties_have_their_formulas():
    assert f(R.base_vertical_speed(jnp.array([1.0, 2.0, 0.3]))) == pytest.approx(0.09)
    assert f(R.torso_tilt_rate(jnp.array([0.1, 0.2, 5.0]))) == pytest.approx(0.05)
    assert f(R.torso_tilt(0.1, -0.2)) == pytest.approx(0.05)
    assert f(R.torque(jnp.array([3.0, -4.0]))) == pytest.approx(5.0 + 7.0)
    assert f(R.action_rate(jnp.ones(12), jnp.zeros(12))) == 12.0
    assert f(R.pose_bias(jnp.array([0.1, 0.2]), jnp.zeros(2))) == pytest.approx(0.05)
    assert f(R.head_over_base(jnp.array([0.1, 0.0]), jnp.array([0.0, 0.2]))) == pytest.approx(0.05)
    assert f(R.base_height(0.75, 0.8)) == pytest.approx(0.0025)
    assert f(R.early_termination(jnp.array(True))) == 1.0


def test_stand_still_applies_only_below_the_command_threshold():
    q, q0 = jnp.array([0.1, -0.2]), jnp.zeros(2)
    assert f(R.stand_still(q, q0, jnp.array([0.05, 0.0, 0.0]), 0.1)) == pytest.approx(0.3)
    assert f(R.stand_still(q, q0, jnp.array([0.5, 0.0, 0.0]), 0.1)) == 0.0


def test_contact_force_clock_rewards_load_in_stance_and_penalises_it_in_swing():
    full = 371.0
    loaded, unloaded = jnp.array([full, full]), jnp.zeros(2)
    assert f(R.gait_contact_force(jnp.array([STANCE, STANCE]), loaded, full)) == pytest.approx(2)
    assert f(R.gait_contact_force(jnp.array([SWING, SWING]), loaded, full)) == pytest.approx(-2)
    assert f(R.gait_contact_force(jnp.array([SWING, STANCE]), unloaded, full)) == pytest.approx(0)
    half = jnp.array([full / 2, full / 2])      # n_F = 0: neither reward nor penalty
    assert f(R.gait_contact_force(jnp.array([STANCE, SWING]), half, full)) == pytest.approx(0)


def test_swing_speed_clock_rewards_moving_swing_feet_and_still_stance_feet():
    full = 0.2
    assert f(R.gait_swing_speed(jnp.array([SWING, STANCE]), jnp.array([0.5, 0.0]), full)) \
        == pytest.approx(2)
    assert f(R.gait_swing_speed(jnp.array([STANCE, SWING]), jnp.array([0.5, 0.0]), full)) \
        == pytest.approx(-2)


def test_contact_force_excess_counts_only_force_above_the_limit():
    assert f(R.contact_force_excess(jnp.array([1600.0, 900.0]), 1500.0)) == pytest.approx(100)


def test_phase_change_pays_for_touchdowns_and_liftoffs_the_clock_asks_for():
    was = jnp.array([False, True])
    now = jnp.array([True, False])
    held = jnp.array([10, 10])
    assert f(R.gait_phase_change(was, now, jnp.array([STANCE, SWING]), held, 5)) == 2.0
    assert f(R.gait_phase_change(was, now, jnp.array([SWING, STANCE]), held, 5)) == 0.0
    assert f(R.gait_phase_change(now, now, jnp.array([STANCE, SWING]), held, 5)) == 0.0
    # a foot the clock lets be (indicator 0, just after a shove) is paid for neither change
    assert f(R.gait_phase_change(was, now, jnp.array([0.0, 0.0]), held, 5)) == 0.0


def test_phase_change_ignores_a_foot_chattering_at_the_contact_threshold():
    was, now = jnp.array([False, True]), jnp.array([True, False])
    just_changed = jnp.array([1, 1])
    assert f(R.gait_phase_change(was, now, jnp.array([STANCE, SWING]), just_changed, 5)) == 0.0


def test_joint_velocity_rate_sees_first_and_second_differences():
    v = jnp.ones(3)
    assert f(R.joint_velocity_rate(v, v, v)) == 0.0
    # a ramp: first difference 1 per joint, second difference 0
    assert f(R.joint_velocity_rate(3 * v, 2 * v, 1 * v)) == pytest.approx(3.0)


def test_total_scales_by_dt_and_clips_negative_sums_to_zero():
    terms = {"a": jnp.asarray(1.0), "b": jnp.asarray(2.0)}
    assert f(R.total(terms, {"a": 3.0, "b": -1.0}, 0.02)) == pytest.approx(0.02)
    assert f(R.total(terms, {"a": 1.0, "b": -1.0}, 0.02)) == 0.0


def test_push_foot_load_charges_only_the_left_feet_share_beyond_the_limit_squared():
    assert f(R.push_foot_load(jnp.array([200.0, 600.0]), 0.3)) == 0.0         # 25 %
    assert f(R.push_foot_load(jnp.array([0.0, 0.0]), 0.3)) == 0.0             # both up
    assert f(R.push_foot_load(jnp.array([480.0, 320.0]), 0.3)) == pytest.approx(0.09)  # 60 %
    assert f(R.push_foot_load(jnp.array([800.0, 0.0]), 0.3)) == pytest.approx(0.49)
