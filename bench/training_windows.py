"""A run's training metrics averaged over windows of iterations, one row a window (what the
tables of docs/reward_audit.md give for the runs compared there):

    python bench/training_windows.py runs/skate-r36 [--window 25] [--start 3288]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

# "ended" counts every termination, the training rules' endings with the falls; "falls" is it
# less `swing_contact_end` and `com_off_deck_end` (the rules' own columns). "unaided episode" is
# the steps of an episode without the assist (`assist.unaided`): their steps over their endings.
RULES = ("swing_contact_end", "com_off_deck_end")
KEYS = (("episode_length", "episode"), ("terminated", "ended"), ("falls", "falls"),
        ("swing_contact_end", "swing rule"), ("assist_force", "assist N"),
        ("assist_share", "share"), ("unaided_episode", "unaided episode"),
        ("command_max", "top m/s"),
        ("left_clock_agreement", "clock"), ("left_air_per_swing_s", "air s"),
        ("deck_speed", "deck m/s"), ("deck_speed_error", "deck error"),
        ("pelvis_beside_deck", "pelvis beside"), ("com_beside_deck", "CoM beside"),
        ("reward_clipped", "clipped"), ("reward/pelvis_beside_tracking", "pelvis term"),
        ("reward/com_over_deck", "CoM term"))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path)
    parser.add_argument("--window", type=int, default=25, help="iterations a row")
    parser.add_argument("--start", type=int, default=0, help="the first iteration")
    args = parser.parse_args()
    rows = [json.loads(line) for line in (args.run / "metrics.jsonl").read_text().splitlines()
            if line]
    rows = [r for r in rows if r["iteration"] >= args.start and "train/episode_length" in r]
    for r in rows:
        r["train/falls"] = r["train/terminated"] - sum(r.get(f"train/{k}", 0.0) for k in RULES)
        if r.get("train/unaided_end"):
            r["train/unaided_episode"] = r["train/unaided"] / r["train/unaided_end"]
    print("| iterations | " + " | ".join(label for _, label in KEYS) + " | steps/s |")
    print("|---" * (len(KEYS) + 2) + "|")
    for i in range(0, len(rows), args.window):
        chunk = rows[i:i + args.window]
        cells = []
        for key, _ in KEYS:
            values = [r[f"train/{key}"] for r in chunk if r.get(f"train/{key}") is not None]
            cells.append(f"{sum(values) / len(values):.4g}" if values else "")
        rate = [r["steps_per_s"] for r in chunk if r.get("steps_per_s")]
        cells.append(f"{sum(rate) / len(rate):.0f}" if rate else "")
        print(f"| {chunk[0]['iteration']}–{chunk[-1]['iteration']} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
