"""
Reference models of the sliding particle, written independently of helicoid_sim.core.

Nothing here imports the core's right-hand side: the tests compare the core against these.

- ``sympy_sliding``: the sliding equations derived symbolically from first principles, by
  Lagrange's equations for a particle constrained to the turning blade, with the friction
  force entered as a generalised force and the normal reaction taken from the normal component
  of Newton's law. Lambdified for numpy.
- ``CartesianModel``: Newton's law m p'' = F in the absolute (inertial) frame, with the blade
  moving, p(t) = Rz(-omega t) S(u, alpha), or Rz(phi(t)) S for a blade turning at any given
  phi(t) (a ramp); the unknowns (u'', alpha'', N/m) come from a 3x3 linear system at each
  step, integrated with scipy's DOP853.
- ``disk_rhs``: eq. (16) of the paper, the flat rotating disk in polar coordinates, derived by
  hand in its docstring.

State convention (as in the core): y = [u, alpha, u_dot, alpha_dot] (m, rad, m/s, rad/s),
relative to the blade. The blade of eq. (1) is
X = r cos a - u sin a, Y = r sin a + u cos a, Z = p a with p = R tan(beta); it turns by
phi = -omega t about the z axis.

"""

import functools
import math

import numpy as np
from scipy.integrate import solve_ivp


def blade_constants(flat):
    """
    Return (r, R, beta, p) of eq. (1) from flat parameter values (a dict of flat names).

    r = inner_radius for an open helicoid and 0 for a closed one; R = outer_radius;
    beta = radians(helix_angle_deg); p = R tan(beta) (m/rad).

    """
    r = float(flat.get('inner_radius', 0.03)) if flat.get('helicoid_type', 'closed') == 'open' \
        else 0.0
    R = float(flat.get('outer_radius', 0.1))
    beta = math.radians(float(flat.get('helix_angle_deg', 15.0)))
    return r, R, beta, R * math.tan(beta)


@functools.lru_cache(maxsize=None)
def derive_sliding_equations(ramped: bool = False, tilted: bool = False):
    """
    Derive the sliding equations with sympy; return them as sympy expressions.

    With ``ramped`` the blade turns by phi(t), any function of time, instead of -omega t; the
    result is written with omega = -phi'(t) and omega_dot = -phi''(t) at the instant. With
    ``tilted`` the screw's axis leans by gamma from the vertical (docs/model.md §11): gravity
    in the screw's frame is (g sin gamma, 0, -g cos gamma), and the result depends on alpha
    and on the blade angle phi at the instant too (the blade turns by phi(t), as ramped).

    Returns
    -------
    symbols : tuple of sympy symbols (u, ud, ad, r, R, beta, omega, f, g), and omega_dot
        next when ramped or tilted, then (a, phi, gamma) when tilted
    udd, add, n_per_m : sympy expressions of u'', alpha'' and N/m in those symbols.

    Notes
    -----
    The kinetic energy per unit mass is T = |dp/dt|^2 / 2 with p = Rz(-omega t) S(u, alpha),
    the absolute position of the point (u, alpha) of the turning blade; the potential is g z.
    The normal reaction does no virtual work (it is normal to S_u and S_alpha); the friction
    force F = -f N v_rel / |v_rel| (v_rel = S_u u' + S_alpha alpha', the velocity relative
    to the blade) enters Lagrange's equations as the generalised forces F . S_u and
    F . S_alpha. N is the normal component of Newton's law, N/m = n . (p'' - g_vec),
    with n the unit normal of positive z component; the derivation checks that it does not
    depend on u'' or alpha'' (those accelerations are tangential).

    """
    import sympy as sp

    t = sp.symbols('t', real=True)
    r, R, beta, omega, f, g = sp.symbols('r R beta omega f g', real=True)
    u_t = sp.Function('u', real=True)(t)
    a_t = sp.Function('alpha', real=True)(t)
    u, ud, ad, udd, add, a = sp.symbols('u ud ad udd add a', real=True)
    omega_dot = sp.symbols('omega_dot', real=True)
    phi_now, gamma = sp.symbols('phi gamma', real=True)
    ramped = ramped or tilted
    gravity = sp.Matrix([g * sp.sin(gamma), 0, -g * sp.cos(gamma)]) if tilted else \
        sp.Matrix([0, 0, -g])

    p = R * sp.tan(beta)
    surface = sp.Matrix([r * sp.cos(a_t) - u_t * sp.sin(a_t),
                         r * sp.sin(a_t) + u_t * sp.cos(a_t),
                         p * a_t])
    phi = sp.Function('phi', real=True)(t) if ramped else -omega * t
    rot = sp.Matrix([[sp.cos(phi), -sp.sin(phi), 0],
                     [sp.sin(phi), sp.cos(phi), 0],
                     [0, 0, 1]])
    position = rot * surface

    def plain(expr):
        """Replace u(t), alpha(t), phi(t) and their derivatives by plain symbols."""
        if ramped:
            expr = expr.subs({phi.diff(t, 2): -omega_dot}).subs({phi.diff(t): -omega})
            expr = expr.subs({phi: phi_now})
        expr = expr.subs({u_t.diff(t, 2): udd, a_t.diff(t, 2): add})
        expr = expr.subs({u_t.diff(t): ud, a_t.diff(t): ad})
        return expr.subs({u_t: u, a_t: a})

    turn = phi if ramped else omega * t  # sympy writes sin(-omega t) as -sin(omega t)

    def cancel(expr):
        """Return expr with cos^2 + sin^2 = 1 used for the turn phi and for alpha, expanded."""
        return _cancel_squares(expr, (turn, a_t))

    # Absolute kinetic energy per unit mass; the trigonometry of omega t cancels.
    velocity = position.diff(t)
    kinetic = cancel(velocity.dot(velocity) / 2)
    lagrangian = kinetic + gravity.dot(position)

    s_u, s_a = surface.diff(u_t), surface.diff(a_t)
    normal_raw = s_u.cross(s_a)            # (p cos a, p sin a, u): z component u >= 0
    # Normal reaction from the normal component of Newton's law, in blade axes.
    accel_blade = (rot.T * position.diff(t, 2)).applyfunc(cancel)
    n_per_m = plain(cancel((accel_blade - rot.T * gravity).dot(normal_raw)))
    n_per_m = n_per_m / sp.sqrt(plain(cancel(normal_raw.dot(normal_raw))))
    if sp.expand(n_per_m.diff(udd)) != 0 or sp.expand(n_per_m.diff(add)) != 0:
        raise AssertionError('N depends on the tangential accelerations: derivation error')
    n_per_m = n_per_m.subs({udd: 0, add: 0})

    v_rel = s_u * u_t.diff(t) + s_a * a_t.diff(t)
    speed = sp.sqrt(plain(cancel(v_rel.dot(v_rel))))
    equations = []
    for q, s_q in ((u_t, s_u), (a_t, s_a)):
        euler_lagrange = lagrangian.diff(q.diff(t)).diff(t) - lagrangian.diff(q)
        generalised_friction = -f * n_per_m * plain(cancel(v_rel.dot(s_q))) / speed
        equations.append(plain(euler_lagrange) - generalised_friction)
    equations = sp.Matrix(equations)
    mass_matrix = equations.jacobian([udd, add]).applyfunc(sp.expand)
    forcing = -equations.subs({udd: 0, add: 0})
    solution = mass_matrix.LUsolve(forcing)
    symbols = (u, ud, ad, r, R, beta, omega, f, g) + ((omega_dot,) if ramped else ()) + (
        (a, phi_now, gamma) if tilted else ())
    leftover = set().union(*(e.free_symbols for e in (*solution, n_per_m))) - set(symbols)
    if leftover:
        raise AssertionError(f'the sliding equations depend on {leftover}: derivation error')
    return symbols, solution[0], solution[1], n_per_m


def _cancel_squares(expr, angles):
    """
    Return expr expanded, with sin(x)^2 written 1 - cos(x)^2 for each angle x of angles.

    The identity trigsimp would find, at a tenth of its cost: the turn of the blade cancels
    from the kinetic energy and the blade-frame acceleration this way, exactly.

    """
    import sympy as sp

    expr = sp.expand(expr)
    for angle in angles:
        s, c = sp.Dummy('s'), sp.Dummy('c')
        expr = sp.expand(expr.subs({sp.sin(angle): s, sp.cos(angle): c}))
        expr = expr.replace(lambda e: e.is_Pow and e.base == s and e.exp.is_Integer
                            and e.exp >= 2,
                            lambda e: s ** (e.exp % 2) * (1 - c ** 2) ** (e.exp // 2))
        expr = sp.expand(expr).subs({s: sp.sin(angle), c: sp.cos(angle)})
    return expr


@functools.lru_cache(maxsize=None)
def _lambdified(frictionless):
    import sympy as sp

    symbols, udd, add, n_per_m = derive_sliding_equations()
    if frictionless:            # f = 0 exactly: no 0/0 from the friction direction at V = 0
        f = symbols[7]
        udd, add = udd.subs(f, 0), add.subs(f, 0)
    return sp.lambdify(symbols, [udd, add, n_per_m], modules='numpy')


def sympy_sliding(u, u_dot, alpha_dot, *, r, R, beta, omega, f, g):
    """
    Return (u'', alpha'', N/m) of the sympy derivation (m/s^2, rad/s^2, m/s^2).

    Arguments may be numpy arrays (broadcast); beta in rad, omega in rad/s. With f > 0 the
    relative speed must not be 0 (the friction direction is undefined there).

    """
    udd, add, n_per_m = _lambdified(f == 0)(u, u_dot, alpha_dot, r, R, beta, omega, f, g)
    return np.asarray(udd, float), np.asarray(add, float), np.asarray(n_per_m, float)


@functools.lru_cache(maxsize=None)
def _lambdified_ramped():
    import sympy as sp

    symbols, udd, add, n_per_m = derive_sliding_equations(ramped=True)
    return sp.lambdify(symbols, [udd, add, n_per_m], modules='numpy')


def sympy_sliding_ramped(u, u_dot, alpha_dot, *, r, R, beta, omega, omega_dot, f, g):
    """
    Return (u'', alpha'', N/m) of the sympy derivation for a blade turning at any phi(t).

    omega = -phi' (rad/s) and omega_dot = -phi'' (rad/s^2) at the instant; otherwise as
    ``sympy_sliding`` (the relative speed must not be 0).

    """
    udd, add, n_per_m = _lambdified_ramped()(u, u_dot, alpha_dot, r, R, beta, omega, f, g,
                                             omega_dot)
    return np.asarray(udd, float), np.asarray(add, float), np.asarray(n_per_m, float)


@functools.lru_cache(maxsize=None)
def _lambdified_tilted():
    import sympy as sp

    symbols, udd, add, n_per_m = derive_sliding_equations(tilted=True)
    return sp.lambdify(symbols, [udd, add, n_per_m], modules='numpy')


def sympy_sliding_tilted(u, alpha, u_dot, alpha_dot, *, r, R, beta, omega, omega_dot, phi,
                         gamma, f, g):
    """
    Return (u'', alpha'', N/m) of the sympy derivation on a screw tilted by gamma (rad).

    alpha (rad) and the blade angle phi (rad) at the instant enter through gravity, which
    turns in the blade's frame; otherwise as ``sympy_sliding_ramped``.

    """
    udd, add, n_per_m = _lambdified_tilted()(u, u_dot, alpha_dot, r, R, beta, omega, f, g,
                                             omega_dot, alpha, phi, gamma)
    return np.asarray(udd, float), np.asarray(add, float), np.asarray(n_per_m, float)


def tilt_rotation(gamma):
    """Return R_y(gamma) (rad): frame_id from the screw's frame, (0, 0, 1) to the axis."""
    c, s = math.cos(gamma), math.sin(gamma)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def _rot(phi):
    c, s = math.cos(phi), math.sin(phi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


class CartesianModel:
    """
    Newton's law in the absolute frame for a particle on the turning blade of eq. (1).

    The point (u, alpha) of the blade is at p = Rz(phi) S(u, alpha), phi = -omega t. Twice
    differentiated,
    p'' = Rz (S_u u'' + S_a a'' + 2 S_ua u' a' + S_aa a'^2) + 2 Rz' (S_u u' + S_a a') + Rz'' S,
    and m p'' = m g_vec + N n - f N v_rel / |v_rel|, with n the unit normal (z component >= 0)
    and v_rel = Rz (S_u u' + S_a a'). The three components give a linear 3x3 system for
    (u'', a'', N/m), solved numerically at each step.

    Parameters: r, R (m), beta (rad), omega (rad/s), f, g (m/s^2); ``turning``, if given,
    a function of t (s) returning the blade angle and its first two derivatives (phi, phi',
    phi'') (rad, rad/s, rad/s^2) for a blade that does not turn uniformly (omega unused);
    ``tilt`` (rad), the screw's axis leaning from the vertical in the x-z plane: the whole
    model is then in frame_id, p = R_y(tilt) Rz(phi) S(u, alpha), gravity still (0, 0, -g)
    there (docs/model.md §11).

    """

    def __init__(self, *, r, R, beta, omega, f, g, turning=None, tilt=0.0):
        self.r, self.R, self.beta = float(r), float(R), float(beta)
        self.p = self.R * math.tan(self.beta)
        self.omega, self.f, self.g = float(omega), float(f), float(g)
        self.turning = turning or (lambda t: (-self.omega * t, -self.omega, 0.0))
        self.tilt = tilt_rotation(float(tilt))

    @classmethod
    def from_flat(cls, flat):
        """Build from flat parameter values (missing ones take the core's documented defaults)."""
        r, R, beta, _ = blade_constants(flat)
        return cls(r=r, R=R, beta=beta, omega=float(flat.get('omega', 10.0)),
                   f=float(flat.get('friction', 0.3)), g=float(flat.get('gravity', 9.81)),
                   tilt=math.radians(float(flat.get('axis_tilt_deg', 0.0))))

    def _surface(self, u, a):
        r, p = self.r, self.p
        c, s = math.cos(a), math.sin(a)
        S = np.array([r * c - u * s, r * s + u * c, p * a])
        S_u = np.array([-s, c, 0.0])
        S_a = np.array([-r * s - u * c, r * c - u * s, p])
        S_ua = np.array([-c, -s, 0.0])
        S_aa = np.array([-r * c + u * s, -r * s - u * c, 0.0])
        return S, S_u, S_a, S_ua, S_aa

    def _rotations(self, t):
        phi, dphi, ddphi = self.turning(t)
        c, s = math.cos(phi), math.sin(phi)
        rot = _rot(phi)
        d_rot = np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])  # dRz/dphi
        rot_d = dphi * d_rot
        rot_dd = dphi ** 2 * np.array([[-c, s, 0.0], [-s, -c, 0.0], [0.0, 0.0, 0.0]]) \
            + ddphi * d_rot
        return self.tilt @ rot, self.tilt @ rot_d, self.tilt @ rot_dd

    def position(self, t, y):
        """Absolute position p (m) of state y at time t (s)."""
        S = self._surface(y[0], y[1])[0]
        return self._rotations(t)[0] @ S

    def velocity(self, t, y):
        """Absolute velocity p' (m/s)."""
        u, a, ud, ad = y
        S, S_u, S_a, _, _ = self._surface(u, a)
        rot, rot_d, _ = self._rotations(t)
        return rot @ (S_u * ud + S_a * ad) + rot_d @ S

    def relative_velocity(self, t, y):
        """Velocity relative to the blade, in absolute axes (m/s)."""
        u, a, ud, ad = y
        _, S_u, S_a, _, _ = self._surface(u, a)
        return self._rotations(t)[0] @ (S_u * ud + S_a * ad)

    def normal(self, t, y):
        """Return the unit normal of the blade at the particle, z component >= 0, absolute axes."""
        _, S_u, S_a, _, _ = self._surface(y[0], y[1])
        n = np.cross(S_u, S_a)
        return self._rotations(t)[0] @ (n / np.linalg.norm(n))

    def accelerations(self, t, y):
        """
        Return (u'', alpha'', N/m) from the 3x3 system (sliding).

        From rest (V = 0) friction opposes the frictionless acceleration, the way the
        particle starts to slide.

        """
        u, a, ud, ad = y
        S, S_u, S_a, S_ua, S_aa = self._surface(u, a)
        rot, rot_d, rot_dd = self._rotations(t)
        v_blade = S_u * ud + S_a * ad
        n = np.cross(S_u, S_a)
        n = rot @ (n / np.linalg.norm(n))
        friction_dir = np.zeros(3)
        if self.f != 0.0 and (ud != 0.0 or ad != 0.0):
            v_rel = rot @ v_blade
            friction_dir = v_rel / np.linalg.norm(v_rel)
        elif self.f != 0.0:
            f, self.f = self.f, 0.0
            udd, add, _ = self.accelerations(t, y)
            self.f = f
            start = rot @ (S_u * udd + S_a * add)
            if np.linalg.norm(start) > 0.0:
                friction_dir = start / np.linalg.norm(start)
        known = rot @ (2.0 * S_ua * ud * ad + S_aa * ad * ad) + 2.0 * rot_d @ v_blade \
            + rot_dd @ S
        matrix = np.column_stack([rot @ S_u, rot @ S_a, -(n - self.f * friction_dir)])
        rhs = np.array([0.0, 0.0, -self.g]) - known
        return np.linalg.solve(matrix, rhs)

    def at_rest(self, t, u, a):
        """
        Return (N/m, |F|/m) of a particle held at rest on the blade at (u, a) at t (m/s^2).

        Held, it moves with the blade's point, p'' = Rz'' S; the contact gives p'' - g_vec:
        its normal part is N/m, the rest the friction F/m that must hold it.

        """
        S, _, _, _, _ = self._surface(u, a)
        needed = self._rotations(t)[2] @ S - np.array([0.0, 0.0, -self.g])
        n = self.normal(t, (u, a, 0.0, 0.0))
        normal = needed @ n
        return normal, np.linalg.norm(needed - normal * n)

    def blade_point_velocity(self, t, x):
        """Return the velocity (m/s) of the blade's material point at x (m) at t."""
        rot, rot_d, _ = self._rotations(t)
        return rot_d @ (rot.T @ x)

    def sheet_coordinates(self, t, x, a_near):
        """
        Return (u, alpha, gap) of the blade sheet under x (m) at t: alpha nearest a_near.

        gap (m) is the height of x above that sheet along the axis, in the blade's frame.

        """
        X, Y, Z = self._rotations(t)[0].T @ x
        u = math.sqrt(max(X * X + Y * Y - self.r ** 2, 0.0))
        # X + iY = (r + iu) e^(i alpha), eq. (1).
        a = math.atan2(Y, X) - math.atan2(u, self.r)
        a += 2.0 * math.pi * round((a_near - a) / (2.0 * math.pi))
        return u, a, Z - self.p * a

    def rhs(self, t, y):
        """Return the first-order right-hand side [u', alpha', u'', alpha'']."""
        udd, add, _ = self.accelerations(t, y)
        return np.array([y[2], y[3], udd, add])

    def solve(self, y0, t_end, t_eval=None, *, t0=0.0, u_min=None, u_max=None, v_min=1e-9,
              rtol=1e-12, atol=1e-14):
        """
        Integrate from y0 at t0 (default 0) to t_end (s) with DOP853; stop at the first event.

        Terminal events: N/m reaches 0 from above, u reaches u_min or u_max (if given), the
        relative speed falls to v_min (m/s; only with friction). Returns the solve_ivp result;
        ``result.t_stop`` is where it stopped (t_end if no event).

        """
        events = [lambda t, y: self.accelerations(t, y)[2]]
        if u_min is not None:
            events.append(lambda t, y: y[0] - u_min)
        if u_max is not None:
            events.append(lambda t, y: u_max - y[0])
        if self.f != 0.0:
            events.append(lambda t, y: np.linalg.norm(self.relative_velocity(t, y)) - v_min)
        for event in events:
            event.terminal = True
            event.direction = -1
        if t_eval is not None:
            t_eval = np.asarray(t_eval, float)
        result = solve_ivp(self.rhs, (float(t0), t_end), np.asarray(y0, float), method='DOP853',
                           t_eval=t_eval, events=events, rtol=rtol, atol=atol,
                           dense_output=True)
        if result.status < 0:
            raise RuntimeError(result.message)
        result.t_stop = float(t_end)
        if result.status == 1:
            result.t_stop = min(float(te[0]) for te in result.t_events if len(te))
        return result


class HybridReference:
    """
    Sliding (the Cartesian model), flight and landing, written here from the parametrisation.

    Sliding follows ``CartesianModel.solve`` until N falls to 0 (then a flight), u reaches an
    edge (the reference then ends) or the relative speed falls to v_min: then at rest, held
    while the blade's friction can hold it, f N >= |F| (``CartesianModel.at_rest``, looked
    at in 1e-4 s steps, the root by brentq), sliding from rest after that. A flight is the
    parabola of gravity (0, 0, -g) in the model's frame, until its height above the sheet
    below (tracked in 1e-4 s steps, the root by brentq) is 0: a landing, which keeps the
    tangential part of the velocity relative to the blade (the normal part is lost), and
    sliding goes on (or a flight at once, if N < 0 there). ``run`` returns the segments
    [(kind, t0, t1, data)]: data is the solve_ivp result of a sliding segment, (x0, v0) of a
    flight, the state at rest when stuck; and the events [(type, t)] (lift_off, landing,
    stick, slip).

    """

    FLIGHT_STEP = 1e-4  # s

    def __init__(self, model, u_min, u_max=None):
        self.model, self.u_min, self.u_max = model, u_min, u_max

    def position(self, segment, t):
        """Return where the particle is (m) at t (s) within a segment of ``run``."""
        kind, t0, _, data = segment
        if kind == 'sliding':
            return self.model.position(t, data.sol(t))
        if kind == 'stuck':
            return self.model.position(t, data)
        return self._ballistic(data, t - t0)[0]

    def _ballistic(self, data, tau):
        x0, v0 = data
        gravity = np.array([0.0, 0.0, -self.model.g])
        return x0 + v0 * tau + 0.5 * gravity * tau * tau, v0 + gravity * tau

    def _normal_per_mass(self, t, y):
        return self.model.accelerations(t, y)[2]

    def _stuck(self, segments, events, t, y, t_end):
        """Hold the particle at rest from t; return (t, state) where it slips, or t_end."""
        from scipy.optimize import brentq

        def margin(t_):
            normal, hold = self.model.at_rest(t_, y[0], y[1])
            return self.model.f * normal - hold

        rest = np.array([y[0], y[1], 0.0, 0.0])
        if margin(t) < 0.0:  # not held: it slides on from rest
            return t, rest
        events.append(('stick', t))
        t1, h = t, self.FLIGHT_STEP
        while margin(t1 + h) >= 0.0:
            t1 += h
            if t1 >= t_end:
                segments.append(('stuck', t, t_end, rest))
                return t_end, rest
        slip = brentq(margin, t1, t1 + h, xtol=1e-15, rtol=1e-15)
        segments.append(('stuck', t, slip, rest))
        events.append(('slip', slip))
        return slip, rest

    def run(self, y0, t_end):
        """Run from the blade state y0 at t = 0 to t_end (s) or the first end of sliding."""
        from scipy.optimize import brentq

        segments, events, t, y = [], [], 0.0, np.asarray(y0, float)
        while t < t_end:
            if self._normal_per_mass(t, y) > 0.0:
                sol = self.model.solve(y, t_end, t0=t, u_min=self.u_min, u_max=self.u_max)
                segments.append(('sliding', t, sol.t_stop, sol))
                if sol.status == 1 and len(sol.t_events[-1]) and self.model.f != 0.0:
                    t, y = self._stuck(segments, events, sol.t_stop, sol.sol(sol.t_stop), t_end)
                    if t >= t_end:
                        return segments, events
                    continue
                if sol.status != 1 or len(sol.t_events[0]) == 0:
                    return segments, events  # the end, or an edge
                t, y = sol.t_stop, sol.sol(sol.t_stop)
            data = (self.model.position(t, y), self.model.velocity(t, y))
            events.append(('lift_off', t))
            a_near, tau, h = y[1], 0.0, self.FLIGHT_STEP

            def gap(tau_, a_ref):
                return self.model.sheet_coordinates(t + tau_, self._ballistic(data, tau_)[0],
                                                    a_ref)

            while True:
                if t + tau + h > t_end:
                    segments.append(('flight', t, t_end, data))
                    return segments, events
                u, a, g_new = gap(tau + h, a_near)
                if g_new <= 0.0 and tau + h > 1e-9:
                    break
                tau, a_near = tau + h, a
            hit = brentq(lambda s: gap(s, a_near)[2], tau, tau + h, xtol=1e-15, rtol=1e-15)
            segments.append(('flight', t, t + hit, data))
            u, a, _ = gap(hit, a_near)
            t = t + hit
            x, v = self._ballistic(data, hit)
            v_rel = v - self.model.blade_point_velocity(t, x)
            n = self.model.normal(t, (u, a, 0.0, 0.0))
            v_t = v_rel - (v_rel @ n) * n
            rot = self.model._rotations(t)[0]
            _, S_u, S_a, _, _ = self.model._surface(u, a)
            rates = np.linalg.lstsq(np.column_stack([rot @ S_u, rot @ S_a]), v_t, rcond=None)[0]
            events.append(('landing', t))
            y = np.array([u, a, rates[0], rates[1]])
        return segments, events


def disk_rhs(t, y, *, omega, f, g):
    """
    Eq. (16): the particle on a flat disk turning by -omega t, in polar coordinates.

    With beta = 0 and r = 0, eq. (5) puts the particle at polar radius rho = u and at the
    angle theta = omega t - alpha (measured clockwise from the y axis), so theta' = w =
    omega - alpha'. The weight is carried by N = m g; friction f m g opposes the relative
    velocity, whose components along (e_rho, e_theta) are (rho', rho (theta' - omega)) =
    (rho', -rho alpha'), of size V = sqrt(rho'^2 + rho^2 alpha'^2). The polar components of
    the absolute acceleration give
        rho'' - rho w^2 = -f g rho' / V
        rho theta'' + 2 rho' theta' = f g rho alpha' / V,  theta'' = -alpha'', so
        rho''   = rho w^2 - f g rho' / V
        alpha'' = 2 rho' w / rho - f g alpha' / V.
    y = [rho, alpha, rho', alpha'].

    """
    rho, _, rho_d, a_d = y
    w = omega - a_d
    speed = math.hypot(rho_d, rho * a_d)
    drag = f * g / speed if f else 0.0
    return [rho_d, a_d, rho * w * w - drag * rho_d, 2.0 * rho_d * w / rho - drag * a_d]


@functools.lru_cache(maxsize=None)
def blade_level_set(r, p, omega):
    """Return numeric (grad G, Hessian of G, d(grad G)/dt, G_tt) for the turning blade."""
    import sympy as sp

    x, y, z, t = sp.symbols('x y z t', real=True)
    phi = -omega * t
    bx = sp.cos(phi) * x + sp.sin(phi) * y
    by = -sp.sin(phi) * x + sp.cos(phi) * y
    u = sp.sqrt(bx ** 2 + by ** 2 - r ** 2)
    alpha = sp.atan2(by, bx) - sp.atan2(u, r)
    level = z - p * alpha
    coords = (x, y, z)
    grad = [sp.diff(level, c) for c in coords]
    hess = [[sp.diff(g, c) for c in coords] for g in grad]
    grad_t = [sp.diff(g, t) for g in grad]
    level_tt = sp.diff(level, t, 2)
    args = (x, y, z, t)
    return tuple(sp.lambdify(args, e, 'math') for e in (grad, hess, grad_t, level_tt))


class TwoContactModel:
    """
    Newton's law with the blade and the casing as constraints, in the absolute frame.

    The state is the absolute position and velocity (x, y, z, vx, vy, vz); the blade is the
    level set G(x, y, z, t) = 0 of G = z - p alpha(x, y, t), the casing x^2 + y^2 = R^2. At
    each step a 5x5 linear system gives the acceleration and both normal forces from m a = F
    and the second time derivatives of both constraints. gravity (m/s^2) is the vector in
    the screw's frame: (0, 0, -g) on a vertical screw, (g sin gamma, 0, -g cos gamma) tilted.

    """

    def __init__(self, r, p, big_r, omega, f1, f2, gravity):
        self.big_r, self.omega, self.f1, self.f2 = big_r, omega, f1, f2
        self.gravity = np.array(gravity, dtype=float)
        self.funcs = blade_level_set(r, p, omega)

    def rhs(self, t, state):
        """Return the state's derivative at t (s)."""
        return np.concatenate([state[3:], self._solve(t, state)[:3]])

    def normal_forces(self, t, state):
        """Return (N1/m, N2/m), m/s^2: the blade's and the casing's reactions at t (s)."""
        return tuple(self._solve(t, state)[3:])

    def _solve(self, t, state):
        """Return (the acceleration, N1/m, N2/m) of the 5x5 system at t (s)."""
        pos, vel = np.array(state[:3]), np.array(state[3:])
        grad, hess, grad_t, level_tt = (f(*pos, t) for f in self.funcs)
        grad, hess, grad_t = np.array(grad), np.array(hess), np.array(grad_t)
        n1 = grad / np.linalg.norm(grad)                      # upward: dG/dz = 1
        w = vel - np.array([self.omega * pos[1], -self.omega * pos[0], 0.0])
        e_r = np.array([pos[0], pos[1], 0.0]) / math.hypot(pos[0], pos[1])
        blade = n1 - self.f1 * w / np.linalg.norm(w)          # per unit N1
        wall = -e_r - self.f2 * vel / np.linalg.norm(vel)      # per unit N2
        matrix = np.zeros((5, 5))
        rhs = np.zeros(5)
        matrix[:3, :3] = np.eye(3)
        matrix[:3, 3], matrix[:3, 4] = -blade, -wall
        rhs[:3] = self.gravity
        matrix[3, :3] = grad                                  # d^2 G / dt^2 = 0
        rhs[3] = -(vel @ hess @ vel + 2.0 * grad_t @ vel + level_tt)
        matrix[4, :3] = [pos[0], pos[1], 0.0]                 # d^2 (rho^2) / dt^2 = 0
        rhs[4] = -(vel[0] ** 2 + vel[1] ** 2)
        return np.linalg.solve(matrix, rhs)
