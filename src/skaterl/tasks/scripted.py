"""Scripted skate motions scored by the `skate` task's own reward, to test the reward itself.

Each motion is kinematic: the board rolls straight at a set speed, the pelvis rides along at
the home height (the push: in its own pose), the right sole stays on the deck and the left
sole follows the motion's path in the pelvis frame; the leg angles come from the flat-foot
stance IK (`specs.kinematics`). Every control step sets qpos/qvel in C MuJoCo and evaluates
the sensors (`mj_forward`). A kinematic replay has no contact forces of its own, so the sole
touch sensors read the motion's load: a planted left foot carries `LEFT_LOAD_SHARE` of the
weight, a lifted one none, the right foot the rest. The servo targets (the action) are the
joint angles themselves. The task's `score` turns the measurements into reward terms,
exactly as in training.

    push   the paper's gait on the clock: 0.75 s planted (sweeping back at the board's speed),
           then a 1.0 s swing forward, 8 cm up (planted for less above 0.53 m/s, as the task's
           `gait.push_window` says), the pelvis `gait.weight_shift` over towards the deck foot,
           `gait.swing_roll` rolled over it and `gait.swing_rise` taller while the left foot
           is up (`tasks.reference.push_pose`: the shift as far as the legs reach)
    tap    what the first shipped policy did: 40 ms on the ground, 60 ms up 2 cm, all cycle
    scuff  the left foot dragged along the ground at the board's speed, lightly loaded
    lift   the left foot held 5 cm up: riding on one foot, never pushing
    stand  the board still, both feet planted
    glide  for a task with a glide (`tasks.glide`): the push, and in each cycle the rule sends
           onto the deck the glide's own path and pelvis (the left sole on the deck behind the
           right one, carrying `glide.DECK_LOAD` of the weight), as the task's state says
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from skaterl.models import scene as scenes
from skaterl.sim.base import Measurements
from skaterl.specs import reemc
from skaterl.specs import skateboard as board
from skaterl.tasks import glide
from skaterl.tasks.reference import LeftFoot, leg_angles, push_foot, push_pose

MOTIONS = ("push", "tap", "scuff", "lift", "stand")
GLIDE_MOTIONS = ("glide",)  # a task with `glide.enabled` only
LEFT_LOAD_SHARE = 0.25      # of the weight on a planted push foot (the rider stays on the deck)
SCUFF_LOAD_SHARE = 0.08
TAP_DOWN, TAP_UP, TAP_HEIGHT = 0.04, 0.06, 0.02   # s, s, m


def left_foot(motion: str, t: float, speed: float, double_support: float,
              single_support: float, window: str = "full") -> LeftFoot:
    """Where the left sole is at time t (s) of a motion, with the board at `speed` (m/s);
    `window` is the push's (`tasks.reference.contact_time`)."""
    if motion == "push":   # the reference motion itself (`tasks.reference`)
        return push_foot(t, speed, double_support, single_support, LEFT_LOAD_SHARE, window)
    if motion == "tap":
        cycle = TAP_DOWN + TAP_UP
        stroke = speed * TAP_DOWN / 2
        u = t % cycle
        if u < TAP_DOWN:
            return LeftFoot(stroke * (1 - 2 * u / TAP_DOWN), 0.0, LEFT_LOAD_SHARE)
        v = (u - TAP_DOWN) / TAP_UP
        return LeftFoot(-stroke * np.cos(np.pi * v), TAP_HEIGHT * np.sin(np.pi * v), 0.0)
    if motion == "scuff":
        return LeftFoot(0.0, 0.0, SCUFF_LOAD_SHARE)
    if motion == "lift":
        return LeftFoot(0.0, 0.05, 0.0)
    if motion == "stand":
        return LeftFoot(0.0, 0.0, LEFT_LOAD_SHARE)
    raise ValueError(f"unknown scripted motion {motion!r}; choose one of {', '.join(MOTIONS)}")


class Replay:
    """qpos/qvel/sensordata of a scripted motion in the task's model."""

    def __init__(self, task):
        self.task = task
        self.model = task.model
        self.data = mujoco.MjData(self.model)
        self.home = np.array(self.model.key("home").qpos)
        self.stance = scenes.balanced_stance("skate")
        m = self.model
        self.leg_adr = [m.joint(n).qposadr[0] for n in reemc.LEG_JOINT_NAMES]
        self.deck_adr = m.joint(m.body(board.DECK_BODY).jntadr[0]).qposadr[0]
        self.wheel_adr = [m.joint(f"{w}_wheel_spin").qposadr[0] for w in board.WHEELS]
        weight = task.robot_weight
        self.touch = {side: (m.sensor(f"{side}_foot_touch").adr[0], weight)
                      for side in ("left", "right")}

    def qpos(self, motion, t, speed, combo: int = 0):
        g = self.task.config.gait
        pose = (g.double_support, g.single_support, g.weight_shift, g.get("swing_rise", 0.0),
                g.get("swing_roll", 0.0), g.push_window, g.get("stance_shift", 0.0))
        if motion == "glide" and combo:
            foot, shift, rise, roll = glide.glide_pose(
                self.stance, glide.Glide.of(self.task.config), combo, t, speed, *pose[:2],
                *pose[2:])
        else:
            foot = left_foot("push" if motion == "glide" else motion, t, speed,
                             g.double_support, g.single_support, g.push_window)
            shift, rise, roll = (push_pose(self.stance, t, speed, *pose)[1:]
                                 if motion in ("push", "glide") else (0.0, 0.0, 0.0))
        x = speed * t
        q = self.home.copy()
        q[0] += x
        q[1] -= shift                  # the pelvis over towards the deck foot, soles in place,
        q[2] += rise                   # taller and rolled over it (right side down)
        q[3:7] = (np.cos(roll / 2), np.sin(roll / 2), 0.0, 0.0)
        q[self.deck_adr] += x
        q[self.leg_adr] = leg_angles(self.stance, foot, shift, rise, roll)
        q[self.wheel_adr] = x / board.DEFAULT.wheel_radius
        return q, foot

    def measurements(self, motion, t, speed, h=1e-3, combo: int = 0):
        q, foot = self.qpos(motion, t, speed, combo)
        q_ahead, _ = self.qpos(motion, t + h, speed, combo)
        qvel = np.zeros(self.model.nv)
        mujoco.mj_differentiatePos(self.model, qvel, h, q, q_ahead)
        d = self.data
        d.qpos[:], d.qvel[:] = q, qvel
        d.ctrl[self.task._ctrl_idx] = q[self.leg_adr]
        mujoco.mj_forward(self.model, d)
        sensordata = np.array(d.sensordata)
        adr, weight = self.touch["left"]
        sensordata[adr] = foot.load * weight
        adr, weight = self.touch["right"]
        sensordata[adr] = (1.0 - foot.load) * weight
        m = Measurements(qpos=jnp.asarray(q, jnp.float32), qvel=jnp.asarray(qvel, jnp.float32),
                         sensordata=jnp.asarray(sensordata, jnp.float32),
                         time=jnp.asarray(t, jnp.float32))
        action = (q[self.leg_adr] - self.task.default_pose) / self.task.action_scales
        return m, jnp.asarray(action, jnp.float32)


class Scorer:
    """Scores scripted motions with `task`'s reward (its `score` jitted once)."""

    def __init__(self, task):
        self.task = task
        self.replay = Replay(task)
        self._score = jax.jit(task.score)
        self._start = dict(task.reset(jax.random.PRNGKey(0)).info)

    def __call__(self, motion: str, speed: float, command: float, seconds: float = 3.5) -> dict:
        """Per-step reward of a motion on the clock from phase 0 (2 cycles by default): mean
        reward, each term's mean contribution (scale·term·dt) and the share of steps whose
        sum the clip at 0 raised."""
        task = self.task
        info = dict(self._start)
        info.update(phase=jnp.zeros(()), command=jnp.array([command, 0.0, 0.0]))
        if "heading_target" in info:
            info["heading_target"] = jnp.zeros(())
        rewards, clipped, terms = [], [], {}
        for k in range(int(round(seconds / task.dt))):
            # the glide's cycle as the task's state names it at the step's start
            combo = (int(glide.combo_index(info["glide_on"], info["glide_next"]))
                     if motion == "glide" else 0)
            m, action = self.replay.measurements(motion, (k + 1) * task.dt, speed, combo=combo)
            _, info, _, _, _, step_terms, reward = self._score(m, action, info)
            weighted = {n: float(task._scales[n] * v * task.dt) for n, v in step_terms.items()}
            rewards.append(float(reward))
            clipped.append(sum(weighted.values()) < 0.0)
            for name, value in weighted.items():
                terms.setdefault(name, []).append(value)
        return {"reward": float(np.mean(rewards)), "clipped_share": float(np.mean(clipped)),
                "terms": {name: float(np.mean(v)) for name, v in terms.items()}}
