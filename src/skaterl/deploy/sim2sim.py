"""Sim-to-sim: a policy in plain MuJoCo (C bindings + numpy + onnxruntime, no JAX), stepped
the way a robot loop runs it: a fine physics step (default 1 kHz) under a 50 Hz controller
that reads sensors, builds the observation, runs the policy and holds the servo targets.

Readings, observation, gait clock, command steering, termination and per-step metrics are the
task declaration's own `xp` functions (`skaterl.tasks.task.Task`), called here with numpy as
the JAX task calls them with jax.numpy; `tests/test_deploy.py` compares both over an episode.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import mujoco
import numpy as np

from skaterl import EVAL_SPEEDS, tasks
from skaterl.models import scene as scenes
from skaterl.specs import reemc
from skaterl.tasks import config as task_config
from skaterl.tasks import gait
from skaterl.tasks.task import SensorIndex, servo_targets


class OnnxPolicy:
    """An exported policy.onnx with its policy.json, run by onnxruntime."""

    def __init__(self, path: Path):
        import json

        import onnxruntime
        path = Path(path)
        try:
            self.session = onnxruntime.InferenceSession(str(path),
                                                        providers=["CPUExecutionProvider"])
        except Exception as e:   # onnxruntime raises its own exception types
            raise ValueError(f"{path} is not a loadable ONNX model: {e}") from None
        sidecar = path.with_suffix(".json")
        if not sidecar.is_file():
            raise ValueError(f"{path} has no sidecar {sidecar.name} (observation layout, "
                             "joint order, action scaling)")
        self.meta = json.loads(sidecar.read_text())
        self._input = self.session.get_inputs()[0].name

    @property
    def action_size(self) -> int:
        return int(self.meta["action_size"])

    def act(self, obs, xp=np):
        out = self.session.run(None, {self._input: np.asarray(obs, np.float32)[None]})[0]
        return out[0]


def load_any(source):
    """A policy.onnx (run with onnxruntime) or anything `skaterl.deploy.policy.load` takes."""
    if source is not None and str(source).endswith(".onnx"):
        return OnnxPolicy(Path(source))
    from skaterl.deploy import policy
    return policy.load(source)


@dataclasses.dataclass
class Runner:
    """One world in plain MuJoCo driven by `policy` at the policy's control rate."""

    policy: object
    sim_dt: float = 0.001
    command: tuple[float, float, float] = (0.5, 0.0, 0.0)
    phase: float = 0.0
    episode: dict | None = None     # the task's episode state to start from (e.g. skate's
                                    # heading_target); None: the task's nominal start
    seed: int | None = None         # None: the home pose; else joint noise and a start phase
                                    # (`Task.rest_start_phases`)

    def __post_init__(self):
        meta = self.policy.meta
        self.meta = meta
        # completed with the keys the policy predates, as `skaterl eval` does
        self.config = task_config.with_defaults(meta["env_config"],
                                                tasks.default_config(meta["task"]))
        n = round(meta["ctrl_dt"] / self.sim_dt)
        if n < 1 or abs(n * self.sim_dt - meta["ctrl_dt"]) > 1e-9:
            raise ValueError(f"sim_dt = {self.sim_dt} s must divide the control step "
                             f"{meta['ctrl_dt']} s")
        self.n_substeps = n
        task = tasks.task_class(meta["task"])
        # a policy file edited by hand is refused as a run's config would be (`LeggedTask`)
        task_config.validate(self.config, tuple(task.reward_terms()))
        self.model = copy.deepcopy(scenes.load(task.scene).model)
        self.model.opt.timestep = self.sim_dt
        task_config.set_servo_force_limits(self.model, self.config)
        task_config.set_solver_options(self.model, self.config)
        task.configure_model(self.model, self.config)
        self.data = mujoco.MjData(self.model)
        m = self.model
        self.index = SensorIndex.of(m)
        self._ctrl = np.array([m.actuator(name.removesuffix("_joint")).id
                               for name in meta["joint_names"]])
        weight = float(m.body_subtreemass[m.body(reemc.BASE_LINK.name).id] * -m.opt.gravity[2])
        self.task = task(self.config, np.asarray(meta["default_pose"]),
                         np.asarray(meta["joint_low"]), np.asarray(meta["joint_high"]), weight)
        self.task.validate()
        self.default_pose = self.task.default_pose
        self.action_scales = np.asarray(meta["action_scale"], np.float64)  # 12, or 1 (old files)
        self.reset()

    @property
    def time_phase(self) -> float:
        return float(self.info["phase"])

    def readings(self):
        d = self.data
        return self.task.read(self.index, d.qpos, d.qvel, d.sensordata, np)

    def reset(self):
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        phase = self.phase
        if self.seed is not None:
            rng = np.random.default_rng(self.seed)
            noise = self.config.reset.joint_noise
            self.data.qpos[self.index.qpos] += rng.uniform(-noise, noise, len(self.index.qpos))
            phase = float(rng.uniform(*self.task.rest_start_phases(self.config)))
        mujoco.mj_forward(self.model, self.data)
        self.info = {**self.task.episode_state(np), **(self.episode or {}),
                     "command": np.array(self.command, float), "phase": np.float64(phase),
                     "last_action": np.zeros(self.meta["action_size"]),
                     "task_steps": 0}
        self.obs = self._observe(self.readings())

    def _observe(self, readings) -> np.ndarray:
        return np.asarray(self.task.observe(readings, self.info, None, np), np.float32)

    def observation(self) -> np.ndarray:
        """What the policy sees next."""
        return self.obs

    # -- one control step ---------------------------------------------------------------
    def step(self) -> dict:
        action = np.clip(np.asarray(self.policy.act(self.obs), np.float64), -1.0, 1.0)
        targets = servo_targets(self.default_pose, self.task.action_offset(self.info, np),
                                self.action_scales, action, self.task.joint_low,
                                self.task.joint_high)
        self.data.ctrl[self._ctrl] = targets
        for _ in range(self.n_substeps):
            mujoco.mj_step(self.model, self.data)
        return self.update(action)

    def update(self, action) -> dict:
        """The task's clock, command, termination and metrics after a control step that ended
        in the current `data` (as `LeggedTask.score`), and the next observation."""
        task, info = self.task, dict(self.info)
        r = self.readings()
        info["phase"] = gait.advance(info["phase"], task.dt, task.schedule.period, np)
        info["command"] = task.steer(r, info, np)
        swing = task.swing(info, np)
        in_contact = r.foot_force > self.config.contact_force
        ended, updates = task.task_termination(r, info, np)
        info.update(updates)
        info.update(task.track(r, info, np), last_action=action, task_steps=info["task_steps"] + 1)
        fell = bool(task.fell(r, np) | ended) or not np.all(np.isfinite(self.data.qpos))
        metrics = task.step_metrics(r, {**info, "previous_action": self.info["last_action"]},
                                    in_contact, swing, np)
        record = {k: float(v) for k, v in metrics.items()}
        record.update(base_z=float(self.data.qpos[2]), joint_torques=np.array(r.actuator_force),
                      done=float(fell))
        self.info = info
        self.obs = self._observe(r)
        return record

    def run(self, seconds: float, on_step=None) -> dict[str, np.ndarray]:
        """Steps until `seconds` or termination; per-step records stacked over time."""
        records = []
        for _ in range(int(round(seconds / self.meta["ctrl_dt"]))):
            records.append(self.step())
            if on_step is not None:
                on_step(self)
            if records[-1]["done"]:
                break
        return {k: np.array([r[k] for r in records]) for k in records[0]}


def _padded(trace: dict, steps: int) -> dict:
    """A trace that ended early, held at its last record (still `done`) up to `steps`."""
    return {k: np.concatenate([v, np.repeat(v[-1:], steps - len(v), axis=0)])
            for k, v in trace.items() if v.ndim == 1}


def deploy_sim(source, speeds=EVAL_SPEEDS, seconds=20.0, sim_dt=0.001,
               episodes: int = 1, seed: int = 0):
    """The eval metrics of `source` (a policy.onnx or policy folder, or a policy already
    loaded: anything with `meta` and `act(obs)`) in plain MuJoCo: `episodes` per speed; one
    episode starts from the home pose, more start from seeded joint noise and a clock phase
    drawn where a robot at rest can start it (`Task.rest_start_phases`)."""
    from skaterl.tasks import metrics
    policy = source if hasattr(source, "act") else load_any(source)
    meta = policy.meta
    steps = int(round(seconds / meta["ctrl_dt"]))
    rows = {}
    for i, speed in enumerate(speeds):
        traces = []
        for e in range(episodes):
            start = None if episodes == 1 else seed * 100003 + i * 1009 + e
            runner = Runner(policy, sim_dt=sim_dt, command=(speed, 0.0, 0.0), seed=start)
            traces.append(_padded(runner.run(seconds), steps))
        records = {k: np.stack([t[k] for t in traces]) for k in traces[0]}
        alive, terminated = metrics.alive_mask(records["done"])
        rows[f"{speed:.2f}"] = runner.task.episode_metrics(records, alive, terminated,
                                                           meta["ctrl_dt"])
    return {"task": meta["task"], "sim_dt": sim_dt, "ctrl_dt": meta["ctrl_dt"],
            "seconds": seconds, "episodes_per_speed": episodes, "seed": seed, "rows": rows}

