"""Frames and deck geometry, written once for JAX and numpy (`xp`, default jax.numpy): the
task and the JAX-free deploy runner compute them with the same code. Importing this module
does not import JAX."""

from __future__ import annotations

from skaterl.specs import skateboard as board

DECK_HALF = (board.DEFAULT.deck_length / 2, board.DEFAULT.deck_width / 2,
             board.DEFAULT.deck_thickness / 2)


def _jnp():
    import jax.numpy as jnp
    return jnp


def quat_to_matrix(q, xp=None):
    """Rotation matrix of a unit quaternion (w, x, y, z)."""
    xp = xp or _jnp()
    w, x, y, z = q
    return xp.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])


def roll_pitch_yaw(q, xp=None):
    """Z-Y-X Euler angles (rad) of a quaternion (w, x, y, z)."""
    xp = xp or _jnp()
    w, x, y, z = q
    roll = xp.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = xp.arcsin(xp.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = xp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def to_heading(vec_world, yaw, xp=None):
    """A world vector seen in the heading frame (world turned by `yaw` about z)."""
    xp = xp or _jnp()
    c, s = xp.cos(yaw), xp.sin(yaw)
    return xp.stack([c * vec_world[0] + s * vec_world[1], -s * vec_world[0] + c * vec_world[1],
                     vec_world[2]])


def projected_gravity(quat, xp=None):
    """The world's down direction in the body frame."""
    xp = xp or _jnp()
    return quat_to_matrix(quat, xp).T @ xp.array([0.0, 0.0, -1.0])


def in_deck_frame(point, deck_pos, deck_quat, xp=None):
    """World points (..., 3) in the deck's frame (origin at the deck centre, x towards the
    nose)."""
    xp = xp or _jnp()
    return (point - deck_pos) @ quat_to_matrix(deck_quat, xp)


def sole_on_deck(sole_pos, sole_force, deck_pos, deck_quat, on_deck, contact_force, xp=None):
    """Right sole over the deck outline (plus a margin), near its top, and loaded."""
    xp = xp or _jnp()
    local = in_deck_frame(sole_pos, deck_pos, deck_quat, xp)
    inside = xp.all(xp.abs(local[:2]) < xp.array(DECK_HALF[:2]) + on_deck.margin_xy)
    near_top = local[2] < DECK_HALF[2] + on_deck.max_height
    return inside & near_top & (sole_force > contact_force)


def sole_flat_on_deck(sole_quat, deck_quat, tolerance, xp=None):
    """The sole's normal within `tolerance` rad of the deck's."""
    xp = xp or _jnp()
    cos = quat_to_matrix(sole_quat, xp)[:, 2] @ quat_to_matrix(deck_quat, xp)[:, 2]
    return cos > xp.cos(tolerance)


def fallen(base_z, gravity_local, joint_pos, joint_low, joint_high, termination, xp=None):
    """Base below `min_base_height`, torso tilted past `max_tilt`, or a joint past its limit
    by more than `joint_limit_margin` (the walking paper's terminations)."""
    xp = xp or _jnp()
    tilt = xp.arccos(xp.clip(-gravity_local[2], -1.0, 1.0))
    margin = termination.joint_limit_margin
    out_of_limits = xp.any((joint_pos < joint_low - margin) | (joint_pos > joint_high + margin))
    return (base_z < termination.min_base_height) | (tilt > termination.max_tilt) | out_of_limits


def heading_yaw_rate_command(target, yaw, gain, max_yaw_rate, xp=None, turn_rate=0.0):
    """ψ̇_cmd = clip(ψ̇_turn + gain · wrap(ψ_target − ψ), ±max) (rad/s): legged_gym's heading
    command, with a joystick's turn rate fed forward (its target turning at that rate)."""
    xp = xp or _jnp()
    delta = target - yaw
    return xp.clip(turn_rate + gain * xp.arctan2(xp.sin(delta), xp.cos(delta)),
                   -max_yaw_rate, max_yaw_rate)
