"""How long a skate policy rides from each start phase of its gait clock: plain MuJoCo
(deploy-sim's `Runner`), seeded joint noise, each seed's episode once at the phase the seed
draws over the whole cycle and once at phase 0.

    python bench/start_phases.py POLICY [--speed 0.4] [--episodes 16] [--seconds 20]
                                        [--sim-dt 0.001]

A start just before the left foot's lift-off (phase 0.43) asks a rider at rest, its weight
between the feet, to lift that foot at once; eval and deploy-sim start rides where a robot at
rest can follow the clock instead (`Task.rest_start_phases`; docs/reward_audit.md, "Where a
ride starts").
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from skaterl.deploy import sim2sim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("source", type=Path, help="policy folder or policy.onnx")
    parser.add_argument("--speed", type=float, default=0.4)
    parser.add_argument("--episodes", type=int, default=16)
    parser.add_argument("--seconds", type=float, default=20.0)
    parser.add_argument("--sim-dt", type=float, default=0.001)
    parser.add_argument("--seed", type=int, default=1000)
    args = parser.parse_args()
    policy = sim2sim.load_any(args.source)
    print(f"{'seed':>6} {'phase':>6} {'s up from it':>13} {'s up from 0':>12}")
    for seed in range(args.seed, args.seed + args.episodes):
        ups = []
        for phase in (None, 0.0):
            runner = sim2sim.Runner(policy, sim_dt=args.sim_dt, command=(args.speed, 0.0, 0.0),
                                    seed=seed)
            rng = np.random.default_rng(seed)        # the seed's own draw, over the cycle
            rng.uniform(size=len(runner.index.qpos))
            drawn = float(rng.uniform())
            runner.info["phase"] = np.float64(drawn if phase is None else phase)
            runner.obs = runner._observe(runner.readings())
            ups.append(len(runner.run(args.seconds)["done"]) * runner.meta["ctrl_dt"])
        print(f"{seed:>6} {drawn:>6.2f} {ups[0]:>13.2f} {ups[1]:>12.2f}", flush=True)


if __name__ == "__main__":
    main()
