"""Every checkpoint of one or more runs in plain MuJoCo (deploy-sim's runner: C MuJoCo, numpy,
seeded joint noise and start phases), at one or more physics steps: survival, the share of
rides that ended with the right foot off the deck, deck speed and speed error per commanded
speed.

    python bench/deploy_sweep.py runs/skate-s31 [--speeds 0.2 1.0] [--episodes 16]
        [--sim-dt 0.005 0.002 0.001] [--average-from ITER ...]

Issue 12 asks for a policy that rides the same at 1 kHz and at 2 ms as at training's own step;
a checkpoint that `bench/checkpoint_sweep.py` (the JAX task at training's step) rides well can
still fall at 1 kHz (docs/reward_audit.md, "s28 measured in full"). About 40 s of one core per
16 rides of 20 s at 1 kHz. Skate runs only. Every checkpoint rides with the task config of the
run's newest (as `bench/checkpoint_sweep.py`'s do): for a staged run, its last stage's.
"""

from __future__ import annotations

import argparse
import dataclasses

import rollouts

from skaterl.deploy import policy as policies
from skaterl.deploy import sim2sim


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    rollouts.add_sweep_options(parser)
    parser.add_argument("--sim-dt", type=float, nargs="+", default=[0.001],
                        help="physics steps (s), each dividing the policy's control step")
    args = parser.parse_args()
    if args.episodes < 2:
        parser.error(f"--episodes {args.episodes}: at least 2 (seeded starts)")
    speeds = " / ".join(f"{s:.1f}" for s in args.speeds)
    print(f"| run | iteration | physics step | survival at {speeds} m/s | ended off the deck "
          "| deck m/s | speed error m/s |")
    print("|---|---|---|---|---|---|---|")
    for run in args.runs:
        template = policies.load(run)
        if template.meta["task"] != "skate":
            parser.error(f"{run}: a {template.meta['task']!r} run; deploy_sweep rides skate runs")
        for label, (kernels, biases, obs_mean, obs_std, _) in rollouts.sweep_candidates(
                parser, run, args.average_from):
            pol = dataclasses.replace(template, kernels=kernels, biases=biases,
                                      obs_mean=obs_mean, obs_std=obs_std)
            for sim_dt in args.sim_dt:
                rows = sim2sim.deploy_sim(pol, tuple(args.speeds), args.seconds, sim_dt,
                                          args.episodes, args.seed)["rows"].values()

                def each(key, fmt="{:.2f}", rows=rows):
                    return " / ".join(fmt.format(r[key]) for r in rows)

                print(f"| {run.name} | {label} | {sim_dt * 1000:g} ms | {each('survival_rate')} "
                      f"| {each('ended_off_deck_share')} | {each('mean_deck_speed_mps')} "
                      f"| {each('speed_error_mps', '{:.3f}')} |", flush=True)


if __name__ == "__main__":
    main()
