"""How hard a policy drives REEM-C's leg servos: per joint, the share of control steps its
torque sits at the limit, its mean |torque| / limit, and how far its servo target jumps from
one 20 ms step to the next, over a few deterministic eval episodes (nominal physics, while the
rider is up).

The servos are stiff (kp 3000 N·m/rad): a target 0.02 rad off already asks for 60 N·m, more
than the hip yaw's 51 N·m. A residual that jumps by a few hundredths of a radian a step is a
torque that flips between its limits, which a real robot's drives would not take kindly to.

    python bench/servo_saturation.py RUN_OR_POLICY [--speed 0.4] [--episodes 8] [--seconds 10]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import rollouts

from skaterl.deploy import policy as policies
from skaterl.tasks import metrics

AT_LIMIT = 0.97     # of the torque limit counts as saturated


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speed", type=float, default=0.4)
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    pol = policies.load(args.source)
    names = pol.meta["joint_names"]
    env, rec, action, torque = rollouts.rollout(pol, args.speed, args.episodes, args.seconds,
                                                args.seed, names)
    n = args.episodes
    limit = np.array([rollouts.torque_limit(env.model, j) for j in names])
    kp = np.array([env.model.actuator_gainprm[env.model.actuator(
        j.removesuffix("_joint")).id, 0] for j in names])
    action_scale = np.asarray(pol.meta["action_scale"])
    up = metrics.alive_mask(rec["terminated"])[0] > 0     # (worlds, steps) up to the fall
    both = up[:, 1:] & up[:, :-1]
    jump = np.abs(np.diff(action, axis=1))[both] * action_scale   # rad per step
    share = np.abs(torque[up]) / limit
    print(f"{args.source}: {args.speed:.2f} m/s, {n} episodes, {up.mean() * args.seconds:.1f} s "
          f"up on average; action scale {action_scale.min():.3g}–{action_scale.max():.3g} rad, "
          f"servo kp "
          f"{kp.min():.0f}–{kp.max():.0f} N·m/rad")
    print(f"{'joint':>18} {'at limit':>9} {'|τ|/limit':>10} {'target jump rad/step':>21} "
          f"{'= N·m at kp':>12}")
    for j, name in enumerate(names):
        print(f"{name.removesuffix('_joint'):>18} {np.mean(share[:, j] >= AT_LIMIT):9.2f} "
              f"{share[:, j].mean():10.2f} {jump[:, j].mean():21.3f} "
              f"{jump[:, j].mean() * kp[j]:12.0f}")


if __name__ == "__main__":
    main()
