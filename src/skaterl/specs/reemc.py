"""REEM-C robot spec: the one source of truth for joints, frames, inertials and actuation.

Kinematic and inertial parameters are from PAL Robotics' `reemc_description`
(© 2011–2014 PAL Robotics S.L., CC BY-NC-ND 3.0) and from the University of Waterloo
identification published in PAL Robotics' `pal_mjlab` (see ../shared/reference/reemc.md).
skaterl's model is an independent re-creation from primitive shapes; it contains no PAL file
or mesh. Every joint turns about its local +z axis, as in PAL's URDF; link frames equal PAL's.

Choices (reemc.md §10):
- Inertials: the [UW] data set (75.65 kg), identified on the real robot and used by PAL's own
  MJCF and by the skateboarding paper's first author. Left links are the exact mirror images of
  the right ones (reemc.md §6d). Dummy links (sole, laser, IMU, sonars: < 15 g) are dropped;
  the wrist tool/ft links and the 0.683 kg palm are folded into arm_7 as in pal_mjlab.
- Leg actuation: position servos kp 3000, kv 10, armature 0.5, joint damping 2, friction loss
  2 (pal_mjlab/Gazebo, the only REEM-C RL gains published); force limits from PAL's URDF leg
  version v1 (the [UW] robot's motors; pal_mjlab's larger limits are undocumented).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

PI_2 = math.pi / 2
DEG = math.pi / 180


@dataclasses.dataclass(frozen=True)
class Inertial:
    """Mass (kg), centre of mass (m) and inertia about it (kg·m²), all in the link frame.

    `inertia` is (ixx, iyy, izz, ixy, ixz, iyz), MuJoCo's `fullinertia` order.
    """

    mass: float
    com: tuple[float, float, float]
    inertia: tuple[float, float, float, float, float, float]

    def mirrored(self, normal_axis: str) -> Inertial:
        """Mirror image through the link plane normal to `normal_axis` ('y' or 'z')."""
        cx, cy, cz = self.com
        ixx, iyy, izz, ixy, ixz, iyz = self.inertia
        if normal_axis == "y":
            return Inertial(self.mass, (cx, -cy, cz), (ixx, iyy, izz, -ixy, ixz, -iyz))
        if normal_axis == "z":
            return Inertial(self.mass, (cx, cy, -cz), (ixx, iyy, izz, ixy, -ixz, -iyz))
        raise ValueError(f"normal_axis must be 'y' or 'z', got {normal_axis!r}")


def _principal_to_full(quat_wxyz, diag) -> tuple[float, ...]:
    w, x, y, z = quat_wxyz
    n = math.sqrt(w * w + x * x + y * y + z * z)
    w, x, y, z = w / n, x / n, y / n, z / n
    rot = np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])
    full = rot @ np.diag(diag) @ rot.T
    return (full[0, 0], full[1, 1], full[2, 2], full[0, 1], full[0, 2], full[1, 2])


@dataclasses.dataclass(frozen=True)
class Joint:
    """A revolute joint about the child's local +z; limits in rad, effort N·m, velocity rad/s."""

    name: str
    lower: float
    upper: float
    effort: float
    velocity: float


@dataclasses.dataclass(frozen=True)
class Link:
    """A link frame: `origin_xyz` (m) and fixed-axis `origin_rpy` (rad) in the parent frame."""

    name: str
    parent: str
    joint: Joint | None
    origin_xyz: tuple[float, float, float]
    origin_rpy: tuple[float, float, float]
    inertial: Inertial | None


@dataclasses.dataclass(frozen=True)
class ServoGains:
    """Position servo: kp (N·m/rad), kv (N·m·s/rad) and the joint's passive properties."""

    kp: float
    kv: float
    armature: float
    damping: float
    frictionloss: float


# ---------------------------------------------------------------------------------------------
# Right-side inertials ([UW] where it differs from PAL, reemc.md tables 6a/6b/6c).
_BASE = Inertial(14.89, (-0.029021, -0.0018945, 0.018427),
                 (0.026081, 0.022992, 0.038521, 0.00013572, 0.0011164, -0.00010555))
_RIGHT_LEG_INERTIALS = (
    Inertial(1.02901, (-0.02571, 0.0, 0.02557),
             (0.00132187534, 0.0018528617, 0.00084231334, 1.514e-8, 0.00040022268, 5.0713e-7)),
    Inertial(0.69621, (0.00057, -0.00881, -0.01125),
             (0.0008416476, 0.00039794844, 0.00084196694, -2.68743e-6, 6.67199e-6, 2.668971e-5)),
    Inertial(4.82, (0.1521, -0.0094, -0.0152),
             (0.00507885174, 0.02850097402, 0.02632392239, -0.00034076421, -0.00225952731,
              3.047874e-5)),
    Inertial(3.35, (0.1368, 0.0099, -0.0173),
             (0.00361006492, 0.02470649045, 0.02272322206, 0.00012218208, 0.00160208242,
              8.129755e-5)),
    Inertial(0.68213, (-0.00028, 0.01119, -0.00859),
             (0.00082035023, 0.00082074105, 0.00037614067, 4.8534e-7, 2.26301e-6, -2.892247e-5)),
    Inertial(2.00843, (0.06111, -0.00336, -0.00497),
             (0.00366502559, 0.00532618026, 0.00353091463, 0.00020479295, 0.00112439297,
              0.00012133755)),
)
# Plane of symmetry normal, in each leg link's frame (reemc.md §6d): yaw, roll, foot → y.
_LEG_MIRROR_AXIS = ("y", "y", "z", "z", "z", "y")

_RIGHT_ARM_INERTIALS = (
    Inertial(1.53614, (0.00701, -0.00011, 0.18627),
             (0.0021367, 0.0015748, 0.0015138, 2.7772e-6, 0.00016462, -3.7464e-6)),
    Inertial(1.66, (0.0252, -0.0627, 0.0175),
             (0.001836, 0.0017584, 0.002477, 0.00012127, -6.919e-5, 0.00017005)),
    Inertial(1.71, (0.0024, -0.0245, 0.0573),
             (0.0026597, 0.0020207, 0.0020875, 6.9102e-5, 0.00017249, -0.00011657)),
    Inertial(1.27, (-0.0342, 0.0241, -0.0165),
             (0.0012786, 0.0015715, 0.0022145, 0.00011984, -0.00017046, 6.8669e-5)),
    Inertial(1.23, (0.0067, 0.0071, 0.0705),
             (0.0011556, 0.00091494, 0.00065799, -1.8058e-7, 2.2399e-6, 2.2113e-7)),
    Inertial(0.41597, (-0.00005, -0.00252, 0.00007),
             (3.6511e-5, 2.6707e-5, 3.4209e-5, -2.3773e-9, 1.33e-7, -1.6779e-7)),
    # arm_7 with tool, force-torque and palm links folded in (pal_mjlab principal-axis form).
    Inertial(1.08326, (0.00138723, -0.00133589, 0.0950026),
             _principal_to_full((0.999612, 0.00546834, 0.00841116, 0.0259986),
                                (0.00373975, 0.00358237, 0.000311991))),
)

_TORSO_1 = Inertial(1.58341, (-0.00011, -0.00002, -0.00669),
                    (0.00071606, 0.00082439, 0.00090588, -1.6247e-7, 4.1281e-7, -1.4599e-10))
_TORSO_2 = Inertial(14.62, (-0.0183, -0.1498, 0.0016),
                    (0.025688, 0.023995, 0.01786, 0.00030269, -9.89e-5, 0.00011751))
_HEAD_1 = Inertial(0.646763, (0.014823, -0.000253, -0.008383),
                   (0.001175, 0.001273, 0.001132, -3e-6, 1.2e-5, -8e-6))
_HEAD_2 = Inertial(0.920999, (-0.023981, -0.10059, 0.000294),
                   (0.005972, 0.006327, 0.006213, -4.6e-5, 6e-6, 3e-5))

# ---------------------------------------------------------------------------------------------
# Kinematics (reemc.md §3). Leg limits are given for the right leg; the left leg mirrors the
# roll/yaw joints (1, 2, 6): left range = (−upper, −lower).
_LEG_ORIGINS_RPY = ((0, 0, 0), (0, PI_2, 0), (-PI_2, 0, 0), (0, 0, 0), (0, 0, 0), (PI_2, 0, 0))
_LEG_ORIGINS_XYZ = ((0.0, -0.075, -0.14353), (0, 0, 0), (0, 0, 0), (0.3, 0, 0), (0.3, 0, 0),
                    (0, 0, 0))
_RIGHT_LEG_LIMITS = ((-30 * DEG, 45 * DEG), (-30 * DEG, 15 * DEG), (-100 * DEG, 45 * DEG),
                     (0.0, 150 * DEG), (-75 * DEG, 45 * DEG), (-15 * DEG, 30 * DEG))
_LEG_MIRRORED_LIMIT = (True, True, False, False, False, True)
LEG_EFFORT_V1 = (50.69, 71.4, 62.9, 140.4, 91.6, 71.48)
LEG_VELOCITY_V1 = (2.74, 3.94, 6.0, 4.25, 4.0, 3.94)
LEG_EFFORT_PAL_MJLAB = (127.0, 76.0, 127.0, 284.0, 147.0, 76.0)

SOLE_ORIGIN_XYZ = (0.117, 0.0, 0.0)
SOLE_ORIGIN_RPY = (0.0, -PI_2, 0.0)

_ARM_ORIGINS = {
    "right": (((0, -0.31827, 0), (-165 * DEG, 0, 0)),
              ((0, 0, 0.21749), (-PI_2, -75 * DEG, PI_2)),
              ((0.02, -0.142, 0), (PI_2, 0, 0)),
              ((0, -0.02, 0.088), (0, PI_2, 0)),
              ((-0.088, 0.02, 0), (0, -PI_2, 0)),
              ((0, 0, 0.15), (-PI_2, 0, 0)),
              ((0, 0, 0), (PI_2, 0, 0))),
    "left": (((0, -0.31827, 0), (165 * DEG, 0, 0)),
             ((0, 0, -0.21749), (PI_2, 75 * DEG, PI_2)),
             ((0.02, -0.142, 0), (-PI_2, 0, 0)),
             ((0, -0.02, -0.088), (0, -PI_2, 0)),
             ((-0.088, 0.02, 0), (0, PI_2, 0)),
             ((0, 0, -0.15), (PI_2, 0, 0)),
             ((0, 0, 0), (-PI_2, 0, 0))),
}
_ARM_JOINTS = ((-45 * DEG, 180 * DEG, 44.64, 2.7), (-15 * DEG, 120 * DEG, 22.32, 3.66),
               (-135 * DEG, 157.5 * DEG, 17.86, 4.58), (0.0, 130 * DEG, 17.86, 4.58),
               (-120 * DEG, 120 * DEG, 3.0, 1.95), (-81 * DEG, 81 * DEG, 6.6, 1.76),
               (-120 * DEG, 120 * DEG, 6.6, 1.76))


def _leg_links(side: str) -> list[Link]:
    links = []
    parent = "base_link"
    for i in range(6):
        lower, upper = _RIGHT_LEG_LIMITS[i]
        inertial = _RIGHT_LEG_INERTIALS[i]
        xyz = _LEG_ORIGINS_XYZ[i]
        if side == "left":
            if _LEG_MIRRORED_LIMIT[i]:
                lower, upper = -upper, -lower
            inertial = inertial.mirrored(_LEG_MIRROR_AXIS[i])
            xyz = (xyz[0], -xyz[1], xyz[2])
        name = f"leg_{side}_{i + 1}"
        joint = Joint(f"{name}_joint", lower, upper, LEG_EFFORT_V1[i], LEG_VELOCITY_V1[i])
        links.append(Link(f"{name}_link", parent, joint, xyz, _LEG_ORIGINS_RPY[i], inertial))
        parent = links[-1].name
    return links


def _arm_links(side: str) -> list[Link]:
    links = []
    parent = "torso_2_link"
    for i, ((xyz, rpy), (lower, upper, effort, velocity)) in enumerate(
            zip(_ARM_ORIGINS[side], _ARM_JOINTS)):
        inertial = _RIGHT_ARM_INERTIALS[i]
        if side == "left":
            inertial = inertial.mirrored("z")
        name = f"arm_{side}_{i + 1}"
        joint = Joint(f"{name}_joint", lower, upper, effort, velocity)
        links.append(Link(f"{name}_link", parent, joint, xyz, rpy, inertial))
        parent = links[-1].name
    return links


def _torso_head_links() -> list[Link]:
    return [
        Link("torso_1_link", "base_link", Joint("torso_1_joint", -75 * DEG, 75 * DEG, 78.0, 5.4),
             (0, 0, 0.14353), (0, 0, 0), _TORSO_1),
        Link("torso_2_link", "torso_1_link",
             Joint("torso_2_joint", -15 * DEG, 45 * DEG, 78.0, 5.4), (0, 0, 0), (-PI_2, 0, 0),
             _TORSO_2),
        Link("head_1_link", "torso_2_link", Joint("head_1_joint", -75 * DEG, 75 * DEG, 3.4, 3.0),
             (0, -0.42316, 0), (PI_2, 0, 0), _HEAD_1),
        Link("head_2_link", "head_1_link", Joint("head_2_joint", -15 * DEG, 45 * DEG, 3.26, 3.0),
             (0.0445, 0, 0), (-PI_2, 0, 0), _HEAD_2),
    ]


BASE_LINK = Link("base_link", "", None, (0, 0, 0), (0, 0, 0), _BASE)
LINKS: tuple[Link, ...] = (BASE_LINK, *_leg_links("left"), *_leg_links("right"),
                           *_torso_head_links(), *_arm_links("left"), *_arm_links("right"))
LINK_BY_NAME = {link.name: link for link in LINKS}

# PAL joint order: legs (left, right), torso, head, arms (left, right).
JOINT_NAMES: tuple[str, ...] = tuple(link.joint.name for link in LINKS if link.joint)
LEG_JOINT_NAMES: tuple[str, ...] = tuple(n for n in JOINT_NAMES if n.startswith("leg_"))
UPPER_BODY_JOINT_NAMES: tuple[str, ...] = tuple(
    n for n in JOINT_NAMES if not n.startswith("leg_"))
JOINTS = {link.joint.name: link.joint for link in LINKS if link.joint}

SOLE_SITES = {"left": "left_sole", "right": "right_sole"}
FOOT_LINKS = {"left": "leg_left_6_link", "right": "leg_right_6_link"}
IMU_SITE = "imu"
HEAD_SITE = "head"

# ---------------------------------------------------------------------------------------------
# Actuation.
LEG_SERVO = ServoGains(kp=3000.0, kv=10.0, armature=0.5, damping=2.0, frictionloss=2.0)
# Upper-body servos of the full 30-DoF model (pal_mjlab gains); the training scenes weld it.
UPPER_BODY_SERVO = {
    "torso": ServoGains(10000.0, 10.0, 1.0, 4.0, 4.0),
    "head": ServoGains(300.0, 0.1, 0.1, 0.4, 0.4),
    "arm": ServoGains(3000.0, 10.0, 0.5, 2.0, 2.0),
    "wrist": ServoGains(500.0, 5.0, 0.1, 0.4, 0.4),
}


def servo_for(joint_name: str) -> ServoGains:
    """Servo gains of a joint: legs, torso, head, arms 1–4, wrists (arms 5–7)."""
    if joint_name.startswith("leg_"):
        return LEG_SERVO
    if joint_name.startswith("arm_"):
        return UPPER_BODY_SERVO["wrist" if int(joint_name.split("_")[2]) >= 5 else "arm"]
    return UPPER_BODY_SERVO[joint_name.split("_")[0]]


# Fixed upper-body pose (rad): arms slightly forward and bent (pal_mjlab's initial pose),
# torso and head straight. The training scenes weld the upper body in this pose.
UPPER_BODY_POSE = {n: 0.0 for n in UPPER_BODY_JOINT_NAMES} | {
    f"arm_{side}_{i}_joint": q
    for side in ("left", "right") for i, q in ((1, -0.44), (2, 0.26), (4, 0.88))
}

# ---------------------------------------------------------------------------------------------
# Collision primitives (reemc.md §7): box half-sizes (m) and placement in the link frame.
FOOT_BOX_HALF = (0.015, 0.07, 0.105)       # 0.03 thick (link x = down), 0.14 wide, 0.21 long
FOOT_BOX_POS = (0.102, 0.01, 0.0195)       # y sign: +outboard for left (link y = left)
# Pelvis: PAL's 0.30 × 0.35 × 0.14 m box (drawn, not collided: only the soles touch).
PELVIS_BOX_HALF = (0.15, 0.175, 0.07)
PELVIS_BOX_POS = (-0.022, 0.0, 0.01)
FOOT_FRICTION = 0.8                        # rubber sole on floor (pal_mjlab 0.6, Gazebo 1.0)


def foot_box_pos(side: str) -> tuple[float, float, float]:
    x, y, z = FOOT_BOX_POS
    return (x, y if side == "left" else -y, z)


def total_mass() -> float:
    return sum(link.inertial.mass for link in LINKS if link.inertial)


def leg_mass(side: str) -> float:
    return sum(link.inertial.mass for link in LINKS
               if link.inertial and link.name.startswith(f"leg_{side}_"))
