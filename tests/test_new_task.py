"""A task is one `Task` subclass plus `tasks.register`: a third task declared here, and nowhere
else, trains, evaluates, exports and runs in deploy-sim."""

import json

import numpy as np
import pytest

from skaterl import tasks, train
from skaterl.deploy import export, policy, sim2sim
from skaterl.eval import evaluate
from skaterl.tasks import gait
from skaterl.tasks.skate import Skate


class StandOnBoard(Skate):
    """Stand still on the board: both feet in stance all cycle, no speed command, the deck
    held still and the torso upright."""

    name = "stand_on_board"
    key_metrics = ("right_foot_on_deck", "deck_speed_error")
    table_columns = ("survival_rate", "mean_episode_s", "right_foot_on_deck", "mean_deck_speed_mps")

    @classmethod
    def default_config(cls):
        config = super().default_config()
        config.command.lin_vel_x = (0.0, 0.0)
        return config

    @classmethod
    def gait_schedule(cls, config):
        return gait.GaitSchedule(period=1.0, swing={}, relax=config.gait.relax)

    @classmethod
    def reward_terms(cls):
        terms = super().reward_terms()
        return {name: terms[name] for name in ("deck_linvel_tracking", "torso_tilt",
                                                "base_height", "right_foot_slip_on_deck",
                                                "early_termination")}


@pytest.fixture(scope="module")
def stand_task():
    tasks.register(StandOnBoard)
    return StandOnBoard


def test_a_registered_task_trains_evaluates_exports_and_runs_in_deploy_sim(stand_task, tmp_path):
    assert "stand_on_board" in tasks.names()
    config = train.make_config("stand_on_board", "smoke")
    assert sorted(config.env.reward.scales) == sorted(StandOnBoard.reward_terms())
    config.ppo.num_timesteps = 80               # one iteration of the smoke preset
    config.run.update(runs_dir=str(tmp_path / "runs"), name="stand", eval_every=1)
    result = train.train(config, progress=False)
    lines = [json.loads(x) for x in (result.run_dir / "metrics.jsonl").read_text().splitlines()]
    assert any("eval/right_foot_on_deck" in line for line in lines)
    assert all("train/reward/pose_bias" not in line for line in lines)   # not in its table

    pol = policy.load(result.run_dir)
    assert pol.meta["task"] == "stand_on_board" and pol.meta["gait_period"] == 1.0
    row = evaluate.evaluate(pol, speeds=(0.0,), episodes=2, seconds=0.4)["rows"]["0.00"]
    assert set(StandOnBoard.table_columns) <= set(row) and 0.0 <= row["survival_rate"] <= 1.0

    onnx = export.export(pol, tmp_path / "policy.onnx")
    sim = sim2sim.deploy_sim(onnx, speeds=(0.0,), seconds=0.4, sim_dt=0.005)
    assert sim["task"] == "stand_on_board"
    assert set(StandOnBoard.table_columns) <= set(sim["rows"]["0.00"])
    runner = sim2sim.Runner(sim2sim.load_any(onnx), sim_dt=0.005, command=(0.0, 0.0, 0.0))
    record = runner.step()
    assert record["left_swing"] == -1.0 and np.isfinite(record["deck_speed"])   # never swings


def test_a_task_name_is_registered_once_and_named_in_errors(stand_task):
    with pytest.raises(ValueError, match="taken by a built-in task"):
        tasks.register(type("Clash", (Skate,), {"name": "skate"}))
    with pytest.raises(ValueError, match="unknown task 'glide'.*stand_on_board"):
        tasks.task_class("glide")
