"""The split with clearance, made here or in a side process while the parent makes the nominal split
(docs/design.md 17.25).

The split with clearance needs the model only: the nominal split's results (its islands, the tiling) are
applied to its pieces afterwards (part_steps.apply_clearance).  So it is started in a forked child
(core.side_process.SideTask: the cone route's booleans are serial, core.realize.booleans, so the child can run
them) as soon as the model stands, and taken when the nominal split left that model as it was; a dihedral
repair or a moved centre makes a new model, and the parent then splits as before.  The pieces cross the
pipe as one binary B-rep (core.geometry.brep_bytes); their facts (BRepCheck, volume) by position.
"""

from __future__ import annotations

import build123d as bd
from OCP.BRepCheck import BRepCheck_Analyzer

from core.geometry.brep_bytes import from_bytes, to_bytes
from core.model.cones import ConePartition
from core.model.interface import InterfaceModel
from core.realize.booleans import BooleanFailure, volume
from core.realize.context import RealizationError, RealizeContext
from core.realize.split_steps import split_shape
from core.side_process import SideTask


def clearance_split(
    shape: bd.Solid,
    model: InterfaceModel,
    part: ConePartition,
    lo,
    hi,
    clearance: float,
    diag: float,
    corner: float = 0.0,
) -> tuple[list[bd.Compound], list, list[dict], dict[int, dict]]:
    """The split with every mating plane moved back by clearance / 2, retried like the nominal one
    when OCCT silently loses a part (torus K = 6: the general fuse left two parts empty): one
    general fuse, then Commons, then Commons with a fuzzy value far below the clearance.  The
    centre is never moved here: these parts must match the nominal ones.  Also returns
    {hash(solid): {"valid", "volume"}} of the pieces' solids, for the tiling check (BRepCheck once)."""
    attempts: list[dict] = []
    for method, fuzzy in (("general_fuse", 0.0), ("common", 0.0), ("common", min(1e-4 * diag, 0.05 * clearance))):
        try:
            pieces, planes = split_shape(shape, model, part, lo, hi, clearance, method, fuzzy, corner)
        except BooleanFailure as exc:
            attempts.append({"method": method, "fuzzy": fuzzy, "ok": False, "reason": str(exc)})
            continue
        empty = [i + 1 for i, c in enumerate(pieces) if not c.solids()]
        checked = {
            hash(s): {"valid": bool(BRepCheck_Analyzer(s.wrapped).IsValid())} for c in pieces for s in c.solids()
        }
        valid = all(f["valid"] for f in checked.values())
        attempts.append(
            {"method": method, "fuzzy": fuzzy, "ok": not empty and valid, "empty_parts": empty, "valid": valid}
        )
        if not empty and valid:
            for c in pieces:
                for s in c.solids():
                    checked[hash(s)]["volume"] = volume(s)
            return pieces, planes, attempts, checked
    raise RealizationError(
        f"the split with clearance {clearance} mm failed {len(attempts)} times (empty or invalid parts): {attempts[-1]}"
    )


def _split_here(shape, model, part, lo, hi, clearance: float, diag: float, corner: float) -> tuple:
    """clearance_split in the child, its pieces as bytes: (blob, solids per piece, planes, attempts, facts)."""
    pieces, planes, attempts, checked = clearance_split(shape, model, part, lo, hi, clearance, diag, corner)
    solids = [c.solids() for c in pieces]
    facts = [checked[hash(s)] for ss in solids for s in ss]
    return to_bytes([s for ss in solids for s in ss]), [len(ss) for ss in solids], planes, attempts, facts


class ClearanceAhead:
    """The clearance split of ctx's model, started in a child; pieces_for(ctx) takes it."""

    def __init__(self, ctx: RealizeContext):
        self.model, self.part = ctx.model, ctx.part
        args = (ctx.shape, ctx.model, ctx.part, ctx.lo - ctx.pad, ctx.hi + ctx.pad, ctx.opts.clearance, ctx.diag)
        self.task: SideTask | None = SideTask(_split_here, *args, ctx.opts.tooth_corner)

    def pieces_for(self, ctx: RealizeContext) -> tuple | None:
        """clearance_split's (pieces, planes, attempts, checked) when ctx's model is the one split here,
        else None (the caller splits); an error of the split is raised here, as the serial split raises it."""
        task, self.task = self.task, None
        if task is None or ctx.model is not self.model or ctx.part is not self.part:
            if task is not None:
                task.cancel()
            return None
        blob, counts, planes, attempts, facts = task.result()
        solids = from_bytes(blob)
        pieces, at = [], 0
        for n in counts:
            pieces.append(bd.Compound(solids[at : at + n]))
            at += n
        return pieces, planes, attempts, {hash(s): f for s, f in zip(solids, facts)}

    def cancel(self) -> None:
        """Stop the child: the realization ended before its clearance stage."""
        if self.task is not None:
            self.task.cancel()
            self.task = None
