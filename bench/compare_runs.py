"""Evaluation curves of skate runs side by side: `python bench/compare_runs.py OUT.png A B …`,
each A a run folder (its metrics.jsonl) or a learning-check summary JSON (`learning_check.py`).
"""

import argparse
import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

KEYS = (("episode_length", "eval episode length (steps of 20 ms)"),
        ("deck_speed_error", "eval |deck speed − command| (m/s)"),
        ("right_foot_on_deck", "eval right foot on deck (share)"),
        ("left_clock_agreement", "eval left-foot clock agreement"))


def evals(source: Path) -> tuple[str, list[dict]]:
    if source.is_dir():
        rows = [json.loads(x) for x in (source / "metrics.jsonl").read_text().splitlines() if x]
        return source.name, [{"env_steps": r["env_steps"],
                              **{k: r[f"eval/{k}"] for k, _ in KEYS if f"eval/{k}" in r}}
                             for r in rows if "eval/episode_length" in r]
    summary = json.loads(source.read_text())
    return Path(summary["run"]).name, summary["eval"]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("runs", type=Path, nargs="+")
    parser.add_argument("--labels", nargs="+", default=None)
    args = parser.parse_args()
    fig, axes = plt.subplots(1, len(KEYS), figsize=(4.2 * len(KEYS), 3.4))
    for i, source in enumerate(args.runs):
        name, rows = evals(source)
        label = args.labels[i] if args.labels else name
        for ax, (key, title) in zip(axes, KEYS):
            points = [(r["env_steps"] / 1e6, r[key]) for r in rows if key in r]
            if points:
                ax.plot(*zip(*points), marker=".", label=label, color=f"C{i}")
            ax.set_title(title, fontsize=9)
            ax.set_xlabel("env steps (M)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
