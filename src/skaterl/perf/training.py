"""End-to-end PPO throughput against the physics alone, with where the time goes.

All measured in one run on one machine, at the preset's `num_envs`, on its backend:

    physics   the backends bench's control step (`skaterl bench`): physics only, the robot
              holding its home pose
    task      the task's jitted step in `lax.scan`: physics + gait, rewards, observation
    collect   PPO's rollout: task + policy sampling actions + auto-reset
    ppo       whole PPO iterations: collect + normaliser + SGD epochs

Reported as env (control) steps/s and the ratio ppo / physics (target ≥ 0.5 for the `cpu`
preset). On the `cpu` backend the time spent inside `mujoco.rollout` is also clocked in every
row, which splits a PPO iteration exactly into physics and everything else, and shows how much
dearer the physics of the policy's own states is than that of the held pose (a robot that
jerks, falls and kicks the board needs more solver iterations than one standing still).
"""

from __future__ import annotations

import json
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np

from skaterl import sim, tasks
from skaterl.perf import backends
from skaterl.train import config as train_config
from skaterl.train import ppo as ppo_lib

REPEATS = 3


class _PhysicsClock:
    """Seconds a backend spent in physics since `reset` (the `cpu` backend clocks its
    `mujoco.rollout` calls; other backends run physics inside XLA and report None)."""

    def __init__(self, backend):
        self._backend = backend
        self._start = self._now()

    def _now(self):
        return getattr(self._backend, "physics_seconds", None)

    def reset(self):
        self._start = self._now()

    def seconds(self):
        now = self._now()
        return None if now is None else now - self._start


def _per_step(seconds, steps):
    return None if seconds is None else seconds / steps


def _best_of(fn, clock, repeats=REPEATS):
    """Fastest of `repeats` timed calls: (wall seconds, physics seconds in that call)."""
    best = (np.inf, None)
    for _ in range(repeats):
        clock.reset()
        start = time.perf_counter()
        jax.block_until_ready(fn())
        elapsed = time.perf_counter() - start
        if elapsed < best[0]:
            best = (elapsed, clock.seconds())
    return best


def run(task="skate", preset="cpu", iterations=3, overrides=(), out=None, log=print) -> dict:
    config = train_config.make_config(task, preset)
    for assignment in overrides:
        train_config.apply_override(config, assignment)
    train_config.validate(config)
    n = config.ppo.num_envs
    layout = ppo_lib.Layout.of(config.ppo, jax.device_count(), jax.local_device_count())
    env = tasks.make(task, config.env, backend=config.backend,
                     **sim.batch_options(config.backend, n // layout.num_devices))
    algo = ppo_lib.PPO(env, config.ppo, layout)
    steps = layout.steps_per_iteration
    rows = {}

    timed_steps = 4 * config.ppo.unroll_length        # long enough to time steadily
    physics = backends.backend_row(config.backend, env.model, n, env.physics.n_substeps,
                                timed_steps, None)
    rows["physics"] = physics.control_steps_per_s
    log(f"physics  {rows['physics']:>10,.0f} env steps/s  ({config.backend}, {n} worlds, "
        "held pose)")
    clock = _PhysicsClock(env.physics)

    vstep = jax.vmap(env.step)
    state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), n))
    zeros = jnp.zeros((n, env.action_size))
    unroll = jax.jit(lambda s: jax.lax.scan(lambda c, _: (vstep(c, zeros), None), s, None,
                                            length=timed_steps)[0])
    state = jax.block_until_ready(unroll(state))
    seconds, inside = _best_of(lambda: unroll(state), clock)
    rows["task"] = n * timed_steps / seconds
    physics_per_step = {"task": _per_step(inside, n * timed_steps)}
    log(f"task     {rows['task']:>10,.0f} env steps/s")

    carry = algo.init(jax.random.PRNGKey(0))
    collect = jax.pmap(lambda c: algo._collect(c.train, c.env_state, c.episodes, c.key)[3],
                       axis_name=ppo_lib.AXIS)
    jax.block_until_ready(collect(carry))
    seconds, inside = _best_of(lambda: collect(carry), clock)
    rows["collect"] = steps / seconds
    physics_per_step["collect"] = _per_step(inside, steps)
    log(f"collect  {rows['collect']:>10,.0f} env steps/s")

    carry, _ = algo.iteration(carry)            # compile
    jax.block_until_ready(carry)
    clock.reset()
    start = time.perf_counter()
    for _ in range(iterations):
        carry, metrics = algo.iteration(carry)
    jax.block_until_ready(metrics)
    rows["ppo"] = iterations * steps / (time.perf_counter() - start)
    physics_per_step["ppo"] = _per_step(clock.seconds(), iterations * steps)
    log(f"ppo      {rows['ppo']:>10,.0f} env steps/s")

    per_step = {k: 1.0 / v for k, v in rows.items()}
    total = per_step["ppo"]
    if physics_per_step["ppo"] is None:
        shares = {"physics": per_step["physics"] / total,
                  "task code": (per_step["task"] - per_step["physics"]) / total,
                  "acting (incl. the physics of the policy's states)":
                      (per_step["collect"] - per_step["task"]) / total,
                  "normaliser + SGD": (per_step["ppo"] - per_step["collect"]) / total}
        inside_ppo = None
    else:
        task_code = per_step["task"] - physics_per_step["task"]
        not_physics_collect = per_step["collect"] - physics_per_step["collect"]
        shares = {"physics at the held-pose rate": per_step["physics"] / total,
                  "physics: the policy's states cost more":
                      (physics_per_step["ppo"] - per_step["physics"]) / total,
                  "task code": task_code / total,
                  "policy + auto-reset": (not_physics_collect - task_code) / total,
                  "normaliser + SGD": (total - physics_per_step["ppo"] - not_physics_collect)
                      / total}
        inside_ppo = 1.0 / physics_per_step["ppo"]
        log(f"physics inside ppo {inside_ppo:>10,.0f} env steps/s  (time in mujoco.rollout)")
    result = {"task": task, "preset": preset, "backend": config.backend, "num_envs": n,
              "steps_per_iteration": steps, "env_steps_per_s": rows,
              "ppo_over_physics": rows["ppo"] / rows["physics"],
              "physics_inside_ppo_steps_per_s": inside_ppo,
              "ppo_over_physics_inside_ppo": (None if inside_ppo is None
                                              else rows["ppo"] / inside_ppo),
              "time_shares": shares,
              "machine": backends._machine()}
    if out is not None:
        path = pathlib.Path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
    return result


def format_result(result: dict) -> str:
    lines = [f"ppo / physics (held pose, the backends bench) = {result['ppo_over_physics']:.2f}"
             "  (target ≥ 0.5)"]
    if result.get("ppo_over_physics_inside_ppo") is not None:
        lines.append("ppo / physics of PPO's own states (time in mujoco.rollout) = "
                     f"{result['ppo_over_physics_inside_ppo']:.2f}")
    lines.append("share of a PPO iteration:")
    lines += [f"  {k:<40} {v:6.1%}" for k, v in result["time_shares"].items()]
    return "\n".join(lines)
