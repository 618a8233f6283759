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
