"""How a skate policy falls: for each deterministic eval episode that ends early, the last
`--before` seconds, sampled every 0.1 s: the pelvis and the whole-body CoM beside the deck, the
deck's roll, the left foot against the clock, and the deck foot's knee and hip-roll torques
against their limits.

    python bench/fall_trace.py RUN_OR_POLICY [--speed 0.4] [--episodes 8] [--seed 7]
        [--condition shove=0.5 ...]

Columns: t (s), swing (1: the clock's swing), left (1: the left foot on the ground), lat (m of
the pelvis left of the deck's centre line), com (m of the CoM left of it, across the deck's
heading: `com_beside_deck`), roll (° of the deck, + its right edge down), yaw (rad/s of the
deck's turn, + to the left), deck (m/s of the deck's speed), knee and hip roll (the right leg's
torque, N·m, and its limit); under shoves, "shoved" at the sample where one came within the
0.1 s before it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import rollouts

from skaterl.deploy import policy as policies
from skaterl.tasks import metrics

JOINTS = ("leg_right_4_joint", "leg_right_2_joint")     # the deck foot's knee and hip roll


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speed", type=float, default=0.4)
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--before", type=float, default=0.6, help="s before the fall")
    parser.add_argument("--seed", type=int, default=7)
    rollouts.add_condition_option(parser)
    args = parser.parse_args()
    held = rollouts.conditions(parser, args.condition)
    pol = policies.load(args.source)
    env, rec, _, torque = rollouts.rollout(pol, args.speed, args.episodes, args.seconds,
                                           args.seed, JOINTS, held)
    n = args.episodes
    limit = [rollouts.torque_limit(env.model, j) for j in JOINTS]
    alive, _ = metrics.alive_mask(rec["terminated"])
    dt = env.dt
    every = max(1, int(round(0.1 / dt)))
    print(f"{args.source}: {args.speed:.2f} m/s, {n} episodes of {args.seconds:.0f} s"
          + "".join(f", {k} {v:g}" for k, v in held.items()) + ", "
          f"knee limit {limit[0]:.0f} N·m, hip roll {limit[1]:.0f} N·m")
    for w in range(n):
        up = int(alive[w].sum())
        if up == alive.shape[1]:
            print(f"\nepisode {w}: up all {args.seconds:.0f} s")
            continue
        print(f"\nepisode {w}: fell at {up * dt:.2f} s")
        print(f"{'t':>7} {'swing':>5} {'left':>4} {'lat m':>6} {'com m':>6} {'roll °':>7} "
              f"{'yaw':>6} {'deck':>5} {'knee':>6} {'hip roll':>8}"
              + ("  shove" if "shoved" in rec else ""))
        for i in range(max(0, up - int(round(args.before / dt))), up + 1, every):
            lat = rec["base_y"][w, i] - rec["deck_y"][w, i]
            print(f"{i * dt:7.2f} {int(rec['left_swing'][w, i] > 0):5d} "
                  f"{int(rec['left_foot_contact'][w, i] > 0.5):4d} {lat:+6.2f} "
                  f"{rec['com_beside_deck'][w, i]:+6.2f} "
                  f"{np.degrees(rec['deck_roll'][w, i]):+7.1f} "
                  f"{rec['deck_yaw_rate'][w, i]:+6.2f} {rec['deck_speed'][w, i]:5.2f} "
                  f"{torque[w, i, 0]:+6.0f} "
                  f"{torque[w, i, 1]:+8.0f}" + shove(rec, w, i, every))


def shove(rec, w: int, i: int, every: int) -> str:
    """"  shoved" where world `w` was shoved in the `every` steps up to step `i`."""
    if "shoved" not in rec:
        return ""
    return "  shoved" if np.any(rec["shoved"][w, max(0, i - every + 1):i + 1] > 0.5) else ""

if __name__ == "__main__":
    main()
