"""The glide: the left foot on the deck behind the right one while the board rolls, then back
down to push when it slows (issue 15; HUSKY's push–glide, the paper's future work).

The push's cycle (`tasks.reference`) has one lift-off of the left foot, at the end of the double
support, and one landing, `contact_time` before it. A glide changes only where the foot stands
between a landing and the next lift-off: on the ground (a push) or on the deck. So each cycle,
counted from a landing, is one of four `COMBOS` (where the foot stands, where its swing lands):

    ground → ground   the push (the reference's own table)
    ground → deck     a push whose swing lands on the deck, behind the right foot
    deck   → deck     a glide: the foot stays on the deck the whole cycle, no swing
    deck   → ground   a glide whose foot lifts off the deck at the lift-off and lands ahead,
                      on the ground, where the next push begins

The rule (`next_on_deck`) is speed-based, with a hysteresis: `DECIDE_LEAD_S` before each
lift-off the cycle-mean deck speed (the deck term's window) decides where the coming swing
lands: on the deck once the board rolls at least `glide.enter` m/s above the command (< 0:
below it), and a glide goes on as long as it rolls no slower than `glide.leave` m/s below
it. Decided that early, the pelvis has the weight shift's ease (`reference.SHIFT_EASE_S`) to
stand where the lift-off wants it. The task keeps `glide_on` (the foot's stance is the deck)
and `glide_next` (where the swing lands) per world, updates them as the clock crosses the
decision and the landing, and observes both; the policy acts around the combo's table.

On the deck the left sole stands `glide.deck_x` m behind the right one and `glide.deck_y` to the
left of its line, the
pelvis `glide.shift` m towards the deck foot, over the right sole along the deck and
`glide.rise` m taller than the home stance. Its swings rise above the deck
top before they move across its edge and come down beside it only once clear of it. Plain numpy
for the tables; the rule runs with numpy or jax.numpy (`xp`).
"""

from __future__ import annotations

import dataclasses

import numpy as np

from skaterl.tasks import reference as ref

COMBOS = (("ground", "ground"), ("ground", "deck"), ("deck", "deck"), ("deck", "ground"))
DECIDE_LEAD_S = ref.SHIFT_EASE_S     # s before the lift-off the rule decides (choice)
DECK_LOAD = 0.4                      # share of the weight on the left sole on the deck
                                     # (scripted replays; choice: a little under half)


@dataclasses.dataclass(frozen=True)
class Glide:
    """Where the glide stands the left sole and pelvis (`glide` config keys)."""

    deck_x: float           # m, the left sole behind (< 0) the right one along the deck
    rise: float             # m, the pelvis above the home stance's height on the deck
    clearance: float        # m, a swing's height above the higher of its ends
    shift: float = 0.06     # m, the pelvis from the home stance towards the deck foot there
    deck_y: float = 0.01    # m, the left sole to the left of the right one's line there

    def __post_init__(self):
        if not -0.4 < self.deck_x <= -0.22:
            raise ValueError(f"glide.deck_x = {self.deck_x}: must be in (-0.4, -0.22] m, the "
                             "left sole behind the right one (0.21 m long) on a 0.8 m deck")
        if not 0 <= self.rise <= 0.1:
            raise ValueError(f"glide.rise = {self.rise}: must be in [0, 0.1] m")
        if not 0 < self.clearance <= 0.1:
            raise ValueError(f"glide.clearance = {self.clearance}: must be in (0, 0.1] m")
        if not 0 <= self.deck_y <= 0.03:
            raise ValueError(f"glide.deck_y = {self.deck_y}: must be in [0, 0.03] m (both "
                             "soles, 0.14 m wide, on a 0.21 m deck)")
        if not 0 <= self.shift <= 0.11:
            raise ValueError(f"glide.shift = {self.shift}: must be in [0, 0.11] m (0.11: the "
                             "pelvis over the deck foot)")

    @classmethod
    def of(cls, config) -> Glide:
        g = config.glide
        return cls(float(g.deck_x), float(g.rise), float(g.clearance), float(g.shift),
                   float(g.deck_y))


def combo_index(on_deck, next_on_deck, xp=np):
    """The `COMBOS` index of a cycle whose stance is (not) on the deck and whose swing lands
    (not) on it: 0 push, 1 onto the deck, 2 glide, 3 off the deck."""
    on, nxt = xp.asarray(on_deck) > 0.5, xp.asarray(next_on_deck) > 0.5
    return xp.where(on, xp.where(nxt, 2, 3), xp.where(nxt, 1, 0))


def landing_time(speed, double_support: float, window: str, xp=np):
    """s into the cycle the left foot lands (`reference.contact_time` before the lift-off)."""
    return double_support - ref.contact_time(speed, double_support, window, xp)


def crossed(before, after, at, xp=np):
    """True where a clock that went from phase `before` to `after` (one short step, wrapping
    at 1) passed phase `at` (`before` < at ≤ `after`, modulo 1)."""
    gone = xp.mod(after - before, 1.0)
    ahead = xp.mod(at - before, 1.0)
    return (ahead > 0.0) & (ahead <= gone)


def next_on_deck(on_deck, cycle_speed, command_speed, enter: float, leave: float, xp=np):
    """Where the coming swing lands (True: the deck), from the cycle-mean deck speed: onto the
    deck at `enter` m/s above the command (< 0: below it) or faster, a glide on while no
    slower than `leave` below it."""
    return xp.where(xp.asarray(on_deck) > 0.5, cycle_speed >= command_speed - leave,
                    cycle_speed >= command_speed + enter)


def update(on_deck, next_deck, phase_before, phase, cycle_speed, command_speed, config, xp=np,
           allowed=True):
    """(on_deck, next_on_deck) after a control step that took the clock from `phase_before` to
    `phase`: the rule decides `DECIDE_LEAD_S` before the lift-off, and at the landing the foot
    stands where its swing went; never onto the deck in an episode not `allowed` to glide
    (training's `glide.share`). Floats, 0 or 1."""
    g, glide = config.gait, config.glide
    period = g.double_support + g.single_support
    decide = (g.double_support - DECIDE_LEAD_S) / period
    land = landing_time(command_speed, g.double_support, g.push_window, xp) / period
    decided = next_on_deck(on_deck, cycle_speed, command_speed, glide.enter, glide.leave,
                           xp) & allowed
    next_deck = xp.where(crossed(phase_before, phase, decide, xp), decided, next_deck > 0.5)
    on_deck = xp.where(crossed(phase_before, phase, land, xp), next_deck, on_deck > 0.5)
    return on_deck.astype(xp.float32), next_deck.astype(xp.float32)


# -- the tables -------------------------------------------------------------------------------
def _ease(u):
    u = float(np.clip(u, 0.0, 1.0))
    return u * u * (3.0 - 2.0 * u)


def deck_foot(stance, glide: Glide, load: float = DECK_LOAD) -> ref.LeftFoot:
    """The left sole on the deck: `deck_x` behind the right one and `deck_y` to its left, at
    its height."""
    return ref.LeftFoot(stance.right_sole_xy[0] - stance.left_sole_xy[0] + glide.deck_x,
                        stance.right_sole_height, load,
                        stance.right_sole_xy[1] - stance.left_sole_xy[1] + glide.deck_y)


def deck_pelvis(stance, glide: Glide) -> tuple[float, float, float]:
    """(shift, rise, roll) of the pelvis in the glide: `shift` towards the deck foot, `rise`
    taller, level, over the right sole along the deck. The default 0.06 m stands the CoM 4 cm
    left of the right sole, as near the push swing's pose (0.04 m and rolled 0.15 rad: 6 cm) as
    the left hip's roll reaches with the left sole on the deck's line; over the deck foot (0.11)
    the CoM stood 6 cm further right than the push had taught the rider, and g2 fell that way.
    Moved back between the soles, g1 pitched the deck's nose up 15° as the left foot landed on
    the tail (docs/reward_audit.md, "The glide")."""
    return glide.shift, glide.rise, 0.0


def _across(u: float, up: bool) -> float:
    """How far across (0 → 1) a swing to (`up`) or from the deck has carried the sole at `u`:
    over [0.3, 0.8] of the swing onto it, once the sole is up, and over [0.2, 0.7] off it,
    before it comes down."""
    return _ease((u - 0.3) / 0.5) if up else _ease((u - 0.2) / 0.5)


def _swing(a: ref.LeftFoot, b: ref.LeftFoot, u: float, clearance: float) -> ref.LeftFoot:
    """The sole at `u` ∈ [0, 1] of a swing from `a` to `b` that changes height: up first
    (over the first 40 %) and then across, or across first and down over the last 40 %
    (`_across`), `clearance` above the straight line at mid-swing."""
    up = b.height > a.height
    h = _ease(u / 0.4) if up else _ease((u - 0.6) / 0.4)
    across = _across(u, up)
    along = (1.0 - np.cos(np.pi * u)) / 2
    return ref.LeftFoot(a.x + (b.x - a.x) * along,
                        a.height + (b.height - a.height) * h + clearance * np.sin(np.pi * u),
                        0.0, a.y + (b.y - a.y) * across)


def glide_foot(stance, glide: Glide, combo: int, t: float, speed: float, double_support: float,
               single_support: float, window: str = "full") -> ref.LeftFoot:
    """The left sole at time t (s) of a cycle of `COMBOS[combo]` (1–3; 0 is the push's own
    `reference.push_foot`), the board at `speed` (m/s)."""
    start, end = COMBOS[combo]
    period = double_support + single_support
    phase = t % period
    contact = float(ref.contact_time(speed, double_support, window))
    stroke = min(speed * contact / 2, ref.MAX_STROKE)
    landing = double_support - contact
    on_deck = deck_foot(stance, glide)
    in_contact = landing <= phase < double_support
    if start == "deck" and (end == "deck" or in_contact):
        return on_deck
    if in_contact:                                   # on the ground: the push's stroke
        return ref.push_foot(t, speed, double_support, single_support, window=window)
    u = ((phase - double_support) % period) / (period - contact)
    if start == "ground":                            # from the stroke's end onto the deck
        return _swing(ref.LeftFoot(-stroke, 0.0, 0.0), on_deck, u, glide.clearance)
    return _swing(on_deck, ref.LeftFoot(stroke, 0.0, 0.0), u, glide.clearance)


def deck_weights(combo: int, t: float, speed: float, double_support: float,
                 single_support: float, window: str = "full") -> tuple[float, float]:
    """How much of the glide's pelvis (`deck_pelvis`) holds at time t (s) of a cycle of
    `COMBOS[combo]` against the push's, whole on the deck: (shift and rise, roll). The shift
    and rise follow the sole across (`_swing`: over the swing's middle half); the roll is taken
    out before the sole crosses (its first quarter) and put back after (its last), as a pelvis
    still rolled over the deck foot cannot reach a sole on the deck's line."""
    start, end = COMBOS[combo]
    if start == end:
        return float(start == "deck"), float(start == "deck")
    period = double_support + single_support
    phase = t % period
    contact = float(ref.contact_time(speed, double_support, window))
    landing = double_support - contact
    if landing <= phase < double_support:            # the stance
        return float(start == "deck"), float(start == "deck")
    u = ((phase - double_support) % period) / (period - contact)
    if start == "deck":
        return 1.0 - _across(u, False), 1.0 - _ease((u - 0.75) / 0.25)
    return _across(u, True), _ease(u / 0.25)


def glide_pose(stance, glide: Glide, combo: int, t: float, speed: float,
               double_support: float, single_support: float, shift: float, rise: float,
               roll: float, window: str = "full", hold: float = 0.0):
    """(foot, shift, rise, roll) at time t (s) of a cycle of `COMBOS[combo]`: the push's
    pelvis (`reference.push_pose`) blended into the glide's by `deck_weights`."""
    _, moved, up, rolled = ref.push_pose(stance, t, speed, double_support, single_support,
                                         shift, rise, roll, window, hold)
    w, level = deck_weights(combo, t, speed, double_support, single_support, window)
    d_shift, d_rise, d_roll = deck_pelvis(stance, glide)
    foot = glide_foot(stance, glide, combo, t, speed, double_support, single_support, window)
    return (foot, moved + (d_shift - moved) * w, up + (d_rise - up) * w,
            rolled + (d_roll - rolled) * level)


def _reached(stance, foot, shift, rise, roll):
    """(leg angles, rise) of the pose, its rise cut in quarters where the sole, far behind
    and low early in a swing onto the deck, is out of a risen pelvis's reach."""
    for share in (1.0, 0.75, 0.5, 0.25):
        try:
            return ref.leg_angles(stance, foot, shift, rise * share, roll), rise * share
        except ValueError:
            pass
    return ref.leg_angles(stance, foot, shift, 0.0, roll), 0.0


def tables(stance, glide: Glide, double_support: float, single_support: float,
           window: str = "full", shift: float = 0.0, rise: float = 0.0, roll: float = 0.0,
           hold: float = 0.0):
    """(offsets (3, S, P, 12), pelvis (3, S, P, 2), beside (3, S, P)) of `COMBOS[1:]` over
    `reference.SPEEDS` and `PHASES`, as `Reference.push` tabulates the push. Raises
    ValueError where the stance IK cannot reach a pose."""
    period = double_support + single_support
    home = ref.leg_angles(stance, ref.LeftFoot(0.0, 0.0, 0.0))
    offsets, pelvis, beside = [], [], []
    for combo in range(1, len(COMBOS)):
        rows_o, rows_p, rows_b = [], [], []
        for speed in ref.SPEEDS:
            o, p, b = [], [], []
            for k in range(ref.PHASES):
                t = k / ref.PHASES * period
                foot, moved, up, rolled = glide_pose(
                    stance, glide, combo, t, speed, double_support, single_support, shift,
                    rise, roll, window, hold)
                angles, up = _reached(stance, foot, moved, up, rolled)
                o.append(angles - home)
                p.append((up, rolled))
                b.append(-(stance.right_sole_xy[1] + moved))
            rows_o.append(o)
            rows_p.append(p)
            rows_b.append(b)
        offsets.append(rows_o)
        pelvis.append(rows_p)
        beside.append(rows_b)
    return (np.asarray(offsets, np.float32), np.asarray(pelvis, np.float32),
            np.asarray(beside, np.float32))
