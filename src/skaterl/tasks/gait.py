"""Gait clocks: a periodic phase and smooth ±1 swing/stance indicators per foot.

The phase φ ∈ [0, 1) advances by dt / period each control step. Each foot has at most one swing
window [start, end) per cycle (as fractions of the period); outside it the foot is in stance.
The indicator is +1 in swing and −1 in stance, with monotone cubic (PCHIP-shaped) transitions
of half-width `relax × shortest segment` around each edge, as in Singh et al.'s ±1 clocks.
The force clock of a foot is −indicator (reward load in stance), its velocity clock +indicator.
Written once for JAX and numpy (`xp`, default jax.numpy), as `frames.py`: the task and the
JAX-free deploy runner run the same clock. Importing this module does not import JAX.
"""

from __future__ import annotations

import dataclasses

FEET = ("left", "right")


def _jnp():
    import jax.numpy as jnp
    return jnp


@dataclasses.dataclass(frozen=True)
class GaitSchedule:
    """`swing` maps a foot to its swing window in seconds within the cycle; absent = stance."""

    period: float
    swing: dict[str, tuple[float, float]]
    relax: float = 0.1

    def __post_init__(self):
        if not self.period > 0:
            raise ValueError(f"gait period must be > 0 s, got {self.period!r}")
        if not 0 <= self.relax < 0.5:
            raise ValueError(f"gait relax must be in [0, 0.5), got {self.relax!r}")
        for foot, (start, end) in self.swing.items():
            if foot not in FEET:
                raise ValueError(f"unknown foot {foot!r} in gait schedule; feet are {FEET}")
            if not 0 <= start < end <= start + self.period:
                raise ValueError(f"{foot} swing window ({start}, {end}) s must satisfy "
                                 f"0 ≤ start < end ≤ start + period ({self.period} s)")

    def rest_start(self, lead: float) -> tuple[float, float]:
        """The phases (fractions of the cycle) from which a robot at rest with both feet down
        can start the clock: from 0 to `lead` s before the first swing begins ((0, 0) where
        one begins within `lead` of 0)."""
        first = min((start for start, _ in self.swing.values()), default=self.period)
        return 0.0, max(0.0, first - lead) / self.period

    def window(self, foot: str) -> tuple[float, float] | None:
        """(start, length) of the foot's swing as fractions of the cycle, None if never."""
        if foot not in self.swing:
            return None
        start, end = self.swing[foot]
        return (start / self.period) % 1.0, (end - start) / self.period


def advance(phase, dt: float, period: float, xp=None):
    """φ + dt / period, wrapped to [0, 1)."""
    xp = xp or _jnp()
    return xp.mod(phase + dt / period, 1.0)


def clock_observation(phase, xp=None):
    """[sin 2πφ, cos 2πφ] (Singh et al.; walking paper Table 1)."""
    xp = xp or _jnp()
    angle = 2 * xp.pi * phase
    return xp.stack([xp.sin(angle), xp.cos(angle)])


def _smoothstep(x, xp):
    x = xp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def _from_swing_start(phase, start, length, xp):
    """The phase measured from a swing's start (cycles), wrapped so the swing sits in the
    middle of the cycle around it."""
    return xp.mod(phase - start - length / 2 + 0.5, 1.0) - 0.5 + length / 2


def swing_indicator(schedule: GaitSchedule, foot: str, phase, xp=None, scale=1.0):
    """+1 in the foot's swing window, −1 in stance, smooth across the edges. `scale` (a number
    or an array, in (0, 1]) shortens the swing from its start: a swing curriculum."""
    xp = xp or _jnp()
    phase = xp.asarray(phase)
    window = schedule.window(foot)
    if window is None:
        return -xp.ones_like(phase)
    start, length = window
    if length >= 1.0:
        return xp.ones_like(phase)
    length = length * scale
    half = schedule.relax * xp.minimum(length, 1.0 - length)
    u = _from_swing_start(phase, start, length, xp)
    if schedule.relax == 0.0:
        membership = ((u >= 0) & (u < length)).astype(phase.dtype)
    else:
        membership = (_smoothstep((u + half) / (2 * half), xp)
                      - _smoothstep((u - length + half) / (2 * half), xp))
    return 2.0 * membership - 1.0


def _within(schedule: GaitSchedule, foot: str, phase, after_start: float, before_end: float,
            xp, scale):
    """(True where the phase lies from `after_start` s after the foot's swing start (negative:
    before it) to `before_end` s before its end, the phase from the swing's start in cycles),
    `scale` as in `swing_indicator`; (None, None) for a foot that never swings."""
    window = schedule.window(foot)
    if window is None:
        return None, None
    start, length = window
    length = length * scale
    u = _from_swing_start(phase, start, length, xp)
    p = schedule.period
    return (u >= after_start / p) & (u < length - before_end / p), u


def deep_in_swing(schedule: GaitSchedule, foot: str, phase, margin: float, xp=None, scale=1.0,
                  started_within=None):
    """True where the phase lies in the foot's swing window (`scale` as in `swing_indicator`)
    at least `margin` s after its start and before its end, and (given `started_within`, s)
    the swing began no longer ago than that: an episode's elapsed time leaves out a swing
    already under way when it started. False for a foot that never swings."""
    xp = xp or _jnp()
    phase = xp.asarray(phase)
    deep, u = _within(schedule, foot, phase, margin, margin, xp, scale)
    if deep is None:
        return xp.zeros_like(phase, dtype=bool)
    if started_within is not None:
        deep = deep & (u * schedule.period <= started_within + 1e-6)
    return deep


def within_swing(schedule: GaitSchedule, foot: str, phase, lead: float = 0.0, xp=None,
                 scale=1.0):
    """True where the phase lies in the foot's swing window (`scale` as in `swing_indicator`)
    or up to `lead` s before its start; False for a foot that never swings."""
    xp = xp or _jnp()
    phase = xp.asarray(phase)
    inside, _ = _within(schedule, foot, phase, -lead, 0.0, xp, scale)
    return xp.zeros_like(phase, dtype=bool) if inside is None else inside


def indicators(schedule: GaitSchedule, phase, xp=None, scale=1.0):
    """Swing indicators of (left, right), shape (2,); `scale` as in `swing_indicator`."""
    xp = xp or _jnp()
    return xp.stack([swing_indicator(schedule, foot, phase, xp, scale) for foot in FEET])
