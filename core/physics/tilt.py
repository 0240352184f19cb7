"""How far `up` may tilt before the assembly stops holding without friction.

Closed form (a unique motion, twists v_k per unit of motion): the energy slope under `u` is
u . T with T = sum_k m_k v_k (centroid velocities), so the up directions that hold form the hemisphere
u . T >= 0 and the margin is the angle from `up` to its boundary, asin(up . T / |T|) (negative when it does
not hold).  Numerically: tilt `up` along a great circle and bisect the angle at which the frictionless
equilibrium LP changes its answer; with a unique motion along the steepest circle (towards -T), else the
smallest over AZIMUTHS circles.  The contacts (and the floor) tilt with the assembly.
"""

from __future__ import annotations

import numpy as np

from core.physics.equilibrium import ForceSystem, force_system, frictionless, weight_rhs
from core.physics.setting import Setting

AZIMUTHS = 4
ANGLE_TOL_DEG = 0.25
CONFIRM_DEG = 0.25  # the closed-form margin is confirmed this far on either side


def closed_form_margin(up: np.ndarray, total: np.ndarray) -> float | None:
    """asin(up . T / |T|) in degrees; None when T = 0 (neutral under every up)."""
    norm = float(np.linalg.norm(total))
    if norm <= 1e-12:
        return None
    return float(np.degrees(np.arcsin(np.clip(up @ total / norm, -1.0, 1.0))))


def holds_frictionless(system: ForceSystem, up: np.ndarray) -> bool:
    """Frictionless equilibrium of `system`'s contacts under gravity along -up."""
    return frictionless(system, weight_rhs(system.setting, up / np.linalg.norm(up))) is not None


def _tilted(up: np.ndarray, towards: np.ndarray, deg: float) -> np.ndarray:
    a = np.radians(deg)
    return np.cos(a) * up + np.sin(a) * towards


def _boundary(system: ForceSystem, up: np.ndarray, towards: np.ndarray, holds0: bool) -> float:
    """Tilt angle (deg, 0..180) along the circle where the frictionless answer first differs from holds0."""
    lo, hi = 0.0, None
    for probe in (1.0, 5.0, 15.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0):
        if holds_frictionless(system, _tilted(up, towards, probe)) != holds0:
            hi = probe
            break
        lo = probe
    if hi is None:
        return 180.0
    while hi - lo > ANGLE_TOL_DEG:
        mid = 0.5 * (lo + hi)
        if holds_frictionless(system, _tilted(up, towards, mid)) != holds0:
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)


def _perpendicular(up: np.ndarray, v: np.ndarray | None) -> np.ndarray:
    if v is not None:
        p = v - (v @ up) * up
        if np.linalg.norm(p) > 1e-9 * max(1.0, np.linalg.norm(v)):
            return p / np.linalg.norm(p)
    p = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
    return p / np.linalg.norm(p)


def numeric_margin(
    setting: Setting, total: np.ndarray | None, system: ForceSystem | None = None, holds: bool | None = None
) -> float | None:
    """The margin by bisection on the equilibrium LP (degrees; negative: how far to tilt until it holds).

    Without a unique motion (total None) the steepest circle is unknown: the smallest margin over AZIMUTHS
    circles, and None when it does not hold (the up directions that hold may then be a single point, as for
    a block on a frictionless plane).  On the floor (which tilts with the assembly) the margin is 0 when it
    holds: the floor's normals are all +up, so nothing takes the horizontal part of a tilted weight.
    system: force_system(setting) when already built; holds: its frictionless verdict under setting.up
    when already known."""
    up = setting.up
    system = force_system(setting) if system is None else system
    holds0 = holds_frictionless(system, up) if holds is None else holds
    if setting.ground:
        # every floor normal is +up: no contact can take the horizontal part of a tilted weight
        return 0.0 if holds0 else None
    if total is not None and np.linalg.norm(total) > 1e-12:
        # holding: tilt down the slope (towards -T); not holding: tilt towards +T until it holds
        towards = _perpendicular(up, -total if holds0 else total)
        angle = _boundary(system, up, towards, holds0)
    elif not holds0:
        return None
    else:
        e1 = _perpendicular(up, None)
        e2 = np.cross(up, e1)
        angle = min(
            _boundary(system, up, np.cos(a) * e1 + np.sin(a) * e2, holds0)
            for a in np.linspace(0, 2 * np.pi, AZIMUTHS, endpoint=False)
        )
    return angle if holds0 else -angle


def confirm_margin(
    setting: Setting, total: np.ndarray, margin: float, delta: float = CONFIRM_DEG, system: ForceSystem | None = None
) -> bool:
    """The numerical check of a closed-form margin: along the steepest circle the equilibrium LP holds at
    margin - delta degrees of tilt and fails at margin + delta (two LPs instead of a bisection).
    system: force_system(setting) when already built."""
    up = setting.up
    system = force_system(setting) if system is None else system
    towards = _perpendicular(up, -total)
    # tilting by a towards -T lowers the angle to the boundary: holds while a < margin
    return holds_frictionless(system, _tilted(up, towards, margin - delta)) and not holds_frictionless(
        system, _tilted(up, towards, margin + delta)
    )


def sphere_map(
    setting: Setting, total: np.ndarray | None, n_lat: int = 19, n_lon: int = 36
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Frictionless verdict on a latitude/longitude grid of up directions (for the tilt picture).

    Returns (lat deg (n_lat,), lon deg (n_lon,), holds (n_lat, n_lon) bool).  With a unique motion the
    closed form decides each cell (u . T >= 0); otherwise the LP does."""
    system = force_system(setting)
    lat = np.linspace(-90, 90, n_lat)
    lon = np.linspace(-180, 180, n_lon, endpoint=False)
    holds = np.zeros((n_lat, n_lon), dtype=bool)
    for a, la in enumerate(np.radians(lat)):
        for b, lo in enumerate(np.radians(lon)):
            u = np.array([np.cos(la) * np.cos(lo), np.cos(la) * np.sin(lo), np.sin(la)])
            if total is not None:
                holds[a, b] = u @ total >= -1e-9 * np.linalg.norm(total)
            else:
                holds[a, b] = holds_frictionless(system, u)
    return lat, lon, holds
