"""Gait metrics of `skaterl eval` / `deploy-sim` on hand-built contact sequences."""

from collections import defaultdict

import numpy as np
import pytest

from skaterl import tasks
from skaterl.tasks import config as task_config
from skaterl.tasks import metrics

DT = 0.02


def _clock(steps, swing_from, swing_to, period):
    """+1 inside [swing_from, swing_to) of each period (steps), −1 elsewhere."""
    t = np.arange(steps) % period
    return np.where((t >= swing_from) & (t < swing_to), 1.0, -1.0)[None]


def test_a_foot_that_follows_its_clock_agrees_everywhere_and_flies_the_whole_swing():
    swing = _clock(175, 37, 87, 87)            # 0.75 s down, 1.0 s up, two cycles
    contact = (swing < 0).astype(float)
    assert metrics.clock_agreement(contact, swing).mean() == 1.0
    total, longest = metrics.air_time_per_swing(contact, swing, np.ones_like(swing), DT)
    np.testing.assert_allclose([total[0], longest[0]], [1.0, 1.0])


def test_a_tapping_foot_agrees_half_the_time_and_flies_in_short_hops():
    swing = _clock(175, 37, 87, 87)
    contact = ((np.arange(175) // 2) % 2 == 0).astype(float)[None]   # 40 ms down, 40 ms up
    agreement = metrics.clock_agreement(contact, swing).mean()
    total, longest = metrics.air_time_per_swing(contact, swing, np.ones_like(swing), DT)
    assert 0.4 < agreement < 0.6
    assert 0.45 < total[0] < 0.55 and longest[0] <= 0.04 + 1e-9


def test_table_headers_drop_the_unit_suffix_and_keep_the_words():
    columns = ("mean_deck_speed_mps", "deck_speed_p5_p95_mps", "air_time_per_swing_s",
               "mean_episode_s")
    row = {"mean_deck_speed_mps": 0.2, "deck_speed_p5_p95_mps": [0.1, 0.3],
           "air_time_per_swing_s": 0.5, "mean_episode_s": 2.0}
    header, line = metrics.format_table(columns, {"0.50": row}).splitlines()
    assert header.split()[2:] == ["mean_deck_speed", "deck", "p5–p95", "air_time/swing",
                                  "mean_episode"]
    assert line.split() == ["0.50", "0.200", "0.10–0.30", "0.500", "2.000"]


def test_path_length_follows_a_turn_and_stops_at_the_first_fall():
    t = np.linspace(0.0, np.pi, 101)
    x, y = np.cos(t)[None], np.sin(t)[None]                  # half a circle of 1 m
    alive = np.ones((1, 101))
    assert metrics.path_length(x, y, alive)[0] == pytest.approx(np.pi, rel=1e-3)
    alive[0, 51:] = 0.0                                        # down half way round
    assert metrics.path_length(x, y, alive)[0] == pytest.approx(np.pi / 2, rel=1e-3)


def test_a_shove_is_ridden_out_when_the_ride_outlasts_its_window():
    shoved = np.zeros((3, 20))
    shoved[0, [2, 16]] = 1        # lasts all 20 steps: the first ridden, the second too late
    shoved[1, [3, 9]] = 1         # ends at step 10: the first ridden out, the second not
    shoved[2, [1, 15]] = 1        # ends at step 4; the shove at 15 came after it
    alive = np.ones((3, 20))
    alive[1, 11:] = 0.0
    alive[2, 5:] = 0.0
    terminated = np.array([False, True, True])
    count, share = metrics.shoves_ridden(shoved, alive, terminated, steps=5)
    assert count == pytest.approx(5 / 3)       # the shove after a fall is not one it met
    assert share == pytest.approx(2 / 4)       # ridden: [0, 2] and [1, 3]; felled: [1, 9], [2, 1]


def test_a_trailing_run_counts_back_from_each_worlds_last_live_step():
    flags = np.array([[0, 1, 1, 1, 0, 0], [1, 1, 1, 1, 1, 1], [1, 0, 1, 1, 1, 1],
                      [0, 0, 0, 0, 0, 0]], float)
    alive = np.array([[1, 1, 1, 1, 0, 0], [1, 1, 1, 1, 1, 1], [1, 1, 1, 0, 0, 0],
                      [1, 1, 0, 0, 0, 0]], float)
    # steps after the last live one do not count, held or not
    assert metrics.trailing_run(flags, alive).tolist() == [3, 6, 1, 0]


def test_a_speed_that_swings_within_each_cycle_misses_at_each_step_but_not_over_a_cycle():
    """The deck 0.1 m/s over the command through each 0.75 s push and 0.075 under it through
    the 1.0 s swing: its mean is the command, and the trailing cycle mean says so. The same
    swing 0.05 m/s faster misses the command by less at each step, and by 0.05 over a cycle."""
    period, steps = 87, 87 * 6
    t = np.arange(steps) % period
    speed = np.where(t < 37, 0.7, 0.525)[None] + np.array([[0.0], [0.05]])
    command = np.full_like(speed, 0.6)
    cycle = metrics.trailing_mean(speed, period)
    after = metrics.after_first_cycle(np.ones_like(speed), DT, period * DT)
    assert metrics.per_world_mean(np.abs(speed - command), after) == pytest.approx(
        [0.0856, 0.0782], abs=1e-3)
    assert metrics.per_world_mean(np.abs(cycle - command), after) == pytest.approx(
        [0.0006, 0.0494], abs=1e-3)
    # the start: the mean of the steps there are
    assert metrics.trailing_mean(np.array([[1.0, 3.0, 5.0, 7.0]]), 2).tolist() == [
        [1.0, 2.0, 4.0, 6.0]]


def test_a_turn_that_wobbles_with_the_push_misses_at_each_step_but_not_over_a_cycle():
    """The skate row's yaw-rate error, at each step and over the last cycle: a deck turning
    at the joystick's 0.3 rad/s on the cycle's mean, 0.2 faster through each push and 0.15
    slower through each swing, misses by ~0.17 at each step and by ~0 over a cycle; one 0.1
    rad/s short misses by 0.1 over a cycle."""
    task = tasks.make("skate", task_config.disable_randomness(tasks.default_config("skate"))).task
    period = int(round(task.schedule.period / DT))
    steps = period * 6
    push = np.arange(steps) % period < period * 0.75 / 1.75
    wobble = np.where(push, 0.15 * 1.0 / 0.75, -0.15)   # a zero mean over each cycle
    yaw = np.stack([0.3 + wobble, np.full(steps, 0.2)])
    records = defaultdict(lambda: np.zeros((2, steps)))
    records.update(deck_yaw_rate=yaw, turn_rate=np.full((2, steps), 0.3))
    row = task.episode_metrics(records, np.ones((2, steps)), np.zeros(2, bool), DT)
    per_step, cycle = (row["per_episode"][k] for k in
                       ("yaw_rate_error_radps", "cycle_yaw_rate_error_radps"))
    assert per_step == pytest.approx([0.171, 0.1], abs=0.01)
    assert cycle == pytest.approx([0.0, 0.1], abs=0.005)
