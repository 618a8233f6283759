"""Prints what the left foot does against the gait clock, one character per control step, for a
few eval episodes of a run's latest checkpoint or of a policy folder: where a policy lifts its
foot, how long it stays up, when it falls, and where the pelvis goes relative to the deck.

    python bench/gait_trace.py runs/skate-v4 [--speeds 0.3 0.8] [--episodes 2] [--seed 1]

`S` marks the commanded swing, `C` the left foot on the ground, `_` in the air, `|` the fall.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from skaterl.deploy import policy
from skaterl.eval import evaluate
from skaterl.tasks import metrics


def trace(row, width: int) -> str:
    return "".join(row[:width])


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.3, 0.8])
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--seconds", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--width", type=int, default=150, help="steps printed per episode")
    args = parser.parse_args()
    pol = policy.load(args.source)              # a run folder or a policy folder
    env, speeds, rec, _, _ = evaluate.run_batch(pol, args.speeds, args.episodes, args.seconds,
                                                seed=args.seed)
    alive, _ = metrics.alive_mask(rec["terminated"])
    print(f"{args.source}: {env.dt * 1000:.0f} ms per character")
    for w in range(len(speeds) * args.episodes):
        n = int(alive[w].sum())
        contact = rec["left_foot_contact"][w] > 0.5
        swing = rec["left_swing"][w] > 0
        agree = float(np.mean(contact[:n] == ~swing[:n])) if n else 0.0
        lateral = rec["base_y"][w, n - 1] - rec["deck_y"][w, n - 1] if n else 0.0
        print(f"\n{speeds[w // args.episodes]:.2f} m/s, episode {w % args.episodes}: "
              f"{n * env.dt:.1f} s up, clock agreement {agree:.2f}, "
              f"deck {rec['deck_speed'][w, :n].mean():+.2f} m/s, "
              f"pelvis {lateral:+.2f} m left of the deck at the end")
        end = ["|"] if n < len(contact) else []
        print("  swing   " + trace(["S" if s else "." for s in swing[:n]] + end, args.width))
        print("  contact " + trace(["C" if c else "_" for c in contact[:n]] + end, args.width))


if __name__ == "__main__":
    main()
