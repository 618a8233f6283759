"""The walk and skate tasks: layout, rollouts, termination, NaN handling, randomisation, config."""

import dataclasses
import functools
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from skaterl import tasks
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config
from skaterl.tasks import frames, gait
from skaterl.tasks import rewards as R


def _quiet(name, **changes):
    config = task_config.disable_randomness(tasks.default_config(name))
    config.update(changes)
    return config


@pytest.fixture(scope="module")
def skate():
    """The skate scene and rules under actions around the home pose (the reference motion,
    which a zero action follows, is tested on its own)."""
    env = tasks.make("skate", _quiet("skate", reference="none"))
    return env, jax.jit(env.reset), jax.jit(env.step)


@pytest.fixture(scope="module")
def walk():
    env = tasks.make("walk", _quiet("walk"))
    return env, jax.jit(env.reset), jax.jit(env.step)


def _slices(env):
    out, start = {}, 0
    for name, size in env.observation_layout():
        out[name] = slice(start, start + size)
        start += size
    return out


def test_observation_layouts_have_the_papers_sizes(skate, walk):
    names = ["yaw_rate", "projected_gravity", "command", "joint_pos", "joint_vel",
             "last_action", "clock"]
    assert [n for n, _ in walk[0].observation_layout()] == names
    assert walk[0].observation_size == 45                            # walking paper, Table 1
    assert [n for n, _ in skate[0].observation_layout()] == names + ["deck_pos", "deck_linvel",
                                                                     "deck_angvel"]
    assert skate[0].observation_size == 54                           # + deck pos 3 + vel 6
    assert skate[0].action_size == walk[0].action_size == 12


def test_observation_carries_scaled_command_gravity_and_clock(skate):
    env, reset, _ = skate
    state = reset(jax.random.PRNGKey(3))
    assert state.obs.shape == (54,)
    s = _slices(env)
    command = state.info["command"]
    np.testing.assert_allclose(state.obs[s["command"]], command * jnp.array([2.0, 2.0, 0.25]),
                               rtol=1e-6)
    np.testing.assert_allclose(state.obs[s["clock"]], gait.clock_observation(state.info["phase"]),
                               atol=1e-6)
    np.testing.assert_allclose(state.obs[s["projected_gravity"]], [0, 0, -1], atol=0.02)
    np.testing.assert_allclose(state.obs[s["last_action"]], 0.0)
    deck = state.obs[s["deck_pos"]]        # deck centre ahead-right of and below the pelvis
    assert deck[1] < -0.05 and -0.8 < deck[2] < -0.6


def test_commands_are_drawn_from_their_ranges(skate, walk):
    keys = jax.random.split(jax.random.PRNGKey(0), 64)
    skate_state = jax.vmap(skate[1])(keys)
    skate_cmd = skate_state.info["command"]
    assert jnp.all((skate_cmd[:, 0] >= 0.15) & (skate_cmd[:, 0] <= 1.05))
    assert jnp.all(skate_cmd[:, 1:] == 0)         # the yaw rate comes from the heading error
    target = skate_state.info["heading_target"]
    assert jnp.all(jnp.abs(target) <= 0.2) and float(jnp.std(target)) > 0.05
    walk_cmd = jax.vmap(walk[1])(keys).info["command"]
    assert jnp.all((walk_cmd[:, 0] >= -0.3) & (walk_cmd[:, 0] <= 1.0))
    assert jnp.all(jnp.abs(walk_cmd[:, 1]) <= 0.3) and jnp.all(jnp.abs(walk_cmd[:, 2]) <= 0.5)
    assert float(jnp.std(walk_cmd[:, 2])) > 0.1


def test_a_joystick_turn_turns_the_heading_target_and_is_fed_forward():
    """`heading.turn_rate`: each episode's turn rate is drawn from it (0 in `hold_share` of
    them); the heading target turns on by rate · dt a step, and the yaw-rate command the policy
    sees is the rate plus the heading term, clipped at `max_yaw_rate`."""
    config = _quiet("skate", reference="none")
    config.heading.update(turn_rate=(0.1, 0.25), hold_share=0.5, target_offset=(0.0, 0.0))
    env = tasks.make("skate", config)
    keys = jax.random.split(jax.random.PRNGKey(0), 64)
    start = jax.vmap(env.reset)(keys)
    turn = np.asarray(start.info["turn_rate"])
    held = turn == 0.0
    assert 0.3 < held.mean() < 0.7 and np.all((turn[~held] >= 0.1) & (turn[~held] <= 0.25))
    state = start
    for _ in range(3):
        before = state
        state = jax.vmap(env.step)(state, jnp.zeros((64, 12)))
        np.testing.assert_allclose(state.info["heading_target"],
                                   before.info["heading_target"] + turn * env.dt, atol=1e-6)
    yaw = np.asarray(state.metrics["heading"])
    # a step's command is steered from its target before that step's turn
    error = np.asarray(before.info["heading_target"]) - yaw
    want = np.clip(turn + config.heading.gain * np.arctan2(np.sin(error), np.cos(error)),
                   -0.3, 0.3)
    np.testing.assert_allclose(state.metrics["yaw_rate_command"], want, atol=1e-5)
    np.testing.assert_array_equal(state.metrics["turn_rate"], turn)


def test_a_slow_board_holds_its_heading_with_a_stiffer_gain():
    """`heading.gain_at_rest` / `gain_speed`: the heading gain is `gain` from `gain_speed` up
    and rises linearly below it (gain 1, 3 at rest, from 0.4 m/s: 2 at 0.2 m/s), and the
    yaw-rate command a slow board is steered by uses it."""
    config = _quiet("skate", reference="none")
    config.heading.update(gain=1.0, gain_at_rest=3.0, gain_speed=0.4,
                          target_offset=(0.05, 0.05))
    config.command.lin_vel_x = (0.2, 0.2)
    env = tasks.make("skate", config)
    gains = [float(env.task.heading_gain(jnp.asarray(v), jnp)) for v in (0.0, 0.2, 0.4, 0.8)]
    np.testing.assert_allclose(gains, [3.0, 2.0, 1.0, 1.0], rtol=1e-6)
    state = env.reset(jax.random.PRNGKey(0))
    before, state = state, env.step(state, jnp.zeros(12))
    error = float(before.info["heading_target"]) - float(state.metrics["heading"])
    assert abs(error) > 0.03
    assert float(state.metrics["yaw_rate_command"]) == pytest.approx(2.0 * error, abs=1e-5)


def test_a_turn_bounded_by_the_decks_own_speed_waits_for_the_board_to_roll():
    """`heading.radius_speed` "deck": `min_turn_radius` bounds the command by the deck's mean
    speed over the deck term's window, not the commanded one, so a board started at rest is
    asked no turn and its heading target stays; once it rolls at 0.6 m/s, a 1.2 m radius
    allows the whole 0.5 rad/s turn, and the target turns with it. "command" asks it at rest."""
    def first_step(radius_speed, deck_speed=0.0):
        config = _quiet("skate", reference="none")
        config.heading.update(turn_rate=(0.5, 0.5), hold_share=0.0, target_offset=(0.0, 0.0),
                              max_yaw_rate=0.6, min_turn_radius=1.2, radius_speed=radius_speed)
        config.command.lin_vel_x = (0.6, 0.6)
        env = tasks.make("skate", config)
        state = env.reset(jax.random.PRNGKey(0))
        history = state.info["deck_velocity_history"].at[:, 0].set(deck_speed)
        state = state.replace(info={**state.info, "deck_velocity_history": history})
        after = env.step(state, jnp.zeros(12))
        return float(after.metrics["yaw_rate_command"]), float(after.info["heading_target"])

    assert first_step("deck") == (0.0, 0.0)
    command, target = first_step("deck", deck_speed=0.6)
    assert command == pytest.approx(0.5, abs=0.02) and target == pytest.approx(0.5 * 0.02)
    command, target = first_step("command")
    assert command == pytest.approx(0.5, abs=0.02) and target == pytest.approx(0.5 * 0.02)


def test_with_turn_with_command_each_new_command_brings_a_new_turn():
    """`heading.turn_with_command`: the joystick's turn is drawn again each time the command is
    (every `command.resample_every` steps), the heading target turning on from where it is;
    without it one turn holds the whole episode."""
    def turns(redraw):
        config = _quiet("skate", reference="none")
        config.heading.update(turn_rate=(-0.5, 0.5), hold_share=0.0, max_yaw_rate=0.6,
                              turn_with_command=redraw)
        config.command.resample_every = 4
        env = tasks.make("skate", config)
        state, step, out = env.reset(jax.random.PRNGKey(3)), jax.jit(env.step), []
        for _ in range(11):
            state = step(state, jnp.zeros(12))
            out.append((float(state.info["turn_rate"]), float(state.info["heading_target"])))
        return np.array(out)

    held, redrawn = turns(False), turns(True)
    assert np.all(held[:, 0] == held[0, 0]) and held[0, 0] != 0.0
    # steps 1–3 keep the first turn; the 4th step's command and turn are new, and so on
    np.testing.assert_array_equal(redrawn[:3, 0], held[:3, 0])
    blocks = redrawn[3:, 0].reshape(2, 4)
    assert np.all(blocks == blocks[:, :1]) and len(set(redrawn[[0, 3, 7], 0])) == 3
    assert np.all(np.abs(redrawn[:, 0]) <= 0.5)
    # the target turns at the rate the step began with, on from where the last turn left it
    np.testing.assert_allclose(np.diff(redrawn[:, 1]), redrawn[:-1, 0] * 0.02, atol=1e-6)


def test_a_turn_is_bounded_by_its_radius_and_the_deck_roll_charged_from_its_lean():
    """`heading.min_turn_radius` holds the yaw-rate command within speed / radius (0.3 rad/s
    asked at 0.4 m/s over 2 m: 0.2), and `reward.deck_roll_reference` "turn" charges the roll
    from the lean whose steer makes that turn (the board's own tan σ = tan λ · sin γ, a left
    turn leaning left), not from level; no other term changes. `reward.turn_lean_factor`
    scales that lean (the ridden board turns less a degree than the law: its hangers tilt with
    the deck on the wheels' soft contacts)."""
    def run(reference, factor=1.0):
        config = _quiet("skate")
        config.reward.turn_lean_factor = factor
        config.heading.update(turn_rate=(0.3, 0.3), hold_share=0.0, target_offset=(0.0, 0.0),
                              min_turn_radius=2.0)
        config.command.lin_vel_x = (0.4, 0.4)
        config.reward.deck_roll_reference = reference
        env = tasks.make("skate", config)
        state, terms = env.reset(jax.random.PRNGKey(0)), []
        for _ in range(3):
            state = env.step(state, jnp.zeros(12))
            terms.append({k: float(v) for k, v in state.metrics.items() if k.startswith("reward/")})
        return env, state, {k: np.array([t[k] for t in terms]) for k in terms[0]}

    (_, _, level), (env, state, turn) = run("level"), run("turn")
    np.testing.assert_allclose(state.metrics["yaw_rate_command"], 0.2, rtol=1e-6)
    lean = float(env.task.turn_lean(state.info["command"], jnp))
    spec = board.DEFAULT
    assert lean < 0                                   # > 0 is right edge down: it leans left
    assert spec.steer_angle(-lean) == pytest.approx(math.atan(0.2 * spec.wheelbase / 0.8))
    scale = tasks.default_config("skate").reward.scales.deck_roll       # < 0: a charge
    roll = np.sqrt(level["reward/deck_roll"] / (scale * env.dt))      # the deck ~level
    assert np.all(roll < 0.005)
    np.testing.assert_allclose(turn["reward/deck_roll"], scale * env.dt * lean ** 2, rtol=0.12)
    for k in set(level) - {"reward/deck_roll"}:
        np.testing.assert_array_equal(turn[k], level[k])
    wider_env, wider_state, wider = run("turn", 1.5)
    assert float(wider_env.task.turn_lean(wider_state.info["command"], jnp)) == pytest.approx(
        1.5 * lean, rel=1e-5)
    np.testing.assert_allclose(wider["reward/deck_roll"], scale * env.dt * (1.5 * lean) ** 2,
                               rtol=0.12)


def _run(env, reset, step, seconds, action=None, seed=0, before=None):
    state = reset(jax.random.PRNGKey(seed))
    if before is not None:
        state = before(state)
    history = []
    for _ in range(int(round(seconds / env.dt))):
        state = step(state, jnp.zeros(12) if action is None else action)
        history.append(jax.device_get((state.reward, state.done, state.metrics)))
        if float(state.done):
            break
    return state, history


def test_zero_action_skater_starts_balanced_with_finite_reward_and_metrics(skate):
    env, reset, step = skate
    state, history = _run(env, reset, step, seconds=2.0)
    assert len(history) == 100 and not any(float(d) for _, d, _ in history)
    rewards = np.array([float(r) for r, _, _ in history])
    assert np.all(np.isfinite(rewards)) and np.all(rewards >= 0)
    for name in ("deck_speed", "right_foot_on_deck", "left_foot_contact", "right_foot_slip",
                 "heading", "command_speed"):
        values = np.array([m[name] for _, _, m in history])
        assert np.all(np.isfinite(values)), name
    assert all(m["right_foot_on_deck"] == 1.0 for _, _, m in history)
    assert all(m["left_foot_contact"] == 1.0 for _, _, m in history)
    assert float(state.pipeline_state.measurements.qpos[2]) > 0.77
    # Standing still, the right sole stays where the ride placed it (the drift metric).
    assert max(m["right_foot_drift"] for _, _, m in history) < 0.005


def test_the_placement_is_where_home_puts_the_right_sole_and_its_cost_is_squared(skate):
    """The placement is the home keyframe's right sole in the deck frame (the foot box centred
    on the deck, `deck_foot_ahead` 0: the sole site, at the ankle, 2 cm behind the box's
    centre; on the centre line); 5 cm across the deck from it is 0.0025 m²."""
    from skaterl.specs import reemc
    env, _, _ = skate
    placed = np.asarray(env.task.right_foot_placement)
    assert placed[0] == pytest.approx(-reemc.FOOT_BOX_POS[2], abs=1e-4) and abs(placed[1]) < 0.02
    moved = jnp.asarray(placed) + jnp.array([0.0, 0.05])
    assert float(R.right_foot_off_placement(moved, jnp.asarray(placed))) == pytest.approx(
        0.0025, rel=1e-5)
    assert float(R.right_foot_off_placement(jnp.asarray(placed), jnp.asarray(placed))) == 0.0


def test_the_placement_kernel_pays_the_sole_at_its_place_and_is_steepest_a_few_cm_out(skate):
    """`right_foot_placement_tracking`: 1 at the placement, e⁻¹ 3 cm out (σ 0.0009 m²), its
    loss per mm of creep largest near σ^½/√2 ≈ 2 cm, where the squared distance is still
    nearly flat; off by default, and a saved config from before it does not score it."""
    env, _, _ = skate
    placed = jnp.asarray(env.task.right_foot_placement)
    sigma = env.config.reward.right_foot_placement_sigma
    kernel = lambda d: float(R.right_foot_placement_tracking(   # noqa: E731
        placed + jnp.array([0.0, d]), placed, sigma))
    assert kernel(0.0) == pytest.approx(1.0) and kernel(0.03) == pytest.approx(np.exp(-1.0))
    slopes = {d: (kernel(d) - kernel(d + 0.001)) / 0.001 for d in (0.0, 0.01, 0.02, 0.04)}
    assert slopes[0.02] > slopes[0.01] > slopes[0.0] and slopes[0.02] > slopes[0.04]
    assert env.config.reward.scales.right_foot_placement_tracking == 0.0
    saved = tasks.default_config("skate").to_dict()
    del saved["reward"]["scales"]["right_foot_placement_tracking"]
    assert task_config.predated(saved, tasks.default_config("skate").to_dict())[
        "reward.scales.right_foot_placement_tracking"] == 0.0


def test_a_shove_sideways_knocks_the_skater_over_and_ends_the_episode(skate):
    env, reset, step = skate
    shove = lambda s: s.replace(pipeline_state=env.physics.add_qvel(   # noqa: E731
        s.pipeline_state, jnp.zeros(env.model.nv).at[1].set(2.5)))
    state, history = _run(env, reset, step, seconds=3.0, before=shove)
    assert float(state.done) == 1.0 and len(history) < 150
    assert history[-1][2]["terminated"] == 1.0
    assert state.metrics["reward/early_termination"] < 0


def test_the_deck_roll_term_charges_the_decks_roll_on_its_trucks_squared():
    """A sideways shove rolls the deck; the term pays scale · φ_deck² · dt at every step."""
    config = _quiet("skate", reference="none")
    config.reward.scales.deck_roll = -100.0
    env = tasks.make("skate", config)
    shove = lambda s: s.replace(pipeline_state=env.physics.add_qvel(   # noqa: E731
        s.pipeline_state, jnp.zeros(env.model.nv).at[1].set(0.8)))
    _, history = _run(env, jax.jit(env.reset), jax.jit(env.step), seconds=1.0, before=shove)
    roll = np.array([m["deck_roll"] for _, _, m in history])
    paid = np.array([m["reward/deck_roll"] for _, _, m in history])
    assert np.max(np.abs(roll)) > 0.01
    np.testing.assert_allclose(paid, -100.0 * roll ** 2 * env.dt, rtol=1e-4, atol=1e-9)


def test_the_pelvis_beside_the_deck_foot_is_charged_only_in_the_swing():
    """Standing on both feet through a cycle, the term pays 0 in the double support and
    scale · y² · dt in the swing, y the pelvis from the right sole across the heading frame."""
    config = _quiet("skate", reference="none")
    config.reward.scales.pelvis_beside_deck_foot = -100.0
    env = tasks.make("skate", config)
    state, step = env.reset(jax.random.PRNGKey(0)), jax.jit(env.step)
    paid, expected, swing = [], [], []
    for _ in range(int(round(1.75 / env.dt))):
        state = step(state, jnp.zeros(12))
        r = env._read(state.pipeline_state.measurements)
        y = float(frames.to_heading(r.base_pos - r.sole_pos[1], r.yaw)[1])
        swing.append(float(state.metrics["left_swing"]) > 0)
        paid.append(float(state.metrics["reward/pelvis_beside_deck_foot"]))
        expected.append(-100.0 * y * y * env.dt if swing[-1] else 0.0)
    swing = np.array(swing)
    assert swing.any() and not swing.all()
    np.testing.assert_allclose(paid, expected, rtol=1e-4, atol=1e-9)
    # between the feet, the pelvis stands ~10 cm from the deck foot
    assert -np.mean(np.array(paid)[swing]) / (100.0 * env.dt) > 0.05 ** 2


@pytest.mark.parametrize("lead", [0.0, 0.25])
def test_the_com_is_paid_for_standing_over_the_deck_centre_line_in_the_swing(lead):
    """`com_over_deck` pays scale · exp(−y² / σ) · dt while the clock swings the left foot and
    `reward.com_over_deck_lead` s before, y the whole-body CoM from the deck's centre line
    across the deck's heading (the task's `com_beside_deck` metric), and nothing while both
    feet push before that."""
    config = _quiet("skate")
    config.reward.scales.com_over_deck = 2.0
    config.reward.com_over_deck_lead = lead
    config.gait.push_window = "full"   # the swing the schedule's at every speed
    period = config.gait.double_support + config.gait.single_support
    env = tasks.make("skate", config)
    sigma = config.reward.com_over_deck_sigma
    state, step = env.reset(jax.random.PRNGKey(0)), jax.jit(env.step)
    paid, expected, swing, ys = [], [], [], []
    for _ in range(int(round(1.75 / env.dt))):
        state = step(state, jnp.zeros(12))
        if float(state.done):        # unbalanced, the push alone falls in its swing
            break
        m = env._read(state.pipeline_state.measurements)
        _, _, deck_yaw = frames.roll_pitch_yaw(m.task["deck_quat"])
        y = float(frames.to_heading(m.com_pos - m.task["deck_pos"], deck_yaw)[1])
        assert float(state.metrics["com_beside_deck"]) == pytest.approx(y, abs=1e-5)
        ys.append(y)
        swinging = float(env.task.swing(state.info, jnp)[0]) > 0
        t = float(state.info["phase"]) * period
        assert swinging == (t > config.gait.double_support + 1e-6)
        swinging = t >= config.gait.double_support - lead - 1e-6
        swing.append(swinging)
        paid.append(float(state.metrics["reward/com_over_deck"]))
        expected.append(2.0 * np.exp(-y ** 2 / sigma) * env.dt if swinging else 0.0)
    np.testing.assert_allclose(paid, expected, rtol=1e-4, atol=1e-9)
    assert any(swing) and not all(swing) and float(np.max(paid)) > 0
    # at the home stance the CoM stands between the feet, 12 cm left of the deck's line
    assert ys[0] == pytest.approx(0.12, abs=0.02)


def test_the_pelvis_is_paid_for_standing_where_the_push_stands_it():
    """Following the push (zero action) through a cycle, `pelvis_beside_tracking` pays
    scale · exp(−(y − y*)² / σ) · dt, y the pelvis from the right sole across the heading frame
    and y* the reference's at the step's clock: between the feet while both push, over the
    deck foot before and through the swing."""
    config = _quiet("skate")
    config.reward.scales.pelvis_beside_tracking = 2.0
    env = tasks.make("skate", config)
    sigma = config.reward.pelvis_beside_sigma
    state, step = env.reset(jax.random.PRNGKey(0)), jax.jit(env.step)
    paid, expected, targets = [], [], []
    for _ in range(int(round(1.75 / env.dt))):
        state = step(state, jnp.zeros(12))
        if float(state.done):        # unbalanced, the push alone falls in its swing
            break
        r = env._read(state.pipeline_state.measurements)
        y = float(frames.to_heading(r.base_pos - r.sole_pos[1], r.yaw)[1])
        target = float(env.task.reference.pelvis_beside(state.info["phase"],
                                                        state.info["command"][0]))
        targets.append(target)
        paid.append(float(state.metrics["reward/pelvis_beside_tracking"]))
        expected.append(2.0 * np.exp(-(y - target) ** 2 / sigma) * env.dt)
    np.testing.assert_allclose(paid, expected, rtol=1e-4, atol=1e-9)
    half_gap = -env.task.right_sole_home_y
    assert max(targets) == pytest.approx(half_gap, abs=2e-3)
    assert min(targets) == pytest.approx(half_gap - config.gait.weight_shift, abs=2e-3)
    assert len(paid) > 0.75 / env.dt                 # through the double support
    assert np.mean(paid) > 0.5 * 2.0 * env.dt       # the push itself stands it near there


def test_lifting_the_right_foot_off_the_deck_ends_the_episode_after_max_off_time(skate):
    env, reset, step = skate
    right_knee = 9                              # leg_right_4 in PAL order; +1 bends it
    state, history = _run(env, reset, step, seconds=2.0,
                          action=jnp.zeros(12).at[right_knee].set(1.0))
    off_steps = round(env.config.on_deck.max_off_time / env.dt)
    assert float(state.done) == 1.0
    assert off_steps < len(history) <= off_steps + 5     # ended by the rule, not a fall
    assert history[-1][2]["right_foot_on_deck"] == 0.0
    assert float(state.pipeline_state.measurements.qpos[2]) > 0.75


def test_time_limit_truncates_without_the_termination_penalty():
    env = tasks.make("walk", _quiet("walk", episode_length=5))
    state, history = _run(env, jax.jit(env.reset), jax.jit(env.step), seconds=1.0)
    assert len(history) == 5 and float(state.done) == 1.0
    assert float(state.info["truncation"]) == 1.0
    assert history[-1][2]["terminated"] == 0.0
    assert int(state.info["task_steps"]) == 0         # the next episode starts fresh


def test_a_diverged_world_ends_with_zero_reward_and_leaves_the_batch_untouched(walk):
    env, reset, step = walk
    keys = jax.random.split(jax.random.PRNGKey(1), 3)
    vreset, vstep = jax.vmap(reset), jax.vmap(step)
    clean = vreset(keys)
    physics = clean.pipeline_state
    hi, lo = physics.physics
    poisoned = clean.replace(pipeline_state=physics.replace(physics=(hi.at[1, 5].set(jnp.nan), lo)))
    actions = jnp.zeros((3, 12))
    a, b = vstep(clean, actions), vstep(poisoned, actions)
    assert np.asarray(b.done).tolist() == [0.0, 1.0, 0.0]
    assert float(b.reward[1]) == 0.0 and float(b.metrics["diverged"][1]) == 1.0
    assert float(b.metrics["terminated"][1]) == 1.0       # eval's records count it as ended
    assert all(float(v[1]) == 0.0 for k, v in b.metrics.items()
               if k not in ("diverged", "terminated"))
    assert np.all(np.isfinite(b.obs)) and np.all(np.isfinite(b.reward))
    np.testing.assert_array_equal(a.obs[0], b.obs[0])
    np.testing.assert_array_equal(a.obs[2], b.obs[2])


def test_domain_randomisation_gives_each_world_its_own_model():
    env = tasks.make("skate")                 # defaults: randomisation on
    keys = jax.random.split(jax.random.PRNGKey(0), 4)
    params = jax.vmap(env.reset)(keys).info["params"]
    assert set(params) == {"geom_friction", "body_mass", "body_inertia", "jnt_stiffness",
                           "dof_frictionloss",
                           "actuator_gainprm", "actuator_biasprm"}
    floor = env.model.geom("floor").id
    mu = np.asarray(params["geom_friction"][:, floor, 0])
    assert len(set(mu.round(6))) == 4 and np.all((mu >= 0.5) & (mu <= 1.2))
    kp = np.asarray(params["actuator_gainprm"][:, :, 0])
    np.testing.assert_allclose(np.asarray(params["actuator_biasprm"][:, :, 1]), -kp)
    assert np.all((kp >= 0.9 * 3000) & (kp <= 1.1 * 3000))
    quiet = tasks.make("skate", _quiet("skate"))
    assert quiet.reset(keys[0]).info["params"] == {}


def test_just_after_a_shove_the_clock_lets_the_swinging_foot_be():
    """`shoves.free_foot_s`: for that long after each shove the left foot (the one that swings)
    is scored as neither in swing nor in stance, so a catch step is not charged; outside it,
    and for the right foot, the clock's terms are what they are without the key."""
    def run(free, indicator=0.0):
        config = _quiet("skate", reference="none")
        config.shoves.update(enabled=True, interval=(0.2, 0.2), speed=(0.0, 0.0),
                             free_foot_s=free, free_foot_indicator=indicator)
        env = tasks.make("skate", config)
        state, out = env.reset(jax.random.PRNGKey(2)), []
        for _ in range(24):
            state = env.step(state, jnp.zeros(12))
            out.append((int(state.info["shove_age"]),
                        float(state.metrics["reward/gait_contact_force"]),
                        float(state.metrics["left_swing"])))
        return np.array(out)

    held, freed, asked = run(0.0), run(0.1), run(0.1, indicator=-1.0)
    ages = freed[:, 0]
    assert ages[9] == 0 and ages[19] == 0 and ages[10] == 1      # a shove every 10 steps
    free = ages < 5                                               # 5 steps from each
    assert free.sum() == 10
    np.testing.assert_array_equal(freed[~free, 1], held[~free, 1])
    assert np.all(freed[free, 1] != held[free, 1])                # the left foot's share gone
    np.testing.assert_array_equal(freed[:, 2], held[:, 2])        # the metrics keep the clock
    # scored as in stance instead (free_foot_indicator −1): the left foot, down here in its
    # swing, is paid as a stance foot, +1 where the clock charged it −1 (× 0.02 s)
    np.testing.assert_allclose(asked[free, 1], held[free, 1] + 2 * 0.02, atol=1e-6)
    np.testing.assert_array_equal(asked[~free, 1], held[~free, 1])


@pytest.mark.parametrize("task, turn", [
    ("skate", {"heading.turn_rate": (0.3, 0.3), "heading.hold_share": 0.0}),
    ("walk", {"command.yaw_rate": (0.4, 0.4), "command.zero_probability": 0.0})])
def test_just_after_a_shove_the_yaw_rate_terms_let_the_rider_turn(task, turn):
    """`shoves.free_yaw_s`: for that long after each shove the yaw-rate terms (skate's on the
    deck and the base's) pay in full whatever the turn (a skater steers under its CoM);
    outside it they are what they are without the key, and no other term changes."""
    def run(free):
        config = _quiet(task)
        config.shoves.update(enabled=True, interval=(0.2, 0.2), speed=(0.0, 0.0),
                             free_yaw_s=free)
        for dotted, value in turn.items():         # a turn the still rider does not make
            task_config.set_dotted(config, dotted, value)
        env = tasks.make(task, config)
        state, ages, terms = env.reset(jax.random.PRNGKey(2)), [], []
        for _ in range(24):
            state = env.step(state, jnp.zeros(12))
            ages.append(int(state.info["shove_age"]))
            terms.append({k: float(v) for k, v in state.metrics.items()
                          if k.startswith("reward/")})
        return np.array(ages), {k: np.array([t[k] for t in terms]) for k in terms[0]}

    (ages, held), (_, freed) = run(0.0), run(0.1)
    free = ages < 5                                               # 5 steps from each shove
    assert free.sum() == 10
    yaw = [k for k in held if k.endswith("yaw_rate_tracking")]
    assert len(yaw) == (2 if task == "skate" else 1)
    for k in yaw:
        full = freed[k][free].max()
        np.testing.assert_allclose(freed[k][free], full, rtol=1e-6)     # paid in full
        assert full > 0 and np.any(held[k][free] < 0.9 * full)        # held: charged
        np.testing.assert_array_equal(freed[k][~free], held[k][~free])
    for k in set(held) - set(yaw):
        np.testing.assert_array_equal(freed[k], held[k])          # every other term alike


def test_just_after_a_shove_the_deck_roll_is_charged_from_the_boards_own_turn():
    """`shoves.free_roll`: within `free_yaw_s` of each shove the deck-roll term charges the
    roll from the lean of the board's own turn (at rest, none), not from the lean of the
    commanded 0.3 rad/s turn at 0.6 m/s; outside the window, and every other term, alike."""
    def run(free_roll):
        config = _quiet("skate", reference="none")
        config.shoves.update(enabled=True, interval=(0.2, 0.2), speed=(0.0, 0.0),
                             free_yaw_s=0.1, free_roll=free_roll)
        config.heading.update(turn_rate=(0.3, 0.3), hold_share=0.0, max_yaw_rate=0.6)
        config.command.lin_vel_x = (0.6, 0.6)
        config.reward.deck_roll_reference = "turn"
        env = tasks.make("skate", config)
        state, step, ages, terms = env.reset(jax.random.PRNGKey(2)), jax.jit(env.step), [], []
        for _ in range(24):
            state = step(state, jnp.zeros(12))
            ages.append(int(state.info["shove_age"]))
            terms.append({k: float(v) for k, v in state.metrics.items()
                          if k.startswith("reward/")})
        return np.array(ages), {k: np.array([t[k] for t in terms]) for k in terms[0]}

    (ages, held), (_, freed) = run(False), run(True)
    free = ages < 5
    assert free.sum() == 10
    roll = "reward/deck_roll"
    # the commanded turn's lean, ~5°, charged on a level deck; the board's own turn: none
    assert np.all(held[roll][free] < -100 * np.radians(3) ** 2 * 0.02)
    assert np.all(freed[roll][free] > 0.2 * held[roll][free])
    np.testing.assert_array_equal(freed[roll][~free], held[roll][~free])
    for k in set(held) - {roll}:
        np.testing.assert_array_equal(freed[k], held[k])


def test_shoves_change_the_base_velocity_when_switched_on():
    config = _quiet("walk")
    config.shoves.enabled = True
    config.shoves.interval = (0.02, 0.02)
    config.shoves.speed = (0.4, 0.4)
    env = tasks.make("walk", config)
    state = env.step(env.reset(jax.random.PRNGKey(0)), jnp.zeros(12))
    speed = float(jnp.linalg.norm(state.pipeline_state.measurements.qvel[:2]))
    assert speed > 0.25


@pytest.mark.parametrize("change, message", [
    ({"sim_dt": -0.004}, "sim_dt"),
    ({"ctrl_dt": 0.021}, "whole number"),
    ({"episode_length": 0}, "episode_length"),
    ({"reward.pelvis_beside_sigma": 0.0}, r"reward.pelvis_beside_sigma = 0.0: must be > 0 m²"),
    ({"reward.com_over_deck_sigma": -1.0}, r"reward.com_over_deck_sigma = -1.0: must be > 0 m²"),
    ({"reward.deck_yaw_sigma_factor": 0.0}, r"reward.deck_yaw_sigma_factor = 0.0: must be > 0 "
                                             r"\(× reward.deck_tracking_sigma\)"),
    ({"reward.turn_lean_factor": -1.0}, r"reward.turn_lean_factor = -1.0: must be > 0 "
                                         r"\(× the trucks' lean for the turn\)"),
    ({"reward.com_over_deck_lead": 0.5},
     r"reward.com_over_deck_lead = 0.5: must be in \[0, 0.375\] s"),
    ({"reset.phase_range": (0.5, 1.5)}, r"reset.phase_range = \(0.5, 1.5\): must be \(low, "
                                         r"high\) fractions of the gait cycle"),
    ({"deck_foot_ahead": -0.3}, r"deck_foot_ahead = -0.3: must be in \[-0.295, 0.295\] m"),
    ({"servo_force_limits": "v2"}, r"servo_force_limits = 'v2': must be one of urdf_v1, "
                                   r"pal_mjlab"),
    ({"action_scale_factor.right": (1.0,) * 5}, r"action_scale_factor.right = \(1.0, 1.0, 1.0, "
                                                 r"1.0, 1.0\): must be 6 factors > 0"),
    ({"action_scale_factor.left": (1.0, 1.0, 0.0, 1.0, 1.0, 1.0)}, "action_scale_factor.left"),
    ({"gait.swing_rise": 0.2}, r"gait.weight_shift / swing_rise / swing_roll = \(0.04, 0.2, "
                               r"0.15\): the push cannot reach: left sole .* out of reach"),
    ({"heading.turn_rate": (-0.5, 0.5)}, r"heading.turn_rate = \(-0.5, 0.5\): must lie within "
                                          r"±heading.max_yaw_rate \(0.3 rad/s\)"),
    ({"heading.hold_share": 1.5}, r"heading.hold_share = 1.5: must be in \[0, 1\]"),
    ({"heading.min_turn_radius": -1.0}, r"heading.min_turn_radius = -1.0: must be ≥ 0 m"),
    ({"heading.gain_speed": 0.0}, r"heading.gain_speed = 0.0: must be > 0 m/s"),
    ({"heading.radius_speed": "wheels"}, r"heading.radius_speed = 'wheels': choose one of "
                                          r"command, deck"),
    ({"heading.gain_at_rest": -1.0}, r"heading.gain_at_rest = -1.0: must be ≥ 0"),
    ({"reward.deck_roll_reference": "tilt"}, r"reward.deck_roll_reference = 'tilt': choose "
                                              r"one of level, turn"),
    ({"shoves.free_foot_indicator": 0.5}, r"shoves.free_foot_indicator = 0.5: must be in "
                                           r"\[−1, 0\]"),
    ({"shoves.free_yaw_s": -1.0}, r"shoves.free_yaw_s = -1.0: must be ≥ 0 s"),
    ({"shoves.free_roll": True}, r"shoves.free_roll = True: lets the roll be within "
                                 r"shoves.free_yaw_s of a shove: set free_yaw_s > 0 s"),
])
def test_bad_config_values_are_refused_by_name(change, message):
    config = tasks.default_config("skate")
    for key, value in change.items():
        task_config.set_dotted(config, key, value)
    with pytest.raises(ValueError, match=message):
        tasks.make("skate", config)


def test_each_leg_joint_moves_its_servo_target_by_its_own_action_scale():
    """`action_scale_factor` scales one joint's reach (here the deck foot's ankle roll doubled,
    the push foot's hip yaw halved); the others keep `action_scale`, and the scales travel
    into an exported policy's description."""
    from skaterl.deploy import policy
    config = _quiet("skate", reference="none")
    config.action_scale_factor.left = (0.5, 1.0, 1.0, 1.0, 1.0, 1.0)
    config.action_scale_factor.right = (1.0, 1.0, 1.0, 1.0, 1.0, 2.0)
    env = tasks.make("skate", config)
    home = np.asarray(env.servo_targets({}, jnp.zeros(12)))
    np.testing.assert_allclose(home, env.default_pose, atol=1e-7)
    moved = np.array([np.asarray(env.servo_targets({}, 0.1 * jnp.eye(12)[i]))[i] - home[i]
                      for i in range(12)])
    want = np.full(12, 0.02)
    want[0], want[11] = 0.01, 0.04
    np.testing.assert_allclose(moved, want, atol=1e-6)
    assert policy.task_meta(env, config)["action_scale"] == pytest.approx(list(want * 10))


def test_the_servo_force_limits_are_the_configured_sources_in_training_and_deploy_sim():
    """`servo_force_limits` sets every leg servo's torque limit, in the task's model and in
    deploy-sim's plain MuJoCo alike; a run saved before the key rides on URDF v1's."""
    from skaterl.deploy import policy, sim2sim
    from skaterl.specs import reemc
    config = _quiet("skate")
    env = tasks.make("skate", config)
    knee = env.model.actuator("leg_right_4").id
    assert env.model.actuator_forcerange[knee, 1] == pytest.approx(140.4)     # URDF v1
    config.servo_force_limits = "pal_mjlab"
    strong = tasks.make("skate", config)
    limits = {n.removesuffix("_joint"): strong.model.actuator(n.removesuffix("_joint"))
              .forcerange[1] for n in reemc.LEG_JOINT_NAMES}
    assert limits["leg_left_4"] == limits["leg_right_4"] == pytest.approx(284.0)
    assert limits["leg_left_3"] == pytest.approx(127.0)
    assert limits["leg_right_2"] == pytest.approx(76.0)
    shipped = policy.load(None)
    assert shipped.meta["env_config"]["servo_force_limits"] == "urdf_v1"
    older = dataclasses.replace(shipped, meta={**shipped.meta, "env_config": {   # saved before
        k: v for k, v in shipped.meta["env_config"].items() if k != "servo_force_limits"}})
    for pol in (shipped, older):                    # the key: URDF v1's
        runner = sim2sim.Runner(pol, sim_dt=0.002)
        assert runner.model.actuator_forcerange[runner._ctrl[9], 1] == pytest.approx(140.4)
    env_config = {**shipped.meta["env_config"], "servo_force_limits": "pal_mjlab"}
    runner = sim2sim.Runner(dataclasses.replace(shipped, meta={**shipped.meta,
                                                               "env_config": env_config}),
                            sim_dt=0.002)
    np.testing.assert_allclose(runner.model.actuator_forcerange[runner._ctrl],
                               strong.model.actuator_forcerange[strong._ctrl_idx])


def test_unknown_reward_term_and_task_are_refused():
    config = tasks.default_config("walk")
    config.reward.scales["deck_linvel_tracking"] = 1.0     # a skate term, not a walk one
    with pytest.raises(ValueError, match="unknown reward term.*linvel_tracking"):
        tasks.make("walk", config)
    with pytest.raises(ValueError, match="unknown task 'fly'.*walk, skate"):
        tasks.make("fly")


# Skate's MJX step (over three minutes to compile here) is compiled and trained on, with its
# randomisation, by tests/test_train.py::test_smoke_preset_trains_on_mjx.
@pytest.mark.parametrize("name", ["walk"])
def test_one_jitted_batched_step_runs_on_mjx_with_randomisation(name):
    env = tasks.make(name, backend="mjx")
    keys = jax.random.split(jax.random.PRNGKey(0), 2)
    state = jax.jit(jax.vmap(env.reset))(keys)
    state = jax.jit(jax.vmap(env.step))(state, jnp.zeros((2, 12)))
    assert state.obs.shape == (2, env.observation_size)
    assert np.all(np.isfinite(state.obs)) and np.all(np.isfinite(state.reward))
    assert not np.any(np.asarray(state.done))


def test_skate_trains_on_warp_with_randomisation_and_auto_reset():
    """The task under Brax's training wrappers on the warp backend (MuJoCo Warp's CPU kernels
    when no GPU is here): randomised worlds fall under random actions and restart cleanly."""
    from skaterl import sim
    from skaterl.train import ppo as ppo_lib
    device = None if sim.warp_unavailable_reason() is None else "cpu"
    if sim.warp_unavailable_reason(device) is not None:
        pytest.skip(f"warp backend not checked: {sim.warp_unavailable_reason(device)}")
    n = 4
    env = ppo_lib.wrap_for_training(
        tasks.make("skate", backend="warp", device=device, **sim.batch_options("warp", n)))
    state = jax.jit(env.reset)(jax.random.split(jax.random.PRNGKey(0), n))
    step = jax.jit(env.step)
    key, finished = jax.random.PRNGKey(1), 0.0
    for _ in range(60):
        key, k = jax.random.split(key)
        state = step(state, jax.random.uniform(k, (n, 12), minval=-1.0, maxval=1.0))
        finished += float(state.done.sum())
        assert np.all(np.isfinite(state.obs)) and np.all(np.isfinite(state.reward))
        assert not np.any(np.asarray(state.metrics["diverged"]))
    assert finished >= 1


def test_the_curriculum_shortens_the_swing_and_stiffens_the_trucks_only_while_training():
    config = _quiet("skate", episode_length=1)      # every step ends an episode
    config.curriculum = {"env_steps": (0, 100), "swing_start": 0.2, "truck_stiffness_start": 20.0}
    env = tasks.make("skate", config, curriculum_worlds=50)   # 50 env steps per world step
    trucks = env._randomize_index.truck_joints
    nominal = env.model.jnt_stiffness[trucks]
    state = env.reset(jax.random.PRNGKey(0))
    scales = [float(state.info["swing_scale"])]
    stiffness = [np.asarray(state.info["params"]["jnt_stiffness"])[trucks] / nominal]
    for _ in range(3):
        state = env.step(state, jnp.zeros(12))
        scales.append(float(state.metrics["swing_scale"]))
        stiffness.append(np.asarray(state.info["params"]["jnt_stiffness"])[trucks] / nominal)
    # The step count survives the resets that end every episode here.
    np.testing.assert_allclose(scales, [0.2, 0.6, 1.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(np.array(stiffness)[:, 0], [20.0, 20.0 ** 0.5, 1.0, 1.0],
                               rtol=1e-5)
    dofs = env._randomize_index.truck_dofs        # damped alike: the same time constant
    np.testing.assert_allclose(np.asarray(state.info["params"]["dof_damping"])[dofs],
                               env.model.dof_damping[dofs], rtol=1e-5)
    assert int(state.info["world_steps"]) == 3 and float(state.done) == 1.0
    plain = tasks.make("skate", config)               # evaluation: the task itself
    info = plain.reset(jax.random.PRNGKey(0)).info
    assert "swing_scale" not in info and "jnt_stiffness" not in info["params"]
    with pytest.raises(ValueError, match="curriculum.swing_start"):
        config.curriculum.swing_start = 0.0
        tasks.make("skate", config)


def test_a_foot_down_deep_in_its_swing_ends_a_training_episode_only_where_training_asks():
    """`swing_contact_ends_episode`: deep in a swing begun in the episode, in training, in the
    drawn share of its episodes; never in evaluation."""
    from skaterl.eval import evaluate

    config = _quiet("skate", reference="none")   # a zero action holds the start pose
    config.swing_contact_ends_episode = {"enabled": True, "grace": 0.1, "share": 1.0}
    period = config.gait.double_support + config.gait.single_support

    def ends(env, seconds, after=2.0):
        """One zero-action step from the start pose (the left sole on the ground) that ends
        `seconds` into the cycle, `after` s into the episode."""
        state = env.reset(jax.random.PRNGKey(0))
        state.info.update(phase=jnp.asarray((seconds - env.dt) / period),
                          task_steps=jnp.asarray(int(round(after / env.dt)) - 1))
        state = env.step(state, jnp.zeros(12))
        assert float(state.info["in_contact"][0]) == 1.0       # the left foot is down
        return float(state.done), float(state.metrics.get("swing_contact_end", 0.0))

    training = tasks.make("skate", config, curriculum_worlds=50)
    assert ends(training, 0.75 + 0.5) == (1.0, 1.0)            # mid-swing
    assert ends(training, 0.75 + 0.05) == (0.0, 0.0)           # inside the grace
    assert ends(training, 0.75 + 0.5, after=0.4) == (0.0, 0.0)   # begun before the episode
    assert ends(training, 0.75 + 0.5, after=0.6) == (1.0, 1.0)
    assert ends(training, 0.3) == (0.0, 0.0)                   # in the stance
    assert ends(tasks.make("skate", config), 0.75 + 0.5) == (0.0, 0.0)   # not training
    drawn = jax.vmap(training._training_rules)(jax.random.split(jax.random.PRNGKey(1), 400))
    assert bool(np.all(drawn["swing_rule"]))               # share 1: in every one
    config.swing_contact_ends_episode.share = 0.0          # in no training episode
    assert ends(tasks.make("skate", config, curriculum_worlds=50), 0.75 + 0.5) == (0.0, 0.0)
    config.swing_contact_ends_episode.share = 0.5
    half = tasks.make("skate", config, curriculum_worlds=50)
    drawn = jax.vmap(half._training_rules)(jax.random.split(jax.random.PRNGKey(1), 400))
    assert 0.4 < float(np.mean(drawn["swing_rule"])) < 0.6
    with pytest.raises(ValueError, match="swing_contact_ends_episode.share"):
        config.swing_contact_ends_episode.share = 1.5
        tasks.make("skate", config)
    config.swing_contact_ends_episode.share = 1.0
    assert not evaluate.eval_config(_FakePolicy(config), 2.0, {}).swing_contact_ends_episode.enabled
    with pytest.raises(ValueError, match="swing_contact_ends_episode.grace"):
        config.swing_contact_ends_episode.grace = -0.1
        tasks.make("skate", config)


def test_the_com_beyond_the_trucks_reach_ends_a_training_episode_while_the_left_foot_is_up():
    """`com_off_deck_ends_episode`: the CoM more than `distance` from the deck's line with the
    left foot up in a swing begun in the episode, in training, in the drawn share of its
    episodes; never with the foot down, in the stance, or outside training."""
    from skaterl.eval import evaluate

    config = _quiet("skate", reference="none")   # a zero action holds the start pose
    config.com_off_deck_ends_episode = {"enabled": True, "distance": 0.05, "share": 1.0}
    config.swing_contact_ends_episode.enabled = False   # the foot down would end it too
    period = config.gait.double_support + config.gait.single_support

    def ends(env, seconds, after=2.0):
        """One zero-action step from the start pose (the CoM 12 cm from the deck's line) that
        ends `seconds` into the cycle, `after` s into the episode."""
        state = env.reset(jax.random.PRNGKey(0))
        state.info.update(phase=jnp.asarray((seconds - env.dt) / period),
                          task_steps=jnp.asarray(int(round(after / env.dt)) - 1))
        state = env.step(state, jnp.zeros(12))
        return float(state.done), float(state.metrics.get("com_off_deck_end", 0.0))

    def training(**changes):
        """Training's env; the left foot reads as up (no sole bears `contact_force`) unless
        told otherwise."""
        c = config.copy_and_resolve_references()
        c.contact_force = 1e9
        c.update(changes)
        return tasks.make("skate", c, curriculum_worlds=50)

    assert ends(training(), 0.75 + 0.5) == (1.0, 1.0)
    assert ends(training(), 0.3) == (0.0, 0.0)                       # in the stance
    assert ends(training(), 0.75 + 0.5, after=0.4) == (0.0, 0.0)     # begun before the episode
    assert ends(training(contact_force=config.contact_force), 0.75 + 0.5) == (0.0, 0.0)  # down
    up = config.copy_and_resolve_references()
    up.contact_force = 1e9
    assert ends(tasks.make("skate", up), 0.75 + 0.5) == (0.0, 0.0)   # not training
    reach = config.copy_and_resolve_references()
    reach.com_off_deck_ends_episode.distance = 0.2                   # the CoM within reach
    reach.contact_force = 1e9
    assert ends(tasks.make("skate", reach, curriculum_worlds=50), 0.75 + 0.5) == (0.0, 0.0)
    config.com_off_deck_ends_episode.share = 0.5
    half = tasks.make("skate", config, curriculum_worlds=50)
    drawn = jax.vmap(half._training_rules)(jax.random.split(jax.random.PRNGKey(1), 400))
    held = drawn["rule_draw"] < config.com_off_deck_ends_episode.share
    assert 0.4 < float(np.mean(held)) < 0.6
    assert not evaluate.eval_config(_FakePolicy(config), 2.0, {}).com_off_deck_ends_episode.enabled
    for key, bad in (("distance", 0.0), ("share", 1.5)):
        bad_config = _quiet("skate")
        bad_config.com_off_deck_ends_episode[key] = bad
        with pytest.raises(ValueError, match=f"com_off_deck_ends_episode.{key}"):
            tasks.make("skate", bad_config)


def test_the_assist_pushes_the_swings_com_towards_the_deck_line_and_fades_out_in_training():
    """`assist`: in training, in the left swing, the robot's base gets the impulse of
    F = −(k·e + c·ė) across the deck, e the CoM beside the deck's line; none in the double
    support, none after `env_steps[1]`, none outside training; a task without one refuses it."""
    config = _quiet("skate", reference="none")   # a zero action holds the start pose
    config.assist.update(stiffness=1000.0, damping=300.0, env_steps=(100, 200))
    period = config.gait.double_support + config.gait.single_support
    training = tasks.make("skate", config, curriculum_worlds=50)   # 50 env steps per world step
    np.testing.assert_allclose(training.assist_share(jnp.arange(6)),
                               [1.0, 1.0, 1.0, 0.5, 0.0, 0.0], atol=1e-6)

    def impulse(seconds, world_steps=0):
        """Base velocity change, force (N) and the CoM's error (m) at `seconds` into the cycle."""
        state = training.reset(jax.random.PRNGKey(0))
        info = dict(state.info, phase=jnp.asarray(seconds / period),
                    world_steps=jnp.asarray(world_steps, jnp.int32))
        before = state.pipeline_state
        after, force = training._assist_impulse(before, info, training._world_assist_share(info))
        r = training._read(before.measurements)
        error, rate, across, _ = training.task.assist_error(r, info, jnp)
        dv = np.asarray(after.measurements.qvel - before.measurements.qvel)
        return dv, float(force), float(error), float(rate), np.asarray(across)

    dv, force, error, rate, across = impulse(0.75 + 0.5)           # mid-swing
    assert error > 0.05                              # the start pose's CoM is beside the line
    np.testing.assert_allclose(force, abs(1000.0 * error + 300.0 * rate), rtol=1e-5)
    np.testing.assert_allclose(dv[:2], -(1000.0 * error + 300.0 * rate) * training.dt
                               / training._robot_mass * across, rtol=1e-5, atol=1e-9)
    assert float(dv[:2] @ across) < 0 and np.all(dv[2:] == 0)      # towards the line
    assert impulse(0.3)[1] == 0.0                                   # the double support
    assert impulse(0.75 + 0.5, world_steps=3)[1] == pytest.approx(force / 2, rel=1e-5)
    assert impulse(0.75 + 0.5, world_steps=4)[1] == 0.0             # faded out
    state = training.step(training.reset(jax.random.PRNGKey(0)), jnp.zeros(12))
    assert "assist_force" in state.metrics
    assert "assist_force" not in tasks.make("skate", config).reset(jax.random.PRNGKey(0)).metrics
    for key, bad in (("stiffness", -1.0), ("damping", -0.5)):
        bad_config = _quiet("skate")
        bad_config.assist[key] = bad
        with pytest.raises(ValueError, match=f"assist.{key} = {bad}: must be ≥ 0"):
            tasks.make("skate", bad_config)
    for key, bad in (("adapt", 1.5), ("adapt_seconds", 0.0)):
        bad_config = _quiet("skate")
        bad_config.assist[key] = bad
        with pytest.raises(ValueError, match=f"assist.{key} = {bad}"):
            tasks.make("skate", bad_config)
    walk = _quiet("walk")
    walk.assist.stiffness = 100.0
    with pytest.raises(ValueError, match="assist.stiffness = 100.0: the walk task has no assist"):
        tasks.make("walk", walk, curriculum_worlds=50)


def test_an_adapting_assist_gives_each_world_less_after_a_long_episode_more_after_a_short():
    """`assist.adapt`: each world's own share, from 1, `adapt` less after an episode of
    `adapt_seconds` or more, `adapt` more after a shorter one, within [0, 1]; kept across
    resets; the schedule unused."""
    config = _quiet("skate", reference="none", episode_length=1)   # every step ends one
    config.assist.update(stiffness=1000.0, damping=300.0, adapt=0.25, adapt_seconds=1.0)
    env = tasks.make("skate", config, curriculum_worlds=50)
    state = env.reset(jax.random.PRNGKey(0))
    assert float(state.info["assist_level"]) == 1.0
    assert float(env.assist_share(jnp.asarray(5))) == 0.0          # the schedule's: none

    def adapted(level, steps, done=True):
        info = dict(state.info, assist_level=jnp.asarray(level), task_steps=jnp.asarray(steps))
        return float(env._adapt_assist(info, jnp.asarray(done)))

    assert adapted(0.5, 50) == 0.25 and adapted(0.5, 49) == 0.75   # 1.0 s of 20 ms steps
    assert adapted(0.5, 50, done=False) == 0.5
    assert adapted(0.1, 60) == 0.0 and adapted(0.9, 10) == 1.0
    state.info["assist_level"] = jnp.asarray(0.5)
    state = env.step(state, jnp.zeros(12))                          # a 20 ms episode ended
    assert float(state.metrics["assist_share"]) == 0.5             # the step's own share
    assert float(state.info["assist_level"]) == 0.75


def test_unaided_episodes_ride_without_the_assist_and_leave_the_adapting_level():
    """`assist.unaided`: a drawn share of the training episodes gets no hand (share 0, no
    force) and, ending, leaves the world's level; the others get the level and move it."""
    config = _quiet("skate", reference="none", episode_length=1)   # every step ends one
    config.assist.update(stiffness=1000.0, damping=300.0, adapt=0.25, adapt_seconds=1.0,
                         unaided=0.5)
    env = tasks.make("skate", config, curriculum_worlds=50)
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 64))
    unaided = np.asarray(states.info["unaided"])
    assert 0.3 < unaided.mean() < 0.7
    step = jax.jit(env.step)
    for world in (int(np.argmax(unaided)), int(np.argmin(unaided))):
        state = jax.tree.map(lambda x, w=world: x[w], states)
        state.info["assist_level"] = jnp.asarray(0.5)
        state.info["phase"] = jnp.asarray(0.6)                     # mid-swing: the hand weighs
        state = step(state, jnp.zeros(12))                          # a 20 ms episode ended
        if unaided[world]:
            assert float(state.metrics["assist_share"]) == 0.0
            assert float(state.metrics["assist_force"]) == 0.0
            assert float(state.info["assist_level"]) == 0.5
            assert float(state.metrics["unaided"]) == 1
        else:
            assert float(state.metrics["assist_share"]) == 0.5
            assert float(state.info["assist_level"]) == 0.75
            assert float(state.metrics["unaided"]) == 0
        assert float(state.metrics["unaided_end"]) == float(unaided[world])
    bad = _quiet("skate")
    bad.assist.update(stiffness=1000.0, unaided=1.5)
    with pytest.raises(ValueError, match="assist.unaided = 1.5: must be in"):
        tasks.make("skate", bad, curriculum_worlds=50)


def test_a_command_curriculum_raises_a_worlds_top_speed_after_a_tracked_command_lowers_on_a_miss():
    """`command.curriculum`: each world draws ẋ up to its own top, from `start`; a command held
    `min_seconds` or more raises it by `adapt` when the deck term's mean over it reached
    `threshold`, lowers it when not, within [start, lin_vel_x[1]]; a shorter one leaves it.
    Kept across resets; nothing outside training; bad values refused by name."""
    config = _quiet("skate", reference="none")
    config.command.curriculum.update(adapt=0.1, start=0.4, threshold=0.8, min_seconds=1.0)
    low, high = config.command.lin_vel_x
    env = tasks.make("skate", config, curriculum_worlds=8)
    states = jax.vmap(env.reset)(jax.random.split(jax.random.PRNGKey(0), 64))
    assert np.all(np.asarray(states.info["command_max"]) == np.float32(0.4))
    assert np.all((states.info["command"][:, 0] >= low) & (states.info["command"][:, 0] <= 0.4))
    state = jax.tree.map(lambda x: x[0], states)
    assert env.config.command.curriculum.term == "deck_linvel_tracking"

    def adapted(top, steps, score, ended=True):
        info = dict(state.info, command_max=jnp.asarray(top), command_steps=jnp.asarray(steps),
                    command_score=jnp.asarray(score))
        return round(float(env._adapt_command(info, jnp.asarray(ended))), 6)

    assert adapted(0.6, 50, 40.0) == 0.7 and adapted(0.6, 50, 39.0) == 0.5   # 1.0 s, 0.8 of 50
    assert adapted(0.6, 49, 49.0) == 0.6 and adapted(0.6, 50, 50.0, ended=False) == 0.6
    assert adapted(0.45, 60, 0.0) == 0.4 and adapted(high - 0.05, 60, 60.0) == round(high, 6)
    every = env.config.command.resample_every
    state.info.update(command_max=jnp.asarray(0.6), command_steps=jnp.asarray(every - 1),
                      command_score=jnp.asarray(float(every)))   # tracked whatever this step adds
    state = env.step(state, jnp.zeros(12))                        # the command's end
    assert float(state.info["command_max"]) == pytest.approx(0.7)
    assert float(state.metrics["command_max"]) == pytest.approx(0.7)
    assert float(state.info["command_score"]) == 0.0 and int(state.info["command_steps"]) == 0
    assert low <= float(state.info["command"][0]) <= 0.7
    plain = tasks.make("skate", config)                              # evaluation's: no curriculum
    assert "command_max" not in plain.reset(jax.random.PRNGKey(0)).info
    assert "command_max" not in plain.metric_names()
    for key, value, match in (("adapt", -0.1, "command.curriculum.adapt = -0.1"),
                              ("start", 2.0, "command.curriculum.start = 2.0: must be within"),
                              ("term", "com_over_deck", "command.curriculum.term = "
                                                        "'com_over_deck': must be a reward term"),
                              ("threshold", 0.0, "command.curriculum.threshold = 0.0"),
                              ("min_seconds", 0.0, "command.curriculum.min_seconds = 0.0")):
        bad = _quiet("skate", reference="none")
        bad.command.curriculum.update(adapt=0.1)
        bad.command.curriculum[key] = value
        with pytest.raises(ValueError, match=match):
            tasks.make("skate", bad, curriculum_worlds=8)


class _FakePolicy:
    def __init__(self, config):
        self.meta = {"env_config": config.to_dict(), "task": "skate"}


def test_eval_holds_the_heading_of_a_policy_trained_to_turn():
    """A turning run draws joystick turns in training (`heading.turn_rate`); eval rides hold the
    start heading, so its drift is drift, unless `--turn` asks for one."""
    from skaterl.eval import evaluate

    config = _quiet("skate")
    config.heading.update(turn_rate=(-0.5, 0.5), max_yaw_rate=0.6, turn_with_command=True)
    assert evaluate.eval_config(_FakePolicy(config), 2.0, {}).heading.turn_rate == (0.0, 0.0)
    assert evaluate.eval_config(_FakePolicy(config), 2.0,
                                {"turn": 0.25}).heading.turn_rate == (0.25, 0.25)


def test_the_push_reference_plants_the_left_sole_then_swings_it_forward_and_up():
    """The table is the stance IK of the push: forward kinematics of home + offset, with the
    pelvis in the table's pose (risen, rolled), puts the left sole where `push_foot` says and
    both soles `weight_shift` to the left of the pelvis (the pelvis over towards the deck foot),
    both flat; numpy and JAX agree."""
    from skaterl.models import scene as scenes
    from skaterl.specs import kinematics, reemc
    from skaterl.tasks import reference

    env = tasks.make("skate", _quiet("skate"))
    ref, g = env.task.reference, env.config.gait
    period = g.double_support + g.single_support
    home = np.asarray(env.default_pose)

    def soles(offset, rise=0.0, roll=0.0):
        """Sole poses (4×4) in the pelvis's yaw frame, from the home pelvis's origin."""
        q = home + offset
        pelvis = np.eye(4)
        pelvis[:3, :3] = kinematics.rpy_matrix(roll, 0.0, 0.0)
        pelvis[2, 3] = rise
        return [pelvis @ kinematics.sole_pose_in_base(side, q[i:i + 6])
                for side, i in (("left", 0), ("right", 6))]

    assert reemc.LEG_JOINT_NAMES[0].startswith("leg_left")
    left_home, right_home = soles(0.0)
    for t, speed in ((0.0, 0.4), (0.3, 0.4), (g.double_support + 0.5, 0.4), (1.2, 0.85)):
        want = reference.push_foot(t, speed, g.double_support, g.single_support,
                                   window=env.task.push_window)
        shift, rise, roll = reference.pelvis_pose(t, speed, g.double_support, g.single_support,
                                                  g.weight_shift, g.swing_rise, g.swing_roll,
                                                  env.task.push_window)
        phase, speed = np.asarray(t / period), np.asarray(speed)
        np.testing.assert_allclose(ref.pelvis_pose(phase, speed), (rise, roll), atol=2e-3)
        left, right = soles(np.asarray(ref.offset(phase, speed, np)), rise, roll)
        np.testing.assert_allclose(left[:3, 3] - left_home[:3, 3], [want.x, shift, want.height],
                                   atol=2e-3)
        np.testing.assert_allclose(right[:3, 3] - right_home[:3, 3], [0.0, shift, 0.0],
                                   atol=2e-3)
        for sole, sole_home in ((left, left_home), (right, right_home)):
            np.testing.assert_allclose(sole[:3, :3], sole_home[:3, :3], atol=1e-2)
    mid_swing = g.double_support + g.single_support / 2
    assert reference.push_foot(mid_swing, 0.4, g.double_support,
                               g.single_support).height == reference.SWING_HEIGHT
    assert reference.pelvis_pose(mid_swing, 0.4, g.double_support, g.single_support,
                                 g.weight_shift, g.swing_rise, g.swing_roll)[1:] == (
        g.swing_rise, g.swing_roll)
    phases, speeds = jnp.linspace(0.0, 0.99, 7), jnp.linspace(0.1, 1.1, 7)
    for phase, speed in zip(phases, speeds):
        np.testing.assert_allclose(ref.offset(phase, speed, jnp),
                                   ref.offset(np.asarray(phase), np.asarray(speed), np),
                                   atol=1e-6)
        np.testing.assert_allclose(ref.pelvis_pose(phase, speed, jnp),
                                   ref.pelvis_pose(np.asarray(phase), np.asarray(speed), np),
                                   atol=1e-6)
    assert scenes.balanced_stance("skate").left_sole_height == 0.0


def test_the_weight_shift_is_whole_in_the_air_gone_mid_plant_and_smooth():
    """The pelvis stands `gait.weight_shift` towards the deck foot while the left foot is in
    the air, none in the middle of the paper's 0.75 s plant, and moves there without a jump; a
    short plant (`reach` at 1 m/s, 0.4 s) keeps some of it. Saved configs predate it (0 m)."""
    from skaterl.tasks import config as task_config
    from skaterl.tasks import reference

    g = tasks.default_config("skate").gait
    ds, ss, size = g.double_support, g.single_support, g.weight_shift
    assert size == pytest.approx(0.04)
    shift = functools.partial(reference.weight_shift, double_support=ds, single_support=ss,
                              size=size, window="reach")
    for speed in (0.2, 0.4, 1.0):
        assert all(shift(t, speed) == size for t in np.linspace(ds, ds + ss, 20, endpoint=False))
        path = np.array([shift(t, speed) for t in np.linspace(0.0, ds + ss, 1751)])
        assert np.abs(np.diff(path)).max() < size * 0.01           # ≤ 1 % of it per ms
    assert shift(ds / 2, 0.4) == 0.0
    assert 0.0 < shift(ds - 0.2, 1.0) < size
    assert task_config.PREDATED["gait.weight_shift"] == 0.0
    config = _quiet("skate")
    config.gait.weight_shift = 0.3
    with pytest.raises(ValueError, match=r"gait.weight_shift.*\[0, 0.11\] m"):
        tasks.make("skate", config)


def test_a_held_weight_shift_keeps_the_pelvis_towards_the_deck_foot_while_both_push():
    """`gait.stance_shift` keeps that share of the weight shift through the double support:
    0 puts the pelvis back between the soles mid-plant, 1 keeps it over the deck foot all the
    cycle (where the left leg reaches the ground: cut only late in a long stroke), and the
    pelvis the push reference stands (`Reference.pelvis_beside`) follows it. Out of [0, 1] is
    refused by name."""
    from skaterl.tasks import reference

    config = _quiet("skate")
    config.gait.weight_shift = 0.11
    ds, ss = config.gait.double_support, config.gait.single_support
    mid_plant = [reference.weight_shift(ds / 2, 0.2, ds, ss, 0.11, "full", hold)
                 for hold in (0.0, 0.5, 1.0)]
    assert mid_plant == pytest.approx([0.0, 0.055, 0.11])
    half_gap = 0.11
    phases = np.linspace(0.0, 1.0, 200, endpoint=False)
    for hold, farthest in ((0.0, half_gap), (0.5, half_gap / 2), (1.0, 0.0)):
        config.gait.stance_shift = hold
        ref = tasks.make("skate", config).task.reference
        beside = ref.pelvis_beside(phases, np.full_like(phases, 0.2))
        assert beside.max() == pytest.approx(farthest, abs=2e-3)
        assert beside.min() == pytest.approx(0.0, abs=2e-3)      # over it in the swing
    config.gait.stance_shift = 1.5
    with pytest.raises(ValueError, match=r"gait.stance_shift = 1.5: must be in \[0, 1\]"):
        tasks.make("skate", config)


def test_a_weight_shift_over_the_deck_foot_is_cut_where_the_left_leg_cannot_reach():
    """`gait.weight_shift` may stand the pelvis right over the deck foot (half the soles'
    gap): the push then keeps it mid-swing at every speed, where the pose's CoM stands over
    the deck sole, and cuts it only where the left sole, far behind on the ground at the end
    of a long stroke, is out of reach; the cut eases in and out no faster than the shift
    itself. A shift the legs reach throughout (the default) is never cut."""
    import importlib.util
    import pathlib

    from skaterl.models import scene as scenes
    from skaterl.tasks import reference

    g = tasks.default_config("skate").gait
    ds, ss = g.double_support, g.single_support
    stance = scenes.balanced_stance("skate")
    over = (stance.left_sole_xy[1] - stance.right_sole_xy[1]) / 2
    assert over == pytest.approx(0.11)
    times = np.linspace(0.0, ds + ss, 351, endpoint=False)
    for window in reference.WINDOWS:
        for speed in (0.2, 0.6, 1.0):
            def pose(t, shift):
                return reference.push_pose(stance, t, speed, ds, ss, shift, g.swing_rise,
                                           g.swing_roll, window)

            eased = [reference.pelvis_pose(t, speed, ds, ss, over, g.swing_rise, g.swing_roll,
                                           window)[0] for t in times]
            shifts = np.array([pose(t, over)[1] for t in times])
            assert np.all(shifts <= np.array(eased) + 1e-9)
            assert pose(ds + ss / 2, over)[1] == pytest.approx(over)
            for t, shift in zip(times, shifts):              # every sample is reachable
                foot, _, rise, roll = pose(t, over)
                reference.leg_angles(stance, foot, shift, rise, roll)
            slope = np.abs(np.diff(shifts)) / np.diff(times)
            assert slope.max() <= 1.5 * over / reference.SHIFT_EASE_S * 1.05
            assert [pose(t, g.weight_shift)[1] for t in times] == pytest.approx(
                [reference.pelvis_pose(t, speed, ds, ss, g.weight_shift, g.swing_rise,
                                       g.swing_roll, window)[0] for t in times])
    cut = reference.push_pose(stance, ds, 1.0, ds, ss, over, g.swing_rise, g.swing_roll,
                              "full")[1]
    assert 0.04 < cut < over - 0.02                          # at the lift, 0.2 m behind
    with pytest.raises(ValueError, match="out of reach"):
        reference.leg_angles(stance, reference.push_foot(ds, 1.0, ds, ss), over, 0.0,
                             g.swing_roll)
    path = pathlib.Path(__file__).parents[1] / "bench/one_leg_torques.py"
    spec = importlib.util.spec_from_file_location("one_leg_torques", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    model = bench.robot()
    assert bench.com_beside_sole(model, g.swing_rise, g.swing_roll, g.weight_shift) > 0.05
    assert abs(bench.com_beside_sole(model, g.swing_rise, g.swing_roll, over)) < 0.02
    config = _quiet("skate")
    config.gait.weight_shift = over
    assert tasks.make("skate", config).task.reference is not None


def test_on_one_leg_the_pelvis_is_scored_against_the_pushs_risen_and_rolled_pose():
    """`base_height` and `torso_tilt` score the pelvis against the push reference's pose: the
    scripted push, risen `gait.swing_rise` and rolled `gait.swing_roll` mid-swing and level at
    the home height mid-plant, costs neither; scored against the level home stance (a config
    from before the pose, which `tasks.config.PREDATED` gives 0 m and 0 rad), mid-swing it
    pays the rise and the roll squared."""
    from skaterl.tasks import scripted

    g = tasks.default_config("skate").gait
    assert (g.swing_rise, g.swing_roll) == pytest.approx((0.07, 0.15))
    assert task_config.PREDATED["gait.swing_rise"] == task_config.PREDATED["gait.swing_roll"] == 0
    now = tasks.make("skate", _quiet("skate"))
    level = tasks.make("skate", _quiet("skate"))
    level.task.reference = dataclasses.replace(level.task.reference, pelvis=None)
    replay = scripted.Replay(now)
    period, dt, speed = g.double_support + g.single_support, now.dt, 0.4
    start = dict(now.reset(jax.random.PRNGKey(0)).info)

    def terms(env, t):
        m, action = replay.measurements("push", t, speed)
        info = {**start, "phase": jnp.asarray((t - dt) / period),
                "command": jnp.array([speed, 0.0, 0.0])}
        readings, *_, scored, _ = env.score(m, action, info)
        return readings, {k: float(scored[k]) for k in ("base_height", "torso_tilt")}

    readings, swing = terms(now, g.double_support + g.single_support / 2)
    assert float(readings.base_pos[2]) == pytest.approx(0.80 + g.swing_rise, abs=2e-3)
    assert float(readings.roll) == pytest.approx(g.swing_roll, abs=2e-3)
    assert swing["base_height"] < 1e-5 and swing["torso_tilt"] < 1e-5
    _, plant = terms(now, g.double_support / 2)
    assert plant["base_height"] < 1e-5 and plant["torso_tilt"] < 1e-5
    _, against_level = terms(level, g.double_support + g.single_support / 2)
    assert against_level["base_height"] == pytest.approx(g.swing_rise ** 2, rel=0.05)
    assert against_level["torso_tilt"] == pytest.approx(g.swing_roll ** 2, rel=0.05)


def test_the_pelvis_beside_the_deck_is_measured_from_the_deck_centre_line():
    """`pelvis_beside_deck` (a per-step metric; eval's `pelvis_beside_deck_in_swing_m`): the
    scripted push's pelvis stands 0.12 m towards the push foot from the deck's centre line at
    home, less `gait.weight_shift` mid-swing, and ~0 with the pelvis over the deck foot."""
    from skaterl.tasks import scripted

    g = tasks.default_config("skate").gait
    beside = {}
    for shift in (g.weight_shift, 0.11):
        config = _quiet("skate")
        config.gait.weight_shift = shift
        env = tasks.make("skate", config)
        replay = scripted.Replay(env)
        start = dict(env.reset(jax.random.PRNGKey(0)).info)
        for name, t in (("plant", g.double_support / 2),
                        ("swing", g.double_support + g.single_support / 2)):
            m, action = replay.measurements("push", t, 0.4)
            info = {**start, "phase": jnp.asarray(t / (g.double_support + g.single_support)),
                    "command": jnp.array([0.4, 0.0, 0.0]), "on_deck": jnp.asarray(True)}
            readings = env.score(m, action, info)[0]
            beside[shift, name] = float(env.task.task_metrics(readings, info,
                                                              jnp)["pelvis_beside_deck"])
    assert beside[g.weight_shift, "plant"] == pytest.approx(0.12, abs=0.01)
    assert beside[g.weight_shift, "swing"] == pytest.approx(0.12 - g.weight_shift, abs=0.01)
    assert beside[0.11, "swing"] == pytest.approx(0.01, abs=0.01)


def test_the_swings_pelvis_pose_leaves_the_deck_foot_torque_to_balance_with():
    """Why the push rises and rolls on one leg (`bench/one_leg_torques.py`): standing still on
    the deck foot alone at the home stance's height takes over 90 % of the right hip roll's
    torque limit and over 80 % of the knee's; in the default swing pose neither needs 75 %."""
    import importlib.util
    import pathlib

    path = pathlib.Path(__file__).parents[1] / "bench/one_leg_torques.py"
    spec = importlib.util.spec_from_file_location("one_leg_torques", path)
    bench = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(bench)
    g = tasks.default_config("skate").gait
    model = bench.robot()
    _, level = bench.one_leg(model, 0.0, 0.0)
    _, posed = bench.one_leg(model, g.swing_rise, g.swing_roll)
    hip_roll, knee = 1, 3
    assert level[hip_roll] > 0.9 and level[knee] > 0.8, level
    assert posed[hip_roll] < 0.75 and posed[knee] < 0.75, posed
    assert posed.max() < 0.75


def test_above_the_legs_reach_the_push_foot_lands_later_and_the_clock_follows_it():
    """`reach`: up to 2·MAX_STROKE / 0.75 s the paper's push; faster, the left sole lands when a
    stroke of ±MAX_STROKE is left before the double support ends, planted at the board's speed,
    and the clock's swing (and the air-time cap with it) takes the rest of the cycle."""
    from skaterl.tasks import reference

    env = tasks.make("skate", _quiet("skate"))
    g, task = env.config.gait, env.task
    ds, ss = g.double_support, g.single_support
    assert task.push_window == "reach"
    slowest_reaching = 2 * reference.MAX_STROKE / ds
    for speed in (0.2, 0.4, slowest_reaching):
        for t in np.linspace(0.0, ds + ss, 36):
            assert (reference.push_foot(t, speed, ds, ss, window="reach")
                    == reference.push_foot(t, speed, ds, ss, window="full"))
    assert float(reference.contact_time(1.0, ds, "reach")) == pytest.approx(0.4)
    landing = ds - 0.4
    assert reference.push_foot(landing - 0.1, 1.0, ds, ss, window="reach").height > 0.01
    planted = [reference.push_foot(t, 1.0, ds, ss, window="reach")
               for t in (landing + 0.01, landing + 0.2, ds - 0.01)]
    assert all(f.height == 0.0 and f.load > 0 for f in planted)
    sweep = (planted[0].x - planted[-1].x) / (ds - 0.01 - landing - 0.01)
    assert sweep == pytest.approx(1.0, rel=1e-6)               # the board's speed over ground
    assert planted[0].x <= reference.MAX_STROKE
    assert reference.push_foot(0.1, 1.0, ds, ss, window="full").height == 0.0

    info = {**task.episode_state(np), "command": np.array([1.0, 0.0, 0.0])}
    scale = float(task.swing_scale(info, np))
    assert scale == pytest.approx((ds + ss - 0.4) / ss)
    for t, want in ((0.1, 1.0), (landing + 0.1, -1.0), (ds - 0.1, -1.0), (ds + 0.5, 1.0)):
        info["phase"] = np.asarray(t / (ds + ss))
        assert float(task.swing(info, np)[0]) == pytest.approx(want)
        info["command"] = np.array([0.4, 0.0, 0.0])
        slow = -1.0 if t < ds else 1.0
        assert float(task.swing(info, np)[0]) == pytest.approx(slow)
        info["command"] = np.array([1.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="gait.push_window"):
        config = _quiet("skate")
        config.gait.push_window = "glide"
        tasks.make("skate", config)


def test_a_zero_action_follows_the_push_on_the_clock():
    """With the reference on, a zero action plants the left foot through the double support
    and lifts it in the swing; `reference = "none"` keeps it down; a bad name is refused."""
    config = _quiet("skate")
    config.reset.random_phase = False
    env = tasks.make("skate", config)
    reset, step = jax.jit(env.reset), jax.jit(env.step)
    state = reset(jax.random.PRNGKey(0), jnp.array([0.4, 0.0, 0.0]))
    heights, contact = [], []
    for _ in range(int(round(1.2 / env.dt))):      # the swing starts at 0.75 s
        state = step(state, jnp.zeros(12))
        heights.append(float(env._read(state.pipeline_state.measurements).sole_pos[0, 2]))
        contact.append(float(state.metrics["left_foot_contact"]))
    plant = int(0.6 / env.dt)
    assert min(contact[:plant]) == 1.0 and max(heights[:plant]) < 0.02
    assert max(heights[plant:]) > 0.03 and min(contact[plant:]) == 0.0
    with pytest.raises(ValueError, match="reference"):
        tasks.make("skate", _quiet("skate", reference="glide"))
    with pytest.raises(ValueError, match="reference"):
        tasks.make("walk", _quiet("walk", reference="push"))


def test_the_deck_term_pays_a_steady_ride_not_a_speed_that_swings_about_the_same_mean():
    """With the deck's velocity averaged over a push cycle (`reward.deck_tracking_average_s`),
    a deck that swings 0.03 → 0.6 → 0.03 m/s every 1.75 s (r2's, at a 0.6 m/s command) earns
    less than a steady deck at its mean speed; scored instantaneously (0 s) the narrow kernel
    paid the swinging one almost twice as much."""
    import types

    from skaterl.tasks import rewards as R

    def paid(average_s, speeds):
        config = _quiet("skate")
        config.reward.deck_tracking_average_s = average_s
        task = tasks.make("skate", config).task
        info = task.episode_state(np)
        total = []
        for v in speeds:
            r = types.SimpleNamespace(task={"deck_linvel": np.array([v, 0.0, 0.0])}, yaw=0.0)
            info = {**info, **task.track(r, info, np)}
            total.append(float(R.linvel_tracking(jnp.array([0.6, 0.0]),
                                                 jnp.asarray(info["deck_velocity_history"].mean(0)),
                                                 config.reward.deck_tracking_sigma)))
        return np.mean(total[-5 * 88:])           # the last 5 cycles of 20 ms steps

    t = np.arange(20 * 88) * 0.02
    swinging = 0.315 - 0.285 * np.cos(2 * np.pi * t / 1.75)
    steady = np.full_like(t, 0.315)                   # the swinging one's mean
    assert paid(1.75, swinging) < 1.005 * paid(1.75, steady)
    assert paid(0.0, swinging) > 1.9 * paid(0.0, steady)    # almost twice as much
    assert tasks.default_config("skate").reward.deck_tracking_average_s == 1.75
    assert task_config.PREDATED["reward.deck_tracking_average_s"] == 0.0
    with pytest.raises(ValueError, match="deck_tracking_average_s"):
        tasks.make("skate", _quiet("skate", reward={**_quiet("skate").reward.to_dict(),
                                                    "deck_tracking_average_s": -1.0}))


def test_the_yaw_kernel_widens_by_its_factor_and_the_speed_kernel_stays():
    """`reward.deck_yaw_sigma_factor` scales the yaw-rate term's σ alone: at s38's σ = 0.02 a
    0.25 rad/s turn met at 0.05 rad/s pays e^-2 of the term, 4 × wider e^-0.5; the speed term
    reads the same σ as before."""
    import types

    from skaterl.tasks.task import Step

    def paid(factor, name, angvel, velocity):
        config = _quiet("skate", reference="none")
        config.reward.deck_tracking_sigma = 0.02
        config.reward.deck_yaw_sigma_factor = factor
        task = tasks.make("skate", config).task
        info = {**task.episode_state(np), "command": np.array([0.6, 0.0, 0.25]),
                "deck_velocity_history": np.tile([velocity, 0.0], (task.deck_tracking_window, 1))}
        readings = types.SimpleNamespace(task={"deck_angvel": np.array([0.0, 0.0, angvel])})
        step = Step(task, readings, None, info, None, None, None)
        term = task.reward_terms()[name]
        return float(term.func(*term.inputs(step)))

    assert paid(1.0, "deck_yaw_rate_tracking", 0.05, 0.6) == pytest.approx(np.exp(-2.0), rel=1e-4)
    assert paid(4.0, "deck_yaw_rate_tracking", 0.05, 0.6) == pytest.approx(np.exp(-0.5), rel=1e-4)
    for factor in (1.0, 4.0):      # 0.1 m/s slow: e^(-0.01 / 0.02)
        assert paid(factor, "deck_linvel_tracking", 0.25, 0.5) == pytest.approx(np.exp(-0.5),
                                                                                rel=1e-4)


def test_noslip_iterations_reach_the_task_and_deploy_models_and_mjx_refuses_them():
    """`env.noslip_iterations` sets MuJoCo's noslip post-processor in the task's model and in
    deploy-sim's; MJX has none and would step without it, so it refuses; a bad count is named."""
    from skaterl.deploy import policy, sim2sim

    config = tasks.default_config("skate")
    assert config.noslip_iterations == 0
    config.noslip_iterations = 10
    assert tasks.make("skate", config, backend="cpu").model.opt.noslip_iterations == 10
    with pytest.raises(ValueError, match="noslip_iterations = 10: the mjx backend has no "
                                         "noslip solver"):
        tasks.make("skate", config, backend="mjx")
    shipped = policy.load(None)           # trained with it on, as the policy's config says
    assert shipped.meta["env_config"]["noslip_iterations"] == 10
    assert sim2sim.Runner(shipped, sim_dt=0.005).model.opt.noslip_iterations == 10
    for saved in (0, None):                 # off, or saved before the key: MuJoCo's default
        env_config = {**shipped.meta["env_config"], "noslip_iterations": saved}
        if saved is None:
            del env_config["noslip_iterations"]
        runner = sim2sim.Runner(dataclasses.replace(shipped, meta={**shipped.meta,
                                                                   "env_config": env_config}),
                                sim_dt=0.005)
        assert runner.model.opt.noslip_iterations == 0
    config.noslip_iterations = -1
    with pytest.raises(ValueError, match=r"config noslip_iterations = -1: must be a whole number"):
        tasks.make("skate", config, backend="cpu")
