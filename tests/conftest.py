"""Shared fixtures: scenes and one smoke training run, built once per session. Rendering picks
its OpenGL backend itself when a test first renders (skaterl.view.render.gl_backend)."""

import fcntl
import json
import math
import os
from pathlib import Path

# The tests compile far more than they run (MJX's step alone is over a third of the suite): XLA's
# backend optimisation level 0 compiles the skate scene's MJX step a third faster here (94 → 63 s)
# and runs the tests' small batches a little slower; results agree with the default level to
# float32 rounding. Set before JAX starts; XLA_FLAGS that already choose a level win.
if "xla_backend_optimization_level" not in os.environ.get("XLA_FLAGS", ""):
    os.environ["XLA_FLAGS"] = (os.environ.get("XLA_FLAGS", "")
                               + " --xla_backend_optimization_level=0").strip()

import mujoco
import numpy as np
import pytest

from skaterl.models import scene


def quat_roll(q) -> float:
    return math.atan2(2 * (q[0] * q[1] + q[2] * q[3]), 1 - 2 * (q[1] ** 2 + q[2] ** 2))


def quat_yaw(q) -> float:
    return math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))


def step_for(model: mujoco.MjModel, data: mujoco.MjData, seconds: float, before_step=None):
    for i in range(int(round(seconds / model.opt.timestep))):
        if before_step is not None:
            before_step(i)
        mujoco.mj_step(model, data)


@pytest.fixture(scope="session")
def skate_scene():
    return scene.load("skate")


@pytest.fixture(scope="session")
def board_scene():
    return scene.load("board")


@pytest.fixture
def rng():
    return np.random.default_rng(0)


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory, worker_id):
    """One `smoke`-preset skate run (4 iterations, evaluations at 2 and 4), shared by tests and,
    under pytest-xdist, by its workers: the first to ask trains it (about a minute) while the
    others wait on a lock, then read it from the folder they share."""
    from skaterl import train
    from skaterl.train.run import RunResult
    shared = tmp_path_factory.getbasetemp()
    if worker_id != "master":
        shared = shared.parent                  # the session's folder above the workers' own
    done = shared / "smoke-run.json"
    with open(shared / "smoke-run.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not done.is_file():
            config = train.make_config("skate", "smoke")
            config.run.runs_dir = str(shared / "smoke-runs")
            config.run.name = "smoke"
            result = train.train(config, progress=False)
            done.write_text(json.dumps({"run_dir": str(result.run_dir),
                                        "iteration": result.iteration,
                                        "finished": result.finished}))
    saved = json.loads(done.read_text())
    return RunResult(Path(saved["run_dir"]), saved["iteration"], saved["finished"])
