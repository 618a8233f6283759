"""A skate policy's deterministic eval rollout with what the benchmarks here read besides the
metrics: every world's actions and its leg torques (nominal physics, one commanded speed)."""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from skaterl.eval import evaluate


def torque_limit(model, joint: str) -> float:
    return float(model.actuator_forcerange[model.actuator(joint.removesuffix("_joint")).id, 1])


def rollout(pol, speed: float, episodes: int, seconds: float, seed: int, joints):
    """(env, records (worlds, steps) per metric, actions (worlds, steps, 12), torques
    (worlds, steps, len(joints)) N·m) of `episodes` worlds from `seed`."""
    config = evaluate.eval_config(pol, seconds, {})
    env = evaluate.make_env(pol.meta["task"], config, {}, episodes, "cpu")
    sensor = np.array([env.model.sensor(f"{j.removesuffix('_joint')}_force").adr[0]
                       for j in joints])
    command = jnp.zeros((episodes, 3)).at[:, 0].set(speed)
    act = jax.vmap(lambda obs: pol.act(obs, jnp))

    @jax.jit
    def run(key):
        state = jax.vmap(env.reset)(jax.random.split(key, episodes), command)

        def step(state, _):
            action = act(state.obs)
            state = jax.vmap(env.step)(state, action)
            torque = state.pipeline_state.measurements.sensordata[:, sensor]
            return state, (state.metrics, action, torque)

        return jax.lax.scan(step, state, None, length=config.episode_length)[1]

    records, action, torque = jax.device_get(run(jax.random.PRNGKey(seed)))
    records = {k: np.asarray(v).T for k, v in records.items()}
    return (env, records, np.asarray(action).transpose(1, 0, 2),
            np.asarray(torque).transpose(1, 0, 2))
