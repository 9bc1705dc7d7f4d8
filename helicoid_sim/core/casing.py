"""
Stage 2: the particle at the casing, on the blade's outer edge and on the fixed cylinder.

Per unit mass throughout (forces in m/s^2; multiply by the mass for newtons). Plain
arithmetic, so the functions also run element by element on numpy arrays (a vectorized
engine imports them); ``holding_forces`` uses numpy's sign.

On the edge rho = R, u = u_c = sqrt(R^2 - r^2) and the one degree of freedom is alpha (a).
The functions implement eqs. (C1)-(C3) of docs/model.md §6, which derives them: with the
particle's absolute angular velocity Omega = omega - a', P_a = -R e_psi + p e_z,
L = |P_a| = sqrt(R^2 + p^2), D = sqrt(p^2 + u_c^2), k = p r / (R D), c = R Omega / |v|,
s = p a' / |v|, s1 = sign a':

    L^2 a'' = -g p - f1 s1 L N1 + f2 N2 (R c - p s)                                  (C1)
    N1 u_c L^2 / (R D) = R g + f2 N2 q,   q = c p + R s = R p omega / |v|             (C2)
    N2 = R Omega^2 + k N1                                                           (C3)

so N1 = R (g + f2 Omega^2 q) / (u_c L^2 / (R D) - f2 k q).

On a tilted screw (docs/model.md §11) g is gravity's part along the axis, and its part across
the axis adds, at the particle, ``radial`` along e_r and ``along`` along e_psi (m/s^2):
-R along to the right of (C1), -p along to that of (C2), radial to that of (C3). On the
wall alone N2 = R psi'^2 + radial; at rest there the wall's friction holds the particle while
gravity's pull along the wall is at most f2 N2 (wall_holds).

"""

import numpy as np


def edge_terms(blade):
    """
    Return (u_c, D, L, k) of the blade's outer edge.

    u_c = sqrt(R^2 - r^2) (m), D = sqrt(p^2 + u_c^2) (m), L = sqrt(R^2 + p^2) = |P_a| (m),
    k = p r / (R D) (the radial component of the blade normal n1).

    """
    big_r, r, p = blade.outer_radius, blade.r, blade.p
    u_c = (big_r * big_r - r * r) ** 0.5
    d = (p * p + u_c * u_c) ** 0.5
    return u_c, d, (big_r * big_r + p * p) ** 0.5, p * r / (big_r * d)


# Painleve's paradox is declared this close to it (relative to the frictionless value of
# the denominator of N1): the denominator goes to 0 like a square root in finite time, N1 and
# alpha'' without bound, and no integrator reaches the zero itself. N1 is then 1e6 times its
# frictionless value.
PAINLEVE_MARGIN = 1e-6


def painleve_margin(a_dot, blade, omega, casing_friction):
    """
    Return the denominator of N1 in (C2) over its value without casing friction, less margin.

    The denominator, u_c L^2 / (R D) - f2 k q (m) at alpha' = a_dot, q = R p omega / |v| (0
    at v = 0), is positive but for large casing friction on an open blade turning forwards
    (f2 k q > u_c L^2 / (R D)). Zero or less: there Coulomb friction has no consistent
    contact forces (Painleve's paradox, PAINLEVE_MARGIN) and the simulator stops with an error.

    """
    q = _casing_terms(a_dot, blade, omega)[3]
    return _denominator(blade, casing_friction, q) / _denominator(blade, 0.0, 0.0) - \
        PAINLEVE_MARGIN


def _denominator(blade, casing_friction, q):
    """Return u_c L^2 / (R D) - f2 k q (m) for q (m)."""
    u_c, d, length, k = edge_terms(blade)
    return u_c * length * length / (blade.outer_radius * d) - casing_friction * k * q


def _casing_terms(a_dot, blade, omega):
    """Return (Omega (rad/s), at_rest (v = 0), |v| or 1 at rest (m/s), q (m)) on the edge."""
    big_r, p = blade.outer_radius, blade.p
    big_omega = omega - a_dot
    speed = (big_r * big_r * big_omega * big_omega + p * p * a_dot * a_dot) ** 0.5
    at_rest = speed == 0.0
    safe = speed + at_rest
    return big_omega, at_rest, safe, big_r * p * omega / safe


def contact_forces(a_dot, blade, omega, friction, casing_friction, gravity, s1, radial=0.0,
                   along=0.0):
    """
    Return (a'', N1/m, N2/m) while sliding on blade and casing: eqs. (C1)-(C3).

    a_dot is alpha' (rad/s), omega the blade's speed (rad/s), s1 = +1 or -1 the sign of
    alpha' that the blade friction opposes (fixed for a phase; it matters at alpha' = 0).
    Returns rad/s^2, m/s^2, m/s^2. At v = 0 (omega = alpha' = 0, sliding starts from rest on
    a still blade) the casing friction takes the direction the particle starts in, s1 P_a / L:
    the limits q -> 0 and R c - p s -> -s1 L. radial, along: gravity across a tilted axis.

    """
    _, _, length, k = edge_terms(blade)
    big_r, p = blade.outer_radius, blade.p
    big_omega, at_rest, safe, q = _casing_terms(a_dot, blade, omega)
    f2 = casing_friction
    # The tilt's terms are added whole (0 on a vertical screw: its results to the bit).
    n1 = (big_r * (gravity + f2 * big_omega * big_omega * q) + (f2 * q * radial - p * along)) \
        / _denominator(blade, f2, q)
    n2 = big_r * big_omega * big_omega + k * n1 + radial
    # R c - p s, the casing friction's share along P_a per unit f2 N2.
    tangential = (big_r * big_r * big_omega - p * p * a_dot) / safe - s1 * length * at_rest
    a_dd = (-gravity * p - friction * s1 * length * n1 + f2 * n2 * tangential - big_r * along) \
        / (length * length)
    return a_dd, n1, n2


def edge_rhs(t, y, blade, omega, friction, casing_friction, gravity, s1):
    """
    Return y' for y = [u, alpha, u', alpha'] on the edge: [0, alpha', 0, alpha''] (C1).

    u stays u_c and u' zero: the state keeps the blade's layout so that the stage-1 tools
    (positions, velocities, events) apply unchanged.

    """
    a_dd = contact_forces(y[3], blade, omega, friction, casing_friction, gravity, s1)[0]
    return (0.0, y[3], 0.0, a_dd)


def holding_forces(blade, omega, casing_friction, gravity, radial=0.0, along=0.0):
    """
    Return (N1/m, N2/m, F/m) for a particle carried at rest on the edge (alpha' = 0).

    F (m/s^2) is the blade's friction needed to hold it, along +P_a / L (up the edge): gravity
    pulls it down the edge (-g p / L), the casing's friction, against v = R omega e_psi,
    pushes it up (+f2 N2 R c / L), c = sign(omega). At omega = 0 both contacts are static and
    the forces are statically indeterminate; the rule used here: the casing's friction holds
    what it can, up to f2 N2 along the edge, and the blade the rest. So a particle is held
    exactly when the two together can hold it, and one that is not held slides down
    consistently: gravity beats f1 N1 + f2 N2 (f1 <= f_s), the friction of sliding down.
    radial, along: gravity across a tilted axis, which pulls along the edge either way.

    """
    _, _, length, k = edge_terms(blade)
    big_r, p, f2 = blade.outer_radius, blade.p, casing_friction
    c = np.sign(omega)
    q = c * p
    n1 = (big_r * (gravity + f2 * omega * omega * q) + (f2 * q * radial - p * along)) \
        / _denominator(blade, f2, q)
    n2 = big_r * omega * omega + k * n1 + radial
    # Gravity's pull down the edge (its part along -P_a / L); the tilt's part added whole.
    pull = gravity * p / length + big_r * along / length
    # Both branches by arithmetic (exact: the other is finite, times 0), floats and arrays.
    still = 1.0 * (c == 0.0)
    hold = still * np.sign(pull) * np.maximum(np.abs(pull) - f2 * n2, 0.0) + (1.0 - still) * (
        (gravity * p - f2 * n2 * big_r * c) / length + big_r * along / length)
    return n1, n2, hold


def carried(blade, omega, casing_friction, gravity, static_friction, radial=0.0, along=0.0):
    """Tell whether a particle at rest on the edge stays there: N1 > 0, |F| <= f_s N1."""
    n1, _, hold = holding_forces(blade, omega, casing_friction, gravity, radial, along)
    return n1 > 0.0 and abs(hold) <= static_friction * n1


def slip_sign(blade, omega, casing_friction, gravity, radial=0.0, along=0.0):
    """Return the sign of alpha' with which a particle that cannot be held starts to slide."""
    return -1.0 if holding_forces(blade, omega, casing_friction, gravity, radial,
                                  along)[2] > 0.0 else 1.0


def wall_rhs(t, y, radius, casing_friction, gravity, cross=0.0, creep=0.0):
    """
    Return y' on the casing wall alone, y = [psi, z, psi', z'] (rad, m, rad/s, m/s).

    psi is the absolute polar angle of the particle (x = R sin psi, y = R cos psi). The wall
    pushes inward with N2/m = R psi'^2 and rubs with f2 N2 against v (zero when v = 0).
    gravity is its part along the axis; cross, its part across a tilted axis (along +x),
    adds cross sin psi to N2 and cross cos psi / R to psi'' (docs/model.md §11). Up to the
    speed creep (m/s; the engine's STOP_SPEED on a tilted screw) the friction opposes
    gravity's pull along the wall instead, and holds what it can of it (wall_holding).

    """
    psi_d, z_d = y[2], y[3]
    speed = (radius * radius * psi_d * psi_d + z_d * z_d) ** 0.5
    if cross == 0.0:
        drag = casing_friction * radius * psi_d * psi_d / (speed + (speed == 0.0))
        return (psi_d, z_d, -drag * psi_d, -gravity - drag * z_d)
    if creep > 0.0 and speed <= creep:
        psi_dd, z_dd = _creeping(y[0], radius, casing_friction, gravity, cross)
        return (psi_d, z_d, psi_dd, z_dd)
    drag = casing_friction * wall_normal(y, radius, cross) / (speed + (speed == 0.0))
    return (psi_d, z_d, -drag * psi_d + cross * np.cos(y[0]) / radius, -gravity - drag * z_d)


def _creeping(psi, radius, casing_friction, gravity, cross):
    """Return (psi'', z'') near rest at psi: friction against the pull, at most the pull."""
    n2, pull = wall_holding(psi, gravity, cross)
    along, axial = cross * np.cos(psi), -gravity
    share = 1.0 - min(casing_friction * n2, pull) / pull if pull > 0.0 else 0.0
    return along * share / radius, axial * share


def wall_normal(y, radius, cross):
    """Return N2/m (m/s^2) on the wall alone at y = [psi, z, psi', z']: R psi'^2 + radial."""
    return radius * y[2] * y[2] + cross * np.sin(y[0])


def wall_holding(psi, gravity, cross):
    """
    Return (N2/m, F/m) of a particle at rest on the still wall at the polar angle psi (rad).

    N2 = cross sin psi is gravity's push on the wall; F = |(cross cos psi, -gravity)| its pull
    along the wall (m/s^2), which the wall's friction must hold (docs/model.md §11).

    """
    along = cross * np.cos(psi)
    return cross * np.sin(psi), (along * along + gravity * gravity) ** 0.5


def wall_holds(psi, casing_friction, gravity, cross):
    """Tell whether the still wall holds a particle at rest at psi: N2 > 0, F <= f2 N2."""
    n2, pull = wall_holding(psi, gravity, cross)
    return n2 > 0.0 and pull <= casing_friction * n2


def entry_alpha_dot(blade, u_dot, a_dot):
    """
    Return alpha' (rad/s) just after the particle reaches the casing sliding on the blade.

    Frictionless impulses along n1 and -e_r leave the projection of the relative velocity
    w = e_u u' + P_a a' on P_a: alpha'+ = (w . P_a) / L^2 = a' + r u' / L^2 (e_u . P_a = r).

    """
    length2 = blade.outer_radius ** 2 + blade.p ** 2
    return a_dot + blade.r * u_dot / length2


def entry_energy_lost(blade, u_dot):
    """
    Return the kinetic energy per mass (J/kg) lost at that entry.

    1/2 (|w|^2 - (w . P_a)^2 / L^2) = 1/2 u'^2 (1 - r^2 / L^2).

    """
    length2 = blade.outer_radius ** 2 + blade.p ** 2
    return 0.5 * u_dot * u_dot * (1.0 - blade.r ** 2 / length2)
