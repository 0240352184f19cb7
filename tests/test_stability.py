"""core.stability against answers computed by hand, on build123d boxes (exact planar contacts).

The second formulation of mu* (a second-order cone solved by Clarabel, bisection on feasibility) shares
only the equilibrium rows with the LP; the cone, the solver and the search are its own.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
import scipy.sparse as sp

import core
from core.errors import InputError
from core.io.export import labelled_parts, write_step
from core.physics.equilibrium import force_system, with_friction
from core.physics.tilt import numeric_margin

from assemblies import box, three_part


def tilted_up(deg: float, towards=(1.0, 0.0, 0.0)) -> np.ndarray:
    """+z tilted by deg towards `towards` (a unit vector in the xy plane)."""
    a = np.radians(deg)
    return np.cos(a) * np.array([0.0, 0, 1]) + np.sin(a) * np.asarray(towards, float)


def incline():
    base = box((-50, -50, -10), (50, 50, 0))
    block = box((-10, -10, 0), (10, 10, 10))
    return [base, block]


def cabinet_and_drawer(gap: float = 0.0):
    """Cabinet 100 x 60 x 60 with a 90 x 40 x 40 cavity open at +x; the drawer fills it, less `gap` above
    and on both sides (it rests on the cavity's floor and against its back)."""
    cab = box((-50, -30, -30), (50, 30, 30)).cut(box((-40, -20, -20), (50, 20, 20))).solids()[0]
    drawer = box((-40, -20 + gap, -20), (50, 20 - gap, 20 - gap))
    return [cab, drawer]


DRAWER_DIRS = [[0.0, 0, 0], [1.0, 0, 0]]


# ------------------------------------------------------------------------------------------ by hand


@pytest.mark.parametrize("theta", [10.0, 25.0, 40.0])
def test_block_on_incline_needs_tan_theta(theta):
    # tilting up by theta is the same as tilting the incline: mu* = tan(theta)
    r = core.stability(incline(), held=[0], up=tilted_up(theta))
    assert r.min_friction == pytest.approx(np.tan(np.radians(theta)), rel=0.01)
    assert r.min_friction >= np.tan(np.radians(theta)) * (1 - 1e-3)  # feasible in the true cone: never below
    assert r.stable_without_friction is False
    assert r.holds == bool(np.tan(np.radians(theta)) <= 0.4)
    assert json.loads(json.dumps(r.to_dict(), allow_nan=False))["min_friction"] == pytest.approx(r.min_friction)


def test_block_on_level_floor_is_stable_without_friction():
    r = core.stability([box((-10, -10, 0), (10, 10, 10))], ground=True)
    assert r.stable_without_friction and r.min_friction == 0.0 and r.holds
    (pair,) = r.contact_forces
    assert pair["labels"][1] == "floor"
    assert pair["force_on_first"] == pytest.approx([0, 0, 4000.0])  # the block's weight, 20 x 20 x 10
    assert r.tilt_margin_deg == 0.0  # a frictionless floor that tilts lets it slide


def test_drawer_in_held_cabinet_is_stable_without_friction():
    r = core.stability(cabinet_and_drawer(), directions=DRAWER_DIRS)
    assert r.motion_unique and r.energy_slope == 0.0
    assert r.stable_without_friction and r.checks["equilibrium_lp_stable"] and r.min_friction == 0.0
    assert r.tilt_margin_deg == pytest.approx(0.0, abs=1e-9)  # neutral: any tilt towards +x pulls it out
    force = np.sum([p["force_on_first"] for p in r.contact_forces], axis=0)
    assert force == pytest.approx([0, 0, -90 * 40 * 40])  # the drawer pushes down on the cabinet with its weight


@pytest.mark.parametrize("tilt", [8.0, 20.0])
def test_tipped_drawer_with_gaps_needs_tan_tilt(tilt):
    g = 0.5
    r = core.stability(cabinet_and_drawer(g), directions=DRAWER_DIRS, up=tilted_up(tilt, (-1, 0, 0)), gap=g)
    assert r.motion_unique and not r.stable_without_friction
    assert r.min_friction == pytest.approx(np.tan(np.radians(tilt)), rel=0.01)
    # only the cavity floor carries force: the faces with the gap above and beside stay open
    (pair,) = r.contact_forces
    assert all(p[2] == pytest.approx(-20.0) for p in pair["carrying_points"])
    # energy slope by hand: weight 89 x 39 x 39.5 mm^3 times the drawer's up-speed -sin(tilt)
    assert r.energy_slope == pytest.approx(-90 * 39 * 39.5 * np.sin(np.radians(tilt)), rel=1e-9)
    assert r.tilt_margin_deg == pytest.approx(-tilt, abs=1e-9)
    assert r.checks["tilt_margin_confirmed_by_lp"]
    assert numeric_margin(r.setting, _mass_velocity(r)) == pytest.approx(-tilt, abs=0.3)


def _mass_velocity(r) -> np.ndarray:
    s = r.setting
    return (s.mass[:, None] * r.motion[:, :3])[s.free].sum(axis=0)


def test_settling_removes_self_stress():
    """Zero clearance: with every contact allowed, opposite faces squeeze the drawer and a tiny mu 'holds'
    a drawer tipped by 20 degrees; on the settled contacts it needs tan(20)."""
    r = core.stability(cabinet_and_drawer(), directions=DRAWER_DIRS, up=tilted_up(20.0, (-1, 0, 0)))
    assert with_friction(force_system(r.setting), 0.02) is not None  # squeezing
    assert r.min_friction == pytest.approx(np.tan(np.radians(20.0)), rel=0.01)


def test_slope_gentler_than_the_settling_penalty_still_settles():
    """A drawer with 0.5 mm of play behind and beside it, tipped back by 2e-5 rad: gravity pulls it back by
    2e-5 of its weight per mm, less than the settling's L1 penalty (1e-4).  Without friction it slides
    onto the back wall, which then carries W sin(a) and the floor W cos(a) (by hand), so mu* = 0.  (The
    penalised settling alone kept it in front, where only friction, mu* = tan(a), could hold it.)"""
    gap, a = 0.5, 2e-5
    cab, _ = cabinet_and_drawer()
    drawer = box((-40 + gap, -20 + gap, -20), (50, 20 - gap, 20 - gap))
    up = np.array([np.sin(a), 0.0, np.cos(a)])
    r = core.stability([cab, drawer], directions=DRAWER_DIRS, up=up, gap=gap)
    assert r.min_friction == 0.0 and r.holds
    pc, idx = r.setting.contacts, r.force_index
    normals = pc.normals[idx]
    on_drawer = np.where(pc.part_i[idx] == 0, 1.0, -1.0) * r.forces.normal  # body 0: the drawer
    assert (on_drawer[:, None] * normals).sum(axis=0) == pytest.approx(up, abs=1e-9)
    back = np.abs(normals[:, 0]) > 0.5
    assert r.forces.normal[back].sum() == pytest.approx(np.sin(a), rel=1e-6)
    assert r.forces.normal[~back].sum() == pytest.approx(np.cos(a), rel=1e-9)


@pytest.mark.parametrize("layout", ["across", "along"])
def test_two_blocks_sliding_at_once_need_tan_theta(layout):
    """Two free blocks on one held incline, side by side across the slope or one behind the other along it:
    both slide at once, each still rests on the incline after settling, and mu* = tan(theta) (by hand:
    each block's weight splits into m g sin(theta) along the slope and m g cos(theta) into it)."""
    theta = 25.0
    if layout == "across":
        blocks = [box((-10, -20, 0), (10, 0, 10)), box((-10, 0, 0), (10, 20, 10))]
    else:
        blocks = [box((-20, -10, 0), (0, 10, 10)), box((0, -10, 0), (20, 10, 10))]
    r = core.stability([box((-50, -50, -10), (50, 50, 0))] + blocks, held=[0], up=tilted_up(theta))
    assert r.min_friction == pytest.approx(np.tan(np.radians(theta)), rel=0.01)
    load = {tuple(sorted(p["pair"])): p["normal_force"] for p in r.contact_forces}
    for k in (2, 3):  # each block presses on the incline with m g cos(theta), m = 20 x 20 x 10
        assert load[(1, k)] == pytest.approx(4000.0 * np.cos(np.radians(theta)), rel=0.02)


def test_nested_drawers_sliding_out_together_need_tan_tilt():
    """A chain: drawer 2 inside drawer 1 inside a held cabinet, gaps above and beside each, tipped so that both
    slide out at once (drawer 2 twice as fast).  By hand: mu* = tan(tilt); drawer 2 presses on drawer 1's floor
    with its own weight times cos(tilt), drawer 1 on the cabinet's with both weights."""
    g, tilt = 0.5, 8.0
    cab = box((-50, -30, -30), (50, 30, 30)).cut(box((-40, -20, -20), (50, 20, 20))).solids()[0]
    d1 = box((-40, -20 + g, -20), (50, 20 - g, 20 - g)).cut(box((-30, -10, -10), (50, 10, 10))).solids()[0]
    d2 = box((-30, -10 + g, -10), (50, 10 - g, 10 - g))
    r = core.stability(
        [cab, d1, d2], directions=[[0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]], up=tilted_up(tilt, (-1, 0, 0)), gap=g
    )
    assert r.min_friction == pytest.approx(np.tan(np.radians(tilt)), rel=0.01)
    assert not r.checks["settled_state_unbalanced"]
    v2 = 80 * (20 - 2 * g) * (20 - g)
    v1 = 90 * (40 - 2 * g) * (40 - g) - 80 * 20 * 20
    load = {tuple(p["pair"]): p["normal_force"] for p in r.contact_forces}
    assert load == pytest.approx(
        {(1, 2): (v1 + v2) * np.cos(np.radians(tilt)), (2, 3): v2 * np.cos(np.radians(tilt))}, rel=1e-3
    )


def test_long_peg_chain_hits_the_racking_limit():
    """bench/bench_stability.py's chain of pegs in offset blind holes, gravity 100 degrees from the hole axis
    (it pulls them sideways and out).  Up to 6 parts each peg needs tan(10 deg) (by hand: the sideways part
    of the weight it and its passengers carry presses one wall, the outward part is friction on it).  From 7
    parts on, the friction of the carried pegs twists their carrier more than one wall can take: the
    settled state (no rotation: racking leaves the potential energy unchanged) cannot balance it even with
    unlimited friction, while all the contacts together can.  mu* is then null and the report says why."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
    import bench_stability as chain
    from core.physics.stability import analyse_setting, verdict_line

    a = np.radians(100.0)
    up = (np.sin(a), 0.0, np.cos(a))
    for k, racks in ((4, False), (7, True)):
        r = analyse_setting(chain.chain_setting(2, up, k), chain.directions(k), 0.4, [str(n) for n in range(k)])
        assert r.checks["settled_state_unbalanced"] is racks
        if racks:
            assert r.min_friction is None and "racking" in verdict_line(r.to_dict())
            assert with_friction(force_system(r.setting), None) is not None
        else:
            assert r.min_friction == pytest.approx(np.tan(np.radians(10.0)), rel=0.01)


def test_square_peg_play_is_2g_over_l():
    g, depth, side = 0.25, 8.0, 20.0  # a short wide peg: tilting (2g/L) beats twisting (2g/side)
    block = (
        box((-30, -30, -20), (30, 30, -20 + 5 + depth))
        .cut(box((-side / 2 - g, -side / 2 - g, -15), (side / 2 + g, side / 2 + g, 0)))
        .solids()[0]
    )
    peg = box((-side / 2, -side / 2, -15), (side / 2, side / 2, 5))
    r = core.stability([block, peg], directions=[[0, 0, 0], [0, 0, 1]], gap=g)
    (pp,) = r.play
    tilt = np.degrees(2 * g / depth)
    assert pp.rotation_about_xyz_deg[0] == pytest.approx(tilt, rel=1e-3)
    assert pp.rotation_about_xyz_deg[1] == pytest.approx(tilt, rel=1e-3)
    assert pp.rotation_about_xyz_deg[2] == pytest.approx(np.degrees(2 * g / side), rel=1e-3)
    # x and y tilts are limited by different wall pairs: about the diagonal both add up
    assert pp.rotation_deg == pytest.approx(np.sqrt(2) * tilt, rel=1e-3)
    assert pp.translation_mm == pytest.approx(np.sqrt(2) * g, rel=1e-6)  # across the insertion axis
    assert r.stable_without_friction and r.energy_slope == pytest.approx(20 * 20 * 20)


def test_two_part_energy_slope_from_volumes():
    """Both parts move (world-frame directions), the assembly stands on the floor: dU/dlambda =
    up . (V_cab d_cab + V_drawer d_drawer) with V_cab = 100*60*60 - 90*40*40, V_drawer = 90*40*40."""
    dirs = [[-1.0, 0, 0.5], [1.0, 0, 0.5]]
    up = tilted_up(20.0)
    v_cab, v_drawer = 100 * 60 * 60 - 90 * 40 * 40, 90 * 40 * 40
    hand = up @ (v_cab * np.array(dirs[0]) + v_drawer * np.array(dirs[1]))
    r = core.stability(cabinet_and_drawer(), directions=dirs, up=up, density=2.0)
    assert r.ground and r.energy_slope == pytest.approx(2.0 * hand, rel=1e-9)
    held = core.stability(cabinet_and_drawer(), directions=[[0, 0, 0], [1, 0, 0]], up=up)
    assert held.energy_slope == pytest.approx(v_drawer * up[0], rel=1e-9)


def test_closed_form_tilt_margin_matches_bisection():
    s = core.stability(cabinet_and_drawer(0.5), directions=DRAWER_DIRS, up=tilted_up(30.0, (1, 0, 0)), gap=0.5)
    assert s.stable_without_friction and s.tilt_margin_deg == pytest.approx(30.0, abs=1e-9)
    assert numeric_margin(s.setting, _mass_velocity(s)) == pytest.approx(30.0, abs=0.3)


# ------------------------------------------------------------------------------- second formulation


def socp_min_friction(system, rtol: float = 1e-3) -> float | None:
    """mu* with the exact Coulomb cone |tau| <= mu lambda (Clarabel), by bisection on feasibility."""
    import clarabel

    m = system.m
    a_eq = sp.hstack([system.a_n, system.a_1, system.a_2]).tocsc()

    def feasible(mu: float) -> bool:
        # s = b - A x: zero cone for equilibrium, then per contact (mu lambda, tau1, tau2) in SOC(3)
        rows = []
        for c in range(m):
            r = sp.csr_matrix(([-mu, -1.0, -1.0], ([0, 1, 2], [c, m + c, 2 * m + c])), shape=(3, 3 * m))
            rows.append(r)
        a = sp.vstack([a_eq] + rows).tocsc()
        b = np.concatenate([system.rhs, np.zeros(3 * m)])
        cones = [clarabel.ZeroConeT(a_eq.shape[0])] + [clarabel.SecondOrderConeT(3)] * m
        settings = clarabel.DefaultSettings()
        settings.verbose = False
        q = np.concatenate([np.ones(m), np.zeros(2 * m)])
        sol = clarabel.DefaultSolver(sp.csc_matrix((3 * m, 3 * m)), q, a, b, cones, settings).solve()
        return str(sol.status) in ("Solved", "AlmostSolved")

    if feasible(0.0):
        return 0.0
    lo, hi = 0.0, 1.0
    while not feasible(hi):
        lo, hi = hi, 2 * hi
        if hi > 1e3:
            return None
    while hi - lo > rtol * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if feasible(mid) else (mid, hi)
    return hi


def _settled_system(r):
    return force_system(r.setting, r.force_index)


@pytest.mark.parametrize("case", ["incline", "drawer", "three_part"])
def test_min_friction_against_second_order_cone(case):
    if case == "incline":
        r = core.stability(incline(), held=[0], up=tilted_up(25.0, (0.6, 0.8, 0)))
    elif case == "drawer":
        r = core.stability(cabinet_and_drawer(0.5), directions=DRAWER_DIRS, up=tilted_up(15.0, (-0.8, 0.6, 0)), gap=0.5)
    else:
        built = three_part()
        r = core.stability(built.solids, held=[2], up=tilted_up(35.0, (0.6, -0.8, 0)))
    socp = socp_min_friction(_settled_system(r))
    assert r.min_friction is not None and socp is not None and socp > 0
    assert r.min_friction == pytest.approx(socp, rel=0.01)


# ------------------------------------------------------------------------------------------- the CLI


def _cli(capsys, *args):
    """Run `coordasm stability ARGS` in-process: (exit status, stdout, stderr)."""
    from core.cli import main

    try:
        code = main(["stability", *args])
    except SystemExit as exc:  # argparse errors exit through our one-line handler
        code = exc.code
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.fixture(scope="module")
def drawer_step(tmp_path_factory):
    path = tmp_path_factory.mktemp("stab") / "drawer.step"
    write_step(labelled_parts(cabinet_and_drawer(0.5), ["cabinet", "drawer"]), path)
    return path


def test_cli_exit_status_and_json(drawer_step, capsys):
    code, out, err = _cli(capsys, str(drawer_step), "--held", "1", "--gap", "0.5", "--json")
    assert code == 0, err
    d = json.loads(out)
    assert d["holds"] and d["min_friction"] == 0.0 and d["held"] == [1]
    code, out, _ = _cli(capsys, str(drawer_step), "--held", "1", "--gap", "0.5", "--up=-0.5,0,1", "--friction", "0.3")
    assert code == 1 and "DOES NOT HOLD" in out and "needs mu >= 0.50" in out


@pytest.mark.parametrize(
    "args, word",
    [
        (["--held", "1", "--up", "0,0,0"], "up"),
        (["--held", "1", "--friction", "-0.1"], "friction"),
        (["--held", "1", "--density", "0"], "density"),
        (["--held", "3"], "held"),
        (["--held", "1", "--ground"], "--ground"),
        (["--up", "1,2"], "--up"),
    ],
)
def test_cli_bad_input_exits_2_with_one_line(drawer_step, capsys, args, word):
    code, out, err = _cli(capsys, str(drawer_step), *args)
    assert code == 2 and out == ""
    assert len(err.strip().splitlines()) == 1 and word in err and "Traceback" not in err


def test_cli_bad_file_exits_2_without_traceback(tmp_path, capsys):
    bad = tmp_path / "broken.step"
    bad.write_text("not a step file")
    code, _, err = _cli(capsys, str(tmp_path / "missing.step"), "--ground")
    assert code == 2 and len(err.strip().splitlines()) == 1
    code, _, err = _cli(capsys, str(bad), "--ground")
    assert code == 2 and len(err.strip().splitlines()) == 1 and "Traceback" not in err


def test_api_bad_input_raises_input_error():
    with pytest.raises(InputError):
        core.stability(incline(), held=[5])
    with pytest.raises(InputError):
        core.stability(incline(), held=[0], up=(0, 0, 0))
    with pytest.raises(InputError):
        core.stability(incline(), held=[0], ground=True)


# ------------------------------------------------------------------------------ design and pictures


def test_design_has_a_stability_section_and_ranks_by_it():
    plain = core.design("box", preset="planar3")
    sec = plain.record["stability"]
    assert sec["support"] == "floor" and sec["up"] == [0.0, 0.0, 1.0]
    assert plain.summary()["stability"]["holds"] == sec["holds"]
    json.dumps(plain.record["stability"], allow_nan=False)
    # tipped 60 degrees the box cannot stand on its lowest edge: it goes on a stand, and ranking compares
    ranked = core.design("box", preset="planar3", up=tilted_up(60.0, (0.6, 0.8, 0)), friction=0.2, rank_stability=True)
    rsec = ranked.record["stability"]
    assert rsec["support"].startswith("stand")
    scores = [
        ((0 if r["holds"] else 1), np.inf if r["min_friction"] is None else r["min_friction"]) for r in rsec["ranked"]
    ]
    chosen = (0 if rsec["holds"] else 1, np.inf if rsec["min_friction"] is None else rsec["min_friction"])
    assert len(scores) >= 2 and chosen == min(scores)


def test_stability_pictures(tmp_path):
    from core.render.stability_views import render_contact_forces, render_tilt_range
    from PIL import Image

    parts = cabinet_and_drawer(0.5)
    r = core.stability(parts, directions=DRAWER_DIRS, up=tilted_up(10.0, (-1, 0, 0)), gap=0.5)
    forces = np.asarray(Image.open(render_contact_forces(parts, r, tmp_path / "f.png")).convert("RGB"), float)
    tilt = np.asarray(Image.open(render_tilt_range(r, tmp_path / "t.png")).convert("RGB"), float)
    # arrows are drawn in blue-to-red heat colours; the map has both verdicts (a hemisphere holds)
    assert np.sum((forces[..., 0] > 150) & (forces[..., 1] < 90)) > 50
    green = np.sum((tilt[..., 1] > 150) & (tilt[..., 0] < 120))
    red = np.sum((tilt[..., 0] > 180) & (tilt[..., 1] < 110))
    assert green > 0.3 * (green + red) and red > 0.3 * (green + red)
