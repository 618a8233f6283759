import mujoco
import numpy as np
import pytest

from skaterl.models import scene
from skaterl.specs import kinematics, reemc

UW_TOTAL_MASS = 75.66       # kg, reemc.md §5 ([UW] data set)
UW_LEG_MASS = 12.586        # kg, one leg


def _sole_in_base(model, data, side):
    base = model.body("base_link").id
    site = model.site(reemc.SOLE_SITES[side]).id
    rot_base = data.xmat[base].reshape(3, 3)
    pos = rot_base.T @ (data.site_xpos[site] - data.xpos[base])
    rot = rot_base.T @ data.site_xmat[site].reshape(3, 3)
    return pos, rot


@pytest.mark.parametrize("scene_name", scene.SCENES)
@pytest.mark.parametrize("robot", scene.ROBOT_VARIANTS)
def test_every_scene_variant_compiles(scene_name, robot):
    model = scene.load(scene_name, robot).model
    assert model.nkey == 1 and model.key("home").qpos.shape == (model.nq,)


def test_full_model_has_pal_joints_in_spec_order_with_pal_limits():
    model = scene.load("stand", "full").model
    hinge_names = [model.joint(i).name for i in range(model.njnt)
                   if model.jnt_type[i] == mujoco.mjtJoint.mjJNT_HINGE]
    assert tuple(hinge_names) == reemc.JOINT_NAMES
    assert len(hinge_names) == 30
    for name in reemc.JOINT_NAMES:
        joint = reemc.JOINTS[name]
        np.testing.assert_allclose(model.joint(name).range, (joint.lower, joint.upper))
        np.testing.assert_allclose(model.jnt_axis[model.joint(name).id], (0, 0, 1))
    assert model.joint("floating_base").type == mujoco.mjtJoint.mjJNT_FREE
    assert model.body(model.jnt_bodyid[model.joint("floating_base").id]).name == "base_link"
    for name in ("imu", "left_sole", "right_sole"):
        model.site(name)


def test_training_robot_has_only_the_twelve_leg_servos(skate_scene):
    model = skate_scene.model
    robot_hinges = [model.joint(i).name for i in range(model.njnt)
                    if model.joint(i).name.startswith(("leg_", "arm_", "torso_", "head_"))]
    assert tuple(robot_hinges) == reemc.LEG_JOINT_NAMES
    assert model.nu == 12
    for i, name in enumerate(reemc.LEG_JOINT_NAMES):
        assert model.actuator(i).name == name.removesuffix("_joint")
        joint = reemc.JOINTS[name]
        np.testing.assert_allclose(model.actuator_forcerange[i], (-joint.effort, joint.effort))
        assert model.actuator_gainprm[i, 0] == reemc.LEG_SERVO.kp
        assert model.actuator_biasprm[i, 2] == -reemc.LEG_SERVO.kv
        assert model.dof_armature[model.joint(name).dofadr[0]] == reemc.LEG_SERVO.armature
    np.testing.assert_allclose(reemc.LEG_EFFORT_V1[3], 140.4)


def test_pal_effort_limits_are_urdf_leg_version_1():
    assert [reemc.JOINTS[f"leg_right_{i}_joint"].effort for i in range(1, 7)] == [
        50.69, 71.4, 62.9, 140.4, 91.6, 71.48]


def test_sole_is_0_8605_m_below_the_pelvis_with_straight_legs():
    model = scene.load("stand").model
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    for side, y in (("left", 0.075), ("right", -0.075)):
        pos, rot = _sole_in_base(model, data, side)
        np.testing.assert_allclose(pos, (0.0, y, -0.86053), atol=1e-9)
        np.testing.assert_allclose(rot, np.eye(3), atol=1e-9)


def test_pal_mjlab_initial_pose_puts_the_sole_0_828_m_below_and_0_054_m_ahead():
    # reemc.md §4: hip −0.4, knee 0.641, ankle −0.318 → pelvis 0.828 m over the sole.
    pos = kinematics.sole_pose_in_base("left", (0, 0, -0.4, 0.641, -0.318, 0))[:3, 3]
    assert pos[2] == pytest.approx(-0.828, abs=1e-3)
    assert pos[0] == pytest.approx(0.054, abs=1e-3)


@pytest.mark.parametrize("side", ("left", "right"))
def test_sole_forward_kinematics_match_the_pal_urdf_chain(side, rng):
    model = scene.load("stand").model
    data = mujoco.MjData(model)
    names = [f"leg_{side}_{i}_joint" for i in range(1, 7)]
    lower = np.array([reemc.JOINTS[n].lower for n in names])
    upper = np.array([reemc.JOINTS[n].upper for n in names])
    for _ in range(25):
        q = rng.uniform(lower, upper)
        for name, angle in zip(names, q):
            data.qpos[model.joint(name).qposadr[0]] = angle
        mujoco.mj_kinematics(model, data)
        pos, rot = _sole_in_base(model, data, side)
        expected = kinematics.sole_pose_in_base(side, q)
        assert np.max(np.abs(pos - expected[:3, 3])) < 1e-3
        np.testing.assert_allclose(rot, expected[:3, :3], atol=1e-6)


def test_stance_ik_puts_both_soles_flat_where_asked():
    stance = scene.SKATE
    angles = kinematics.stance_leg_angles(stance)
    for side, xy, height in (("left", stance.left_sole_xy, stance.left_sole_height),
                             ("right", stance.right_sole_xy, stance.right_sole_height)):
        q = [angles[f"leg_{side}_{i}_joint"] for i in range(1, 7)]
        pose = kinematics.sole_pose_in_base(side, q)
        np.testing.assert_allclose(pose[:3, 3], (*xy, height - stance.pelvis_height), atol=1e-9)
        np.testing.assert_allclose(pose[:3, :3], np.eye(3), atol=1e-9)


def test_unreachable_stance_is_a_clear_error():
    with pytest.raises(ValueError, match="out of reach"):
        kinematics.stance_leg_angles(kinematics.Stance(1.2, (0, 0.1), (0, -0.1)))


def test_total_and_per_leg_mass_match_the_uw_data_set():
    model = scene.load("stand", "full").model
    total = model.body_subtreemass[model.body("base_link").id]
    assert total == pytest.approx(reemc.total_mass())
    assert abs(total - UW_TOTAL_MASS) / UW_TOTAL_MASS < 0.02
    for side in ("left", "right"):
        leg = sum(model.body_mass[model.body(f"leg_{side}_{i}_link").id] for i in range(1, 7))
        assert leg == pytest.approx(reemc.leg_mass(side))
        assert leg == pytest.approx(UW_LEG_MASS, abs=0.01)
    welded = scene.load("stand", "legs").model
    assert welded.body_subtreemass[welded.body("base_link").id] == pytest.approx(total)


def test_left_links_are_mirror_images_of_right_links():
    model = scene.load("stand", "full").model
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    mirror = np.diag([1.0, -1.0, 1.0])
    for name in [n for n in reemc.LINK_BY_NAME if "_right_" in n]:
        right, left = model.body(name).id, model.body(name.replace("_right_", "_left_")).id
        np.testing.assert_allclose(data.xipos[left], mirror @ data.xipos[right], atol=1e-9)
        inertia_world = []
        for body in (left, right):
            rot = data.ximat[body].reshape(3, 3)
            inertia_world.append(rot @ np.diag(model.body_inertia[body]) @ rot.T)
        np.testing.assert_allclose(inertia_world[0], mirror @ inertia_world[1] @ mirror,
                                   atol=1e-9)


def test_unknown_scene_or_robot_variant_is_a_clear_error():
    with pytest.raises(ValueError, match="unknown scene 'halfpipe'; choose one of stand, skate"):
        scene.load("halfpipe")
    with pytest.raises(ValueError, match="unknown robot variant 'arms'; choose one of legs, full"):
        scene.load("skate", "arms")
