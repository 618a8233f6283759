"""Learning check: does a run learn? `python bench/learning_check.py RUN [--out DIR]`.

Reads RUN/metrics.jsonl, prints the first and last tenth of training side by side (episode
length and reward, deck-speed error, right foot on deck, evaluation), and writes the training
curves as PNG plus the numbers as JSON. The run in the README comes from
`skaterl train --task skate --preset cpu --name skate-cpu --set ppo.num_timesteps=8000000`.
"""

import argparse
import json
from pathlib import Path

import numpy as np

import skaterl  # noqa: F401
from skaterl.eval import plots

KEYS = ("episode_length", "episode_reward", "deck_speed_error", "right_foot_on_deck")


def summarise(run: Path) -> dict:
    lines = [json.loads(x) for x in (run / "metrics.jsonl").read_text().splitlines() if x]
    train = [r for r in lines if "train/episode_reward" in r and r["train/episodes"] > 0]
    evals = [r for r in lines if "eval/episode_reward" in r]
    tenth = max(1, len(train) // 10)
    part = lambda rows, key: float(np.mean([r[key] for r in rows]))   # noqa: E731
    out = {"run": str(run), "iterations": len(train), "env_steps": train[-1]["env_steps"],
           "wall_s": train[-1]["wall_s"], "steps_per_s": train[-1]["steps_per_s"]}
    for key in KEYS:
        out[f"first_tenth/{key}"] = part(train[:tenth], f"train/{key}")
        out[f"last_tenth/{key}"] = part(train[-tenth:], f"train/{key}")
    out["eval"] = [{"env_steps": r["env_steps"], **{k: r[f"eval/{k}"] for k in KEYS}}
                   for r in evals]
    return out


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("run", type=Path)
    parser.add_argument("--out", type=Path, default=Path("bench/learning_check"))
    args = parser.parse_args()
    summary = summarise(args.run)
    args.out.mkdir(parents=True, exist_ok=True)
    name = args.run.name
    plots.training_curves(args.run / "metrics.jsonl", args.out / f"{name}.png", KEYS[2:])
    (args.out / f"{name}.json").write_text(json.dumps(summary, indent=1))
    print(f"{summary['iterations']} iterations, {summary['env_steps']:,} env steps in "
          f"{summary['wall_s'] / 60:.0f} min ({summary['steps_per_s']:,.0f} steps/s)")
    print(f"{'':>20} {'first tenth':>12} {'last tenth':>12}")
    for key in KEYS:
        print(f"{key:>20} {summary[f'first_tenth/{key}']:>12.3f} "
              f"{summary[f'last_tenth/{key}']:>12.3f}")
    for e in summary["eval"]:
        print(f"eval at {e['env_steps']:>10,}: " + "  ".join(f"{k} {e[k]:.3f}" for k in KEYS))
    print(f"wrote {args.out / name}.png and .json")
