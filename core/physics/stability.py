"""`core.stability`: does an assembly hold under its own weight, with how much friction, and how much does
it wobble?  The model is in docs/design.md, "Stability: the model".

    parts -> contacts (core.contacts.planar, as verify) -> setting (held parts, floor, masses)
          -> motion (directions or Algorithm 1 on the supported contacts) -> energy slope, tilt margin
          -> frictionless equilibrium LP -> settled contacts -> mu* on them -> play per part
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from core.errors import InputError
from core.physics.equilibrium import Forces, force_system, frictionless, min_friction, with_friction
from core.physics.geometry import PartGeometry
from core.physics.play import PartPlay, play
from core.physics.settle import settle
from core.physics.setting import GROUND, Setting, build_setting, unit_up
from core.physics.tilt import closed_form_margin, confirm_margin, numeric_margin

SLOPE_RTOL = 1e-9  # |energy slope| below this times W * (fastest speed) is neutral (0)


@dataclass
class StabilityReport:
    """What `core.stability` found.  Forces and energies are in weight units (density x mm^3 x g).

    energy_slope: dU/dlambda of the disassembly motion per mm of motion (None without a motion);
    stable_without_friction: a compressive-only equilibrium exists (closed form when the motion is
    unique, else the LP); min_friction: mu* (0 when frictionless holds, None when no mu holds);
    holds: at `friction`; tilt_margin_deg: closed form when unique (confirmed by the LP at +-0.25 deg),
    else the numeric bisection (None: neutral under every up, or not holding without a unique motion);
    contact_forces: per pair, the equilibrium found (at `friction` when it holds, else at mu*);
    play: per free part; checks: the cross-checks (closed form against LP, closed against numeric tilt).
    """

    holds: bool
    friction: float
    min_friction: float | None
    min_friction_lower: float
    stable_without_friction: bool
    energy_slope: float | None
    motion_unique: bool
    tilt_margin_deg: float | None
    up: np.ndarray
    held: list[int]
    ground: bool
    masses: np.ndarray
    contact_forces: list[dict[str, Any]]
    play: list[PartPlay]
    motion: np.ndarray | None
    checks: dict[str, Any]
    n_contacts: int
    n_carrying: int
    timings: dict[str, float] = field(default_factory=dict)
    setting: Setting | None = None
    forces: Forces | None = None
    force_index: np.ndarray | None = None
    regions: list[dict[str, Any]] = field(default_factory=list)  # verify's contact regions (faces per part)

    def face_forces(self) -> dict[tuple[int, int], float]:
        """{(part, face index in the part): total normal force its contact points carry} (floor excluded)."""
        out: dict[tuple[int, int], float] = {}
        if self.forces is None or self.setting is None:
            return out
        s = self.setting
        for row, c in enumerate(self.force_index.tolist()):
            r = int(s.contacts.region[c])
            if r >= len(self.regions) or not self.forces.carrying()[row]:
                continue
            load = float(self.forces.normal[row] * s.weight)
            for part, face in zip((s.part_i[c], s.part_j[c]), self.regions[r].get("faces", [])):
                if part >= 0:
                    out[(int(part), int(face))] = out.get((int(part), int(face)), 0.0) + load
        return out

    def __bool__(self) -> bool:
        return self.holds

    @property
    def max_play_rotation_deg(self) -> float | None:
        vals = [p.rotation_deg for p in self.play]
        return _num(max(vals)) if vals else None

    @property
    def max_play_translation_mm(self) -> float | None:
        vals = [p.translation_mm for p in self.play]
        return _num(max(vals)) if vals else None

    def to_dict(self) -> dict[str, Any]:
        """Strictly finite JSON: infinities and undefined values are None."""
        return {
            "holds": bool(self.holds),
            "friction": float(self.friction),
            "min_friction": _num(self.min_friction),
            "min_friction_lower": _num(self.min_friction_lower),
            "stable_without_friction": bool(self.stable_without_friction),
            "energy_slope": _num(self.energy_slope),
            "motion_unique": bool(self.motion_unique),
            "tilt_margin_deg": _num(self.tilt_margin_deg),
            "up": [float(x) for x in self.up],
            "held": [h + 1 for h in self.held],
            "ground": bool(self.ground),
            "masses": [float(m) for m in self.masses],
            "motion": None if self.motion is None else [[float(v) for v in row] for row in self.motion],
            "n_contacts": int(self.n_contacts),
            "n_carrying": int(self.n_carrying),
            "contact_forces": self.contact_forces,
            "play": [p.to_dict() for p in self.play],
            "max_play_rotation_deg": self.max_play_rotation_deg,
            "max_play_translation_mm": self.max_play_translation_mm,
            "checks": self.checks,
            "timings": self.timings,
        }


def verdict_line(d: dict[str, Any]) -> str:
    """One line from a report's to_dict(): holds or not at mu, and mu*."""
    mu = d["min_friction"]
    if d["checks"].get("settled_state_unbalanced"):
        need = "mu* unknown: its settled contacts cannot carry the moments of the load (the racking limit)"
    else:
        need = (
            "no friction needed"
            if mu == 0
            else ("no friction coefficient makes it hold" if mu is None else f"needs mu >= {mu:.3g}")
        )
    return f"{'HOLDS' if d['holds'] else 'DOES NOT HOLD'} at mu = {d['friction']:g} ({need})"


def _num(v) -> float | None:
    return None if v is None or not np.isfinite(v) else float(v)


def _as_inputs(parts) -> list:
    if isinstance(parts, (str, bytes)) or not isinstance(parts, Sequence):
        return [parts]
    return list(parts)


def _directions(directions, k: int) -> np.ndarray | None:
    if directions is None:
        return None
    d = np.asarray(directions, dtype=float)
    if d.ndim != 2 or d.shape != (k, 3) or not np.all(np.isfinite(d)):
        raise InputError(f"give one direction [x, y, z] per part ({k} parts)")
    return d


def _motion(setting: Setting, directions: np.ndarray | None) -> tuple[np.ndarray | None, bool, dict[str, Any]]:
    """(K, 6) world twists of the disassembly motion in the support's frame, whether it is the unique motion
    of the supported contacts, and what Algorithm 1 said."""
    from core.kinematics.motion import analyze

    f = setting.n_free
    frame = np.zeros(3)
    if directions is not None and setting.held:
        held_dirs = directions[setting.held]
        frame = held_dirs[0]
        if np.any(np.linalg.norm(held_dirs - frame, axis=1) > 1e-9):
            frame = None  # held parts that move apart in the motion: it cannot be the support's frame
    rel = None
    if directions is not None and frame is not None:
        rel = np.vstack([directions[setting.free] - frame, np.zeros((1, 3))])
    report = analyze(setting.contacts, f + 1, directions=rel)
    info = {"reason": report.reason, "dof": int(report.dof)}
    unique = bool(report.unique) and (rel is None or bool(report.matches_directions))
    twists = np.zeros((setting.n_parts, 6))
    if rel is not None:
        twists[setting.free, :3] = rel[:f]
        return twists, unique, info
    if unique and report.motion is not None:
        twists[setting.free] = report.motion[:f]
        return twists, True, info
    return None, False, info


def _blocked_by_support(setting: Setting, twists: np.ndarray | None) -> bool | None:
    """Does the motion push a free part into the support (a held part or the floor) at some contact?"""
    if twists is None:
        return None
    pc = setting.contacts
    f = setting.n_free
    on_support = (pc.part_i == f) | (pc.part_j == f)
    if not on_support.any():
        return False
    v = np.zeros((f + 1, 6))
    v[:f] = twists[setting.free]
    pos = pc.positions
    vi = v[pc.part_i, :3] + np.cross(v[pc.part_i, 3:], pos)
    vj = v[pc.part_j, :3] + np.cross(v[pc.part_j, 3:], pos)
    closing = np.einsum("ij,ij->i", pc.normals, vi - vj)
    speed = float(np.abs(twists).max()) or 1.0
    return bool(np.any(closing[on_support] < -1e-9 * speed))


def _velocity_sum(setting: Setting, twists: np.ndarray) -> np.ndarray:
    """T = sum_k m_k v_k, v_k the velocity of part k's centroid (free parts)."""
    v = twists[:, :3] + np.cross(twists[:, 3:], setting.centroid)
    return (setting.mass[:, None] * v)[setting.free].sum(axis=0)


def _pair_forces(setting: Setting, forces: Forces, index: np.ndarray, labels: list[str]) -> list[dict[str, Any]]:
    """Per touching pair: total force on the first part, and which contact points carry force."""
    pc = setting.contacts
    w = setting.weight
    name = {GROUND: "floor", **{k: labels[k] for k in range(setting.n_parts)}}
    out: dict[tuple[int, int], dict[str, Any]] = {}
    carrying = forces.carrying()
    for row, c in enumerate(index.tolist()):
        a, b = int(setting.part_i[c]), int(setting.part_j[c])
        key = (a, b)
        e = out.setdefault(
            key,
            {
                "pair": [a + 1 if a >= 0 else "floor", b + 1 if b >= 0 else "floor"],
                "labels": [name[a], name[b]],
                "force_on_first": np.zeros(3),
                "normal_force": 0.0,
                "friction_force": 0.0,
                "points": 0,
                "carrying": 0,
                "carrying_points": [],
            },
        )
        vec = (forces.normal[row] * pc.normals[c] + forces.tangential[row]) * w
        e["force_on_first"] = e["force_on_first"] + vec
        e["normal_force"] += float(forces.normal[row] * w)
        e["friction_force"] += float(np.linalg.norm(forces.tangential[row]) * w)
        e["points"] += 1
        if carrying[row]:
            e["carrying"] += 1
            e["carrying_points"].append([float(x) for x in pc.positions[c]])
    for e in out.values():
        e["force_on_first"] = [float(x) for x in e["force_on_first"]]
    return [out[k] for k in sorted(out, key=lambda p: (p[0] < 0, p[0], p[1] < 0, p[1]))]


def stability(
    parts,
    directions=None,
    up=(0.0, 0.0, 1.0),
    held=None,
    ground: bool | None = None,
    friction: float = 0.4,
    density: float = 1.0,
    gap: float = 0.0,
    labels: list[str] | None = None,
    contacts=None,
    geometry: PartGeometry | None = None,
) -> StabilityReport:
    """Does the assembly hold under gravity (-up)?

    parts:      files (STEP with K solids, BREP, several files) and/or shapes, in part order.
    directions: optional (K, 3) disassembly directions; zero rows are held parts.
    up:         the upward direction (gravity points along -up).
    held:       0-based indices of parts held still (the CLI's --held is 1-based).
    ground:     rest the assembly on a floor under its lowest points; None (default): only when no part is
                held.  friction: Coulomb mu for `holds` (>= 0); density: mass per mm^3 (> 0).
    gap:        mm; faces up to this far apart are contacts with that gap (clearance), as in verify.
    contacts:   an optional ContactDetection of these parts with this gap (skips detection; a design passes
                its final verification's, `MotionReport.detection`).
    geometry:   an optional PartGeometry of these parts (volumes, centroids, point clouds computed once).
    """
    from core.contacts.planar import detect_contacts
    from core.io.parts import load_parts, require_closed

    from core.api_args import number

    t0 = time.perf_counter()
    friction, gap, density = (number(n, v) for n, v in (("friction", friction), ("gap", gap), ("density", density)))
    if not np.isfinite(friction) or friction < 0:
        raise InputError(f"friction must be a number >= 0 (Coulomb mu), got {friction}")
    if not np.isfinite(gap) or gap < 0:
        raise InputError(f"gap must be a number of millimetres >= 0, got {gap}")
    if not np.isfinite(density) or density <= 0:
        raise InputError(f"density must be a positive number (mass per mm^3), got {density}")
    up = unit_up(up)
    loaded = load_parts(_as_inputs(parts), check_volume=geometry is None)
    if len(loaded) < 2 and not ground:
        raise InputError(f"found {len(loaded)} solid; without --ground an assembly needs at least 2 parts")
    solids = [p.solid for p in loaded]
    labels = labels or [p.label for p in loaded]
    d = _directions(directions, len(solids))
    if ground is None:
        ground = held is None and (d is None or not np.any(np.linalg.norm(d, axis=1) < 1e-12))
    detection = contacts if contacts is not None else detect_contacts(solids, gap=gap)
    region_gap = np.array([r["separation"] for r in detection.regions] + [0.0])
    geom = geometry if geometry is not None else PartGeometry.of(solids)
    if geometry is not None:  # load_parts left the closed-solid check to the geometry's volumes
        for k, (vol, part) in enumerate(zip(geom.volumes, loaded)):
            require_closed(float(vol), k, part.label, part.source)
    setting = build_setting(
        geom, detection.contacts, region_gap, directions=d, held=held, ground=ground, up=up, density=density
    )
    t_setup = time.perf_counter()
    report = analyse_setting(setting, d, friction, labels, t0, t_setup)
    report.regions = detection.regions
    return report


def analyse_setting(
    setting: Setting,
    d: np.ndarray | None,
    friction: float,
    labels: list[str],
    t0: float | None = None,
    t_setup: float | None = None,
) -> StabilityReport:
    """Everything after the setting is built (also for benchmarks on synthetic contacts); t0 / t_setup are
    perf_counter stamps of the start and of the end of setup (default: now)."""
    from threadpoolctl import threadpool_limits

    # Algorithm 1's SVDs are of <= 10^4 x 6K matrices: threaded BLAS only spins (as in core.verify; on a
    # 15-part design under load 8 s of SVD instead of 0.08 s)
    with threadpool_limits(limits=1):
        return _analyse(setting, d, friction, labels, t0, t_setup)


def _analyse(
    setting: Setting, d: np.ndarray | None, friction: float, labels: list[str], t0: float | None, t_setup: float | None
) -> StabilityReport:
    t_setup = time.perf_counter() if t_setup is None else t_setup
    t0 = t_setup if t0 is None else t0
    twists, unique, motion_info = _motion(setting, d)
    slope = total = None
    if twists is not None:
        total = _velocity_sum(setting, twists)
        slope = float(setting.up @ total)
        speed = float(np.abs(twists).max()) if twists.size else 0.0
        if abs(slope) <= SLOPE_RTOL * setting.weight * max(speed, 1.0):
            slope = 0.0
    t_motion = time.perf_counter()

    full = force_system(setting)  # every contact: the frictionless LP and the tilt checks
    lp_stable = frictionless(full) is not None
    closed = (slope >= 0.0) if (unique and slope is not None) else None
    stable = closed if closed is not None else lp_stable
    t_lp = time.perf_counter()

    closed_mask, _ = settle(setting)
    index = np.flatnonzero(closed_mask)
    system = force_system(setting, index)
    mu = min_friction(system)
    # mu* null has two causes: nothing can hold it (it topples or hangs free), or the settled state cannot
    # carry the load's moments while the contacts as a whole can (a carrier that must rack: docs/design.md 10)
    racking = mu.value is None and with_friction(full, None) is not None
    if mu.value is None:
        at_friction = None
    else:
        at_friction = mu.forces if mu.value == 0.0 else with_friction(system, friction)
    holds = at_friction is not None
    forces = at_friction if holds else mu.forces
    t_mu = time.perf_counter()

    tilt = closed_form_margin(setting.up, total) if (unique and total is not None) else None
    if unique:
        confirmed = None if tilt is None else confirm_margin(setting, total, tilt, system=full)
    else:
        confirmed, tilt = None, numeric_margin(setting, None, system=full, holds=lp_stable)
    t_tilt = time.perf_counter()

    plays = play(setting, {int(p): None if twists is None else twists[p, :3] for p in setting.free})
    t_play = time.perf_counter()

    checks: dict[str, Any] = {
        "motion": motion_info,
        "motion_blocked_by_support": _blocked_by_support(setting, twists),
        "closed_form_stable": closed,
        "equilibrium_lp_stable": lp_stable,
        "agree": closed is None or closed == lp_stable,
        "tilt_margin_confirmed_by_lp": confirmed,
        "settled_contacts": int(len(index)),
        "min_friction_lps": mu.n_lps,
        "settled_state_unbalanced": racking,
    }
    contact_forces = _pair_forces(setting, forces, index, labels) if forces is not None else []
    return StabilityReport(
        holds=holds,
        friction=float(friction),
        min_friction=mu.value,
        min_friction_lower=mu.lower,
        stable_without_friction=bool(stable),
        energy_slope=slope,
        motion_unique=unique,
        tilt_margin_deg=tilt,
        up=setting.up,
        held=setting.held,
        ground=setting.ground,
        masses=setting.mass,
        contact_forces=contact_forces,
        play=plays,
        motion=twists,
        checks=checks,
        n_contacts=len(setting.contacts),
        n_carrying=0 if forces is None else int(forces.carrying().sum()),
        timings={
            "setup": t_setup - t0,
            "motion": t_motion - t_setup,
            "frictionless": t_lp - t_motion,
            "friction": t_mu - t_lp,
            "tilt": t_tilt - t_mu,
            "play": t_play - t_tilt,
            "total": t_play - t0,
        },
        setting=setting,
        forces=forces,
        force_index=index,
    )
