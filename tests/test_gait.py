"""Gait clocks: phase windows at known times, periods, smooth edges."""

import jax.numpy as jnp
import numpy as np
import pytest

from skaterl import tasks
from skaterl.tasks import gait

SKATE = tasks.task_class("skate").gait_schedule(tasks.default_config("skate"))
WALK = tasks.task_class("walk").gait_schedule(tasks.default_config("walk"))


def _at(schedule, seconds):
    return np.asarray(gait.indicators(schedule, jnp.asarray(seconds / schedule.period)))


def test_skate_cycle_is_075_double_then_1s_left_swing_with_right_always_down():
    assert SKATE.period == pytest.approx(1.75)
    np.testing.assert_allclose(_at(SKATE, 0.375), [-1, -1])     # double support
    np.testing.assert_allclose(_at(SKATE, 1.25), [1, -1])       # left foot swings
    for t in np.linspace(0, 1.75, 36):
        assert _at(SKATE, t)[1] == -1                            # right foot never leaves


def test_walk_cycle_is_22s_right_swing_double_left_swing_double():
    assert WALK.period == pytest.approx(2.2)
    np.testing.assert_allclose(_at(WALK, 0.375), [-1, 1])       # right swing (0–0.75 s)
    np.testing.assert_allclose(_at(WALK, 0.925), [-1, -1])      # double support
    np.testing.assert_allclose(_at(WALK, 1.475), [1, -1])       # left swing (1.1–1.85 s)
    np.testing.assert_allclose(_at(WALK, 2.025), [-1, -1])


def test_indicator_edges_are_smooth_monotone_and_centred_on_the_window_edge():
    ts = np.linspace(0.6, 0.9, 301)         # around the skate swing start at 0.75 s
    left = np.array([_at(SKATE, t)[0] for t in ts])
    assert np.all(np.diff(left) >= -1e-6)
    assert np.max(np.abs(np.diff(left))) < 0.05
    assert _at(SKATE, 0.75)[0] == pytest.approx(0.0, abs=1e-5)


def test_indicator_is_continuous_across_the_cycle_wrap():
    before, after = _at(WALK, 2.2 - 1e-4), _at(WALK, 1e-4)
    np.testing.assert_allclose(before, after, atol=1e-2)     # the right swing edge sits on 0


def test_clock_observation_is_sin_cos_of_the_phase_and_advance_wraps():
    np.testing.assert_allclose(gait.clock_observation(jnp.asarray(0.25)), [1, 0], atol=1e-6)
    phase = jnp.asarray(0.99)
    assert float(gait.advance(phase, 0.02, 1.0)) == pytest.approx(0.01, abs=1e-6)
    p = jnp.asarray(0.3)
    for _ in range(175):                  # 3.5 s of 50 Hz steps = two skate cycles
        p = gait.advance(p, 0.02, SKATE.period)
    assert float(p) == pytest.approx(0.3, abs=1e-4)


def test_bad_schedules_are_refused():
    with pytest.raises(ValueError, match="period"):
        gait.GaitSchedule(period=0.0, swing={})
    with pytest.raises(ValueError, match="unknown foot"):
        gait.GaitSchedule(period=1.0, swing={"middle": (0.0, 0.5)})
    with pytest.raises(ValueError, match="swing window"):
        gait.GaitSchedule(period=1.0, swing={"left": (0.6, 0.4)})


def test_a_swing_curriculum_shortens_the_left_swing_from_its_start():
    ts = np.arange(0.0, 1.75, 0.005)
    for scale in (0.2, 0.6):
        left = np.array([np.asarray(gait.indicators(SKATE, jnp.asarray(t / SKATE.period), jnp,
                                                    jnp.float32(scale)))[0] for t in ts])
        assert np.mean(left > 0) * SKATE.period == pytest.approx(scale * 1.0, abs=0.02)
        assert left[int(round((0.75 + 0.5 * scale) / 0.005))] == pytest.approx(1.0)
        assert left[int(round((0.75 + scale + 0.1) / 0.005))] == pytest.approx(-1.0)


def test_deep_in_swing_is_the_swing_less_its_grace_at_each_end_and_never_for_a_standing_foot():
    ts = np.arange(0.0, 1.75, 0.005)
    for scale in (1.0, 0.6):
        deep = np.array([bool(gait.deep_in_swing(SKATE, "left", t / SKATE.period, 0.1, np,
                                                 scale)) for t in ts])
        inside = ts[deep]
        assert inside.min() == pytest.approx(0.75 + 0.1, abs=0.006)
        assert inside.max() == pytest.approx(0.75 + scale * 1.0 - 0.1, abs=0.006)
        assert deep.mean() * SKATE.period == pytest.approx(scale * 1.0 - 0.2, abs=0.01)
    assert not np.any([gait.deep_in_swing(SKATE, "right", t / SKATE.period, 0.0, np)
                       for t in ts])
    mid = (0.75 + 0.5) / SKATE.period              # half a second into the swing
    assert not gait.deep_in_swing(SKATE, "left", mid, 0.1, np, 1.0, started_within=0.4)
    assert gait.deep_in_swing(SKATE, "left", mid, 0.1, np, 1.0, started_within=0.6)
