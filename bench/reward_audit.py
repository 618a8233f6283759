"""Scores the scripted skate motions (`skaterl.tasks.scripted`) with the skate task's reward,
today's weights against the walking paper's clock weights, and writes a Markdown table.

    python bench/reward_audit.py [--out docs/reward_audit_table.md]
"""

from __future__ import annotations

import argparse
from pathlib import Path

from skaterl import tasks
from skaterl.tasks import config as task_config
from skaterl.tasks import scripted

# The walking paper's clock weights and the first skate task's clock and tracking settings.
PAPER = {"scales": {"gait_contact_force": 0.02, "gait_swing_speed": 0.2,
                    "left_foot_air_time": 0.0},
         "contact_full_force_share": 0.5, "deck_tracking_sigma": 0.25}
TERMS = ("deck_linvel_tracking", "linvel_tracking", "gait_contact_force", "gait_swing_speed",
         "left_foot_air_time", "gait_phase_change", "joint_velocity_rate", "pose_bias")


def scorer(paper: bool) -> scripted.Scorer:
    config = task_config.disable_randomness(tasks.default_config("skate"))
    if paper:
        config.reward.scales.update(PAPER["scales"])
        config.reward.contact_full_force_share = PAPER["contact_full_force_share"]
        config.reward.deck_tracking_sigma = PAPER["deck_tracking_sigma"]
    return scripted.Scorer(tasks.make("skate", config))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--commands", type=float, nargs="+", default=[0.2, 0.5, 0.9])
    parser.add_argument("--out", default="docs/reward_audit_table.md")
    args = parser.parse_args()
    lines = []
    for label, paper in (("paper clock weights", True), ("skate task today", False)):
        score = scorer(paper)
        for command in args.commands:
            rows = {m: score(m, 0.0 if m == "stand" else command, command)
                    for m in scripted.MOTIONS}
            push = rows["push"]["reward"]
            lines += [f"\n**{label}, command {command} m/s** (per control step; terms are "
                      "scale·term·dt)\n",
                      "| motion | reward | vs push | clipped | " + " | ".join(TERMS) + " |",
                      "|---" * (4 + len(TERMS)) + "|"]
            for motion, r in rows.items():
                terms = " | ".join(f"{r['terms'].get(t, 0.0):+.4f}" for t in TERMS)
                lines.append(f"| {motion} | {r['reward']:.4f} | {r['reward'] / push:.3f} | "
                             f"{r['clipped_share']:.2f} | {terms} |")
            print("\n".join(lines[-len(rows) - 3:]), flush=True)
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text("\n".join(lines).lstrip() + "\n")
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
