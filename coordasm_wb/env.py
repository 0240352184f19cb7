"""Find the project's virtual environment and make `core` (and build123d) importable inside FreeCAD.

FreeCAD embeds Debian's Python with Debian's numpy 1.24; build123d and our `core` need the venv's newer
packages.  So the venv's site-packages goes into `sys.path` after the Mod folders (ours must stay first:
`core` is a generic name) and before Debian's dist-packages (appended at the end, Debian's numpy wins and
build123d fails to import).  Which venv, in order:

1. the environment variable ``COORDASM_VENV``,
2. the preference ``VenvPath`` (user.cfg group ``Mod/CoordAsm``, works from a desktop icon),
3. the ``.venv/`` of the checkout this package lives in (the Mod folder may be a symlink: resolved).

Nothing here raises at start-up: problems end up as one clear message in the report view, and commands that
need `core` call `require_core()`, which raises `CoreUnavailable` with the same message.
"""

from __future__ import annotations

import importlib
import os
import site
import sys
from dataclasses import dataclass, field

ENV_VAR = "COORDASM_VENV"


class CoreUnavailable(RuntimeError):
    """The CoordAsm pipeline (`core`, build123d) cannot be imported in this FreeCAD."""


@dataclass
class EnvState:
    checkout: str
    venv: str | None = None
    venv_source: str = ""  # "environment", "preference" or "checkout"
    site_packages: str | None = None
    problems: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        return not self.problems


_STATE: EnvState | None = None


def checkout_dir() -> str:
    """The repository root this package belongs to (symlinks resolved)."""
    return os.path.dirname(os.path.dirname(os.path.realpath(__file__)))


def _preference_venv() -> str:
    try:
        from coordasm_wb import preferences

        return str(preferences.get("VenvPath") or "").strip()
    except ImportError:  # FreeCAD not importable: plain Python, no preference store
        return ""


def candidate_venv(checkout: str | None = None) -> tuple[str, str]:
    """(path, source) of the venv to use, by the precedence in the module docstring."""
    checkout = checkout or checkout_dir()
    env = os.environ.get(ENV_VAR, "").strip()
    if env:
        return os.path.expanduser(env), "environment variable " + ENV_VAR
    pref = _preference_venv()
    if pref:
        return os.path.expanduser(pref), "preference Mod/CoordAsm/VenvPath"
    return os.path.join(checkout, ".venv"), "checkout"


def venv_site_packages(venv: str) -> str:
    """site-packages of `venv` for the running Python's major.minor version."""
    return os.path.join(venv, "lib", f"python{sys.version_info.major}.{sys.version_info.minor}", "site-packages")


def _is_system_site(path: str) -> bool:
    base = os.path.basename(os.path.normpath(path))
    return base in ("dist-packages", "site-packages")


def insert_site_packages(sp: str) -> list[str]:
    """Put `sp` (and what its .pth files add) just before the first system site directory of sys.path.

    Returns the entries that were added.  Idempotent: an entry already present is not added twice.
    """
    if sp in sys.path:
        return []
    before = list(sys.path)
    site.addsitedir(sp)  # processes .pth files too (editable installs, distutils shim); appends at the end
    added = [p for p in sys.path if p not in before]
    for p in added:
        sys.path.remove(p)
    index = next((i for i, p in enumerate(sys.path) if _is_system_site(p)), len(sys.path))
    sys.path[index:index] = added
    return added


def check_core(checkout: str) -> str | None:
    """None if `import core` gives our package from `checkout`, else a message saying what was found."""
    try:
        core = importlib.import_module("core")
    except Exception as exc:  # an ImportError or a broken foreign package: report, never crash FreeCAD
        return f"cannot import the CoordAsm 'core' package ({type(exc).__name__}: {exc})"
    origin = os.path.realpath(getattr(core, "__file__", "") or "")
    if not getattr(core, "COORDASM_CORE", False) or not origin.startswith(os.path.realpath(checkout) + os.sep):
        return (
            f"a foreign package named 'core' shadows CoordAsm's (found {origin or 'a namespace package'}, "
            f"expected {os.path.join(checkout, 'core')}); remove it from the Python path or rename it"
        )
    return None


def setup(force: bool = False) -> EnvState:
    """Find the venv and extend sys.path once (FreeCAD start-up, from Init.py).  Never raises."""
    global _STATE
    if _STATE is not None and not force:
        return _STATE
    checkout = checkout_dir()
    state = EnvState(checkout=checkout)
    venv, source = candidate_venv(checkout)
    state.venv, state.venv_source = venv, source
    sp = venv_site_packages(venv)
    if not os.path.isdir(venv):
        state.problems.append(f"the Python environment {venv} (from the {source}) does not exist")
    elif not os.path.isdir(sp):
        state.problems.append(
            f"{venv} has no {os.path.relpath(sp, venv)}: it was not built with this FreeCAD's Python "
            f"{sys.version_info.major}.{sys.version_info.minor} (build it from /usr/bin/python3)"
        )
    else:
        state.site_packages = sp
        insert_site_packages(sp)
    if checkout not in [os.path.realpath(p) for p in sys.path if p]:
        # plain `import coordasm_wb` from another place (e.g. an editable install): make core importable
        sys.path.insert(0, checkout)
    if not state.problems:
        problem = check_core(checkout)
        if problem:
            state.problems.append(problem)
    _STATE = state
    return state


def fix_hint() -> str:
    return (
        "Run `make setup` in the CoordAsm checkout, or point the environment variable COORDASM_VENV or the "
        "preference Mod/CoordAsm/VenvPath (Edit > Preferences > CoordAsm) at a venv that has build123d."
    )


def report_message(state: EnvState) -> str:
    if state.ok:
        return f"CoordAsm: using the Python environment {state.venv} (from the {state.venv_source})\n"
    return "CoordAsm: " + "; ".join(state.problems) + ". " + fix_hint() + "\n"


def require_core():
    """The `core` module, or CoreUnavailable naming the problem and the fix."""
    state = setup()
    if not state.ok:
        raise CoreUnavailable(report_message(state).strip())
    try:
        importlib.import_module("build123d")
    except Exception as exc:
        raise CoreUnavailable(
            f"CoordAsm: build123d does not import from {state.site_packages} ({type(exc).__name__}: {exc}). "
            + fix_hint()
        ) from exc
    return importlib.import_module("core")


def require_stage(module: str, what: str):
    """Import one pipeline stage of `core` (e.g. 'core.pipeline'), or CoreUnavailable saying it is missing."""
    require_core()
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        if exc.name and (exc.name == module or module.startswith(exc.name + ".")):
            raise CoreUnavailable(
                f"CoordAsm: the {what} ({module}) is not part of this checkout yet; "
                f"update the checkout (git pull) and run `make setup`"
            ) from exc
        raise
