"""Imports that build123d makes at import time but CoordAsm never needs, deferred until something calls them.

build123d 0.12's `build123d/__init__.py` imports `build123d.brep_from_stl`, whose first lines run
`from sklearn.cluster import DBSCAN` for its STL primitive detector (`detect_primitives`), which CoordAsm
does not call.  Importing scikit-learn loads scipy.stats too: about 1.7 s CPU of every `coordasm` run
(`python -X importtime -c "import build123d"`; docs/design.md section 17.4).

`defer_stl_clustering()` adds an import hook for that one module: while `build123d.brep_from_stl` executes,
`sklearn.cluster` is a placeholder whose `DBSCAN` is a function that imports the real scikit-learn and
builds the real `DBSCAN` when it is called.  The placeholder is removed as soon as the module has run, so
every other `import sklearn...` gets the real package, and build123d's STL detector keeps working (it only
calls `DBSCAN(...)`; tests/test_deferred_imports.py runs it).
"""

from __future__ import annotations

import importlib.abc
import importlib.machinery
import sys
import types
from typing import Any

HOOKED = "build123d.brep_from_stl"  # the module whose import is wrapped
DEFERRED = "sklearn.cluster"  # what it imports eagerly


def _dbscan(*args: Any, **kwargs: Any) -> Any:
    """sklearn.cluster.DBSCAN(*args, **kwargs), scikit-learn imported on this first call."""
    from sklearn.cluster import DBSCAN  # type: ignore[import-untyped]

    return DBSCAN(*args, **kwargs)


class _Placeholder(types.ModuleType):
    """`sklearn.cluster` while build123d.brep_from_stl runs: DBSCAN is _dbscan; any other name is read from
    the real module (imported then), so a future build123d that imports more from it still works."""

    def __getattr__(self, name: str) -> Any:
        if name.startswith("__"):
            raise AttributeError(name)
        if sys.modules.get(DEFERRED) is self:
            del sys.modules[DEFERRED]
        return getattr(importlib.import_module(DEFERRED), name)


class _DeferringLoader(importlib.abc.Loader):
    """The real loader of build123d.brep_from_stl, with the placeholder in sys.modules while it executes."""

    def __init__(self, inner: importlib.abc.Loader) -> None:
        self.inner = inner

    def create_module(self, spec):
        return self.inner.create_module(spec)

    def exec_module(self, module) -> None:
        if DEFERRED in sys.modules:  # scikit-learn is loaded already: nothing to save
            self.inner.exec_module(module)
            return
        placeholder = _Placeholder(DEFERRED)
        placeholder.DBSCAN = _dbscan  # type: ignore[attr-defined]
        sys.modules[DEFERRED] = placeholder
        try:
            self.inner.exec_module(module)
        finally:
            if sys.modules.get(DEFERRED) is placeholder:
                del sys.modules[DEFERRED]


class _Finder(importlib.abc.MetaPathFinder):
    """Finds build123d.brep_from_stl on the normal path and wraps its loader; every other name: None."""

    def find_spec(self, fullname, path, target=None):
        if fullname != HOOKED:
            return None
        spec = importlib.machinery.PathFinder.find_spec(fullname, path, target)
        if spec is None or spec.loader is None:
            return spec
        spec.loader = _DeferringLoader(spec.loader)
        return spec


def defer_stl_clustering() -> None:
    """Install the hook (once), unless build123d is imported already (then it is too late to matter)."""
    if HOOKED in sys.modules or any(isinstance(f, _Finder) for f in sys.meta_path):
        return
    sys.meta_path.insert(0, _Finder())
