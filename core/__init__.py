"""CoordAsm core: design and verify coordinate-motion assemblies.  Never imports FreeCAD.

The public entry points import their stage lazily, so `import core` stays cheap:

* `core.verify(parts, directions=None, gap=0.0)`: Algorithm 1 on B-rep parts or files.
* `core.design_kinematic(shape, directions, ...)`: the contact-face model (kinematic stage).
* `core.design(shape, directions, ...)`: the whole pipeline, down to exported B-rep parts.
* `core.design([member, member, ...], directions=None, ...)`: a joint of 2-6 members (Solids, core.joints.Member
  or STEP files), one part per member; directions default to the member axes (core.joints).
* `core.stability(parts, directions=None, up=(0, 0, 1), ...)`: does the assembly hold under its weight.
* `core.explore(shape, parts=K, out=DIR, budget=N, ...)`: many designs on Dask, ranked (core.explore).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from core.errors import InputError  # noqa: F401  (the API's bad-input error: `except core.InputError`)
from core.deferred_imports import defer_build123d_imports

defer_build123d_imports()  # build123d's eager imports a design never uses (sklearn, ezdxf, svgpathtools, ...)

if TYPE_CHECKING:  # the stages load OCCT: imported where called
    from core.kinematic_design.kinematic import KinematicResult
    from core.kinematics.motion import MotionReport
    from core.physics.stability import StabilityReport
    from core.pipeline import DesignResult

__version__ = "0.1.0"
COORDASM_CORE = True  # marker so the FreeCAD side can tell our `core` from a foreign one


def verify(*args: Any, **kwargs: Any) -> MotionReport:
    """core.verifier.verify (its docstring has the arguments)."""
    from core.verifier import verify as _verify

    return _verify(*args, **kwargs)


def design_kinematic(*args: Any, **kwargs: Any) -> KinematicResult:
    """core.kinematic_design.kinematic.design_kinematic."""
    from core.kinematic_design.kinematic import design_kinematic as _design_kinematic

    return _design_kinematic(*args, **kwargs)


def design(*args: Any, **kwargs: Any) -> DesignResult:
    """core.pipeline.design, or core.joints.design.design_members for a list of members or a gallery joint's
    name given without directions, preset or part count (as `coordasm design joint_l` takes it)."""
    shape = args[0] if args else kwargs.get("shape")
    if isinstance(shape, (list, tuple)):  # a list of members: one part per member
        from core.joints.design import design_members

        if not args:
            kwargs["members"] = kwargs.pop("shape")
        return design_members(*args, **kwargs)
    if len(args) < 2 and all(kwargs.get(k) is None for k in ("directions", "preset", "parts")):
        from core.joints.gallery import GALLERY, names_gallery_joint

        if names_gallery_joint(shape):
            from core.joints.design import design_members

            kwargs.pop("shape", None)
            return design_members(GALLERY[str(shape)](), **kwargs)
    from core.pipeline import design as _design

    return _design(*args, **kwargs)


def stability(*args: Any, **kwargs: Any) -> StabilityReport:
    """core.physics.stability.stability."""
    from core.physics.stability import stability as _stability

    return _stability(*args, **kwargs)


def __getattr__(name: str) -> Any:
    # `core.explore` is a package and, called, its explore(): importing it here keeps `import core` cheap
    if name == "explore":
        import importlib

        return importlib.import_module("core.explore")
    raise AttributeError(f"module 'core' has no attribute {name!r}")
