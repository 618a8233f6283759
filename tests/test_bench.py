"""The benchmarks run and report consistent tables (their numbers are not asserted: timings
belong in the benchmarks, not in tests)."""

import json
import pathlib

import pytest

from skaterl import cli
from skaterl.perf import backends, training

BRAX_HUMANOID = pathlib.Path(__import__("brax").__file__).parent / "envs/assets/humanoid.xml"


def test_backends_bench_writes_rows_and_ratios_for_the_skate_scene(tmp_path):
    out = tmp_path / "results.json"
    result = backends.run(backends=("cpu",), batch_sizes=(4,), control_steps=2,
                          min_physics_steps=0, out=out, log=lambda *_: None)
    assert json.loads(out.read_text()) == json.loads(json.dumps(result))
    assert [(r["backend"], r["batch"]) for r in result["rows"]] == [("ceiling", 4), ("cpu", 4)]
    assert result["ratios"][0]["cpu_over_ceiling"] > 0
    assert "cpu_over_mjx" not in result["ratios"][0]


def test_backends_bench_times_a_baseline_model_beside_the_scene_per_20_ms_control_step():
    """The frozen pre-issue-13 model (4 ms steps: 5 per control step) beside today's (5 ms: 4)."""
    before = pathlib.Path(__file__).parents[1] / "bench/models/skate_before_issue13.xml"
    result = backends.run(backends=("cpu",), batch_sizes=(4,), control_steps=2,
                          min_physics_steps=0, baseline=before, log=lambda *_: None)
    assert [(r["model"], r["backend"]) for r in result["rows"]] == [
        ("scene", "ceiling"), ("baseline", "ceiling"), ("scene", "cpu"), ("baseline", "cpu")]
    assert (result["n_substeps"], result["baseline_n_substeps"]) == (4, 5)
    rows = {(r["model"], r["backend"]): r for r in result["rows"]}
    base = rows[("baseline", "cpu")]
    ratio = result["ratios"][0]["cpu_over_baseline"]
    assert ratio == pytest.approx(rows[("scene", "cpu")]["control_steps_per_s"]
                                  / base["control_steps_per_s"])
    assert "baseline: cpu_over_baseline" not in backends.format_table(result)
    assert f"cpu_over_baseline = {ratio:.2f}" in backends.format_table(result)


def test_backends_bench_takes_any_mjcf_file(tmp_path):
    result = backends.run(backends=("cpu",), batch_sizes=(4,), control_steps=2,
                          min_physics_steps=0, xml=BRAX_HUMANOID, log=lambda *_: None)
    assert result["scene"] == str(BRAX_HUMANOID)
    assert len(result["rows"]) == 2


def test_backends_bench_refuses_a_missing_or_broken_file(tmp_path, capsys):
    assert cli.main(["bench", "--xml", str(tmp_path / "none.xml")]) == 2
    assert "no such file" in capsys.readouterr().err
    broken = tmp_path / "broken.xml"
    broken.write_text("<mujoco><worldbody><geom type='sphere'/></worldbody")
    assert cli.main(["bench", "--xml", str(broken)]) == 2
    assert "is not a loadable MJCF model" in capsys.readouterr().err


def test_train_bench_splits_an_iteration_into_physics_and_the_rest(tmp_path):
    result = training.run("skate", "smoke", iterations=1, out=tmp_path / "t.json",
                          log=lambda *_: None)
    shares = result["time_shares"]
    rates = result["env_steps_per_s"]
    assert set(rates) == {"physics", "task", "collect", "ppo"}
    assert all(rate > 0 for rate in rates.values())
    # The rates are timed separately, so how they compare is the bench's finding, not a fact to
    # assert: on a busy machine one iteration can time faster than the collection alone. What
    # holds by construction: the shares split one PPO iteration's time, and the physics inside
    # PPO is part of that iteration.
    assert "physics: the policy's states cost more" in shares
    assert sum(shares.values()) == pytest.approx(1.0)
    assert result["physics_inside_ppo_steps_per_s"] > rates["ppo"]
    assert 0 < result["ppo_over_physics_inside_ppo"] < 1


def test_small_batches_are_timed_over_enough_physics_steps():
    assert backends.timed_control_steps(64, 5, 10) == 79         # 25,280 physics steps
    assert backends.timed_control_steps(1024, 5, 10) == 10       # 51,200 already
    assert backends.timed_control_steps(4, 5, 2, min_physics_steps=0) == 2


def test_the_edges_bench_rides_each_training_range_at_its_bounds_and_a_little_past():
    """`bench/edges.py` reads the ranges from the policy's config: both bounds, then a share of
    the width beyond each (rounded to 0.1), a grip below its range with the ground at its low
    bound, a range not randomised left out, and the shoves at 0.3, 0.5 and training's top."""
    import sys
    sys.path.insert(0, str(pathlib.Path(__file__).parents[1] / "bench"))
    import edges

    from skaterl import tasks
    config = tasks.default_config("skate").to_dict()
    dr = config["domain_randomization"]
    dr["friction"].update(ground=(0.5, 1.2), grip_tape=(1.0, 2.0), wheel_rolling_scale=(0.8, 1.6))
    dr["board_mass"].update(enabled=True, scale=(0.8, 1.2))
    dr["truck_stiffness"]["enabled"] = False
    config["shoves"].update(enabled=True, speed=(0.1, 0.7))
    rows = edges.edge_conditions(config, (0.15, 0.25))
    assert rows[:4] == [{"friction": 0.5}, {"friction": 1.2}, {"friction": 0.4},
                        {"friction": 1.4}]
    assert {"grip": 0.9, "friction": 0.5} in rows and {"grip": 1.0} in rows
    assert {"board_mass": 0.7} in rows and {"board_mass": 1.3} in rows
    assert not any("truck_stiffness" in r for r in rows)
    assert rows[-3:] == [{"shove": 0.3}, {"shove": 0.5}, {"shove": 0.7}]
    assert edges.label({"grip": 0.9, "friction": 0.5}) == "--grip 0.9 --friction 0.5"
    assert [r for r in edges.edge_conditions(config, (0.15, 0.25), ["rolling"])] == [
        {"rolling": 0.8}, {"rolling": 1.6}, {"rolling": 0.7}, {"rolling": 1.8}]
