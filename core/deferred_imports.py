"""Imports that build123d makes at import time but a CoordAsm design never uses, deferred until used.

build123d 0.12.0's `__init__` loads every exporter and importer it has: scikit-learn (brep_from_stl's STL
primitive detector), ezdxf and svgpathtools (the 2D exporters, the DXF and SVG importers), requests and
threejs_materials (exporters3d's online-order and glTF-material helpers), IPython's pretty printer
(`ShapeList.__str__`): about 1 s CPU of every `coordasm` process (docs/design.md section 19, "Floor").

`defer_build123d_imports()` (run by `import core`) adds one import hook, active only for that pinned version
(its dist-info beside the package) and only if build123d is not loaded yet:
- **Stand-ins** (`STAND_INS`): while one build123d module executes, each package it imports eagerly is a
  placeholder module in sys.modules; the names it takes from it are stand-ins that import the real package
  when called or used in isinstance.  The placeholders leave sys.modules as soon as that module has run,
  so every other import gets the real package.
- **An unloaded submodule** (`UNLOADED`): build123d.exporters (ExportSVG, ExportDXF) does not run while
  `build123d` executes; the names its star import would have bound are served by the package's
  `__getattr__` (PEP 562), which imports it on first use.  So are the placeholders and stand-ins that
  build123d's star imports copy into its namespace: `build123d.X` is the real object.
tests/test_deferred_imports.py checks the namespace against a plain build123d and runs each deferred path.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import sys
import types
from pathlib import Path
from typing import Any

PINNED = "0.12.0"  # the build123d whose import lines the tables below describe (requirements.txt)
PACKAGE = "build123d"
# build123d module -> {package it imports eagerly: the names it takes from it (none: `import package`)}
STAND_INS: dict[str, dict[str, tuple[str, ...]]] = {
    "build123d.brep_from_stl": {"sklearn.cluster": ("DBSCAN",)},
    "build123d.importers": {"svgpathtools": ()},
    "build123d.import_dxf": {
        "ezdxf": (),
        "ezdxf.entities": ("DXFGraphic",),
        "ezdxf.entities.boundary_paths": (
            "ArcEdge",
            "EdgePath",
            "EllipseEdge",
            "LineEdge",
            "PolylinePath",
            "SplineEdge",
        ),
    },
    "build123d.exporters3d": {"requests": (), "threejs_materials": ("PbrProperties", "inject_materials")},
    "build123d.topology.shape_core": {"IPython.lib.pretty": ("RepresentationPrinter", "pretty")},
}
# uses ezdxf and svgpathtools at module level (a type alias, default arguments): not run until used
UNLOADED = "build123d.exporters"


def _real_module(name: str) -> types.ModuleType:
    """The real module `name`, imported now if only a placeholder of it (or of a parent) was in sys.modules."""
    parts = name.split(".")
    for prefix in (".".join(parts[:i]) for i in range(1, len(parts) + 1)):
        if isinstance(sys.modules.get(prefix), _Placeholder):
            del sys.modules[prefix]
    return importlib.import_module(name)


class _StandIn(type):
    """A name taken from a deferred package: calling it or isinstance against it imports the package."""

    _origin: tuple[str, str]

    def real(cls) -> Any:
        module, name = cls._origin
        return getattr(_real_module(module), name)

    def __call__(cls, *args: Any, **kwargs: Any) -> Any:
        return cls.real()(*args, **kwargs)

    def __instancecheck__(cls, obj: Any) -> bool:
        return isinstance(obj, cls.real())

    def __subclasscheck__(cls, sub: type) -> bool:
        return issubclass(sub, cls.real())


def _stand_in(module: str, name: str) -> _StandIn:
    return _StandIn(name, (), {"_origin": (module, name), "__module__": module})


class _Placeholder(types.ModuleType):
    """A deferred package in sys.modules while one build123d module runs.  Its declared names are
    stand-ins; any other name is read from the real package (imported then), so a module that takes more
    from it than STAND_INS says still works, only without the saving."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        return getattr(_real_module(self.__name__), name)


def _placeholder(module: str, names: tuple[str, ...]) -> _Placeholder:
    placeholder = _Placeholder(module)
    for name in names:
        setattr(placeholder, name, _stand_in(module, name))
    return placeholder


class _Unloaded(types.ModuleType):
    """build123d.exporters while `build123d/__init__` runs: its star import binds nothing."""

    __all__: list[str] = []


def _with_placeholders(placeholders: dict[str, types.ModuleType], run: Any) -> None:
    """run() with the placeholders in sys.modules (those already loaded for real are kept), then without."""
    placed = {name: p for name, p in placeholders.items() if name not in sys.modules}
    sys.modules.update(placed)
    try:
        run()
    finally:
        for name, p in placed.items():
            if sys.modules.get(name) is p:
                del sys.modules[name]


def _star_names(module: types.ModuleType) -> list[str]:
    """The names `from module import *` binds."""
    return list(getattr(module, "__all__", [n for n in vars(module) if not n.startswith("_")]))


def _install_getattr(package: types.ModuleType) -> None:
    """Move the stand-ins and placeholders out of the package's namespace: its __getattr__ serves the real
    objects, and the names build123d.exporters' star import would have bound (added without overriding:
    every name it shares with the namespace is the same object in build123d 0.12, a test checks it)."""
    namespace = vars(package)
    lazy = {n: v for n, v in namespace.items() if isinstance(v, (_StandIn, _Placeholder))}
    for name in lazy:
        del namespace[name]
    unloaded = [UNLOADED]

    def __getattr__(name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(f"module {PACKAGE!r} has no attribute {name!r}")
        if name in lazy:
            deferred = lazy.pop(name)
            value = deferred.real() if isinstance(deferred, _StandIn) else _real_module(deferred.__name__)
            namespace[name] = value
            return value
        if unloaded:  # once: bind what `from build123d.exporters import *` would have bound
            exporters = importlib.import_module(unloaded.pop())
            for star in _star_names(exporters):
                namespace.setdefault(star, getattr(exporters, star))
        if name in namespace:
            return namespace[name]
        raise AttributeError(f"module {PACKAGE!r} has no attribute {name!r}")

    package.__getattr__ = __getattr__  # type: ignore[attr-defined]


class _DeferringLoader(importlib.abc.Loader):
    """The real loader of a hooked module, run with its deferred packages as placeholders."""

    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module) -> None:
        module.__loader__ = module.__spec__.loader = self.inner  # the module sees its own loader (resources)
        if module.__name__ == PACKAGE:
            _with_placeholders({UNLOADED: _Unloaded(UNLOADED)}, lambda: self.inner.exec_module(module))
            _install_getattr(module)
            return
        placeholders = {p: _placeholder(p, names) for p, names in STAND_INS[module.__name__].items()}
        _with_placeholders(placeholders, lambda: self.inner.exec_module(module))


def _is_pinned(spec: importlib.machinery.ModuleSpec) -> bool:
    """Is the build123d found the pinned version (its pip dist-info beside the package)?"""
    if spec.origin is None:
        return False
    return (Path(spec.origin).parents[1] / f"{PACKAGE}-{PINNED}.dist-info").is_dir()


class _Finder(importlib.abc.MetaPathFinder):
    """Finds the hooked modules on the normal path and wraps their loaders; every other name: None."""

    active = False  # set when the build123d found is the pinned one

    def find_spec(self, fullname, path, target=None):
        if fullname != PACKAGE and (fullname not in STAND_INS or not self.active):
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path, target)
        if spec is None or spec.loader is None:
            return spec
        if fullname == PACKAGE:
            self.active = _is_pinned(spec)
            if not self.active:
                return spec
        spec.loader = _DeferringLoader(spec.loader)
        return spec


def defer_build123d_imports() -> None:
    """Install the hook (once), unless build123d is imported already (then it is too late to matter)."""
    if PACKAGE in sys.modules or any(isinstance(f, _Finder) for f in sys.meta_path):
        return
    sys.meta_path.insert(0, _Finder())
