"""What a run reports, as the training loop's `progress_fn`: metrics.jsonl, TensorBoard and
train.log on the lead process, a progress bar, and an evaluation every `run.eval_every`
iterations (and after the last one).
"""

from __future__ import annotations

import datetime
import json
import logging
import time
from pathlib import Path

from skaterl.train.loop import host


def _drop_rows_after(path: Path, iteration: int) -> None:
    """Keeps the rows of metrics.jsonl up to `iteration` (the checkpoint a run resumes from):
    the ones logged after it, before a stop or a crash, are trained again and logged anew. A
    line cut short by a kill is dropped too."""
    if not path.is_file():
        return
    kept = []
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:
            continue
        if row.get("iteration", 0) <= iteration:
            kept.append(line + "\n")
    tmp = path.with_name(path.name + ".tmp")
    tmp.write_text("".join(kept))
    tmp.replace(path)


class Logger:
    def __init__(self, run_dir: Path, enabled: bool, iteration: int = 0,
                 steps_per_iteration: int = 0):
        """`iteration`: the one a resumed run continues from (0: a new run); what was logged
        after it (metrics.jsonl rows, TensorBoard events) is dropped."""
        self.enabled = enabled
        self.log = logging.getLogger("skaterl.train")
        self.log.setLevel(logging.INFO)
        self.writer = None
        if enabled:
            handler = logging.FileHandler(run_dir / "train.log")
            handler.setFormatter(logging.Formatter("%(asctime)s %(message)s"))
            self.log.addHandler(handler)
            self._handler = handler
            if iteration:
                _drop_rows_after(run_dir / "metrics.jsonl", iteration)
            self.jsonl = open(run_dir / "metrics.jsonl", "a")
            from tensorboardX import SummaryWriter
            self.writer = SummaryWriter(str(run_dir / "tb"),
                                        purge_step=iteration * steps_per_iteration + 1
                                        if iteration else None)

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


class Progress:
    """`progress_fn` of `loop.loop`. `evaluate(params, iteration)` gives the eval metrics of
    the policy (normaliser, policy parameters); it runs on the lead process only."""

    def __init__(self, run_dir: Path, lead: bool, iteration: int, iterations: int,
                 steps_per_iteration: int, eval_every: int, evaluate, key_metrics=(),
                 bar: bool = True):
        self.run_dir, self.lead, self.iterations = run_dir, lead, iterations
        self.steps_per_iteration, self.eval_every = steps_per_iteration, eval_every
        self.evaluate, self.key_metrics = evaluate, key_metrics
        self.logger = Logger(run_dir, lead, iteration, steps_per_iteration)
        self.pace = _Pace(steps_per_iteration)
        self.t0 = time.monotonic()
        self.bar = None
        if bar and lead:
            from tqdm import tqdm
            self.bar = tqdm(total=iterations * steps_per_iteration,
                            initial=iteration * steps_per_iteration, unit="step",
                            unit_scale=True, dynamic_ncols=True)

    def _evaluations_left(self, iteration: int) -> int:
        every = self.eval_every
        return (self.iterations // every - iteration // every
                + bool(self.iterations % every)) if every else 0

    def __call__(self, iteration: int, metrics: dict, carry, seconds: float):
        self.pace.iteration_took(seconds)
        rate = self.pace.rate()
        eta = self.pace.eta(self.iterations - iteration, self._evaluations_left(iteration))
        steps = iteration * self.steps_per_iteration
        self.logger.write({"iteration": iteration, "env_steps": steps,
                           "wall_s": time.monotonic() - self.t0, "steps_per_s": rate,
                           **metrics})
        line = _progress_line(iteration, self.iterations, steps,
                              self.iterations * self.steps_per_iteration, rate, eta, metrics,
                              self.key_metrics)
        self.logger.log.info(line)
        if self.bar is not None:
            self.bar.update(self.steps_per_iteration)
            self.bar.set_postfix_str(line.split(" | ", 4)[-1], refresh=False)
        if self.eval_every and iteration % self.eval_every == 0:
            self._evaluate(iteration, carry)

    def _evaluate(self, iteration: int, carry):
        if not self.lead:
            return
        started = time.monotonic()
        m = self.evaluate(host((carry.train.normalizer, carry.train.params.policy)), iteration)
        self.pace.evaluation_took(time.monotonic() - started)
        self.logger.write({"iteration": iteration,
                           "env_steps": iteration * self.steps_per_iteration, **m})
        self.logger.log.info("eval at iter %d: " + " | ".join(
            f"{k} {v:.3f}" for k, v in m.items() if k.count("/") == 1), iteration)

    def end(self, iteration: int, carry):
        """After the loop: the last evaluation if the run finished off the eval grid, else the
        line that says how to continue."""
        if iteration >= self.iterations:
            if self.eval_every and iteration % self.eval_every:
                self._evaluate(iteration, carry)
        else:
            self.logger.log.info("stopped at iteration %d; continue with: skaterl train "
                                 "--resume %s", iteration, self.run_dir)

    def close(self):
        if self.bar is not None:
            self.bar.close()
        self.logger.close()
