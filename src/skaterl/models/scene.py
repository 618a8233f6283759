"""Scenes: flat ground, REEM-C, the skateboard, sensors, cameras and the `home` keyframe.

    stand  REEM-C standing on the ground (the walking scene)
    skate  REEM-C with its right foot on the deck and its left foot on the ground (paper, Fig. 1)
    board  the skateboard alone

Robot variants: `legs` (the paper's: 12 actuated leg joints, upper body welded) and `full`
(all 30 joints, each with a position servo). Physics: 5 ms steps (4 per 20 ms control step),
implicit-fast integration, Newton solver (6 iterations, tolerance 1e-4) with elliptic friction
cones, islands off. What each choice buys is measured in issue 13 and `bench/models/`.
"""

from __future__ import annotations

import dataclasses
import functools

import mujoco
import numpy as np

from skaterl.models import reemc as reemc_model
from skaterl.models import skateboard as board_model
from skaterl.specs import kinematics, reemc
from skaterl.specs import skateboard as board

SCENES = ("stand", "skate", "board")
ROBOT_VARIANTS = ("legs", "full")
# s; 4 physics steps per 50 Hz control step. The one source of the tasks' `sim_dt`. 5 ms keeps
# 30 s of an exploring policy (±0.3 rad servo noise) stable and the board's lean-to-steer,
# coasting and recentring within their tests; it is 25 % fewer steps than 4 ms.
SIM_DT = 0.005
FLOOR_FRICTION = 1.0                # sliding μ of the floor (eval's nominal ground)
SOLVER_ITERATIONS = 6               # 4 lets the wheel spin spike under an exploring policy
LS_ITERATIONS = 8
SOLVER_TOLERANCE = 1e-4             # stop early once converged; trajectories move < 1e-3

STAND = kinematics.Stance(pelvis_height=0.80, left_sole_xy=(0.0, 0.085),
                          right_sole_xy=(0.0, -0.085))
# Skate: feet 0.22 m apart so the left foot clears the deck edge by ~6 cm.
SKATE = kinematics.Stance(pelvis_height=0.80, left_sole_xy=(0.0, 0.11),
                          right_sole_xy=(0.0, -0.11),
                          right_sole_height=board.DEFAULT.deck_top_height)
# m, the right foot's centre ahead of the deck's centre in the `home` keyframe. Between the
# trucks both axles carry the rider alike; 8 cm ahead (the front bolts, skaterl's placement
# before r52) the rear truck carries a third, and its inside wheel lifts from ~30 N·m of roll
# where centred the board holds 50 (`bench/board_roll.py`). The skate task moves the deck to
# its `deck_foot_ahead` (`tasks.skate.Skate.configure_model`).
RIGHT_FOOT_ON_DECK_X = 0.0


class UnknownVariantError(ValueError):
    pass


def _check(kind: str, value: str, allowed: tuple[str, ...]):
    if value not in allowed:
        raise UnknownVariantError(f"unknown {kind} {value!r}; choose one of {', '.join(allowed)}")


@dataclasses.dataclass(frozen=True)
class Scene:
    name: str
    robot: str
    model: mujoco.MjModel
    xml: str

    @property
    def leg_actuator_ids(self) -> np.ndarray:
        return np.array([self.model.actuator(n.removesuffix("_joint")).id
                         for n in reemc.LEG_JOINT_NAMES])


def _add_floor_and_lights(spec: mujoco.MjSpec):
    spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                     rgb1=(0.32, 0.34, 0.36), rgb2=(0.38, 0.40, 0.42))
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT, width=512, height=512,
                     rgb1=(0.55, 0.7, 0.9), rgb2=(0.95, 0.97, 1.0))
    mat = spec.add_material(name="floor", texrepeat=(1, 1), texuniform=True, reflectance=0.05)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=(0, 0, 0.05),
                            material="floor", contype=reemc_model.FLOOR_BIT, conaffinity=0,
                            friction=(FLOOR_FRICTION, 0.005, 0.0001), group=0)
    spec.worldbody.add_light(pos=(0, 0, 4), dir=(0, 0, -1),
                             type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                             diffuse=(0.7, 0.7, 0.7), specular=(0.2, 0.2, 0.2), castshadow=True)
    spec.worldbody.add_light(pos=(2, -2, 3), dir=(-1, 1, -1.5), diffuse=(0.3, 0.3, 0.3),
                             castshadow=False)
    spec.visual.headlight.ambient = (0.35, 0.35, 0.35)
    spec.visual.quality.shadowsize = 4096
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960


def _add_sensors(spec: mujoco.MjSpec, with_robot: bool, with_board: bool):
    S, Obj = mujoco.mjtSensor, mujoco.mjtObj

    def frame_sensors(site, kinds=("framepos", "framequat", "framelinvel", "frameangvel")):
        types = {"framepos": S.mjSENS_FRAMEPOS, "framequat": S.mjSENS_FRAMEQUAT,
                 "framelinvel": S.mjSENS_FRAMELINVEL, "frameangvel": S.mjSENS_FRAMEANGVEL}
        for kind in kinds:
            spec.add_sensor(name=f"{site}_{kind}", type=types[kind], objtype=Obj.mjOBJ_SITE,
                            objname=site)

    if with_robot:
        imu = reemc.IMU_SITE
        # No accelerometer: it makes every step run mj_rnePostConstraint, and nothing reads it.
        spec.add_sensor(name="imu_gyro", type=S.mjSENS_GYRO, objtype=Obj.mjOBJ_SITE, objname=imu)
        spec.add_sensor(name="imu_velocimeter", type=S.mjSENS_VELOCIMETER, objtype=Obj.mjOBJ_SITE,
                        objname=imu)
        frame_sensors(imu)
        frame_sensors(reemc.HEAD_SITE, ("framepos",))
        for side in ("left", "right"):
            frame_sensors(reemc.SOLE_SITES[side])
            spec.add_sensor(name=f"{side}_foot_touch", type=S.mjSENS_TOUCH, objtype=Obj.mjOBJ_SITE,
                            objname=f"{side}_foot_touch")
        spec.add_sensor(name="com_pos", type=S.mjSENS_SUBTREECOM, objtype=Obj.mjOBJ_BODY,
                        objname="base_link")
        spec.add_sensor(name="com_linvel", type=S.mjSENS_SUBTREELINVEL, objtype=Obj.mjOBJ_BODY,
                        objname="base_link")
        for joint in reemc.LEG_JOINT_NAMES:
            act = joint.removesuffix("_joint")
            spec.add_sensor(name=f"{act}_force", type=S.mjSENS_ACTUATORFRC,
                            objtype=Obj.mjOBJ_ACTUATOR, objname=act)
    if with_board:
        frame_sensors(board.DECK_SITE)
        for truck in board.TRUCKS:
            spec.add_sensor(name=f"{truck}_truck_angle", type=S.mjSENS_JOINTPOS,
                            objtype=Obj.mjOBJ_JOINT, objname=f"{truck}_truck_pivot")


def _balanced_stance(stance: kinematics.Stance) -> kinematics.Stance:
    """Shifts both soles along x so the whole-body CoM lies over the foot-box centres."""
    spec = mujoco.MjSpec()
    reemc_model.add_reemc(spec.worldbody, spec)
    reemc_model.weld_upper_body(spec)
    model = spec.compile()
    data = mujoco.MjData(model)
    shift = 0.0
    for _ in range(3):   # CoM moves a little with the legs; converges in two passes
        moved = dataclasses.replace(
            stance, left_sole_xy=(stance.left_sole_xy[0] + shift, stance.left_sole_xy[1]),
            right_sole_xy=(stance.right_sole_xy[0] + shift, stance.right_sole_xy[1]))
        for name, q in kinematics.stance_leg_angles(moved).items():
            data.qpos[model.joint(name).qposadr[0]] = q
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        com_x = data.subtree_com[model.body("base_link").id][0]
        box_x = stance.left_sole_xy[0] + shift + reemc.FOOT_BOX_POS[2]
        shift += com_x - box_x
    return moved


@functools.lru_cache(maxsize=None)
def balanced_stance(scene: str) -> kinematics.Stance:
    return _balanced_stance(SKATE if scene == "skate" else STAND)


def build_spec(scene: str = "skate", robot: str = "legs") -> mujoco.MjSpec:
    """The scene as an editable `MjSpec` (see module docstring for the choices)."""
    _check("scene", scene, SCENES)
    _check("robot variant", robot, ROBOT_VARIANTS)
    spec = mujoco.MjSpec()
    spec.modelname = f"skaterl_{scene}" + ("" if scene == "board" else f"_{robot}")
    spec.compiler.degree = False
    spec.option.timestep = SIM_DT
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    spec.option.solver = mujoco.mjtSolver.mjSOL_NEWTON
    spec.option.cone = mujoco.mjtCone.mjCONE_ELLIPTIC     # fewer rows than pyramidal: ~20% faster
    spec.option.iterations = SOLVER_ITERATIONS
    spec.option.ls_iterations = LS_ITERATIONS
    spec.option.tolerance = SOLVER_TOLERANCE
    # One skater on one board is one island: splitting the constraints per island costs more
    # than it saves (CG, pyramidal cones, noslip, a sparse Jacobian or no warm start cost
    # more or change the physics; see issue 13).
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_ISLAND
    spec.option.disableflags |= mujoco.mjtDisableBit.mjDSBL_AUTORESET   # NaN stays visible
    _add_floor_and_lights(spec)
    with_robot = scene != "board"
    key_qpos = []
    if with_robot:
        stance = balanced_stance(scene)
        root = reemc_model.add_reemc(spec.worldbody, spec)
        if robot == "legs":
            reemc_model.weld_upper_body(spec)
        legs = kinematics.stance_leg_angles(stance)
        joints = reemc.LEG_JOINT_NAMES if robot == "legs" else reemc.JOINT_NAMES
        pose = {**reemc.UPPER_BODY_POSE, **legs}
        key_qpos += [0.0, 0.0, stance.pelvis_height, 1.0, 0.0, 0.0, 0.0]
        key_qpos += [pose[n] for n in joints]
        key_ctrl = [pose[n] for n in joints]
        root.add_camera(name="track", mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,   # behind-left
                        pos=(-2.6, 2.2, 0.5), xyaxes=(-0.64, -0.77, 0, 0.17, -0.14, 0.98))
    if scene != "stand":
        if with_robot:
            fx = stance.right_sole_xy[0] + reemc.FOOT_BOX_POS[2]
            fy = stance.right_sole_xy[1] - reemc.FOOT_BOX_POS[1]
            deck_xy = (fx - RIGHT_FOOT_ON_DECK_X, fy)
        else:
            deck_xy = (0.0, 0.0)
        board_model.add_skateboard(spec.worldbody, spec, pos=(*deck_xy, None))
        key_qpos += [*deck_xy, board.DEFAULT.deck_centre_height, 1.0, 0.0, 0.0, 0.0]
        key_qpos += [0.0] * (len(board.TRUCKS) + len(board.WHEELS))
    spec.worldbody.add_camera(name="side", pos=(0.6, -3.4, 1.25),
                              xyaxes=(1, 0.15, 0, -0.03, 0.2, 1))
    _add_sensors(spec, with_robot, scene != "stand")
    key = spec.add_key(name="home", qpos=key_qpos)
    if with_robot:
        key.ctrl = key_ctrl
    return spec


def strip_visuals(spec: mujoco.MjSpec) -> mujoco.MjSpec:
    """`spec` without what only rendering uses: geoms that collide with nothing (every link's
    inertia is explicit, so masses stay), materials and textures. The dynamics are unchanged
    bit for bit (`tests/test_scene.py`); a step is ~10 % cheaper and a compiled model shrinks
    from 5.6 MB to 50 kB, which matters for the per-world model copies of domain
    randomisation. qpos/qvel layouts, bodies, joints, sites, sensors and actuators stay, so a
    state of one model renders in the other."""
    for geom in list(spec.geoms):
        if geom.contype == 0 and geom.conaffinity == 0:
            spec.delete(geom)
    for geom in spec.geoms:
        geom.material = ""
    for element in [*spec.materials, *spec.textures]:
        spec.delete(element)
    return spec


@functools.lru_cache(maxsize=None)
def load(scene: str = "skate", robot: str = "legs", visuals: bool = True) -> Scene:
    """Compiles a scene (cached): `load("skate")` is the paper's training scene;
    `visuals=False` is its physics-only twin that the tasks step (see `strip_visuals`)."""
    spec = build_spec(scene, robot)
    if not visuals:
        spec = strip_visuals(spec)
    model = spec.compile()
    return Scene(name=scene, robot=robot, model=model, xml=spec.to_xml())


@functools.lru_cache(maxsize=None)
def right_sole_on_deck_at_home() -> tuple[float, float]:
    """(x, y) m of the right sole site in the deck frame at the skate scene's `home` keyframe:
    where a ride starts the foot."""
    scene = load("skate", visuals=False)
    data = home_data(scene)
    deck = scene.model.body(board.DECK_BODY).id
    local = data.xmat[deck].reshape(3, 3).T @ (
        data.site_xpos[scene.model.site("right_sole").id] - data.xpos[deck])
    return float(local[0]), float(local[1])


def home_data(scene: Scene) -> mujoco.MjData:
    """MjData at the `home` keyframe with the servos holding the default pose."""
    data = mujoco.MjData(scene.model)
    mujoco.mj_resetDataKeyframe(scene.model, data, scene.model.key("home").id)
    mujoco.mj_forward(scene.model, data)
    return data
