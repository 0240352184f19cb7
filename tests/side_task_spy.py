"""A spy on the side tasks (core.side_process.SideTask) a module starts, for tests that count or inspect them."""


def spy_side_tasks(monkeypatch, module) -> list:
    """Every SideTask that `module` starts, in order: its SideTask name replaced by one that records them."""
    tasks: list = []
    real_task = module.SideTask

    def spy(*args):
        tasks.append(real_task(*args))
        return tasks[-1]

    monkeypatch.setattr(module, "SideTask", spy)
    return tasks
