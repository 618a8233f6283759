"""The push reference ridden alone: the skate task's servos on the reference's joint angles with a
zero action, no policy. How long it stays up per commanded speed (nominal physics, or the
trucks of the curriculum's stiff start), and how far the whole-body CoM stands beside the deck
foot's sole mid-swing, in the reference's own kinematic pose (`one_leg_torques.py`).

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
import numpy as np
import one_leg_torques

from skaterl.eval import evaluate
from skaterl.tasks import metrics
from skaterl.train import config as train_config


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
    run = train_config.make_config("skate")
    for assignment in args.overrides:
        train_config.apply_override(run, assignment)
    if run.env.reference != "push":
        raise SystemExit(f"env.reference = {run.env.reference!r}: nothing to ride; "
                         "this bench rides the push reference")
    conditions = {} if args.stiff_trucks is None else {"stiff_trucks": args.stiff_trucks}
    config = evaluate.ride_config(run.env, args.seconds, conditions)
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
    beside = one_leg_torques.com_beside_sole(one_leg_torques.robot(), g.swing_rise,
                                             g.swing_roll, g.weight_shift)
    print(f"push reference, zero action: weight_shift {g.weight_shift} m, swing_rise "
          f"{g.swing_rise} m, swing_roll {g.swing_roll} rad, window {g.push_window}, trucks "
          f"×{args.stiff_trucks or 1}, {args.seconds:g} s, starts over the cycle's phases; "
          f"mid-swing its pose's CoM stands {beside:+.3f} m beside the deck sole's centre")
    print("| m/s | survival | s up (each start) |")
    print("|---|---|---|")
    for i, speed in enumerate(speeds):
        sl = slice(i * args.episodes, (i + 1) * args.episodes)
        up = alive[sl].sum(axis=1) * env.dt
        print(f"| {speed:.1f} | {1 - terminated[sl].mean():.2f} | "
              + " ".join(f"{s:.1f}" for s in up) + " |", flush=True)


if __name__ == "__main__":
    main()
