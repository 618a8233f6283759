"""Physics throughput of every available backend against the raw `mujoco.rollout` ceiling.

For each batch size: the ceiling (C MuJoCo through `mujoco.rollout`, no JAX, same threads,
same model, controls held for `n_substeps` like a control step), then each backend's
jitted, vmapped control step run inside `lax.scan` (as PPO's unroll runs it), both with the
solver started cold at each control step, fastest of 3 timed runs. Reported:
physics steps/s, control steps/s, the first-call compile time of one control step, and the
ratios cpu/mjx and cpu/ceiling, all from the same run. A control step is 20 ms of simulated
time on every model (`n_substeps` = 0.02 s / the model's timestep), so control steps/s compare
models with different timesteps. With `baseline` (an MJCF file, e.g. the frozen
`bench/models/skate_before_issue13.xml`), each batch size also times that model, row by row
beside the scene, and reports scene / baseline control steps/s for each backend.
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import platform
import time

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
from mujoco import rollout

from skaterl import sim
from skaterl.models import scene


REPEATS = 3     # each row reports the fastest of 3 timed runs
MIN_PHYSICS_STEPS = 25_000   # per timed run: small batches step longer, so no run lasts ~10 ms
CTRL_DT = 0.02               # s, the tasks' control step
BASELINE = "baseline"
BASELINE_ROUNDS = 3


@dataclasses.dataclass
class Row:
    backend: str
    batch: int
    physics_steps_per_s: float
    control_steps_per_s: float
    compile_s: float | None
    model: str = "scene"         # "scene" (the model benched) or "baseline"


def control_substeps(model: mujoco.MjModel) -> int:
    """Physics steps per 20 ms control step of `model` (the nearest whole number, at least 1:
    7 for Brax's humanoid at 3 ms)."""
    return max(1, round(CTRL_DT / model.opt.timestep))


def _start(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, ctrl) the rows start from: the `home` keyframe, else qpos0 with zero controls."""
    try:
        key = model.key("home")
    except KeyError:
        return model.qpos0.copy(), np.zeros(model.nu)
    return np.asarray(key.qpos).copy(), np.asarray(key.ctrl).copy()


def load_xml(path, option: str = "--xml") -> mujoco.MjModel:
    """Any MJCF file, to bench another model (e.g. Brax's humanoid) with the same rows;
    errors name the `option` it came from."""
    path = pathlib.Path(path)
    if not path.is_file():
        raise ValueError(f"{option} {str(path)!r}: no such file")
    try:
        return mujoco.MjModel.from_xml_path(str(path))
    except ValueError as err:
        raise ValueError(f"{option} {str(path)!r} is not a loadable MJCF model: {err}") from None


def _home_state(model: mujoco.MjModel) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    data.qpos[:], data.ctrl[:] = _start(model)
    mujoco.mj_forward(model, data)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    state = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, state, spec)
    return state, data.ctrl.copy()


def ceiling(model, batch, n_substeps, control_steps, nthread) -> Row:
    state, ctrl = _home_state(model)
    states = np.tile(state, (batch, 1))
    controls = np.tile(ctrl, (batch, n_substeps, 1))
    datas = [mujoco.MjData(model) for _ in range(nthread)]
    warmstart = np.zeros((batch, model.nv))
    with rollout.Rollout(nthread=nthread) as pool:
        pool.rollout(model, datas, states, controls)          # warm up the thread pool
        elapsed = np.inf
        for _ in range(REPEATS):
            start = time.perf_counter()
            for _ in range(control_steps):
                out, _ = pool.rollout(model, datas, states, controls,
                                      initial_warmstart=warmstart)
                states = np.ascontiguousarray(out[:, -1])
            elapsed = min(elapsed, time.perf_counter() - start)
    return Row("ceiling", batch, batch * n_substeps * control_steps / elapsed,
               batch * control_steps / elapsed, None)


def backend_row(name, model, batch, n_substeps, control_steps, nthread) -> Row:
    options = {"nthread": nthread} if name == "cpu" else sim.batch_options(name, batch)
    backend = sim.make_backend(name, model, n_substeps, **options)
    qpos0, ctrl0 = _start(model)
    qpos = jnp.tile(jnp.asarray(qpos0), (batch, 1))
    ctrl = jnp.tile(jnp.asarray(ctrl0), (batch, 1))
    state = jax.jit(jax.vmap(backend.init))(qpos, jnp.zeros((batch, model.nv)), ctrl)

    def unroll(s, length):
        step = jax.vmap(backend.step)
        return jax.lax.scan(lambda c, _: (step(c, ctrl), None), s, None, length=length)[0]

    one_step = jax.jit(jax.vmap(backend.step))
    start = time.perf_counter()
    compiled = one_step.lower(state, ctrl).compile()
    compile_s = time.perf_counter() - start
    jax.block_until_ready(compiled(state, ctrl))
    run = jax.jit(unroll, static_argnums=1)
    state = jax.block_until_ready(run(state, control_steps))   # compile and warm up
    elapsed = np.inf
    for _ in range(REPEATS):
        start = time.perf_counter()
        state = jax.block_until_ready(run(state, control_steps))
        elapsed = min(elapsed, time.perf_counter() - start)
    if bool(jnp.any(state.diverged)):
        raise RuntimeError(f"backend {name} diverged during the benchmark")
    return Row(name, batch, batch * n_substeps * control_steps / elapsed,
               batch * control_steps / elapsed, compile_s)


def run(scene_name="skate", backends=None, batch_sizes=(64, 256, 1024), n_substeps=None,
        control_steps=10, nthread=None, out=None, log=print, xml=None,
        min_physics_steps=MIN_PHYSICS_STEPS, baseline=None) -> dict:
    """The table for `scene_name` (the model the tasks step), or for the MJCF file `xml`;
    `n_substeps` defaults to a 20 ms control step; `baseline` adds that MJCF file's rows."""
    backends = tuple(backends or sim.available_backends())
    for name in backends:
        if name not in sim.BACKENDS:
            raise ValueError(f"unknown backend {name!r}; choose from {', '.join(sim.BACKENDS)}")
    nthread = nthread or os.cpu_count() or 1
    if xml is not None:
        model, scene_name = load_xml(xml), str(xml)
    else:
        model = scene.load(scene_name, visuals=False).model     # the model the tasks step
    models = {"scene": model}
    if baseline is not None:
        models[BASELINE] = load_xml(baseline, "--baseline")
    substeps = {k: n_substeps or control_substeps(m) for k, m in models.items()}
    rows = []
    # With a baseline, the two models' rows alternate for `BASELINE_ROUNDS` rounds and each
    # keeps its best: load from other processes then hits both alike.
    rounds = 1 if baseline is None else BASELINE_ROUNDS
    for batch in batch_sizes:
        # Both models time the same simulated seconds: the baseline's steps follow the scene's.
        steps = timed_control_steps(batch, substeps["scene"], control_steps, min_physics_steps)
        for name in ("ceiling", *backends):
            best = {}
            for _ in range(rounds):
                for which, m in models.items():
                    if name == "ceiling":
                        row = ceiling(m, batch, substeps[which], steps, nthread)
                    else:
                        row = backend_row(name, m, batch, substeps[which], steps, nthread)
                    kept = best.get(which)
                    if kept is None or row.control_steps_per_s > kept.control_steps_per_s:
                        best[which] = dataclasses.replace(row, model=which)
            for row in best.values():
                rows.append(row)
                log(_format_row(row))
    result = {
        "scene": scene_name, "n_substeps": substeps["scene"],
        "baseline": None if baseline is None else str(baseline),
        "baseline_n_substeps": substeps.get(BASELINE),
        "control_steps": {b: timed_control_steps(b, substeps["scene"], control_steps,
                                                 min_physics_steps) for b in batch_sizes},
        "nthread": nthread, "machine": _machine(),
        "rows": [dataclasses.asdict(r) for r in rows], "ratios": _ratios(rows),
    }
    if out is not None:
        path = pathlib.Path(out)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(json.dumps(result, indent=2))
    return result


def timed_control_steps(batch: int, n_substeps: int, control_steps: int,
                        min_physics_steps: int = MIN_PHYSICS_STEPS) -> int:
    """Control steps per timed run at `batch`: at least `control_steps`, and enough for
    `min_physics_steps` physics steps (every row of one batch size times the same work)."""
    return max(control_steps, -(-min_physics_steps // (batch * n_substeps)))


def _ratios(rows):
    by = {(r.backend, r.batch): r.physics_steps_per_s for r in rows if r.model == "scene"}
    control = {(r.model, r.backend, r.batch): r.control_steps_per_s for r in rows}
    ratios = []
    for batch in sorted({r.batch for r in rows}):
        entry = {"batch": batch}
        if ("cpu", batch) in by:
            entry["cpu_over_ceiling"] = by[("cpu", batch)] / by[("ceiling", batch)]
            for other in ("mjx", "warp"):
                if (other, batch) in by:
                    entry[f"cpu_over_{other}"] = by[("cpu", batch)] / by[(other, batch)]
        for (which, backend, b), value in control.items():
            if which == BASELINE and b == batch:
                entry[f"{backend}_over_baseline"] = control[("scene", backend, b)] / value
        ratios.append(entry)
    return ratios


def _machine():
    return {"cpu_count": os.cpu_count(), "platform": platform.platform(),
            "jax_devices": [str(d) for d in jax.devices()], "mujoco": mujoco.__version__,
            "jax": jax.__version__}


def _format_row(r: Row) -> str:
    compile_s = "" if r.compile_s is None else f"{r.compile_s:8.1f}"
    return (f"{r.model:>8} {r.backend:>8} {r.batch:>6} {r.physics_steps_per_s:>14,.0f} "
            f"{r.control_steps_per_s:>14,.0f} {compile_s:>9}")


HEADER = (f"{'model':>8} {'backend':>8} {'batch':>6} {'physics/s':>14} {'control/s':>14} "
          f"{'compile s':>9}")


def format_table(result: dict) -> str:
    lines = [HEADER]
    lines += [_format_row(Row(**r)) for r in result["rows"]]
    lines.append("")
    for entry in result["ratios"]:
        parts = [f"batch {entry['batch']}:"]
        parts += [f"{k} = {v:.2f}" for k, v in entry.items() if k != "batch"]
        lines.append("  ".join(parts))
    return "\n".join(lines)
