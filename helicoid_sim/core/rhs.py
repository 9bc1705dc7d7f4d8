"""
The right-hand side y' = f(y) of each integrated phase, for the compiled engine.

Sliding: eq. (14) corrected, y = [u, alpha, u', alpha']; lifting: eq. (C1) on the edge, the
same layout; on the casing wall alone: y = [psi, z, psi', z']. None depends on time.

"""

from . import casing, dynamics
from .jit import BladeRow, jitable
from .layout import LIFTING, P_F1, P_F2, P_G, P_P, P_R, P_ROUT, S_OMEGA, S_PHASE, S_S1, SLIDING


@jitable
def blade_of(prm):
    """Return the BladeRow (r, p, outer_radius in m) of a parameter row."""
    return BladeRow(prm[P_R], prm[P_P], prm[P_ROUT])


@jitable
def rhs(prm, st, y):
    """Return y' (a 4-tuple) at state y (4-tuple) in the member's phase."""
    phase = st[S_PHASE]
    if phase == SLIDING:
        return dynamics.sliding_rhs(0.0, y, blade_of(prm), st[S_OMEGA], prm[P_F1], prm[P_G])
    if phase == LIFTING:
        return casing.edge_rhs(0.0, y, blade_of(prm), st[S_OMEGA], prm[P_F1], prm[P_F2],
                               prm[P_G], st[S_S1])
    return casing.wall_rhs(0.0, y, prm[P_ROUT], prm[P_F2], prm[P_G])
