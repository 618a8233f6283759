"""The push as joint angles on the gait clock: a reference motion a policy acts around.

The left sole's path over one cycle (`push_foot`), in the pelvis frame: planted while it sweeps
back at the board's speed, then a swing forward 8 cm up; the right sole stays on the deck, and
while the left foot is up the pelvis leans over it, taller (`pelvis_pose`; `push_pose` cuts
the lean to what the left leg reaches). The left sole is
planted for the whole double support (window `full`, the paper's clock) or, with window
`reach`, only as long as REEM-C's legs can keep up with the board (`contact_time`). The
flat-foot stance IK (`specs.kinematics`) turns it into the 12 leg angles, tabulated once over
phase and commanded speed (`Reference.push`). A task with `config.reference = "push"` sets its
servo targets to

    q* = clip(q_default + reference(φ', ẋ_cmd) + action_scale · a, joint limits)

with φ' the phase the control step ends at, faded in over the first `RAMP_S` of an episode
(an episode starts in the home pose at any phase): the policy learns the balance and the push force
around a motion that already follows the clock, rather than discovering the motion (the
residual-on-a-trajectory-generator form of Iscen et al. 2018, "Policies Modulating Trajectory
Generators"). `tasks.scripted` replays the same path kinematically to score the reward.
The table is plain numpy; `offset` runs with numpy or jax.numpy (`xp`).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from skaterl.specs import kinematics, reemc

NAMES = ("none", "push")
WINDOWS = ("full", "reach")
# m either side of the home position the left sole may sweep. The stance IK reaches ±0.25 m on
# flat ground with the pelvis at 0.80 m (0.3 m thigh and shank: 0.6 m from hip to ankle), so a
# sole planted for the paper's 0.75 s keeps up with the board only up to 2 × 0.2 / 0.75 =
# 0.53 m/s; faster, it drags the board back unless it lifts earlier (window `reach`).
MAX_STROKE = 0.2
SWING_HEIGHT = 0.08         # m
SPEEDS = tuple(np.round(np.linspace(0.0, 1.2, 13), 3))   # m/s of the table's rows
PHASES = 175                # samples per cycle (10 ms of a 1.75 s cycle)
SHIFT_EASE_S = 0.25         # s over which the weight shift eases out and back in (choice)
LIFT_EASE_S = 0.35          # s over which the pelvis rises after the lift and sinks before the
                            # landing (choice: sooner, the left leg cannot reach the sole still
                            # low and behind, `reach` at 0.07 m)
RAMP_S = 0.5                # s over which an episode fades the reference in (choice: from the
                            # home pose a random phase can ask for the sole 15 cm away at once)


@dataclasses.dataclass(frozen=True)
class LeftFoot:
    x: float            # m, along the pelvis heading, relative to the home stance
    height: float       # m above the ground
    load: float         # share of the weight (scripted replays: what the sole sensor reads)
    y: float = 0.0      # m, across the heading (+ left), relative to the home stance


def contact_time(speed, double_support: float, window: str = "full", xp=np):
    """How long (s) the left sole is planted per cycle at a board speed (m/s): the whole double
    support (`full`), or with `reach` no longer than a stroke of 2·MAX_STROKE lasts at that
    speed, ending with the double support (0.4 s at 1 m/s). Numbers or arrays (`xp`)."""
    if window == "full":
        return xp.asarray(speed) * 0.0 + double_support
    return xp.minimum(double_support, 2 * MAX_STROKE / xp.maximum(xp.abs(speed), 1e-6))


def swing_stretch(speed, double_support: float, single_support: float, window: str = "full",
                  xp=np):
    """The left foot's swing over the clock's `single_support`: > 1 where `reach` shortens the
    contact, the swing then also spanning the start of the double support."""
    period = double_support + single_support
    return (period - contact_time(speed, double_support, window, xp)) / single_support


def push_foot(t: float, speed: float, double_support: float, single_support: float,
              load: float = 0.25, window: str = "full") -> LeftFoot:
    """Where the left sole is at time t (s) of the push, with the board at `speed` (m/s): it
    lands `contact_time` before the double support ends and lifts when it ends."""
    period = double_support + single_support
    phase = t % period
    contact = float(contact_time(speed, double_support, window))
    stroke = min(speed * contact / 2, MAX_STROKE)
    landing = double_support - contact
    if landing <= phase < double_support:
        u = (phase - landing) / contact
        return LeftFoot(stroke * (1 - 2 * u), 0.0, load)
    u = ((phase - double_support) % period) / (period - contact)
    return LeftFoot(-stroke * np.cos(np.pi * u), SWING_HEIGHT * np.sin(np.pi * u), 0.0)


def weight_shift(t: float, speed: float, double_support: float, single_support: float,
                 size: float, window: str = "full", hold: float = 0.0) -> float:
    """How far (m) the pelvis stands towards the deck foot at time t (s) of the push: `size`
    while the left foot is in the air, eased (smoothstep over `SHIFT_EASE_S`) out after the left
    sole lands to `hold` · `size` and back in before it lifts, so a short plant (`reach`) never
    fully returns. `hold` 0: back between the feet while both push; 1: over the deck foot
    all the cycle."""
    period = double_support + single_support
    phase = t % period
    landing = double_support - float(contact_time(speed, double_support, window))
    if not landing <= phase < double_support:
        return size
    planted = min(_smoothstep((phase - landing) / SHIFT_EASE_S),
                  _smoothstep((double_support - phase) / SHIFT_EASE_S))
    return size * (1.0 - (1.0 - hold) * planted)


def air_lift(t: float, speed: float, double_support: float, single_support: float,
             window: str = "full") -> float:
    """How much of the swing's pelvis pose (`Reference.push`'s `rise` and `roll`) holds at time
    t (s) of the push, in [0, 1]: none while the left sole is planted, eased in (smoothstep over
    `LIFT_EASE_S`) after it lifts and out before it lands."""
    period = double_support + single_support
    phase = t % period
    landing = double_support - float(contact_time(speed, double_support, window))
    if landing <= phase < double_support:
        return 0.0
    since_lift = (phase - double_support) % period
    until_landing = (landing - phase) % period
    return min(_smoothstep(since_lift / LIFT_EASE_S), _smoothstep(until_landing / LIFT_EASE_S))


def _smoothstep(u: float) -> float:
    u = min(max(u, 0.0), 1.0)
    return u * u * (3.0 - 2.0 * u)


def pelvis_pose(t: float, speed: float, double_support: float, single_support: float,
                shift: float, rise: float, roll: float, window: str = "full",
                hold: float = 0.0):
    """(m towards the deck foot, m up, rad rolled over it) of the push's pelvis at time t (s):
    the shift and the roll as `weight_shift` eases them (the shift with `hold` of it kept
    while both feet push, the roll none), the rise as `air_lift` does."""
    moved = weight_shift(t, speed, double_support, single_support, shift, window, hold)
    over = weight_shift(t, speed, double_support, single_support, 1.0, window)
    lift = air_lift(t, speed, double_support, single_support, window)
    return moved, lift * rise, over * roll


def push_pose(stance: kinematics.Stance, t: float, speed: float, double_support: float,
              single_support: float, shift: float, rise: float, roll: float,
              window: str = "full", hold: float = 0.0) -> tuple[LeftFoot, float, float, float]:
    """The push at time t (s): the left sole as `push_foot` puts it, and the pelvis's (shift,
    rise, roll) as `pelvis_pose` eases them, the shift cut to what the left leg reaches. A shift
    that stands the pelvis over the deck foot (`gait.weight_shift` up to half the soles' gap)
    is out of the left leg's reach near the end of a long stroke, its sole ~0.2 m behind and
    still on the ground. There the pelvis stands as far over as that leg allows, and the cut
    comes and goes no faster than the weight shift's own ease (`SHIFT_EASE_S`), so the pelvis
    does not jerk sideways as the sole lifts. Raises ValueError where the pose is out of reach
    even without a shift. `hold`: the share of the shift kept while both feet push
    (`weight_shift`)."""
    period = double_support + single_support
    foot = push_foot(t, speed, double_support, single_support, window=window)
    moved, up, rolled = pelvis_pose(t, speed, double_support, single_support, shift, rise,
                                    roll, window, hold)
    if shift > 0.0:
        cut = _shift_cut(stance, float(speed), double_support, single_support, float(shift),
                         float(rise), float(roll), window, float(hold))
        if cut.any():
            moved -= float(np.interp(t % period, np.linspace(0.0, period, PHASES + 1),
                                     np.append(cut, cut[0])))
            moved = _reachable(stance, foot, max(moved, 0.0), up, rolled)
    return foot, moved, up, rolled


@functools.lru_cache(maxsize=64)
def _shift_cut(stance, speed, double_support, single_support, shift, rise, roll,
               window, hold=0.0) -> np.ndarray:
    """How much (m) of the pelvis's shift, as `pelvis_pose` eases it, is cut at each of
    PHASES samples of a cycle: to the left leg's reach, and then to a slope of at most the
    ease's steepest, 1.5 · shift / SHIFT_EASE_S (a smoothstep's). 0 where the legs reach."""
    period = double_support + single_support
    times = np.arange(PHASES) / PHASES * period
    eased, reached = [], []
    for t in times:
        foot = push_foot(t, speed, double_support, single_support, window=window)
        moved, up, rolled = pelvis_pose(t, speed, double_support, single_support, shift, rise,
                                        roll, window, hold)
        eased.append(moved)
        reached.append(_reachable(stance, foot, moved, up, rolled))
    eased, reached = np.asarray(eased), np.asarray(reached)
    if np.array_equal(eased, reached):
        return np.zeros(PHASES)
    gap = np.abs(times[:, None] - times[None, :])
    gap = np.minimum(gap, period - gap)                  # the cycle wraps
    limited = np.min(reached[None, :] + 1.5 * shift / SHIFT_EASE_S * gap, axis=1)
    return np.maximum(eased - np.minimum(eased, limited), 0.0)


def _reachable(stance, foot, shift, rise, roll) -> float:
    """The largest shift ≤ `shift` (to 1 mm) at which `leg_angles` reaches the pose."""
    def reaches(s):
        try:
            leg_angles(stance, foot, s, rise, roll)
        except ValueError:
            return False
        return True

    if reaches(shift):
        return shift
    leg_angles(stance, foot, 0.0, rise, roll)         # raises where no shift reaches
    low, high = 0.0, shift
    while high - low > 1e-3:
        mid = (low + high) / 2
        low, high = (mid, high) if reaches(mid) else (low, mid)
    return low


def leg_angles(stance: kinematics.Stance, foot: LeftFoot, shift: float = 0.0,
               rise: float = 0.0, roll: float = 0.0) -> np.ndarray:
    """The 12 leg angles (PAL order) with the left sole at `foot`, the right one at `stance`,
    the pelvis `shift` m towards the right sole (both soles move by +shift in the pelvis
    frame's y), `rise` m higher and rolled `roll` rad about its forward axis (+: its right side
    down, over the deck foot), both soles still flat: the ankle rolls undo the pelvis's roll."""
    soles = {"left": (stance.left_sole_xy[0] + foot.x, stance.left_sole_xy[1] + foot.y + shift,
                      foot.height),
             "right": (stance.right_sole_xy[0], stance.right_sole_xy[1] + shift,
                       stance.right_sole_height)}
    c, s = np.cos(roll), np.sin(roll)
    angles = {}
    for side, (x, y, height) in soles.items():     # into the rolled pelvis's frame
        z = height - stance.pelvis_height - rise
        q = kinematics.leg_ik_flat_foot(side, (x, c * y + s * z, -s * y + c * z),
                                        sole_roll=-roll)
        angles.update({f"leg_{side}_{i + 1}_joint": v for i, v in enumerate(q)})
    return np.array([angles[n] for n in reemc.LEG_JOINT_NAMES])


@dataclasses.dataclass(frozen=True)
class Reference:
    """Joint-angle offsets from the home stance, `offsets[speed row, phase sample, joint]`, and
    the pelvis pose they make, `pelvis[speed row, phase sample]` = (m above the home stance's
    height, rad of roll towards the deck foot)."""

    speeds: np.ndarray      # (S,) m/s, evenly spaced
    offsets: np.ndarray     # (S, P, 12) rad
    pelvis: np.ndarray | None = None   # (S, P, 2) m, rad; a policy file keeps no pelvis
    beside: np.ndarray | None = None   # (S, P) m, the pelvis from the right sole across the
                                       # heading frame, + towards the left foot
    # A glide's cycles (`tasks.glide`), after the push's own: offsets, pelvis and beside of
    # each of `glide.COMBOS[1:]` stacked on a leading axis (3, S, P, …); None: pushes only.
    # `combo` (`offset`, `pelvis_pose`, `pelvis_beside`) picks one, 0 the push.
    glide: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @classmethod
    def push(cls, stance: kinematics.Stance, double_support: float, single_support: float,
             window: str = "full", shift: float = 0.0, rise: float = 0.0,
             roll: float = 0.0, hold: float = 0.0) -> Reference:
        """The push's table. While the left foot is in the air the pelvis stands `shift` (m)
        towards the deck foot and rolled `roll` (rad) over it (both as `weight_shift` eases
        them), and `rise` (m) higher once the sole is off the ground (`air_lift`): on one leg
        the deck foot's knee then bends less and its hip roll carries less of the weight.
        `hold` of the shift stays while both feet push (`weight_shift`)."""
        period = double_support + single_support
        home = leg_angles(stance, LeftFoot(0.0, 0.0, 0.0))

        def sample(t, speed):
            foot, moved, up, rolled = push_pose(stance, t, speed, double_support,
                                                single_support, shift, rise, roll, window,
                                                hold)
            # the soles stand at y + moved in the level frame about the pelvis (`leg_angles`)
            beside = -(stance.right_sole_xy[1] + moved)
            return leg_angles(stance, foot, moved, up, rolled) - home, (up, rolled), beside

        rows = [[sample(k / PHASES * period, speed) for k in range(PHASES)] for speed in SPEEDS]
        offsets = np.array([[a for a, _, _ in row] for row in rows], np.float32)
        pelvis = np.array([[p for _, p, _ in row] for row in rows], np.float32)
        beside = np.array([[b for _, _, b in row] for row in rows], np.float32)
        return cls(np.asarray(SPEEDS, np.float32), offsets, pelvis, beside)

    def offset(self, phase, speed, xp=np, elapsed=None, combo=None):
        """(12,) rad at gait phase φ ∈ [0, 1) and commanded speed (m/s, clipped to the table),
        linear in both; × min(1, elapsed / RAMP_S) when `elapsed` (s into the episode, at the
        end of this control step) is given. `combo`: the glide's cycle (`tasks.glide`, an
        index into `glide.COMBOS`; None or 0: the push)."""
        out = self._lookup(self._table(0, combo), phase, speed, xp, combo)
        if elapsed is None:
            return out
        return out * xp.clip(elapsed / RAMP_S, 0.0, 1.0)

    def pelvis_pose(self, phase, speed, xp=np, combo=None):
        """(rise m, roll rad) of the pelvis the table's angles make at gait phase φ and
        commanded speed, as `offset` interpolates them (0, 0 for a table without them)."""
        if self.pelvis is None:
            zero = xp.zeros_like(xp.asarray(phase, xp.float32))
            return zero, zero
        out = self._lookup(self._table(1, combo), phase, speed, xp, combo)
        return out[..., 0], out[..., 1]

    def pelvis_beside(self, phase, speed, xp=np, combo=None):
        """m the table's pelvis stands from the right sole across the heading frame (+ towards
        the left foot) at gait phase φ and commanded speed: the home stance's half gap between
        the soles in the double support, ~0 over the deck foot in the swing."""
        if self.beside is None:
            raise ValueError("this reference table keeps no pelvis (a policy file's)")
        return self._lookup(self._table(2, combo)[..., None], phase, speed, xp, combo)[..., 0]

    def _table(self, which: int, combo):
        """The push's table `which` (offsets, pelvis, beside), or with `combo` (not None)
        the push's and the glide's stacked (4, …), for `_lookup` to pick from."""
        if combo is None:
            return (self.offsets, self.pelvis, self.beside)[which]
        if self.glide is None:
            raise ValueError("this reference table has no glide (`glide.enabled` off)")
        return self._stacked[which]

    @functools.cached_property
    def _stacked(self):
        return tuple(None if own is None else np.concatenate([own[None], modes])
                     for own, modes in zip((self.offsets, self.pelvis, self.beside), self.glide))

    def _lookup(self, values, phase, speed, xp, combo=None):
        table = xp.asarray(values)
        if combo is not None:
            table = table[xp.asarray(combo, xp.int32)]
            values = values[0]
        n_speeds, n_phases = values.shape[:2]
        x = xp.mod(phase, 1.0) * n_phases
        i0 = xp.floor(x)
        w = x - i0
        i0 = i0.astype(xp.int32) % n_phases
        i1 = (i0 + 1) % n_phases
        step = float(self.speeds[1] - self.speeds[0])
        s = xp.clip((speed - float(self.speeds[0])) / step, 0.0, n_speeds - 1.0)
        j0 = xp.minimum(xp.floor(s), n_speeds - 2.0)
        v = s - j0
        j0 = j0.astype(xp.int32)

        def row(j):
            return table[j, i0] * (1.0 - w) + table[j, i1] * w

        return row(j0) * (1.0 - v) + row(j0 + 1) * v
