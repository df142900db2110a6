"""Array layout of the physics kernel: what each slot of its plain arrays holds.

The kernel (:mod:`vibro_ros.model.kernel`) works on flat float64/int64 arrays so that one
compiled function serves one lane (Stepper) and many lanes (BatchStepper). Per lane:

``S`` (NS,) hybrid state, SI, paper axes (x forward, y up)::

    0 x1, 1 y1, 2 vx1, 3 vy1   body position [m] and velocity [m/s]
    4 xf, 5 zf, 6 vxf, 7 vzf   feet position [m] and velocity [m/s] (vxf of massless feet is
                               their algebraic slip velocity, stored for output)
    8 work_in, 9 damper_loss, 10 friction_loss, 11 stop_loss, 12 ground_loss   energy [J]

``M`` (NM,) int64: feet mode (Mode codes), the two legs' end-stop states (STOP_*), the body's
floor contact (BODY_*), the period count, the outcome code (OK or ERR_*), lift-offs counted,
switches made, the fold stop's state (STOP_FREE / STOP_SHORT / STOP_SHORT_RELEASED), the
ground intervals of the feet and the body.

``A`` (NA,) float64: flight shape of massless feet (u, y [m], leg lengths [m]), the impact
losses booked so far [J], the time of the failure [s], the time from which lift-offs count,
the rotors' state, the friction under the feet and the body, the stored energy at the reset.

``P`` (NP,) float64: parameters and the derived rest geometry (rows named in ``P_NAMES``).
"""

from __future__ import annotations

NS = 13
X1, Y1, VX1, VY1, XF, ZF, VXF, VZF, WORK, DAMP, FRIC, STOPL, GROUNDL = range(NS)

NM = 11
FEET, STOP1, STOP2, BODY, STEPS, OUTCOME, LIFTOFFS, EVENTS, FOLD, ZONE_F, ZONE_B = range(NM)
# ZONE_F, ZONE_B: the interval of the ground (cut at the friction zones' edges, see
# ground.partition) that the feet's x_f and the body's x1 are in.

NA = 17
(SHAPE_U, SHAPE_Y, SHAPE_L1, SHAPE_L2, IMPACT, FAIL_T, LIFT_FROM, ROT_T0, ROT_A1, ROT_W1, ROT_A2,
 ROT_W2, MUS_F, MUK_F, MUS_B, MUK_B, STORED0) = range(NA)
# ROT_*: the rotors' angles [rad] and speeds [rad/s] at the time ROT_T0 [s] (the period's
# start; the unbalanced exciter's closed-form motion runs from there). MUS_F .. MUK_B: the
# friction coefficients under the feet and under the body (their zones'). STORED0: the stored
# energy at the reset [J] (the ledger audits the change from there).

P_NAMES = ("m1", "g", "k1", "k2", "c1", "c2", "mu_s", "mu_k", "mf", "a0x", "b0x", "h", "l10",
           "l20", "p1", "p2", "rx", "ry", "um", "xa", "xw", "xp", "xo", "ya", "yw", "yp", "yo",
           "fx", "fy", "ks", "cs", "lmin1", "lmax1", "lmin2", "lmax2", "kg", "cg", "clear",
           "free1", "free2", "fk1", "fk2", "n_sub", "period", "h_stiff", "lfold", "evtol",
           "exm", "rotors", "me", "rdir", "tau", "wmax", "amax", "wc1", "wc2", "gn", "gt",
           "nedges")
MAX_EDGES = 16     # 2 * ground.MAX_ZONES
P_BASE = len(P_NAMES)
(M1, G, K1, K2, C1, C2, MU_S, MU_K, MF, A0X, B0X, H, L10, L20, P1, P2, RX, RY, UM, XA, XW, XP,
 XO, YA, YW, YP, YO, FX, FY, KS, CS, LMIN1, LMAX1, LMIN2, LMAX2, KG, CG, CLEAR, FREE1, FREE2,
 FK1, FK2, NSUB, PERIOD, HSTIFF, LFOLD, EVTOL, EXM, ROTORS, ME, RDIR, TAU, WMAX, AMAX, WC1, WC2,
 GN, GT, NEDGES) = range(P_BASE)
# exm: 0 the ideal generator, 1 the unbalanced rotors (rotors, me [kg*m], rdir [rad], tau [s],
# wmax [rad/s], amax [rad/s^2], wc1/wc2: the rotors' speed commands [rad/s]). gn, gt: gravity
# normal to the ground (g*cos(incline)) and its forward component (-g*sin(incline)) [m/s^2].
# EDGES: the ground's zone edges (nedges of them, increasing) [m]; ZMU: (mu_s, mu_k) of the
# nedges + 1 intervals they cut the ground into.
EDGES = P_BASE
ZMU = EDGES + MAX_EDGES
NP = ZMU + 2 * (MAX_EDGES + 1)
# lfold: the fold stop's limit [m], the least height of hinge D above the feet's hinge line
# (feet of mass with end stops; -inf: no fold stop). evtol: the width [s] to which switch
# instants are bracketed (EVENT_TOLERANCE unless a study asks for less).
# fk1, fk2: how a leg's unloaded length is known: FREE_FIXED (free1/free2), FREE_KEEP (a leg
# with neither stiffness nor preload keeps its current length), FREE_UNDEFINED (preloaded,
# zero stiffness: flight of massless feet is undefined).
FREE_FIXED, FREE_KEEP, FREE_UNDEFINED = 0, 1, 2

# Feet modes (= vibro_ros.model.state.Mode values, the ROS contact_mode codes).
STICK, SLIP_FORWARD, SLIP_BACKWARD, FLIGHT = 0, 1, 2, 3
# End-stop states of a leg: clear of its stops, pressing on the short or long stop, or
# released (the stop's spring-damper would pull, so it carries no force while the leg
# withdraws faster than the stop relaxes).
STOP_FREE, STOP_SHORT, STOP_SHORT_RELEASED, STOP_LONG, STOP_LONG_RELEASED = 0, 1, 2, 3, 4
# The body's bottom on the floor: clear, pressing and sticking / sliding forward / backward,
# or released (as for the stops).
BODY_FREE, BODY_STICK, BODY_SLIP_FORWARD, BODY_SLIP_BACKWARD, BODY_RELEASED = 0, 1, 2, 3, 4

# Switching functions (NG): 0-2 the feet's (by feet mode: STICK slip_backward, slip_forward,
# liftoff; SLIP stop, liftoff; FLIGHT touchdown), 3-4 leg 1's stop, 5-6 leg 2's stop, 7-9 the
# body's floor contact, 10-11 the fold stop, 12-13 and 14-15 the zone edges left and right
# of the feet and of the body. A function that goes from >= 0 to < 0 ends its
# part's state.
NG = 16
G_FEET, G_STOP1, G_STOP2, G_BODY, G_FOLD, G_ZONE_F, G_ZONE_B = 0, 3, 5, 7, 10, 12, 14

# Outcome codes (M[OUTCOME]).
OK, ERR_PAINLEVE, ERR_TOUCHDOWN, ERR_CHATTER, ERR_INVERTED, ERR_NONFINITE, ERR_FLIGHT, ERR_SHAPE = range(8)

# Columns of the per-period record (one row per period; simulate.COLUMNS is a subset).
RECORD = ("t", "x", "y", "vx", "vy", "ax", "ay", "feet_x", "feet_z", "feet_vx", "feet_vz",
          "mode", "normal_force", "friction_force", "friction_utilization", "leg1_length",
          "leg2_length", "leg1_force", "leg2_force", "excitation_x", "excitation_y",
          "external_x", "external_y", "work_in", "kinetic", "spring", "gravity", "damper_loss",
          "friction_loss", "impact_loss", "stop_loss", "ground_loss", "body_normal_force",
          "body_friction_force", "body_contact", "leg1_stop", "leg2_stop", "events", "fold_height",
          "fold_stop", "fold_force", "initial_energy", "rotors", "rotor1_angle", "rotor1_speed",
          "rotor2_angle", "rotor2_speed")
NR = len(RECORD)
R = {name: i for i, name in enumerate(RECORD)}

MAX_EVENTS_PER_STEP = 16     # mode switches per period (and sub-step) before the run stops
EVENT_TOLERANCE = 1e-10      # switch instants are bracketed to this width [s] (spec: <= 1e-9);
# the default of a lane's P[EVTOL]
ROOT_ITERATIONS = 100        # Illinois iterations per switch (converges in ~10)
# Normal force, relative to the weight, counted as zero when choosing a landing mode.
CONTACT_TOLERANCE = 1e-9
# RK4 steps keep |lambda*h| below this: n_sub equal sub-steps per period for the legs (feet of
# mass on them), and steps of at most h_stiff while a stop or the floor is engaged.
SUBSTEP_LAMBDA_H = 0.5
