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
from skaterl.tasks.frames import roll_pitch_yaw, sole_flat_on_deck, sole_on_deck, to_heading

SKATE_REWARD_SCALES = {
    # The paper gives no weights or σ for its five terms.
    "deck_linvel_tracking": 3.0,       # (choice) as the walking velocity term r1 it mirrors
    "deck_yaw_rate_tracking": 3.0,     # (choice) as the walking yaw-rate term r2
    "right_foot_speed_on_deck": 0.5,   # (choice) ≈ the 0.4 m/s ride worth one stance score
    "right_foot_slip_on_deck": -5.0,   # (choice) 0.1 m/s of slip costs as much as 1 cm of
                                       # base-height error (r17)
    "right_foot_rotation_on_deck": -0.5,   # (choice) 5× the torso-rate term r4: a rocking foot
                                           # on a 21 cm deck loses the board
}


def default_config() -> ml_collections.ConfigDict:
    config = task_config.base_config()
    config.gait.double_support = 0.75      # s (skate paper)
    config.gait.single_support = 1.0       # s, left foot in swing (skate paper)
    config.command.lin_vel_x = (0.0, 1.0)  # m/s (skate paper)
    config.command.lin_vel_y = (0.0, 0.0)
    config.command.yaw_rate = (0.0, 0.0)
    config.command.zero_probability = 0.0  # (choice) U(0, 1) already holds slow commands
    config.reset.joint_noise = 0.01        # rad (choice: half of walk's, the right sole starts
                                           # flat on a 12 mm deck)
    config.reward.scales.update(SKATE_REWARD_SCALES)
    config.reward.right_foot_speed_cap = 1.0   # (m/s)², the top command squared
    config.reward.right_foot_speed_relative_to_deck = True
    # (choice) The right foot's stance clock (r11) reads its speed over the deck, the frame it
    # stands in; in the world frame r11 would fight r3 and deck tracking whenever the board moves.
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

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        return default_config()

    @classmethod
    def reward_terms(cls) -> tuple[str, ...]:
        return super().reward_terms() + tuple(SKATE_REWARD_SCALES)

    def __init__(self, config=None, backend="cpu", **backend_options):
        super().__init__(config, backend, **backend_options)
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

    def _task_info(self):
        return {"off_deck_steps": jnp.zeros((), jnp.int32), "on_deck": jnp.ones((), bool)}

    def _task_obs(self, m, readings, rng):
        pos, _, linvel, angvel = self._deck(m)
        n = self.config.noise
        k_pos, k_lin, k_ang = jax.random.split(rng, 3)
        return [to_heading(pos - readings.base_pos, readings.yaw) + self._noise(k_pos, (3,), n.deck_pos),
                to_heading(linvel, readings.yaw) + self._noise(k_lin, (3,), n.deck_vel),
                to_heading(angvel, readings.yaw) + self._noise(k_ang, (3,), n.deck_vel)]

    def _foot_speed(self, m, readings):
        speed = super()._foot_speed(m, readings)
        if not self.config.reward.right_foot_speed_relative_to_deck:
            return speed
        over_deck = readings.sole_linvel[1] - self._deck(m)[2]
        return speed.at[1].set(jnp.linalg.norm(over_deck))

    def _task_termination(self, m, readings, info):
        on_deck = self.right_foot_on_deck(m, readings)
        off = jnp.where(on_deck, 0, info["off_deck_steps"] + 1)
        return off > self._max_off_steps, {"off_deck_steps": off, "on_deck": on_deck}

    def _task_terms(self, m, readings, info):
        r = self.config.reward
        _, _, linvel, angvel = self._deck(m)
        deck_heading = to_heading(linvel, readings.yaw)
        return {
            "deck_linvel_tracking": R.deck_linvel_tracking(info["command"][:2], deck_heading[:2],
                                                           r.tracking_sigma),
            "deck_yaw_rate_tracking": R.deck_yaw_rate_tracking(info["command"][2], angvel[2],
                                                               r.tracking_sigma),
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
