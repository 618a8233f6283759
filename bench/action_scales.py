"""Each leg joint's action scale against its servo: the radians one unit of action moves the
target, and the torque that step asks of the stiff position servo as a share of the joint's
torque limit (kp · scale / effort). With one scale for all joints a unit of action is a
different torque on each: at 0.2 rad, 4.3× the knee's limit and 11.8× the hip yaw's.

`--rule effort_over_kp --gain C` prints the `action_scale_factor` overrides that give each joint
C · effort / kp rad (C = 1, pal_mjlab's effort / kp, makes a unit of action one torque limit on
every joint), for `skaterl train --set ...`.

    python bench/action_scales.py [--set action_scale_factor.right=...] [--std 0.2]
        [--rule effort_over_kp --gain 1.0]
"""

from __future__ import annotations

import argparse

import numpy as np

from skaterl.specs import reemc
from skaterl.tasks import config as task_config
from skaterl.train import config as train_config

NAMES = ("hip yaw", "hip roll", "hip pitch", "knee", "ankle pitch", "ankle roll")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--set", dest="overrides", action="append", default=[],
                        metavar="KEY=VALUE", help="an override, as skaterl train --set takes")
    parser.add_argument("--std", type=float, default=1.0,
                        help="units of action to express as torque (e.g. the actor's spread)")
    parser.add_argument("--rule", choices=("effort_over_kp",), default=None)
    parser.add_argument("--gain", type=float, default=1.0, help="C of the rule, rad·kp/effort")
    args = parser.parse_args()
    run = train_config.make_config("skate")
    for assignment in args.overrides:
        train_config.apply_override(run, assignment)
    config = run.env
    task_config.validate(config, tuple(config.reward.scales))
    scales = task_config.action_scales(config)
    kp = reemc.LEG_SERVO.kp
    effort = np.array([reemc.JOINTS[n].effort for n in reemc.LEG_JOINT_NAMES])
    print(f"action_scale {config.action_scale} rad, kp {kp:.0f} N·m/rad; "
          f"{args.std} unit(s) of action as a share of the torque limit")
    print(f"{'joint':>18} {'effort N·m':>10} {'effort/kp rad':>13} {'scale rad':>9} {'share':>6}")
    for i, name in enumerate(reemc.LEG_JOINT_NAMES):
        share = kp * scales[i] * args.std / effort[i]
        side = "left" if "left" in name else "right"
        print(f"{side + ' ' + NAMES[i % 6]:>18} {effort[i]:10.1f} {effort[i] / kp:13.4f} "
              f"{scales[i]:9.3f} {share:6.2f}")
    if args.rule == "effort_over_kp":
        factors = args.gain * effort / kp / config.action_scale
        for side, f in (("left", factors[:6]), ("right", factors[6:])):
            print(f"--set env.action_scale_factor.{side}=[{','.join(f'{x:.3g}' for x in f)}]")


if __name__ == "__main__":
    main()
