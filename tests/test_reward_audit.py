"""The skate reward ranks scripted motions the way the task means it to: a push on the clock
earns more per step than tapping, scuffing, riding on one foot or standing still
(`skaterl.tasks.scripted`, `bench/reward_audit.py`)."""

import pytest

from skaterl import tasks
from skaterl.tasks import config as task_config
from skaterl.tasks import scripted

PAPER_CLOCK = {"gait_contact_force": 0.02, "gait_swing_speed": 0.2, "left_foot_air_time": 0.0}


def _scorer(paper_weights=False, **reward):
    config = task_config.disable_randomness(tasks.default_config("skate"))
    config.reward.update(reward)
    if paper_weights:
        config.reward.scales.update(PAPER_CLOCK)
        config.reward.contact_full_force_share = 0.5
        config.reward.deck_tracking_sigma = 0.25
    return scripted.Scorer(tasks.make("skate", config))


@pytest.fixture(scope="module")
def scorer():
    return _scorer()


@pytest.mark.parametrize("command", [0.2, 0.5, 0.9])
def test_a_push_on_the_clock_earns_the_most_per_step(scorer, command):
    scores = {m: scorer(m, 0.0 if m == "stand" else command, command)["reward"]
              for m in scripted.MOTIONS}
    push = scores.pop("push")
    runner_up = max(scores, key=scores.get)
    assert push > 1.08 * scores[runner_up], (push, scores)


def test_tapping_pays_for_each_short_flight(scorer):
    tap = scorer("tap", 0.5, 0.5)["terms"]
    push = scorer("push", 0.5, 0.5)["terms"]
    assert tap["left_foot_air_time"] < 0 < push["left_foot_air_time"]
    assert push["gait_contact_force"] > 1.5 * tap["gait_contact_force"]


def test_the_papers_clock_weights_hardly_tell_a_push_from_a_tap():
    """Why the first policy ignored the clock: at r10 0.02 / r11 0.2 a tap earns within 4 %
    of a push at the same speed (3 % before the push's pelvis rose and rolled in the swing,
    which costs it ~1 % in base and CoM speed terms)."""
    scorer = _scorer(paper_weights=True)
    push = scorer("push", 0.5, 0.5)["reward"]
    tap = scorer("tap", 0.5, 0.5)["reward"]
    assert abs(push - tap) < 0.04 * push


def test_a_foot_down_in_its_swing_scores_as_a_still_one_not_by_the_board_rolling_under_it(scorer):
    """r11 in the swing reads the left foot's speed over the deck; a tap's planted 40 ms read the
    board's speed there (`over_deck`, before) and were paid as swinging. Now they score −1
    (`zero`); the push, up for its whole swing, is paid the same either way."""
    before = _scorer(left_swing_speed_touching="over_deck")
    for motion, speed in (("tap", 0.5), ("tap", 0.9), ("push", 0.5)):
        now = scorer(motion, speed, speed)["terms"]["gait_swing_speed"]
        then = before(motion, speed, speed)["terms"]["gait_swing_speed"]
        if motion == "tap":
            assert now < then - 0.004, (speed, now, then)   # ≥ 0.2/s less
        else:
            assert now == pytest.approx(then, abs=1e-4)
    with pytest.raises(ValueError, match="reward.left_swing_speed_touching.*zero, over_deck"):
        _scorer(left_swing_speed_touching="ground")
    with pytest.raises(ValueError, match="reward.left_load_share_max.*1.5"):
        _scorer(left_load_share_max=1.5)


def test_once_the_board_rolls_fast_enough_following_the_glide_earns_more_than_pushing_on():
    """With a glide (`tasks.glide`) and the board above the command, the rule sends the left
    foot onto the deck: standing there as the glide's cycles say earns more per step than
    pushing on regardless, riding on one foot or standing still (4 cycles)."""
    config = task_config.disable_randomness(tasks.default_config("skate"))
    config.glide.enabled = True
    config.reward.scales.glide_foot_surface = 1.0
    scorer = scripted.Scorer(tasks.make("skate", config))
    scores = {m: scorer(m, 0.0 if m == "stand" else 0.9, 0.8, seconds=7.0)["reward"]
              for m in ("glide", "push", "lift", "stand")}
    glide = scores.pop("glide")
    assert glide > 1.1 * max(scores.values()), (glide, scores)
    # below the command the rule never glides: the glide is the push
    assert scorer("glide", 0.6, 0.8)["reward"] == pytest.approx(
        scorer("push", 0.6, 0.8)["reward"])
