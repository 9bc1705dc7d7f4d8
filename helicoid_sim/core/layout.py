"""
The engine's data layout: one member's parameters and state as rows of float64.

Parameters: a row in the order of ``PARAMS`` (SI, as members.Members); the state: a row at
the ``S_*`` offsets. Phase and event codes are small integers stored as floats; all of it is
read by the compiled engine as compile-time constants.

"""

from .results import EVENT_TYPES, MOVING_PHASES, TERMINAL_PHASES

# Parameters of one member, in row order (members.Members has a field of each name).
PARAMS = ('r', 'p', 'inner_radius', 'outer_radius', 'u_inner_edge', 'u_max', 'rho_max',
          'closed', 'conveyor_height', 'friction', 'f_static', 'f_casing', 'gravity', 'mass',
          'omega', 'omega_accel_limit', 'end_time', 'rtol', 'atol', 'u0', 'a0', 'ud0', 'ad0', 'z0',
          'tilt', 'g_axial', 'g_cross')
(P_R, P_P, P_RIN, P_ROUT, P_U_INNER, P_U_MAX, P_RHO_MAX, P_CLOSED, P_TOP, P_F1, P_FS, P_F2,
 P_G, P_MASS, P_OMEGA, P_ACCEL, P_END, P_RTOL, P_ATOL, P_U0, P_A0, P_UD0, P_AD0,
 P_Z0, P_TILT, P_G_AXIAL, P_G_CROSS) = range(27)
PARAM_WIDTH = len(PARAMS)

# Phases. The moving ones first; a finished member keeps its last moving phase (whose rules
# give the forces of its held sample) and a terminal code.
SLIDING, STUCK, FLIGHT, LIFTING, CARRIED, ON_CASING = range(6)
DISCHARGED, IN_HOLE, AT_SHAFT, UNDER_BLADE, ENDED, ERROR = range(6, 12)
PHASE_NAMES = MOVING_PHASES + TERMINAL_PHASES  # the names of the codes above, in order
NOT_FINISHED = -1.0

# Events that end a segment (pending); NONE: no event pending. RAMP_END: the blade's ramp
# has reached its target (a segment boundary, not logged); SLIP: static friction stops
# holding a particle at rest while the blade's speed ramps.
NONE = -1
LIFT_OFF, STOP, INNER, CASING, END, LANDING, UNDER, LEAVE, PAINLEVE, DISCHARGE, RAMP_END, \
    SLIP = range(12)

# Events of the log (results.EVENT_TYPES but the restart, which the Simulator logs), as
# codes: EVENT_NAMES[code].
EVENT_NAMES = tuple(name for name in EVENT_TYPES if name != 'restart')
(EV_LIFT_OFF, EV_LANDING, EV_STICK, EV_SLIP, EV_AT_CASING, EV_DISCHARGE, EV_IN_HOLE,
 EV_AT_SHAFT, EV_UNDER_BLADE, EV_END_TIME, EV_LEAVE_CASING, EV_ERROR) = range(12)
# What an event's variant (E_AUX) says: which of the texts of output.event_detail.
AUX_NONE, AUX_ONTO_WALL, AUX_ON_EDGE, AUX_UNDERFLOW, AUX_PAINLEVE = range(5)

# A snapshot: the state of a member at one time, what output.py turns into samples.
# Q_PHASE is the moving phase (its force rules), Q_TERM the terminal phase or NOT_FINISHED;
# u, a, u', a' the blade state (below the particle off the blade); the absolute position
# and velocity; the blade angle phi (rad), speed omega (rad/s) and angular acceleration
# omega' (rad/s^2, while it ramps); s1 (lifting); the x (m) of the run's start point (for
# the start's height in frame_id on a tilted screw). Positions are in the screw's frame.
(Q_T, Q_PHASE, Q_TERM, Q_U, Q_A, Q_UD, Q_AD, Q_X, Q_Y, Q_Z, Q_VX, Q_VY, Q_VZ, Q_PHI,
 Q_OMEGA, Q_S1, Q_OMEGA_DOT, Q_X0) = range(18)
SNAP_WIDTH = 18

# An event record: its code, the energy it took (J), its variant and a number the text
# quotes, then the snapshot just after it (its time is the event's).
E_CODE, E_LOST, E_AUX, E_VALUE = range(4)
E_SNAP = 4
EVENT_WIDTH = E_SNAP + SNAP_WIDTH

# The state of a member. Time inside the engine is tau = t - T0, from the segment's start
# (absolute time t = T0 + tau); the blade angle is phi = PHI0 - OMEGA tau - OMEGA_DOT tau^2 / 2
# in a segment while its speed ramps (tau < RAMP_TAU), then it turns at TARGET (ramp.profile).
S_PHASE, S_TERM = 0, 1  # the moving phase and the terminal one (or NOT_FINISHED)
S_T0 = 2            # the segment's start, absolute s
S_TAU = 3           # how far the segment has got (its end at an event), s from T0
S_TAU_BOUND, S_T_RUN, S_T_BOUND = 4, 5, 6  # end time (s from T0), last (re)start, end (abs)
S_PHI0 = 7          # blade angle at T0, rad (within [-pi, pi])
S_OMEGA = 8         # blade speed at the segment's start, rad/s
S_S1 = 9            # lifting: the sign of alpha' that the blade friction opposes
S_Y = 10            # the solver's state (4) at the end of its last step
S_F = 14            # its derivative (4)
S_H = 18            # the next step size, s
S_HAS_STEP = 19     # 1 when a step was taken in the segment
S_TAU_OLD, S_TAU_NEW = 20, 21  # the last step: from TAU_OLD to TAU_NEW (s from T0)
S_Y_OLD = 22        # the state (4) at TAU_OLD
S_COEFFS = 26       # its interpolant, 7 x 4
S_G = 54            # the values of the segment's events at the last look (5)
S_PEND, S_PEND_TAU, S_PEND_Y = 59, 60, 61  # the pending event (code, NONE), tau, state (4)
S_POS0, S_VEL0 = 65, 68  # flight: position (3, m) and velocity (3, m/s) at T0
S_A_PREV = 71       # flight: alpha of the sheet below at the last sub-step's start
S_A_END = 72        # ... and at its end
S_H_FLIGHT = 73     # flight, or at rest while the blade ramps: the sub-step, s
S_TURNS = 74        # on the wall: the turn count of the edge below
S_EVENTS = 75       # events written to the event buffer since it was emptied
S_OMEGA_DOT = 76    # the blade's angular acceleration in the segment's ramp, rad/s^2
S_RAMP_TAU = 77     # when the ramp reaches the target, s from T0 (0: no ramp)
S_TARGET = 78       # the speed after the ramp, rad/s
S_CHAIN = 79        # 1 + the row of its current top in a chain of tops (below); 0: none
S_X0 = 80           # x (m, the screw's frame) of the run's start point
S_HELD = 81         # the held snapshot of a finished member
STATE_WIDTH = S_HELD + SNAP_WIDTH
N_EVENTS = 5        # events looked for per phase, at most

# A chain of tops: a member that stands for several grains (the node's cloud, stream.py),
# each its own screw image of the member, has one top per grain, in the rows of a tops
# array linked in the order the member meets them. Row j: the member's top for grain j (m,
# its P_TOP while it is the current one), the row of the next (-1: the last, whose crossing
# ends the run), and when the member crossed it (s, absolute; NaN before).
T_Z, T_NEXT, T_T = range(3)
TOP_WIDTH = 3
