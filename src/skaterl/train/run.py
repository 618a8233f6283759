"""A training run: its folder, the loop, progress, logs, evaluation, checkpoints and resume.

    runs/<task>-<YYYYmmdd-HHMMSS>/
      config.json        resolved config + package versions + git commit
      checkpoints/       see `skaterl.train.checkpoint`
      metrics.jsonl      one line per iteration (and per evaluation)
      train.log          the progress lines
      tb/                TensorBoard event files

Ctrl-C (SIGINT) or SIGTERM: the current iteration finishes, a checkpoint is written, and the
run stops cleanly; `--resume` continues it bit for bit. A non-finite loss or parameter stops
the run with a message and leaves the last good checkpoint as it was.
"""

from __future__ import annotations

import contextlib
import dataclasses
import datetime
import importlib.metadata
import json
import logging
import signal
import subprocess
import time
from pathlib import Path

import jax
import numpy as np

from skaterl import sim, tasks
from skaterl.train import checkpoint as ckpt
from skaterl.train import config as train_config
from skaterl.train import ppo as ppo_lib

PACKAGES = ("skaterl", "mujoco", "mujoco-mjx", "jax", "jaxlib", "brax", "flax", "optax",
            "ml_collections", "numpy")


class TrainingDiverged(RuntimeError):
    pass


def versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            out[name] = importlib.metadata.version(name)
    return out


def git_commit() -> str:
    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=5).stdout.strip()
    except (OSError, subprocess.TimeoutExpired):
        return ""


def new_run_dir(config) -> Path:
    name = config.run.name or f"{config.task}-{datetime.datetime.now():%Y%m%d-%H%M%S}"
    path = Path(config.run.runs_dir) / name
    if path.exists():
        raise FileExistsError(f"run folder {path} already exists; pick another run.name "
                              "or --resume it")
    return path


def load_run_config(run_dir: Path):
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder: no config.json")
    try:
        return train_config.from_dict(json.loads(path.read_text()))
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path} is not a valid run config: {e}") from None


class _StopRequest:
    """SIGINT/SIGTERM set a flag the loop checks between iterations."""

    def __init__(self):
        self.requested = False

    def __enter__(self):
        self._old = {s: signal.signal(s, self._handle) for s in (signal.SIGINT, signal.SIGTERM)}
        return self

    def _handle(self, signum, frame):
        if self.requested:                     # a second Ctrl-C: stop now
            raise KeyboardInterrupt
        self.requested = True
        logging.getLogger("skaterl.train").info("stop requested: finishing this iteration, "
                                                "then writing a checkpoint")

    def __exit__(self, *exc):
        for s, handler in self._old.items():
            signal.signal(s, handler)


def _agree(*flags: bool) -> tuple[bool, ...]:
    """Each flag true on any process, the same on all: every process must save and stop at
    the same iteration (their clocks and signals differ; a process that leaves the loop early
    would leave the others waiting in a collective)."""
    if jax.process_count() == 1:
        return flags
    from jax.experimental import multihost_utils
    every = multihost_utils.process_allgather(np.array(flags))
    return tuple(bool(x) for x in np.any(every, axis=0))


def _host(tree):
    """The first local device's copy of a pmapped (replicated) pytree, on the host."""
    return jax.tree.map(lambda x: np.asarray(x.addressable_data(0))[0], tree)


def _local(tree):
    """This process's part of a pmapped pytree as numpy, leading axis = local devices
    (with several processes the arrays span devices this process cannot read)."""
    return jax.tree.map(lambda x: np.concatenate([np.asarray(s.data) for s in sorted(
        x.addressable_shards, key=lambda s: s.index[0].start or 0)]), tree)


class Logger:
    def __init__(self, run_dir: Path, enabled: bool):
        self.enabled = enabled
        self.log = logging.getLogger("skaterl.train")
        self.log.setLevel(logging.INFO)
        self.writer = None
        if enabled:
            handler = logging.FileHandler(run_dir / "train.log")
            handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
            self.log.addHandler(handler)
            self._handler = handler
            self.jsonl = open(run_dir / "metrics.jsonl", "a")
            from tensorboardX import SummaryWriter
            self.writer = SummaryWriter(str(run_dir / "tb"))

    def write(self, record: dict):
        if not self.enabled:
            return
        self.jsonl.write(json.dumps(record) + "\n")
        self.jsonl.flush()
        step = record["env_steps"]
        for key, value in record.items():
            if isinstance(value, (int, float)) and key not in ("env_steps",):
                self.writer.add_scalar(key, value, step)

    def close(self):
        if self.enabled:
            self.jsonl.close()
            self.writer.close()
            self.log.removeHandler(self._handler)
            self._handler.close()


class _Pace:
    """Training speed from the iterations' own time: the first iteration of a call and the first
    evaluation (both compile) are left out, and evaluations are timed apart from training, so
    neither counts as training time. The ETA adds the evaluations still to come."""

    def __init__(self, steps_per_iteration: int):
        self.steps_per_iteration = steps_per_iteration
        self.iterations = self.evaluations = 0
        self.train_s = self.eval_s = 0.0
        self.compiled = self.eval_compiled = False

    def iteration_took(self, seconds: float):
        if self.compiled:
            self.iterations, self.train_s = self.iterations + 1, self.train_s + seconds
        self.compiled = True

    def evaluation_took(self, seconds: float):
        if self.eval_compiled:
            self.evaluations, self.eval_s = self.evaluations + 1, self.eval_s + seconds
        self.eval_compiled = True

    def rate(self) -> float | None:
        """Env steps per second of training, None until an iteration has been timed."""
        return self.iterations * self.steps_per_iteration / self.train_s if self.train_s else None

    def eta(self, iterations_left: int, evaluations_left: int) -> float | None:
        if not self.train_s:
            return None
        per_eval = self.eval_s / self.evaluations if self.evaluations else 0.0
        return iterations_left * self.train_s / self.iterations + evaluations_left * per_eval


def _progress_line(it, iterations, steps, total, rate, eta, m, keys):
    parts = [f"iter {it}/{iterations}", f"steps {steps:,}/{total:,}",
             f"{rate:,.0f} steps/s" if rate is not None else "compiling",
             f"ETA {datetime.timedelta(seconds=int(eta))}" if eta is not None else "ETA –",
             f"ep_reward {m['train/episode_reward']:.3f}",
             f"ep_len {m['train/episode_length']:.0f}"]
    parts += [f"{k} {m[f'train/{k}']:.3f}" for k in keys if f"train/{k}" in m]
    return " | ".join(parts)


@dataclasses.dataclass(frozen=True)
class RunResult:
    run_dir: Path
    iteration: int
    finished: bool            # False: stopped early (Ctrl-C, SIGTERM, stop_after)


def _record_config_change(run_dir: Path, config, iteration: int):
    """A resume with overrides (e.g. a longer `ppo.num_timesteps`) rewrites config.json, so the
    next resume continues the extended run; what the run used before is kept beside it."""
    path = run_dir / "config.json"
    current = json.loads(json.dumps(config.to_dict()))
    old = json.loads(path.read_text()) if path.is_file() else {}
    if {k: v for k, v in old.items() if k not in ("versions", "git_commit")} == current:
        return
    if path.is_file():
        path.replace(run_dir / f"config.until-{iteration:08d}.json")
    path.write_text(json.dumps({**current, "versions": versions(), "git_commit": git_commit()},
                               indent=1))


def train(config, run_dir: Path | None = None, resume: bool = False, progress: bool = True,
          stop_after: int | None = None) -> RunResult:
    """Trains (or, with `resume`, continues) a run.

    `stop_after` ends this call after that many iterations, as Ctrl-C would (tests)."""
    train_config.validate(config)
    d = config.distributed
    if d.num_processes > 1:
        jax.distributed.initialize(d.coordinator, d.num_processes, d.process_id)
    lead = jax.process_index() == 0
    if run_dir is None and d.num_processes > 1 and not config.run.name:
        raise ValueError("a multi-process run needs run.name (--name) so that every process "
                         "writes into the same run folder")
    if run_dir is None:
        run_dir = new_run_dir(config) if lead else Path(config.run.runs_dir) / config.run.name
    run_dir = Path(run_dir)
    if lead:
        run_dir.mkdir(parents=True, exist_ok=True)
    if lead and not resume:
        (run_dir / "config.json").write_text(json.dumps(
            {**config.to_dict(), "versions": versions(), "git_commit": git_commit()}, indent=1))

    layout = ppo_lib.Layout.of(config.ppo, jax.device_count(), jax.local_device_count())
    env = tasks.make(config.task, config.env, backend=config.backend,
                     curriculum_worlds=config.ppo.num_envs,
                     **sim.batch_options(config.backend, config.ppo.num_envs // layout.num_devices))
    algo = ppo_lib.PPO(env, config.ppo, layout)
    key = jax.random.PRNGKey(config.seed)
    carry = algo.init(key, jax.process_index())
    meta = {"task": config.task, "observation_size": env.observation_size,
            "action_size": env.action_size, "num_envs": config.ppo.num_envs,
            "backend": config.backend, "num_devices": layout.num_devices}
    iteration = 0
    if resume:
        found = ckpt.latest(run_dir / "checkpoints")
        if found is None:
            raise ckpt.CheckpointError(f"nothing to resume in {run_dir}: no checkpoint yet")
        carry, saved = ckpt.load(found, _local(carry), expect=meta,
                                 process_index=jax.process_index())
        carry = algo.place(carry)
        iteration = saved["iteration"]
        if lead:
            _record_config_change(run_dir, config, iteration)

    logger = Logger(run_dir, lead)
    eval_env = tasks.make(config.task, config.env, backend=config.backend,
                          **sim.batch_options(config.backend, config.run.num_eval_envs))
    evaluate = jax.jit(lambda params, k: ppo_lib.evaluate(
        eval_env, algo.networks, params, config.run.num_eval_envs, config.run.eval_length, k))
    eval_key = jax.random.fold_in(key, 1)
    total = layout.iterations * layout.steps_per_iteration
    keys = tasks.task_class(config.task).key_metrics
    bar = None
    if progress and lead:
        from tqdm import tqdm
        bar = tqdm(total=total, initial=iteration * layout.steps_per_iteration, unit="step",
                   unit_scale=True, dynamic_ncols=True)

    def save(it):
        ckpt.save(run_dir / "checkpoints", it, _local(carry),
                  {**meta, "num_processes": jax.process_count()}, jax.process_index(),
                  keep=config.run.keep_checkpoints)

    def run_eval(it, params):
        started = time.monotonic()
        m = {k: float(v) for k, v in jax.device_get(
            evaluate(params, jax.random.fold_in(eval_key, it))).items()}
        pace.evaluation_took(time.monotonic() - started)
        logger.write({"iteration": it, "env_steps": it * layout.steps_per_iteration, **m})
        logger.log.info("eval at iter %d: " + " | ".join(f"{k} {v:.3f}" for k, v in m.items()
                                                          if k.count("/") == 1), it)
        return m

    start_iteration, last_save, t0 = iteration, time.monotonic(), time.monotonic()
    pace = _Pace(layout.steps_per_iteration)
    try:
        with _StopRequest() as stop:
            while iteration < layout.iterations:
                started = time.monotonic()
                carry_next, metrics = algo.iteration(carry)
                m = {k: float(v) for k, v in _host(metrics).items()}
                pace.iteration_took(time.monotonic() - started)
                if not m.pop("finite"):
                    raise TrainingDiverged(
                        f"non-finite loss or parameters at iteration {iteration + 1}; the run "
                        f"stopped and its last good checkpoint in {run_dir / 'checkpoints'} "
                        "is kept (try a lower ppo.learning_rate or ppo.max_grad_norm)")
                carry, iteration = carry_next, iteration + 1
                now = time.monotonic()
                every = config.run.eval_every
                evals_left = (layout.iterations // every - iteration // every
                              + bool(layout.iterations % every)) if every else 0
                rate, eta = pace.rate(), pace.eta(layout.iterations - iteration, evals_left)
                steps = iteration * layout.steps_per_iteration
                logger.write({"iteration": iteration, "env_steps": steps,
                              "wall_s": now - t0, "steps_per_s": rate, **m})
                line = _progress_line(iteration, layout.iterations, steps, total, rate, eta, m,
                                      keys)
                logger.log.info(line)
                if bar is not None:
                    bar.update(layout.steps_per_iteration)
                    bar.set_postfix_str(line.split(" | ", 4)[-1], refresh=False)
                if lead and every and iteration % every == 0:
                    run_eval(iteration, _host((carry.train.normalizer, carry.train.params.policy)))
                finished = iteration == layout.iterations
                stopping = stop.requested or (stop_after is not None
                                              and iteration - start_iteration >= stop_after)
                due = now - last_save >= config.run.checkpoint_every_s
                stopping, due = _agree(stopping, due)
                if finished or stopping or due:
                    save(iteration)
                    last_save = now
                if stopping and not finished:
                    logger.log.info("stopped at iteration %d; continue with: skaterl train "
                                    "--resume %s", iteration, run_dir)
                    break
            else:
                every = config.run.eval_every
                if lead and every and iteration % every:      # the last one, if not just done
                    run_eval(iteration, _host((carry.train.normalizer, carry.train.params.policy)))
    finally:
        if bar is not None:
            bar.close()
        logger.close()
    return RunResult(run_dir, iteration, iteration >= layout.iterations)
