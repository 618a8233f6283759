"""`skate`: push skateboarding for REEM-C (the skateboarding paper), on the `skate` scene.

Start: right foot on the deck, left foot on the ground. Observation (54) = the walking
observation + deck position relative to the base (3) + deck linear and angular velocity (6),
all in the robot's heading frame. Action: 12 leg targets around the paper's push as joint
angles on the clock (`tasks.reference`). Command: ẋ ∈ [0, 1] m/s, ẏ = 0, ψ̇ steered towards a
heading target per episode. Gait: 0.75 s double support, then 1.0 s with the left foot swinging;
above 0.53 m/s the left foot lands later, as long as its stroke reaches (`gait.push_window`);
the right foot is always in stance. Rewards: the walking terms with
their weights (the two clock terms re-weighted) plus the paper's five deck terms and an air
time. The episode ends on a fall or when the right foot has been off the deck for too long.
With `glide.enabled` the left foot also glides on the deck once the board is fast enough
(`tasks.glide`).
"""

from __future__ import annotations

import dataclasses

import ml_collections
import numpy as np

from skaterl.specs import reemc
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config
from skaterl.tasks import frames, gait, glide, reference
from skaterl.tasks.frames import (heading_yaw_rate_command, roll_pitch_yaw, sole_flat_on_deck,
                                  sole_on_deck, to_heading)
from skaterl.tasks.task import ObsPart, RewardTerm, Task, walking_reward_terms


def _skate_terms() -> dict[str, RewardTerm]:
    """The deck terms (the paper gives no weights or σ for its five terms), in scoring order."""
    from skaterl.tasks import rewards as R   # jax.numpy: only the JAX environment scores

    return {
        # (choice) as the walking velocity term r1 it mirrors; skateboarding r1
        # (choice) of the deck's velocity averaged over a push cycle (`Skate.track`)
        "deck_linvel_tracking": RewardTerm(R.linvel_tracking, 3.0, lambda s: (
            s.info["command"][:2], s.info["deck_velocity_history"].mean(axis=0),
            s.reward.deck_tracking_sigma)),
        # (choice) as the walking yaw-rate term r2; skateboarding r2
        "deck_yaw_rate_tracking": RewardTerm(R.yaw_rate_tracking, 3.0, lambda s: (
            s.yaw_rate_command(s.readings.task["deck_angvel"][2]),
            s.readings.task["deck_angvel"][2],
            s.reward.deck_tracking_sigma * s.reward.deck_yaw_sigma_factor)),
        # (choice) a 1.0 s swing earns +0.1 per cycle, each tap under 0.1 s costs ~0.08
        # (×dt, at touchdown)
        # (both follow the swing's length: the `reach` window and the swing curriculum)
        "left_foot_air_time": RewardTerm(R.foot_air_time, 10.0, lambda s: (
            s.info["in_contact"][0], s.in_contact[0], s.info["air_steps"][0], s.task.dt,
            s.reward.air_time.threshold * s.task.swing_scale(s.info, frames._jnp()),
            s.reward.air_time.cap * s.task.swing_scale(s.info, frames._jnp()))),
        # (choice) ≈ the 0.4 m/s ride worth one stance score
        "right_foot_speed_on_deck": RewardTerm(R.right_foot_speed_on_deck, 0.5, lambda s: (
            s.readings.sole_linvel[1], s.info["on_deck"], s.reward.right_foot_speed_cap)),
        # (choice) Slip and rocking of the right foot on the deck are heavy-tailed while the
        # rider learns to stand. At −5 / −0.5 they were 70 % of the penalties after 11M steps,
        # and the clip at 0 supplied most of the reward (mean 0.098 per step against an
        # unclipped 0.014), so a wobbling rider got 0 rather than less (docs/reward_audit.md,
        # "In training"). 0.1 m/s of slip costs 0.4 cm² of base-height error.
        "right_foot_slip_on_deck": RewardTerm(R.right_foot_slip_on_deck, -2.0, lambda s: (
            s.readings.task["deck_linvel"][:2], s.readings.sole_linvel[1, :2])),
        # (choice) The right sole creeps across the deck, ~1 cm/s sideways: r2 fell after
        # 5–15 s with it 8–12 cm off the centre line, at the deck's edge. The creep is too slow
        # for the slip term (quadratic in speed) and takes longer than the 2 s horizon. Off by
        # default: at −200 (5 cm off costs 10 % of a step's reward) the r2c fine-tune still
        # crept and fell more (docs/reward_audit.md, "Why the rider falls").
        "right_foot_placement": RewardTerm(R.right_foot_off_placement, 0.0, lambda s: (
            frames.in_deck_frame(s.readings.sole_pos[1], s.readings.task["deck_pos"],
                                 s.readings.task["deck_quat"])[:2],
            frames._jnp().asarray(s.task.right_foot_placement))),
        # (choice) The same creep in shipped 2794: ~4 mm a cycle, so it rides the 20 s of a
        # training episode and falls after 22–30 s at 0.2 m/s with the sole ~0.1 m out (40 s
        # rides: 0 / 0 / 44 / 6 / 0 % survive at 0.2…1.0 m/s). The kernel pays the place itself,
        # steepest at σ^½/√2 ≈ 2 cm out; off by default, on in the cpu preset from s27's stage on
        # (100 % of 40 s rides at 0.2–0.8 m/s; docs/reward_audit.md, "Longer rides").
        "right_foot_placement_tracking": RewardTerm(R.right_foot_placement_tracking, 0.0,
                                                    lambda s: (
            frames.in_deck_frame(s.readings.sole_pos[1], s.readings.task["deck_pos"],
                                 s.readings.task["deck_quat"])[:2],
            frames._jnp().asarray(s.task.right_foot_placement),
            s.reward.right_foot_placement_sigma)),
        # (choice) r5's falls from 0.6 m/s up ended a slow lean: over ~10 s the deck's roll
        # crept from +0.4° to +2–5° (2 s means), the board turned 5–8° right and the rider
        # went over the deck side, a fall no term saw until its last 2 s. At −100 (3° costs
        # 4 % of a step's reward) the r7 fine-tune of r5 held 0.78–0.90 mean survival over its
        # last checkpoints and 2–8°/10 m of drift from 0.4 m/s up (its iteration 1438: 83–92 %
        # of 20 s episodes at 0.2–1.0 m/s; the shipped r10 descends from it); r6, r5 trained as
        # long without it, held 0.19–0.82 and 4–40°/10 m (docs/reward_audit.md, "r6 and r7").
        # For a turn (`reward.deck_roll_reference` "turn") it charges the roll away from the
        # lean the trucks steer the commanded yaw rate with (`Skate.turn_lean`), not from level;
        # just after a shove, with `shoves.free_roll`, from the lean of the board's own turn
        # (`Skate.roll_reference`).
        "deck_roll": RewardTerm(R.deck_roll, -100.0, lambda s: (
            roll_pitch_yaw(s.readings.task["deck_quat"], frames._jnp())[0]
            - s.task.roll_reference(s.readings, s.info, frames._jnp()),)),
        # (choice) Off by default. The shipped r10 stands 58–61 % of its weight on the left foot
        # while it pushes, and its swing touchdowns carry 51–58 %: there the deck slows at
        # 1.3–1.6 m/s², against 0.07–0.17 m/s² with the foot up (0.4 and 0.8 m/s; the force
        # clock r10 saturates at `contact_full_force_share`, so it cannot tell a light touch
        # from standing on the foot). This charges the load beyond `left_load_share_max`
        # (docs/reward_audit.md, "r11–r15").
        "left_foot_load": RewardTerm(R.push_foot_load, 0.0, lambda s: (
            s.readings.foot_force, s.reward.left_load_share_max)),
        # (choice) Off by default. r28 (a pose that stands taller on the deck leg) pushes about
        # once a cycle but lifts its left foot with the pelvis 5–16 cm beside the deck foot,
        # towards the push side, more with every cycle, and falls that way in its third swing
        # (`bench/fall_trace.py`); r24 falls the other way. This charges the pelvis's distance
        # across the deck from the deck foot while the left foot should be up
        # (docs/reward_audit.md, "Where the pelvis stands on one foot").
        "pelvis_beside_deck_foot": RewardTerm(R.pelvis_beside_deck_foot, 0.0, lambda s: (
            to_heading(s.readings.base_pos - s.readings.sole_pos[1], s.readings.yaw)[1],
            s.swing[0])),
        # (choice) Off by default. r28 lifts its left foot with the pelvis 14–18 cm from the
        # deck's centre line, where its push reference stands it over the deck foot (~1 cm): its
        # weight stays between the feet through the double support, and the lean grows every
        # cycle over ~5 s, longer than the 2 s horizon, until it falls in the third swing. The
        # charge in the swing (above) came while it already fell, on steps the clip at 0 mostly
        # silenced; this pays for standing where the reference stands the pelvis at every step
        # of the cycle, the weight back over the deck foot before the lift-off included
        # (docs/reward_audit.md, "The pelvis where the push stands it").
        "pelvis_beside_tracking": RewardTerm(R.pelvis_beside_tracking, 0.0, lambda s: (
            to_heading(s.readings.base_pos - s.readings.sole_pos[1], s.readings.yaw)[1],
            s.task.pelvis_beside_target(s.info, frames._jnp()),
            s.reward.pelvis_beside_sigma)),
        # (choice) Off by default. r36 lifts its left foot with its CoM 5–9 cm beside the deck
        # centre's line and falls that way in the swing; the trucks hold at most 4.7 cm (35 N·m
        # of roll spring, `bench/board_roll.py`). The pelvis terms score the pelvis against the
        # right sole, which creeps across the deck (docs/reward_audit.md, "The CoM over the
        # deck's centre line").
        "com_over_deck": RewardTerm(R.com_over_deck, 0.0, lambda s: (
            com_beside_deck(s.readings, frames._jnp()),
            s.task.com_over_deck_window(s.info, frames._jnp()), s.reward.com_over_deck_sigma)),
        # (choice) The glide's left foot on the surface its cycle wants (`tasks.glide`): on
        # the deck in a glide's stance, on the ground in a push's. Off by default; with a
        # glide, at r10's weight.
        "glide_foot_surface": RewardTerm(R.foot_surface, 0.0, lambda s: (
            *s.task.left_foot_surfaces(s.readings, frames._jnp()),
            s.info["glide_on"] > 0.5, s.swing[0])),
        # as the torso-rate term r4
        "right_foot_rotation_on_deck": RewardTerm(R.right_foot_rotation_on_deck, -0.1,
                                                  lambda s: (s.readings.task["deck_angvel"][:2],
                                                             s.readings.sole_angvel[1, :2])),
    }


def com_beside_deck(r, xp, deck_yaw=None):
    """m of the whole-body CoM from the deck centre's line, horizontally across the deck's
    heading (yaw only, unlike `pelvis_beside_deck`), + towards the push foot (left);
    `deck_yaw` where the caller has it already."""
    if deck_yaw is None:
        deck_yaw = roll_pitch_yaw(r.task["deck_quat"], xp)[2]
    return to_heading(r.com_pos - r.task["deck_pos"], deck_yaw, xp)[1]


# The walking paper's clock weights (r10 0.02, r11 0.2) are 0.4 % and 3 % of the four tracking
# terms (3.0 each); a policy that taps its foot every 60 ms loses almost nothing by ignoring the
# clock. Measured with scripted motions (`tasks.scripted`, `bench/reward_audit.py`), these
# weights make a clock-following push earn the most per step; see docs/reward_audit.md.
WALKING_SCALES = {
    "gait_contact_force": 1.0,         # (choice) r10: a third of a tracking term per foot
    "gait_swing_speed": 1.0,           # (choice) r11
    # (choice) 10× the walking paper's −0.01. At −0.01 the riders jittered at 50 Hz: the sole
    # forces jumped 0–1300 N from one step to the next while the soles hardly moved (with no
    # action they are steady), so the left foot's contact flickered whatever the clock said,
    # and the penalty was 1 % of the reward. A smooth 1 s swing costs ~1e-4 of a step here.
    "action_rate": -0.1,
}


def _glide_tables(stance, config):
    """`glide.tables` of the config's push and glide, a ValueError naming the keys where the
    stance IK cannot reach a pose."""
    g = config.gait
    spec = glide.Glide.of(config)
    try:
        return glide.tables(stance, spec, g.double_support, g.single_support, g.push_window,
                            g.weight_shift, g.swing_rise, g.swing_roll, g.stance_shift)
    except ValueError as e:
        task_config.fail("glide.deck_x / deck_y / rise / clearance / shift",
                         (config.glide.deck_x, config.glide.deck_y, config.glide.rise,
                          config.glide.clearance, config.glide.shift),
                         f"the glide cannot stand or swing there: {e}")


SWING_SPEED_TOUCHING = ("zero", "over_deck")   # `reward.left_swing_speed_touching`
DECK_ROLL_REFERENCES = ("level", "turn")          # `reward.deck_roll_reference`
RADIUS_SPEEDS = ("command", "deck")               # `heading.radius_speed`


class Skate(Task):
    name = "skate"
    scene = "skate"
    # (choice) γ = 0.99: a 100-step (2 s) horizon spans the 1.75 s push cycle. At 0.97 (0.66 s)
    # a fall that follows a lifted foot 1–1.5 s later is discounted to a quarter: after 8M steps
    # the rider lifted its left foot early, leaned over the board and fell at the end of each
    # swing (docs/reward_audit.md, "Discount").
    discounting = 0.99
    key_metrics = ("deck_speed_error", "right_foot_on_deck", "left_clock_agreement",
                   "left_air_per_swing_s")
    table_columns = ("survival_rate", "speed_error_mps", "cycle_speed_error_mps",
                     "mean_deck_speed_mps",
                     "deck_speed_p5_p95_mps", "right_foot_on_deck", "clock_agreement",
                     "pushes_per_cycle", "air_time_per_swing_s", "longest_air_per_swing_s",
                     "heading_drift_deg_per_10m", "slip_distance_m", "right_foot_drift_m",
                     "distance_m",
                     "mech_power_W", "torque_at_limit_share")
    references = ("none", "push")
    speed_metric = ("deck_speed", "deck speed (m/s)")
    contact_rows = (("left foot on ground", "left_foot_on_ground"),
                    ("left foot on deck", "left_foot_on_deck"),
                    ("right foot on deck", "right_foot_on_deck"))

    @classmethod
    def default_config(cls) -> ml_collections.ConfigDict:
        config = task_config.base_config()
        config.reward.scales = cls.default_scales()
        config.gait.double_support = 0.75      # s (skate paper)
        config.gait.single_support = 1.0       # s, left foot in swing (skate paper)
        # (choice) The left foot is planted for the whole double support only while its stroke
        # reaches: up to 0.53 m/s (`tasks.reference.MAX_STROKE`). Faster, it lands later, for
        # 2·0.2 m / ẋ_cmd (0.4 s at 1 m/s), and the swing lasts the rest of the cycle. With the
        # paper's 0.75 s at 0.8–1.0 m/s a planted foot would have to sweep 0.6–0.75 m under
        # legs that reach ±0.25 m: r2's push capped the board at 0.47–0.50 m/s there
        # (docs/reward_audit.md, "Where the speed goes"). `full`: always 0.75 s.
        config.gait.push_window = "reach"
        # (choice) The push reference stands the pelvis 4 cm towards the deck foot while the
        # left foot is in the air (`tasks.reference.weight_shift`). Without it r2's swing kept
        # its pelvis at 0.73–0.78 of the way from the left sole to the right one, the deck
        # rolled 2–3° towards the left foot and the left foot came down mid-swing carrying
        # 340–640 N (docs/reward_audit.md, "Where the weight is").
        config.gait.weight_shift = 0.04        # m
        # (choice) On one leg the push reference also stands taller and rolls the pelvis over
        # the deck foot once the left sole is off the ground (`tasks.reference.air_lift`), and
        # `base_height` and `torso_tilt` score the pelvis against that pose. Held statically on
        # the right foot at the home stance's 0.80 m (the deck top is 9 cm up, so its knee bends
        # 80°), the right hip roll needs 94 % and the knee 86 % of their torque limits: no
        # margin to balance with, and r19 fell with them pinned at their limits. 7 cm taller and
        # rolled 0.15 rad, they need 56 % and 72 % (`bench/one_leg_torques.py`;
        # docs/reward_audit.md, "On one leg").
        config.gait.swing_rise = 0.07          # m
        config.gait.swing_roll = 0.15          # rad, right side down
        # Of the weight shift, the share the push reference keeps while both feet push
        # (`tasks.reference.weight_shift`): 0 puts the pelvis back between the feet in the
        # double support, so it must move the whole shift over the deck foot in the 0.25 s
        # before each lift-off, which r28 never learnt to do (docs/reward_audit.md, "How r28
        # falls"); 1 keeps it over the deck foot all the cycle, the push foot a light outrigger
        # (the left leg reaches the ground there: `Reference.push` cuts what it cannot).
        config.gait.stance_shift = 0.0
        config.command.lin_vel_x = (0.15, 1.05)   # m/s (skate paper: [0, 1]; ours covers the
                                                  # 0.2–1.0 m/s eval grid with a margin)
        config.command.lin_vel_y = (0.0, 0.0)
        config.command.yaw_rate = (0.0, 0.0)
        config.command.zero_probability = 0.0  # (choice) U(0, 1) already holds slow commands
        # (choice) A training curriculum over 1M–12M env steps. On one foot the rider is an
        # inverted pendulum on the board's roll spring: ~90 N·m/rad at the deck against
        # m·g·h ≈ 560 N·m/rad, unstable within ~0.3 s without active balance
        # (docs/reward_audit.md, "One foot on the board"). So training starts with trucks 20×
        # stiffer, where a still rider can stand on one foot, and ends on the real board. With
        # the push as the reference motion (below) the swing is the full one from the start
        # (the swing curriculum, `swing_start` < 1, shortened it for riders without one).
        config.curriculum = {"env_steps": (1_000_000, 12_000_000), "swing_start": 1.0,
                             "truck_stiffness_start": 20.0}
        # (choice) In half the training episodes a left foot down deep in its swing ends the
        # episode (`swing_contact_ends_episode`, training only). Charged through the reward,
        # the swing touchdowns of r10–r15 (2.1–2.9 a cycle) never went; ending the episode took
        # them away within 2M steps (r16), and in half the episodes it leaves a touchdown
        # cheaper than a fall, so the rider still learns to catch itself (r19;
        # docs/reward_audit.md, "r16–r19").
        config.swing_contact_ends_episode.enabled = True
        config.swing_contact_ends_episode.share = 0.5
        # (choice) The critic also reads what the policy does not (`privileged_critic`): the
        # deck's roll, the CoM beside its line, the base's velocities, the episode's hidden
        # draws. Resumed with it from s21's 1613, s22's unaided training episodes grew from 190
        # to 220 steps in 140 iterations while s21's beside it stayed at ~197, and on to ~500
        # (10 s): the first rider to stay up unaided (docs/reward_audit.md, "A critic that sees
        # the deck").
        config.privileged_critic = True
        # (choice) The policy acts around the paper's push (`tasks.reference`: the left sole
        # planted and sweeping back for 0.75 s, then swung forward 8 cm up for 1.0 s, as joint
        # angles from the stance IK on the gait clock), with a smaller residual (0.2 rad).
        # From the default pose, 11M–16M steps of PPO learnt to stand and chatter (v4, v7):
        # the push was never found by exploration (docs/reward_audit.md, "Reference motion").
        config.reference = "push"
        config.action_scale = 0.2
        config.reset.joint_noise = 0.01        # rad (choice: half of walk's, the right sole
                                               # starts flat on a 12 mm deck)
        config.reward.deck_tracking_sigma = 0.05   # (m/s)², (rad/s)² (choice): 0.1 m/s of error
        # costs 18 % of the deck terms (Barkour's 0.25 costs 4 %); the CoM terms r1/r2 keep 0.25,
        # so a robot standing still at a 1 m/s command still feels a gradient.
        # (choice) The deck term scores the deck's velocity averaged over the last 1.75 s, one
        # push cycle, not the instantaneous one. Against a narrow kernel an error beyond
        # √(σ/2) = 0.16 m/s pays more for a speed that swings than for a steady one with the
        # same mean, and r2 did just that: its deck went from 0.03 to 0.60 m/s and back every
        # cycle at a 0.6 m/s command (the rider's CoM 0.14 to 0.42), reaching the commanded
        # speed only at the end of each push (docs/reward_audit.md, "The deck's speed
        # swings"). 0 s: instantaneous.
        config.reward.deck_tracking_average_s = 1.75
        # The yaw-rate kernel's σ as a multiple of the speed's (choice: 1, one kernel). At
        # s38's narrow 0.02 a 0.25 rad/s turn missed by 0.2 earns 13 % of the term and one
        # missed by 0.3 1 %, so a rider that under-turns finds no gradient towards the turn
        # (docs/reward_audit.md, "A wider yaw kernel for the turn (t4)").
        config.reward.deck_yaw_sigma_factor = 1.0
        # The deck roll a turn is charged from, as a multiple of the trucks' law (choice: 1,
        # the law). The law (`SkateboardSpec.lean_for_turn`) is the lean of the deck over its
        # hangers; on the ridden board the wheels' soft contacts tilt the hangers with the
        # deck, and t3's rides turn 0.063–0.065 m⁻¹ a degree of the deck's roll against the
        # law's 0.097: the turn asks ~1.5 × the law's lean (docs/reward_audit.md, "The lean a
        # turn takes, and a 2 m radius (t5)").
        config.reward.turn_lean_factor = 1.0
        # The command curriculum (off by default) judges the board's speed by the deck term: its
        # 0.8 is 0.11 m/s from the command.
        config.command.curriculum.term = "deck_linvel_tracking"
        config.reward.contact_full_force_share = 0.15   # (choice) a pushing left foot carries
        # 10–30 % of the weight (the rider stays on the deck); Singh's m·g/2 scored a real push < 0
        config.reward.left_load_share_max = 0.3   # (choice) of the soles' load on a pushing
        # left foot uncharged by `left_foot_load` (the scripted push plants it with 0.25)
        config.reward.air_time = {"threshold": 0.5,   # s: half the commanded 1.0 s swing
                                  "cap": 1.0}         # s: the commanded swing
        config.reward.right_foot_speed_cap = 1.0   # (m/s)², the top command squared
        config.reward.pelvis_beside_sigma = 0.01   # m² (choice): 10 cm from where the push
        # stands the pelvis pays e⁻¹ of `pelvis_beside_tracking`, r28's 15 cm still a tenth
        config.reward.right_foot_placement_sigma = 0.0009   # m² (choice): 3 cm from where the
        # ride started the right sole pays e⁻¹ of `right_foot_placement_tracking`, 1 cm 0.89
        config.reward.com_over_deck_sigma = 0.0025   # m² (choice): 5 cm off the deck's centre
        # line pays e⁻¹ of `com_over_deck`, 2 cm 0.85, r36's 9 cm 0.04
        config.reward.com_over_deck_lead = 0.0   # s before the left foot's swing in which
        # `com_over_deck` pays too: the weight brought over the deck before the lift-off
        # (0: in the swing only)
        # Training only, off by default: in a drawn `share` of the training episodes, end one
        # when the whole-body CoM stands more than `distance` m from the deck centre's line
        # while the left foot is up in a swing that began in it. Beyond ~4.7 cm the trucks'
        # roll spring cannot hold the rider on one foot (35 N·m, `bench/board_roll.py`), and
        # every rider from r24 on lifted its foot 5–6 cm out and fell that way
        # (docs/reward_audit.md, "The CoM over the deck's centre line"). Its share is taken of
        # training's one draw an episode (`rule_draw`), as `swing_contact_ends_episode`'s is,
        # so with equal shares the two hold in the same episodes: there a foot kept down in the
        # swing ends the episode too.
        config.com_off_deck_ends_episode = {"enabled": False, "distance": 0.05, "share": 0.5}
        config.reward.right_foot_speed_relative_to_deck = True
        # (choice) The right foot's stance clock (r11) reads its speed over the deck, the frame
        # it stands in; in the world frame r11 would fight r3 and deck tracking whenever the
        # board moves.
        config.reward.left_swing_speed_touching = "zero"
        # (choice) What r11 reads for a left foot that touches down inside its swing: "zero"
        # (a foot on the ground is not swinging: it scores as a still one, −1), or "over_deck"
        # (its speed over the deck, as while it is up). Over the deck, a foot planted on the
        # ground under a rolling board reads the board's speed: r10 collected 82 % of the
        # swing's r11 pay with the foot down (+1.44/s against +1.75/s up, at 0.4 and 0.8 m/s;
        # `bench/swing_terms.py`, docs/reward_audit.md, "r11–r15").
        config.heading = {
            # (choice, as legged_gym's heading command) a heading target per episode: the start
            # heading plus a small offset; the yaw-rate command is gain × the heading error,
            # clipped, so the policy observes where the board should turn.
            "target_offset": (-0.2, 0.2),   # rad
            "gain": 1.0,                    # (rad/s) per rad
            # A slow board needs a stiffer hold: at gain 1 a 5° error asks 0.087 rad/s, a turn
            # s39 did not take at 0.2 m/s (drift 15°/10 m; 4.3 at gain 2, docs/reward_audit.md).
            # Below `gain_speed` (m/s) the gain rises linearly in the falling commanded speed,
            # to `gain_at_rest` at 0 m/s ((rad/s) per rad; = gain: one gain at every speed).
            "gain_at_rest": 1.0,
            "gain_speed": 0.4,
            "max_yaw_rate": 0.3,            # rad/s
            # A joystick's turn: the target turns at a rate drawn per episode (or per command,
            # `turn_with_command`) from `turn_rate` (rad/s), 0 in a `hold_share` of the draws
            # (heading hold), and the command feeds that rate forward. (0, 0): every episode
            # holds its heading.
            "turn_rate": (0.0, 0.0),
            "hold_share": 0.0,
            # (choice) Draw the turn again with each new speed command (every
            # `command.resample_every` steps) rather than once an episode, so that one ride
            # turns one way, then the other or straight on, as a figure-of-eight does.
            "turn_with_command": False,
            # m (choice): the yaw-rate command is held within the commanded speed over this
            # radius, the tightest turn a rider is asked for (0: no bound but `max_yaw_rate`).
            # A board at 0.2 m/s cannot turn at 0.5 rad/s (0.4 m).
            "min_turn_radius": 0.0,
            # (choice) The speed that radius bounds the command by: "command" (the commanded
            # speed, as s39–s42 trained) or "deck" (the deck's mean forward speed over the deck
            # term's window): a board at rest is asked no turn, and the joystick's target
            # turns no faster than the board can. t1's rides, started at rest, were commanded
            # the whole 0.5 rad/s from the first step and fell (docs/reward_audit.md, "A first
            # turning run (t1)"; t2 turns with "deck").
            "radius_speed": "command",
        }
        # The glide (`tasks.glide`, issue 15; off by default): where the board rolls fast
        # enough the left foot's swing lands on the deck behind the right one, and stays there
        # while it rolls no slower than `leave` below the command. The policy observes where its
        # foot stands and where its swing lands (`added_parts`), and acts around that cycle's
        # table; `glide_foot_surface` pays the foot on the surface the cycle wants it on.
        config.glide = {
            "enabled": False,
            # m/s above the command (cycle-mean deck speed; < 0: below it) to glide. At 0 g4
            # rode its deck just under the command, where the rule never glides, for 2 % of
            # the deck term (σ 0.02): −0.05 costs it 12 % to stay out of the glide
            "enter": -0.05,
            "leave": 0.15,       # m/s below it that ends a glide (choice: the deck loses
                                 # ~0.1 m/s² rolling, a glide of ~1.5 s)
            "deck_x": -0.23,     # m, the left sole behind the right one along the deck (2 cm
                                 # between them; a 0.8 m deck, its rear axle 0.18 m behind centre)
            "rise": 0.05,        # m, the pelvis above the home stance's height on two legs
            "deck_y": 0.01,      # m, the left sole to the left of the right one's line
            "shift": 0.06,       # m, the pelvis towards the deck foot there (`glide.deck_pelvis`)
            "clearance": 0.08,   # m, a swing to or from the deck above the deck top
            # of the training episodes the rule may glide in (drawn per episode; eval: all):
            # the rest push every cycle, so a rider learning the glide keeps its push
            "share": 1.0,
        }
        # What `deck_roll` charges the roll from (choice): "level", or "turn", the lean whose
        # steer turns the board at the commanded yaw rate at the commanded speed
        # (`Skate.turn_lean`). A 2 m turn needs ~5° (our trucks' λ = 45°), which "level" charges
        # like the slow lean creep the term was made for.
        config.reward.deck_roll_reference = "level"
        # m the right foot's centre stands ahead of the deck's centre at the start (choice):
        # between the trucks, where both axles carry the rider alike and the board holds a
        # CoM ~7 cm beside its line before a wheel lifts, not ~4 cm as from the front bolts
        # (0.08, runs before r52; `models.scene.RIGHT_FOOT_ON_DECK_X`).
        config.deck_foot_ahead = 0.0
        config.on_deck = {
            "margin_xy": 0.03,       # m the sole centre may overhang the deck outline
            "max_height": 0.03,      # m of sole above the grip tape still counted as on deck
            "max_off_time": 0.3,     # s off the deck that ends the episode (choice: shorter
                                     # than a push, longer than one bounce of the foot)
            "flat_tolerance": 0.1,   # rad between sole and deck normals still counted as flat
        }
        return config

    @staticmethod
    def foot_moved_on_deck(config) -> float:
        """m the right foot stands further ahead on the deck than the scene's keyframe has it."""
        from skaterl.models import scene as scenes
        return config.deck_foot_ahead - scenes.RIGHT_FOOT_ON_DECK_X

    @classmethod
    def configure_model(cls, model, config) -> None:
        """Moves the deck of the `home` keyframe along its length so that the right foot's
        centre stands `config.deck_foot_ahead` m ahead of the deck's centre."""
        x = model.jnt_qposadr[model.joint(board.DECK_JOINT).id]
        model.key_qpos[model.key("home").id, x] -= cls.foot_moved_on_deck(config)

    def __init__(self, config, default_pose, joint_low, joint_high, robot_weight: float):
        super().__init__(config, default_pose, joint_low, joint_high, robot_weight)
        self.push_window = config.gait.push_window   # saved configs: tasks.config.PREDATED
        from skaterl.models import scene as scenes
        x, y = scenes.right_sole_on_deck_at_home()
        self.right_foot_placement = (x + self.foot_moved_on_deck(config), y)
        if self.push_window not in reference.WINDOWS:
            task_config.fail("gait.push_window", self.push_window,
                             f"choose one of {', '.join(reference.WINDOWS)}")
        stance = scenes.balanced_stance(self.scene)
        self.right_sole_home_y = float(stance.right_sole_xy[1])
        half_gap = (stance.left_sole_xy[1] - stance.right_sole_xy[1]) / 2
        if not 0 <= config.gait.weight_shift <= half_gap:
            task_config.fail("gait.weight_shift", config.gait.weight_shift,
                             f"must be in [0, {half_gap:.2f}] m (0: the pelvis between the "
                             f"soles, {half_gap:.2f}: over the deck foot)")
        if not 0 <= config.gait.stance_shift <= 1:
            task_config.fail("gait.stance_shift", config.gait.stance_shift,
                             "must be in [0, 1] of the weight shift (0: between the soles "
                             "while both push, 1: over the deck foot all the cycle)")
        self.reference = None
        if self.reference_name == "push":
            g = config.gait
            try:
                self.reference = reference.Reference.push(
                    stance, g.double_support, g.single_support, self.push_window,
                    g.weight_shift, g.swing_rise, g.swing_roll, g.stance_shift)
            except ValueError as e:   # the stance IK: a sole out of reach or a joint limit
                task_config.fail("gait.weight_shift / swing_rise / swing_roll",
                                 (g.weight_shift, g.swing_rise, g.swing_roll),
                                 f"the push cannot reach: {e}")
            if config.glide.enabled:
                self.reference = dataclasses.replace(self.reference, glide=_glide_tables(
                    stance, config))

    @classmethod
    def gait_schedule(cls, config) -> gait.GaitSchedule:
        """Both feet down, then the left foot pushes and swings; the right foot always down."""
        g = config.gait
        return gait.GaitSchedule(period=g.double_support + g.single_support, relax=g.relax,
                                 swing={"left": (g.double_support,
                                                 g.double_support + g.single_support)})

    @classmethod
    def reward_terms(cls) -> dict[str, RewardTerm]:
        walking = walking_reward_terms()
        for name, scale in WALKING_SCALES.items():
            walking[name] = RewardTerm(walking[name].func, scale, walking[name].inputs)
        return {**walking, **_skate_terms()}

    @classmethod
    def observation_parts(cls) -> list[ObsPart]:
        return super().observation_parts() + [ObsPart("deck_pos", 3, "position", "deck_pos"),
                                              ObsPart("deck_linvel", 3, "velocity", "deck_vel"),
                                              ObsPart("deck_angvel", 3, "velocity", "deck_vel")]

    def added_parts(self) -> list[ObsPart]:
        """`Task.added_parts`, then with `glide.enabled` the glide's state: the left foot's
        stance on the deck, its swing landing on it (0 or 1 each)."""
        return super().added_parts() + ([ObsPart("glide", 2, "command")]
                                        if self.config.glide.enabled else [])

    def observe_added(self, r, info, noised, xp):
        out = super().observe_added(r, info, noised, xp)
        if self.config.glide.enabled:
            out.append(xp.stack([info["glide_on"], info["glide_next"]]).astype(xp.float32))
        return out

    def validate(self):
        c = self.config
        if not c.reward.deck_tracking_average_s >= 0:
            task_config.fail("reward.deck_tracking_average_s", c.reward.deck_tracking_average_s,
                             "must be ≥ 0 s (0: the instantaneous velocity)")
        if not c.reward.pelvis_beside_sigma > 0:
            task_config.fail("reward.pelvis_beside_sigma", c.reward.pelvis_beside_sigma,
                             "must be > 0 m²")
        if not c.reward.right_foot_placement_sigma > 0:
            task_config.fail("reward.right_foot_placement_sigma",
                             c.reward.right_foot_placement_sigma, "must be > 0 m²")
        if not c.reward.com_over_deck_sigma > 0:
            task_config.fail("reward.com_over_deck_sigma", c.reward.com_over_deck_sigma,
                             "must be > 0 m²")
        lead_max = c.gait.double_support / 2
        if not 0 <= c.reward.com_over_deck_lead <= lead_max:
            task_config.fail("reward.com_over_deck_lead", c.reward.com_over_deck_lead,
                             f"must be in [0, {lead_max:g}] s (half the double support)")
        reach = board.DEFAULT.deck_length / 2 - reemc.FOOT_BOX_HALF[2]
        if not abs(c.deck_foot_ahead) <= reach:
            task_config.fail("deck_foot_ahead", c.deck_foot_ahead,
                             f"must be in [{-reach:g}, {reach:g}] m: the right foot on the deck")
        rule = c.com_off_deck_ends_episode
        if not rule.distance > 0:
            task_config.fail("com_off_deck_ends_episode.distance", rule.distance,
                             "must be > 0 m")
        if not 0 <= rule.share <= 1:
            task_config.fail("com_off_deck_ends_episode.share", rule.share,
                             "must be in [0, 1] of the training episodes")
        if not c.reward.deck_tracking_sigma > 0:
            task_config.fail("reward.deck_tracking_sigma", c.reward.deck_tracking_sigma,
                             "must be > 0")
        if not c.reward.deck_yaw_sigma_factor > 0:
            task_config.fail("reward.deck_yaw_sigma_factor", c.reward.deck_yaw_sigma_factor,
                             "must be > 0 (× reward.deck_tracking_sigma)")
        if not c.reward.turn_lean_factor > 0:
            task_config.fail("reward.turn_lean_factor", c.reward.turn_lean_factor,
                             "must be > 0 (× the trucks' lean for the turn)")
        task_config.check_range("heading.target_offset", c.heading.target_offset)
        for key in ("gain", "gain_at_rest", "max_yaw_rate"):
            if not c.heading[key] >= 0:
                task_config.fail(f"heading.{key}", c.heading[key], "must be ≥ 0")
        task_config.check_range("heading.turn_rate", c.heading.turn_rate)
        if max(abs(x) for x in c.heading.turn_rate) > c.heading.max_yaw_rate:
            task_config.fail("heading.turn_rate", c.heading.turn_rate,
                             f"must lie within ±heading.max_yaw_rate ({c.heading.max_yaw_rate} "
                             "rad/s), the largest yaw rate the policy is commanded")
        if not c.heading.gain_speed > 0:
            task_config.fail("heading.gain_speed", c.heading.gain_speed,
                             "must be > 0 m/s, the speed from which the gain is heading.gain")
        if not c.heading.min_turn_radius >= 0:
            task_config.fail("heading.min_turn_radius", c.heading.min_turn_radius,
                             "must be ≥ 0 m (0: no bound)")
        if c.heading.radius_speed not in RADIUS_SPEEDS:
            task_config.fail("heading.radius_speed", c.heading.radius_speed,
                             f"choose one of {', '.join(RADIUS_SPEEDS)}")
        if c.reward.deck_roll_reference not in DECK_ROLL_REFERENCES:
            task_config.fail("reward.deck_roll_reference", c.reward.deck_roll_reference,
                             f"choose one of {', '.join(DECK_ROLL_REFERENCES)}")
        if c.reward.scales.get("glide_foot_surface", 0.0) != 0.0 and not c.glide.enabled:
            task_config.fail("reward.scales.glide_foot_surface",
                             c.reward.scales.glide_foot_surface,
                             "pays the glide's left foot: 0 without glide.enabled")
        if c.glide.enabled and self.reference is None:
            task_config.fail("glide.enabled", True, "a glide acts around the push's reference "
                             "(set reference = push)")
        if not c.glide.leave >= 0:
            task_config.fail("glide.leave", c.glide.leave, "must be ≥ 0 m/s")
        if not c.glide.enter >= -c.glide.leave:
            task_config.fail("glide.enter", c.glide.enter,
                             f"must be ≥ −glide.leave ({-c.glide.leave:g} m/s): a glide entered "
                             "must not end at once")
        if not 0 <= c.glide.share <= 1:
            task_config.fail("glide.share", c.glide.share, "must be in [0, 1] of the episodes")
        if not 0 <= c.heading.hold_share <= 1:
            task_config.fail("heading.hold_share", c.heading.hold_share,
                             "must be in [0, 1] of the episodes")
        if c.reward.left_swing_speed_touching not in SWING_SPEED_TOUCHING:
            task_config.fail("reward.left_swing_speed_touching",
                             c.reward.left_swing_speed_touching,
                             f"choose one of {', '.join(SWING_SPEED_TOUCHING)}")
        if not 0 <= c.reward.left_load_share_max <= 1:
            task_config.fail("reward.left_load_share_max", c.reward.left_load_share_max,
                             "must be in [0, 1] of the soles' load")
        if not 0 < c.reward.contact_full_force_share <= 1:
            task_config.fail("reward.contact_full_force_share", c.reward.contact_full_force_share,
                             "must be in (0, 1] of the robot's weight")

    # -- episode state -----------------------------------------------------------------------
    def sample_episode(self, rng):
        import jax
        import jax.numpy as jnp
        h = self.config.heading
        k_target, k_turn, k_hold = jax.random.split(rng, 3)
        return {"off_deck_steps": jnp.zeros((), jnp.int32), "on_deck": jnp.ones((), bool),
                "heading_target": jax.random.uniform(k_target, minval=h.target_offset[0],
                                                     maxval=h.target_offset[1]),
                "turn_rate": self._draw_turn(k_turn, k_hold),
                **self.deck_history_start(jnp), **self.glide_start(jnp, rng)}

    def _draw_turn(self, k_turn, k_hold):
        """The joystick's turn rate (rad/s): uniform in `heading.turn_rate`, 0 (a heading
        hold) in a `heading.hold_share` of the draws."""
        import jax
        import jax.numpy as jnp
        h = self.config.heading
        turn = jax.random.uniform(k_turn, minval=h.turn_rate[0], maxval=h.turn_rate[1])
        return jnp.where(jax.random.uniform(k_hold) < h.hold_share, 0.0, turn)

    def redraw_with_command(self, rng, info) -> dict:
        """With `heading.turn_with_command`, a new joystick turn with each new command; the
        heading target turns on from where it is."""
        if not self.config.heading.turn_with_command:
            return {}
        import jax
        return {"turn_rate": self._draw_turn(*jax.random.split(rng))}

    def episode_state(self, xp=np):
        return {"off_deck_steps": xp.zeros((), xp.int32), "on_deck": xp.ones((), bool),
                "heading_target": xp.zeros(()), "turn_rate": xp.zeros(()),
                **self.deck_history_start(xp), **self.glide_start(xp)}

    def glide_start(self, xp, rng=None) -> dict:
        """The glide's state at an episode's start: the left foot on the ground, pushing; and
        whether the rule may glide in it (a `glide.share` of training's episodes, drawn from
        `rng`; every episode without one)."""
        if not self.config.glide.enabled:
            return {}
        allowed = xp.ones((), bool)
        if rng is not None:
            import jax
            allowed = jax.random.uniform(jax.random.fold_in(rng, 7)) < self.config.glide.share
        return {"glide_on": xp.zeros((), xp.float32), "glide_next": xp.zeros((), xp.float32),
                "glide_allowed": allowed}

    def glide_combo(self, info, xp):
        """The step's cycle (`glide.COMBOS` index; 0, the push, without a glide)."""
        if not self.config.glide.enabled:
            return None
        return glide.combo_index(info["glide_on"], info["glide_next"], xp)

    def deck_history_start(self, xp) -> dict:
        """The deck term's velocity window at an episode's start: standing still."""
        return {"deck_velocity_history": xp.zeros((self.deck_tracking_window, 2))}

    def track(self, r, info, xp):
        """The deck's xy velocity in the heading frame, this step's first, over the last
        `reward.deck_tracking_average_s` (a window of whole control steps; the deck term scores
        its mean); the heading target turned on by one step of the joystick's turn rate."""
        velocity = to_heading(r.task["deck_linvel"], r.yaw, xp)[:2]
        history = xp.concatenate([velocity[None], info["deck_velocity_history"][:-1]])
        out = {"deck_velocity_history": history,
               "heading_target": info["heading_target"] + self.joystick_turn(info, xp) * self.dt}
        if self.config.glide.enabled:
            # the clock at the step's end; `glide.update` decides on its crossings
            before = xp.mod(info["phase"] - self.dt / self.schedule.period, 1.0)
            out["glide_on"], out["glide_next"] = glide.update(
                info["glide_on"], info["glide_next"], before, info["phase"],
                history[:, 0].mean(), info["command"][0], self.config, xp,
                info["glide_allowed"])
        return out

    @property
    def deck_tracking_window(self) -> int:
        """Control steps the deck term's velocity is averaged over (≥ 1)."""
        return max(1, int(round(self.config.reward.deck_tracking_average_s / self.dt)))

    # -- shared by the JAX task and the deploy runner ----------------------------------------
    def read_task(self, s, xp):
        site = board.DECK_SITE
        return {"deck_pos": s(f"{site}_framepos"), "deck_quat": s(f"{site}_framequat"),
                "deck_linvel": s(f"{site}_framelinvel"), "deck_angvel": s(f"{site}_frameangvel"),
                "right_sole_quat": s("right_sole_framequat")}

    def observe_task(self, r, noised, xp):
        d = r.task
        return [noised("deck_pos", to_heading(d["deck_pos"] - r.base_pos, r.yaw, xp)),
                noised("deck_linvel", to_heading(d["deck_linvel"], r.yaw, xp)),
                noised("deck_angvel", to_heading(d["deck_angvel"], r.yaw, xp))]

    def privileged(self, r, xp):
        """The shared parts, then the deck's roll and pitch (× 10, rad) and the CoM beside the
        deck centre's line (× 10, m): what the trucks hold, which the policy only infers."""
        deck_roll, deck_pitch, deck_yaw = roll_pitch_yaw(r.task["deck_quat"], xp)
        return super().privileged(r, xp) + [xp.stack([deck_roll, deck_pitch]) * 10.0,
                                            com_beside_deck(r, xp, deck_yaw)[None] * 10.0]

    def action_offset(self, info, xp):
        """The push (`tasks.reference`) at the phase this control step ends at and the
        commanded speed, faded in from the episode's start."""
        if self.reference is None:
            return 0.0
        phase = gait.advance(info["phase"], self.dt, self.schedule.period, xp)
        elapsed = (info["task_steps"] + 1) * self.dt
        return self.reference.offset(phase, info["command"][0], xp, elapsed,
                                     self.glide_combo(info, xp))

    def pelvis_target(self, info, xp):
        """The push's pelvis pose (rise m, roll rad) at the step's clock and command."""
        if self.reference is None:
            return super().pelvis_target(info, xp)
        return self.reference.pelvis_pose(info["phase"], info["command"][0], xp,
                                          self.glide_combo(info, xp))

    def pelvis_beside_target(self, info, xp):
        """m the push stands the pelvis from the right sole across the heading frame at the
        step's clock and command (`Reference.pelvis_beside`); the home stance's without one."""
        if self.reference is None:
            return xp.asarray(-self.right_sole_home_y, xp.float32)
        return self.reference.pelvis_beside(info["phase"], info["command"][0], xp,
                                            self.glide_combo(info, xp))

    def swing(self, info, xp):
        """`Task.swing`, the left foot in stance all through a glide's cycle (`glide.COMBOS`
        "deck → deck": no swing)."""
        out = super().swing(info, xp)
        combo = self.glide_combo(info, xp)
        if combo is None:
            return out
        return xp.stack([xp.where(combo == 2, -1.0, out[0]), out[1]])

    def deep_in_swing(self, info, foot, margin, scale, elapsed, xp):
        """`Task.deep_in_swing`, never in a glide's cycle (the foot stays on the deck)."""
        deep = super().deep_in_swing(info, foot, margin, scale, elapsed, xp)
        combo = self.glide_combo(info, xp)
        return deep if combo is None or foot != "left" else deep & (combo != 2)

    def swing_scale(self, info, xp):
        """The curriculum's scale × the left swing's stretch at the commanded speed (`reach`)."""
        g = self.config.gait
        return super().swing_scale(info, xp) * reference.swing_stretch(
            info["command"][0], g.double_support, g.single_support, self.push_window, xp)

    def assist_error(self, r, info, xp):
        """The whole-body CoM beside the deck centre's line (`com_beside_deck`) and its rate
        over the deck's, across the deck's heading, weighted by the left swing's indicator
        (0 in the double support, 1 in the swing): the assist holds the rider over the deck
        while it stands on one foot, and leaves the push's weight between the feet alone."""
        deck_yaw = roll_pitch_yaw(r.task["deck_quat"], xp)[2]
        com_linvel = to_heading(r.com_linvel_heading, -r.yaw, xp)      # back to the world
        rate = to_heading(com_linvel - r.task["deck_linvel"], deck_yaw, xp)[1]
        across = xp.stack([-xp.sin(deck_yaw), xp.cos(deck_yaw)])
        weight = xp.clip((self.swing(info, xp)[0] + 1.0) / 2.0, 0.0, 1.0)
        return com_beside_deck(r, xp, deck_yaw), rate, across, weight

    def heading_gain(self, speed, xp):
        """(rad/s) per rad of heading error at a commanded speed (m/s): `heading.gain` from
        `heading.gain_speed` up, rising linearly below it to `heading.gain_at_rest` at 0."""
        h = self.config.heading
        below = 1.0 - xp.minimum(xp.abs(speed) / h.gain_speed, 1.0)
        return h.gain + (h.gain_at_rest - h.gain) * below

    def turn_top(self, info, xp):
        """The largest yaw-rate command this step (rad/s): `heading.max_yaw_rate`, held within
        the `heading.radius_speed` speed over `heading.min_turn_radius` where that is > 0."""
        h = self.config.heading
        if not h.min_turn_radius > 0:
            return h.max_yaw_rate
        speed = (info["command"][0] if h.radius_speed == "command"
                 else info["deck_velocity_history"][:, 0].mean())
        return xp.minimum(h.max_yaw_rate, xp.abs(speed) / h.min_turn_radius)

    def joystick_turn(self, info, xp, top=None):
        """The joystick's turn rate the heading target turns at and the command feeds forward:
        `info["turn_rate"]`, held within `turn_top` (`top`, where the caller has it) where
        `heading.radius_speed` is "deck"."""
        if self.config.heading.radius_speed == "command":
            return info["turn_rate"]
        top = self.turn_top(info, xp) if top is None else top
        return xp.clip(info["turn_rate"], -top, top)

    def steer(self, r, info, xp):
        """ψ̇_cmd = clip(ψ̇_turn + gain · wrap(ψ_target − ψ_deck), ±max): the board holds its
        heading, or turns at the joystick's rate ψ̇_turn (`joystick_turn`) while its target
        turns with it (`track`); the gain as `heading_gain` at the commanded speed, the bound
        `turn_top`."""
        _, _, deck_yaw = roll_pitch_yaw(r.task["deck_quat"], xp)
        top = self.turn_top(info, xp)
        yaw_rate = heading_yaw_rate_command(info["heading_target"], deck_yaw,
                                            self.heading_gain(info["command"][0], xp), top, xp,
                                            self.joystick_turn(info, xp, top))
        return xp.concatenate([info["command"][:2], xp.asarray(yaw_rate)[None]])

    def roll_reference(self, r, info, xp):
        """The deck roll (rad) the deck-roll term charges from: `turn_lean` of the command; with
        `shoves.free_roll`, within `shoves.free_yaw_s` of the last shove, the lean of the
        board's own turn (its yaw rate at its speed), so that the lean that steers the board
        under the CoM costs nothing there, as the yaw-rate terms let its turn be. Without it a
        shoved rider is charged for the lean that would catch it: 12° of roll, a 0.46 rad/s
        turn at 0.4 m/s, costs 0.09 a step, half of one (docs/reward_audit.md, "Shoves one
        at a time")."""
        lean = self.turn_lean(info["command"], xp)
        steps = task_config.shove_window_steps(self.config, "free_yaw_s")
        if not (steps and self.config.shoves.get("free_roll", False)):
            return lean
        deck = r.task
        own = self.lean_for_turn(deck["deck_angvel"][2],
                                 xp.linalg.norm(deck["deck_linvel"][:2]), xp)
        return xp.where(info["shove_age"] < steps, own, lean)

    def lean_for_turn(self, yaw_rate, speed, xp):
        """The deck roll (rad, > 0 right edge down) that turns the board at `yaw_rate` at
        `speed`: the trucks' law (`SkateboardSpec.lean_for_turn`, a left turn leans left)
        × `reward.turn_lean_factor`."""
        return -self.config.reward.turn_lean_factor * board.DEFAULT.lean_for_turn(
            yaw_rate, speed, xp)

    def turn_lean(self, command, xp):
        """The deck roll (rad, > 0 right edge down, as `roll_pitch_yaw`'s) whose steer turns
        the board at the command's yaw rate at its speed (`lean_for_turn`): a left turn leans
        left. 0 for `reward.deck_roll_reference` "level"."""
        if self.config.reward.deck_roll_reference == "level":
            return 0.0
        return self.lean_for_turn(command[2], command[0], xp)

    def left_foot_surfaces(self, r, xp):
        """(on the deck, on the ground) of the left sole: judged on the deck as the right one
        is (`sole_on_deck`), else down on the ground."""
        d = r.task
        on_deck = sole_on_deck(r.sole_pos[0], r.foot_force[0], d["deck_pos"], d["deck_quat"],
                               self.config.on_deck, self.config.contact_force, xp)
        return on_deck, (r.foot_force[0] > self.config.contact_force) & ~on_deck

    def right_foot_on_deck(self, r, xp):
        d = r.task
        return sole_on_deck(r.sole_pos[1], r.foot_force[1], d["deck_pos"], d["deck_quat"],
                            self.config.on_deck, self.config.contact_force, xp)

    def task_termination(self, r, info, xp):
        on_deck = self.right_foot_on_deck(r, xp)
        off = xp.where(on_deck, 0, info["off_deck_steps"] + 1)
        return off > self.max_off_deck_steps, {"off_deck_steps": off, "on_deck": on_deck}

    @property
    def max_off_deck_steps(self) -> int:
        """Control steps the right foot may be off the deck; one more ends the episode."""
        return int(round(self.config.on_deck.max_off_time / self.dt))

    def training_termination(self, r, info, in_contact, xp):
        """`com_off_deck_ends_episode`: the CoM beyond `distance` of the deck's line while the
        left foot is up in a swing that began in this episode (`info` as the swing rule's in
        `tasks.base`: its clock at the step's end, `task_steps` the steps before it)."""
        rule = self.config.com_off_deck_ends_episode
        if not rule.enabled:
            return None, {}
        elapsed = (info["task_steps"] + 1) * self.dt
        swinging = gait.deep_in_swing(self.schedule, "left", info["phase"], 0.0, xp,
                                      self.swing_scale(info, xp), elapsed)
        out = xp.abs(com_beside_deck(r, xp)) > rule.distance
        ended = swinging & ~in_contact[0] & out & (info["rule_draw"] < rule.share)
        return ended, {"com_off_deck_end": ended.astype(xp.float32)}

    def training_metric_names(self):
        return ("com_off_deck_end",) if self.config.com_off_deck_ends_episode.enabled else ()

    def com_over_deck_window(self, info, xp):
        """Where `com_over_deck` pays: the left foot's swing and `reward.com_over_deck_lead` s
        before it."""
        return gait.within_swing(self.schedule, "left", info["phase"],
                                 self.config.reward.com_over_deck_lead, xp,
                                 self.swing_scale(info, xp))

    def foot_speed(self, r, swing, xp=None, info=None):
        """The right foot over the deck (it stands there); the left foot over the ground in
        stance (a planted push foot is still; a scuffing one is not) and over the deck in swing
        (a foot carried along by the board is not swinging), 0 there while it touches down
        (`reward.left_swing_speed_touching`); in a stance on the deck (a glide's) over the
        deck."""
        over_ground = super().foot_speed(r, swing, xp)
        xp = xp or frames._jnp()
        over_deck = xp.linalg.norm(r.sole_linvel - r.task["deck_linvel"], axis=-1)
        swinging = over_deck[0]
        if self.config.reward.left_swing_speed_touching == "zero":
            swinging = xp.where(r.foot_force[0] > self.config.contact_force, 0.0, swinging)
        stance = over_ground[0]
        if info is not None and self.config.glide.enabled:
            stance = xp.where(info["glide_on"] > 0.5, over_deck[0], stance)
        left = xp.where(swing[0] > 0, swinging, stance)
        right = (over_deck[1] if self.config.reward.right_foot_speed_relative_to_deck
                 else over_ground[1])
        return xp.stack([left, right])

    def task_metrics(self, r, info, xp):
        d = r.task
        deck_roll, _, deck_yaw = roll_pitch_yaw(d["deck_quat"], xp)
        speed = to_heading(d["deck_linvel"], deck_yaw, xp)[0]
        flat = sole_flat_on_deck(d["right_sole_quat"], d["deck_quat"],
                                 self.config.on_deck.flat_tolerance, xp)
        f32 = xp.float32
        # the right sole and the pelvis in the deck's frame
        sole, pelvis = frames.in_deck_frame(xp.stack([r.sole_pos[1], r.base_pos]),
                                            d["deck_pos"], d["deck_quat"], xp)
        placed = sole[:2]
        # the left sole on the deck (a glide's), as the right one is judged; else on the ground
        left_on_deck, left_on_ground = self.left_foot_surfaces(r, xp)
        glide_state = ({"glide_on": info["glide_on"], "glide_next": info["glide_next"]}
                       if self.config.glide.enabled else {})
        return {"deck_speed": speed,
                "left_foot_on_deck": left_on_deck.astype(f32),
                "left_foot_on_ground": left_on_ground.astype(f32),
                **glide_state,
                "deck_speed_error": xp.abs(speed - info["command"][0]),
                "right_foot_drift": xp.linalg.norm(placed - xp.asarray(
                    self.right_foot_placement)),
                "right_foot_on_deck": info["on_deck"].astype(f32),
                "right_foot_flat": (flat & info["on_deck"]).astype(f32),
                "deck_x": d["deck_pos"][0], "deck_y": d["deck_pos"][1],
                "right_foot_slip": xp.linalg.norm(d["deck_linvel"][:2] - r.sole_linvel[1, :2]),
                "heading": deck_yaw, "deck_yaw_rate": d["deck_angvel"][2], "deck_roll": deck_roll,
                # the joystick's turn rate and the yaw rate the policy is commanded
                "turn_rate": info["turn_rate"], "yaw_rate_command": info["command"][2],
                # m the pelvis stands beside the deck's centre line, + towards the push foot, in
                # the deck's frame (it tilts with the deck's roll)
                "pelvis_beside_deck": pelvis[1],
                "com_beside_deck": com_beside_deck(r, xp, deck_yaw),
                # share of the soles' load on the deck foot: 1 while the left foot is up
                "deck_foot_load": r.foot_force[1] / xp.maximum(r.foot_force[0] + r.foot_force[1],
                                                               1.0)}

    # -- per episode -------------------------------------------------------------------------
    def _glide_metrics(self, records, alive, swing) -> dict:
        """With a glide: the share of the time its stance on the deck is commanded, and of the
        left foot's commanded stance the share it stands on the surface the cycle wants."""
        if "glide_on" not in records:
            return {}
        from skaterl.tasks import metrics as M
        on = records["glide_on"] > 0.5
        stance = (swing < 0) * alive
        right = np.where(on, records["left_foot_on_deck"], records["left_foot_on_ground"])
        return {"glide_share": M.masked_mean(on * (swing < 0), alive),
                "surface_agreement": M.masked_mean(right, stance)}

    def episode_metrics(self, records, alive, terminated, dt):
        """The common row plus the ride: deck speed against the command (after the first
        cycle), clock agreement, pushes and air time of the left foot, heading drift, slip,
        and where the pelvis stands in the swing."""
        from skaterl.tasks import metrics as M
        period = self.schedule.period
        after_push = M.after_first_cycle(alive, dt, period)
        lengths = alive.sum(axis=1).astype(int)
        speed, command = records["deck_speed"], records["command_speed"]
        # the deck's speed over the last cycle: a push swings it within each cycle (faster in
        # the push, slower in the swing), which the speed at each step counts as error
        cycle_steps = int(round(period / dt))
        cycle_speed = M.trailing_mean(speed, cycle_steps)
        # and its turn over the last cycle: each push and swing yaws the board back and forth
        # (t3 turning at 0.25 rad/s: 0.08 rad/s off a step, 0.01 over a cycle), which the yaw
        # rate at each step counts as error; a turn's radius is the cycle's
        cycle_yaw = M.trailing_mean(records["deck_yaw_rate"], cycle_steps)
        on_deck = records["right_foot_on_deck"]
        left, swing = records["left_foot_contact"], records["left_swing"]
        touchdowns = M.touchdowns(left > 0.5, int(round(M.TOUCHDOWN_AIR_TIME / dt))) * alive
        cycles = np.maximum(lengths * dt / period, 1e-9)
        heading = np.unwrap(records["heading"], axis=1)
        turned = np.abs(M.last(heading, alive) - heading[:, 0])
        distance = np.hypot(M.last(records["deck_x"], alive) - records["deck_x"][:, 0],
                            M.last(records["deck_y"], alive) - records["deck_y"][:, 0])
        agreement = M.per_world_mean(M.clock_agreement(left, swing), after_push)
        air, longest_air = M.air_time_per_swing(left, swing, after_push, dt)
        # Where the pelvis stands in the swing: over the deck foot (~0 m) on one leg; between
        # the feet (~0.1 m, the home stance's 0.12) a rider that catches itself on the left foot.
        in_swing = after_push * (swing > 0.5)
        beside = M.per_world_mean(records["pelvis_beside_deck"], in_swing)
        # The CoM in the swing: within a few cm of the deck's centre line, the trucks hold it
        com = M.per_world_mean(records["com_beside_deck"], in_swing)
        # How an episode that ended did: the off-deck rule ended it (the right foot off the
        # deck for longer than `on_deck.max_off_time`, `task_termination`), else it fell over.
        off_deck_end = terminated & (M.trailing_run(1.0 - on_deck, alive)
                                     > self.max_off_deck_steps)
        per_episode = {
            "episode_s": lengths * dt,
            "mean_deck_speed_mps": M.per_world_mean(speed, after_push),
            "speed_error_mps": M.per_world_mean(np.abs(speed - command), after_push),
            "cycle_speed_error_mps": M.per_world_mean(np.abs(cycle_speed - command), after_push),
            "clock_agreement": agreement,
            "touchdowns_per_cycle": touchdowns.sum(axis=1) / cycles,
            "air_time_per_swing_s": air,
            "heading_drift_deg_per_10m": np.degrees(turned) * 10.0 / np.maximum(distance, 1.0),
            "right_foot_drift_m": M.last(records["right_foot_drift"], alive),
            "pelvis_beside_deck_in_swing_m": beside,
            "com_beside_deck_in_swing_m": com,
            # the board's turn against the joystick's (0: heading hold), and its lean
            "yaw_rate_error_radps": M.per_world_mean(
                np.abs(records["deck_yaw_rate"] - records["turn_rate"]), after_push),
            "cycle_yaw_rate_error_radps": M.per_world_mean(
                np.abs(cycle_yaw - records["turn_rate"]), after_push),
            "deck_yaw_rate_radps": M.per_world_mean(records["deck_yaw_rate"], after_push),
            "deck_roll_deg": M.per_world_mean(np.degrees(np.abs(records["deck_roll"])),
                                              after_push),
            # the servos' mechanical work per metre the deck rolled (J/m): what a glide saves
            "energy_per_metre_J": (np.sum(records["mech_power"] * alive, axis=1) * dt
                                   / np.maximum(M.path_length(records["deck_x"],
                                                              records["deck_y"], alive), 0.1)),
        }
        return {
            **M.common(records, alive, terminated, dt),
            "clock_agreement": float(np.mean(agreement)),
            "air_time_per_swing_s": float(np.mean(air)),
            "longest_air_per_swing_s": float(np.mean(longest_air)),
            "heading_drift_deg_per_10m": float(np.mean(per_episode["heading_drift_deg_per_10m"])),
            "right_foot_drift_m": float(np.mean(per_episode["right_foot_drift_m"])),
            "pelvis_beside_deck_in_swing_m": float(np.mean(beside)),
            "com_beside_deck_in_swing_m": float(np.mean(com)),
            "yaw_rate_error_radps": float(np.mean(per_episode["yaw_rate_error_radps"])),
            "cycle_yaw_rate_error_radps": float(np.mean(
                per_episode["cycle_yaw_rate_error_radps"])),
            "deck_yaw_rate_radps": float(np.mean(per_episode["deck_yaw_rate_radps"])),
            "deck_roll_deg": float(np.mean(per_episode["deck_roll_deg"])),
            "energy_per_metre_J": float(np.mean(per_episode["energy_per_metre_J"])),
            # a glide's share: both soles on the deck
            "both_feet_on_deck_share": M.masked_mean(records["left_foot_on_deck"] * on_deck,
                                                     alive),
            # the share of episodes the off-deck rule ended (the rest of 1 − survival ended
            # otherwise: fell over, a joint at its limit, a diverged world)
            "ended_off_deck_share": float(np.mean(off_deck_end)),
            "deck_speed_p5_p95_mps": [float(np.quantile(per_episode["mean_deck_speed_mps"], q))
                                      for q in (0.05, 0.95)],
            **self._glide_metrics(records, alive, swing),
            "per_episode": {k: [round(float(x), 4) for x in v] for k, v in per_episode.items()},
            "speed_error_mps": M.masked_mean(np.abs(speed - command), after_push),
            "cycle_speed_error_mps": M.masked_mean(np.abs(cycle_speed - command), after_push),
            "mean_deck_speed_mps": M.masked_mean(speed, after_push),
            "right_foot_on_deck": M.masked_mean(on_deck, alive),
            "right_foot_flat": M.masked_mean(records["right_foot_flat"], alive),
            "slip_distance_m": float(np.mean(np.sum(records["right_foot_slip"] * on_deck * alive,
                                                    axis=1) * dt)),
            "pushes_per_cycle": float(np.mean(touchdowns.sum(axis=1) / cycles)),
            "heading_drift_deg": float(np.degrees(np.mean(turned))),
            "distance_m": M.travelled(records["deck_x"], records["deck_y"], alive),
        }
