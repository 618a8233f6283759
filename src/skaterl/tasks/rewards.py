"""Reward terms: one small pure function each, returning an unweighted value.

Each task's reward-term table (`Task.reward_terms`) says which terms it scores, with what
inputs and default scale; the scales in use live in the task config (`reward.scales`). A
positive scale rewards, a negative one penalises. Sources: walking paper (Thibault et al.
2024, r1–r17), skateboarding paper (Thibault et al. 2024b, five deck terms), clocks after Singh
et al. Frames: `world` is the inertial frame, `heading` the world frame turned by the robot's
yaw.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from skaterl.tasks.frames import _jnp

if TYPE_CHECKING:
    import jax


class _JaxNumpy:
    """`jax.numpy`, imported when the first term is scored: the task's term tables name these
    functions, and `skaterl deploy-sim` builds a task's defaults on a machine without JAX."""

    def __getattr__(self, name):
        return getattr(_jnp(), name)


jnp = _JaxNumpy()


# -- walking paper ------------------------------------------------------------------------
def linvel_tracking(command_xy, linvel_xy, sigma):
    """exp(−‖v_cmd − v‖² / σ), σ in (m/s)²; walking r1 (CoM velocity, heading frame) and
    skateboarding r1 (deck velocity, heading frame)."""
    return jnp.exp(-jnp.sum(jnp.square(command_xy - linvel_xy)) / sigma)


def yaw_rate_tracking(command_yaw_rate, yaw_rate, sigma):
    """exp(−(ψ̇_cmd − ψ̇)² / σ), σ in (rad/s)²; walking r2 (base) and skateboarding r2 (deck)."""
    return jnp.exp(-jnp.square(command_yaw_rate - yaw_rate) / sigma)


def base_vertical_speed(base_linvel_world):
    """ż² of the base, (m/s)²; walking r3."""
    return jnp.square(base_linvel_world[2])


def torso_tilt_rate(base_angvel_local):
    """φ̇² + θ̇², (rad/s)²; walking r4."""
    return jnp.sum(jnp.square(base_angvel_local[:2]))


def torso_tilt(roll, pitch):
    """φ² + θ², rad²; walking r5."""
    return jnp.square(roll) + jnp.square(pitch)


def torque(actuator_force):
    """√Στ² + Σ|τ|, N·m; walking r6 (grouping as in the Barkour tutorial)."""
    return jnp.sqrt(jnp.sum(jnp.square(actuator_force))) + jnp.sum(jnp.abs(actuator_force))


def action_rate(action, last_action):
    """Σ(a_t − a_{t−1})²; walking r7."""
    return jnp.sum(jnp.square(action - last_action))


def stand_still(joint_pos, default_pos, command, threshold):
    """Σ|q − q_default| while ‖command‖ < threshold, rad; walking r8."""
    return jnp.sum(jnp.abs(joint_pos - default_pos)) * (jnp.linalg.norm(command) < threshold)


def early_termination(terminated):
    """1 on the step a fall ends the episode (not on time-outs); walking r9."""
    return terminated.astype(jnp.float32)


def _clock_score(clock, normalised):
    """tan(π/4 · clock · n) ∈ [−1, 1] (Singh et al.): +1 when the measurement matches the clock."""
    return jnp.tan(jnp.pi / 4 * clock * normalised)


def gait_contact_force(swing, foot_force, full_force):
    """Σ_feet tan(π/4 · (−swing) · n_F), n_F = 2·min(F, F_full)/F_full − 1; walking r10.

    Loaded feet score +1 in stance and −1 in swing; unloaded feet the opposite."""
    normalised = 2.0 * jnp.minimum(foot_force, full_force) / full_force - 1.0
    return jnp.sum(_clock_score(-swing, normalised))


def gait_swing_speed(swing, foot_speed, full_speed):
    """Σ_feet tan(π/4 · swing · n_v), n_v = 2·min(‖v‖, v_full)/v_full − 1; walking r11.

    Moving feet score +1 in swing and −1 in stance; still feet the opposite."""
    normalised = 2.0 * jnp.minimum(foot_speed, full_speed) / full_speed - 1.0
    return jnp.sum(_clock_score(swing, normalised))


def contact_force_excess(foot_force, limit):
    """Σ_feet max(F − limit, 0), N; walking r12 (only forces above 1500 N)."""
    return jnp.sum(jnp.maximum(foot_force - limit, 0.0))


def gait_phase_change(was_in_contact, in_contact, swing, steps_in_state, min_steps):
    """Number of feet whose contact changed this step into the state the clock asks for,
    after holding the previous state for at least `min_steps`; walking r13 ("+1 when the gait
    phase changes", to promote taking steps). The hold keeps a foot that chatters at the
    contact threshold from collecting it every other step. A foot the clock lets be (swing 0,
    `shoves.free_foot_s`) collects it neither way."""
    wanted = jnp.where(in_contact, swing < 0.0, swing > 0.0)
    changed = (was_in_contact != in_contact) & (steps_in_state >= min_steps)
    return jnp.sum(changed & wanted).astype(jnp.float32)


def joint_velocity_rate(qvel, qvel_1, qvel_2):
    """Σ(q̇ₙ − q̇ₙ₋₁)² + Σ(q̇ₙ − 2q̇ₙ₋₁ + q̇ₙ₋₂)², (rad/s)²; walking r14."""
    return (jnp.sum(jnp.square(qvel - qvel_1))
            + jnp.sum(jnp.square(qvel - 2.0 * qvel_1 + qvel_2)))


def pose_bias(joint_pos, default_pos):
    """Σ(q − q_default)², rad²; walking r15."""
    return jnp.sum(jnp.square(joint_pos - default_pos))


def head_over_base(head_xy_world, base_xy_world):
    """(x_base − x_head)² + (y_base − y_head)², m²; walking r16."""
    return jnp.sum(jnp.square(base_xy_world - head_xy_world))


def base_height(base_z, target):
    """(z_base − target)², m²; walking r17 (target 0.8 m)."""
    return jnp.square(base_z - target)


# -- skateboarding paper ------------------------------------------------------------------
def right_foot_speed_on_deck(right_foot_linvel_world, on_deck, cap):
    """min(‖v_right‖², cap) while the foot is on the deck, (m/s)²; skateboarding r3.

    The paper's ‖v_right‖² pays the foot for riding along; the cap (the top commanded speed
    squared) keeps it from paying for anything faster than the board should go."""
    return jnp.minimum(jnp.sum(jnp.square(right_foot_linvel_world)), cap) * on_deck


def right_foot_slip_on_deck(deck_linvel_xy, right_foot_linvel_xy):
    """‖v_deck,xy − v_right,xy‖², (m/s)²; skateboarding r4."""
    return jnp.sum(jnp.square(deck_linvel_xy - right_foot_linvel_xy))


def right_foot_off_placement(sole_in_deck_xy, placement_xy):
    """‖p_right − p_placed‖², m²: the right sole's distance over the deck from where the ride
    started it (a foot creeping across the deck reaches its edge ~10 s later)."""
    return jnp.sum(jnp.square(sole_in_deck_xy - placement_xy))


def right_foot_placement_tracking(sole_in_deck_xy, placement_xy, sigma):
    """exp(−‖p_right − p_placed‖² / σ), σ in m²: the right sole kept where the ride started it
    over the deck. Unlike the squared distance (`right_foot_off_placement`, flat at 0), the
    kernel is steepest a few cm out, where a slow creep begins."""
    return jnp.exp(-jnp.sum(jnp.square(sole_in_deck_xy - placement_xy)) / sigma)


def right_foot_rotation_on_deck(deck_angvel_xy, right_foot_angvel_xy):
    """‖ω_deck,xy − ω_right,xy‖², (rad/s)²; skateboarding r5."""
    return jnp.sum(jnp.square(deck_angvel_xy - right_foot_angvel_xy))


def deck_roll(roll):
    """φ_deck², rad²: the deck's roll on its trucks (0 level)."""
    return jnp.square(roll)


def pelvis_beside_deck_foot(pelvis_from_sole_y, swing):
    """y², m², of the pelvis from the right sole across the heading frame (level) while the
    clock swings the left foot: on one foot the rider's weight (its pelvis: the upper body is
    fixed) beside the foot it stands on; 0 in the double support."""
    return jnp.where(swing > 0, jnp.square(pelvis_from_sole_y), 0.0)


def pelvis_beside_tracking(pelvis_from_sole_y, target_y, sigma):
    """exp(−(y − y*)² / σ), σ in m²: the pelvis from the right sole across the heading frame
    against where the push reference stands it at this step's clock (`Reference.pelvis_beside`):
    between the feet while both push, over the deck foot before and while the left one swings."""
    return jnp.exp(-jnp.square(pelvis_from_sole_y - target_y) / sigma)


def com_over_deck(com_beside_y, window, sigma):
    """exp(−y² / σ), σ in m², of the whole-body CoM from the deck centre's line (horizontal,
    across the deck's heading) in `window` (the left foot's swing and the lead before it,
    `gait.within_swing`); 0 outside it."""
    return jnp.where(window, jnp.exp(-jnp.square(com_beside_y) / sigma), 0.0)


def push_foot_load(foot_force, share_max):
    """max(F_left / (F_left + F_right) − share_max, 0)²: the share of the soles' load the left
    (push) foot carries beyond `share_max`; 0 while it carries no more, or is up."""
    share = foot_force[0] / jnp.maximum(foot_force[0] + foot_force[1], 1.0)
    return jnp.square(jnp.maximum(share - share_max, 0.0))


def foot_surface(on_deck, on_ground, want_deck, swing):
    """In stance (swing indicator < 0, weighted by its depth), +1 for a foot on the surface
    its stance wants (the deck where `want_deck`, else the ground), −1 on the other; 0 in the
    swing: the glide's left foot (`tasks.glide`)."""
    stance = jnp.clip(-swing, 0.0, 1.0)
    right = jnp.where(want_deck, on_deck, on_ground)
    wrong = jnp.where(want_deck, on_ground, on_deck)
    return stance * (right.astype(jnp.float32) - wrong.astype(jnp.float32))


def foot_air_time(was_in_contact, in_contact, air_steps, dt, threshold, cap):
    """At a touchdown, min(T_air, cap) − threshold (s), else 0 (Playground's feet_air_time):
    a foot that lands after a long swing earns it, one that taps the ground pays it."""
    touchdown = in_contact & ~was_in_contact
    return jnp.where(touchdown, jnp.minimum(air_steps * dt, cap) - threshold, 0.0)


def total(terms: dict[str, jax.Array], scales: dict[str, float], dt: float,
          clip_at_zero: bool = True) -> jax.Array:
    """Σ scale·term·dt, clipped to [0, 1e4] when `clip_at_zero` (Barkour tutorial, which the
    walking paper follows)."""
    weighted = sum(scales[name] * value for name, value in terms.items()) * dt
    return jnp.clip(weighted, 0.0, 1e4) if clip_at_zero else weighted
