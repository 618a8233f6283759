"""The Brax `Env` that runs any task declaration (`tasks.task.Task`) over any physics backend.

One control step: action (12, in [−1, 1]) → servo targets q* = q_default + reference + scale·a
clipped to the joint limits (the reference: the task's motion, `Task.action_offset`, or 0) →
`n_substeps` of physics (with this world's randomised model) → readings from MJCF sensors →
gait clock, the task's reward-term table, termination → observation. The task keeps its own
time limit (`episode_length`, reported in `info["truncation"]`) and re-draws its command, clock
and randomisation whenever an episode ends, so Brax's auto-reset (which restores only the
physics and the observation) starts every episode fresh. A world whose physics
diverges ends its episode with reward 0 and a finite observation.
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
from skaterl.tasks import rewards as R
from skaterl.tasks.task import Readings, SensorIndex, Step, Task, servo_targets

jax.tree_util.register_dataclass(Readings, data_fields=[f.name for f in
                                                        dataclasses.fields(Readings)],
                                 meta_fields=[])

# The shared observation parts draw their noise from the first four of five keys, in this
# order; a task's own noised parts split the fifth.
_SHARED_NOISE_KEYS = ("projected_gravity", "yaw_rate", "joint_pos", "joint_vel")
_PRIVILEGED_DRAWS = 5   # `Env._privileged_draws`
_LONG_AGO = 2 ** 30     # `shove_age` (control steps) of an episode not shoved yet


class LeggedTask(Env):
    """A task declaration run in JAX: `LeggedTask(Skate, config, backend="cpu")`."""

    def __init__(self, task: type[Task], config: ml_collections.ConfigDict | None = None,
                 backend: str = "cpu", curriculum_worlds: int | None = None,
                 **backend_options):
        """`curriculum_worlds`: the number of worlds training runs (all devices and hosts),
        given only by training. It turns on the curriculum (`config.curriculum`), which follows
        each world's own step count × this number; without it (evaluation, tests, deploy
        parity) every episode is the task itself."""
        config = task.default_config() if config is None else config
        self.terms = task.reward_terms()
        task_config.validate(config, tuple(self.terms))
        self.config = config
        self.name, self.discounting = task.name, task.discounting
        scene = scenes.load(task.scene, visuals=False)
        model = copy.deepcopy(scene.model)
        model.opt.timestep = config.sim_dt
        task_config.set_servo_force_limits(model, config)
        task_config.set_solver_options(model, config)
        task.configure_model(model, config)
        self.model = model
        self.physics = sim.make_backend(backend, model, task_config.n_substeps(config),
                                        **backend_options)
        self.index = SensorIndex.of(model)
        key = model.key("home")
        joints = [model.joint(n) for n in reemc.LEG_JOINT_NAMES]
        self._ctrl_idx = scene.leg_actuator_ids
        self.home_qpos = np.asarray(key.qpos, np.float32)
        self.default_pose = self.home_qpos[self.index.qpos]
        ranges = np.array([j.range for j in joints], np.float32)
        self.joint_low, self.joint_high = ranges[:, 0], ranges[:, 1]
        self.action_scales = task_config.action_scales(config).astype(np.float32)
        self._home_ctrl = np.asarray(key.ctrl, np.float32)
        self._randomize_index = randomize.ModelIndex.of(model)
        self.robot_weight = float(model.body_subtreemass[model.body(reemc.BASE_LINK.name).id]
                                  * -model.opt.gravity[2])
        self.task = task(config, self.default_pose, self.joint_low, self.joint_high,
                         self.robot_weight)
        self.task.validate()
        self.schedule = self.task.schedule
        self._scales = {k: float(v) for k, v in config.reward.scales.items()}
        c = config.curriculum
        # Training's assist (`config.assist`), which needs a task that says what it holds.
        self._assist = bool(curriculum_worlds and (config.assist.stiffness > 0
                                                   or config.assist.damping > 0))
        self._assist_adapts = self._assist and config.assist.adapt > 0   # a level per world
        self._assist_unaided = self._assist and config.assist.unaided > 0   # episodes without
        if self._assist and type(self.task).assist_error is Task.assist_error:
            task_config.fail("assist.stiffness", config.assist.stiffness,
                             f"the {task.name} task has no assist; leave it at 0")
        self._robot_mass = float(model.body_subtreemass[model.body(reemc.BASE_LINK.name).id])
        self._curriculum_worlds = (int(curriculum_worlds) if curriculum_worlds and (
            c.swing_start != 1.0 or c.truck_stiffness_start != 1.0 or self._assist) else None)
        # Training's own rule (`config.swing_contact_ends_episode`), like the curriculum.
        self._swing_contact_ends = bool(curriculum_worlds
                                        and config.swing_contact_ends_episode.enabled)
        self._training = bool(curriculum_worlds)   # the task's training rules apply
        # A foot the clock lets be just after a shove (`shoves.free_foot_s`): the feet that
        # swing at all (skate's left one).
        self._free_steps = task_config.shove_window_steps(config, "free_foot_s")
        self._swings = np.array([self.schedule.window(f) is not None for f in gait.FEET])
        self._free_indicator = float(config.shoves.get("free_foot_indicator", 0.0))
        # The command curriculum (`config.command.curriculum`): a top speed per world.
        self._command_adapts = self._training and config.command.curriculum.adapt > 0
        # Training's critic inputs (`config.privileged_critic`), in `info["privileged"]`.
        self._privileged = self._training and bool(config.privileged_critic)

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
        return self.task.observation_layout()

    @property
    def privileged_size(self) -> int:
        """Size of what training's critic sees besides the observation (`info["privileged"]`);
        0 without `privileged_critic` or outside training."""
        if not self._privileged:
            return 0
        with np.errstate(all="ignore"):
            parts = self.task.privileged(self._zero_readings(), np)
        return sum(np.size(x) for x in parts) + _PRIVILEGED_DRAWS

    def _zero_readings(self) -> Readings:
        """The task's readings of an all-zero state, in numpy: what sizes and names come from."""
        z = lambda n: np.zeros(n, np.float32)   # noqa: E731
        m = self.model
        return self.task.read(self.index, z(m.nq), z(m.nv), z(m.nsensordata), np)

    def _privileged_physics(self, readings) -> jax.Array:
        parts = jnp.concatenate([jnp.atleast_1d(x) for x in self.task.privileged(readings, jnp)])
        return jnp.clip(jnp.nan_to_num(parts, nan=0.0, posinf=0.0, neginf=0.0), -10.0, 10.0)

    def _privileged_draws(self, info) -> jax.Array:
        """The episode's hidden draws, `_PRIVILEGED_DRAWS` of them: unaided, the assist's share
        now, the swing rule, the seconds to the next shove over the longest interval, and the
        share of `shoves.free_foot_s` still to run (1 just after a shove, 0 outside one)."""
        no = jnp.zeros(())
        unaided = info["unaided"].astype(jnp.float32) if self._assist_unaided else no
        share = self._world_assist_share(info) if self._assist else no
        rule = info["swing_rule"].astype(jnp.float32) if self._swing_contact_ends else no
        shove = (info["shove_countdown"] * self.dt / self.config.shoves.interval[1]
                 if self.config.shoves.enabled else no)
        free = (jnp.clip(1.0 - info["shove_age"] / self._free_steps, 0.0, 1.0)
                if self._free_steps else no)
        return jnp.stack([unaided, share, rule, jnp.clip(shove, 0.0, 2.0), free])

    def _foot_free(self, info) -> jax.Array:
        """() bool: within `shoves.free_foot_s` (whole control steps) of the last shove, the
        step that fired it the first."""
        if not self._free_steps:
            return jnp.zeros((), bool)
        return info["shove_age"] < self._free_steps

    # -- commands -------------------------------------------------------------------------
    def sample_command(self, rng) -> jax.Array:
        return self.task.sample_command(rng)

    # -- reset ----------------------------------------------------------------------------
    def _episode_info(self, rng, command=None, progress=None, command_max=None) -> dict:
        """Everything an episode starts with besides physics: command (drawn up to
        `command_max` where given), clock, histories."""
        k_cmd, k_phase, k_params, k_shove, k_task, rng = jax.random.split(rng, 6)
        low, high = self.config.reset.phase_range
        phase = (jax.random.uniform(k_phase, minval=low, maxval=high)
                 if self.config.reset.random_phase else jnp.zeros(()))
        command = (self.task.sample_command(k_cmd, command_max) if command is None
                   else jnp.asarray(command, jnp.float32))
        n = self.action_size
        return {"rng": rng, "command": command, "phase": phase,
                "last_action": jnp.zeros(n), "joint_vel_1": jnp.zeros(n),
                "joint_vel_2": jnp.zeros(n), "in_contact": jnp.ones(2, bool),
                "contact_steps": jnp.zeros(2, jnp.int32), "air_steps": jnp.zeros(2, jnp.int32),
                "task_steps": jnp.zeros((), jnp.int32), "command_steps": jnp.zeros((), jnp.int32),
                "truncation": jnp.zeros(()),
                "params": randomize.sample_params(self.model, self._randomize_index,
                                                  self.config.domain_randomization, k_params,
                                                  self._truck_factor(progress)),
                "shove_countdown": self._shove_interval(k_shove),
                "shove_age": jnp.asarray(_LONG_AGO, jnp.int32),
                **({"command_score": jnp.zeros(())} if self._command_adapts else {}),
                **({"unaided": jax.random.uniform(jax.random.fold_in(k_task, 2))
                    < self.config.assist.unaided} if self._assist_unaided else {}),
                **self._training_rules(k_task),
                **self.task.sample_episode(k_task)}

    def _training_rules(self, rng) -> dict:
        """Training's per-episode draw for its rules (nothing outside training): one U(0, 1),
        `rule_draw`, that each rule compares with its own `share`, so rules of equal shares
        hold in the same episodes; and whether `swing_contact_ends_episode` holds (unobserved,
        so a touchdown costs the policy `share` of what follows it, a fall all of it). The
        task's own rules (`Task.training_termination`) read `rule_draw` too."""
        if not self._training:
            return {}
        draw = jax.random.uniform(jax.random.fold_in(rng, 1))
        if not self._swing_contact_ends:
            return {"rule_draw": draw}
        return {"rule_draw": draw,
                "swing_rule": draw < self.config.swing_contact_ends_episode.share}

    def _shove_interval(self, rng):
        low, high = self.config.shoves.interval
        seconds = jax.random.uniform(rng, minval=low, maxval=high)
        return jnp.round(seconds / self.dt).astype(jnp.int32)

    def reset(self, rng: jax.Array, command: jax.Array | None = None) -> State:
        """A new episode; `command` (ẋ, ẏ, ψ̇) held instead of a drawn one when given."""
        k_pose, k_info, k_obs = jax.random.split(rng, 3)
        start = jnp.zeros(()) if self._curriculum_worlds else None
        top = (jnp.asarray(self.config.command.curriculum.start, jnp.float32)
               if self._command_adapts else None)
        info = self._episode_info(k_info, command, start, top)
        noise = self.config.reset.joint_noise
        qpos = jnp.asarray(self.home_qpos).at[self.index.qpos].add(
            jax.random.uniform(k_pose, (self.action_size,), minval=-noise, maxval=noise))
        ctrl = jnp.asarray(self._home_ctrl)
        physics = self.physics.init(qpos, jnp.zeros(self.model.nv), ctrl, info["params"])
        readings = self._read(physics.measurements)
        obs = self._observe(readings, info, k_obs)
        zero = jnp.zeros(())
        metrics = {name: zero for name in self.metric_names()}
        if self._curriculum_worlds:
            # The world's lifetime step count: outside `_episode_info`, so no reset clears it.
            info.update(world_steps=jnp.zeros((), jnp.int32), curriculum=start,
                        swing_scale=self._swing_scale(start))
            if self._assist_adapts:
                info["assist_level"] = jnp.ones(())    # kept across resets, as world_steps
        if self._command_adapts:
            info["command_max"] = top                  # kept across resets
        if self._privileged:
            # What the critic sees right after a reset: Brax's auto-reset restores this first
            # state, so its physics part is kept (as `first_obs` is).
            info["first_privileged"] = self._privileged_physics(readings)
            info["privileged"] = jnp.concatenate([info["first_privileged"],
                                                  self._privileged_draws(info)])
        return State(pipeline_state=physics, obs=obs, reward=zero, done=zero, metrics=metrics,
                     info=info)

    # -- training curriculum ----------------------------------------------------------------
    def _ramp(self, world_steps, bounds):
        """0 until `bounds[0]` env steps, 1 from `bounds[1]` on, linear between, after
        `world_steps` of this world (× the worlds training runs)."""
        begin, end = (float(v) for v in bounds)
        env_steps = world_steps.astype(jnp.float32) * self._curriculum_worlds
        return jnp.where(env_steps >= end, 1.0,
                         jnp.clip((env_steps - begin) / max(end - begin, 1.0), 0.0, 1.0))

    def curriculum_progress(self, world_steps):
        """p ∈ [0, 1] after `world_steps` of this world (× the worlds training runs)."""
        return self._ramp(world_steps, self.config.curriculum.env_steps)

    def assist_share(self, world_steps):
        """The share of `config.assist` a world applies after `world_steps` of its own (×
        the worlds training runs): 1 until `env_steps[0]`, 0 from `env_steps[1]` on."""
        return 1.0 - self._ramp(world_steps, self.config.assist.env_steps)

    def _world_assist_share(self, info):
        """This world's share of the assist now: its own level with `assist.adapt`, else the
        schedule's."""
        share = (info["assist_level"] if self._assist_adapts
                 else self.assist_share(info["world_steps"]))
        return jnp.where(info["unaided"], 0.0, share) if self._assist_unaided else share

    def _adapt_assist(self, info, done):
        """`assist.adapt`: the world's level after this step, lowered by an episode that ended
        `adapt_seconds` or more in (`task_steps` counting this step), raised by a shorter one;
        an `unaided` episode leaves it."""
        a = self.config.assist
        lasted = info["task_steps"] * self.dt >= a.adapt_seconds
        if self._assist_unaided:
            done = done & ~info["unaided"]
        change = jnp.where(done, jnp.where(lasted, -a.adapt, a.adapt), 0.0)
        return jnp.clip(info["assist_level"] + change, 0.0, 1.0)

    def _adapt_command(self, info, ended):
        """The command curriculum: the world's top speed after this step, `adapt` higher if
        the command that `ended` here was tracked over `min_seconds` or more, lower if not."""
        c = self.config.command.curriculum
        held = info["command_steps"] * self.dt >= c.min_seconds
        tracked = info["command_score"] >= c.threshold * info["command_steps"]
        change = jnp.where(ended & held, jnp.where(tracked, c.adapt, -c.adapt), 0.0)
        return jnp.clip(info["command_max"] + change, c.start, self.config.command.lin_vel_x[1])

    def _assist_impulse(self, physics, info, share):
        """The world with the assist's impulse over one control step added to the robot's
        base velocity (the whole robot's momentum: a force through its CoM), and the force's
        size (N), at `share` of the whole. The task's error is read at the step's start."""
        a = self.config.assist
        error, rate, across, weight = self.task.assist_error(self._read(physics.measurements),
                                                             info, jnp)
        force = -share * weight * (a.stiffness * error + a.damping * rate)
        dqvel = jnp.zeros(self.model.nv).at[:2].set(force * self.dt / self._robot_mass * across)
        return self.physics.add_qvel(physics, dqvel), jnp.abs(force)

    def _swing_scale(self, progress):
        start = self.config.curriculum.swing_start
        return start + (1.0 - start) * progress

    def _truck_factor(self, progress):
        if progress is None:
            return None
        return self.config.curriculum.truck_stiffness_start ** (1.0 - progress)

    # -- readings and observation ---------------------------------------------------------
    def _read(self, m) -> Readings:
        return self.task.read(self.index, m.qpos, m.qvel, m.sensordata, jnp)

    def _noise(self, rng, shape, scale):
        n = self.config.noise
        if not n.enabled:
            return jnp.zeros(shape)
        return jax.random.uniform(rng, shape, minval=-1.0, maxval=1.0) * n.level * scale

    def _observe(self, readings, info, rng) -> jax.Array:
        keys = jax.random.split(rng, 5)
        key_of = dict(zip(_SHARED_NOISE_KEYS, keys))
        own = [p.name for p in self.task.observed_parts()
               if p.noise and p.name not in key_of]
        if own:
            key_of.update(zip(own, jax.random.split(keys[4], len(own))))
        noise = {p.name: self._noise(key_of[p.name], () if p.size == 1 else (p.size,),
                                     self.config.noise[p.noise])
                 for p in self.task.observed_parts() if p.noise}
        return self.task.observe(readings, info, noise, jnp)

    # -- rewards and metrics --------------------------------------------------------------
    def metric_names(self) -> tuple[str, ...]:
        return (tuple(f"reward/{k}" for k in self._scales)
                + ("terminated", "reward_clipped", "diverged")
                + (("curriculum", "swing_scale") if self._curriculum_worlds else ())
                + (("swing_contact_end",) if self._swing_contact_ends else ())
                + (("assist_force", "assist_share") if self._assist else ())
                + (("unaided", "unaided_end") if self._assist_unaided else ())
                + (("command_max",) if self._command_adapts else ())
                + (("shoved",) if self.config.shoves.enabled else ())
                + (self.task.training_metric_names() if self._training else ())
                + tuple(self._step_metric_names()))

    def _step_metric_names(self) -> tuple[str, ...]:
        """The task's per-step metrics, named by evaluating them once in numpy on zeros."""
        z = lambda n: np.zeros(n, np.float32)   # noqa: E731
        with np.errstate(all="ignore"):
            readings = self._zero_readings()
            info = {**self.task.episode_state(np), "command": z(3), "phase": np.zeros(()),
                    "last_action": z(self.action_size), "previous_action": z(self.action_size)}
            return tuple(self.task.step_metrics(readings, info, np.ones(2, bool), z(2), np))

    # -- step -----------------------------------------------------------------------------
    def score(self, m, action: jax.Array, info: dict):
        """Clock, termination and reward of one control step that ended in measurements `m`
        after `action` (info is the step's input, returned updated). `step` calls it on the
        physics; scripted motions (`tasks.scripted`) call it on measurements of their own."""
        info = dict(info)
        task = self.task
        readings = self._read(m)
        info["phase"] = gait.advance(info["phase"], self.dt, self.schedule.period, jnp)
        info["command"] = task.steer(readings, info, jnp)
        swing = task.swing(info, jnp)
        in_contact = readings.foot_force > self.config.contact_force
        task_ended, task_info = task.task_termination(readings, info, jnp)
        info.update(task_info)
        info.update(task.track(readings, info, jnp))
        fell = task.fell(readings, jnp) | task_ended
        # Just after a shove (`shoves.free_foot_s`) a swinging foot is scored with the
        # indicator `shoves.free_foot_indicator`: 0 neither in swing nor in stance (a catch
        # step is not charged), −1 in stance (it is asked for); the metrics keep the clock's.
        free = self._foot_free(info) & self._swings
        scored = jnp.where(free, self._free_indicator, swing)
        step = Step(task, readings, action, info, scored, in_contact, fell)
        # a term weighted 0 is not computed (0 · x is not 0 to XLA: it stays in the step)
        terms = {name: term.func(*term.inputs(step)) for name, term in self.terms.items()
                 if self._scales.get(name, 0.0) != 0.0}
        reward = R.total(terms, self._scales, self.dt, self.config.reward.clip_at_zero)
        info.update(last_action=action, joint_vel_2=info["joint_vel_1"],
                    joint_vel_1=readings.joint_vel, in_contact=in_contact,
                    contact_steps=jnp.where(in_contact == info["in_contact"],
                                            info["contact_steps"] + 1, 0),
                    air_steps=jnp.where(in_contact, 0, info["air_steps"] + 1))
        return readings, info, swing, in_contact, fell, terms, reward

    def servo_targets(self, info: dict, action: jax.Array) -> jax.Array:
        """`tasks.task.servo_targets` for an action taken from the step's input state (its
        clock and command set the reference), with each joint's scale."""
        return servo_targets(self.default_pose, self.task.action_offset(info, jnp),
                             self.action_scales, action, self.joint_low, self.joint_high, jnp)

    def step(self, state: State, action: jax.Array) -> State:
        info = dict(state.info)
        progress = None
        if self._curriculum_worlds:
            info["world_steps"] = info["world_steps"] + 1
            progress = self.curriculum_progress(info["world_steps"])
            info.update(curriculum=progress, swing_scale=self._swing_scale(progress))
        rng, k_obs, k_shove, k_dir, k_next, k_cmd = jax.random.split(info["rng"], 6)
        action = jnp.clip(action, -1.0, 1.0)
        target = self.servo_targets(info, action)
        ctrl = jnp.asarray(self._home_ctrl).at[self._ctrl_idx].set(target)
        physics = state.pipeline_state
        if self._assist:
            assist_share = self._world_assist_share(info)
            physics, assist_force = self._assist_impulse(physics, info, assist_share)
        if self.config.shoves.enabled:
            physics, info["shove_countdown"], fired = self._maybe_shove(
                physics, info["shove_countdown"], k_shove, k_dir)
            info["shove_age"] = jnp.where(fired, 0, jnp.minimum(info["shove_age"], _LONG_AGO)
                                          + 1).astype(jnp.int32)
        physics = self.physics.step(physics, ctrl, info["params"])
        m = physics.measurements
        readings, info, swing, in_contact, fell, terms, reward = self.score(m, action, info)

        diverged = physics.diverged
        swing_contact = self._swing_contact(info, in_contact)
        terminated = fell | diverged | swing_contact
        rule_ended, rule_metrics = (self.task.training_termination(readings, info, in_contact,
                                                                   jnp)
                                    if self._training else (None, {}))
        if rule_ended is not None:
            terminated = terminated | rule_ended
        info["task_steps"] = info["task_steps"] + 1
        truncated = (info["task_steps"] >= self.config.episode_length) & ~terminated
        done = terminated | truncated
        reward = jnp.where(diverged | ~jnp.isfinite(reward), 0.0, reward)
        if self._assist_adapts:
            info["assist_level"] = self._adapt_assist(info, done)

        info["command_steps"] = info["command_steps"] + 1
        resample = info["command_steps"] >= self.config.command.resample_every
        top = None
        if self._command_adapts:
            info["command_score"] = (info["command_score"]
                                     + terms[self.config.command.curriculum.term])
            top = info["command_max"] = self._adapt_command(info, resample | done)
            info["command_score"] = jnp.where(resample, 0.0, info["command_score"])
        info["command"] = jnp.where(resample, self.task.sample_command(k_cmd, top),
                                    info["command"])
        redrawn = self.task.redraw_with_command(jax.random.fold_in(k_cmd, 1), info)
        info.update({k: jnp.where(resample, v, info[k]) for k, v in redrawn.items()})
        info["command_steps"] = jnp.where(resample, 0, info["command_steps"])
        info.update(rng=rng, truncation=truncated.astype(jnp.float32))
        obs = self._observe(readings, info, k_obs)

        # Start from the metrics the state carries: wrappers (Brax's EvalWrapper) add their own.
        metrics = dict(state.metrics)
        metrics.update({f"reward/{k}": self._scales[k] * terms[k] * self.dt if k in terms
                        else jnp.zeros(()) for k in self._scales})
        metrics.update(terminated=terminated.astype(jnp.float32),
                       reward_clipped=(sum(metrics[f"reward/{k}"] for k in terms) < 0).astype(
                           jnp.float32),
                       diverged=diverged.astype(jnp.float32),
                       **({"curriculum": progress, "swing_scale": info["swing_scale"]}
                          if self._curriculum_worlds else {}),
                       **({"swing_contact_end": swing_contact.astype(jnp.float32)}
                          if self._swing_contact_ends else {}),
                       **({"assist_force": assist_force, "assist_share": assist_share}
                          if self._assist else {}),
                       **({"command_max": top} if self._command_adapts else {}),
                       **({"shoved": fired.astype(jnp.float32)}
                          if self.config.shoves.enabled else {}),
                       **({"unaided": info["unaided"], "unaided_end": info["unaided"] & done}
                          if self._assist_unaided else {}),
                       **rule_metrics,
                       **self.task.step_metrics(
                           readings, {**info, "previous_action": state.info["last_action"]},
                           in_contact, swing, jnp))
        # A diverged world's readings are garbage (not only NaN): its metrics read 0, but for
        # `diverged` itself and `terminated` (its episode ended: eval counts it as a fall).
        metrics = {k: jnp.where(diverged & (k not in ("diverged", "terminated")), 0.0,
                                jnp.nan_to_num(jnp.asarray(v, jnp.float32)))
                   for k, v in metrics.items()}

        fresh = self._episode_info(k_next, progress=progress, command_max=top)
        fresh.pop("truncation")
        info.update({k: jax.tree.map(lambda new, old: jnp.where(done, new, old), v, info[k])
                     for k, v in fresh.items()})
        if self._privileged:
            physics_part = jnp.where(done, info["first_privileged"],
                                     self._privileged_physics(readings))
            info["privileged"] = jnp.concatenate([physics_part, self._privileged_draws(info)])
        return state.replace(pipeline_state=physics, obs=obs, reward=reward,
                             done=done.astype(jnp.float32), metrics=metrics, info=info)

    def _swing_contact(self, info, in_contact):
        """Whether a foot bears weight deep inside a swing that began in this episode
        (training's `swing_contact_ends_episode`; always False without it). `info` is the
        step's, scored: its clock at the step's end, `task_steps` still the steps before it."""
        if not self._swing_contact_ends:
            return jnp.zeros((), bool)
        rule = self.config.swing_contact_ends_episode
        scale = self.task.swing_scale(info, jnp)
        elapsed = (info["task_steps"] + 1) * self.dt
        deep = jnp.stack([self.task.deep_in_swing(info, foot, rule.grace, scale, elapsed, jnp)
                          for foot in gait.FEET])
        return jnp.any(deep & in_contact) & info["swing_rule"] & ~self._foot_free(info)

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
        return physics, countdown, fire
