"""The glide (`tasks.glide`): the left foot's paths on and off the deck, the speed rule that
sends it there, and the skate task that observes, scores and acts around it."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from skaterl import tasks
from skaterl.models import scene
from skaterl.specs import reemc
from skaterl.specs import skateboard as board
from skaterl.tasks import config as task_config
from skaterl.tasks import glide, reference

DS, SS = 0.75, 1.0
PERIOD = DS + SS


@pytest.fixture(scope="module")
def stance():
    return scene.balanced_stance("skate")


def _glide_config(**changes):
    config = task_config.disable_randomness(tasks.default_config("skate"))
    config.glide.enabled = True
    config.reward.scales.glide_foot_surface = 1.0
    config.update(changes)
    return config


@pytest.fixture(scope="module")
def env():
    return tasks.make("skate", _glide_config())


def test_each_cycle_keeps_the_left_sole_where_its_combo_says(stance):
    spec = glide.Glide(-0.23, 0.05, 0.05)
    on_deck = glide.deck_foot(stance, spec)
    # on the deck: deck_x behind the right sole, deck_y to the left of its line, at its height
    assert on_deck.y == pytest.approx(stance.right_sole_xy[1] - stance.left_sole_xy[1]
                                      + spec.deck_y)
    assert on_deck.height == stance.right_sole_height
    for speed in (0.2, 0.6, 1.0):
        landing = float(glide.landing_time(speed, DS, "reach"))
        stroke = min(speed * (DS - landing) / 2, reference.MAX_STROKE)

        def foot(combo, t):
            return glide.glide_foot(stance, spec, combo, t, speed, DS, SS, "reach")

        for t in np.linspace(0.0, PERIOD, 50, endpoint=False):
            assert foot(2, t) == on_deck                              # a glide: no swing
        pushing = landing + 0.05
        assert foot(1, pushing) == reference.push_foot(pushing, speed, DS, SS, window="reach")
        assert foot(3, pushing) == on_deck                            # stands on it till lift
        # the swings end where the next stance begins: on the deck, or ahead on the ground
        end = (landing - 1e-6) % PERIOD
        assert foot(1, end).x == pytest.approx(on_deck.x, abs=1e-3)
        assert foot(1, end).height == pytest.approx(on_deck.height, abs=1e-3)
        assert foot(3, end).x == pytest.approx(stroke, abs=1e-3)
        assert foot(3, end).height == pytest.approx(0.0, abs=1e-3)


def test_a_swing_to_or_from_the_deck_clears_its_edge(stance):
    """Wherever the sole is over the deck's width it is at least as high as the deck top."""
    spec = glide.Glide(-0.23, 0.05, 0.05)
    # the deck's centre line in the left foot's y (the right sole stands a little left of it)
    deck_line = (stance.right_sole_xy[1] - stance.left_sole_xy[1]
                 - scene.right_sole_on_deck_at_home()[1])
    overlap = board.DEFAULT.deck_width / 2 + reemc.FOOT_BOX_HALF[1]
    for combo in (1, 3):
        for speed in (0.2, 1.0):
            for t in np.linspace(DS, PERIOD + DS - 0.4, 200):
                foot = glide.glide_foot(stance, spec, combo, t, speed, DS, SS, "reach")
                if abs(foot.y - deck_line) < overlap - 0.005:
                    assert foot.height >= stance.right_sole_height - 1e-6, (combo, speed, t)


def test_the_rule_glides_above_the_command_and_pushes_again_below_it():
    """Decided only as the clock crosses `DECIDE_LEAD_S` before the lift-off, taken up at the
    landing, with the hysteresis of `enter` and `leave`."""
    config = _glide_config()
    config.glide.update(enter=0.05, leave=0.15)
    dt = 0.02
    decide = (DS - glide.DECIDE_LEAD_S) / PERIOD
    on, nxt, phase = np.float32(0), np.float32(0), 0.0
    history = []
    # the board at 1.1 m/s for two cycles (above 1.0 + 0.05), then at 0.9 (within the
    # 0.15 below), then at 0.8 (below it)
    for step in range(int(round(6 * PERIOD / dt))):
        speed = 1.1 if step * dt < 2 * PERIOD else 0.9 if step * dt < 4 * PERIOD else 0.8
        before, phase = phase, (phase + dt / PERIOD) % 1.0
        was = nxt
        on, nxt = glide.update(on, nxt, before, phase, speed, 1.0, config, np)
        if nxt != was:
            assert glide.crossed(before, phase, decide, np)           # only at the decision
        history.append((step * dt, float(on), float(nxt)))
    times = np.array([h[0] for h in history])
    ons = np.array([h[1] for h in history])
    landing = float(glide.landing_time(1.0, DS, "reach"))
    first_on = times[np.argmax(ons > 0.5)]
    # the first decision (at 0.5 s) sends the swing onto the deck; it lands a cycle later
    assert first_on == pytest.approx(PERIOD + landing, abs=dt + 1e-6)
    assert ons[(times > 2.5 * PERIOD) & (times < 4 * PERIOD)].all()   # 0.9: still gliding
    assert not ons[times > 5 * PERIOD + landing + dt].any()            # 0.8: pushing again
    # never onto the deck at the command's speed (enter 0.05 above it)
    on, nxt = glide.update(np.float32(0), np.float32(0), decide - 0.001, decide + 0.001, 1.02,
                           1.0, config, np)
    assert nxt == 0.0


def test_the_skate_task_observes_scores_and_acts_around_the_glide(env):
    assert env.task.observation_layout()[-1] == ("glide", 2)
    state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    info = dict(state.info)
    assert float(info["glide_on"]) == float(info["glide_next"]) == 0.0
    assert list(np.asarray(state.obs[-2:])) == [0.0, 0.0]
    task = env.task
    # mid-swing at 0.6 m/s: the four cycles ask for four different legs
    info.update(phase=jnp.asarray((DS + 0.5) / PERIOD), command=jnp.array([0.6, 0.0, 0.0]),
                task_steps=jnp.asarray(100))
    offsets = []
    for on, nxt in ((0, 0), (0, 1), (1, 1), (1, 0)):
        state_info = {**info, "glide_on": jnp.float32(on), "glide_next": jnp.float32(nxt)}
        offsets.append(np.asarray(task.action_offset(state_info, jnp)))
        swing = float(task.swing(state_info, jnp)[0])
        assert swing == (-1.0 if (on, nxt) == (1, 1) else 1.0)          # a glide: stance
        deep = bool(task.deep_in_swing(state_info, "left", 0.1, 1.0, 10.0, jnp))
        assert deep == ((on, nxt) != (1, 1))
    for i in range(4):
        for j in range(i):
            assert np.abs(offsets[i] - offsets[j]).max() > 0.02
    assert np.allclose(offsets[0], task.reference.offset(info["phase"] + task.dt / PERIOD, 0.6))
    # the JAX step carries the state, scores the foot term and observes it
    step = jax.jit(env.step)
    for _ in range(3):
        state = step(state, jnp.zeros(env.action_size))
    assert np.isfinite(float(state.reward)) and not float(state.done)
    assert "glide_on" in state.metrics and "glide_next" in state.info
    assert list(np.asarray(state.obs[-2:])) == [float(state.info["glide_on"]),
                                                float(state.info["glide_next"])]


def test_the_glides_foot_term_pays_the_surface_its_stance_wants():
    from skaterl.tasks import rewards as R
    stance, swing = -1.0, 1.0
    for want_deck, on_deck, on_ground, paid in ((True, True, False, 1.0),
                                                (True, False, True, -1.0),
                                                (False, False, True, 1.0),
                                                (False, True, False, -1.0),
                                                (True, False, False, 0.0)):
        assert float(R.foot_surface(jnp.asarray(on_deck), jnp.asarray(on_ground),
                                    jnp.asarray(want_deck), stance)) == paid
        assert float(R.foot_surface(jnp.asarray(on_deck), jnp.asarray(on_ground),
                                    jnp.asarray(want_deck), swing)) == 0.0


def test_a_glide_config_with_no_reference_or_a_bad_value_is_refused():
    with pytest.raises(ValueError, match="glide.enabled"):
        tasks.make("skate", _glide_config(reference="none"))
    with pytest.raises(ValueError, match="glide.deck_x"):
        tasks.make("skate", _glide_config(glide={**_glide_config().glide.to_dict(),
                                                 "deck_x": -0.1}))
    config = task_config.disable_randomness(tasks.default_config("skate"))
    config.reward.scales.glide_foot_surface = 1.0
    with pytest.raises(ValueError, match="glide_foot_surface"):
        tasks.make("skate", config)


def test_a_glide_policy_file_keeps_its_cycles_tables(env, tmp_path):
    """policy.npz carries the glide's tables, and a loaded policy's targets in each cycle are
    the task's own (`Task.action_offset`)."""
    from skaterl.deploy import policy as policies
    rng = np.random.default_rng(0)
    n_obs, n_act = env.observation_size, env.action_size
    pol = policies.Policy(kernels=[rng.normal(size=(n_obs, 2 * n_act)).astype(np.float32)],
                          biases=[np.zeros(2 * n_act, np.float32)],
                          obs_mean=np.zeros(n_obs, np.float32),
                          obs_std=np.ones(n_obs, np.float32),
                          meta=policies.task_meta(env, env.config), reference=env.task.reference)
    loaded = policies.load_file(pol.save(tmp_path / "p"))
    assert np.array_equal(loaded.reference.glide[0], env.task.reference.glide[0])
    action = np.zeros(n_act)
    phase = (DS + 0.3) / PERIOD
    for combo, (on, nxt) in enumerate(((0, 0), (0, 1), (1, 1), (1, 0))):
        info = {"phase": phase, "command": np.array([0.8, 0.0, 0.0]), "task_steps": 50,
                "glide_on": np.float32(on), "glide_next": np.float32(nxt)}
        want = env.default_pose + np.asarray(env.task.action_offset(info, np))
        got = loaded.targets(action, phase, 0.8, 50, combo)
        assert np.allclose(got, np.clip(want, env.joint_low, env.joint_high), atol=1e-5)


def test_push_only_rides_a_glide_policy_without_its_glide():
    """`eval --push-only`: the rule's threshold out of reach, so the same policy pushes every
    cycle (the glide's cost of transport is measured against it); refused without a glide."""
    from skaterl.eval import evaluate
    config = evaluate.with_conditions(_glide_config(), {"push_only": True})
    assert not glide.next_on_deck(0.0, 5.0, 1.0, config.glide.enter, config.glide.leave)
    with pytest.raises(ValueError, match="no glide"):
        evaluate.with_conditions(task_config.disable_randomness(
            tasks.default_config("skate")), {"push_only": True})
