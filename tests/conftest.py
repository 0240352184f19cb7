"""Shared pytest set-up: deterministic property tests on CI, so a landing never hinges on a lucky draw."""

import os

from hypothesis import settings

settings.register_profile("ci", derandomize=True, deadline=None)
if os.environ.get("CI"):
    settings.load_profile("ci")


def spy_side_tasks(monkeypatch, module) -> list:
    """Every SideTask that `module` starts, in order: its SideTask name replaced by one that records them."""
    tasks: list = []
    real_task = module.SideTask

    def spy(*args):
        tasks.append(real_task(*args))
        return tasks[-1]

    monkeypatch.setattr(module, "SideTask", spy)
    return tasks
