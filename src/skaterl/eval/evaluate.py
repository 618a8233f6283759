"""`skaterl eval`: a policy over a grid of commanded speeds, many episodes each, in one batch.

Worlds run the task's jitted step on a physics backend with the policy's deterministic action;
each world keeps its speed for the whole episode (no resampling), starts at rest with its clock
at a phase drawn where it can start from rest (`Task.rest_start_phases`: for skate, the first
0.25 s of the double support) and counts until its first termination. Randomisation, noise
and shoves are off unless a condition turns one on:
`friction` (the ground's μ, and the soles'), `grip` (the grip tape's μ; MuJoCo takes the
larger of a contact's two, so a grip below the soles' does nothing), `rolling`, `board_mass`
and `truck_stiffness` (scales of the wheels' rolling resistance, the board's mass and the
trucks' stiffness, as training's domain randomisation draws them), `stiff_trucks` (a factor on
the trucks' stiffness and damping, as the training curriculum's stiff start), `shove` (m/s,
at the policy's own training interval, `shoves.interval`) and `assist` (a share of the
policy's own training assist, `env.assist`, held: how much of training's hand a policy still
leans on) and `turn` (rad/s, a joystick's turn held for the whole ride, the heading target
turning with it; + left). Writes eval/metrics.json and the plots.
"""

from __future__ import annotations

import json
from pathlib import Path

import jax
import jax.numpy as jnp
import ml_collections
import numpy as np

from skaterl import EVAL_CONDITIONS, EVAL_SPEEDS, sim, tasks
from skaterl.deploy.policy import Policy
from skaterl.tasks import metrics
from skaterl.models import scene
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config


PUSH_ONLY_ENTER = 1e3   # m/s above the command: a glide never entered (condition push_only)


def eval_config(policy: Policy, seconds: float, conditions: dict) -> ml_collections.ConfigDict:
    """`ride_config` of the policy's task, each world's clock started at a phase drawn where a
    robot at rest can start it (`Task.rest_start_phases`)."""
    name = policy.meta["task"]
    config = ride_config(task_config.with_defaults(policy.meta["env_config"],
                                                   tasks.default_config(name)),
                         seconds, conditions)
    config.reset.random_phase = True
    config.reset.phase_range = tasks.task_class(name).rest_start_phases(config)
    return config


def ride_config(config, seconds: float, conditions: dict) -> ml_collections.ConfigDict:
    """A task config in eval's settings: no randomness, one command held for `seconds`, the
    clock from phase 0, no training rule, the start heading held, and the conditions."""
    config = task_config.disable_randomness(config)
    config.episode_length = int(round(seconds / config.ctrl_dt))
    config.command.resample_every = config.episode_length + 1
    config.reset.random_phase = False
    config.swing_contact_ends_episode.enabled = False   # a training rule: the ride shows
    config.command.curriculum.adapt = 0.0               # training's, as is `assist.unaided`
    config.assist.unaided = 0.0
    if "com_off_deck_ends_episode" in config:             # the skate task's training rule
        config.com_off_deck_ends_episode.enabled = False
    if "heading" in config:
        config.heading.target_offset = (0.0, 0.0)    # hold the start heading: drift shows
        # and no joystick turn drawn, as a turning run trains with (`--turn` asks for one)
        config.heading.turn_rate = (0.0, 0.0)
    if "glide" in config:
        config.glide.share = 1.0                     # training's: every ride may glide
    return with_conditions(config, conditions)


def with_conditions(config, conditions: dict) -> ml_collections.ConfigDict:
    """`config` (randomness off) with each eval condition held at its value."""
    unknown = sorted(set(conditions) - set(EVAL_CONDITIONS))
    if unknown:
        raise ValueError(f"unknown eval condition {unknown[0]!r}; choose from "
                         f"{', '.join(EVAL_CONDITIONS)}")
    dr = config.domain_randomization
    if {"friction", "grip", "rolling"} & set(conditions):
        dr.friction.enabled = True
        ground = conditions.get("friction", scene.FLOOR_FRICTION)
        grip = conditions.get("grip", board.DEFAULT.grip_tape_friction)
        rolling = conditions.get("rolling", 1.0)
        dr.friction.ground, dr.friction.grip_tape = (ground, ground), (grip, grip)
        dr.friction.wheel_rolling_scale = (rolling, rolling)
    for name in ("board_mass", "truck_stiffness"):
        if name in conditions:
            dr[name].enabled = True
            dr[name].scale = (conditions[name], conditions[name])
    if "stiff_trucks" in conditions:
        # The curriculum's truck factor, held: progress stays 0 (`run_batch` turns the
        # curriculum on), the swing stays whole.
        config.curriculum.update(truck_stiffness_start=conditions["stiff_trucks"],
                                 swing_start=1.0, env_steps=(1e15, 1e15))
    if "shove" in conditions:
        config.shoves.enabled = True
        config.shoves.speed = (conditions["shove"], conditions["shove"])
    if "turn" in conditions:
        if "heading" not in config:
            raise ValueError(f"turn = {conditions['turn']} rad/s: this policy's task takes no "
                             "joystick turn (a skate policy does)")
        turn, top = conditions["turn"], config.heading.max_yaw_rate
        if abs(turn) > top:
            raise ValueError(f"turn = {turn:g} rad/s: beyond the policy's largest yaw-rate "
                             f"command, heading.max_yaw_rate = {top:g} rad/s")
        config.heading.update(turn_rate=(turn, turn), hold_share=0.0)
    if conditions.get("push_only"):
        if not config.get("glide", {}).get("enabled", False):
            raise ValueError("push_only: this policy has no glide to leave out "
                             "(env.glide.enabled off)")
        # the rule never sends the foot onto the deck: the same policy pushing every cycle,
        # what a glide's cost of transport is measured against
        config.glide.enter = PUSH_ONLY_ENTER
    if "assist" in conditions:
        share, a = conditions["assist"], config.assist
        if not (a.stiffness > 0 or a.damping > 0):
            raise ValueError(f"assist = {share}: the policy trained without an assist "
                             "(env.assist.stiffness and damping 0); nothing to hold")
        # Held at `share` of its whole: `run_batch` turns training's schedules on, whose
        # assist stays whole before env_steps[0]; the curriculum's trucks and swing stay real
        # unless `stiff_trucks` holds them.
        a.update(stiffness=share * a.stiffness, damping=share * a.damping,
                 env_steps=(1e15, 1e15), adapt=0.0)   # `unaided`: off in `ride_config`
        if "stiff_trucks" not in conditions:
            config.curriculum.update(truck_stiffness_start=1.0, swing_start=1.0)
    return config


def make_env(task: str, config, conditions, worlds: int, backend: str = "cpu"):
    """The eval environment of `eval_config(…, conditions)` for `worlds` worlds in a batch;
    `stiff_trucks` and `assist` turn training's schedules on to hold their values."""
    curriculum = ({"curriculum_worlds": 1}
                  if {"stiff_trucks", "assist"} & set(conditions or {}) else {})
    return tasks.make(task, config, backend=backend, **curriculum,
                      **sim.batch_options(backend, worlds))


def run_batch(policy: Policy, speeds, episodes: int, seconds: float, conditions=None,
              backend: str = "cpu", seed: int = 0):
    """Per-step records (worlds, steps) for `episodes` worlds per speed, plus world 0 of each
    speed's actuator torques (steps, 12) for the plots."""
    config = eval_config(policy, seconds, conditions or {})
    speeds = np.asarray(speeds, np.float32)
    n = len(speeds) * episodes
    env = make_env(policy.meta["task"], config, conditions, n, backend)
    if env.observation_size != policy.observation_size:
        raise ValueError(f"policy expects {policy.observation_size} observations, task "
                         f"{env.name} gives {env.observation_size}")
    command = jnp.zeros((n, 3)).at[:, 0].set(jnp.repeat(jnp.asarray(speeds), episodes))
    act = jax.vmap(lambda obs: policy.act(obs, jnp))
    torque_idx = np.array([env.model.sensor(f"{j.removesuffix('_joint')}_force").adr[0]
                           for j in policy.meta["joint_names"]])
    first = np.arange(len(speeds)) * episodes

    @jax.jit
    def rollout(key):
        state = jax.vmap(env.reset)(jax.random.split(key, n), command)

        def step(state, _):
            state = jax.vmap(env.step)(state, act(state.obs))
            sensors = state.pipeline_state.measurements.sensordata[first][:, torque_idx]
            return state, (state.metrics, state.done, sensors)

        _, (records, done, torques) = jax.lax.scan(step, state, None,
                                                   length=config.episode_length)
        return records, done, torques

    records, done, torques = jax.device_get(rollout(jax.random.PRNGKey(seed)))
    records = {k: np.asarray(v).T for k, v in records.items()}        # (worlds, steps)
    return env, speeds, records, np.asarray(done).T, np.asarray(torques).transpose(1, 0, 2)


def evaluate(policy: Policy, speeds=EVAL_SPEEDS, episodes: int = 64,
             seconds: float = 20.0, conditions=None, backend="cpu", seed=0, out=None) -> dict:
    env, speeds, records, done, torques = run_batch(policy, speeds, episodes, seconds,
                                                    conditions, backend, seed)
    del done                                # time-outs end every episode; count falls only
    alive, terminated = metrics.alive_mask(records["terminated"])
    task, dt = env.task, env.dt
    rows = {}
    for i, speed in enumerate(speeds):
        sl = slice(i * episodes, (i + 1) * episodes)
        rows[f"{speed:.2f}"] = task.episode_metrics({k: v[sl] for k, v in records.items()},
                                                    alive[sl], terminated[sl], dt)
    result = {"task": task.name, "episodes_per_speed": episodes, "seconds": seconds,
              "conditions": dict(conditions or {}), "backend": backend,
              "policy": policy.meta.get("source", ""),
              "provenance": policy.meta.get("provenance", {}), "rows": rows}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / "metrics.json").write_text(json.dumps(result, indent=1))
        traces = {k: v[np.arange(len(speeds)) * episodes] for k, v in records.items()}
        from skaterl.eval import plots
        plots.speed_tracking(task, speeds, traces, alive[np.arange(len(speeds)) * episodes], dt,
                             out / "speed_vs_command.png")
        middle = len(speeds) // 2
        plots.gait_diagram(task, {k: v[middle] for k, v in traces.items()}, dt,
                           float(speeds[middle]), out / "gait_diagram.png")
        plots.joint_torques(torques[middle], policy.meta["joint_names"], dt,
                            float(speeds[middle]), out / "joint_torques.png")
    return result


def evaluate_course(policy: Policy, name: str, speed: float = 0.8, radius: float = 2.0,
                    episodes: int = 16, conditions=None, backend="cpu", seed=0,
                    out=None) -> dict:
    """`episodes` rides of a course (`eval.course`) driven by its scripted joystick: each step
    the deck speed and turn rate the schedule gives (the heading target turning with it), its
    clock waiting at the lead-in's end for each world's deck to get there, the start as
    `evaluate`'s (at rest, a rest start phase). Writes course.json and the path plot."""
    from skaterl.eval import course as courses
    drive = courses.make(name, speed, radius, float(policy.meta["ctrl_dt"]))
    courses.check_turns(drive, policy.meta)
    config = eval_config(policy, drive.longest_steps * drive.dt, conditions or {})
    env = make_env(policy.meta["task"], config, conditions, episodes, backend)
    if env.observation_size != policy.observation_size:
        raise ValueError(f"policy expects {policy.observation_size} observations, task "
                         f"{env.name} gives {env.observation_size}")
    act = jax.vmap(lambda obs: policy.act(obs, jnp))
    keep = ("terminated", "deck_x", "deck_y", "heading", "deck_yaw_rate", "deck_roll",
            "deck_speed", "yaw_rate_command", "turn_rate")

    @jax.jit
    def rollout(key):
        start = jnp.zeros((episodes, 3)).at[:, 0].set(drive.speed[0])
        state = jax.vmap(env.reset)(jax.random.split(key, episodes), start)
        at = jnp.zeros((episodes,), jnp.int32)
        origin = jnp.zeros((3, episodes))            # the deck's x, y and heading at step 0

        def step(carry, k):
            state, at, origin = carry
            v, turn = drive.command(at, jnp)
            info = {**state.info, "command": state.info["command"].at[:, 0].set(v),
                    "turn_rate": turn}
            state = jax.vmap(env.step)(state.replace(info=info), act(state.obs))
            m = state.metrics
            here = jnp.stack([m["deck_x"], m["deck_y"], m["heading"]])
            origin = jnp.where(k == 0, here, origin)
            record = {**{field: m[field] for field in keep}, "course_step": at}
            at = drive.next_step(at, origin, m["deck_x"], m["deck_y"], k + 1, jnp)
            return (state, at, origin), record

        return jax.lax.scan(step, (state, at, origin), jnp.arange(drive.longest_steps))[1]

    records = {k: np.asarray(v).T for k, v in jax.device_get(
        rollout(jax.random.PRNGKey(seed))).items()}
    alive, _ = metrics.alive_mask(records["terminated"])
    row, paths = courses.ride_metrics(drive, records, alive)
    result = {"task": env.task.name, "conditions": dict(conditions or {}), "backend": backend,
              "radius_m": radius, "policy": policy.meta.get("source", ""),
              "provenance": policy.meta.get("provenance", {}), **row}
    if out is not None:
        out = Path(out)
        out.mkdir(parents=True, exist_ok=True)
        (out / f"course_{name}.json").write_text(json.dumps(result, indent=1))
        from skaterl.eval import plots
        on_course = records["course_step"] < len(drive.speed)
        plots.course_paths(drive, paths, records, alive * on_course, out / f"course_{name}.png")
    return result
