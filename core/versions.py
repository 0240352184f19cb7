"""Versions of CoordAsm and of the packages its results depend on, recorded in design.json."""

from __future__ import annotations

from importlib.metadata import PackageNotFoundError, version

# record key -> distribution name, in record order
PACKAGES = {
    "build123d": "build123d",
    "OCP": "cadquery-ocp",
    "numpy": "numpy",
    "scipy": "scipy",
    "cadquery": "cadquery",
    "trimesh": "trimesh",
    "fast_simplification": "fast_simplification",
}


def versions(keys=tuple(PACKAGES)) -> dict[str, str]:
    """{"coordasm": version, key: version or "not installed"} for the given PACKAGES keys, in that order."""
    import core

    out = {"coordasm": core.__version__}
    for key in keys:
        try:
            out[key] = version(PACKAGES[key])
        except PackageNotFoundError:
            out[key] = "not installed"
    return out
