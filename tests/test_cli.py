import os
import subprocess
import sys

import mujoco
import numpy as np
import pytest

from skaterl import cli
from skaterl.models import scene
from skaterl.view import demo


def test_demo_stands_on_the_board_and_reports_it(tmp_path, capsys):
    assert cli.main(["demo", "--seconds", "2", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "stood without falling" in out and "right foot on deck 100%" in out


def test_stand_report_measures_the_weight_on_both_feet():
    report = demo.stand_on_board(2.0)
    total = report.mean_left_foot_force_n + report.mean_right_foot_force_n
    assert total == pytest.approx(demo.robot_weight(), rel=0.03)
    assert report.right_foot_on_deck_fraction > 0.99 and report.stood


def test_export_mjcf_writes_files_that_mujoco_loads(tmp_path):
    assert cli.main(["export-mjcf", "--out", str(tmp_path)]) == 0
    files = sorted(p.name for p in tmp_path.glob("*.xml"))
    assert files == ["board.xml", "skate_full.xml", "skate_legs.xml", "stand_full.xml",
                     "stand_legs.xml"]
    model = mujoco.MjModel.from_xml_path(str(tmp_path / "skate_legs.xml"))
    built = scene.load("skate").model
    assert model.nu == 12 and model.nkey == 1 and model.nq == built.nq
    np.testing.assert_allclose(model.body_mass, built.body_mass)
    np.testing.assert_allclose(model.body_inertia, built.body_inertia, rtol=1e-5)


def test_bad_arguments_are_clear_errors(capsys):
    assert cli.main(["render-scene", "--camera", "drone"]) == 2
    assert "unknown camera 'drone'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["render-scene", "--scene", "halfpipe"])
    assert "invalid choice: 'halfpipe'" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cli.main(["bench", "--backends", "gpu"])


def _without_gl(backend="glfw"):
    """An environment where MuJoCo cannot render: MUJOCO_GL names a backend that cannot load
    (glfw without a display)."""
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    return {**env, "MUJOCO_GL": backend}


def _skaterl(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "skaterl.cli", *args], env=env, cwd=cwd,
                          capture_output=True, text=True, timeout=600, check=False)


def test_without_gl_help_and_other_commands_work_and_play_says_what_to_install(tmp_path):
    env = _without_gl()
    for args in (["--help"], ["train", "--help"]):
        done = _skaterl(*args, env=env)
        assert done.returncode == 0 and "usage: skaterl" in done.stdout, done.stderr
    done = _skaterl("export-mjcf", "--out", str(tmp_path / "mjcf"), env=env)
    assert done.returncode == 0 and (tmp_path / "mjcf" / "skate_legs.xml").is_file(), done.stderr
    done = _skaterl("play", "--seconds", "1", "--out", str(tmp_path / "play"), env=env)
    lines = done.stderr.strip().splitlines()
    assert done.returncode == 2 and len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr and "apt-get install" in lines[0]
    assert "MUJOCO_GL=glfw" in lines[0] and not (tmp_path / "play").exists()


def test_help_imports_neither_mujoco_nor_jax_nor_brax():
    code = ("import sys; from skaterl import cli; cli.build_parser().format_help(); "
            "print(sorted({'mujoco', 'jax', 'brax', 'numpy'} & set(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=False)
    assert done.stdout.strip() == "[]", done.stderr


def test_the_parsers_names_are_the_librarys():
    from skaterl import sim, train
    from skaterl.eval import course
    assert cli.SCENES == scene.SCENES and cli.BACKENDS == sim.BACKENDS
    assert cli.PRESETS == train.PRESETS and cli.COURSES == course.COURSES


@pytest.mark.parametrize("args, says", [
    (["eval", "--episodes", "0"], "argument --episodes: 0 is not allowed: must be ≥ 1"),
    (["play", "--seconds", "-1"], "argument --seconds: -1 is not allowed: must be > 0 s"),
    (["play", "--speed", "nan"], "argument --speed: nan is not allowed: must be a finite"),
    (["eval", "--friction", "0"], "argument --friction: 0 is not allowed: must be > 0"),
    (["deploy-sim", "p.onnx", "--sim-dt", "abc"], "argument --sim-dt: 'abc' is not a number"),
    (["bench", "--batch", "64", "0"], "argument --batch: 0 is not allowed: must be ≥ 1"),
    (["render-scene", "--width", "-5"], "argument --width: -5 is not allowed: must be ≥ 1"),
])
def test_a_bad_number_is_one_line_naming_the_value_and_what_is_allowed(args, says, capsys):
    with pytest.raises(SystemExit) as exit_:
        cli.main(args)
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2 and len(err.splitlines()) == 1 and says in err, err


def test_commands_name_the_path_and_the_speed_range_they_were_given(tmp_path, capsys):
    assert cli.main(["deploy-sim", "/etc/passwd"]) == 2
    assert "/etc/passwd is not a policy" in capsys.readouterr().err
    assert cli.main(["eval", "--speeds", "0.5", "1.5", "--episodes", "1"]) == 2
    err = capsys.readouterr().err
    assert "speed 1.5 m/s is outside the skate policy's command range: 0.15…1.05 m/s" in err
    assert cli.main(["train", "--num-processes", "2", "--process-id", "2"]) == 2
    err = capsys.readouterr().err
    assert "--process-id: 2 is not allowed: must be < --num-processes (2)" in err


def test_play_never_overwrites_an_earlier_output(tmp_path):
    from skaterl.view import play
    assert play.free_stem(tmp_path, "skate_0.8mps") == "skate_0.8mps"
    (tmp_path / "skate_0.8mps.mp4").write_bytes(b"earlier")
    (tmp_path / "skate_0.8mps-2_strip.png").write_bytes(b"earlier")
    assert play.free_stem(tmp_path, "skate_0.8mps") == "skate_0.8mps-3"


def test_follow_camera_looks_from_behind_left_of_the_heading_and_turns_with_it(skate_scene):
    from skaterl.view import render
    data = scene.home_data(skate_scene)
    base = skate_scene.model.body("base_link").id
    camera = render.follow_camera(skate_scene.model)
    for yaw_deg in (0.0, 70.0):
        half = np.radians(yaw_deg) / 2
        data.qpos[3:7] = (np.cos(half), 0, 0, np.sin(half))
        mujoco.mj_forward(skate_scene.model, data)
        for _ in range(60):
            render.aim(camera, data)
        az, el = np.radians(camera.azimuth), np.radians(camera.elevation)
        forward = np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])
        offset = -camera.distance * forward            # camera position − look-at point
        heading = data.xmat[base].reshape(3, 3)
        back, left = -offset @ heading[:, 0], offset @ heading[:, 1]
        assert back > 1.0 and left > 1.0 and offset[2] > 0.3   # behind, to the left, above
        np.testing.assert_allclose(camera.lookat[:2], data.xpos[base][:2])


def test_training_rate_leaves_out_compiling_and_evaluation():
    from skaterl.train.progress import _Pace, _progress_line
    pace = _Pace(steps_per_iteration=1000)
    pace.iteration_took(30.0)                      # compiling
    assert pace.rate() is None and pace.eta(9, 1) is None
    m = {"train/episode_reward": 1.0, "train/episode_length": 10.0}
    line = _progress_line(1, 10, 1000, 10000, pace.rate(), pace.eta(9, 1), m, ())
    assert "compiling" in line and "ETA –" in line and "0 steps/s" not in line
    pace.evaluation_took(20.0)                     # the first evaluation compiles too
    pace.iteration_took(2.0)
    pace.evaluation_took(1.0)
    pace.iteration_took(2.0)
    assert pace.rate() == pytest.approx(500.0)     # 2 × 1000 steps in 4 s of training
    assert pace.eta(7, 2) == pytest.approx(7 * 2.0 + 2 * 1.0)
