"""A skate policy at the edges of its training's randomisation and a little past them: one
`skaterl eval` per condition, each held at a bound of the range the policy was trained on (read
from its own config) and a little beyond it, then a table of survival and deck speed per
commanded speed, and all the rows as JSON.

    python bench/edges.py [POLICY] [--episodes 64] [--speeds 0.2 0.4 ...] [--past 0.15 0.25]
        [--only friction rolling ...] [--out edges.json]

"A little past" is a share of the range's width beyond each bound (`--past`: below the low
bound, above the high one; rounded to 0.1): for friction μ 0.5–1.2 that is 0.4 and 1.4, for
board mass 0.8–1.2× it is 0.7 and 1.3×. A grip below its range is ridden with the ground at
its low bound, the only way a grip below the soles' μ tells (MuJoCo takes a contact's larger
μ, and `friction` sets the soles'). Shoves ride at 0.3 and 0.5 m/s and at the top of
training's draw.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from skaterl.deploy import policy as policies
from skaterl.eval import evaluate

# condition → where its training range sits in the policy's env config
RANGES = {"friction": ("friction", "ground"), "grip": ("friction", "grip_tape"),
          "rolling": ("friction", "wheel_rolling_scale"), "board_mass": ("board_mass", "scale"),
          "truck_stiffness": ("truck_stiffness", "scale")}


def edge_conditions(env_config: dict, past: tuple[float, float],
                    only: list[str] | None = None) -> list[dict]:
    """The conditions to ride: each range's bounds, then a little past them, then the shoves."""
    dr = env_config["domain_randomization"]
    out = []
    for name, (group, key) in RANGES.items():
        if only and name not in only:
            continue
        if not dr[group]["enabled"]:
            continue
        lo, hi = (float(x) for x in dr[group][key])
        width = hi - lo
        beyond = (round(max(lo - past[0] * width, 0.0) + 1e-9, 1), round(hi + past[1] * width, 1))
        for value in (lo, hi) + beyond:
            row = {name: value}
            if name == "grip" and value < lo:
                row["friction"] = float(dr["friction"]["ground"][0])
            out.append(row)
    shoves = env_config.get("shoves", {})
    if shoves.get("enabled") and (not only or "shove" in only):
        top = float(shoves["speed"][1])
        for value in sorted({0.3, 0.5, top}):
            out.append({"shove": value})
    return out


def label(conditions: dict) -> str:
    return " ".join(f"--{k.replace('_', '-')} {v:g}" for k, v in conditions.items())


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("policy", nargs="?", type=Path, default=None,
                        help="run folder or policy folder (default: the shipped policy)")
    parser.add_argument("--speeds", type=float, nargs="+", default=[0.2, 0.4, 0.6, 0.8, 1.0])
    parser.add_argument("--episodes", type=int, default=64, help="per speed")
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--past", type=float, nargs=2, default=(0.15, 0.25),
                        metavar=("BELOW", "ABOVE"),
                        help="shares of each range's width ridden beyond its bounds")
    parser.add_argument("--only", nargs="+", default=None,
                        choices=sorted(RANGES) + ["shove"], help="these conditions alone")
    parser.add_argument("--out", type=Path, default=None, help="JSON of every row")
    args = parser.parse_args()
    try:
        pol = policies.load(args.policy)
    except policies.PolicyError as e:
        parser.error(str(e))
    if pol.meta["task"] != "skate":
        parser.error(f"{args.policy}: a {pol.meta['task']} policy; the edges are the skate "
                     "task's")
    results = []
    print(f"{'condition':30s}" + "".join(f"{s:>14.1f} m/s" for s in args.speeds))
    for conditions in edge_conditions(pol.meta["env_config"], tuple(args.past), args.only):
        rows = evaluate.evaluate(pol, args.speeds, args.episodes, args.seconds, conditions,
                                 seed=args.seed)["rows"]
        cells = [f"{rows[f'{s:.2f}']['survival_rate']:.2f}/"
                 f"{rows[f'{s:.2f}']['mean_deck_speed_mps']:.2f}" for s in args.speeds]
        print(f"{label(conditions):30s}" + "".join(f"{c:>18s}" for c in cells), flush=True)
        results.append({"conditions": conditions, "rows": rows})
    worst = min(r["rows"][f"{s:.2f}"]["survival_rate"] for r in results for s in args.speeds
                if "shove" not in r["conditions"])
    print(f"lowest survival but under shoves: {worst:.2f} (survival/deck m/s, "
          f"{args.episodes} rides of {args.seconds:g} s a cell)")
    if args.out:
        args.out.write_text(json.dumps({"policy": str(args.policy or "shipped"),
                                        "provenance": pol.meta.get("provenance", {}),
                                        "episodes_per_speed": args.episodes,
                                        "results": results}, indent=1, default=float))
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
