"""End-to-end PPO throughput against the physics alone, with where the time goes.

All measured in one run on one machine, at the preset's `num_envs`, on its backend:

    physics   the backends bench's control step (`skaterl bench`): physics only
    task      the task's jitted step in `lax.scan`: physics + gait, rewards, observation
    collect   PPO's rollout: task + policy sampling actions + auto-reset; the "acting" share
              also holds the extra physics cost of the policy's actions (flailing, falling
              robots make more contacts than the held pose the physics row times)
    ppo       whole PPO iterations: collect + normaliser + SGD epochs

Reported as env (control) steps/s, the ratio ppo / physics (target ≥ 0.5 for the `cpu`
preset), and the share of a PPO iteration each layer adds.
"""

from __future__ import annotations

import json
import pathlib
import time

import jax
import jax.numpy as jnp
import numpy as np

from skaterl import bench, tasks
from skaterl.train import config as train_config
from skaterl.train import ppo as ppo_lib

REPEATS = 3


def _best_of(fn, repeats=REPEATS):
    best = np.inf
    for _ in range(repeats):
        start = time.perf_counter()
        jax.block_until_ready(fn())
        best = min(best, time.perf_counter() - start)
    return best


def run(task="skate", preset="cpu", iterations=3, overrides=(), out=None, log=print) -> dict:
    config = train_config.make_config(task, preset)
    for assignment in overrides:
        train_config.apply_override(config, assignment)
    train_config.validate(config)
    n = config.ppo.num_envs
    env = tasks.make(task, config.env, backend=config.backend)
    layout = ppo_lib.Layout.of(config.ppo, jax.device_count(), jax.local_device_count())
    algo = ppo_lib.PPO(env, config.ppo, layout)
    steps = layout.steps_per_iteration
    rows = {}

    timed_steps = 4 * config.ppo.unroll_length        # long enough to time steadily
    physics = bench.backend_row(config.backend, env.model, n, env.physics.n_substeps,
                                timed_steps, None)
    rows["physics"] = physics.control_steps_per_s
    log(f"physics  {rows['physics']:>10,.0f} env steps/s  ({config.backend}, {n} worlds)")

    vstep = jax.vmap(env.step)
    state = jax.jit(jax.vmap(env.reset))(jax.random.split(jax.random.PRNGKey(0), n))
    zeros = jnp.zeros((n, env.action_size))
    unroll = jax.jit(lambda s: jax.lax.scan(lambda c, _: (vstep(c, zeros), None), s, None,
                                            length=timed_steps)[0])
    state = jax.block_until_ready(unroll(state))
    rows["task"] = n * timed_steps / _best_of(lambda: unroll(state))
    log(f"task     {rows['task']:>10,.0f} env steps/s")

    carry = algo.init(jax.random.PRNGKey(0))
    collect = jax.pmap(lambda c: algo._collect(c.train, c.env_state, c.episodes, c.key)[3],
                       axis_name=ppo_lib.AXIS)
    jax.block_until_ready(collect(carry))
    rows["collect"] = steps / _best_of(lambda: collect(carry))
    log(f"collect  {rows['collect']:>10,.0f} env steps/s")

    carry, _ = algo.iteration(carry)            # compile
    jax.block_until_ready(carry)
    start = time.perf_counter()
    for _ in range(iterations):
        carry, metrics = algo.iteration(carry)
    jax.block_until_ready(metrics)
    rows["ppo"] = iterations * steps / (time.perf_counter() - start)
    log(f"ppo      {rows['ppo']:>10,.0f} env steps/s")

    per_step = {k: 1.0 / v for k, v in rows.items()}
    total = per_step["ppo"]
    shares = {"physics": per_step["physics"] / total,
              "task code": (per_step["task"] - per_step["physics"]) / total,
              "acting": (per_step["collect"] - per_step["task"]) / total,
              "normaliser + SGD": (per_step["ppo"] - per_step["collect"]) / total}
    result = {"task": task, "preset": preset, "backend": config.backend, "num_envs": n,
              "steps_per_iteration": steps, "env_steps_per_s": rows,
              "ppo_over_physics": rows["ppo"] / rows["physics"], "time_shares": shares,
              "machine": bench._machine()}
    if out is not None:
        path = pathlib.Path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
    return result


def format_result(result: dict) -> str:
    lines = [f"ppo / physics = {result['ppo_over_physics']:.2f}  (target ≥ 0.5)",
             "share of a PPO iteration:"]
    lines += [f"  {k:<18} {v:6.1%}" for k, v in result["time_shares"].items()]
    return "\n".join(lines)
