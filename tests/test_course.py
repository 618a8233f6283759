"""Courses a scripted joystick drives (`eval.course`): their schedules and paths, the
cross-track error and completion of a ride, the refusals, and `skaterl eval --course` and
`skaterl play --course` end to end."""

import copy
import dataclasses
import json

import numpy as np
import pytest

from skaterl.cli import main as cli_main
from skaterl.deploy import policy
from skaterl.eval import course as courses


def test_a_figure_eight_is_two_loops_of_its_radius_that_meet_where_the_lead_in_ends():
    c = courses.make("figure8", speed=0.8, radius=2.0, dt=0.02)
    lead = int(round(courses.LEAD_IN_S / 0.02))
    assert c.max_turn_rate == pytest.approx(0.4)
    assert np.all(c.turn_rate[:lead] == 0) and np.all(c.speed == pytest.approx(0.8))
    path = c.path((1.0, -2.0), start_heading=np.pi / 2)
    end_of_lead = path[lead]
    np.testing.assert_allclose(end_of_lead, [1.0, -2.0 + 0.8 * courses.LEAD_IN_S], atol=1e-6)
    loop = (len(c.speed) - lead) // 2
    np.testing.assert_allclose(path[lead + loop], end_of_lead, atol=0.02)    # back after one
    np.testing.assert_allclose(path[-1], end_of_lead, atol=0.04)             # and the other
    left = path[lead + loop // 2] - end_of_lead          # half way round the first loop:
    np.testing.assert_allclose(left, [-4.0, 0.0], atol=0.05)   # 2R to the left of the heading
    right = path[lead + loop + loop // 2] - end_of_lead
    np.testing.assert_allclose(right, [4.0, 0.0], atol=0.05)   # the second loop to the right
    length = np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1))
    assert length == pytest.approx(0.8 * c.seconds, rel=1e-3)


def test_a_slalom_swings_its_turn_rate_both_ways_up_to_speed_over_radius():
    c = courses.make("slalom", speed=0.6, radius=3.0)
    turns = c.turn_rate[int(round(courses.LEAD_IN_S / c.dt)):]
    assert turns.max() == pytest.approx(0.2, rel=1e-3) and turns.min() == pytest.approx(-0.2,
                                                                                       rel=1e-3)
    assert c.seconds == pytest.approx(courses.LEAD_IN_S + 2 * courses.SLALOM_PERIOD_S)


def test_cross_track_error_is_the_distance_to_the_nearest_point_near_the_rides_progress():
    path = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0]])
    gap, arc = courses.follow_path(path, np.array([[-1.0, 0.0], [1.0, 0.5], [2.5, 1.0]]),
                                   window=2.5)
    np.testing.assert_allclose(gap, [1.0, 0.5, 0.5])
    np.testing.assert_allclose(arc, [0.0, 1.0, 3.0])
    # a path that comes back by its start: a ride still at the start is matched to the start,
    # one that has gone round to the end
    loop = np.array([[0.0, 0.0], [3.0, 0.0], [3.0, 3.0], [0.0, 3.0], [0.0, 0.2]])
    _, still = courses.follow_path(loop, np.zeros((4, 2)))
    np.testing.assert_allclose(still, 0.0)
    round_ = np.concatenate([loop[:4] + [[0.1, 0.1]], [[0.0, 0.1]]])
    dense = np.concatenate([np.linspace(a, b, 20) for a, b in zip(round_[:-1], round_[1:])])
    _, went = courses.follow_path(loop, dense)
    assert went[-1] > 11.0


def _records(xy, heading=0.0, yaw_rate=0.0, course_step=None, terminated=None):
    n = len(xy)
    return {"deck_x": xy[None, :, 0], "deck_y": xy[None, :, 1],
            "heading": np.full((1, n), heading), "deck_yaw_rate": np.full((1, n), yaw_rate),
            "deck_roll": np.full((1, n), np.radians(4.0)),
            "course_step": (np.arange(n) if course_step is None else course_step)[None],
            "terminated": (np.zeros(n) if terminated is None else terminated)[None]}


def test_a_ride_on_the_path_scores_zero_error_and_the_whole_course_one_that_stands_none():
    c = courses.make("figure8", speed=0.8, radius=2.0)
    n = len(c.speed)
    alive = np.ones((1, n))
    on = c.path()[1:]
    row, _ = courses.ride_metrics(c, _records(on), alive)
    assert row["cross_track_error_m"] < 0.02 and row["completed"] > 0.99
    assert row["survival_rate"] == 1.0 and row["deck_roll_deg"] == pytest.approx(4.0)
    assert row["yaw_rate_error_radps"] == pytest.approx(0.4, rel=1e-3)   # a deck that never turns
    assert row["lead_in_s"] == pytest.approx(courses.LEAD_IN_S)
    still, _ = courses.ride_metrics(c, _records(np.zeros((n, 2))), alive)
    assert still["cross_track_error_m"] == 0.0 and still["completed"] < 0.01


def test_the_joystick_waits_at_the_lead_ins_end_until_the_deck_gets_there():
    c = courses.make("figure8", speed=0.8, radius=2.0, dt=0.02)
    lead, n = c.lead_steps, len(c.speed)
    assert lead == int(round(courses.LEAD_IN_S / 0.02))
    assert c.lead_in_m == pytest.approx(0.8 * courses.LEAD_IN_S)
    assert c.longest_steps == n + int(round(courses.WAIT_S / 0.02))
    assert c.wait_steps == int(round(courses.WAIT_S / 0.02))
    at = np.array([0, lead - 1, lead - 1, lead, n - 1, n])
    along = np.array([0.0, 3.9, c.lead_in_m, 0.0, 0.0, 0.0])   # m ahead of the start
    north = (0.0, 0.0, np.pi / 2)          # a start heading along +y; 0.5 m aside is not ahead
    np.testing.assert_array_equal(c.next_step(at, north, 0.5, along, at + 1),
                                  [1, lead - 1, lead, lead + 1, n, n])
    # short of the lead-in's end it waits `wait_steps` at most, then drives on
    waited = np.arange(c.wait_steps + 2)
    ridden = lead + waited
    np.testing.assert_array_equal(c.next_step(np.full_like(ridden, lead - 1), north, 0.5, 0.0,
                                              ridden),
                                  np.where(waited < c.wait_steps, lead - 1, lead))
    speed, turn = c.command(np.array([lead - 1, lead, n]))
    np.testing.assert_allclose(speed, 0.8)
    np.testing.assert_allclose(turn, [0.0, 0.4, 0.0])      # straight on once it is done
    # a course without a lead-in never waits
    short = courses.make("slalom", speed=0.6, radius=3.0, lead_in=0.0)
    assert short.lead_steps == 0 and short.longest_steps == len(short.speed)
    np.testing.assert_array_equal(short.next_step(np.array([0]), north, 0.0, 0.0, 1), [1])


def test_a_ride_that_reaches_the_lead_ins_end_late_and_then_follows_the_course_scores_none():
    """A rider slow off the line (2 s more to the lead-in's end, the joystick waiting there)
    that then rides the loops exactly, and falls only after the course: no error, the whole
    path, survived; the time it took to the lead-in's end is its own figure."""
    c = courses.make("figure8", speed=0.8, radius=2.0)
    lead, n = c.lead_steps, len(c.speed)
    late = int(round(2.0 / c.dt))
    step = np.concatenate([np.arange(lead), np.full(late, lead - 1), np.arange(lead, n),
                           np.full(20, n)])
    path = c.path()
    xy = path[np.minimum(step + 1, n)]
    commanded = np.append(c.turn_rate, 0.0)[step]
    ended = np.zeros(len(step))
    ended[-1] = 1.0                                         # down after the course
    records = _records(xy, course_step=step, terminated=ended)
    records["deck_yaw_rate"] = commanded[None]
    row, _ = courses.ride_metrics(c, records, np.ones((1, len(step))))
    assert row["cross_track_error_m"] < 0.02 and row["completed"] > 0.99
    assert row["yaw_rate_error_radps"] < 1e-6 and row["survival_rate"] == 1.0
    assert row["lead_in_s"] == pytest.approx(courses.LEAD_IN_S + 2.0)
    # down in the lead-in: no time to its end, and no mean over no rides
    down = np.zeros(len(step))
    down[10] = 1.0
    alive = np.zeros((1, len(step)))
    alive[0, :11] = 1.0
    fell, _ = courses.ride_metrics(c, {**records, "terminated": down[None]}, alive)
    assert np.isnan(fell["lead_in_s"]) and np.isnan(fell["per_episode"]["lead_in_s"][0])
    assert fell["survival_rate"] == 0.0
    # down at the course's last step, it did not get through
    fell = np.zeros(len(step))
    fell[np.flatnonzero(step == n - 1)[0]] = 1.0
    short, _ = courses.ride_metrics(c, {**records, "terminated": fell[None]},
                                    np.ones((1, len(step))))
    assert short["survival_rate"] == 0.0
    # read against the schedule on time, its turns would come 2 s late
    on_time, _ = courses.ride_metrics(c, {**records, "course_step": np.arange(len(step))[None]},
                                      np.ones((1, len(step))))
    assert on_time["yaw_rate_error_radps"] > 0.05


def test_unknown_courses_and_turns_beyond_the_policy_are_refused_by_name():
    with pytest.raises(ValueError, match="unknown course 'loop'; choose one of figure8, slalom"):
        courses.make("loop")
    with pytest.raises(ValueError, match="course radius 0.0 m: must be > 0"):
        courses.make("figure8", radius=0.0)
    shipped = policy.load(None)
    top = shipped.meta["env_config"]["heading"]["max_yaw_rate"]
    fast = courses.make("figure8", speed=0.8, radius=0.8 / (top + 0.1))
    with pytest.raises(ValueError, match=rf"turns at {top + 0.1:.2f} rad/s .* heading.max_yaw_"
                                         rf"rate = {top} rad/s: a radius of at least"):
        courses.check_turns(fast, shipped.meta)
    with pytest.raises(ValueError, match="course speed 3 m/s is outside"):
        courses.check_turns(courses.make("slalom", speed=3.0, radius=20.0), shipped.meta)
    bounded = copy.deepcopy(shipped.meta)
    bounded["env_config"]["heading"].update(max_yaw_rate=0.5, min_turn_radius=2.0)
    with pytest.raises(ValueError, match=r"course figure8 turns on a 1.50 m radius, tighter "
                                         r"than .* heading.min_turn_radius = 2.0 m"):
        courses.check_turns(courses.make("figure8", speed=0.6, radius=1.5), bounded)
    courses.check_turns(courses.make("figure8", speed=0.6, radius=2.0), bounded)


def test_eval_course_rides_the_shipped_skater_and_writes_the_row_and_the_path(tmp_path, capsys):
    """One ride of a slalom at 1.0 m/s, turns of 4 m (0.25 rad/s): the row, its plot, and the
    heading target turning with the joystick (the deck's mean lean shows it leaning)."""
    assert cli_main(["eval", "--course", "slalom", "--course-speed", "1.0", "--course-radius",
                     "4.0", "--episodes", "1", "--out", str(tmp_path)]) == 0
    row = json.loads((tmp_path / "course_slalom.json").read_text())
    assert (tmp_path / "course_slalom.png").stat().st_size > 10_000
    assert row["course"] == "slalom" and row["episodes"] == 1
    assert row["max_turn_rate_radps"] == pytest.approx(0.25, rel=1e-3)
    assert row["provenance"]["run"] == policy.load(None).meta["provenance"]["run"]
    assert 0.0 < row["completed"] <= 1.0 and row["cross_track_error_m"] >= 0.0
    assert set(row["per_episode"]) == {"cross_track_error_m", "cross_track_max_m", "completed",
                                       "yaw_rate_error_radps", "deck_roll_deg", "lead_in_s"}
    # from rest it gets there after the schedule's 5 s, and before the joystick gives up waiting
    assert courses.LEAD_IN_S < row["lead_in_s"] < courses.LEAD_IN_S + courses.WAIT_S
    assert "slalom at 1 m/s, radius 4.00 m" in capsys.readouterr().out


def _play_short(tmp_path, monkeypatch, course, lead_in, steps):
    """`play.play` of the shipped skater on `course` at 0.6 m/s, 3 m turns, its lead-in
    `lead_in` s and its schedule cut to `steps`: (result, the turn rate the runner got each
    step)."""
    from skaterl.deploy import sim2sim
    from skaterl.view import play
    make = courses.make

    def short(*args, **kwargs):
        c = make(*args, **kwargs, lead_in=lead_in)
        return dataclasses.replace(c, speed=c.speed[:steps], turn_rate=c.turn_rate[:steps])

    seen = []
    step = sim2sim.Runner.step

    def spy(self):
        seen.append(float(self.info["turn_rate"]))
        return step(self)

    monkeypatch.setattr(courses, "make", short)
    monkeypatch.setattr(sim2sim.Runner, "step", spy)
    result = play.play(None, tmp_path, speed=0.6, width=160, height=120, progress=False,
                       course=course, radius=3.0)
    return result, seen


def test_play_course_drives_the_runner_with_the_joystick_and_plots_the_path(tmp_path,
                                                                          monkeypatch):
    """`skaterl play --course`: the schedule's speed and turn reach the runner each step (a
    course cut to 1 s here) and the first ride's path is plotted over the course's."""
    result, seen = _play_short(tmp_path, monkeypatch, "slalom", lead_in=0.0, steps=50)
    assert result["seconds"] == pytest.approx(1.0)
    assert (tmp_path / "skate_0.6mps_slalom_path.png").stat().st_size > 5_000
    assert result["path_plot"].endswith("skate_0.6mps_slalom_path.png")
    want = 0.2 * np.sin(2 * np.pi * np.arange(50) * 0.02 / courses.SLALOM_PERIOD_S)
    np.testing.assert_allclose(seen, want, atol=1e-6)


def test_play_course_waits_at_the_lead_ins_end_and_stops_once_through(tmp_path, monkeypatch):
    """A figure-eight's lead-in of 0.1 s (6 cm at 0.6 m/s) and 20 steps of its first loop: a
    rider from rest takes longer than 0.1 s to go 6 cm, so the joystick holds the lead-in's
    last, straight step (at most 0.3 s here) before the turn, and play stops when the ride is
    through."""
    monkeypatch.setattr(courses, "WAIT_S", 0.3)
    result, seen = _play_short(tmp_path, monkeypatch, "figure8", lead_in=0.1, steps=25)
    straight = int(np.argmax(np.abs(seen) > 0))       # steps before the first turn
    assert 5 < straight <= 5 + 15 and result["falls"] == 0
    assert len(seen) == straight + 20 and result["seconds"] == pytest.approx(len(seen) * 0.02)
