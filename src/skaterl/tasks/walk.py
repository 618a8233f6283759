"""`walk`: joystick walking for REEM-C (Thibault et al. 2024), on the `stand` scene.

Observation (45): yaw rate, projected gravity, scaled command, leg joint angles (relative to the
default pose) and velocities, last action, [sin, cos] gait clock. Command (ẋ, ẏ, ψ̇) from the
paper's ranges, re-drawn every 10 s. Gait: 0.35 s double and 0.75 s single support per step,
a 2.2 s cycle (right swing, double, left swing, double). Rewards: the paper's 17 terms.
"""

from __future__ import annotations

import ml_collections

from skaterl.tasks import config as task_config
from skaterl.tasks import gait
from skaterl.tasks.task import Task


class Walk(Task):
    name = "walk"
    scene = "stand"
    key_metrics = ("speed_error",)
    table_columns = ("survival_rate", "speed_error_mps", "mean_speed_mps", "distance_m",
                     "torque_rms_Nm", "mech_power_W")

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        config = task_config.base_config()
        config.reward.scales = cls.default_scales()
        return config

    @classmethod
    def gait_schedule(cls, config) -> gait.GaitSchedule:
        """Singh et al.'s layout: right swing, double support, left swing, double support."""
        g = config.gait
        step = g.double_support + g.single_support
        return gait.GaitSchedule(period=2 * step, relax=g.relax,
                                 swing={"right": (0.0, g.single_support),
                                        "left": (step, step + g.single_support)})

    def episode_metrics(self, records, alive, terminated, dt):
        from skaterl.tasks import metrics
        out = metrics.common(records, alive, terminated, dt)
        after_push = metrics.after_first_cycle(alive, dt, self.schedule.period)
        speed, command = records["speed"], records["command_speed"]
        out.update({"speed_error_mps": metrics.masked_mean(abs(speed - command), after_push),
                    "mean_speed_mps": metrics.masked_mean(speed, after_push),
                    "distance_m": metrics.travelled(records["base_x"], records["base_y"],
                                                    alive)})
        return out
