import numpy as np
import pytest

from skaterl import cli, demo
from skaterl.models import scene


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
    import mujoco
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
