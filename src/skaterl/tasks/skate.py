"""`skate`: push skateboarding for REEM-C (the skateboarding paper), on the `skate` scene.

Start: right foot on the deck, left foot on the ground. Observation (54) = the walking
observation + deck position relative to the base (3) + deck linear and angular velocity (6),
all in the robot's heading frame. Command: ẋ ∈ [0, 1] m/s, ẏ = ψ̇ = 0. Gait: 0.75 s double
support, then 1.0 s with the left foot swinging (pushing and lifting); the right foot is always
in stance. Rewards: the walking terms with their weights plus the paper's five deck terms.
The episode ends on a fall or when the right foot has been off the deck for too long.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import ml_collections

from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config
from skaterl.tasks import gait
from skaterl.tasks import rewards as R
from skaterl.tasks.base import LeggedTask
from skaterl.tasks.frames import (heading_yaw_rate_command, roll_pitch_yaw, sole_flat_on_deck,
                                  sole_on_deck, to_heading)

SKATE_REWARD_SCALES = {
    # The paper gives no weights or σ for its five terms.
    "deck_linvel_tracking": 3.0,       # (choice) as the walking velocity term r1 it mirrors
    "deck_yaw_rate_tracking": 3.0,     # (choice) as the walking yaw-rate term r2
    "right_foot_speed_on_deck": 0.5,   # (choice) ≈ the 0.4 m/s ride worth one stance score
    # (choice) Slip and rocking of the right foot on the deck are heavy-tailed while the rider
    # learns to stand. At −5 / −0.5 they were 70 % of the penalties after 11M steps, and the
    # clip at 0 supplied most of the reward (mean 0.098 per step against an unclipped 0.014),
    # so a wobbling rider got 0 rather than less (docs/reward_audit.md, "In training").
    "right_foot_slip_on_deck": -2.0,   # 0.1 m/s of slip costs 0.4 cm² of base-height error
    "right_foot_rotation_on_deck": -0.1,   # as the torso-rate term r4
    "left_foot_air_time": 10.0,        # (choice) a 1.0 s swing earns +0.1 per cycle, each tap
                                       # under 0.1 s costs ~0.08 (×dt, at touchdown)
}
# The walking paper's clock weights (r10 0.02, r11 0.2) are 0.4 % and 3 % of the four tracking
# terms (3.0 each); a policy that taps its foot every 60 ms loses almost nothing by ignoring the
# clock. Measured with scripted motions (`tasks.scripted`, `bench/reward_audit.py`), these
# weights make a clock-following push earn the most per step; see docs/reward_audit.md.
SKATE_CLOCK_SCALES = {
    "gait_contact_force": 1.0,         # (choice) r10: a third of a tracking term per foot
    "gait_swing_speed": 1.0,           # (choice) r11
}


def default_config() -> ml_collections.ConfigDict:
    config = task_config.base_config()
    config.gait.double_support = 0.75      # s (skate paper)
    config.gait.single_support = 1.0       # s, left foot in swing (skate paper)
    config.command.lin_vel_x = (0.15, 1.05)   # m/s (skate paper: [0, 1]; ours covers the
                                              # 0.2–1.0 m/s eval grid with a margin)
    config.command.lin_vel_y = (0.0, 0.0)
    config.command.yaw_rate = (0.0, 0.0)
    config.command.zero_probability = 0.0  # (choice) U(0, 1) already holds slow commands
    config.reset.joint_noise = 0.01        # rad (choice: half of walk's, the right sole starts
                                           # flat on a 12 mm deck)
    config.reward.scales.update(SKATE_REWARD_SCALES)
    config.reward.scales.update(SKATE_CLOCK_SCALES)
    config.reward.deck_tracking_sigma = 0.05   # (m/s)², (rad/s)² (choice): 0.1 m/s of error
    # costs 18 % of the deck terms (Barkour's 0.25 costs 4 %); the CoM terms r1/r2 keep 0.25,
    # so a robot standing still at a 1 m/s command still feels a gradient.
    config.reward.contact_full_force_share = 0.15   # (choice) a pushing left foot carries
    # 10–30 % of the weight (the rider stays on the deck); Singh's m·g/2 scored a real push < 0
    config.reward.air_time = {"threshold": 0.5,   # s: half the commanded 1.0 s swing
                              "cap": 1.0}         # s: the commanded swing
    config.reward.right_foot_speed_cap = 1.0   # (m/s)², the top command squared
    config.reward.right_foot_speed_relative_to_deck = True
    # (choice) The right foot's stance clock (r11) reads its speed over the deck, the frame it
    # stands in; in the world frame r11 would fight r3 and deck tracking whenever the board moves.
    config.heading = {
        # (choice, as legged_gym's heading command) a heading target per episode: the start
        # heading plus a small offset; the yaw-rate command is gain × the heading error,
        # clipped, so the policy observes where the board should turn.
        "target_offset": (-0.2, 0.2),   # rad
        "gain": 1.0,                    # (rad/s) per rad
        "max_yaw_rate": 0.3,            # rad/s
    }
    config.on_deck = {
        "margin_xy": 0.03,       # m the sole centre may overhang the deck outline
        "max_height": 0.03,      # m of sole above the grip tape that still counts as on deck
        "max_off_time": 0.3,     # s off the deck that ends the episode (choice: shorter than a
                                 # push, longer than one bounce of the foot)
        "flat_tolerance": 0.1,   # rad between sole and deck normals that still counts as flat
    }
    return config


class Skate(LeggedTask):
    name = "skate"
    scene_name = "skate"
    # (choice) γ = 0.99: a 100-step (2 s) horizon spans the 1.75 s push cycle. At 0.97 (0.66 s)
    # a fall that follows a lifted foot 1–1.5 s later is discounted to a quarter: after 8M steps
    # the rider lifted its left foot early, leaned over the board and fell at the end of each
    # swing (docs/reward_audit.md, "Discount").
    discounting = 0.99

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        return default_config()

    @classmethod
    def reward_terms(cls) -> tuple[str, ...]:
        return super().reward_terms() + tuple(SKATE_REWARD_SCALES)

    def __init__(self, config=None, backend="cpu", **backend_options):
        super().__init__(config, backend, **backend_options)
        c = self.config
        if not c.reward.deck_tracking_sigma > 0:
            task_config.fail("reward.deck_tracking_sigma", c.reward.deck_tracking_sigma,
                             "must be > 0")
        task_config.check_range("heading.target_offset", c.heading.target_offset)
        for key in ("gain", "max_yaw_rate"):
            if not c.heading[key] >= 0:
                task_config.fail(f"heading.{key}", c.heading[key], "must be ≥ 0")
        if not 0 < c.reward.contact_full_force_share <= 1:
            task_config.fail("reward.contact_full_force_share", c.reward.contact_full_force_share,
                             "must be in (0, 1] of the robot's weight")
        self._max_off_steps = int(round(self.config.on_deck.max_off_time / self.dt))

    def _schedule(self) -> gait.GaitSchedule:
        g = self.config.gait
        schedule = gait.skate_schedule(g.double_support, g.single_support)
        return gait.GaitSchedule(schedule.period, schedule.swing, g.relax)

    def observation_layout(self):
        return super().observation_layout() + [("deck_pos", 3), ("deck_linvel", 3),
                                               ("deck_angvel", 3)]

    # -- deck readings ----------------------------------------------------------------------
    def _deck(self, m):
        s = lambda name: self._sensor(m.sensordata, name)   # noqa: E731
        site = board.DECK_SITE
        return (s(f"{site}_framepos"), s(f"{site}_framequat"), s(f"{site}_framelinvel"),
                s(f"{site}_frameangvel"))

    def right_foot_on_deck(self, m, readings):
        pos, quat, _, _ = self._deck(m)
        return sole_on_deck(readings.sole_pos[1], readings.foot_force[1], pos, quat,
                            self.config.on_deck, self.config.contact_force)

    def _task_info(self, rng):
        low, high = self.config.heading.target_offset
        return {"off_deck_steps": jnp.zeros((), jnp.int32), "on_deck": jnp.ones((), bool),
                "heading_target": jax.random.uniform(rng, minval=low, maxval=high)}

    def deck_heading(self, m):
        return roll_pitch_yaw(self._deck(m)[1])[2]

    def _update_command(self, m, readings, info):
        """ψ̇_cmd = clip(gain · wrap(ψ_target − ψ_deck), ±max): the board holds its heading."""
        h = self.config.heading
        return info["command"].at[2].set(heading_yaw_rate_command(
            info["heading_target"], self.deck_heading(m), h.gain, h.max_yaw_rate))

    def _task_obs(self, m, readings, rng):
        pos, _, linvel, angvel = self._deck(m)
        n = self.config.noise
        k_pos, k_lin, k_ang = jax.random.split(rng, 3)
        return [to_heading(pos - readings.base_pos, readings.yaw) + self._noise(k_pos, (3,), n.deck_pos),
                to_heading(linvel, readings.yaw) + self._noise(k_lin, (3,), n.deck_vel),
                to_heading(angvel, readings.yaw) + self._noise(k_ang, (3,), n.deck_vel)]

    def _foot_speed(self, m, readings, swing):
        """The right foot over the deck (it stands there); the left foot over the ground in
        stance (a planted push foot is still; a scuffing one is not) and over the deck in swing
        (a foot carried along by the board is not swinging)."""
        over_ground = super()._foot_speed(m, readings, swing)
        over_deck = jnp.linalg.norm(readings.sole_linvel - self._deck(m)[2], axis=-1)
        left = jnp.where(swing[0] > 0, over_deck[0], over_ground[0])
        right = (over_deck[1] if self.config.reward.right_foot_speed_relative_to_deck
                 else over_ground[1])
        return jnp.stack([left, right])

    def _task_termination(self, m, readings, info):
        on_deck = self.right_foot_on_deck(m, readings)
        off = jnp.where(on_deck, 0, info["off_deck_steps"] + 1)
        return off > self._max_off_steps, {"off_deck_steps": off, "on_deck": on_deck}

    def _task_terms(self, m, readings, info, swing, in_contact):
        r = self.config.reward
        _, _, linvel, angvel = self._deck(m)
        deck_heading = to_heading(linvel, readings.yaw)
        return {
            "deck_linvel_tracking": R.deck_linvel_tracking(info["command"][:2], deck_heading[:2],
                                                           r.deck_tracking_sigma),
            "deck_yaw_rate_tracking": R.deck_yaw_rate_tracking(info["command"][2], angvel[2],
                                                               r.deck_tracking_sigma),
            "left_foot_air_time": R.foot_air_time(info["in_contact"][0], in_contact[0],
                                                  info["air_steps"][0], self.dt,
                                                  r.air_time.threshold, r.air_time.cap),
            "right_foot_speed_on_deck": R.right_foot_speed_on_deck(
                readings.sole_linvel[1], info["on_deck"], r.right_foot_speed_cap),
            "right_foot_slip_on_deck": R.right_foot_slip_on_deck(linvel[:2],
                                                                 readings.sole_linvel[1, :2]),
            "right_foot_rotation_on_deck": R.right_foot_rotation_on_deck(
                angvel[:2], readings.sole_angvel[1, :2]),
        }

    def _task_metric_names(self):
        return ("deck_speed", "deck_speed_error", "right_foot_on_deck", "right_foot_flat",
                "right_foot_slip", "heading", "deck_yaw_rate", "deck_x", "deck_y")

    def _task_metrics(self, m, readings, info):
        pos, quat, linvel, angvel = self._deck(m)
        _, _, deck_yaw = roll_pitch_yaw(quat)
        speed = to_heading(linvel, deck_yaw)[0]
        sole_quat = self._sensor(m.sensordata, "right_sole_framequat")
        flat = sole_flat_on_deck(sole_quat, quat, self.config.on_deck.flat_tolerance)
        return {"deck_speed": speed, "deck_speed_error": jnp.abs(speed - info["command"][0]),
                "right_foot_on_deck": info["on_deck"].astype(jnp.float32),
                "right_foot_flat": (flat & info["on_deck"]).astype(jnp.float32),
                "deck_x": pos[0], "deck_y": pos[1],
                "right_foot_slip": jnp.linalg.norm(linvel[:2] - readings.sole_linvel[1, :2]),
                "heading": deck_yaw, "deck_yaw_rate": angvel[2]}
