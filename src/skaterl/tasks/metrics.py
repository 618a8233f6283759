"""Building blocks of episode metrics from per-step records, the same for batched evaluation
(`eval`) and deploy-sim (`deploy`); each task's `episode_metrics` composes its row from them.

`records` maps a per-step metric name (a task's `step_metrics`: command_speed,
left_foot_contact, …) to an array (worlds, steps); `alive` (worlds, steps) is 1 up to and
including each world's last step before termination. numpy only.
"""

from __future__ import annotations

import re

import numpy as np


TOUCHDOWN_AIR_TIME = 0.1    # s off the ground before a contact counts as a new push


def touchdowns(contact: np.ndarray, air_steps: int) -> np.ndarray:
    """1 where a foot lands after at least `air_steps` steps in the air (worlds, steps)."""
    air = np.zeros(contact.shape, int)
    for t in range(1, contact.shape[1]):
        air[:, t] = np.where(contact[:, t - 1], 0, air[:, t - 1] + 1)
    return (contact & (air >= air_steps)).astype(float)


def masked_mean(x, mask):
    return float(np.sum(x * mask) / max(np.sum(mask), 1))


def per_world_mean(x, mask):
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


def after_first_cycle(alive: np.ndarray, dt: float, gait_period: float) -> np.ndarray:
    """`alive` with the first gait cycle (the first push) masked out."""
    out = alive.copy()
    out[:, :int(round(gait_period / dt))] = 0
    return out


def trailing_mean(x: np.ndarray, steps: int) -> np.ndarray:
    """Each step's mean of `x` (worlds, steps) over the `steps` steps that end there (fewer at
    the start): a push cycle's mean speed, whatever the speed does within the cycle."""
    total = np.cumsum(x, axis=1)
    total[:, steps:] = total[:, steps:] - total[:, :-steps]
    return total / np.minimum(np.arange(1, x.shape[1] + 1), steps)


def last(x: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Each world's value at its last live step."""
    index = np.maximum(alive.sum(axis=1).astype(int) - 1, 0)[:, None]
    return np.take_along_axis(x, index, axis=1)[:, 0]


def trailing_run(flags: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """Each world's count of steps, ending at its last live step, in which `flags` (worlds,
    steps) held without a break (`alive` as `alive_mask` gives it: live from the start)."""
    held = (flags > 0.5) & (alive > 0.5)
    lengths = alive.sum(axis=1).astype(int)
    # steps since the last live step that did not hold (or since the start)
    broke = np.where(~held & (alive > 0.5), np.arange(flags.shape[1]), -1)
    return np.where(lengths > 0, lengths - 1 - np.max(broke, axis=1), 0)


def travelled(x: np.ndarray, y: np.ndarray, alive: np.ndarray) -> float:
    """Mean straight-line distance (m) from the start to the last live step."""
    return float(np.mean(np.hypot(last(x, alive) - x[:, 0], last(y, alive) - y[:, 0])))


def path_length(x: np.ndarray, y: np.ndarray, alive: np.ndarray) -> np.ndarray:
    """(worlds,) m travelled along the way, live steps only (a turn counts its arc)."""
    step = np.hypot(np.diff(x, axis=1), np.diff(y, axis=1)) * alive[:, 1:]
    return np.sum(step, axis=1)


# A shove is ridden out when the ride has not ended this long after it (`shoves_ridden`).
SHOVE_WINDOW_S = 3.0


def shoves_ridden(shoved: np.ndarray, alive: np.ndarray, terminated: np.ndarray,
                  steps: int) -> tuple[float, float]:
    """(shoves a ride, the share of them ridden out) from per-step `shoved` flags (worlds,
    steps): ridden out when the ride does not end within `steps` after it. A shove so near the
    end of a ride that lasted that the window runs past it is left out of the share (how it
    would have gone is not known); a ride that ends counts every shove of its last `steps`."""
    length = shoved.shape[1]
    last = alive.sum(axis=1).astype(int) - 1            # each ride's last live step
    w, t = np.nonzero((shoved > 0.5) & (alive > 0))
    felled = terminated[w] & (last[w] - t <= steps)
    known = terminated[w] | (t + steps <= length - 1)
    share = float(np.mean(~felled[known])) if known.any() else float("nan")
    return float(len(t) / shoved.shape[0]), share


def common(records: dict, alive: np.ndarray, terminated: np.ndarray, dt: float) -> dict:
    """What every task's eval row starts with: episodes, survival, length, torque, power, and
    the servos' share of time at their limits and the action's step-to-step change; under
    shoves, how many a ride met and the share ridden out (`shoves_ridden`), a figure that does
    not depend on how often they come."""
    shoves = {}
    if "shoved" in records:
        count, share = shoves_ridden(records["shoved"], alive, terminated,
                                     int(round(SHOVE_WINDOW_S / dt)))
        shoves = {"shoves_per_episode": count, "shoves_ridden_share": share}
    return {
        "episodes": int(alive.shape[0]),
        "survival_rate": float(np.mean(~terminated)),
        "mean_episode_s": float(np.mean(alive.sum(axis=1).astype(int)) * dt),
        "torque_rms_Nm": masked_mean(records["torque_rms"], alive),
        "mech_power_W": masked_mean(records["mech_power"], alive),
        # how smooth the servos' commands are: a bang-bang policy shows both high
        "torque_at_limit_share": masked_mean(records["torque_at_limit"], alive),
        "action_change": masked_mean(records["action_change"], alive),
        **shoves,
    }


def alive_mask(done: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(alive, terminated) from per-step `done` flags (worlds, steps): alive up to and
    including the first done."""
    first = np.cumsum(done > 0.5, axis=1)
    alive = ((first == 0) | ((first == 1) & (done > 0.5))).astype(np.float64)
    return alive, np.any(done > 0.5, axis=1)


def format_table(columns: tuple[str, ...], rows: dict[str, dict]) -> str:
    """`rows` maps the command speed (as text) to a task's `episode_metrics`; `columns` are the
    task's `table_columns`."""
    # Headers: the unit suffix m/s or s dropped, common words shortened.
    short = {c: (re.sub(r"_(mps|s)$", "", c).replace("_deg", "°").replace("right_foot_", "rf_")
                 .replace("_per_", "/").replace("longest_air", "max_air")
                 .replace("deck_speed_p5_p95", "deck p5–p95").replace("heading_drift", "drift")
                 .replace("touchdowns", "td").replace("pushes", "push")
                 .replace("torque_at_limit_share", "τ at limit"))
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
