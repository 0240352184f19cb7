"""The kinematic stage builds teeth that respect the fabrication thickness tau = 2 % of the bbox diagonal.

Judged by the realization's own rules (core.realize.teeth.repair_teeth / thin_reasons, run exactly
as core.realize.realization runs them: tau from the B-rep bounding box, no clearance): no tooth
narrower or shallower than tau, none nearer than tau to a third part's cone plane, no two teeth of
a pair nearer than tau.  Where no valid design exists without such teeth (the torus with 6
octahedral directions: four of its cone faces are too narrow inside the tube for a tooth with the
full margin), the result says so, and its thin teeth keep their sizes (only the wall to a third
part gets thinner).
"""

from __future__ import annotations

import numpy as np
import pytest

from core.kinematic_design.kinematic import KinematicResult, design_kinematic
from core.kinematic_design.search import pairs_rigid
from core.kinematic_design.teeth import DesignContext, batch_from_model, thin_teeth
from core.model.cones import cone_partition
from core.model.interface import InterfaceModel, PairInterface
from core.model.shape_probe import ShapeProbe
from core.realize.teeth import repair_teeth
from core.shapes import builtin_shape


@pytest.fixture(scope="module")
def solids():
    return {name: builtin_shape(name) for name in ("sphere", "torus")}


@pytest.fixture(scope="module")
def probes(solids):
    return {name: ShapeProbe.from_solid(s) for name, s in solids.items()}


def realize_thin(solid, model: InterfaceModel) -> tuple[list[dict], list[dict], float]:
    """(thin, dropped, tau) as the realization's tooth check reports them for this model."""
    diag = float(solid.bounding_box().diagonal)
    tau = 0.02 * diag
    part = cone_partition(model.directions, model.sphere.center)
    have = {(p.i, p.j): p for p in model.pairs}
    full = InterfaceModel(
        model.directions,
        model.sphere,
        [have.get((i, j)) or PairInterface(i, j, part.pair_normal(i, j), []) for i, j in part.pairs],
    )
    _, rep = repair_teeth(full, part, tau, 0.0, slab_margin=1e-4 * diag)
    return rep.thin, rep.dropped, tau


@pytest.mark.parametrize(
    "shape,directions,seeds", [("sphere", "tetra4", (0, 1)), ("sphere", "octa6", (0,)), ("torus", "tetra4", (0, 1, 2))]
)
def test_designs_have_no_thin_teeth(solids, probes, shape, directions, seeds):
    for seed in seeds:
        r = design_kinematic(probes[shape], directions, seed=seed)
        assert r.valid, r.reason
        thin, dropped, tau = realize_thin(solids[shape], r.model)
        assert thin == [], (seed, thin)
        assert dropped == []
        assert r.thin["teeth"] == 0 and r.thin["fallback"] is False and r.thin["pairs_relaxed_used"] == []
        assert r.margin >= 0.999 * tau * probes[shape].diagonal / float(solids[shape].bounding_box().diagonal)
        for p in r.model.pairs:
            for t in p.teeth:  # sizes by construction (the realization allows 2 % less)
                assert 2 * min(t.half_u, t.half_v) >= 1.0 * tau and t.depth >= 0.999 * tau
        # the record says it and survives JSON
        assert KinematicResult.from_dict(r.to_dict()).thin == r.thin


def test_thin_fallback_is_reported_and_keeps_sizes(solids, probes):
    """Torus, 6 octahedral directions: no valid design without relaxed margins (the pairs where a
    full-margin tooth fits cannot lock the motion), so the fallback is taken and said; it uses as few
    relaxed pairs as the lock needs, its thin teeth are thin only towards third parts, and the stage's
    own count agrees with the realization's."""
    r = design_kinematic(probes["torus"], "octa6", seed=0)
    assert r.valid, r.reason
    assert r.thin["fallback"] is True and r.thin["teeth"] > 0 and r.thin["pairs_relaxed_used"]
    assert "thinner than" in r.reason
    thin, dropped, tau = realize_thin(solids["torus"], r.model)
    assert len(thin) == r.thin["teeth"]
    assert dropped == []
    for t in thin:
        assert all(w.startswith("wall to a third part") for w in t["reasons"]), t
    # the pairs that keep the full margin cannot lock the motion on their own: the fallback was needed
    part = cone_partition(r.model.directions, r.model.sphere.center)
    ctx = DesignContext(probes["torus"], part, r.model.sphere, r.thin["tau"], n_arc_samples=3)
    relaxed = {tuple(p) for p in r.thin["pairs_relaxed"]}
    full = [f.index for f in ctx.frames if (f.i + 1, f.j + 1) not in relaxed]
    assert not pairs_rigid(ctx, full)
    assert pairs_rigid(ctx, [f.index for f in ctx.frames])
    # and it takes no more relaxed pairs than the lock needs: without any one of them the design's pairs flex
    index = {(f.i + 1, f.j + 1): f.index for f in ctx.frames}
    with_teeth = sorted({index[(p.i + 1, p.j + 1)] for p in r.model.pairs if p.teeth})
    assert pairs_rigid(ctx, with_teeth)
    used = [index[tuple(p)] for p in r.thin["pairs_relaxed_used"]]
    assert 0 < len(used) < len(relaxed)
    for q in used:
        assert not pairs_rigid(ctx, [p for p in with_teeth if p != q])
    # thin_teeth (the stage's copy of the rule) marks exactly the teeth the realization lists
    b = batch_from_model(ctx, r.model)
    mask = thin_teeth(ctx, b, r.thin["tau"])
    assert int(mask.sum()) == len(thin)


def test_thin_teeth_rule_catches_each_defect(probes):
    """thin_teeth flags a narrow, a shallow, a junction-hugging and a crowded tooth, and not a sound one."""
    r = design_kinematic(probes["sphere"], "tetra4", seed=0, grow=False)
    ctx = DesignContext(
        probes["sphere"],
        cone_partition(r.model.directions, r.model.sphere.center),
        r.model.sphere,
        r.thin["tau"],
        n_arc_samples=3,
    )
    b = batch_from_model(ctx, r.model)
    tau = r.thin["tau"]
    one = b.take([0])
    assert not thin_teeth(ctx, one, tau).any()
    narrow = one.take([0])
    narrow.half_v = np.array([0.45 * tau])
    shallow = one.take([0])
    shallow.depth = np.array([0.9 * tau])
    assert thin_teeth(ctx, narrow, tau).all() and thin_teeth(ctx, shallow, tau).all()
    wide = one.take([0])
    wide.half_u = np.array([5.0 * probes["sphere"].diagonal])  # reaches a third cone
    assert thin_teeth(ctx, wide, tau).all()
    crowd = one.take([0, 0])
    crowd.center = crowd.center.copy()
    crowd.center[1] += crowd.axis_u[1] * (2 * crowd.half_u[1] + 0.5 * tau)  # 0.5 tau beside its twin
    assert thin_teeth(ctx, crowd, tau).all()
    crowd.center[1] += crowd.axis_u[1] * tau  # now 1.5 tau apart
    assert not thin_teeth(ctx, crowd, tau).any()
