"""Where a skate policy gains and loses speed over the push cycle: deck speed, the left foot's
ground contact, the share of the soles' load on the deck foot and the deck's roll averaged over
the gait phase, per commanded speed, from eval episodes of a run's latest checkpoint or of a
policy folder (nominal physics, after the first cycle).

    python bench/cycle_profile.py runs/skate-r2 [--speeds 0.4 0.8] [--episodes 8] [--bins 7]

A clean push shows the deck speeding up while the left foot is down (double support) and
coasting at c_rr·g ≈ 0.08 m/s² while it is in the air (swing); a foot that touches down in the
swing while it moves forward relative to the rider brakes the board.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from skaterl.deploy import policy
from skaterl.eval import evaluate
from skaterl.tasks import metrics


ROWS = {"deck_speed": ("deck m/s", "{:+.2f}"), "speed": ("rider's CoM m/s", "{:+.2f}"),
        "left_foot_contact": ("left foot down", "{:.2f}"),
        "deck_foot_load": ("load on the deck foot", "{:.2f}"),
        "deck_roll": ("deck roll °", "{:+.1f}")}


def profile(records, alive, dt: float, period: float, bins: int, rows) -> dict[str, np.ndarray]:
    """(bins,) means over the alive steps of `rows`, by phase bin, after the first cycle."""
    steps = records["deck_speed"].shape[1]
    phase = ((np.arange(steps) + 1) * dt / period) % 1.0        # eval starts every world at 0
    which = np.minimum((phase * bins).astype(int), bins - 1)
    keep = metrics.after_first_cycle(alive, dt, period)[rows].astype(bool)
    out = {}
    for key in ROWS:
        values = records[key][rows]
        out[key] = np.array([values[:, which == b][keep[:, which == b]].mean()
                             if keep[:, which == b].any() else np.nan for b in range(bins)])
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.2, 0.4, 0.6, 0.8, 1.0])
    parser.add_argument("--episodes", type=int, default=8)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--bins", type=int, default=7, help="phase bins per 1.75 s cycle")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    pol = policy.load(args.source)              # a run folder or a policy folder
    env, speeds, rec, _, _ = evaluate.run_batch(pol, args.speeds, args.episodes, args.seconds,
                                                seed=args.seed)
    alive, _ = metrics.alive_mask(rec["terminated"])
    period = env.task.schedule.period
    edges = np.arange(args.bins + 1) * period / args.bins
    swing_from = env.task.schedule.swing["left"][0]
    print(f"{args.source}: phase bins of {period / args.bins:.2f} s; the left foot's swing "
          f"starts at {swing_from:.2f} s")
    print("| cmd m/s | row | " + " | ".join(f"{a:.2f}–{b:.2f} s" for a, b in
                                          zip(edges[:-1], edges[1:])) + " |")
    print("|---|---|" + "---|" * args.bins)
    for i, speed in enumerate(speeds):
        rows = slice(i * args.episodes, (i + 1) * args.episodes)
        p = profile(rec, alive, env.dt, period, args.bins, rows)
        p["deck_roll"] = np.degrees(p["deck_roll"])
        for key, (label, fmt) in ROWS.items():
            print(f"| {speed:.1f} | {label} | " + " | ".join(fmt.format(v) for v in p[key]) + " |")


if __name__ == "__main__":
    main()
