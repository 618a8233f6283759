"""What each reward term pays a skate policy per second with its left foot down and with it up,
in the commanded stance and in the commanded swing, and what the board does meanwhile (its
acceleration, the share of the soles' load on the deck foot); eval episodes of a run's latest
checkpoint or a policy folder, nominal physics unless `--stiff-trucks`, after the first cycle.

    python bench/swing_terms.py [RUN_OR_POLICY] [--speeds 0.4 0.8] [--episodes 16]

If a touchdown in the swing paid more than staying up there, the policy would be gaming the
reward and the task would have a bug; if it pays less, a rider that still touches down is
buying something the per-step reward does not show (staying up later). Steps inside the clock's
smooth edges (|indicator| < 0.5) are left out. Terms whose rates differ by less than 0.005/s and
stay under 0.05/s are not printed; the sum is over all of them, before the clip at 0.
"""

from __future__ import annotations

import argparse

import numpy as np

from skaterl.deploy import policy
from skaterl.eval import evaluate
from skaterl.tasks import metrics


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", nargs="?", default=None,
                        help="run or policy folder (default: the shipped skate policy)")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.4, 0.8])
    parser.add_argument("--episodes", type=int, default=16, help="per speed")
    parser.add_argument("--seconds", type=float, default=12.0)
    parser.add_argument("--stiff-trucks", type=float, default=None,
                        help="× the trucks' stiffness and damping (skaterl eval --stiff-trucks)")
    args = parser.parse_args()
    conditions = {} if args.stiff_trucks is None else {"stiff_trucks": args.stiff_trucks}
    env, _, records, _, _ = evaluate.run_batch(policy.load(args.source), args.speeds,
                                               args.episodes, args.seconds, conditions)
    alive, _ = metrics.alive_mask(records["terminated"])
    counted = metrics.after_first_cycle(alive, env.dt, env.task.schedule.period) > 0
    clock, down = records["left_swing"], records["left_foot_contact"] > 0.5
    # the deck's acceleration over each step (m/s²); a world's first step has none
    accel = np.diff(records["deck_speed"], axis=1, prepend=np.nan) / env.dt
    counted[:, 0] = False
    terms = sorted(k for k in records if k.startswith("reward/"))
    for phase, in_phase in (("stance", clock < -0.5), ("swing", clock > 0.5)):
        masks = {"down": counted & in_phase & down, "up": counted & in_phase & ~down}
        print(f"\n{phase}: left foot down {masks['down'].sum()} steps, up {masks['up'].sum()}")
        print("| term | down, per s | up, per s | down − up |\n|---|---|---|---|")
        rate = {side: {k: (float(records[k][m].mean()) / env.dt if m.any() else np.nan)
                       for k in terms} for side, m in masks.items()}
        for k in terms:
            d, u = rate["down"][k], rate["up"][k]
            if abs(d - u) > 0.005 or max(abs(d), abs(u)) > 0.05:
                print(f"| {k.removeprefix('reward/')} | {d:+.3f} | {u:+.3f} | {d - u:+.3f} |")
        d, u = sum(rate["down"].values()), sum(rate["up"].values())
        print(f"| **sum** | {d:+.3f} | {u:+.3f} | {d - u:+.3f} |")
        for label, x in (("deck acceleration, m/s²", accel),
                         ("load on the deck foot", records["deck_foot_load"])):
            d, u = (float(x[m].mean()) if m.any() else np.nan for m in masks.values())
            print(f"| *{label}* | {d:+.3f} | {u:+.3f} | {d - u:+.3f} |")


if __name__ == "__main__":
    main()
