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
from skaterl.tasks.base import LeggedTask


def default_config() -> ml_collections.ConfigDict:
    return task_config.base_config()


class Walk(LeggedTask):
    name = "walk"
    scene_name = "stand"

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        return default_config()

    def _schedule(self) -> gait.GaitSchedule:
        g = self.config.gait
        schedule = gait.walk_schedule(g.double_support, g.single_support)
        return gait.GaitSchedule(schedule.period, schedule.swing, g.relax)
