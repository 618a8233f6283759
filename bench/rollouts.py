"""A skate policy's deterministic eval rollout with what the benchmarks here read besides the
metrics: every world's actions and its leg torques (nominal physics, one commanded speed)."""

from __future__ import annotations

from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from skaterl import EVAL_CONDITIONS
from skaterl.eval import evaluate


def add_condition_option(parser) -> None:
    """`--condition NAME=VALUE …`: eval conditions held, as `skaterl eval`'s options."""
    parser.add_argument("--condition", nargs="+", default=[], metavar="NAME=VALUE",
                        help="eval conditions held, as skaterl eval's options: "
                             + ", ".join(EVAL_CONDITIONS))


def add_sweep_options(parser) -> None:
    """What the checkpoint sweeps share: run folders, speeds, episodes, seconds, seed, and
    `--average-from`."""
    parser.add_argument("runs", type=Path, nargs="+", help="run folders")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.2, 0.4, 0.6, 0.8, 1.0])
    parser.add_argument("--episodes", type=int, default=16, help="per speed")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--average-from", type=int, nargs="+", default=None, metavar="ITER",
                        help="instead of each checkpoint, the mean of each run's checkpoints "
                             "from ITER on (one row per ITER; ckpt.read_average_policy)")


def sweep_candidates(parser, run: Path, average_from) -> list[tuple[str, tuple]]:
    """(label, `ckpt.read_policy`'s tuple) for each checkpoint of `run`, or for the mean of its
    checkpoints from each ITER of `average_from`; an ITER with none kept is refused."""
    from skaterl.train import checkpoint as ckpt
    if average_from is None:
        return [(str(int(p.name)), ckpt.read_policy(p))
                for p in ckpt.complete(run / "checkpoints")]
    candidates = []
    for start in average_from:
        kept = ckpt.complete(run / "checkpoints", start)
        if not kept:
            parser.error(f"--average-from {start}: {run} keeps no checkpoint from iteration "
                         f"{start} on")
        candidates.append((f"mean of {len(kept)}, {int(kept[0].name)}…{int(kept[-1].name)}",
                           ckpt.read_average_policy(kept)))
    return candidates


def conditions(parser, pairs) -> dict:
    """`NAME=VALUE` pairs as eval's conditions; an unknown name or a bad value is refused."""
    held = {}
    for pair in pairs:
        name, _, value = pair.partition("=")
        if name not in EVAL_CONDITIONS:
            parser.error(f"--condition {pair!r}: unknown condition {name!r}; choose from "
                         + ", ".join(EVAL_CONDITIONS))
        try:
            held[name] = float(value)
        except ValueError:
            parser.error(f"--condition {pair!r}: the value must be a number")
    return held


def torque_limit(model, joint: str) -> float:
    return float(model.actuator_forcerange[model.actuator(joint.removesuffix("_joint")).id, 1])


def rollout(pol, speed: float, episodes: int, seconds: float, seed: int, joints,
            held=None):
    """(env, records (worlds, steps) per metric, actions (worlds, steps, 12), torques
    (worlds, steps, len(joints)) N·m) of `episodes` worlds from `seed`, under eval's
    conditions `held` (nominal physics without)."""
    held = held or {}
    config = evaluate.eval_config(pol, seconds, held)
    env = evaluate.make_env(pol.meta["task"], config, held, episodes, "cpu")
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
