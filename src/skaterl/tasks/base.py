"""What the legged tasks share: a Brax `Env` over any physics backend.

One control step: action (12, in [−1, 1]) → servo targets q* = q_default + scale·a clipped to
the joint limits → `n_substeps` of physics (with this world's randomised model) → readings from
MJCF sensors → gait clock, reward terms, termination → observation. The task keeps its own
time limit (`episode_length`, reported in `info["truncation"]`) and re-draws its command,
clock and randomisation whenever an episode ends, so Brax's auto-reset (which restores only the
physics and the observation) starts every episode fresh. A world whose physics diverges ends
its episode with reward 0 and a finite observation.
"""

from __future__ import annotations

import copy
import dataclasses

import jax
import jax.numpy as jnp
import ml_collections
import numpy as np
from brax.envs.base import Env, State

from skaterl import sim
from skaterl.models import scene as scenes
from skaterl.specs import reemc
from skaterl.tasks import config as task_config
from skaterl.tasks import gait, randomize
from skaterl.tasks.frames import fallen, projected_gravity, roll_pitch_yaw, to_heading
from skaterl.tasks import rewards as R

GRAVITY = 9.81


@dataclasses.dataclass(frozen=True)
class SensorSlices:
    slices: dict[str, tuple[int, int]]

    def __call__(self, sensordata, name):
        start, dim = self.slices[name]
        return sensordata[start:start + dim]


@jax.tree_util.register_dataclass
@dataclasses.dataclass
class Readings:
    """Physics as the rewards see it, after one control step."""

    joint_pos: jax.Array        # (12,) rad, leg joints in PAL order
    joint_vel: jax.Array        # (12,) rad/s
    base_pos: jax.Array         # (3,) m world
    roll: jax.Array
    pitch: jax.Array
    yaw: jax.Array
    gravity_local: jax.Array    # (3,) unit vector in the base frame
    gyro_local: jax.Array       # (3,) rad/s
    base_linvel_world: jax.Array
    base_angvel_world: jax.Array
    com_linvel_heading: jax.Array
    head_pos_world: jax.Array
    sole_pos: jax.Array         # (2, 3) left, right; world
    sole_linvel: jax.Array      # (2, 3)
    sole_angvel: jax.Array      # (2, 3)
    foot_force: jax.Array       # (2,) N normal force under each sole
    actuator_force: jax.Array   # (12,) N·m


class LeggedTask(Env):
    """Base of `walk` and `skate`; subclasses add their command, observation and terms."""

    name: str
    scene_name: str
    # PPO's discount γ: its horizon 1/(1 − γ) should span the consequences of one gait
    # segment. 0.97 (Barkour, Playground) is 33 steps = 0.66 s at 50 Hz, a walking step.
    discounting: float = 0.97

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        raise NotImplementedError

    @classmethod
    def reward_terms(cls) -> tuple[str, ...]:
        return tuple(task_config.WALKING_REWARD_SCALES)

    def __init__(self, config: ml_collections.ConfigDict | None = None, backend: str = "cpu",
                 **backend_options):
        config = self.default_config() if config is None else config
        task_config.validate(config, self.reward_terms())
        self.config = config
        self.schedule = self._schedule()
        scene = scenes.load(self.scene_name, visuals=False)
        model = copy.deepcopy(scene.model)
        model.opt.timestep = config.sim_dt
        self.model = model
        self.physics = sim.make_backend(backend, model, task_config.n_substeps(config),
                                        **backend_options)
        self._sensor = SensorSlices({model.sensor(i).name: (int(model.sensor_adr[i]),
                                                            int(model.sensor_dim[i]))
                                     for i in range(model.nsensor)})
        key = model.key("home")
        joints = [model.joint(n) for n in reemc.LEG_JOINT_NAMES]
        self._qpos_idx = np.array([j.qposadr[0] for j in joints])
        self._qvel_idx = np.array([j.dofadr[0] for j in joints])
        self._ctrl_idx = scene.leg_actuator_ids
        self.home_qpos = np.asarray(key.qpos, np.float32)
        self.default_pose = self.home_qpos[self._qpos_idx]
        ranges = np.array([j.range for j in joints], np.float32)
        self.joint_low, self.joint_high = ranges[:, 0], ranges[:, 1]
        self._home_ctrl = np.asarray(key.ctrl, np.float32)
        self._randomize_index = randomize.ModelIndex.of(model)
        self.robot_weight = float(model.body_subtreemass[model.body(reemc.BASE_LINK.name).id]
                                  * GRAVITY)
        self._scales = {k: float(v) for k, v in config.reward.scales.items()}

    # -- Brax Env interface ---------------------------------------------------------------
    @property
    def dt(self) -> float:
        return self.physics.dt

    @property
    def action_size(self) -> int:
        return len(reemc.LEG_JOINT_NAMES)

    @property
    def observation_size(self) -> int:
        return sum(size for _, size in self.observation_layout())

    @property
    def backend(self) -> str:
        return self.physics.name

    def observation_layout(self) -> list[tuple[str, int]]:
        n = self.action_size
        return [("yaw_rate", 1), ("projected_gravity", 3), ("command", 3), ("joint_pos", n),
                ("joint_vel", n), ("last_action", n), ("clock", 2)]

    # -- subclass hooks -------------------------------------------------------------------
    def _schedule(self) -> gait.GaitSchedule:
        raise NotImplementedError

    def _sample_command(self, rng) -> jax.Array:
        c = self.config.command
        kx, ky, kz, k0 = jax.random.split(rng, 4)
        command = jnp.array([jax.random.uniform(kx, minval=c.lin_vel_x[0], maxval=c.lin_vel_x[1]),
                             jax.random.uniform(ky, minval=c.lin_vel_y[0], maxval=c.lin_vel_y[1]),
                             jax.random.uniform(kz, minval=c.yaw_rate[0], maxval=c.yaw_rate[1])])
        return jnp.where(jax.random.uniform(k0) < c.zero_probability, 0.0, command)

    def _task_obs(self, measurements, readings, rng) -> list[jax.Array]:
        return []

    def _task_terms(self, measurements, readings, info, swing, in_contact) -> dict[str, jax.Array]:
        return {}

    def _task_termination(self, measurements, readings, info) -> tuple[jax.Array, dict]:
        return jnp.array(False), {}

    def _task_metrics(self, measurements, readings, info) -> dict[str, jax.Array]:
        return {}

    def _task_info(self, rng) -> dict[str, jax.Array]:
        return {}

    # -- reset ----------------------------------------------------------------------------
    def _episode_info(self, rng) -> dict:
        """Everything an episode starts with besides physics: command, clock, histories."""
        k_cmd, k_phase, k_params, k_shove, k_task, rng = jax.random.split(rng, 6)
        phase = (jax.random.uniform(k_phase) if self.config.reset.random_phase
                 else jnp.zeros(()))
        n = self.action_size
        return {"rng": rng, "command": self._sample_command(k_cmd), "phase": phase,
                "last_action": jnp.zeros(n), "joint_vel_1": jnp.zeros(n),
                "joint_vel_2": jnp.zeros(n), "in_contact": jnp.ones(2, bool),
                "contact_steps": jnp.zeros(2, jnp.int32), "air_steps": jnp.zeros(2, jnp.int32),
                "task_steps": jnp.zeros((), jnp.int32), "command_steps": jnp.zeros((), jnp.int32),
                "truncation": jnp.zeros(()),
                "params": randomize.sample_params(self.model, self._randomize_index,
                                                  self.config.domain_randomization, k_params),
                "shove_countdown": self._shove_interval(k_shove), **self._task_info(k_task)}

    def _shove_interval(self, rng):
        low, high = self.config.shoves.interval
        return jnp.round(jax.random.uniform(rng, minval=low, maxval=high) / self.dt).astype(jnp.int32)

    def reset(self, rng: jax.Array) -> State:
        k_pose, k_info, k_obs = jax.random.split(rng, 3)
        info = self._episode_info(k_info)
        noise = self.config.reset.joint_noise
        qpos = jnp.asarray(self.home_qpos).at[self._qpos_idx].add(
            jax.random.uniform(k_pose, (self.action_size,), minval=-noise, maxval=noise))
        ctrl = jnp.asarray(self._home_ctrl)
        physics = self.physics.init(qpos, jnp.zeros(self.model.nv), ctrl, info["params"])
        readings = self._read(physics.measurements)
        obs = self._observe(physics.measurements, readings, info, k_obs)
        zero = jnp.zeros(())
        metrics = {name: zero for name in self.metric_names()}
        return State(pipeline_state=physics, obs=obs, reward=zero, done=zero, metrics=metrics,
                     info=info)

    # -- readings and observation ---------------------------------------------------------
    def _read(self, m) -> Readings:
        s = lambda name: self._sensor(m.sensordata, name)   # noqa: E731
        quat = s("imu_framequat")
        roll, pitch, yaw = roll_pitch_yaw(quat)
        gravity_local = projected_gravity(quat)
        feet = gait.FEET
        return Readings(
            joint_pos=m.qpos[self._qpos_idx], joint_vel=m.qvel[self._qvel_idx],
            base_pos=m.qpos[:3], roll=roll, pitch=pitch, yaw=yaw, gravity_local=gravity_local,
            gyro_local=s("imu_gyro"), base_linvel_world=s("imu_framelinvel"),
            base_angvel_world=s("imu_frameangvel"),
            com_linvel_heading=to_heading(s("com_linvel"), yaw),
            head_pos_world=s(f"{reemc.HEAD_SITE}_framepos"),
            sole_pos=jnp.stack([s(f"{reemc.SOLE_SITES[f]}_framepos") for f in feet]),
            sole_linvel=jnp.stack([s(f"{reemc.SOLE_SITES[f]}_framelinvel") for f in feet]),
            sole_angvel=jnp.stack([s(f"{reemc.SOLE_SITES[f]}_frameangvel") for f in feet]),
            foot_force=jnp.concatenate([s(f"{f}_foot_touch") for f in feet]),
            actuator_force=jnp.concatenate([s(f"{j.removesuffix('_joint')}_force")
                                            for j in reemc.LEG_JOINT_NAMES]))

    def _noise(self, rng, shape, scale):
        n = self.config.noise
        if not n.enabled:
            return jnp.zeros(shape)
        return jax.random.uniform(rng, shape, minval=-1.0, maxval=1.0) * n.level * scale

    def _observe(self, measurements, readings, info, rng) -> jax.Array:
        n, scales = self.config.noise, self.config.obs_scales
        keys = jax.random.split(rng, 5)
        gravity = readings.gravity_local + self._noise(keys[0], (3,), n.gravity)
        yaw_rate = readings.gyro_local[2] + self._noise(keys[1], (), n.gyro)
        joint_pos = readings.joint_pos - self.default_pose + self._noise(
            keys[2], (self.action_size,), n.joint_pos)
        joint_vel = readings.joint_vel + self._noise(keys[3], (self.action_size,), n.joint_vel)
        parts = [yaw_rate[None] * scales.yaw_rate, gravity,
                 info["command"] * jnp.asarray(scales.command), joint_pos, joint_vel,
                 info["last_action"], gait.clock_observation(info["phase"]),
                 *self._task_obs(measurements, readings, keys[4])]
        return jnp.nan_to_num(jnp.concatenate(parts), nan=0.0, posinf=0.0, neginf=0.0)

    # -- rewards and termination ----------------------------------------------------------
    def _walking_terms(self, m, readings: Readings, action, info, swing, in_contact, fell):
        r = self.config.reward
        return {
            "linvel_tracking": R.linvel_tracking(info["command"][:2],
                                                 readings.com_linvel_heading[:2], r.tracking_sigma),
            "yaw_rate_tracking": R.yaw_rate_tracking(info["command"][2],
                                                     readings.base_angvel_world[2], r.tracking_sigma),
            "base_vertical_speed": R.base_vertical_speed(readings.base_linvel_world),
            "torso_tilt_rate": R.torso_tilt_rate(readings.gyro_local),
            "torso_tilt": R.torso_tilt(readings.roll, readings.pitch),
            "torque": R.torque(readings.actuator_force),
            "action_rate": R.action_rate(action, info["last_action"]),
            "stand_still": R.stand_still(readings.joint_pos, self.default_pose, info["command"],
                                         r.stand_still_command),
            "early_termination": R.early_termination(fell),
            "gait_contact_force": R.gait_contact_force(
                swing, readings.foot_force, self.robot_weight * r.contact_full_force_share),
            "gait_swing_speed": R.gait_swing_speed(swing, self._foot_speed(m, readings, swing),
                                                   r.foot_full_speed),
            "contact_force_excess": R.contact_force_excess(readings.foot_force,
                                                           r.contact_force_limit),
            "gait_phase_change": R.gait_phase_change(
                info["in_contact"], in_contact, swing, info["contact_steps"],
                round(r.phase_change_min_time / self.dt)),
            "joint_velocity_rate": R.joint_velocity_rate(readings.joint_vel, info["joint_vel_1"],
                                                         info["joint_vel_2"]),
            "pose_bias": R.pose_bias(readings.joint_pos, self.default_pose),
            "head_over_base": R.head_over_base(readings.head_pos_world[:2], readings.base_pos[:2]),
            "base_height": R.base_height(readings.base_pos[2], r.base_height_target),
        }

    def _foot_speed(self, m, readings: Readings, swing) -> jax.Array:
        """Speed (m/s) of each sole that the swing-speed clock (r11) scores: over the ground."""
        return jnp.linalg.norm(readings.sole_linvel, axis=-1)

    def _fell(self, readings: Readings) -> jax.Array:
        return fallen(readings.base_pos[2], readings.gravity_local, readings.joint_pos,
                      self.joint_low, self.joint_high, self.config.termination)

    def metric_names(self) -> tuple[str, ...]:
        return (tuple(f"reward/{k}" for k in self._scales)
                + ("command_speed", "speed", "speed_error", "left_foot_contact",
                   "right_foot_contact", "left_swing", "left_clock_agreement", "reward_clipped",
                   "terminated", "diverged", "torque_rms", "mech_power", "base_x", "base_y")
                + tuple(self._task_metric_names()))

    def _task_metric_names(self) -> tuple[str, ...]:
        return ()

    # -- step -----------------------------------------------------------------------------
    def score(self, m, action: jax.Array, info: dict):
        """Clock, termination and reward of one control step that ended in measurements `m`
        after `action` (info is the step's input, returned updated). `step` calls it on the
        physics; scripted motions (`tasks.scripted`) call it on measurements of their own."""
        info = dict(info)
        readings = self._read(m)
        info["phase"] = gait.advance(info["phase"], self.dt, self.schedule.period)
        info["command"] = self._update_command(m, readings, info)
        swing = gait.indicators(self.schedule, info["phase"])
        in_contact = readings.foot_force > self.config.contact_force
        task_ended, task_info = self._task_termination(m, readings, info)
        info.update(task_info)
        fell = self._fell(readings) | task_ended
        terms = self._walking_terms(m, readings, action, info, swing, in_contact, fell)
        terms.update(self._task_terms(m, readings, info, swing, in_contact))
        terms = {k: v for k, v in terms.items() if k in self._scales}
        reward = R.total(terms, self._scales, self.dt, self.config.reward.clip_at_zero)
        info.update(last_action=action, joint_vel_2=info["joint_vel_1"],
                    joint_vel_1=readings.joint_vel, in_contact=in_contact,
                    contact_steps=jnp.where(in_contact == info["in_contact"],
                                            info["contact_steps"] + 1, 0),
                    air_steps=jnp.where(in_contact, 0, info["air_steps"] + 1))
        return readings, info, swing, in_contact, fell, terms, reward

    def _update_command(self, m, readings, info) -> jax.Array:
        """The command this step is scored and observed with (a task may steer it)."""
        return info["command"]

    def step(self, state: State, action: jax.Array) -> State:
        info = dict(state.info)
        rng, k_obs, k_shove, k_dir, k_next, k_cmd = jax.random.split(info["rng"], 6)
        action = jnp.clip(action, -1.0, 1.0)
        target = jnp.clip(self.default_pose + self.config.action_scale * action,
                          self.joint_low, self.joint_high)
        ctrl = jnp.asarray(self._home_ctrl).at[self._ctrl_idx].set(target)
        physics = state.pipeline_state
        if self.config.shoves.enabled:
            physics, info["shove_countdown"] = self._maybe_shove(
                physics, info["shove_countdown"], k_shove, k_dir)
        physics = self.physics.step(physics, ctrl, info["params"])
        m = physics.measurements
        readings, info, swing, in_contact, fell, terms, reward = self.score(m, action, info)

        diverged = physics.diverged
        terminated = fell | diverged
        info["task_steps"] = info["task_steps"] + 1
        truncated = (info["task_steps"] >= self.config.episode_length) & ~terminated
        done = terminated | truncated
        reward = jnp.where(diverged | ~jnp.isfinite(reward), 0.0, reward)

        info["command_steps"] = info["command_steps"] + 1
        resample = info["command_steps"] >= self.config.command.resample_every
        info["command"] = jnp.where(resample, self._sample_command(k_cmd), info["command"])
        info["command_steps"] = jnp.where(resample, 0, info["command_steps"])
        info.update(rng=rng, truncation=truncated.astype(jnp.float32))
        obs = self._observe(m, readings, info, k_obs)

        speed = readings.com_linvel_heading[0]
        # Start from the metrics the state carries: wrappers (Brax's EvalWrapper) add their own.
        metrics = dict(state.metrics)
        metrics.update({f"reward/{k}": self._scales[k] * v * self.dt for k, v in terms.items()})
        metrics.update(command_speed=info["command"][0], speed=speed,
                       speed_error=jnp.abs(speed - info["command"][0]),
                       left_foot_contact=in_contact[0].astype(jnp.float32),
                       right_foot_contact=in_contact[1].astype(jnp.float32),
                       left_swing=swing[0], terminated=terminated.astype(jnp.float32),
                       left_clock_agreement=(in_contact[0] == (swing[0] < 0)).astype(jnp.float32),
                       reward_clipped=(sum(metrics[f"reward/{k}"] for k in terms) < 0).astype(
                           jnp.float32),
                       diverged=diverged.astype(jnp.float32),
                       torque_rms=jnp.sqrt(jnp.mean(jnp.square(readings.actuator_force))),
                       mech_power=jnp.sum(jnp.abs(readings.actuator_force * readings.joint_vel)),
                       base_x=readings.base_pos[0], base_y=readings.base_pos[1],
                       **self._task_metrics(m, readings, info))
        # A diverged world's readings are garbage (not only NaN): its metrics read 0, but for
        # `diverged` itself.
        metrics = {k: jnp.where(diverged & (k != "diverged"), 0.0,
                                jnp.nan_to_num(jnp.asarray(v, jnp.float32)))
                   for k, v in metrics.items()}

        fresh = self._episode_info(k_next)
        fresh.pop("truncation")
        info.update({k: jax.tree.map(lambda new, old: jnp.where(done, new, old), v, info[k])
                     for k, v in fresh.items()})
        return state.replace(pipeline_state=physics, obs=obs, reward=reward,
                             done=done.astype(jnp.float32), metrics=metrics, info=info)

    def _maybe_shove(self, physics, countdown, rng, k_dir):
        countdown = countdown - 1
        fire = countdown <= 0
        low, high = self.config.shoves.speed
        angle = jax.random.uniform(k_dir, maxval=2 * jnp.pi)
        speed = jax.random.uniform(rng, minval=low, maxval=high)
        kick = jnp.zeros(self.model.nv).at[:2].set(speed * jnp.array([jnp.cos(angle),
                                                                     jnp.sin(angle)]))
        physics = self.physics.add_qvel(physics, jnp.where(fire, kick, 0.0))
        countdown = jnp.where(fire, self._shove_interval(rng), countdown)
        return physics, countdown
