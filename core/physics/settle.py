"""Which contacts gravity alone loads: the faces the parts settle onto within their clearance.

Rigid contacts at zero clearance admit self-stress: two opposite faces of one tooth squeezing it, which
gives any mu > 0 as much friction as it likes.  A real joint has some play, and gravity pushes every part
onto one side of it.  So the parts are first settled, to first order: the small twists Y of the free parts
(translation t and rotation w about each centroid) minimise the potential energy sum_k m_k up . t_k
subject to every contact point's gap, n . (relative displacement) >= -g_c, where a zero gap counts as
VIRTUAL_GAP * L (an infinitesimal clearance that only decides sides).  The contacts that are closed in the
settled state are the ones that may carry force; opposite faces of one pair cannot both close, because
each would need the part to move by its gap towards the other.  A small L1 penalty on the twist picks
the settled state with the least motion (no rotation unless a contact forces it), and a box of BOX_GAPS
gaps per free part stops a part that gravity drives out without friction (it then rests on what it slides along).
The penalty must not cost energy: where it does (a part on a slope gentler than the penalty stays put),
the settled state is the least motion among the states of least energy instead (a third LP, after the
energy LP alone).  Those two run only when the closed contacts carry no frictionless equilibrium: one that
they carry is a dual of the energy LP complementary to the state (to within CLOSED_RTOL of the gaps), so
the state has the least energy.  So the
settled state always has the least energy.  An optimal dual of the energy LP whose box multipliers are
zero is a frictionless equilibrium (the normal forces balance the weights), and by complementary
slackness it lives on contacts closed in every state of least energy: that is why a design that holds
without friction keeps holding on its settled contacts (docs/design.md 10).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from core.physics.equilibrium import EquilibriumError, _columns, force_system, frictionless
from core.physics.setting import Setting

VIRTUAL_GAP = 1e-4  # zero gaps settle as this fraction of the model length
BOX_GAPS = 50.0  # the twist box, in largest gaps per free part
PENALTY = 1e-4  # L1 weight of the twist, relative to the lightest free part's energy coefficient
ENERGY_RTOL = 1e-9  # a settled state within this share of the least energy is a state of least energy
CLOSED_RTOL = 1e-3  # a contact with slack below this fraction of its gap is closed (HiGHS is feasible to ~1e-7)


def _lp(c, a_ub, b_ub, bounds, what: str):
    res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs-ds")
    if res.status != 0 or res.x is None:
        raise EquilibriumError(f"{what} LP failed: {res.message}")
    return res


def settled_gaps(setting: Setting) -> np.ndarray:
    """Per contact: its gap (mm), zero gaps replaced by the virtual one."""
    return np.maximum(setting.gap, VIRTUAL_GAP * setting.length)


def _closed(rows: sp.csr_matrix, x: np.ndarray, g: np.ndarray) -> np.ndarray:
    """The contacts whose slack in the state x = [Y+, Y-] is below CLOSED_RTOL of their gap."""
    half = len(x) // 2
    return rows @ (x[:half] - x[half:]) + g <= CLOSED_RTOL * g


def _least_energy(c, a_ub, g, bounds, res):
    """res when its state has the least energy (within ENERGY_RTOL), else the least motion (L1 twist)
    among the states of least energy, whose closed contacts carry the energy LP's dual."""
    lowest = _lp(c, a_ub, g, bounds, "settling (energy alone)").fun
    bound = lowest + ENERGY_RTOL * max(abs(lowest), 1.0)
    if c @ res.x <= bound:
        return res
    least = sp.vstack([a_ub, sp.csr_matrix(c)]).tocsr()
    return _lp(np.ones(len(c)), least, np.append(g, bound), bounds, "settling (least motion)")


def settle(setting: Setting) -> tuple[np.ndarray, np.ndarray]:
    """(closed contacts as a bool mask, the settled twists (F, 6) [t mm, w rad])."""
    pc = setting.contacts
    m, f = len(pc), setting.n_free
    if m == 0:
        return np.zeros(0, dtype=bool), np.zeros((f, 6))
    g = settled_gaps(setting)
    # the normal-force columns, transposed, are the gap rows: n . (t + w x (r - x_k)) with w scaled by L
    rows = _columns(setting, np.arange(m), pc.normals).T.tocsr()
    energy = np.zeros(6 * f)
    for b, part in enumerate(setting.free):
        energy[6 * b : 6 * b + 3] = setting.mass[part] * setting.up / setting.weight
    penalty = PENALTY * float(setting.mass[setting.free].min()) / setting.weight
    c = np.concatenate([energy, -energy])  # Y = Y+ - Y-
    a_ub = sp.hstack([-rows, rows]).tocsr()
    box = BOX_GAPS * float(g.max()) * max(1, f)  # plays add up along a chain of parts
    bounds = [(0, box)] * (12 * f)
    res = _lp(c + penalty, a_ub, g, bounds, "settling")
    closed = _closed(rows, res.x, g)
    if frictionless(force_system(setting, np.flatnonzero(closed))) is None:
        # no equilibrium without friction on them: had the penalty stopped a part short of the least energy?
        res = _least_energy(c, a_ub, g, bounds, res)
        closed = _closed(rows, res.x, g)
    y = res.x[: 6 * f] - res.x[6 * f :]
    tw = y.reshape(f, 6).copy()
    tw[:, 3:] /= setting.length
    return closed, tw
