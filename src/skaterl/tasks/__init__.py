"""Tasks: `walk` (joystick walking) and `skate` (push skateboarding), Brax environments."""

from __future__ import annotations

from skaterl.tasks.base import LeggedTask
from skaterl.tasks.skate import Skate
from skaterl.tasks.walk import Walk

TASKS: dict[str, type[LeggedTask]] = {"walk": Walk, "skate": Skate}


def task_class(name: str) -> type[LeggedTask]:
    if name not in TASKS:
        raise ValueError(f"unknown task {name!r}; choose one of {', '.join(TASKS)}")
    return TASKS[name]


def default_config(name: str):
    return task_class(name).default_config()


def make(name: str, config=None, backend: str = "cpu", **backend_options) -> LeggedTask:
    """`make("skate", backend="cpu")`: a Brax `Env` for the named task."""
    return task_class(name)(config, backend, **backend_options)


__all__ = ["TASKS", "LeggedTask", "Skate", "Walk", "default_config", "make", "task_class"]
