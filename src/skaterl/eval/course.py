"""Courses a scripted joystick drives: a forward-speed and turn-rate schedule (`Course`), the
path it commands (a unicycle from the rider's start), and how a ride followed it: cross-track
error to that path, how far along it the rider got, yaw-rate tracking and the deck's lean.

- `figure8`: a straight lead-in, then a loop to the left and a loop to the right, each of
  radius R at speed v (turn rate ±v/R), meeting where the lead-in ends.
- `slalom`: a straight lead-in, then turns left and right, the turn rate v/R · sin(2πt/T).

The joystick runs its schedule in time, but waits at the lead-in's last step until the deck has
got to where the lead-in ends (`Course.next_step`): a rider starts from rest, and one slower off
the line than the schedule would otherwise start every loop short of where the course draws it.

Cross-track error is the distance from the deck's centre to the nearest point of the commanded
path near where the ride has got to along it (`follow_path`), so a rider that lags along the
path is not charged for it, one that cuts or widens a turn is; `completed` (the share of the
path's length the rider got to) keeps a rider that stands at the start, 0 m from the path,
from passing.
"""

from __future__ import annotations

import dataclasses
import functools
import math

import numpy as np

COURSES = ("figure8", "slalom")
LEAD_IN_S = 5.0          # s straight at the course's speed before the first turn (choice: the
                         # rider accelerates from rest in its first ~3 pushes)
SLALOM_PERIOD_S = 8.0    # s per left-and-right
FOLLOW_WINDOW_M = 1.5    # m of path either side of the last match a ride's next point is
                         # matched in (`follow_path`; a step covers ≤ 3 cm)
WAIT_S = 10.0            # s at most the joystick waits at the lead-in's end for the rider;
                         # then it drives on from wherever the deck has got to


@dataclasses.dataclass(frozen=True)
class Course:
    name: str
    dt: float                     # s per control step
    speed: np.ndarray             # (steps,) m/s commanded
    turn_rate: np.ndarray         # (steps,) rad/s commanded, + to the left
    lead_steps: int = 0           # the straight lead-in's steps, at the schedule's start

    @property
    def seconds(self) -> float:
        return len(self.speed) * self.dt

    @property
    def wait_steps(self) -> int:
        """Control steps the joystick waits at most at the lead-in's end (none without one)."""
        return int(round(WAIT_S / self.dt)) if self.lead_steps else 0

    @property
    def longest_steps(self) -> int:
        """Control steps a ride of the course takes at most: the schedule's and the wait."""
        return len(self.speed) + self.wait_steps

    @functools.cached_property
    def lead_in_m(self) -> float:
        """m the lead-in runs straight ahead of the start, as `path` draws it."""
        return float(arc_length(self.path())[self.lead_steps])

    @functools.cached_property
    def _turn_then_straight(self) -> np.ndarray:
        """(steps + 1,) rad/s: the schedule's turn rates, then none once it is done."""
        return np.append(self.turn_rate, np.float32(0.0))

    def next_step(self, at, start, x, y, ridden, xp=np):
        """The schedule's step after `at` (one per world; `len(speed)` once the course is
        done, where the joystick holds the last speed and no turn), the deck at `x`, `y` after
        `ridden` control steps of a ride that started at `start` (x, y, heading): the clock
        waits at the lead-in's last step until the deck has covered the lead-in's length, so the
        first turn starts where the course draws it, but no more than `wait_steps`, so every
        ride that stays up gets through the course in `longest_steps`. `xp`: numpy, or
        jax.numpy inside a jitted rollout."""
        x0, y0, heading = start
        along = (x - x0) * xp.cos(heading) + (y - y0) * xp.sin(heading)   # m ahead of it
        wait = ((at == self.lead_steps - 1) & (along < self.lead_in_m)
                & (ridden - at <= self.wait_steps))
        return xp.minimum(xp.where(wait, at, at + 1), len(self.speed))

    def command(self, at, xp=np):
        """(speed m/s, turn rate rad/s) the joystick gives at schedule step `at`."""
        speed, turn = xp.asarray(self.speed), xp.asarray(self._turn_then_straight)
        return speed[xp.minimum(at, len(self.speed) - 1)], turn[at]

    @property
    def max_turn_rate(self) -> float:
        return float(np.max(np.abs(self.turn_rate)))

    def path(self, start_xy=(0.0, 0.0), start_heading: float = 0.0) -> np.ndarray:
        """(steps + 1, 2) m: where the schedule takes a unicycle from `start_xy`, heading
        `start_heading` (rad), one point per control step."""
        heading = start_heading + np.concatenate([[0.0], np.cumsum(self.turn_rate) * self.dt])
        step = self.speed * self.dt
        xy = np.stack([np.cumsum(step * np.cos(heading[:-1])),
                       np.cumsum(step * np.sin(heading[:-1]))], axis=-1)
        return np.concatenate([np.zeros((1, 2)), xy]) + np.asarray(start_xy, float)


def make(name: str, speed: float = 0.8, radius: float = 2.0, dt: float = 0.02,
         lead_in: float = LEAD_IN_S) -> Course:
    """The course `name` at `speed` (m/s), its turns of `radius` (m): a figure-eight's loops, a
    slalom's tightest turn."""
    if name not in COURSES:
        raise ValueError(f"unknown course {name!r}; choose one of {', '.join(COURSES)}")
    if not speed > 0:
        raise ValueError(f"course speed {speed!r} m/s: must be > 0")
    if not radius > 0:
        raise ValueError(f"course radius {radius!r} m: must be > 0")
    rate = speed / radius
    lead = np.zeros(int(round(lead_in / dt)))
    if name == "figure8":
        loop = int(round(2 * np.pi / rate / dt))
        turns = np.concatenate([np.full(loop, rate), np.full(loop, -rate)])
    else:
        n = int(round(2 * SLALOM_PERIOD_S / dt))             # two left-and-rights
        turns = rate * np.sin(2 * np.pi * np.arange(n) * dt / SLALOM_PERIOD_S)
    turn_rate = np.concatenate([lead, turns]).astype(np.float32)
    return Course(name, dt, np.full(len(turn_rate), speed, np.float32), turn_rate, len(lead))


def arc_length(path: np.ndarray) -> np.ndarray:
    """(n,) m of arc length along the polyline `path` (n, 2) at each of its points."""
    length = np.maximum(np.sum(np.diff(path, axis=0) ** 2, axis=-1), 1e-12)
    return np.concatenate([[0.0], np.cumsum(np.sqrt(length))])


def follow_path(path: np.ndarray, points: np.ndarray, window: float = FOLLOW_WINDOW_M):
    """(distance m, arc length m along `path`) of each of a ride's `points` (t, 2) to the
    nearest point of the polyline `path` (n, 2) within `window` m of arc length of where the
    previous point was (the first from the path's start): the ride is followed along the path,
    so a figure-eight's crossing or a cut across the course is not matched to another part."""
    seg = np.diff(path, axis=0)
    length = np.maximum(np.sum(seg ** 2, axis=-1), 1e-12)
    arc = arc_length(path)
    gaps, arcs, here = np.empty(len(points)), np.empty(len(points)), 0.0
    for i, point in enumerate(points):
        lo = max(0, int(np.searchsorted(arc, here - window)) - 1)
        hi = min(len(seg), int(np.searchsorted(arc, here + window)) + 1)
        rel = point - path[lo:hi]
        u = np.clip(np.sum(rel * seg[lo:hi], axis=-1) / length[lo:hi], 0.0, 1.0)
        gap = np.linalg.norm(rel - u[:, None] * seg[lo:hi], axis=-1)
        best = int(np.argmin(gap))
        gaps[i], here = gap[best], arc[lo + best] + u[best] * np.sqrt(length[lo + best])
        arcs[i] = here
    return gaps, arcs


def ride_metrics(course: Course, records: dict, alive: np.ndarray):
    """(row, commanded paths) of course rides from eval records (worlds, steps), each step's
    `course_step` the schedule step it was driven with (`Course.next_step`) and `terminated`
    its end: survival (no fall before the course's end), cross-track error (mean and worst,
    over each ride's steps up to its end or the course's), the share of the path completed, the
    yaw-rate error against the turn rate the joystick gave while it turned, the deck's mean lean
    and the time it took to reach the lead-in's end (NaN for a ride that fell before; the mean
    over the others), per episode too; each world's path starts where its deck did."""
    worlds, steps = alive.shape
    on_course = records["course_step"] < len(course.speed)
    errors, completed, worst, yaw_error, roll = [], [], [], [], []
    survived, lead_in = [], []
    paths = []
    for w in range(worlds):
        up = (alive[w] > 0) & on_course[w]
        survived.append(not np.any(records["terminated"][w, on_course[w]] > 0.5))
        # s to the lead-in's end (or to the end of the joystick's wait); none for a ride that
        # fell before
        past = (alive[w] > 0) & (records["course_step"][w] >= course.lead_steps)
        lead_in.append(float(np.argmax(past) * course.dt) if past.any() else float("nan"))
        start = (records["deck_x"][w, 0], records["deck_y"][w, 0])
        path = course.path(start, float(records["heading"][w, 0]))
        paths.append(path)
        xy = np.stack([records["deck_x"][w, up], records["deck_y"][w, up]], axis=-1)
        gap, arc = follow_path(path, xy)
        total = float(arc_length(path)[-1])   # the arc `follow_path` measures along
        errors.append(float(np.mean(gap)))
        worst.append(float(np.max(gap)))
        completed.append(float(arc[-1] / total))
        commanded = course.turn_rate[np.minimum(records["course_step"][w],
                                                len(course.speed) - 1)]
        turning = up & (np.abs(commanded) > 0)
        yaw_error.append(float(np.mean(np.abs(records["deck_yaw_rate"][w, turning]
                                              - commanded[turning])))
                         if turning.any() else float("nan"))
        roll.append(float(np.degrees(np.mean(np.abs(records["deck_roll"][w, up])))))
    per_episode = {"cross_track_error_m": errors, "cross_track_max_m": worst,
                   "completed": completed, "yaw_rate_error_radps": yaw_error,
                   "deck_roll_deg": roll, "lead_in_s": lead_in}
    return {
        "course": course.name, "episodes": worlds, "seconds": course.seconds,
        "speed_mps": float(course.speed[0]), "max_turn_rate_radps": course.max_turn_rate,
        "turn_radius_m": float(course.speed[0] / course.max_turn_rate),
        "survival_rate": float(np.mean(survived)),
        "cross_track_error_m": float(np.mean(errors)),
        "cross_track_max_m": float(np.max(worst)),
        "completed": float(np.mean(completed)),
        "yaw_rate_error_radps": _mean_of_some(yaw_error),
        "deck_roll_deg": float(np.mean(roll)),
        "lead_in_s": _mean_of_some(lead_in),
        "per_episode": {k: [round(x, 4) for x in v] for k, v in per_episode.items()},
    }, paths


def _mean_of_some(values) -> float:
    """The mean of the values that are not NaN; NaN if none is."""
    values = np.asarray(values, float)
    some = values[~np.isnan(values)]
    return float(np.mean(some)) if some.size else float("nan")


def check_turns(course: Course, meta: dict) -> None:
    """ValueError (one line) for a course that turns faster than the policy is ever commanded
    (its `heading.max_yaw_rate`) or on a tighter radius (`heading.min_turn_radius`), or at a
    speed outside its command range."""
    env = meta["env_config"]
    top = env.get("heading", {}).get("max_yaw_rate")
    if top is None:
        raise ValueError(f"a {meta['task']} policy takes no turn command; courses need a "
                         "skate policy")
    if course.max_turn_rate > top + 1e-6:
        raise ValueError(f"course {course.name} turns at {course.max_turn_rate:.2f} rad/s "
                         f"(speed {course.speed[0]:g} m/s / radius "
                         f"{course.speed[0] / course.max_turn_rate:.2f} m), beyond the policy's "
                         f"largest yaw-rate command, heading.max_yaw_rate = {top} rad/s: a "
                         f"radius of at least {course.speed[0] / top:.2f} m at this speed")
    tightest = env["heading"].get("min_turn_radius", 0.0)
    radius = course.speed[0] / course.max_turn_rate if course.max_turn_rate > 0 else math.inf
    if radius < tightest - 1e-6:
        raise ValueError(f"course {course.name} turns on a {radius:.2f} m radius, tighter than "
                         f"the policy is ever asked for, heading.min_turn_radius = {tightest} m")
    low, high = meta["command"]["lin_vel_x"]
    if not low <= float(course.speed[0]) <= high:
        raise ValueError(f"course speed {course.speed[0]:g} m/s is outside the policy's "
                         f"command range: {low}…{high} m/s")
