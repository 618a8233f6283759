"""REEM-C as an `mujoco.MjSpec`, built from primitives and `skaterl.specs.reemc`.

Body frames equal PAL's link frames; every hinge turns about its body's local +z. Collision:
the foot soles only. Thigh, shank and pelvis never reach the floor before a task ends the
episode (base below 0.7 m or tilted past 1 rad), and their floor pairs cost every step; the
rest is visual. `weld_upper_body` turns the full 30-DoF robot into the paper's 12-DoF one.
"""

from __future__ import annotations

import mujoco
import numpy as np

from skaterl.specs import kinematics, reemc

# Collision bits (contype/conaffinity), shared with the board and the floor (see scene.py).
FLOOR_BIT = 1
DECK_TOP_BIT = 2

_WHITE = (0.92, 0.92, 0.94, 1.0)
_GREY = (0.55, 0.57, 0.6, 1.0)
_DARK = (0.12, 0.13, 0.15, 1.0)
_VISUAL_GROUP = 2
_COLLISION_GROUP = 3


def rpy_to_quat(rpy) -> np.ndarray:
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, kinematics.rpy_matrix(*rpy).ravel())
    return quat


def _visual(body, **kw):
    return body.add_geom(contype=0, conaffinity=0, group=_VISUAL_GROUP, density=0, **kw)


def _collision(body, name, contype=0, friction=None, **shape):
    geom = body.add_geom(name=name, contype=contype, conaffinity=FLOOR_BIT,
                         group=_COLLISION_GROUP, density=0, rgba=(0.8, 0.3, 0.3, 0.4), **shape)
    if friction is not None:
        geom.friction = (friction, 0.005, 0.0001)
    return geom


def _add_link_visuals(body, link: reemc.Link, children: list[reemc.Link]):
    """Limbs as capsules towards each child joint, joints as dark cylinders, shells as boxes."""
    for child in children:
        length = float(np.linalg.norm(child.origin_xyz))
        if length > 0.01:
            _visual(body, type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=(0.045, 0, 0),
                    fromto=(0, 0, 0, *child.origin_xyz), rgba=_WHITE)
    if link.joint is not None:
        _visual(body, type=mujoco.mjtGeom.mjGEOM_CYLINDER, size=(0.05, 0.045, 0), rgba=_DARK)
    name = link.name
    if name == "base_link":
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=reemc.PELVIS_BOX_HALF,
                pos=reemc.PELVIS_BOX_POS, rgba=_GREY)
    elif name == "torso_2_link":   # x forward, y down, z left
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.12, 0.17, 0.19),
                pos=(-0.02, -0.2, 0), rgba=_WHITE)
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.07, 0.14, 0.13),
                pos=(-0.15, -0.2, 0), rgba=_GREY)
    elif name == "head_2_link":
        _visual(body, type=mujoco.mjtGeom.mjGEOM_ELLIPSOID, size=(0.11, 0.12, 0.1),
                pos=(-0.03, -0.1, 0), rgba=_WHITE)
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.02, 0.035, 0.08),
                pos=(0.07, -0.1, 0), rgba=_DARK)
    elif name.startswith("leg_") and name.endswith("_6_link"):   # foot shell
        side = "left" if "_left_" in name else "right"
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=reemc.FOOT_BOX_HALF,
                pos=reemc.foot_box_pos(side), rgba=_DARK)
    elif name.endswith("_7_link"):   # hand
        side = 1 if "left" in name else -1
        _visual(body, type=mujoco.mjtGeom.mjGEOM_BOX, size=(0.03, 0.045, 0.08),
                pos=(0, 0, side * 0.12), rgba=_GREY)


def _add_leg_collision(body, link: reemc.Link):
    side = "left" if "_left_" in link.name else "right"
    index = int(link.name.split("_")[2])
    if index == 6:
        _collision(body, f"{side}_foot", contype=DECK_TOP_BIT, friction=reemc.FOOT_FRICTION,
                   type=mujoco.mjtGeom.mjGEOM_BOX, size=reemc.FOOT_BOX_HALF,
                   pos=reemc.foot_box_pos(side))
        sole_quat = rpy_to_quat(reemc.SOLE_ORIGIN_RPY)
        body.add_site(name=reemc.SOLE_SITES[side], pos=reemc.SOLE_ORIGIN_XYZ, quat=sole_quat,
                      size=(0.01, 0, 0), group=4)
        # Touch zone: the foot box, grown 1 cm downwards (sole frame z = up, x = forward).
        hx, hy, hz = reemc.FOOT_BOX_HALF
        fx, fy, fz = reemc.foot_box_pos(side)
        body.add_site(name=f"{side}_foot_touch", type=mujoco.mjtGeom.mjGEOM_BOX,
                      size=(hx + 0.01, hy + 0.005, hz + 0.005), pos=(fx + 0.005, fy, fz),
                      group=4, rgba=(0.2, 0.8, 0.2, 0.3))


def add_reemc(parent_body, spec: mujoco.MjSpec) -> mujoco.MjsBody:
    """Adds the full 30-DoF REEM-C under `parent_body` with servos on all joints."""
    children: dict[str, list[reemc.Link]] = {}
    for link in reemc.LINKS:
        children.setdefault(link.parent, []).append(link)
    bodies = {}
    for link in reemc.LINKS:
        parent = parent_body if not link.parent else bodies[link.parent]
        body = parent.add_body(name=link.name, pos=link.origin_xyz,
                               quat=rpy_to_quat(link.origin_rpy))
        body.explicitinertial = True
        body.mass = link.inertial.mass
        body.ipos = link.inertial.com
        body.fullinertia = link.inertial.inertia
        bodies[link.name] = body
        if link.joint is None:
            body.add_freejoint(name="floating_base")
            body.add_site(name=reemc.IMU_SITE, size=(0.01, 0, 0), group=4)
        else:
            joint = link.joint
            servo = reemc.servo_for(joint.name)
            body.add_joint(name=joint.name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=(0, 0, 1),
                           range=(joint.lower, joint.upper),
                           limited=mujoco.mjtLimited.mjLIMITED_TRUE,
                           armature=servo.armature, damping=servo.damping,
                           frictionloss=servo.frictionloss)
            act = spec.add_actuator(name=joint.name.removesuffix("_joint"), target=joint.name,
                                    trntype=mujoco.mjtTrn.mjTRN_JOINT)
            act.set_to_position(kp=servo.kp, kv=servo.kv)
            act.ctrlrange = (joint.lower, joint.upper)
            act.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
            act.forcerange = (-joint.effort, joint.effort)
            act.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        if link.name.startswith("leg_"):
            _add_leg_collision(body, link)
        if link.name == "head_2_link":
            body.add_site(name=reemc.HEAD_SITE, pos=(0, -0.1, 0), size=(0.01, 0, 0), group=4)
        _add_link_visuals(body, link, children.get(link.name, []))
    return bodies["base_link"]


def weld_upper_body(spec: mujoco.MjSpec, pose: dict[str, float] = reemc.UPPER_BODY_POSE):
    """Removes the 18 upper-body joints and servos, freezing each body at `pose` (rad)."""
    for name in reemc.UPPER_BODY_JOINT_NAMES:
        joint = spec.joint(name)
        body = joint.parent
        turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), pose[name])
        quat = np.zeros(4)
        mujoco.mju_mulQuat(quat, np.asarray(body.quat, float), turn)
        body.quat = quat
        spec.delete(spec.actuator(name.removesuffix("_joint")))
        spec.delete(joint)
