"""Tasks: `walk` (joystick walking) and `skate` (push skateboarding), Brax environments.

The task classes load on first use, so `skaterl.tasks.frames` (shared with the JAX-free deploy
runner) can be imported without JAX.
"""

from __future__ import annotations

import importlib

TASKS = ("walk", "skate")
_CLASSES = {"walk": ("skaterl.tasks.walk", "Walk"), "skate": ("skaterl.tasks.skate", "Skate")}


def task_class(name: str):
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; choose one of {', '.join(TASKS)}")
    importlib.import_module("skaterl.sim")   # first: quiets mujoco.mjx's import before Brax's
    module, cls = _CLASSES[name]
    return getattr(importlib.import_module(module), cls)


def default_config(name: str):
    return task_class(name).default_config()


def make(name: str, config=None, backend: str = "cpu", **backend_options):
    """`make("skate", backend="cpu")`: a Brax `Env` for the named task."""
    return task_class(name)(config, backend, **backend_options)


__all__ = ["TASKS", "default_config", "make", "task_class"]
