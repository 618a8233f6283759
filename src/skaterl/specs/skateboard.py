"""Skateboard spec: a street board with lean-to-steer trucks (numbers from reference/skateboard.md).

Board frame: origin at the deck centre, x along the board (nose forward), z up. Each truck's
hanger turns about a pivot axis tilted `pivot_angle` above the deck plane and pointing up and
outward (towards its end of the board), like a real kingpin truck. When the deck leans by γ
while the wheels stay on the ground, the hangers steer by σ with tan σ = tan λ · sin γ; front
and rear steer in opposite directions so the board turns towards the lean.
"""

from __future__ import annotations

import dataclasses
import math

GRAVITY = 9.81   # m/s²

@dataclasses.dataclass(frozen=True)
class SkateboardSpec:
    # Deck: an 8.25" street deck (0.80 × 0.21 m, 12 mm maple), grip tape on top.
    deck_length: float = 0.80            # m
    deck_width: float = 0.21             # m
    deck_thickness: float = 0.012        # m
    deck_mass: float = 1.5               # kg; inertia from a uniform plate (≈ HUSKY's deck)
    grip_tape_friction: float = 1.5      # sliding μ of the deck top (paper: "increased friction")
    # Trucks.
    wheelbase: float = 0.36              # m, between the axles
    truck_height: float = 0.053          # m, deck underside to axle ("mid" trucks)
    pivot_angle_deg: float = 45.0        # λ above the deck plane; real baseplates are 40–50°
    # Centring bushings, per truck: DHAL's pure-roll trucks' 100 N·m/rad (skateboard.md). At
    # 40 the deck rolled 25° under 30 N·m (a CoM 4 cm beside its line, the foot over the front
    # bolts) and no full-state controller held the rider on the deck foot for more than 2.2 s;
    # at 100 it rolls 8° and the same controller holds 10 s (`bench/board_roll.py`,
    # `bench/one_foot_lqr.py`).
    pivot_stiffness: float = 100.0       # N·m/rad per truck
    pivot_damping: float = 2.5           # N·m·s/rad per truck (scaled with the stiffness)
    pivot_range: float = 0.35            # rad, hanger travel either way
    baseplate_mass: float = 0.15         # kg each, fixed to the deck
    hanger_mass: float = 0.22            # kg each
    # Wheels: 54 mm street wheels with bearings.
    track: float = 0.17                  # m, between the wheel centres on one axle
    wheel_radius: float = 0.027          # m
    wheel_width: float = 0.032           # m
    wheel_mass: float = 0.12             # kg
    wheel_friction: float = 0.9          # sliding μ, urethane on concrete
    # Wheel–floor contact, MuJoCo's default: the wheels sink ~1 cm under the rider (a urethane
    # wheel gives ~1 mm). solref 0.01 s (twice the 5 ms step) with solimp 0.95–0.99 sinks
    # 3–4 mm and stiffened the deck's roll from ~86 to ~102 N·m/rad on the 40 N·m/rad trucks
    # (`bench/board_roll.py`), but the policy shipped then, trained on the default, survived
    # 0–56 % of 20 s episodes instead of 75–92 %: the change waits for a policy trained on it
    # (docs/reward_audit.md).
    wheel_contact_solref: tuple[float, float] = (0.02, 1.0)
    wheel_contact_solimp: tuple[float, float, float] = (0.9, 0.95, 0.001)
    # Rolling resistance c_rr (force / normal load). 0.008: urethane on smooth concrete, inside
    # the 0.005–0.02 of urethane wheels (estimate; Engineering ToolBox's rolling-resistance
    # table gives 0.002–0.015 for hard wheels and tyres on smooth paving).
    rolling_resistance: float = 0.008
    # Load the wheel friction loss is calibrated at (kg): REEM-C (75.6 kg) + this board. MuJoCo
    # has no cheap load-proportional rolling resistance (condim-6 rolling friction stays in its
    # soft, viscous regime and hardly grows with load), so the board resists like a ridden
    # board whatever it carries: c_rr·g when ridden, ≈ 29× that when bare (issue 13).
    ridden_load: float = 78.4
    bearing_damping: float = 2e-5        # N·m·s/rad

    @property
    def pivot_angle(self) -> float:
        return math.radians(self.pivot_angle_deg)

    @property
    def wheel_frictionloss(self) -> float:
        """Friction loss of each wheel hinge (N·m): c_rr · (ridden_load · g / 4) · wheel radius,
        the rolling-resistance torque of a wheel carrying a quarter of the ridden load."""
        return self.rolling_resistance * self.ridden_load * GRAVITY / 4 * self.wheel_radius

    @property
    def axle_below_deck_centre(self) -> float:
        return self.deck_thickness / 2 + self.truck_height

    @property
    def deck_centre_height(self) -> float:
        """Height of the deck centre above the ground at rest (m)."""
        return self.wheel_radius + self.axle_below_deck_centre

    @property
    def deck_top_height(self) -> float:
        return self.deck_centre_height + self.deck_thickness / 2

    @property
    def mass(self) -> float:
        return self.deck_mass + 2 * (self.baseplate_mass + self.hanger_mass) + 4 * self.wheel_mass

    def steer_angle(self, lean: float) -> float:
        """Geometric steer of each truck (rad) for a deck lean γ (rad): atan(tan λ · sin γ)."""
        return math.atan(math.tan(self.pivot_angle) * math.sin(lean))

    def lean_for_turn(self, yaw_rate, speed, xp):
        """The deck lean γ (rad, the sign of `yaw_rate`) whose steer turns the board at
        `yaw_rate` (rad/s) at `speed` (m/s, floored at 0.05): the kinematic bicycle's
        tan σ = ψ̇ · wheelbase / (2 v), and `steer_angle`'s law inverted, sin γ = tan σ / tan λ,
        held within the hangers' travel. `xp`: numpy or jax.numpy."""
        tan_steer = yaw_rate * self.wheelbase / (2.0 * xp.maximum(xp.abs(speed), 0.05))
        top = math.tan(self.pivot_range) / math.tan(self.pivot_angle)
        return xp.arcsin(xp.clip(tan_steer / math.tan(self.pivot_angle), -top, top))


DEFAULT = SkateboardSpec()

DECK_BODY = "deck"
DECK_JOINT = "deck_free"   # the deck's free joint
DECK_GEOM = "deck"
DECK_SITE = "deck"
TRUCKS = ("front", "rear")
WHEELS = ("front_left", "front_right", "rear_left", "rear_right")
