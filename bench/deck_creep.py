"""How far the deck foot creeps across the grip tape in plain MuJoCo (deploy-sim's runner), and
the rides that last, with MuJoCo's solver as the task sets it and with more of it: more Newton
iterations to convergence, and the noslip post-processor (`env.noslip_iterations`).

    python bench/deck_creep.py POLICY [--speed 0.2] [--episodes 6] [--sim-dt 0.001]
        [--seconds 20]

POLICY is a run folder or a policy folder. Each ride starts as deploy-sim's do (seeded joint
noise and start phase); the sideways offset is the right sole's centre in the deck's frame at
the ride's end (cm, + to the left), the place the task's `right_foot_placement` holds it near.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from skaterl.deploy import policy as policies
from skaterl.deploy import sim2sim
from skaterl.tasks import frames

SOLVERS = (("as the task sets it", {}),
           ("Newton to convergence (50 iterations, tolerance 1e-10)",
            {"iterations": 50, "tolerance": 1e-10}),
           ("noslip, 10 iterations", {"noslip_iterations": 10}))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="run folder or policy folder")
    parser.add_argument("--speed", type=float, default=0.2)
    parser.add_argument("--episodes", type=int, default=6)
    parser.add_argument("--sim-dt", type=float, default=0.001)
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()
    pol = policies.load(args.source)
    steps = int(round(args.seconds / pol.meta["ctrl_dt"]))
    print(f"{args.source}, {args.speed} m/s, {args.sim_dt * 1000:g} ms physics, "
          f"{args.episodes} rides of {args.seconds:g} s")
    print("| solver | rides up | deck foot sideways at the end, cm |")
    print("|---|---|---|")
    for label, options in SOLVERS:
        up, side = [], []
        for seed in range(args.episodes):
            runner = sim2sim.Runner(pol, sim_dt=args.sim_dt, command=(args.speed, 0.0, 0.0),
                                    seed=seed)
            for key, value in options.items():
                setattr(runner.model.opt, key, value)
            trace = runner.run(args.seconds)
            up.append(len(trace["done"]) == steps and not trace["done"][-1])
            r = runner.readings()
            sole = frames.in_deck_frame(r.sole_pos[1], r.task["deck_pos"], r.task["deck_quat"],
                                        np)
            side.append(100 * float(sole[1]))
        print(f"| {label} | {sum(up)} of {len(up)} | "
              f"{' / '.join(f'{y:+.1f}' for y in side)} |", flush=True)


if __name__ == "__main__":
    main()
