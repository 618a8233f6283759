"""Sim-to-sim: a policy in plain MuJoCo (C bindings + numpy + onnxruntime, no JAX), stepped
the way a robot loop runs it: a fine physics step (default 1 kHz) under a 50 Hz controller
that reads sensors, builds the observation, runs the policy and holds the servo targets.

The observation is built with the same frame functions the JAX task uses
(`skaterl.tasks.frames`); `tests/test_deploy.py` checks both give the same vector.
"""

from __future__ import annotations

import copy
import dataclasses
import types
from pathlib import Path

import mujoco
import numpy as np

from skaterl.models import scene as scenes
from skaterl.specs import skateboard as board
from skaterl.tasks import frames

SCENE_OF_TASK = {"walk": "stand", "skate": "skate"}


class OnnxPolicy:
    """An exported policy.onnx with its policy.json, run by onnxruntime."""

    def __init__(self, path: Path):
        import json

        import onnxruntime
        path = Path(path)
        try:
            self.session = onnxruntime.InferenceSession(str(path), providers=["CPUExecutionProvider"])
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
    """A policy.onnx (run with onnxruntime) or anything `skaterl.policy.load` takes."""
    if source is not None and str(source).endswith(".onnx"):
        return OnnxPolicy(Path(source))
    from skaterl import policy
    return policy.load(source)


def _config(meta):
    """The task config saved with the policy, with attribute access."""
    def ns(d):
        return types.SimpleNamespace(**{k: ns(v) if isinstance(v, dict) else v
                                        for k, v in d.items()})
    return ns(meta["env_config"])


def _swing_window(meta) -> tuple[float, float] | None:
    """Left foot's swing window (fraction of the cycle) from the saved gait."""
    g, period = meta["gait"], meta["gait_period"]
    if meta["task"] == "skate":
        return g["double_support"] / period, 1.0
    step = g["double_support"] + g["single_support"]
    return step / period, (step + g["single_support"]) / period


@dataclasses.dataclass
class Runner:
    """One world in plain MuJoCo driven by `policy` at the policy's control rate."""

    policy: object
    sim_dt: float = 0.001
    command: tuple[float, float, float] = (0.5, 0.0, 0.0)
    phase: float = 0.0
    heading_target: float = 0.0     # rad; the yaw-rate command steers towards it (skate)
    seed: int | None = None         # None: the home pose; else joint noise and a random phase

    def __post_init__(self):
        meta = self.policy.meta
        self.meta, self.task = meta, meta["task"]
        self.config = _config(meta)
        n = round(meta["ctrl_dt"] / self.sim_dt)
        if n < 1 or abs(n * self.sim_dt - meta["ctrl_dt"]) > 1e-9:
            raise ValueError(f"sim_dt = {self.sim_dt} s must divide the control step "
                             f"{meta['ctrl_dt']} s")
        self.n_substeps = n
        self.model = copy.deepcopy(scenes.load(SCENE_OF_TASK[self.task]).model)
        self.model.opt.timestep = self.sim_dt
        self.data = mujoco.MjData(self.model)
        m = self.model
        self._sensor = {m.sensor(i).name: slice(m.sensor_adr[i], m.sensor_adr[i] + m.sensor_dim[i])
                        for i in range(m.nsensor)}
        joints = [m.joint(name) for name in meta["joint_names"]]
        self._qpos = np.array([j.qposadr[0] for j in joints])
        self._qvel = np.array([j.dofadr[0] for j in joints])
        self._ctrl = np.array([m.actuator(name.removesuffix("_joint")).id
                               for name in meta["joint_names"]])
        self.default_pose = np.asarray(meta["default_pose"])
        self.window = _swing_window(meta)
        self.reset()

    def s(self, name):
        return self.data.sensordata[self._sensor[name]]

    def reset(self):
        mujoco.mj_resetDataKeyframe(self.model, self.data, self.model.key("home").id)
        self.time_phase = self.phase
        if self.seed is not None:
            rng = np.random.default_rng(self.seed)
            noise = self.config.reset.joint_noise
            self.data.qpos[self._qpos] += rng.uniform(-noise, noise, len(self._qpos))
            self.time_phase = float(rng.uniform())
        mujoco.mj_forward(self.model, self.data)
        self.last_action = np.zeros(self.meta["action_size"])
        self.off_deck_steps = 0
        self.command = np.array(self.command, float)

    def _steer(self):
        """The task's heading command: the yaw-rate command from the deck's heading error."""
        heading = getattr(self.config, "heading", None)
        if self.task != "skate" or heading is None:
            return
        _, _, deck_yaw = frames.roll_pitch_yaw(self.s(f"{board.DECK_SITE}_framequat"), np)
        self.command[2] = frames.heading_yaw_rate_command(
            self.heading_target, deck_yaw, heading.gain, heading.max_yaw_rate, np)

    # -- observation (mirrors LeggedTask._observe without noise) --------------------------
    def observation(self) -> np.ndarray:
        self._steer()
        d, scales = self.data, self.meta["obs_scales"]
        quat = self.s("imu_framequat")
        _, _, yaw = frames.roll_pitch_yaw(quat, np)
        angle = 2 * np.pi * self.time_phase
        parts = [np.array([self.s("imu_gyro")[2] * scales["yaw_rate"]]),
                 frames.projected_gravity(quat, np),
                 np.asarray(self.command) * np.asarray(scales["command"]),
                 d.qpos[self._qpos] - self.default_pose, d.qvel[self._qvel], self.last_action,
                 np.array([np.sin(angle), np.cos(angle)])]
        if self.task == "skate":
            site = board.DECK_SITE
            parts += [frames.to_heading(self.s(f"{site}_framepos") - d.qpos[:3], yaw, np),
                      frames.to_heading(self.s(f"{site}_framelinvel"), yaw, np),
                      frames.to_heading(self.s(f"{site}_frameangvel"), yaw, np)]
        return np.concatenate(parts).astype(np.float32)

    # -- one control step ---------------------------------------------------------------
    def step(self) -> dict:
        obs = self.observation()
        action = np.clip(np.asarray(self.policy.act(obs), np.float64), -1.0, 1.0)
        targets = np.clip(self.default_pose + self.meta["action_scale"] * action,
                          self.meta["joint_low"], self.meta["joint_high"])
        self.data.ctrl[self._ctrl] = targets
        for _ in range(self.n_substeps):
            mujoco.mj_step(self.model, self.data)
        self.last_action = action
        self.time_phase = (self.time_phase + self.meta["ctrl_dt"] / self.meta["gait_period"]) % 1
        return self._record()

    def _record(self) -> dict:
        d, c = self.data, self.config
        quat = self.s("imu_framequat")
        _, _, yaw = frames.roll_pitch_yaw(quat, np)
        gravity = frames.projected_gravity(quat, np)
        force = {side: float(self.s(f"{side}_foot_touch")[0]) for side in ("left", "right")}
        tau = np.array([self.s(f"{j.removesuffix('_joint')}_force")[0]
                        for j in self.meta["joint_names"]])
        q = d.qpos[self._qpos]
        start, end = self.window
        rec = {"command_speed": self.command[0],
               "speed": frames.to_heading(self.s("com_linvel"), yaw, np)[0],
               "left_foot_contact": float(force["left"] > c.contact_force),
               "right_foot_contact": float(force["right"] > c.contact_force),
               "left_swing": 1.0 if start <= self.time_phase < end else -1.0,
               "torque_rms": float(np.sqrt(np.mean(tau ** 2))),
               "mech_power": float(np.sum(np.abs(tau * d.qvel[self._qvel]))),
               "base_x": float(d.qpos[0]), "base_y": float(d.qpos[1]),
               "base_z": float(d.qpos[2]), "joint_torques": tau}
        fell = bool(frames.fallen(d.qpos[2], gravity, q, np.asarray(self.meta["joint_low"]),
                                  np.asarray(self.meta["joint_high"]), c.termination, np))
        if self.task == "skate":
            site = board.DECK_SITE
            pos, dquat = self.s(f"{site}_framepos"), self.s(f"{site}_framequat")
            linvel, angvel = self.s(f"{site}_framelinvel"), self.s(f"{site}_frameangvel")
            on = bool(frames.sole_on_deck(self.s("right_sole_framepos"), force["right"], pos,
                                          dquat, c.on_deck, c.contact_force, np))
            flat = bool(frames.sole_flat_on_deck(self.s("right_sole_framequat"), dquat,
                                                 c.on_deck.flat_tolerance, np))
            _, _, deck_yaw = frames.roll_pitch_yaw(dquat, np)
            self.off_deck_steps = 0 if on else self.off_deck_steps + 1
            fell = fell or self.off_deck_steps > round(c.on_deck.max_off_time / c.ctrl_dt)
            rec.update(deck_speed=frames.to_heading(linvel, deck_yaw, np)[0],
                       right_foot_on_deck=float(on), right_foot_flat=float(on and flat),
                       right_foot_slip=float(np.linalg.norm(linvel[:2]
                                                            - self.s("right_sole_framelinvel")[:2])),
                       heading=float(deck_yaw), deck_yaw_rate=float(angvel[2]),
                       deck_x=float(pos[0]), deck_y=float(pos[1]))
        rec["done"] = float(fell or not np.all(np.isfinite(d.qpos)))
        return rec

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


def deploy_sim(source, speeds=(0.2, 0.4, 0.6, 0.8, 1.0), seconds=20.0, sim_dt=0.001,
               episodes: int = 1, seed: int = 0):
    """The eval metrics of `source` (a policy.onnx or policy folder) in plain MuJoCo:
    `episodes` per speed; one episode starts from the home pose, more start from seeded joint
    noise and a random clock phase."""
    from skaterl import metrics
    policy = load_any(source)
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
        done = records["done"]
        alive, terminated = metrics.alive_mask(done)
        rows[f"{speed:.2f}"] = metrics.episode_metrics(meta["task"], records, alive, terminated,
                                                       meta["ctrl_dt"], meta["gait_period"])
    return {"task": meta["task"], "sim_dt": sim_dt, "ctrl_dt": meta["ctrl_dt"],
            "seconds": seconds, "episodes_per_speed": episodes, "seed": seed, "rows": rows}

