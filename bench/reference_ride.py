"""The push reference ridden alone: the skate task's servos on the reference's joint angles with a
zero action, no policy. How long it stays up per commanded speed (nominal physics, or the
trucks of the curriculum's stiff start), and how far the whole-body CoM stands beside the deck
foot's sole mid-swing, in the reference's own kinematic pose.

A reference a policy acts around should carry as much of the balance as it can: the residual
then learns a correction, not the whole balance. On one leg the rider is an inverted pendulum
on the board's roll spring (docs/reward_audit.md, "One foot on the board"), so no open-loop
motion rides for long on nominal trucks; on stiff ones a balanced reference should.

    python bench/reference_ride.py [--set env.gait.weight_shift=0.11 ...] [--stiff-trucks 20]
        [--speeds 0.2 0.4 ...] [--episodes 4] [--seconds 10]
"""

from __future__ import annotations

import argparse

import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from skaterl import tasks
from skaterl.eval import evaluate
from skaterl.specs import reemc
from skaterl.tasks import config as task_config
from skaterl.tasks import metrics
from skaterl.train import config as train_config


def ride_config(overrides, seconds: float):
    """The skate defaults with `overrides` (`env.…=value`, as `skaterl train --set` takes
    them), in the eval's settings: no randomisation, the start heading held, no training rule."""
    config = train_config.make_config("skate")
    for assignment in overrides:
        train_config.apply_override(config, assignment)
    env = task_config.disable_randomness(config.env)
    env.episode_length = int(round(seconds / env.ctrl_dt))
    env.command.resample_every = env.episode_length + 1
    env.reset.random_phase = False
    env.swing_contact_ends_episode.enabled = False
    env.heading.target_offset = (0.0, 0.0)
    return env


def com_beside_sole(config, speed: float) -> float:
    """m the whole-body CoM stands left of the deck foot's sole centre mid-swing, in the push's
    kinematic pose (`tasks.scripted`'s replay: the pelvis shifted, risen and rolled, both soles
    flat)."""
    from skaterl.tasks import scripted
    env = tasks.make("skate", config)
    replay = scripted.Replay(env)
    g = config.gait
    q, _ = replay.qpos("push", g.double_support + g.single_support / 2, speed)
    data = mujoco.MjData(replay.model)
    data.qpos[:] = q
    mujoco.mj_forward(replay.model, data)
    robot = replay.model.body(reemc.BASE_LINK.name).id
    sole = data.site_xpos[replay.model.site(reemc.SOLE_SITES["right"]).id]
    return float(data.subtree_com[robot][1] - sole[1])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="an override, as skaterl train --set takes")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.2, 0.4, 0.6, 0.8, 1.0])
    parser.add_argument("--episodes", type=int, default=4, help="per speed (start phases)")
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--stiff-trucks", type=float, default=None,
                        help="× the trucks' stiffness and damping (skaterl eval --stiff-trucks)")
    args = parser.parse_args()
    config = ride_config(args.overrides, args.seconds)
    if config.reference != "push":
        raise SystemExit(f"env.reference = {config.reference!r}: nothing to ride; "
                         "this bench rides the push reference")
    conditions = {} if args.stiff_trucks is None else {"stiff_trucks": args.stiff_trucks}
    if conditions:
        config = evaluate.with_conditions(config, conditions)
    speeds = np.asarray(args.speeds, np.float32)
    n = len(speeds) * args.episodes
    env = evaluate.make_env("skate", config, conditions, n)
    command = jnp.zeros((n, 3)).at[:, 0].set(jnp.repeat(jnp.asarray(speeds), args.episodes))
    phases = jnp.tile(jnp.arange(args.episodes) / args.episodes, len(speeds))

    @jax.jit
    def rollout(key):
        state = jax.vmap(env.reset)(jax.random.split(key, n), command)
        state = state.replace(info={**state.info, "phase": phases})   # starts spread over a cycle
        zero = jnp.zeros((n, env.action_size))

        def step(state, _):
            state = jax.vmap(env.step)(state, zero)
            return state, state.metrics

        return jax.lax.scan(step, state, None, length=config.episode_length)[1]

    records = {k: np.asarray(v).T for k, v in jax.device_get(
        rollout(jax.random.PRNGKey(0))).items()}
    alive, terminated = metrics.alive_mask(records["terminated"])
    g = config.gait
    print(f"push reference, zero action: weight_shift {g.weight_shift} m, swing_rise "
          f"{g.swing_rise} m, swing_roll {g.swing_roll} rad, window {g.push_window}, trucks "
          f"×{args.stiff_trucks or 1}, {args.seconds:g} s, starts over the cycle's phases")
    print("| m/s | survival | s up (each start) | CoM beside the deck sole mid-swing, m |")
    print("|---|---|---|---|")
    for i, speed in enumerate(speeds):
        sl = slice(i * args.episodes, (i + 1) * args.episodes)
        up = alive[sl].sum(axis=1) * env.dt
        print(f"| {speed:.1f} | {1 - terminated[sl].mean():.2f} | "
              + " ".join(f"{s:.1f}" for s in up)
              + f" | {com_beside_sole(config, float(speed)):+.3f} |", flush=True)


if __name__ == "__main__":
    main()
