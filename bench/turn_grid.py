"""How a skate policy follows a joystick's turn: `skaterl eval --turn RATE` over a grid of turn
rates and speeds, one table: survival, the deck's yaw rate against the joystick's (at each step
and over the last gait cycle, as the speed's cycle error), the turn's radius (deck speed over
yaw rate), the deck's lean and speed.

    python bench/turn_grid.py POLICY [--speeds 0.6 0.8 1.0] [--turns -0.5 -0.25 0.25 0.5]
        [--episodes 16] [--seconds 20] [--seed 0]

Issue 15 asks for a yaw-rate error under 0.1 rad/s over ±0.5 rad/s at 0.6–1.0 m/s. Each ride
holds its turn from the start (the heading target turning with it, the rate fed forward into the
yaw-rate command, as `eval --turn`); the error and the rates are means after the first cycle.
"law's lean" is the deck lean the trucks' law (`SkateboardSpec.lean_for_turn`) gives the
measured turn at the measured speed, against the deck's measured roll: their ratio is what
`reward.turn_lean_factor` corrects.
A turn past the policy's `heading.max_yaw_rate` is refused by name, as `eval --turn` does; a
policy with `heading.min_turn_radius` is commanded no more than speed / radius, so a row
below that radius shows the bound, not the joystick (its commanded rate is printed).
"""

from __future__ import annotations

import argparse

import numpy as np

from skaterl.deploy import policy as policies
from skaterl.eval import evaluate
from skaterl.specs import skateboard as board


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", help="run folder or policy folder")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.6, 0.8, 1.0])
    parser.add_argument("--turns", type=float, nargs="+", default=[-0.5, -0.25, 0.25, 0.5],
                        help="rad/s, + left")
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    policy = policies.load(args.policy)
    heading = policy.meta["env_config"].get("heading")
    if heading is None:
        parser.error(f"{args.policy}: a {policy.meta['task']} policy takes no turn command")
    radius = heading.get("min_turn_radius", 0.0)
    print(f"{policy.meta.get('source', args.policy)}: max_yaw_rate {heading['max_yaw_rate']} "
          f"rad/s, min_turn_radius {radius} m; {args.episodes} rides of {args.seconds:g} s")
    print("| turn rad/s | speed m/s | commanded rad/s | survival | deck yaw rate rad/s "
          "| yaw-rate error rad/s | over a cycle rad/s | radius m | deck roll ° | law's lean ° "
          "| deck m/s |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for turn in args.turns:
        try:
            result = evaluate.evaluate(policy, speeds=args.speeds, episodes=args.episodes,
                                       seconds=args.seconds, conditions={"turn": turn},
                                       seed=args.seed)
        except ValueError as error:
            raise SystemExit(f"turn {turn:g}: {error}") from None
        for speed, row in result["rows"].items():
            rate = row["deck_yaw_rate_radps"]
            bound = abs(turn) if radius <= 0 else min(abs(turn), float(speed) / radius)
            law = np.degrees(abs(float(board.DEFAULT.lean_for_turn(
                rate, row["mean_deck_speed_mps"], np))))
            print(f"| {turn:+.2f} | {speed} | {np.sign(turn) * bound:+.2f} "
                  f"| {row['survival_rate']:.2f} | {rate:+.3f} "
                  f"| {row['yaw_rate_error_radps']:.3f} "
                  f"| {row['cycle_yaw_rate_error_radps']:.3f} "
                  f"| {row['mean_deck_speed_mps'] / max(abs(rate), 1e-6):.2f} "
                  f"| {row['deck_roll_deg']:.1f} | {law:.1f} | {row['mean_deck_speed_mps']:.2f} |")


if __name__ == "__main__":
    main()
