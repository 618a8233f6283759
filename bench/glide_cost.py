"""What a glide saves: a glide policy ridden as trained (push, then glide once the board is fast
enough) and pushing every cycle (`skaterl eval --push-only`: the same policy, its glide never
entered), side by side per commanded speed: survival, the share of the time both feet stand on
the deck, the glide's commanded share, speed error, and the servos' mechanical work per metre
(the cost of transport a glide lowers).

    python bench/glide_cost.py POLICY [--speeds 0.6 0.8 1.0] [--episodes 16] [--out F.json]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from skaterl.deploy import policy as policies
from skaterl.eval import evaluate

COLUMNS = (("survival_rate", "survival"), ("both_feet_on_deck_share", "both on deck"),
           ("glide_share", "glide cmd"), ("cycle_speed_error_mps", "cycle err m/s"),
           ("mean_deck_speed_mps", "deck m/s"), ("energy_per_metre_J", "J/m"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", type=Path, help="run folder or policy folder with a glide")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.6, 0.8, 1.0])
    parser.add_argument("--episodes", type=int, default=16, help="per speed")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="JSON of both rows")
    args = parser.parse_args()
    try:
        pol = policies.load(args.policy)
        if not pol.meta["env_config"].get("glide", {}).get("enabled", False):
            raise policies.PolicyError(f"{args.policy} has no glide (env.glide.enabled off)")
    except policies.PolicyError as e:
        parser.error(str(e))
    rides = {name: evaluate.evaluate(pol, args.speeds, args.episodes, args.seconds, conditions,
                                     seed=args.seed)["rows"]
             for name, conditions in (("glide", {}), ("push only", {"push_only": True}))}
    print(f"{'m/s':>5s} {'ride':>10s}" + "".join(f"{label:>15s}" for _, label in COLUMNS))
    for speed in args.speeds:
        for name, rows in rides.items():
            row = rows[f"{speed:.2f}"]
            print(f"{speed:>5.2f} {name:>10s}"
                  + "".join(f"{row.get(key, float('nan')):>15.3f}" for key, _ in COLUMNS))
        saved = 1.0 - (rides["glide"][f"{speed:.2f}"]["energy_per_metre_J"]
                       / max(rides["push only"][f"{speed:.2f}"]["energy_per_metre_J"], 1e-9))
        print(f"{'':>5s} {'saved':>10s} {saved:>15.1%} of the work per metre")
    if args.out:
        args.out.write_text(json.dumps({"policy": str(args.policy),
                                        "provenance": pol.meta.get("provenance", {}),
                                        "episodes_per_speed": args.episodes, "rides": rides},
                                       indent=1, default=float))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
