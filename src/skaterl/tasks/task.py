"""What a task is, declared once: `Task`, the base of every task's declaration.

A task file (`walk.py`, `skate.py`) holds one `Task` subclass: its scene, config, commands,
observation layout, gait schedule, reward-term table, termination, per-step and per-episode
metrics and their table columns. The Brax environment (`tasks.base.LeggedTask`) runs a
declaration in JAX; the deploy runner (`skaterl.deploy`, plain MuJoCo, numpy) runs the same
declaration: readings, observation, clock, termination and per-step metrics are written once
with an `xp` argument (numpy or jax.numpy), as `frames.py` is. Importing this module does not
import JAX; the few JAX-only hooks (command and episode sampling, reward terms) import it
when called.
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any, Callable

import numpy as np

from skaterl.specs import reemc
from skaterl.tasks import config as task_config
from skaterl.tasks import frames, gait
from skaterl.tasks.frames import fallen, projected_gravity, roll_pitch_yaw, to_heading

GROUPS = ("position", "velocity", "clock", "command", "action")
TORQUE_AT_LIMIT = 0.95   # of a servo's force limit: `torque_at_limit` counts it as saturated


def servo_targets(default_pose, offset, scales, action, joint_low, joint_high, xp=np):
    """The leg servos' position targets (rad) for an action in [−1, 1]: the default pose, the
    reference's `offset` and each joint's scale × action, clipped to the joint limits. The one
    mapping training (`LeggedTask.step`), `deploy-sim` and `Policy.targets` (a robot's loop)
    share."""
    return xp.clip(default_pose + offset + scales * action, joint_low, joint_high)


@dataclasses.dataclass(frozen=True)
class ObsPart:
    """One slice of the observation: its name, size, unit group and noise (a `config.noise`
    key, uniform ± level × that value; None: not noised)."""

    name: str
    size: int
    group: str
    noise: str | None = None
    # A part a config adds (`Task.observed_parts`): the part whose normaliser statistics it
    # starts from when a run resumes observing it (`train.checkpoint.Observed`).
    like: str | None = None

    def __post_init__(self):
        if self.group not in GROUPS:
            raise ValueError(f"observation part {self.name!r}: group {self.group!r} is not one "
                             f"of {', '.join(GROUPS)}")


@dataclasses.dataclass(frozen=True)
class RewardTerm:
    """One reward term: `func(*inputs(step))`, weighted by `scale` (the default of
    `config.reward.scales[name]`); `step` is a `Step`."""

    func: Callable
    scale: float
    inputs: Callable[["Step"], tuple]


@dataclasses.dataclass
class Readings:
    """Physics as a task sees it after one control step; `task` holds the task's own
    sensor readings (`Task.read_task`)."""

    joint_pos: Any              # (12,) rad, leg joints in PAL order
    joint_vel: Any              # (12,) rad/s
    base_pos: Any               # (3,) m world
    roll: Any
    pitch: Any
    yaw: Any
    gravity_local: Any          # (3,) unit vector in the base frame
    gyro_local: Any             # (3,) rad/s
    base_linvel_world: Any
    base_angvel_world: Any
    com_linvel_heading: Any
    com_pos: Any                # (3,) m world, the whole robot's centre of mass
    head_pos_world: Any
    sole_pos: Any               # (2, 3) left, right; world
    sole_linvel: Any            # (2, 3)
    sole_angvel: Any            # (2, 3)
    foot_force: Any             # (2,) N normal force under each sole
    actuator_force: Any         # (12,) N·m
    task: dict


@dataclasses.dataclass(frozen=True)
class SensorIndex:
    """Where each MJCF sensor and leg joint sits in a model's sensordata / qpos / qvel."""

    sensors: dict[str, tuple[int, int]]
    qpos: np.ndarray
    qvel: np.ndarray

    @classmethod
    def of(cls, model) -> SensorIndex:
        joints = [model.joint(n) for n in reemc.LEG_JOINT_NAMES]
        return cls({model.sensor(i).name: (int(model.sensor_adr[i]), int(model.sensor_dim[i]))
                    for i in range(model.nsensor)},
                   np.array([j.qposadr[0] for j in joints]),
                   np.array([j.dofadr[0] for j in joints]))

    def reader(self, sensordata):
        def s(name):
            start, dim = self.sensors[name]
            return sensordata[start:start + dim]
        return s


@dataclasses.dataclass
class Step:
    """What a reward term's inputs may read: this step's readings, action, episode state
    (`info`, command and clock already advanced), swing indicators, contacts and fall."""

    task: Task
    readings: Readings
    action: Any
    info: dict
    swing: Any
    in_contact: Any
    fell: Any

    @property
    def reward(self):
        return self.task.config.reward

    def yaw_rate_command(self, measured):
        """The yaw rate a yaw-rate term scores `measured` against: the command, or, within
        `shoves.free_yaw_s` of the last shove, `measured` itself (the term pays in full, so the
        rider may turn to catch the shove: a skater steers under the CoM)."""
        command = self.info["command"][2]
        steps = task_config.shove_window_steps(self.task.config, "free_yaw_s")
        if not steps:
            return command
        return frames._jnp().where(self.info["shove_age"] < steps, measured, command)

    @functools.cached_property
    def pelvis(self):
        """(rise m, roll rad) the reference motion asks of the pelvis (`Task.pelvis_target`)."""
        return self.task.pelvis_target(self.info, frames._jnp())


def walking_reward_terms() -> dict[str, RewardTerm]:
    """The walking paper's 17 terms (r1–r17) with its weights, in scoring order."""
    from skaterl.tasks import rewards as R   # jax.numpy: only the JAX environment scores

    def force_full(s):
        return s.task.robot_weight * s.reward.contact_full_force_share

    return {
        "linvel_tracking": RewardTerm(R.linvel_tracking, 3.0, lambda s: (
            s.info["command"][:2], s.readings.com_linvel_heading[:2], s.reward.tracking_sigma)),
        "yaw_rate_tracking": RewardTerm(R.yaw_rate_tracking, 3.0, lambda s: (
            s.yaw_rate_command(s.readings.base_angvel_world[2]), s.readings.base_angvel_world[2],
            s.reward.tracking_sigma)),
        "base_vertical_speed": RewardTerm(R.base_vertical_speed, -2.0, lambda s: (
            s.readings.base_linvel_world,)),
        "torso_tilt_rate": RewardTerm(R.torso_tilt_rate, -0.1, lambda s: (
            s.readings.gyro_local,)),
        "torso_tilt": RewardTerm(R.torso_tilt, -10.0, lambda s: (
            s.readings.roll - s.pelvis[1], s.readings.pitch)),
        "torque": RewardTerm(R.torque, -0.0002, lambda s: (s.readings.actuator_force,)),
        "action_rate": RewardTerm(R.action_rate, -0.01, lambda s: (
            s.action, s.info["last_action"])),
        "stand_still": RewardTerm(R.stand_still, -0.5, lambda s: (
            s.readings.joint_pos, s.task.default_pose, s.info["command"],
            s.reward.stand_still_command)),
        "early_termination": RewardTerm(R.early_termination, -1.0, lambda s: (s.fell,)),
        "gait_contact_force": RewardTerm(R.gait_contact_force, 0.02, lambda s: (
            s.swing, s.readings.foot_force, force_full(s))),
        "gait_swing_speed": RewardTerm(R.gait_swing_speed, 0.2, lambda s: (
            s.swing, s.task.foot_speed(s.readings, s.swing, info=s.info),
            s.reward.foot_full_speed)),
        "contact_force_excess": RewardTerm(R.contact_force_excess, -0.01, lambda s: (
            s.readings.foot_force, s.reward.contact_force_limit)),
        "gait_phase_change": RewardTerm(R.gait_phase_change, 1.0, lambda s: (
            s.info["in_contact"], s.in_contact, s.swing, s.info["contact_steps"],
            round(s.reward.phase_change_min_time / s.task.dt))),
        "joint_velocity_rate": RewardTerm(R.joint_velocity_rate, -0.001, lambda s: (
            s.readings.joint_vel, s.info["joint_vel_1"], s.info["joint_vel_2"])),
        "pose_bias": RewardTerm(R.pose_bias, -0.4, lambda s: (
            s.readings.joint_pos, s.task.default_pose)),
        "head_over_base": RewardTerm(R.head_over_base, -2.0, lambda s: (
            s.readings.head_pos_world[:2], s.readings.base_pos[:2])),
        "base_height": RewardTerm(R.base_height, -100.0, lambda s: (
            s.readings.base_pos[2], s.reward.base_height_target + s.pelvis[0])),
    }


class Task:
    """A task's declaration. Subclasses set the class attributes and override the hooks."""

    name: str
    scene: str                               # `models.scene.load` name
    # PPO's discount γ: its horizon 1/(1 − γ) should span the consequences of one gait
    # segment. 0.97 (Barkour, Playground) is 33 steps = 0.66 s at 50 Hz, a walking step.
    discounting: float = 0.97
    # Metrics: the training log's key metrics, the eval table's columns, the forward speed
    # the speed plot draws, and the gait diagram's contact rows (label, per-step metric).
    # The reference motions `config.reference` may name (`tasks.reference`); "none" for all.
    references: tuple[str, ...] = ("none",)
    reference = None          # the `tasks.reference.Reference` table a task builds, if any
    key_metrics: tuple[str, ...] = ()
    table_columns: tuple[str, ...] = ()
    speed_metric: tuple[str, str] = ("speed", "CoM speed (m/s)")
    contact_rows: tuple[tuple[str, str], ...] = (("left foot on ground", "left_foot_contact"),
                                                 ("right foot on ground", "right_foot_contact"))

    def __init__(self, config, default_pose, joint_low, joint_high, robot_weight: float):
        self.config = config
        self.dt = float(config.ctrl_dt)
        self.schedule = self.gait_schedule(config)
        self.default_pose = default_pose
        self.joint_low, self.joint_high = joint_low, joint_high
        self.robot_weight = robot_weight
        from skaterl.tasks.config import servo_force_limits
        limits = servo_force_limits(config)                 # hip yaw … ankle roll, N·m
        self.torque_limits = np.array([limits[int(name.split("_")[2]) - 1]
                                       for name in reemc.LEG_JOINT_NAMES], np.float32)
        self.reference_name = config.get("reference", "none")
        if self.reference_name not in self.references:
            from skaterl.tasks.config import fail
            fail("reference", self.reference_name,
                 f"task {self.name!r} knows the reference motions {', '.join(self.references)}")

    # -- declaration ------------------------------------------------------------------------
    @classmethod
    def default_config(cls):
        raise NotImplementedError

    @classmethod
    def configure_model(cls, model, config) -> None:
        """Fits a compiled scene to `config` where the config changes the model itself (the
        task's model and deploy-sim's alike); nothing by default."""

    @classmethod
    def gait_schedule(cls, config) -> gait.GaitSchedule:
        raise NotImplementedError

    @classmethod
    def rest_start_phases(cls, config) -> tuple[float, float]:
        """The clock phases eval and deploy-sim draw a ride's start from: the robot stands at
        rest in the home pose, so the clock starts in the stance before the first swing, and
        with a reference motion (faded in over its first `reference.RAMP_S`) that long before
        it. Started later, it asks a still robot to unload the swing foot at once: s22's 2278
        fell in 4 of the 5 deploy-sim starts 0.17 s before to 0.1 s after the lift-off and in
        none of the other 27 (docs/reward_audit.md, "Where a ride starts")."""
        from skaterl.tasks import reference
        lead = reference.RAMP_S if config.get("reference", "none") != "none" else 0.0
        return cls.gait_schedule(config).rest_start(lead)

    @classmethod
    def reward_terms(cls) -> dict[str, RewardTerm]:
        """name → term, in the order they are summed."""
        return walking_reward_terms()

    @classmethod
    def default_scales(cls) -> dict[str, float]:
        return {name: term.scale for name, term in cls.reward_terms().items()}

    @classmethod
    def observation_parts(cls) -> list[ObsPart]:
        n = len(reemc.LEG_JOINT_NAMES)
        return [ObsPart("yaw_rate", 1, "velocity", "gyro"),
                ObsPart("projected_gravity", 3, "position", "gravity"),
                ObsPart("command", 3, "command"),
                ObsPart("joint_pos", n, "position", "joint_pos"),
                ObsPart("joint_vel", n, "velocity", "joint_vel"),
                ObsPart("last_action", n, "action"), ObsPart("clock", 2, "clock")]

    def observed_parts(self) -> list[ObsPart]:
        """`observation_parts`, then what the config adds at the end (`observe_roll_pitch_rate`):
        the policy's observation, in order."""
        return self.observation_parts() + self.added_parts()

    def added_parts(self) -> list[ObsPart]:
        """The parts the config adds after the task's own (`observed_parts`)."""
        return ([ObsPart("roll_pitch_rate", 2, "velocity", "gyro", like="yaw_rate")]
                if self.config.observe_roll_pitch_rate else [])

    def observation_layout(self) -> list[tuple[str, int]]:
        return [(p.name, p.size) for p in self.observed_parts()]

    def validate(self) -> None:
        """Raises one ValueError naming a bad task-specific config value (after the shared
        `config.validate`)."""

    # -- commands (JAX) ----------------------------------------------------------------------
    def sample_command(self, rng, lin_vel_x_max=None):
        """(ẋ, ẏ, ψ̇) uniform in the config's ranges, zero with `zero_probability`; ẋ up to
        `lin_vel_x_max` instead of the range's top where given (the command curriculum's)."""
        import jax
        import jax.numpy as jnp
        c = self.config.command
        kx, ky, kz, k0 = jax.random.split(rng, 4)
        top = c.lin_vel_x[1] if lin_vel_x_max is None else lin_vel_x_max
        command = jnp.array([jax.random.uniform(kx, minval=c.lin_vel_x[0], maxval=top),
                             jax.random.uniform(ky, minval=c.lin_vel_y[0], maxval=c.lin_vel_y[1]),
                             jax.random.uniform(kz, minval=c.yaw_rate[0], maxval=c.yaw_rate[1])])
        return jnp.where(jax.random.uniform(k0) < c.zero_probability, 0.0, command)

    def sample_episode(self, rng) -> dict:
        """The task's own episode state, drawn at each reset (JAX)."""
        return {}

    def episode_state(self, xp=np) -> dict:
        """The task's own episode state at its nominal start (the deploy runner's)."""
        return {}

    def redraw_with_command(self, rng, info) -> dict:
        """The entries of the task's episode state drawn again whenever training resamples the
        command (`command.resample_every`; JAX): none."""
        return {}

    # -- shared by the JAX task and the deploy runner (xp) ---------------------------------
    def read(self, index: SensorIndex, qpos, qvel, sensordata, xp=None) -> Readings:
        xp = xp or frames._jnp()
        s = index.reader(sensordata)
        quat = s("imu_framequat")
        roll, pitch, yaw = roll_pitch_yaw(quat, xp)
        feet = gait.FEET
        return Readings(
            joint_pos=qpos[index.qpos], joint_vel=qvel[index.qvel], base_pos=qpos[:3],
            roll=roll, pitch=pitch, yaw=yaw, gravity_local=projected_gravity(quat, xp),
            gyro_local=s("imu_gyro"), base_linvel_world=s("imu_framelinvel"),
            base_angvel_world=s("imu_frameangvel"),
            com_linvel_heading=to_heading(s("com_linvel"), yaw, xp), com_pos=s("com_pos"),
            head_pos_world=s(f"{reemc.HEAD_SITE}_framepos"),
            sole_pos=xp.stack([s(f"{reemc.SOLE_SITES[f]}_framepos") for f in feet]),
            sole_linvel=xp.stack([s(f"{reemc.SOLE_SITES[f]}_framelinvel") for f in feet]),
            sole_angvel=xp.stack([s(f"{reemc.SOLE_SITES[f]}_frameangvel") for f in feet]),
            foot_force=xp.concatenate([s(f"{f}_foot_touch") for f in feet]),
            actuator_force=xp.concatenate([s(f"{j.removesuffix('_joint')}_force")
                                           for j in reemc.LEG_JOINT_NAMES]),
            task=self.read_task(s, xp))

    def read_task(self, s, xp) -> dict:
        """The task's own readings from sensor accessor `s` (name → sensordata slice)."""
        return {}

    def observe(self, r: Readings, info: dict, noise: dict | None = None, xp=None):
        """The observation, `observed_parts` in order; `noise` maps a noised part to what is
        added to it (None: no noise)."""
        xp = xp or frames._jnp()
        scales = self.config.obs_scales

        def noised(name, x):
            return x if noise is None else x + noise[name]

        parts = [noised("yaw_rate", r.gyro_local[2])[None] * scales.yaw_rate,
                 noised("projected_gravity", r.gravity_local),
                 info["command"] * xp.asarray(scales.command),
                 noised("joint_pos", r.joint_pos - self.default_pose),
                 noised("joint_vel", r.joint_vel), info["last_action"],
                 gait.clock_observation(info["phase"], xp),
                 *self.observe_task(r, noised, xp)]
        parts += self.observe_added(r, info, noised, xp)
        return xp.nan_to_num(xp.concatenate(parts), nan=0.0, posinf=0.0, neginf=0.0)

    def observe_task(self, r: Readings, noised, xp) -> list:
        """The task's own observation parts, after the shared ones."""
        return []

    def observe_added(self, r: Readings, info: dict, noised, xp) -> list:
        """The parts the config adds (`added_parts`), in order."""
        if not self.config.observe_roll_pitch_rate:
            return []
        return [noised("roll_pitch_rate", r.gyro_local[:2]) * self.config.obs_scales.yaw_rate]

    def privileged(self, r: Readings, xp) -> list:
        """What training's critic sees besides the policy's observation (`privileged_critic`),
        from physics alone, noiseless and scaled to about ±1: the base's angular velocity
        (× 0.25) and linear velocity in the heading frame, each sole's load over the weight."""
        return [r.gyro_local * 0.25, to_heading(r.base_linvel_world, r.yaw, xp),
                r.foot_force / self.robot_weight]

    def action_offset(self, info: dict, xp):
        """Rad added to the default pose under the action, from the step's input state (its
        clock, command and `task_steps`, the control steps taken so far in the episode): the
        task's reference motion (`tasks.reference`); 0: none."""
        return 0.0

    def pelvis_target(self, info: dict, xp):
        """(rise m above `reward.base_height_target`, roll rad) of the pelvis that `base_height`
        and `torso_tilt` score against at the step's clock: the reference motion's; 0, 0."""
        return 0.0, 0.0

    def swing_scale(self, info: dict, xp):
        """The swing windows' length over the schedule's (`gait.swing_indicator`'s `scale`) this
        step, from the step's state: the training curriculum's, where one runs."""
        return info.get("swing_scale", 1.0)

    def deep_in_swing(self, info: dict, foot: str, margin: float, scale, elapsed, xp):
        """`gait.deep_in_swing` of the foot at the step's clock (the swing-contact rule's)."""
        return gait.deep_in_swing(self.schedule, foot, info["phase"], margin, xp, scale,
                                  elapsed)

    def swing(self, info: dict, xp):
        """Swing indicators (left, right) at the step's clock: +1 swing, −1 stance."""
        return gait.indicators(self.schedule, info["phase"], xp, self.swing_scale(info, xp))

    def assist_error(self, r: Readings, info: dict, xp):
        """What training's assist (`config.assist`) holds at 0, from the step's input state:
        (error m, its rate m/s, the world's horizontal unit vector (2,) both are measured
        along, the weight in [0, 1] the assist acts with). A task that does not override it
        has no assist: training refuses a non-zero one for it."""
        return None

    def steer(self, r: Readings, info: dict, xp):
        """The command this step is scored and observed with (a task may steer it)."""
        return info["command"]

    def fell(self, r: Readings, xp):
        return fallen(r.base_pos[2], r.gravity_local, r.joint_pos, self.joint_low,
                      self.joint_high, self.config.termination, xp)

    def task_termination(self, r: Readings, info: dict, xp) -> tuple[Any, dict]:
        """(ended, episode-state updates): the task's own reasons to end an episode."""
        return xp.asarray(False), {}

    def training_termination(self, r: Readings, info: dict, in_contact, xp) -> tuple[Any, dict]:
        """(ended, per-step metrics): the task's rules that end an episode in training only
        (evaluation and deploy-sim run the task itself); (None, {}) where it has none."""
        return None, {}

    def training_metric_names(self) -> tuple[str, ...]:
        """The per-step metrics `training_termination` returns."""
        return ()

    def track(self, r: Readings, info: dict, xp) -> dict:
        """Episode-state updates after each step's scoring inputs are read (the reward's
        histories, a moving target), in the JAX task and the deploy runner alike."""
        return {}

    def foot_speed(self, r: Readings, swing, xp=None, info=None):
        """Speed (m/s) of each sole that the swing-speed clock (r11) scores: over the ground
        (`info`, the step's episode state, for a task whose feet stand elsewhere at times)."""
        xp = xp or frames._jnp()
        return xp.linalg.norm(r.sole_linvel, axis=-1)

    def step_metrics(self, r: Readings, info: dict, in_contact, swing, xp) -> dict:
        """Per-step metrics (training log, eval records, deploy-sim records); `info` holds the
        step's action as "last_action" and the one before it as "previous_action"."""
        speed = r.com_linvel_heading[0]
        f32 = xp.float32
        return {"command_speed": info["command"][0], "speed": speed,
                "speed_error": xp.abs(speed - info["command"][0]),
                "left_foot_contact": in_contact[0].astype(f32),
                "right_foot_contact": in_contact[1].astype(f32),
                "left_swing": swing[0],
                "left_clock_agreement": (in_contact[0] == (swing[0] < 0)).astype(f32),
                # the left foot up inside its swing, × the period: its mean over steps is the
                # air time per swing (s), one swing a cycle
                "left_air_per_swing_s": ((~in_contact[0]) & (swing[0] > 0)).astype(f32)
                * self.schedule.period,
                "torque_rms": xp.sqrt(xp.mean(xp.square(r.actuator_force))),
                # a servo at its limit is a bang-bang one: the share of the 12 within 5 % of it
                "torque_at_limit": xp.mean(xp.abs(r.actuator_force)
                                           >= TORQUE_AT_LIMIT * self.torque_limits).astype(f32),
                # Σ(a − a_prev)², the action's step-to-step change (walking r7's sum)
                "action_change": xp.sum(xp.square(info["last_action"]
                                                  - info["previous_action"])),
                "mech_power": xp.sum(xp.abs(r.actuator_force * r.joint_vel)),
                "base_x": r.base_pos[0], "base_y": r.base_pos[1],
                **self.task_metrics(r, info, xp)}

    def task_metrics(self, r: Readings, info: dict, xp) -> dict:
        return {}

    # -- per episode (numpy) -----------------------------------------------------------------
    def episode_metrics(self, records: dict, alive, terminated, dt: float) -> dict:
        """One row of the eval table from per-step records (worlds, steps)."""
        from skaterl.tasks import metrics
        return metrics.common(records, alive, terminated, dt)
