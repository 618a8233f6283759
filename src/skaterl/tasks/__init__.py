"""Tasks: each a `Task` declaration in its own file (`walk`, `skate`), found by name here.

`task_class(name)` gives the declaration (JAX-free: the deploy runner reads it too); `make`
runs it as a Brax environment (`tasks.base.LeggedTask`). A new task is one `Task` subclass
plus `register(cls)`. The built-in declarations load on first use.
"""

from __future__ import annotations

import importlib

_BUILT_IN = {"walk": ("skaterl.tasks.walk", "Walk"), "skate": ("skaterl.tasks.skate", "Skate")}
TASKS = tuple(_BUILT_IN)
_REGISTERED: dict[str, type] = {}


def register(cls) -> type:
    """Makes the `Task` subclass `cls` available by its `name` (usable as a decorator)."""
    name = getattr(cls, "name", None)
    if not isinstance(name, str) or not name:
        raise ValueError(f"task class {cls.__name__} needs a non-empty string `name`")
    if name in _BUILT_IN:
        raise ValueError(f"task name {name!r} is taken by a built-in task")
    _REGISTERED[name] = cls
    return cls


def names() -> tuple[str, ...]:
    return TASKS + tuple(_REGISTERED)


def task_class(name: str):
    """The `Task` declaration registered as `name`."""
    if name in _REGISTERED:
        return _REGISTERED[name]
    if name not in _BUILT_IN:
        raise ValueError(f"unknown task {name!r}; choose one of {', '.join(names())}")
    module, cls = _BUILT_IN[name]
    return getattr(importlib.import_module(module), cls)


def default_config(name: str):
    return task_class(name).default_config()


def make(name: str, config=None, backend: str = "cpu", **backend_options):
    """`make("skate", backend="cpu")`: a Brax `Env` running the named task."""
    importlib.import_module("skaterl.sim")   # first: quiets mujoco.mjx's import before Brax's
    from skaterl.tasks.base import LeggedTask
    return LeggedTask(task_class(name), config, backend, **backend_options)


__all__ = ["TASKS", "default_config", "make", "names", "register", "task_class"]
