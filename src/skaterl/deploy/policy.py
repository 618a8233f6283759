"""A trained policy as plain arrays: the deterministic actor with its observation normaliser.

    action = tanh(first `action_size` outputs of MLP((obs − mean) / std)),  swish hidden layers

which is Brax's PPO actor (tanh-normal, mode). Saved as `policy.npz` (weights, mean, std and,
for a task acting around a reference motion, its table) with `policy.json` (what a robot loop
needs: observation layout and scales, joint order, default pose and limits, action scale, the
reference's name, control and physics steps, gait period). Runs in numpy (no JAX)
or JAX; `skaterl.deploy.export` turns it into ONNX.
"""

from __future__ import annotations

import dataclasses
import json
import zipfile
from pathlib import Path

import numpy as np

from skaterl.tasks.task import servo_targets

FORMAT = "skaterl-policy"
VERSION = 1
SHIPPED = Path(__file__).parents[1] / "assets" / "policies"
ONNX_IO = {"onnx_input": "obs", "onnx_output": "action",
           "action_to_target": "clip(default_pose + reference + action_scale * action, "
                               "joint_low, joint_high), joints in joint_names order (action_scale: "
                               "rad per unit, one per joint; a single number in files before "
                               "per-joint scales); reference "
                               "= 0 if reference is 'none', else policy.npz's "
                               "reference_offsets[speed row, phase sample] (rows at "
                               "reference_speeds m/s of the commanded forward speed; samples "
                               "evenly over the gait cycle at the phase the control step ends "
                               "at, phase + ctrl_dt / gait_period), linear in both, × "
                               "min(1, t / reference_ramp_s) over the first reference_ramp_s "
                               "of an episode (t: time at the end of the control step); with a "
                               "glide (env_config.glide.enabled) the table of the cycle the "
                               "observation's last two entries name (the left foot's stance on "
                               "the deck, its swing landing there: skaterl.tasks.glide.COMBOS), "
                               "reference_glide_offsets[combo - 1] for combos 1-3"}


class PolicyError(ValueError):
    pass


def _swish(x, xp):
    """x · sigmoid(x), with sigmoid as (1 + tanh(x/2))/2 so large |x| cannot overflow."""
    return x * 0.5 * (1.0 + xp.tanh(0.5 * x))


@dataclasses.dataclass
class Policy:
    kernels: list[np.ndarray]
    biases: list[np.ndarray]
    obs_mean: np.ndarray
    obs_std: np.ndarray
    meta: dict
    reference: object = None    # `tasks.reference.Reference` the action is added to, or None

    @property
    def action_size(self) -> int:
        return int(self.meta["action_size"])

    @property
    def observation_size(self) -> int:
        return int(self.obs_mean.shape[0])

    def act(self, obs, xp=np):
        """Deterministic action(s) in [−1, 1] for observation(s) `obs` (…, obs_size)."""
        x = (obs - self.obs_mean) / self.obs_std
        last = len(self.kernels) - 1
        for i, (w, b) in enumerate(zip(self.kernels, self.biases)):
            x = x @ w + b
            if i < last:
                x = _swish(x, xp)
        return xp.tanh(x[..., :self.action_size])

    def targets(self, action, phase: float = 0.0, speed: float = 0.0,
                step: int | None = None, combo: int | None = None) -> np.ndarray:
        """Joint position targets (rad, `meta["joint_names"]` order) for an action taken at
        gait phase `phase` under a forward speed command `speed` (m/s), as the episode's
        `step`-th control step from 0 (None: long after the start), in a glide's cycle
        `combo` (`tasks.glide.COMBOS`; None: the push)."""
        m = self.meta
        offset = 0.0
        if self.reference is not None:
            ahead = (phase + m["ctrl_dt"] / m["gait_period"]) % 1.0
            elapsed = None if step is None else (step + 1) * m["ctrl_dt"]
            offset = self.reference.offset(np.asarray(ahead), np.asarray(speed), np, elapsed,
                                           combo)
        return servo_targets(np.asarray(m["default_pose"]), offset,
                             np.asarray(m["action_scale"]), np.asarray(action),
                             np.asarray(m["joint_low"]), np.asarray(m["joint_high"]))

    def save(self, directory: Path) -> Path:
        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        arrays = {"obs_mean": self.obs_mean, "obs_std": self.obs_std}
        for i, (w, b) in enumerate(zip(self.kernels, self.biases)):
            arrays[f"kernel_{i}"], arrays[f"bias_{i}"] = w, b
        if self.reference is not None:
            arrays["reference_speeds"] = self.reference.speeds
            arrays["reference_offsets"] = self.reference.offsets
            if self.reference.glide is not None:
                arrays["reference_glide_offsets"] = self.reference.glide[0]
        np.savez(directory / "policy.npz", **arrays)
        (directory / "policy.json").write_text(json.dumps(
            {"format": FORMAT, "version": VERSION, **self.meta, **ONNX_IO}, indent=1))
        return directory


def task_meta(env, config) -> dict:
    """What a robot loop needs to know about the task `env` was built for."""
    from skaterl.tasks import config as task_config
    return {
        "task": env.name, "observation_layout": [list(x) for x in env.observation_layout()],
        "observation_size": env.observation_size, "action_size": env.action_size,
        "action_scale": task_config.action_scales(config).tolist(),
        "reference": env.task.reference_name, "reference_ramp_s": _reference_ramp_s(),
        "joint_names": list(_leg_joint_names()), "default_pose": env.default_pose.tolist(),
        "joint_low": env.joint_low.tolist(), "joint_high": env.joint_high.tolist(),
        "ctrl_dt": float(config.ctrl_dt), "sim_dt": float(config.sim_dt),
        "gait_period": float(env.schedule.period),
        "gait": {k: v if isinstance(v, str) else float(v) for k, v in config.gait.items()},
        "obs_scales": {"yaw_rate": float(config.obs_scales.yaw_rate),
                       "command": [float(x) for x in config.obs_scales.command],
                       # the gyro's x and y, where observed (`observe_roll_pitch_rate`)
                       **({"roll_pitch_rate": float(config.obs_scales.yaw_rate)}
                          if config.observe_roll_pitch_rate else {})},
        "command": {k: list(v) if isinstance(v, tuple) else v for k, v in config.command.items()
                    if k != "curriculum"},   # training's own (in env_config)
        "env_config": json.loads(config.to_json()),
    }


def _reference_ramp_s() -> float:
    from skaterl.tasks.reference import RAMP_S
    return RAMP_S


def _leg_joint_names():
    from skaterl.specs import reemc
    return reemc.LEG_JOINT_NAMES


def from_run(run_dir: Path, average_from: int | None = None) -> Policy:
    """The newest checkpoint's actor and normaliser (device 0's copy); with `average_from`,
    their mean over the run's checkpoints from that iteration on (`ckpt.read_average_policy`;
    a run keeps its last `run.keep_checkpoints`)."""
    from skaterl import tasks
    from skaterl.train import checkpoint as ckpt
    from skaterl.train import config as train_config
    from skaterl.train.run import load_run_config

    run_dir = Path(run_dir)
    config = load_run_config(run_dir)
    found = ckpt.complete(run_dir / "checkpoints")
    if not found:
        raise PolicyError(f"run {run_dir} has no checkpoint yet")
    averaged = found[-1:] if average_from is None else ckpt.complete(run_dir / "checkpoints",
                                                                     average_from)
    if not averaged:
        raise PolicyError(f"average_from = {average_from}: run {run_dir} keeps checkpoints "
                          f"{int(found[0].name)}…{int(found[-1].name)}; choose one of them or "
                          "an earlier iteration")
    try:
        kernels, biases, obs_mean, obs_std, meta = ckpt.read_average_policy(averaged)
    except ckpt.CheckpointError as e:
        raise PolicyError(str(e)) from None
    iterations = None if average_from is None else [int(p.name) for p in averaged]
    # the task as the checkpoint was trained on it: the run's config then, its stages begun
    iteration = int(meta["iteration"])
    config = load_run_config(run_dir, iteration)
    config = train_config.staged(config, iteration * _steps_per_iteration(config))
    env = tasks.make(config.task, config.env, backend="cpu")
    layout = [list(p) for p in env.observation_layout()]
    if meta.get("observation_layout", layout) != layout or meta["observation_size"] != sum(
            size for _, size in layout):
        raise PolicyError(f"run {run_dir}: checkpoint {iteration} observes "
                          f"{meta.get('observation_layout') or meta['observation_size']}, its "
                          f"config's task {layout}")
    source = (f"run {run_dir.name}: checkpoint {int(meta['iteration'])}" if iterations is None
              else f"run {run_dir.name}: the mean of {len(averaged)} checkpoints, "
              f"{iterations[0]}…{iterations[-1]}")
    return Policy(kernels=kernels, biases=biases, obs_mean=obs_mean, obs_std=obs_std,
                  reference=env.task.reference,
                  meta={**task_meta(env, config.env), "source": source,
                        "env_steps": int(meta["iteration"]) * _steps_per_iteration(config),
                        "provenance": _provenance(run_dir, int(meta["iteration"]), config,
                                                  iterations)})


def _provenance(run_dir: Path, iteration: int, config, averaged: list[int] | None = None) -> dict:
    """Where a policy comes from, in words that stay true wherever it is copied."""
    try:
        commit = json.loads((run_dir / "config.json").read_text()).get("git_commit", "")
    except (OSError, json.JSONDecodeError):
        commit = ""
    return {"run": run_dir.name, "iteration": iteration,
            "env_steps": iteration * _steps_per_iteration(config), "task": config.task,
            "preset": config.get("preset", ""), "git_commit": commit,
            **({} if averaged is None else {"averaged_iterations": averaged})}


def _steps_per_iteration(config) -> int:
    p = config.ppo
    return p.batch_size * p.num_minibatches * p.unroll_length


def load_file(path: Path) -> Policy:
    """A saved policy: its folder, or its policy.npz / policy.json."""
    path = Path(path)
    if not path.is_dir() and path.name not in ("policy.json", "policy.npz"):
        raise PolicyError(f"{path} is not a policy: give a run folder, a policy folder, its "
                          "policy.json or policy.npz, or a policy.onnx")
    directory = path if path.is_dir() else path.parent
    try:
        meta = json.loads((directory / "policy.json").read_text())
    except FileNotFoundError:
        raise PolicyError(f"{path} is not a policy: {directory} holds no policy.json") from None
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise PolicyError(f"{directory / 'policy.json'} is corrupt: {e}") from None
    if meta.pop("format", None) != FORMAT or meta.pop("version", None) != VERSION:
        raise PolicyError(f"{directory / 'policy.json'} is not a {FORMAT} v{VERSION} file")
    for key in ONNX_IO:
        meta.pop(key, None)
    try:
        with np.load(directory / "policy.npz", allow_pickle=False) as data:
            n = sum(1 for k in data.files if k.startswith("kernel_"))
            reference = None
            if meta.get("reference", "none") != "none":
                from skaterl.tasks.reference import Reference
                glide = (None if "reference_glide_offsets" not in data.files
                         else (data["reference_glide_offsets"], None, None))
                reference = Reference(data["reference_speeds"], data["reference_offsets"],
                                      glide=glide)
            policy = Policy(kernels=[data[f"kernel_{i}"] for i in range(n)],
                            biases=[data[f"bias_{i}"] for i in range(n)],
                            obs_mean=data["obs_mean"], obs_std=data["obs_std"], meta=meta,
                            reference=reference)
    except FileNotFoundError:
        raise PolicyError(f"{directory} holds no policy.npz") from None
    except (zipfile.BadZipFile, OSError, ValueError, KeyError) as e:
        raise PolicyError(f"{directory / 'policy.npz'} is corrupt: {e}") from None
    if policy.observation_size != meta["observation_size"] or n == 0:
        raise PolicyError(f"{directory}: weights do not match observation size "
                          f"{meta['observation_size']}")
    return policy


def _is_run(path: Path) -> bool:
    return (path / "config.json").is_file() and (path / "checkpoints").is_dir()


def load(source: str | Path | None = None, task: str = "skate",
         average_from: int | None = None) -> Policy:
    """A run folder, a saved policy, or (None) the shipped policy for `task`; `average_from`:
    a run's checkpoints from that iteration on, averaged (`from_run`)."""
    if average_from is not None and not (source is not None and _is_run(Path(source))):
        raise PolicyError(f"average_from = {average_from} averages a run's checkpoints: "
                          f"{source or 'the shipped policy'} is not a run folder")
    if source is None:
        shipped = SHIPPED / task
        if not (shipped / "policy.json").is_file():
            raise PolicyError(f"no shipped policy for task {task!r}; pass a run folder or a "
                              "policy folder")
        policy = load_file(shipped)
        policy.meta["source"] = f"shipped policy '{task}' (skaterl/assets/policies/{task})"
        return policy
    path = Path(source)
    if _is_run(path):
        return from_run(path, average_from)
    if path.exists():
        return load_file(path)
    raise PolicyError(f"{path} is neither a run folder nor a policy (no such path)")
