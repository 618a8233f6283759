"""The training loop and its checkpoint policy.

`loop` runs PPO iterations until the last one or a stop request, hands each iteration's
metrics to a `progress_fn` (what is logged, printed or evaluated is the caller's business, as
in Brax's `ppo.train(..., progress_fn)`) and asks a `Checkpoints` policy after every one
whether to save. Every process of a run must save and stop at the same iteration, so those
decisions are agreed across processes.
"""

from __future__ import annotations

import contextlib
import logging
import signal
import time
from pathlib import Path
from typing import Callable

import jax
import numpy as np

from skaterl.train import checkpoint as ckpt


class TrainingDiverged(RuntimeError):
    pass


class StopRequest:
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


def agree(*flags: bool) -> tuple[bool, ...]:
    """Each flag true on any process, the same on all: every process must save and stop at
    the same iteration (their clocks and signals differ; a process that leaves the loop early
    would leave the others waiting in a collective)."""
    if jax.process_count() == 1:
        return flags
    from jax.experimental import multihost_utils
    every = multihost_utils.process_allgather(np.array(flags))
    return tuple(bool(x) for x in np.any(every, axis=0))


def host(tree):
    """The first local device's copy of a pmapped (replicated) pytree, on the host."""
    return jax.tree.map(lambda x: np.asarray(x.addressable_data(0))[0], tree)


def local(tree):
    """This process's part of a pmapped pytree as numpy, leading axis = local devices
    (with several processes the arrays span devices this process cannot read)."""
    return jax.tree.map(lambda x: np.concatenate([np.asarray(s.data) for s in sorted(
        x.addressable_shards, key=lambda s: s.index[0].start or 0)]), tree)


class Checkpoints:
    """When to save: every `every_s` seconds of wall time, when a stop is requested, and after
    the last iteration; each process writes its own part (`checkpoint.save`)."""

    def __init__(self, folder: Path, meta: dict, every_s: float, keep: int):
        self.folder, self.meta, self.every_s, self.keep = folder, meta, every_s, keep
        self.last_save = time.monotonic()

    def after(self, iteration: int, carry, finished: bool, stop: bool) -> bool:
        """Saves if due; returns `stop` as all processes agree on it."""
        now = time.monotonic()
        stop, due = agree(stop, now - self.last_save >= self.every_s)
        if finished or stop or due:
            ckpt.save(self.folder, iteration, local(carry), self.meta, jax.process_index(),
                      keep=self.keep)
            self.last_save = now
        return stop


def loop(algo, carry, iteration: int, iterations: int, checkpoints: Checkpoints,
         progress_fn: Callable[[int, dict, object, float], None],
         stop_after: int | None = None, stop: StopRequest | None = None):
    """PPO iterations from `iteration` up to `iterations`; returns (carry, iteration).

    `progress_fn(iteration, metrics, carry, seconds)` follows every iteration (`seconds`: its
    own time); `stop_after` ends the call after that many iterations, as Ctrl-C would; `stop`,
    a caller's `StopRequest` already entered (one for several calls), else one of its own."""
    start = iteration
    with contextlib.nullcontext(stop) if stop is not None else StopRequest() as stop:
        while iteration < iterations:
            started = time.monotonic()
            carry_next, metrics = algo.iteration(carry)
            metrics = {k: float(v) for k, v in host(metrics).items()}
            seconds = time.monotonic() - started
            if not metrics.pop("finite"):
                raise TrainingDiverged(
                    f"non-finite loss or parameters at iteration {iteration + 1}; the run "
                    f"stopped and its last good checkpoint in {checkpoints.folder} is kept "
                    "(try a lower ppo.learning_rate or ppo.max_grad_norm)")
            carry, iteration = carry_next, iteration + 1
            progress_fn(iteration, metrics, carry, seconds)
            finished = iteration == iterations
            stopping = stop.requested or (stop_after is not None
                                          and iteration - start >= stop_after)
            if checkpoints.after(iteration, carry, finished, stopping) and not finished:
                break
    return carry, iteration
