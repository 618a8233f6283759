"""A training run: its folder, resume, and the wiring of the loop (`loop.loop`), its report
(`progress.Progress`: logs, progress bar, evaluations) and its checkpoint policy
(`loop.Checkpoints`).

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
import os
import subprocess
from pathlib import Path

import jax

from skaterl import sim, tasks
from skaterl.train import checkpoint as ckpt
from skaterl.train import config as train_config
from skaterl.train import loop as loop_lib
from skaterl.train import ppo as ppo_lib
from skaterl.train import progress as progress_lib

PACKAGES = ("skaterl", "mujoco", "mujoco-mjx", "jax", "jaxlib", "brax", "flax", "optax",
            "ml_collections", "numpy")


def versions() -> dict[str, str]:
    out = {}
    for name in PACKAGES:
        with contextlib.suppress(importlib.metadata.PackageNotFoundError):
            out[name] = importlib.metadata.version(name)
    return out


def git_commit() -> str:
    """The commit the code runs from; `SKATERL_GIT_COMMIT` names it for a copy of `src/` outside
    the repository (a run trained from a snapshot, so that edits made meanwhile leave it be)."""
    if named := os.environ.get("SKATERL_GIT_COMMIT"):
        return named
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


def load_run_config(run_dir: Path, iteration: int | None = None):
    """The run's config; with `iteration`, the one its checkpoint of that iteration was
    trained on: a resume with overrides kept the config before it as config.until-<its first
    iteration>.json (`_record_config_change`)."""
    path = Path(run_dir) / "config.json"
    if not path.is_file():
        raise FileNotFoundError(f"{run_dir} is not a run folder: no config.json")
    if iteration is not None:
        until = sorted((int(p.stem.split("-")[1]), p)
                       for p in Path(run_dir).glob("config.until-*.json")
                       if p.stem.split("-")[1].isdigit())
        path = next((p for last, p in until if last >= iteration), path)
    try:
        return train_config.from_dict(json.loads(path.read_text()))
    except (json.JSONDecodeError, KeyError, TypeError) as e:
        raise ValueError(f"{path} is not a valid run config: {e}") from None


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
    """Trains (or, with `resume`, continues) a run: the run folder, then one segment per
    `run.stages` entry, each with its environment, PPO and `loop.loop` (`_segment`). A stage
    begins as a resume with its overrides would: the checkpoint at its first iteration,
    read back into the new segment's networks (a critic that reads more inputs widens,
    `checkpoint.load`), so a staged run is the run stopped and resumed with `--set` there.

    `stop_after` ends this call after that many iterations, as Ctrl-C would (tests)."""
    train_config.validate(config)
    d = config.distributed
    if d.num_processes > 1:
        jax.distributed.initialize(d.coordinator, d.num_processes, d.process_id)
    lead = jax.process_index() == 0
    run_dir = _run_dir(config, run_dir, resume, lead)
    layout = ppo_lib.Layout.of(config.ppo, jax.device_count(), jax.local_device_count())
    starts = [b for b in train_config.stage_iterations(config, layout.steps_per_iteration)
              if b < layout.iterations]
    left, record = stop_after, resume
    with loop_lib.StopRequest() as stop:
        while True:
            start, iteration, more = _segment(config, run_dir, layout, resume, progress, starts,
                                              left, stop, lead, record)
            resume, record = True, False  # the next segment reads this one's last checkpoint
            left = None if left is None else left - (iteration - start)
            if not more:
                return RunResult(run_dir, iteration, iteration >= layout.iterations)


def _segment(config, run_dir: Path, layout, resume: bool, progress: bool, starts: list[int],
             stop_after: int | None, stop, lead: bool,
             record: bool = False) -> tuple[int, int, bool]:
    """Trains from the run's newest checkpoint (or from scratch) to the next stage's start or
    the run's end, on the config of that stretch (`train_config.staged`). With `record` (a
    resume's first segment), a config the checkpoint resumed under becomes the run's
    (`_record_config_change`). Returns the first and last iteration, and whether the next
    stage is to follow (not stopped, not the end)."""
    key = jax.random.PRNGKey(config.seed)
    found = ckpt.latest(run_dir / "checkpoints") if resume else None
    if resume and found is None:
        raise ckpt.CheckpointError(f"nothing to resume in {run_dir}: no checkpoint yet")
    at = int(ckpt.read_meta(found)["iteration"]) if found is not None else 0
    end = min([b for b in starts if b > at] + [layout.iterations])
    stage = train_config.staged(config, at * layout.steps_per_iteration)
    env = tasks.make(stage.task, stage.env, backend=stage.backend,
                     curriculum_worlds=stage.ppo.num_envs,
                     **sim.batch_options(stage.backend, stage.ppo.num_envs // layout.num_devices))
    algo = ppo_lib.PPO(env, stage.ppo, layout)
    carry = algo.init(key, jax.process_index())
    meta = {"task": stage.task, "observation_size": env.observation_size,
            "observation_layout": [list(p) for p in env.observation_layout()],
            "action_size": env.action_size, "num_envs": stage.ppo.num_envs,
            "backend": stage.backend, "num_devices": layout.num_devices}
    if found is not None:
        carry, at = _resume(found, algo, carry, meta, ckpt.Observed.of(env.task))
        if record and lead:           # only once the checkpoint took the config
            _record_config_change(run_dir, config, at)

    hook = progress_lib.Progress(
        run_dir, lead, at, layout.iterations, layout.steps_per_iteration,
        stage.run.eval_every, _evaluator(stage, algo.networks, jax.random.fold_in(key, 1)),
        tasks.task_class(stage.task).key_metrics, bar=progress)
    if at in starts and lead:         # in train.log: the hook's file is open now
        begun = [" ".join(a) for b, (_, a) in zip(
            train_config.stage_iterations(config, layout.steps_per_iteration),
            train_config.parse_stages(config)) if b == at]
        logging.getLogger("skaterl.train").info("stage from iteration %d: %s", at,
                                                "; ".join(begun))
    checkpoints = loop_lib.Checkpoints(run_dir / "checkpoints",
                                       {**meta, "num_processes": jax.process_count()},
                                       stage.run.checkpoint_every_s, stage.run.keep_checkpoints)
    try:
        carry, iteration = loop_lib.loop(algo, carry, at, end, checkpoints, hook, stop_after,
                                         stop)
        stopped, = loop_lib.agree(stop.requested or (stop_after is not None
                                                     and iteration - at >= stop_after))
        more = iteration == end < layout.iterations and not stopped
        if not more:
            hook.end(iteration, carry)
    finally:
        hook.close()
    return at, iteration, more


def _run_dir(config, run_dir: Path | None, resume: bool, lead: bool) -> Path:
    """The run folder, made (and its config.json written) by the lead process."""
    multi = config.distributed.num_processes > 1
    if run_dir is None and multi and not config.run.name:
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
    return run_dir


def _resume(found: Path, algo, carry, meta: dict, observation):
    """The carry and iteration of checkpoint `found`, placed on the devices; one that observed
    less resumes grown (`ckpt.Observed`)."""
    carry, saved = ckpt.load(found, loop_lib.local(carry), expect=meta,
                             process_index=jax.process_index(), observation=observation)
    return algo.place(carry), saved["iteration"]


def _evaluator(config, networks, key):
    """`evaluate(params, iteration)`: the eval metrics of a policy on `run.num_eval_envs`
    worlds for `run.eval_length` steps, a key of its own per iteration."""
    eval_env = tasks.make(config.task, config.env, backend=config.backend,
                          **sim.batch_options(config.backend, config.run.num_eval_envs))
    run = jax.jit(lambda params, k: ppo_lib.evaluate(
        eval_env, networks, params, config.run.num_eval_envs, config.run.eval_length, k))

    def evaluate(params, iteration: int) -> dict:
        metrics = jax.device_get(run(params, jax.random.fold_in(key, iteration)))
        return {k: float(v) for k, v in metrics.items()}
    return evaluate
