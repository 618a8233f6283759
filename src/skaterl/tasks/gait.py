"""Gait clocks: a periodic phase and smooth ±1 swing/stance indicators per foot.

The phase φ ∈ [0, 1) advances by dt / period each control step. Each foot has at most one swing
window [start, end) per cycle (as fractions of the period); outside it the foot is in stance.
The indicator is +1 in swing and −1 in stance, with monotone cubic (PCHIP-shaped) transitions
of half-width `relax × shortest segment` around each edge, as in Singh et al.'s ±1 clocks.
The force clock of a foot is −indicator (reward load in stance), its velocity clock +indicator.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp

FEET = ("left", "right")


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

    def window(self, foot: str) -> tuple[float, float] | None:
        """(start, length) of the foot's swing as fractions of the cycle, None if never."""
        if foot not in self.swing:
            return None
        start, end = self.swing[foot]
        return (start / self.period) % 1.0, (end - start) / self.period


def walk_schedule(double_support: float = 0.35, single_support: float = 0.75) -> GaitSchedule:
    """Singh et al.'s layout: right swing, double support, left swing, double support."""
    step = double_support + single_support
    return GaitSchedule(period=2 * step, swing={"right": (0.0, single_support),
                                                "left": (step, step + single_support)})


def skate_schedule(double_support: float = 0.75, single_support: float = 1.0) -> GaitSchedule:
    """Skateboarding paper: both feet down, then the left foot pushes/swings; right always down."""
    return GaitSchedule(period=double_support + single_support,
                        swing={"left": (double_support, double_support + single_support)})


def advance(phase: jax.Array, dt: float, period: float) -> jax.Array:
    return jnp.mod(phase + dt / period, 1.0)


def clock_observation(phase: jax.Array) -> jax.Array:
    """[sin 2πφ, cos 2πφ] (Singh et al.; walking paper Table 1)."""
    angle = 2 * jnp.pi * phase
    return jnp.stack([jnp.sin(angle), jnp.cos(angle)])


def _smoothstep(x: jax.Array) -> jax.Array:
    x = jnp.clip(x, 0.0, 1.0)
    return x * x * (3.0 - 2.0 * x)


def swing_indicator(schedule: GaitSchedule, foot: str, phase: jax.Array) -> jax.Array:
    """+1 in the foot's swing window, −1 in stance, smooth across the edges."""
    window = schedule.window(foot)
    if window is None:
        return -jnp.ones_like(phase)
    start, length = window
    if length >= 1.0:
        return jnp.ones_like(phase)
    half = schedule.relax * min(length, 1.0 - length)
    # Position measured from the swing's start, wrapped so the swing sits in the middle.
    u = jnp.mod(phase - start - length / 2 + 0.5, 1.0) - 0.5 + length / 2
    if half == 0.0:
        membership = ((u >= 0) & (u < length)).astype(phase.dtype)
    else:
        membership = (_smoothstep((u + half) / (2 * half))
                      - _smoothstep((u - length + half) / (2 * half)))
    return 2.0 * membership - 1.0


def in_swing(schedule: GaitSchedule, foot: str, phase: jax.Array) -> jax.Array:
    """Hard phase: True inside the foot's swing window."""
    return swing_indicator(schedule, foot, phase) > 0.0


def indicators(schedule: GaitSchedule, phase: jax.Array) -> jax.Array:
    """Swing indicators of (left, right), shape (2,)."""
    return jnp.stack([swing_indicator(schedule, foot, phase) for foot in FEET])


def steps_per_cycle(schedule: GaitSchedule, dt: float) -> int:
    return int(math.floor(schedule.period / dt + 0.5))
