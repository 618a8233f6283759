"""C MuJoCo cost per simulated second, skate scene now vs the frozen pre-issue-13 model, one
thread, 16 worlds × 1 s, holding the home pose and under an exploring policy (±0.3 rad of
noise on every servo target each 20 ms, seed 0); 8 interleaved rounds, fastest of each:
`python bench/physics_per_sim_second.py`."""

import pathlib
import time

import mujoco
import numpy as np
from mujoco import rollout

import skaterl  # noqa: F401
from skaterl.models import scene

BEFORE = pathlib.Path(__file__).parent / "models/skate_before_issue13.xml"
WORLDS, SECONDS, ROUNDS = 16, 1.0, 8


def seconds_per_simulated_second(model, explore: bool) -> float:
    n_substeps, steps = round(0.02 / model.opt.timestep), round(SECONDS / 0.02)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    mujoco.mj_forward(model, data)
    kind = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, kind))
    mujoco.mj_getState(model, data, state, kind)
    noise = np.random.default_rng(0).uniform(-0.3, 0.3, (WORLDS, steps, model.nu)) * explore
    ctrl = np.repeat(model.key("home").ctrl + noise, n_substeps, axis=1)
    start = time.perf_counter()
    rollout.rollout(model, [mujoco.MjData(model)], np.tile(state, (WORLDS, 1)), ctrl)
    return (time.perf_counter() - start) / (WORLDS * SECONDS)


if __name__ == "__main__":
    models = {"before": mujoco.MjModel.from_xml_path(str(BEFORE)),
              "now": scene.load("skate", visuals=False).model}
    best = {(k, e): np.inf for k in models for e in (False, True)}
    for _ in range(ROUNDS):
        for (k, e) in best:
            best[k, e] = min(best[k, e], seconds_per_simulated_second(models[k], e))
    for e, name in ((False, "hold"), (True, "explore ±0.3 rad")):
        before, now = best["before", e], best["now", e]
        print(f"{name:18s} before {before * 1e3:6.2f} ms  now {now * 1e3:6.2f} ms per simulated "
              f"second  before / now = {before / now:.2f}")
