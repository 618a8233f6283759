"""Episode metrics from per-step records, the same for batched evaluation and deploy-sim.

`records` maps a metric name (the tasks' per-step metrics: deck_speed, command_speed,
right_foot_on_deck, left_foot_contact, …) to an array (worlds, steps); `alive` (worlds, steps)
is 1 up to and including each world's last step before termination. numpy only.
"""

from __future__ import annotations

import numpy as np


TOUCHDOWN_AIR_TIME = 0.1    # s off the ground before a contact counts as a new push


def _touchdowns(contact: np.ndarray, air_steps: int) -> np.ndarray:
    """1 where a foot lands after at least `air_steps` steps in the air (worlds, steps)."""
    air = np.zeros(contact.shape, int)
    for t in range(1, contact.shape[1]):
        air[:, t] = np.where(contact[:, t - 1], 0, air[:, t - 1] + 1)
    return (contact & (air >= air_steps)).astype(float)


def _masked_mean(x, mask):
    return float(np.sum(x * mask) / max(np.sum(mask), 1))


def _per_world_mean(x, mask):
    return np.sum(x * mask, axis=1) / np.maximum(np.sum(mask, axis=1), 1)


def clock_agreement(contact: np.ndarray, swing: np.ndarray) -> np.ndarray:
    """1 where the foot's contact state is the one its clock commands (down in stance, up in
    swing), per step (worlds, steps)."""
    return ((contact > 0.5) == (swing < 0.0)).astype(float)


def air_time_per_swing(contact: np.ndarray, swing: np.ndarray, alive: np.ndarray,
                       dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Per world: the mean time in the air within each commanded swing (s), and the mean of
    each swing's longest unbroken air phase (s), over the swings the world lived through."""
    in_swing = (swing > 0.0) & (alive > 0)
    air = (contact < 0.5) & in_swing
    worlds, steps = contact.shape
    total, longest = np.zeros(worlds), np.zeros(worlds)
    for w in range(worlds):
        starts = np.flatnonzero(in_swing[w] & ~np.r_[False, in_swing[w][:-1]])
        ends = np.flatnonzero(in_swing[w] & ~np.r_[in_swing[w][1:], False]) + 1
        sums, runs = [], []
        for a, b in zip(starts, ends):
            seg = air[w, a:b]
            sums.append(seg.sum() * dt)
            run = best = 0
            for up in seg:
                run = run + 1 if up else 0
                best = max(best, run)
            runs.append(best * dt)
        if sums:
            total[w], longest[w] = np.mean(sums), np.mean(runs)
    return total, longest


QUANTILES = (0.05, 0.25, 0.5, 0.75, 0.95)


def episode_metrics(task: str, records: dict, alive: np.ndarray, terminated: np.ndarray,
                    dt: float, gait_period: float) -> dict[str, float]:
    """One row of the eval table: means over the worlds in `records`."""
    after_push = alive.copy()
    after_push[:, :int(round(gait_period / dt))] = 0      # skip the first cycle (first push)
    lengths = alive.sum(axis=1).astype(int)
    last = np.maximum(lengths - 1, 0)[:, None]

    def travelled(x, y):
        end = lambda r: np.take_along_axis(r, last, axis=1)[:, 0]   # noqa: E731
        return float(np.mean(np.hypot(end(x) - x[:, 0], end(y) - y[:, 0])))

    out = {
        "episodes": int(alive.shape[0]),
        "survival_rate": float(np.mean(~terminated)),
        "mean_episode_s": float(np.mean(lengths) * dt),
        "torque_rms_Nm": _masked_mean(records["torque_rms"], alive),
        "mech_power_W": _masked_mean(records["mech_power"], alive),
    }
    if task != "skate":
        speed, command = records["speed"], records["command_speed"]
        out.update({"speed_error_mps": _masked_mean(np.abs(speed - command), after_push),
                    "mean_speed_mps": _masked_mean(speed, after_push),
                    "distance_m": travelled(records["base_x"], records["base_y"])})
        return out
    speed, command = records["deck_speed"], records["command_speed"]
    on_deck = records["right_foot_on_deck"]
    touchdowns = _touchdowns(records["left_foot_contact"] > 0.5,
                             int(round(TOUCHDOWN_AIR_TIME / dt))) * alive
    cycles = np.maximum(lengths * dt / gait_period, 1e-9)
    heading = np.unwrap(records["heading"], axis=1)
    heading_end = np.take_along_axis(heading, last, axis=1)[:, 0]
    end = lambda r: np.take_along_axis(r, last, axis=1)[:, 0]   # noqa: E731
    distance = np.hypot(end(records["deck_x"]) - records["deck_x"][:, 0],
                        end(records["deck_y"]) - records["deck_y"][:, 0])
    drift = np.degrees(np.abs(heading_end - heading[:, 0]))
    agreement = _per_world_mean(clock_agreement(records["left_foot_contact"],
                                                records["left_swing"]), after_push)
    air, longest_air = air_time_per_swing(records["left_foot_contact"], records["left_swing"],
                                          after_push, dt)
    per_episode = {
        "mean_deck_speed_mps": _per_world_mean(speed, after_push),
        "speed_error_mps": _per_world_mean(np.abs(speed - command), after_push),
        "clock_agreement": agreement,
        "touchdowns_per_cycle": touchdowns.sum(axis=1) / cycles,
        "air_time_per_swing_s": air,
        "heading_drift_deg_per_10m": drift * 10.0 / np.maximum(distance, 1.0),
    }
    out.update({
        "clock_agreement": float(np.mean(agreement)),
        "air_time_per_swing_s": float(np.mean(air)),
        "longest_air_per_swing_s": float(np.mean(longest_air)),
        "heading_drift_deg_per_10m": float(np.mean(per_episode["heading_drift_deg_per_10m"])),
        "deck_speed_p5_p95_mps": [float(np.quantile(per_episode["mean_deck_speed_mps"], q))
                                  for q in (0.05, 0.95)],
        "per_episode": {k: [round(float(x), 4) for x in v] for k, v in per_episode.items()},
        "speed_error_mps": _masked_mean(np.abs(speed - command), after_push),
        "mean_deck_speed_mps": _masked_mean(speed, after_push),
        "right_foot_on_deck": _masked_mean(on_deck, alive),
        "right_foot_flat": _masked_mean(records["right_foot_flat"], alive),
        "slip_distance_m": float(np.mean(np.sum(records["right_foot_slip"] * on_deck * alive,
                                                axis=1) * dt)),
        "pushes_per_cycle": float(np.mean(touchdowns.sum(axis=1) / cycles)),
        "heading_drift_deg": float(np.degrees(np.mean(np.abs(heading_end - heading[:, 0])))),
        "distance_m": travelled(records["deck_x"], records["deck_y"]),
    })
    return out


def alive_mask(done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(alive, terminated) from per-step `done` flags (worlds, steps): alive up to and
    including the first done."""
    first = np.cumsum(done > 0.5, axis=1)
    alive = ((first == 0) | ((first == 1) & (done > 0.5))).astype(np.float64)
    return alive, np.any(done > 0.5, axis=1)


TABLE_COLUMNS = {
    "skate": ("survival_rate", "speed_error_mps", "mean_deck_speed_mps",
              "deck_speed_p5_p95_mps", "right_foot_on_deck", "clock_agreement",
              "pushes_per_cycle", "air_time_per_swing_s", "longest_air_per_swing_s",
              "heading_drift_deg_per_10m", "slip_distance_m", "distance_m", "mech_power_W"),
    "walk": ("survival_rate", "speed_error_mps", "mean_speed_mps", "distance_m",
             "torque_rms_Nm", "mech_power_W"),
}


def format_table(task: str, rows: dict[str, dict]) -> str:
    """`rows` maps the command speed (as text) to `episode_metrics`."""
    columns = TABLE_COLUMNS[task]
    short = {c: (c.replace("_mps", "").replace("_deg", "°").replace("right_foot_", "rf_")
                 .replace("_per_", "/").replace("_s", "").replace("longest_air", "max_air")
                 .replace("deck_speed_p5_p95", "deck p5–p95").replace("heading_drift", "drift")
                 .replace("touchdowns", "td").replace("pushes", "push"))
             for c in columns}

    def cell(value):
        if isinstance(value, (list, tuple)):
            return "–".join(f"{v:.2f}" for v in value)
        return f"{value:.3f}"

    width = max(9, *(len(short[c]) for c in columns))
    header = f"{'cmd m/s':>8} " + " ".join(f"{short[c]:>{width}}" for c in columns)
    lines = [header]
    for speed, row in rows.items():
        lines.append(f"{speed:>8} " + " ".join(f"{cell(row[c]):>{width}}" for c in columns))
    return "\n".join(lines)
