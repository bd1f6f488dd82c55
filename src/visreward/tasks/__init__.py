"""Tasks: env factories, oracle measures and rewards, cameras, scripted experts."""

from __future__ import annotations

from visreward.registry import Registry
from visreward.tasks.base import (
    EPISODE_STEPS,
    SUCCESS_WINDOW,
    Expert,
    GoalMarker,
    Task,
    episode_length,
    episode_success,
)
from visreward.tasks.camera import IMAGE_SIZE, CameraSpec

TASKS: Registry[Task] = Registry("task")


def register_task(task: Task, *, overwrite: bool = False) -> None:
    """Add a task of your own (see the README's "Your own task")."""
    TASKS.register(task.name, task, overwrite=overwrite)


def get_task(name: str, threshold: float | None = None) -> Task:
    """The registered task ``name``; ``threshold`` overrides its success threshold."""
    task = TASKS.get(name)
    return task if threshold is None else task.with_threshold(threshold)


def _register_builtin() -> None:
    from visreward.tasks.builtin import BUILTIN_TASKS

    for t in BUILTIN_TASKS:
        register_task(t)


_register_builtin()

__all__ = [
    "EPISODE_STEPS",
    "IMAGE_SIZE",
    "SUCCESS_WINDOW",
    "TASKS",
    "CameraSpec",
    "Expert",
    "GoalMarker",
    "Task",
    "episode_length",
    "episode_success",
    "get_task",
    "register_task",
]
