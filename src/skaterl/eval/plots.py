"""PNG plots (matplotlib, headless): speed tracking, gait/contact diagram, joint torques,
training curves, a course's paths."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def _pyplot():
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    return plt


def _save(fig, path) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    _pyplot().close(fig)
    return path


def speed_tracking(task, speeds, traces, alive, dt, path) -> Path:
    """The task's forward speed (`task.speed_metric`: the deck's for skate, the CoM's for walk)
    against the command, one episode per speed."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(9, 4))
    key, label = task.speed_metric
    t = np.arange(alive.shape[1]) * dt
    for i, speed in enumerate(speeds):
        live = alive[i] > 0
        line, = ax.plot(t[live], traces[key][i][live], lw=1.2, label=f"{speed:.1f} m/s")
        ax.axhline(speed, color=line.get_color(), ls="--", lw=0.8)
    ax.set(xlabel="time (s)", ylabel=label,
           title="forward speed (solid) vs command (dashed)")
    ax.legend(ncol=len(speeds), fontsize=8, loc="upper left")
    ax.grid(alpha=0.3)
    return _save(fig, path)


def gait_diagram(task, trace, dt, speed, path, seconds=7.0) -> Path:
    """Which foot touches what (`task.contact_rows`, top row first), against the commanded
    phase (shaded: left-foot swing, and a glide's stance on the deck where one runs)."""
    plt = _pyplot()
    n = min(len(trace["left_foot_contact"]), int(round(seconds / dt)))
    t = np.arange(n) * dt
    fig, ax = plt.subplots(figsize=(9, 1.2 + 0.8 * len(task.contact_rows)))
    swing = trace["left_swing"][:n] > 0
    ax.fill_between(t, 0, len(task.contact_rows), where=swing, color="tab:orange", alpha=0.15,
                    step="post", label="left swing commanded")
    if "glide_on" in trace:                 # a glide's stance on the deck (`tasks.glide`)
        ax.fill_between(t, 0, len(task.contact_rows), where=(trace["glide_on"][:n] > 0.5) & ~swing,
                        color="tab:cyan", alpha=0.15, step="post",
                        label="left stance on the deck commanded")
    colors = ("tab:blue", "tab:purple", "tab:green", "tab:red")
    k = len(task.contact_rows)
    for i, (label, key) in enumerate(task.contact_rows):
        y = k - 1 - i                                  # the first row on top
        ax.fill_between(t, y + 0.1, y + 0.9, where=trace[key][:n] > 0.5,
                        color=colors[i % len(colors)], step="post", label=label)
    ax.set(xlim=(0, t[-1] if n else 1), ylim=(0, k), yticks=np.arange(k) + 0.5,
           yticklabels=[label for label, _ in reversed(task.contact_rows)], xlabel="time (s)",
           title=f"contacts against the gait clock at {speed:.1f} m/s")
    ax.legend(fontsize=7, loc="lower center", bbox_to_anchor=(0.5, 1.12), ncol=4, frameon=False)
    return _save(fig, path)


def joint_torques(torques, joint_names, dt, speed, path) -> Path:
    plt = _pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(9, 5), sharex=True)
    t = np.arange(torques.shape[0]) * dt
    for i, name in enumerate(joint_names):
        side = 0 if "left" in name else 1
        axes[side].plot(t, torques[:, i], lw=0.9, label=name.removesuffix("_joint"))
    for ax, side in zip(axes, ("left", "right")):
        ax.set(ylabel=f"{side} leg torque (N·m)")
        ax.legend(fontsize=7, ncol=6, loc="upper right")
        ax.grid(alpha=0.3)
    axes[-1].set(xlabel="time (s)")
    axes[0].set(title=f"joint torques at {speed:.1f} m/s")
    return _save(fig, path)


def training_curves(metrics_jsonl: Path, path, keys=()) -> Path:
    """Episode reward, length and `keys` (a task's `key_metrics`) of a run against env
    steps."""
    plt = _pyplot()
    lines = [json.loads(line) for line in Path(metrics_jsonl).read_text().splitlines() if line]
    train = [r for r in lines if "train/episode_reward" in r]
    evals = [r for r in lines if "eval/episode_reward" in r]
    keys = ["episode_reward", "episode_length", *keys]
    keys = [k for k in keys if any(f"train/{k}" in r or f"eval/{k}" in r for r in lines)]
    fig, axes = plt.subplots(1, len(keys), figsize=(4 * len(keys), 3.2), squeeze=False)
    for ax, key in zip(axes[0], keys):
        for rows, label, style in ((train, "train", "-"), (evals, "eval", "o-")):
            pts = [(r["env_steps"], r[f"{label}/{key}"]) for r in rows if f"{label}/{key}" in r]
            if pts:
                x, y = zip(*pts)
                ax.plot(np.array(x) / 1e6, y, style, ms=3, lw=1.2, label=label)
        ax.set(xlabel="env steps (M)", title=key)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    return _save(fig, path)


def course_paths(course, paths, records, drawn, path, shown: int = 8) -> Path:
    """The deck's path (solid, up to `shown` episodes, over the steps `drawn` marks; × where a
    ride fell, by its `terminated` record) over the path the course commands from its start
    (dashed), in metres."""
    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(6.5, 6))
    ax.plot(paths[0][:, 0], paths[0][:, 1], "k--", lw=1.5, label="commanded")
    for w in range(min(shown, len(paths))):
        up = drawn[w] > 0
        x, y = records["deck_x"][w, up], records["deck_y"][w, up]
        line, = ax.plot(x, y, lw=1.0, alpha=0.8, label="deck" if w == 0 else None)
        if "terminated" in records and np.any(records["terminated"][w, up] > 0.5):
            ax.plot(x[-1], y[-1], "x", color=line.get_color(), ms=8)
    ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal",
           title=f"{course.name}: {course.speed[0]:g} m/s, radius "
                 f"{course.speed[0] / course.max_turn_rate:.1f} m")
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return _save(fig, path)
