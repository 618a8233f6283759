"""The numbers every legged task shares, with where each comes from, and their validation.

Tags: (walking paper) Thibault et al. 2024; (skate paper) the skateboarding paper; (Barkour) the
MJX Barkour tutorial the walking paper names as a source; (Playground) MuJoCo Playground's
humanoid joysticks; (choice) ours, with the reason beside it.
"""

from __future__ import annotations

import math

import ml_collections
import numpy as np

from skaterl.models import scene
from skaterl.specs import reemc

# Domain-randomisation groups, each switched on and off by its `enabled` key.
RANDOMISATION_SWITCHES = ("friction", "robot_masses", "board_mass", "truck_stiffness",
                          "actuator_gains")


def base_config() -> ml_collections.ConfigDict:
    return ml_collections.ConfigDict({
        "ctrl_dt": 0.02,             # s, 50 Hz control (Barkour)
        "sim_dt": scene.SIM_DT,      # s, 4 physics steps per control step (models/scene.py)
        # MuJoCo's noslip post-processor (opt.noslip_iterations; 0: off). Its soft friction
        # lets a loaded sole creep under a steady sideways force: s32's deck foot creeps
        # ~4.5 mm/s across the grip tape at 0.2 m/s, 9 cm in 20 s, and off the deck; with 10
        # iterations 1 cm (docs/reward_audit.md, "The creep is MuJoCo's soft friction"). The
        # cpu and warp backends have it, mjx does not (refused). ~25 % more per physics step.
        "noslip_iterations": 0,
        "episode_length": 1000,      # control steps = 20 s (Barkour)
        "action_scale": 0.3,         # rad per unit action around the default pose (Barkour)
        # × action_scale per leg joint, in the joints' order (hip yaw, hip roll, hip pitch,
        # knee, ankle pitch, ankle roll): a joint's own reach and training noise, e.g. the
        # servo's effort / kp (pal_mjlab's rule; `bench/action_scales.py`). 1: all alike.
        "action_scale_factor": {"left": (1.0,) * 6, "right": (1.0,) * 6},
        "servo_force_limits": "urdf_v1",   # the leg servos' torque limits (SERVO_FORCE_LIMITS)
        "reference": "none",         # a motion the action is added to (`tasks.reference`)
        "gait": {"double_support": 0.35, "single_support": 0.75,   # s (walking paper)
                 "relax": 0.1},      # fraction of a segment used by each clock edge (Singh)
        # Training only (evaluation always runs the task itself): progress p goes linearly from
        # 0 to 1 between the two totals of env steps (all worlds) in `env_steps`. The swing is
        # swing_start + (1 − swing_start)·p of its length; the truck stiffness of each new
        # episode is multiplied by truck_stiffness_start^(1 − p). Both at 1.0: no curriculum.
        "curriculum": {"env_steps": (0, 0), "swing_start": 1.0, "truck_stiffness_start": 1.0},
        "command": {
            "lin_vel_x": (-0.3, 1.0),        # m/s (walking paper)
            "lin_vel_y": (-0.3, 0.3),        # m/s
            "yaw_rate": (-0.5, 0.5),         # rad/s
            "zero_probability": 0.1,         # share of standing commands (Playground)
            "resample_every": 500,           # control steps (Barkour)
            # Training only, off at adapt 0: each world's own top of `lin_vel_x`, from `start`
            # m/s, `adapt` m/s higher after a command it tracked (the reward term `term`'s mean
            # over the command ≥ `threshold`) and `adapt` lower after one it did not, judging
            # only commands held `min_seconds` or more (legged_gym's command curriculum, kept
            # per world as the assist's share is). Draws stay uniform from lin_vel_x[0].
            "curriculum": {"adapt": 0.0,          # m/s a command
                           "start": 0.4,          # m/s
                           "term": "linvel_tracking",
                           "threshold": 0.8,      # of the term's full score 1
                           "min_seconds": 3.5},
        },
        "obs_scales": {"yaw_rate": 0.25, "command": (2.0, 2.0, 0.25)},   # (walking paper)
        # (choice) The base's roll and pitch rates (the gyro's x and y, scaled and noised as
        # its yaw rate) appended at the end of the policy's observation; the walking paper's
        # observes the yaw rate alone, so the policy sees a shove's tip only as it tilts the
        # gravity vector. A run resumed with it turned on keeps its actor and critic: the new
        # inputs enter their first layers at zero weight (`train.checkpoint.load`).
        "observe_roll_pitch_rate": False,
        "noise": {                   # uniform ± level × scale (Playground humanoids)
            "enabled": True, "level": 1.0,
            "joint_pos": 0.03, "joint_vel": 1.5, "gravity": 0.05, "gyro": 0.2,
            "deck_pos": 0.02,        # m   (choice: a board tracker of a few cm)
            "deck_vel": 0.1,         # m/s, rad/s (choice)
        },
        "reward": {
            "scales": {},                    # each task's reward-term table fills it
            "tracking_sigma": 0.25,          # (m/s)², (rad/s)² (Barkour)
            "stand_still_command": 0.1,      # m/s below which r8 applies (walking paper)
            "foot_full_speed": 0.2,          # m/s where the swing-speed clock saturates (Singh)
            "contact_full_force_share": 0.5,   # × robot weight where the contact clock (r10)
                                               # saturates (Singh: m·g/2)
            "clip_at_zero": True,            # clip(Σ scale·term·dt, 0, ·) (Barkour)
            "contact_force_limit": 1500.0,   # N (walking paper r12)
            "phase_change_min_time": 0.1,    # s a foot must hold its contact state before r13
                                             # pays for a change (choice: without it a foot
                                             # tapping at the threshold farms r13)
            "base_height_target": 0.8,       # m (walking paper r17)
        },
        "contact_force": 20.0,       # N of sole force that counts as contact (choice: ~3 % of
                                     # the weight)
        "termination": {
            "min_base_height": 0.7,  # m (walking paper)
            "max_tilt": 1.0,         # rad of torso tilt that counts as falling (choice: ~57°,
                                     # past recovery for a 75 kg humanoid; Barkour uses 90°)
            "joint_limit_margin": 0.05,   # rad past a limit that ends the episode (choice:
                                          # MuJoCo's soft limits let joints dip in slightly)
        },
        # Training only (evaluation and deploy-sim always run the task itself): in a drawn
        # `share` of the training episodes, end one when a foot bears more than
        # `contact_force` deep inside a swing that began in it, from `grace` s after the
        # swing's start to `grace` s before its end (as legged-locomotion codes end an episode
        # on a forbidden contact). Off: such a touchdown only costs what the reward charges
        # (docs/reward_audit.md, "r16–r19").
        "swing_contact_ends_episode": {"enabled": False, "grace": 0.1, "share": 1.0},
        # Training only: the critic also sees what the policy does not (an asymmetric
        # actor-critic, as legged-locomotion codes train): the task's `Task.privileged`
        # physics (skate: the base's velocities, the soles' loads, the deck's roll and pitch,
        # the CoM beside the deck's line) and the episode's hidden draws (whether the assist
        # holds it and how much, whether the swing rule holds, the time to the next shove).
        # The policy and everything exported from it are unchanged. A run resumed with it
        # turned on keeps its critic: the new inputs enter its first layer at zero weight.
        "privileged_critic": False,
        # Training only, off at stiffness 0: a hand that holds the rider up while it learns
        # (assistive-force curricula of legged RL). Each control step, while the task's
        # `Task.assist_error` weighs in (skate: the left foot's swing), the robot's whole body
        # gets the impulse of a horizontal force F = −(stiffness·e + damping·ė) along the
        # task's direction, e the task's error (skate: the CoM beside the deck's centre line).
        # Whole until `env_steps[0]` env steps (all worlds), fading linearly to none at
        # `env_steps[1]`; or, with `adapt` > 0, each world's own share instead, from 1: `adapt`
        # less after an episode of `adapt_seconds` or more, `adapt` more after a shorter one
        # (a per-world curriculum, as terrain levels are). In a drawn `unaided` share of the
        # episodes the hand is off, and `adapt` leaves the level as it is. The policy does not
        # observe it.
        "assist": {"stiffness": 0.0,      # N/m
                   "damping": 0.0,        # N·s/m
                   "env_steps": (0, 0),
                   "adapt": 0.0,          # share an episode; 0: the env_steps schedule
                   "adapt_seconds": 5.0,
                   "unaided": 0.0},       # share of the episodes without it
        "reset": {"joint_noise": 0.02,    # rad uniform on leg joints (Playground uses 0.05)
                  "random_phase": True,   # start anywhere in the gait cycle (Singh)
                  # fractions of the cycle a random start phase is drawn from (training: the
                  # whole cycle; eval and deploy-sim: `Task.rest_start_phases`)
                  "phase_range": (0.0, 1.0)},
        "shoves": {"enabled": True,
                   "interval": (5.0, 10.0),   # s between shoves (Playground humanoids)
                   "speed": (0.1, 0.5),       # m/s base velocity change, random direction
                   # s after a shove in which the clock lets a swinging foot be: no clock pay
                   # or charge for where it is, no swing-contact rule, so a step that catches
                   # the rider costs nothing (0: the clock holds through shoves)
                   "free_foot_s": 0.0,
                   # the swing indicator the foot is scored with then: 0 lets it be, −1 scores
                   # it as in stance (the clock asks for the catch step), in [−1, 0]
                   "free_foot_indicator": 0.0,
                   # s after a shove in which the yaw-rate terms pay in full whatever the turn,
                   # so the rider may steer under its CoM, as a skater does (0: they hold)
                   "free_yaw_s": 0.0,
                   # (skate) and, in that window, the deck-roll term charges the roll from the
                   # lean of the board's own turn, not the commanded one's (`roll_reference`)
                   "free_roll": False},
        "domain_randomization": {
            "friction": {"enabled": True,
                         "ground": (0.5, 1.2),             # μ floor and soles (Playground 0.4–1.0)
                         "grip_tape": (1.0, 2.0),          # μ deck top (HUSKY ×0.8–2.0 of deck)
                         "wheel_rolling_scale": (0.8, 1.6)},   # × wheel friction loss (HUSKY)
            "robot_masses": {"enabled": True, "scale": (0.9, 1.1)},      # per link (Playground)
            "board_mass": {"enabled": True, "scale": (0.8, 1.2)},        # (choice: deck/wheel sets)
            "truck_stiffness": {"enabled": True,
                                "scale": (0.8, 1.5)},   # (choice: bushing hardness)
            "actuator_gains": {"enabled": True, "kp_scale": (0.9, 1.1)},   # per joint (choice)
        },
    })


# N·m each leg servo may give, by joint (hip yaw, hip roll, hip pitch, knee, ankle pitch,
# ankle roll), both legs alike (reemc.md §3b, §8a). "urdf_v1": PAL's URDF leg version v1, the
# [UW] robot's (the model's own, `specs.reemc`). "pal_mjlab": PAL's REEM-C MJCF for RL, by the
# skate paper's first author, which the paper's simulation may have shared; where its figures
# come from is not documented, and the knee's and hip pitch's are twice v1's.
SERVO_FORCE_LIMITS = {"urdf_v1": reemc.LEG_EFFORT_V1, "pal_mjlab": reemc.LEG_EFFORT_PAL_MJLAB}


def servo_force_limits(config) -> tuple[float, ...]:
    """The six limits `config.servo_force_limits` names; a ValueError naming it if unknown."""
    if config.servo_force_limits not in SERVO_FORCE_LIMITS:
        fail("servo_force_limits", config.servo_force_limits,
             f"must be one of {', '.join(SERVO_FORCE_LIMITS)}")
    return SERVO_FORCE_LIMITS[config.servo_force_limits]


def set_servo_force_limits(model, config) -> None:
    """Sets the leg servos' force ranges of a compiled MjModel to `config.servo_force_limits`
    (the task's model and deploy-sim's alike)."""
    limits = servo_force_limits(config)
    for name in reemc.LEG_JOINT_NAMES:
        effort = limits[int(name.split("_")[2]) - 1]       # leg_<side>_<1..6>_joint
        model.actuator(name.removesuffix("_joint")).forcerange[:] = (-effort, effort)


def set_solver_options(model, config) -> None:
    """Sets a compiled MjModel's solver options the config holds (`noslip_iterations`; the
    task's model and deploy-sim's alike)."""
    model.opt.noslip_iterations = config.noslip_iterations


def shove_window_steps(config, key: str) -> int:
    """Control steps after each shove of the `shoves.<key>` window (`free_foot_s`,
    `free_yaw_s`); 0 with shoves off or a config that predates the key."""
    if not config.shoves.enabled:
        return 0
    return int(round(config.shoves.get(key, 0.0) / config.ctrl_dt))


def fail(key: str, value, allowed: str):
    raise ValueError(f"config {key} = {value!r}: {allowed}")


def check_range(key: str, bounds, lower=-math.inf):
    if len(bounds) != 2 or not lower <= bounds[0] <= bounds[1]:
        fail(key, bounds, f"must be (low, high) with {lower} ≤ low ≤ high")


def n_substeps(config) -> int:
    """ctrl_dt / sim_dt, which must be a positive integer."""
    for key in ("ctrl_dt", "sim_dt"):
        if not config[key] > 0:
            fail(key, config[key], "must be a positive number of seconds")
    ratio = config.ctrl_dt / config.sim_dt
    if abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        fail("ctrl_dt / sim_dt", ratio, "must be a whole number of physics steps")
    return int(round(ratio))


def action_scales(config) -> np.ndarray:
    """rad per unit action of each leg joint (`reemc.LEG_JOINT_NAMES` order: left, right)."""
    factors = config.action_scale_factor
    return config.action_scale * np.asarray(tuple(factors.left) + tuple(factors.right), float)


def validate(config, reward_terms: tuple[str, ...]) -> None:
    """Raises one ValueError naming the first bad key, its value and what is allowed."""
    n_substeps(config)
    if not (isinstance(config.noslip_iterations, int) and config.noslip_iterations >= 0):
        fail("noslip_iterations", config.noslip_iterations,
             "must be a whole number ≥ 0 of noslip iterations (0: off)")
    if not (isinstance(config.episode_length, int) and config.episode_length > 0):
        fail("episode_length", config.episode_length, "must be a positive integer of steps")
    if not config.action_scale > 0:
        fail("action_scale", config.action_scale, "must be > 0 rad")
    for side in ("left", "right"):
        factors = config.action_scale_factor[side]
        if len(factors) != 6 or not all(f > 0 for f in factors):
            fail(f"action_scale_factor.{side}", factors,
                 "must be 6 factors > 0 (hip yaw, hip roll, hip pitch, knee, ankle pitch, "
                 "ankle roll)")
    servo_force_limits(config)
    for key in ("double_support", "single_support"):
        if not config.gait[key] > 0:
            fail(f"gait.{key}", config.gait[key], "must be > 0 s")
    curriculum = config.curriculum
    if not 0 < curriculum.swing_start <= 1:
        fail("curriculum.swing_start", curriculum.swing_start,
             "must be in (0, 1] of the swing (1 = full swing from the start)")
    if not curriculum.truck_stiffness_start > 0:
        fail("curriculum.truck_stiffness_start", curriculum.truck_stiffness_start,
             "must be > 0 (a factor on the truck stiffness; 1 = none)")
    check_range("curriculum.env_steps", curriculum.env_steps, lower=0.0)
    check_range("reset.phase_range", config.reset.phase_range, lower=0.0)
    if config.reset.phase_range[1] > 1:
        fail("reset.phase_range", config.reset.phase_range,
             "must be (low, high) fractions of the gait cycle, 0 ≤ low ≤ high ≤ 1")
    for key in ("lin_vel_x", "lin_vel_y", "yaw_rate"):
        check_range(f"command.{key}", config.command[key])
    if not 0 <= config.command.zero_probability <= 1:
        fail("command.zero_probability", config.command.zero_probability, "must be in [0, 1]")
    if not config.command.resample_every > 0:
        fail("command.resample_every", config.command.resample_every, "must be > 0 steps")
    ramp = config.command.curriculum
    if not ramp.adapt >= 0:
        fail("command.curriculum.adapt", ramp.adapt, "must be ≥ 0 m/s (0: no curriculum)")
    if ramp.adapt > 0:
        low, high = config.command.lin_vel_x
        if not low <= ramp.start <= high:
            fail("command.curriculum.start", ramp.start,
                 f"must be within command.lin_vel_x [{low}, {high}] m/s")
        if config.reward.scales.get(ramp.term, 0.0) == 0.0:
            weighted = [k for k in reward_terms if config.reward.scales.get(k, 0.0) != 0.0]
            fail("command.curriculum.term", ramp.term,
                 f"must be a reward term weighted non-zero; terms: {', '.join(weighted)}")
        if not 0 < ramp.threshold <= 1:
            fail("command.curriculum.threshold", ramp.threshold,
                 "must be in (0, 1] of the term's full score")
        if not ramp.min_seconds > 0:
            fail("command.curriculum.min_seconds", ramp.min_seconds, "must be > 0 s")
    unknown = sorted(set(config.reward.scales) - set(reward_terms))
    if unknown:
        fail("reward.scales", unknown[0], f"unknown reward term; terms: {', '.join(reward_terms)}")
    if not config.reward.tracking_sigma > 0:
        fail("reward.tracking_sigma", config.reward.tracking_sigma, "must be > 0")
    if not config.noise.level >= 0:
        fail("noise.level", config.noise.level, "must be ≥ 0")
    if not config.swing_contact_ends_episode.grace >= 0:
        fail("swing_contact_ends_episode.grace", config.swing_contact_ends_episode.grace,
             "must be ≥ 0 s")
    if not 0 <= config.swing_contact_ends_episode.share <= 1:
        fail("swing_contact_ends_episode.share", config.swing_contact_ends_episode.share,
             "must be in [0, 1] of the training episodes")
    for key in ("stiffness", "damping"):
        if not config.assist[key] >= 0:
            fail(f"assist.{key}", config.assist[key], "must be ≥ 0 (0 with both: no assist)")
    check_range("assist.env_steps", config.assist.env_steps, lower=0.0)
    if not 0 <= config.assist.adapt <= 1:
        fail("assist.adapt", config.assist.adapt, "must be in [0, 1] of the assist an episode "
             "(0: the env_steps schedule)")
    if not config.assist.adapt_seconds > 0:
        fail("assist.adapt_seconds", config.assist.adapt_seconds, "must be > 0 s")
    if not 0 <= config.assist.unaided <= 1:
        fail("assist.unaided", config.assist.unaided, "must be in [0, 1] of the episodes")
    check_range("shoves.interval", config.shoves.interval, lower=0.0)
    check_range("shoves.speed", config.shoves.speed, lower=0.0)
    if config.shoves.enabled and config.shoves.interval[0] < config.ctrl_dt:
        fail("shoves.interval", config.shoves.interval, "must be at least one control step")
    if not config.shoves.get("free_foot_s", 0.0) >= 0:
        fail("shoves.free_foot_s", config.shoves.free_foot_s, "must be ≥ 0 s")
    if not config.shoves.get("free_yaw_s", 0.0) >= 0:
        fail("shoves.free_yaw_s", config.shoves.free_yaw_s, "must be ≥ 0 s")
    free_roll = config.shoves.get("free_roll", False)
    if not isinstance(free_roll, bool):
        fail("shoves.free_roll", free_roll, "must be true or false")
    if free_roll and not config.shoves.get("free_yaw_s", 0.0) > 0:
        fail("shoves.free_roll", free_roll,
             "lets the roll be within shoves.free_yaw_s of a shove: set free_yaw_s > 0 s")
    if not -1.0 <= config.shoves.get("free_foot_indicator", 0.0) <= 0.0:
        fail("shoves.free_foot_indicator", config.shoves.free_foot_indicator,
             "must be in [−1, 0] (0: the foot let be, −1: scored as in stance)")
    for switch in RANDOMISATION_SWITCHES:
        group = config.domain_randomization[switch]
        for key, value in group.items():
            if key != "enabled":
                check_range(f"domain_randomization.{switch}.{key}", value, lower=0.0)


def disable_randomness(config) -> ml_collections.ConfigDict:
    """A copy with noise, shoves and domain randomisation off (unit tests, evaluation)."""
    config = ml_collections.ConfigDict(config.to_dict())
    config.noise.enabled = False
    config.shoves.enabled = False
    for switch in RANDOMISATION_SWITCHES:
        config.domain_randomization[switch].enabled = False
    return config


# Keys added after runs and policies were saved, each with the value that reproduces how those
# were trained: a saved config that lacks one (and whose task has it today) gets this value,
# not today's default.
PREDATED = {
    "curriculum": {"env_steps": (0, 0), "swing_start": 1.0, "truck_stiffness_start": 1.0},
    "reference": "none",             # before the reference motion: around the default pose
    "gait.push_window": "full",      # before `reach`: the paper's 0.75 s of contact
    "reward.scales.right_foot_placement": 0.0,   # before the term: not scored (its default)
    "gait.weight_shift": 0.0,        # before the weight shift: the pelvis between the feet
    "swing_contact_ends_episode.enabled": False,   # before the rule: a touchdown only costs
    "gait.swing_rise": 0.0,          # before the swing's pelvis pose: level, at the home height
    "gait.swing_roll": 0.0,
    "reward.deck_tracking_average_s": 0.0,   # before the average: the instantaneous deck speed
    "reward.scales.deck_roll": 0.0,  # before the term: not scored
    "reward.left_swing_speed_touching": "over_deck",   # before: as while the foot is up
    "deck_foot_ahead": 0.08,         # before: the right foot over the front bolts
    "privileged_critic": False,      # before: the critic reads the policy's observation
    "observe_roll_pitch_rate": False,   # before: the gyro's yaw rate alone observed
    "noslip_iterations": 0,          # before: MuJoCo's soft friction alone
    "reward.scales.right_foot_placement_tracking": 0.0,   # before the term: not scored
    "reward.right_foot_placement_sigma": 0.0009,   # its kernel's width (unused at scale 0)
}


def predated(saved: dict, defaults: dict) -> dict:
    """The PREDATED entries (dotted key → value) that `defaults` has and `saved` lacks."""
    out = {}
    for dotted, value in PREDATED.items():
        have, want = saved, defaults
        for part in dotted.split("."):
            if not isinstance(want, dict) or part not in want:
                break                              # today's task has no such key
            if not isinstance(have, dict) or part not in have:
                out[dotted] = value
                break
            have, want = have[part], want[part]
    return out


def set_dotted(config, dotted: str, value) -> None:
    *path, last = dotted.split(".")
    for part in path:
        config = config[part]
    config[last] = value


def with_defaults(saved: dict, defaults: ml_collections.ConfigDict) -> ml_collections.ConfigDict:
    """A saved task config (a policy's `env_config`) completed with the keys it predates."""
    merged = defaults.to_dict()
    for dotted, value in predated(saved, merged).items():
        set_dotted(merged, dotted, value)

    def update(into, values):
        for key, value in values.items():
            if isinstance(value, dict) and isinstance(into.get(key), dict) and key != "scales":
                update(into[key], value)
            else:
                into[key] = value

    update(merged, saved)
    return ml_collections.ConfigDict(merged)
