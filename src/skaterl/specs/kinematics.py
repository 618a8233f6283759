"""Leg kinematics straight from the URDF chain (numpy): forward kinematics and stance IK.

Forward kinematics composes PAL's joint origins (xyz, fixed-axis rpy) and z-axis rotations;
it is independent of the MJCF and is what the model tests compare MuJoCo against.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from skaterl.specs import reemc


def rpy_matrix(roll: float, pitch: float, yaw: float) -> np.ndarray:
    """URDF fixed-axis roll-pitch-yaw: R = Rz(yaw)·Ry(pitch)·Rx(roll)."""
    cr, sr, cp, sp, cy, sy = (math.cos(roll), math.sin(roll), math.cos(pitch), math.sin(pitch),
                              math.cos(yaw), math.sin(yaw))
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def _rot_z(q: float) -> np.ndarray:
    c, s = math.cos(q), math.sin(q)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def _transform(xyz, rot) -> np.ndarray:
    t = np.eye(4)
    t[:3, :3] = rot
    t[:3, 3] = xyz
    return t


def sole_pose_in_base(side: str, leg_q) -> np.ndarray:
    """4×4 pose of PAL's `<side>_sole_link` frame in `base_link` for the 6 leg angles (rad)."""
    pose = np.eye(4)
    for i, q in enumerate(leg_q):
        link = reemc.LINK_BY_NAME[f"leg_{side}_{i + 1}_link"]
        pose = pose @ _transform(link.origin_xyz, rpy_matrix(*link.origin_rpy))
        pose = pose @ _transform((0, 0, 0), _rot_z(q))
    return pose @ _transform(reemc.SOLE_ORIGIN_XYZ, rpy_matrix(*reemc.SOLE_ORIGIN_RPY))


@dataclasses.dataclass(frozen=True)
class Stance:
    """A standing pose: pelvis height and level, both soles flat on their supports.

    Sole positions are in the pelvis-yaw frame relative to the pelvis origin (m); sole heights
    are above the ground (m), so a foot on the skateboard deck has a sole height of the deck top.
    """

    pelvis_height: float
    left_sole_xy: tuple[float, float]
    right_sole_xy: tuple[float, float]
    left_sole_height: float = 0.0
    right_sole_height: float = 0.0


def leg_ik_flat_foot(side: str, sole_in_base, sole_roll: float = 0.0) -> np.ndarray:
    """Six leg angles putting the sole at `sole_in_base` (m) with the foot parallel to the pelvis
    (or rolled `sole_roll` rad from it about the pelvis's forward axis).

    Hip yaw 0; the hip roll tilts the leg plane, the ankle roll undoes it (and adds `sole_roll`);
    the knee solves the two 0.3 m links; ankle pitch = −(hip pitch + knee) keeps the foot level.
    """
    hip = np.array(reemc.LINK_BY_NAME[f"leg_{side}_1_link"].origin_xyz)
    up = reemc.SOLE_ORIGIN_XYZ[0]      # the ankle above the sole, along the foot's own z
    ankle = np.asarray(sole_in_base, float) + np.array(
        [0.0, -up * math.sin(sole_roll), up * math.cos(sole_roll)])
    dx, dy, dz = ankle - hip
    roll = math.atan2(dy, -dz)
    in_plane_down = math.hypot(dy, dz)
    reach = math.hypot(dx, in_plane_down)
    thigh = reemc.LINK_BY_NAME[f"leg_{side}_4_link"].origin_xyz[0]
    shank = reemc.LINK_BY_NAME[f"leg_{side}_5_link"].origin_xyz[0]
    cos_knee = (reach ** 2 - thigh ** 2 - shank ** 2) / (2 * thigh * shank)
    if not -1.0 <= cos_knee <= 1.0:
        raise ValueError(f"{side} sole at {tuple(np.round(sole_in_base, 3))} is out of reach "
                         f"(hip–ankle distance {reach:.3f} m, legs reach {thigh + shank:.3f} m)")
    knee = math.acos(cos_knee)
    toward_ankle = math.atan2(-dx, in_plane_down)
    hip_pitch = toward_ankle - math.atan2(shank * math.sin(knee), thigh + shank * math.cos(knee))
    q = np.array([0.0, roll, hip_pitch, knee, -(hip_pitch + knee), sole_roll - roll])
    for name, angle in zip((f"leg_{side}_{i}_joint" for i in range(1, 7)), q):
        joint = reemc.JOINTS[name]
        if not joint.lower <= angle <= joint.upper:
            raise ValueError(f"stance needs {name} = {angle:.3f} rad, outside its limits "
                             f"[{joint.lower:.3f}, {joint.upper:.3f}]")
    return q


def stance_leg_angles(stance: Stance) -> dict[str, float]:
    """Joint angles (rad) of both legs for a stance, keyed by joint name."""
    angles = {}
    for side, xy, height in (("left", stance.left_sole_xy, stance.left_sole_height),
                             ("right", stance.right_sole_xy, stance.right_sole_height)):
        q = leg_ik_flat_foot(side, (xy[0], xy[1], height - stance.pelvis_height))
        angles.update({f"leg_{side}_{i + 1}_joint": float(v) for i, v in enumerate(q)})
    return angles
