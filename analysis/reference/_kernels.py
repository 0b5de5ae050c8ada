"""Numba kernels of the reference solver: the plate and its root finder, and the exact
event-driven loop.  The paper's stepped scheme is in :mod:`._stepped`.

The exact kernels stay in one module on purpose: numba's on-disk cache (cache=True) is
keyed on the file that defines a function, not on the files of its jitted callees, so
kernels that call each other across files could keep running stale code after an edit.
The stepped scheme calls nothing jitted from here (:mod:`._stepped` says how that is
kept true).

The plate and the root finder
=============================
The plate's law, its phase bookkeeping and the first-contact root finder of the exact
kernels (the stepped scheme has its own copy of the plate's law, checked equal).

Parameter vector ``params`` (float64, :data:`NPARAMS`; built by
:func:`analysis.reference.engine.make_params`)::

    params[G]      gravity g (>= 0)
    params[W]      plate angular frequency omega (> 0)
    params[PA], params[PB], params[PC]   z_p(t) = PA sin(wt) + PB cos(wt) + PC
                 ('sin': PA = a, PB = PC = 0; 'one_minus_cos': PA = 0, PB = -a, PC = a)
    params[AMP]    a = hypot(PA, PB)
    params[E], params[EW]            restitution e (bead-bead), e' (bead-plate)
    params[TC], params[VST]          TC-model time, cluster threshold speed
    params[INFL]   1 if the plate acceleration ever drops below -g (Gamma > 1), else 0
    params[PSI1]   arcsin(1/Gamma) (0 without gravity)
    params[DEL]    plate phase offset delta: z_p'' = -a w^2 sin(wt + delta)
    params[DCV]    length (in phase) of the convex part of a period, pi - 2 psi1
    params[PER]    period 2 pi / w
    params[WCAP]   longest time window one root search covers before it re-schedules
    params[EVERY]  stepped scheme: 1 collides every overlapping pair (approaching or not), 0 approaching only

The root finder (:func:`plate_search`)
--------------------------------------
Bead k (the lowest bead not riding on the plate) flies freely; the surface it can
hit moves with the plate, at height z_p(t) + off - 1/2 where off = m + 1/2 when the
m beads below ride on the plate (off = 1/2 for the bare plate).  The gap is

    f(t) = z_k(t) - off - z_p(t),   f(t0 + tau) = f0 + d0 tau - g tau^2/2 - P(tau),

with f0, d0 the gap and relative velocity at the search start t0 and
P(tau) = z_p(t0+tau) - z_p(t0) - v_p(t0) tau, i.e. (x = w tau)

    P = (z_p(t0) - PC) (cos x - 1) + (v_p(t0)/w) (sin x - x).

P is evaluated as written with cos x - 1 = -2 sin^2(x/2) and a series for
sin x - x at small x, so f keeps full *relative* accuracy near tau = 0: a bead that
just left the plate with a relative speed of 1e-12 still sees its next contact at
the right time.

Why no root can be missed, and none invented.  f'' = -g - z_p''(t).  For the
plate laws here z_p'' = -a w^2 sin(wt + delta), so f'' changes sign only where
sin(wt + delta) = 1/Gamma, i.e. at the two *inflection phases* psi1 = arcsin(1/Gamma)
and pi - psi1 of every period (for the sin law: where Gamma sin(wt) = 1).  If
Gamma <= 1 there is none and f is concave everywhere.  Between consecutive
inflection times f is therefore either convex (f'' >= 0: the plate falls faster
than gravity) or concave (f'' <= 0).  On such a piece f' is monotone, so f has at
most one interior extremum; it is found by a safeguarded Newton/bisection on f'
(which is monotone and brackets its own zero), and the piece then splits into at
most two sub-pieces on which f is monotone.  A monotone function has at most one
root on an interval, and it has one exactly when its end values differ in sign:

* concave piece [ta, tb] with f(ta) >= 0: {f >= 0} is an interval containing ta,
  so a root exists iff f(tb) <= 0, and it lies on the decreasing branch
  [max(ta, t_max), tb];
* convex piece: if f'(ta) >= 0, f only grows -- no root; else f decreases to its
  minimum t_min (zero of f', or tb); a root exists iff f(t_min) <= 0, on [ta, t_min].

The decisive quantity for a grazing trajectory is thus f at an accurately located
minimum (insensitive, to second order, to the error in t_min), never a sample of f
on a grid: a graze is reported iff the computed minimum gap is <= 0, so the only
ambiguity left is the rounding of f itself (~1e-16 d).  The root on a monotone
sub-piece is bracketed and polished by Newton's method safeguarded by bisection;
on a convex decreasing branch Newton from the left, and on a concave decreasing
branch Newton from the right, converge monotonically, so a step never jumps over
the root.  The pieces are walked in time order and the search stops at the first
root.  The search window is bounded from both ends by the plate's range: f > 0 while
the bead is above max z_p + off, and f < 0 once it is below min z_p + off.

Contact at the search start (f0 = 0 within rounding) is decided analytically:
approaching (d0 < 0) is a collision now; |d0| below the time resolution of the
clock while the plate pushes (z_p'' >= -g, concave phase) is a *persistent
contact*: the bead rides on the plate (kind JOIN), it is not a root; otherwise the
bead is separating and the search looks for the next root.


The exact event-driven loop
===========================
See :mod:`analysis.reference` for the physics.  Free bead j >= m flies from
(t_ref[j], z_ref[j], v_ref[j]): its height at t is z_ref + v_ref (t - t_ref) -
g (t - t_ref)^2 / 2 (delayed-state update: only beads that collide are touched).
Beads 0 .. m-1 ride on the plate (persistent contact), z_j = z_p(t) + j + 1/2.

As in DynamO or NaokiHori/Collision, each event type has a *prediction* (when) and
an *execution* (what), with a small dispatcher (:func:`run_exact`) between them:

=============  =========================  ================================================
event          prediction                 execution
=============  =========================  ================================================
pair contact   ``_pair_time`` (linear)    :func:`on_pair_contact`: :func:`collide_pair`, or
                                          the cluster formation :func:`form_cluster`
plate contact  :func:`predict_plate`      :func:`on_plate_event`: :func:`collide_plate`,
               (:func:`plate_search`)     :func:`collide_stack_top`, :func:`join_plate`,
                                          :func:`stick_to_plate`
take-off       :func:`next_takeoff`       :func:`on_takeoff` (the stack's release)
sample         the sample times           the observer :func:`observe_sample`
=============  =========================  ================================================

The state is arrays the caller owns (:data:`ExactState`), so a run can be chunked for
progress without changing a bit.  ``_nrt=False``: the kernels allocate nothing, and
numba's reference counting of every array handed to a handler made the loop 3x slower.
"""

from __future__ import annotations

import math
from collections import namedtuple

from numba import njit

G, W, PA, PB, PC, AMP, E, EW, TC, VST, INFL, PSI1, DEL, DCV, PER, WCAP, EVERY = range(17)
NPARAMS = 17

TWO_PI = 2.0 * math.pi
EPS = 2.220446049250313e-16
#: a gap below GAP_TOL * (1 + |z|) counts as contact (rounding of positions)
GAP_TOL = 1e-14
INF = math.inf

# kinds returned by plate_search
K_NONE, K_COLLIDE, K_RECHECK, K_JOIN = 0, 1, 2, 3


@njit(cache=True, _nrt=False)
def plate_state(t, params):
    """Plate position, velocity and acceleration at time t."""
    w = params[W]
    s = math.sin(w * t)
    c = math.cos(w * t)
    zp = params[PA] * s + params[PB] * c + params[PC]
    vp = w * (params[PA] * c - params[PB] * s)
    ap = -w * w * (params[PA] * s + params[PB] * c)
    return zp, vp, ap


@njit(cache=True, _nrt=False)
def phase_r(t, params):
    """Phase of t measured from the last take-off phase psi1, in [0, 2 pi).

    The plate acceleration is below -g (f convex, beads leave it) for r in (0, DCV)
    and at or above -g (the plate pushes) for r >= DCV, or r = 0 exactly.  Without
    inflections (Gamma <= 1) the plate always pushes and r is meaningless (-1).
    """
    if params[INFL] == 0.0:
        return -1.0
    u = params[W] * t + params[DEL] - params[PSI1]
    r = u - TWO_PI * math.floor(u / TWO_PI)
    if r >= TWO_PI:
        r -= TWO_PI
    if r < 0.0:
        r += TWO_PI
    return r


@njit(cache=True, _nrt=False)
def pushing_at(r, params):
    """True if the plate pushes (z_p'' >= -g) at phase r (see :func:`phase_r`)."""
    if params[INFL] == 0.0:
        return True
    return r >= params[DCV]


@njit(cache=True, _nrt=False)
def next_takeoff(t, params):
    """The next time after t at which the plate acceleration drops below -g (inf if never)."""
    if params[INFL] == 0.0:
        return INF
    r = phase_r(t, params)
    if r == 0.0:
        return t
    return t + (TWO_PI - r) / params[W]


@njit(cache=True, _nrt=False)
def contact_floor(t, A, vp, v):
    """Relative speed below which a contact cannot be resolved by the clock.

    A bead leaving a surface that pushes with relative acceleration A at relative
    speed d returns after 2 d / A; below a few ulps of t that return time cannot be
    represented, so such a contact is a persistent one.
    """
    tt = abs(t) if abs(t) > 1.0 else 1.0
    aa = A if A > 0.0 else 0.0
    return 32.0 * EPS * (tt * aa + abs(vp) + abs(v))


@njit(cache=True, _nrt=False)
def _fe(tau, f0, d0, pz, vpw, vp0, g, w):
    """f, f', f'' at t0 + tau (local expansion, full relative accuracy near 0)."""
    x = w * tau
    h = 0.5 * x
    s2 = math.sin(h)
    c2 = math.cos(h)
    S = 2.0 * s2 * c2
    CM1 = -2.0 * s2 * s2
    if abs(x) < 0.25:
        x2 = x * x
        SMX = -x * x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (1.0 - x2 / 110.0))))
    else:
        SMX = S - x
    f = f0 + d0 * tau - 0.5 * g * tau * tau - (pz * CM1 + vpw * SMX)
    fp = d0 - g * tau - (-pz * w * S + vp0 * CM1)
    fpp = -g + pz * w * w * (1.0 + CM1) + vp0 * w * S
    return f, fp, fpp


@njit(cache=True, _nrt=False)
def _zero_fprime(l, r, x, f0, d0, pz, vpw, vp0, g, w, increasing):
    """Zero of the monotone f' on [l, r] (sign change assumed), safeguarded Newton."""
    if x <= l or x >= r:
        x = 0.5 * (l + r)
    prev = INF
    for _ in range(200):
        _, fp, fpp = _fe(x, f0, d0, pz, vpw, vp0, g, w)
        if fp == 0.0:
            return x
        # for increasing f': fp < 0 means the zero is to the right
        right = (fp < 0.0) if increasing else (fp > 0.0)
        if right:
            l = x
        else:
            r = x
        newton = fpp != 0.0
        xn = x - fp / fpp if newton else 0.5 * (l + r)
        if not (l < xn < r):
            xn = 0.5 * (l + r)
            newton = False
        step = abs(xn - x)
        if step <= 4.0 * EPS * abs(xn) or r - l <= 4.0 * EPS * abs(r):
            return xn
        # quadratic convergence established: the next step would be below rounding
        if newton and step <= 1e-8 * abs(xn) and step <= 1e-2 * prev:
            return xn
        prev = step if newton else INF
        x = xn
    return 0.5 * (l + r)


@njit(cache=True, _nrt=False)
def _root(l, r, x, f0, d0, pz, vpw, vp0, g, w):
    """Root of f, decreasing on [l, r] with f(l) > 0 >= f(r); safeguarded Newton.

    Returns (tau, approach speed -f'(tau))."""
    if x < l or x > r:
        x = r
    fp = 0.0
    prev = INF
    for _ in range(200):
        f, fp, fpp = _fe(x, f0, d0, pz, vpw, vp0, g, w)
        if f > 0.0:
            l = x
        elif f < 0.0:
            r = x
        else:
            return x, (-fp if fp < 0.0 else 0.0)
        newton = fp < 0.0
        if newton:
            xn = x - f / fp
            if not (l <= xn <= r):
                xn = 0.5 * (l + r)
                newton = False
        else:
            xn = 0.5 * (l + r)
        step = abs(xn - x)
        if (step <= 4.0 * EPS * abs(xn) or r - l <= 4.0 * EPS * abs(r)
                or (newton and step <= 1e-8 * abs(xn) and step <= 1e-2 * prev)):
            # converged (in the quadratic regime the error of xn is below rounding);
            # f' at xn to first order in the last step
            fpn = fp + fpp * (xn - x)
            return xn, (-fpn if fpn < 0.0 else 0.0)
        prev = step if newton else INF
        x = xn
    _, fp, _ = _fe(x, f0, d0, pz, vpw, vp0, g, w)
    return x, (-fp if fp < 0.0 else 0.0)


@njit(cache=True, _nrt=False)
def _exit_time(D, v, g):
    """Positive root of g/2 tau^2 - v tau - D = 0 (D >= 0): when the bead falls by D."""
    if D < 0.0:
        D = 0.0
    if g > 0.0:
        sq = math.sqrt(v * v + 2.0 * g * D)
        if v >= 0.0:
            return (v + sq) / g
        return 2.0 * D / (sq - v)
    if v < 0.0:
        return D / (-v)
    return INF


@njit(cache=True, _nrt=False)
def plate_search(t0, z, v, off, params, lazy, r_override):
    """First contact of a bead at (z, v) at time t0 with the surface z_p(t) + off.

    Returns (tau, kind, w): the contact is at t0 + tau, ``kind`` is K_COLLIDE
    (approach speed w >= 0), K_JOIN (persistent contact now), K_RECHECK (no root
    up to tau; search again from there) or K_NONE.  ``lazy`` > 0 returns a cheap
    lower bound as a K_RECHECK instead of searching (the caller searches only if
    nothing else changes the bead first).  ``r_override`` >= 0 replaces the plate
    phase at t0 (used at take-off, which happens exactly at an inflection phase).
    """
    g = params[G]
    w = params[W]
    zp0, vp0, ap0 = plate_state(t0, params)
    pz = zp0 - params[PC]
    vpw = vp0 / w
    gap = z - off - zp0
    f0 = gap if gap > GAP_TOL * (1.0 + abs(z)) else 0.0
    d0 = v - vp0
    infl = params[INFL] != 0.0
    if infl:
        r0 = r_override if r_override >= 0.0 else phase_r(t0, params)
        push = r0 >= params[DCV]
    else:
        r0 = -1.0
        push = True
    if f0 == 0.0:
        fl = contact_floor(t0, g + ap0, vp0, v)
        if push and abs(d0) <= fl:
            return 0.0, K_JOIN, 0.0
        if d0 < 0.0:
            return 0.0, K_COLLIDE, -d0
    # ---- the window where a root is possible: the bead inside the plate's band
    amp = params[AMP]
    # padded so that f < 0 strictly at the window's end (a root at a band edge, e.g.
    # a static plate, stays inside the window)
    pad = 1e-6 * (1.0 + amp)
    hi_l = params[PC] + amp + off + pad
    lo_l = params[PC] - amp + off - pad
    tau_exit = _exit_time(z - lo_l, v, g)
    s1a, s1b, s2a, s2b = 0.0, 0.0, INF, INF
    if z > hi_l:
        # above the band: it enters when it falls back through hi_l
        if g > 0.0 or v < 0.0:
            s1a = _exit_time(z - hi_l, v, g)
            s1b = tau_exit
        else:
            return INF, K_NONE, 0.0
    else:
        s1a = 0.0
        rise = hi_l - z
        if v > 0.0 and (g == 0.0 or v * v > 2.0 * g * rise):
            if g > 0.0:
                sq = math.sqrt(v * v - 2.0 * g * rise)
                s1b = 2.0 * rise / (v + sq)
                s2a = (v + sq) / g
                s2b = tau_exit
            else:
                s1b = rise / v
        else:
            s1b = tau_exit
    if lazy > 0:
        # cheap lower bound: f >= f0 + d0 tau - (g + a w^2) tau^2 / 2
        Gq = g + amp * w * w
        if Gq > 0.0:
            if f0 > 0.0 or d0 > 0.0:
                tq = _exit_time(f0, d0, Gq)
            else:
                tq = 0.0
        else:
            tq = INF if d0 >= 0.0 else f0 / (-d0)
        lb = tq if tq > s1a else s1a
        if lb > 0.0 and lb < INF:
            return lb, K_RECHECK, 0.0
    wcap = params[WCAP]
    for seg in range(2):
        if seg == 0:
            sa, sb = s1a, s1b
        else:
            sa, sb = s2a, s2b
        if not (sa < INF):
            break
        capped = False
        if sb - sa > wcap:
            sb = sa + wcap
            capped = True
        ta = sa
        fa, fpa, fppa = _fe(ta, f0, d0, pz, vpw, vp0, g, w)
        if ta > 0.0 and fa <= 0.0:
            return ta, K_COLLIDE, (-fpa if fpa < 0.0 else 0.0)
        # phase at ta and the piece sequence
        if infl:
            if ta == 0.0:
                r = r0
            else:
                r = phase_r(t0 + ta, params)
        else:
            r = -1.0
        first = True
        while ta < sb:
            if infl:
                if r < params[DCV]:
                    convex = True
                    tb = ta + (params[DCV] - r) / w
                    rnext = params[DCV]
                else:
                    convex = False
                    tb = ta + (TWO_PI - r) / w
                    rnext = 0.0
                if tb > sb:
                    tb = sb
            else:
                convex = False
                tb = sb
                rnext = -1.0
            if tb <= ta:
                # zero-length piece from rounding: move on
                r = rnext
                first = False
                continue
            fb, fpb, fppb = _fe(tb, f0, d0, pz, vpw, vp0, g, w)
            if not first and fa <= 0.0:
                return ta, K_COLLIDE, (-fpa if fpa < 0.0 else 0.0)
            if convex:
                if fpa < 0.0:
                    if fpb <= 0.0:
                        tm, fm = tb, fb
                    else:
                        guess = ta - fpa / fppa if fppa > 0.0 else 0.5 * (ta + tb)
                        tm = _zero_fprime(ta, tb, guess, f0, d0, pz, vpw, vp0, g, w, True)
                        fm, _, _ = _fe(tm, f0, d0, pz, vpw, vp0, g, w)
                    if fm <= 0.0:
                        if fa <= 0.0:
                            return ta, K_COLLIDE, -fpa
                        # Newton from the left is monotone on a convex decreasing branch;
                        # start at the root of the local quadratic (any start is safe)
                        disc = fpa * fpa - 2.0 * fppa * fa
                        x0 = ta
                        if disc >= 0.0:
                            x0 = ta + 2.0 * fa / (-fpa + math.sqrt(disc))
                        tr, wr = _root(ta, tm, x0, f0, d0, pz, vpw, vp0, g, w)
                        return tr, K_COLLIDE, wr
            else:
                if fb <= 0.0:
                    if fa > 0.0:
                        # unique root in (ta, tb]; Newton is monotone from the right on the
                        # concave decreasing branch; start at the local quadratic's root
                        x0 = tb
                        if fppa < 0.0:
                            x0 = ta + (fpa + math.sqrt(fpa * fpa - 2.0 * fppa * fa)) / (-fppa)
                        tr, wr = _root(ta, tb, x0, f0, d0, pz, vpw, vp0, g, w)
                        return tr, K_COLLIDE, wr
                    # contact at the start, separating: a point with f > 0 beyond it first
                    if fpa <= 0.0:
                        return ta, K_COLLIDE, (-fpa if fpa < 0.0 else 0.0)
                    lft = ta
                    if fppa < 0.0:
                        lft = ta + fpa / -fppa  # the local quadratic's maximum
                        if lft < tb:
                            fl, _, _ = _fe(lft, f0, d0, pz, vpw, vp0, g, w)
                            if not fl > 0.0:
                                lft = ta
                        else:
                            lft = ta
                    if lft == ta:
                        guess = ta + (fpa / -fppa if fppa < 0.0 else 0.5 * (tb - ta))
                        lft = _zero_fprime(ta, tb, guess, f0, d0, pz, vpw, vp0, g, w, False)
                        fm, fpm, _ = _fe(lft, f0, d0, pz, vpw, vp0, g, w)
                        if fm <= 0.0:
                            return lft, K_COLLIDE, (-fpm if fpm < 0.0 else 0.0)
                    x0 = ta + 2.0 * fpa / -fppa if fppa < 0.0 else tb
                    tr, wr = _root(lft, tb, x0, f0, d0, pz, vpw, vp0, g, w)
                    return tr, K_COLLIDE, wr
            ta, fa, fpa, fppa = tb, fb, fpb, fppb
            r = rnext
            first = False
        if capped:
            return sb, K_RECHECK, 0.0
    return INF, K_NONE, 0.0


# =========================================================================== exact event-driven loop

#: The arrays of the exact loop's state, in the order the kernels take them.  Beads
#: 0 .. m-1 ride on the plate (m = state[S_RIDING]); bead j >= m flies from t_ref[j].
ExactState = namedtuple("ExactState", [
    "t_ref",    # (N,) float64: reference time of bead j's free flight
    "z_ref",    # (N,) float64: its height at t_ref
    "v_ref",    # (N,) float64: its velocity at t_ref
    "t_last",   # (N,) float64: time of bead j's last collision (TC model), -inf if none
    "bond",     # (N,) int8: 1 if the pair (j, j+1) is an enduring contact (cluster)
    "pair_t",   # (max(N-1, 1),) float64: predicted contact time of the pair (j, j+1), inf if none
    "state",    # (NSTATE,) float64: the loop's scalars, indexed by S_*
    "counts",   # (NCOUNT,) int64: counters, indexed by C_*
    "log_f",    # (cap, 3) float64: event log: time, approach speed, relative speed after
    "log_i",    # (cap, 2) int64: event log: kind L_*, bead
])

# state[S_*]
S_CLOCK = 0             # time of the last event or sample
S_PLATE_T = 1           # the predicted plate event of bead m (the lowest free one): time,
S_PLATE_KIND = 2        # ... kind (K_COLLIDE, K_JOIN, K_RECHECK, K_NONE),
S_PLATE_W = 3           # ... approach speed (K_COLLIDE)
S_TAKEOFF_T = 4         # take-off time of the riding stack (inf if no bead rides)
S_RIDING = 5            # m, the number of beads riding on the plate
S_MIN_GAP = 6           # smallest gap seen (bead-plate or bead-bead)
S_MAX_ENERGY = 7        # largest total energy seen (samples; every event if checked)
S_LAST_COLLISION_T = 8  # time of the last collision (counts zero-time collisions)
S_MIN_GAP_T = 9         # when the smallest gap was seen
NSTATE = 10
# counts[C_*]
(C_ITER, C_PAIR, C_PLATE, C_TOP, C_JOIN, C_TAKEOFF, C_STICK, C_RECHECK, C_TC_ELASTIC, C_SAMPLES,
 C_LOGGED, C_ZERO_TIME) = range(12)
NCOUNT = 12
# options[OPT_*] (int64): regularization MODE_*, lazy plate search (0/1), checks after
# every event (0 none, 1 gaps, 2 gaps and energy), capacity of the event log
OPT_MODE, OPT_LAZY, OPT_CHECK, OPT_LOG_CAP = range(4)
NOPT = 4
MODE_NONE, MODE_TC, MODE_CLUSTER = 0, 1, 2
# event types of the dispatcher
EV_PAIR, EV_PLATE, EV_TAKEOFF, EV_SAMPLE = range(4)
# status
ST_OK, ST_BUDGET, ST_NAN, ST_OVERLAP = 0, 1, 2, 3
# log kinds
L_PAIR, L_PLATE, L_TOP, L_JOIN, L_TAKEOFF, L_STICK_PAIR, L_STICK_PLATE = 1, 2, 3, 4, 5, 6, 7

OVERLAP_TOL = 1e-9


@njit(cache=True, inline="always", _nrt=False)
def _pos(j, t, t_ref, z_ref, v_ref, g):
    tau = t - t_ref[j]
    return z_ref[j] + tau * (v_ref[j] - 0.5 * g * tau), v_ref[j] - g * tau


@njit(cache=True, inline="always", _nrt=False)
def _restart(q, t, z, v, t_ref, z_ref, v_ref):
    """Bead q flies freely from height z and velocity v at time t."""
    t_ref[q] = t
    z_ref[q] = z
    v_ref[q] = v


@njit(cache=True, inline="always", _nrt=False)
def _pair_time(j, t, t_ref, z_ref, v_ref, g):
    """Prediction: contact time of the free pair (j, j+1) after t (gravity cancels), inf if none."""
    z1, v1 = _pos(j, t, t_ref, z_ref, v_ref, g)
    z2, v2 = _pos(j + 1, t, t_ref, z_ref, v_ref, g)
    dv = v2 - v1
    if dv >= 0.0:
        return INF
    gap = z2 - z1 - 1.0
    if gap <= GAP_TOL * (1.0 + abs(z2)):
        return t
    return t + gap / (-dv)


@njit(cache=True, inline="always", _nrt=False)
def _predict_pair(j, t, params, t_ref, z_ref, v_ref, pair_t):
    pair_t[j] = _pair_time(j, t, t_ref, z_ref, v_ref, params[G])


@njit(cache=True, _nrt=False)
def predict_plate(t, params, lazy, t_ref, z_ref, v_ref, state, r_override):
    """Prediction: the next event of bead m (the lowest free bead) with the plate (m = 0) or
    the riding stack's top, from t, into state[S_PLATE_*] (see :func:`plate_search`)."""
    m = int(state[S_RIDING])
    if m >= z_ref.shape[0]:
        state[S_PLATE_T] = INF
        state[S_PLATE_KIND] = K_NONE
        state[S_PLATE_W] = 0.0
        return
    z, v = _pos(m, t, t_ref, z_ref, v_ref, params[G])
    tau, kind, w = plate_search(t, z, v, m + 0.5, params, lazy, r_override)
    state[S_PLATE_T] = INF if kind == K_NONE else t + tau
    state[S_PLATE_KIND] = kind
    state[S_PLATE_W] = w


@njit(cache=True, inline="always", _nrt=False)
def _log(options, counts, log_f, log_i, t, kind, bead, w, u):
    """Append (t, kind, bead, approach speed w, relative speed after u) to the event log."""
    n = counts[C_LOGGED]
    if n < options[OPT_LOG_CAP]:
        log_f[n, 0] = t
        log_f[n, 1] = w
        log_f[n, 2] = u
        log_i[n, 0] = kind
        log_i[n, 1] = bead
        counts[C_LOGGED] = n + 1


@njit(cache=True, inline="always", _nrt=False)
def _note_gap(state, gap, t):
    if gap < state[S_MIN_GAP]:
        state[S_MIN_GAP] = gap
        state[S_MIN_GAP_T] = t


@njit(cache=True, inline="always", _nrt=False)
def _note_collision(state, counts, t):
    """Count a collision at the time of the previous one (a zero-time sequence)."""
    if t == state[S_LAST_COLLISION_T]:
        counts[C_ZERO_TIME] += 1
    state[S_LAST_COLLISION_T] = t


# ---------------------------------------------------------------- observers


@njit(cache=True, inline="always", _nrt=False)
def observe_sample(k, t, params, t_ref, z_ref, v_ref, state, z_samples, e_samples):
    """Sample k at time t: heights into z_samples[k], total energy into e_samples[k].

    Also the smallest gap and largest energy seen.  Returns ST_OK, ST_NAN or ST_OVERLAP."""
    g = params[G]
    m = int(state[S_RIDING])
    zp, vp, _ = plate_state(t, params)
    energy = 0.0
    zprev = 0.0
    bad = False
    mingap = state[S_MIN_GAP]
    tmingap = state[S_MIN_GAP_T]
    for j in range(z_ref.shape[0]):
        if j < m:
            zj = zp + j + 0.5
            vj = vp
        else:
            zj, vj = _pos(j, t, t_ref, z_ref, v_ref, g)
        if zj != zj or vj != vj:
            bad = True
        z_samples[k, j] = zj
        energy += 0.5 * vj * vj + g * zj
        gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
        if gap < mingap:
            mingap = gap
            tmingap = t
        zprev = zj
    state[S_MIN_GAP] = mingap
    state[S_MIN_GAP_T] = tmingap
    e_samples[k] = energy
    if energy > state[S_MAX_ENERGY]:
        state[S_MAX_ENERGY] = energy
    if bad:
        return ST_NAN
    if mingap < -OVERLAP_TOL:
        return ST_OVERLAP
    return ST_OK


@njit(cache=True, _nrt=False)
def check_invariants(t, params, options, t_ref, z_ref, v_ref, state):
    """After an event (tests, OPT_CHECK > 0): the smallest gap and (OPT_CHECK > 1) the energy."""
    g = params[G]
    m = int(state[S_RIDING])
    zp, vp, _ = plate_state(t, params)
    mg = INF
    en = 0.0
    zprev = 0.0
    for j in range(z_ref.shape[0]):
        if j < m:
            zj = zp + j + 0.5
            vj = vp
        else:
            zj, vj = _pos(j, t, t_ref, z_ref, v_ref, g)
        gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
        if gap < mg:
            mg = gap
        en += 0.5 * vj * vj + g * zj
        zprev = zj
    _note_gap(state, mg, t)
    if options[OPT_CHECK] > 1 and en > state[S_MAX_ENERGY]:
        state[S_MAX_ENERGY] = en


# ---------------------------------------------------------------- pair contact


@njit(cache=True, inline="always", _nrt=False)
def on_pair_contact(j, t, params, options,
                    t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Execution: the pair (j, j+1) is predicted to touch at t.

    A binary collision (:func:`collide_pair`), or with the cluster regularization an
    enduring contact (:func:`form_cluster`) if the pair would separate slower than
    v_stick.  Returns False if the prediction was stale (the pair does not approach at t,
    from rounding): it is predicted again and nothing else happens."""
    g = params[G]
    z1, v1 = _pos(j, t, t_ref, z_ref, v_ref, g)
    z2, v2 = _pos(j + 1, t, t_ref, z_ref, v_ref, g)
    w = v1 - v2
    _note_gap(state, z2 - z1 - 1.0, t)
    if w <= 0.0:
        _predict_pair(j, t, params, t_ref, z_ref, v_ref, pair_t)
        return False
    if options[OPT_MODE] == MODE_CLUSTER and params[E] * w < params[VST]:
        form_cluster(j, t, w, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts,
                     log_f, log_i)
    else:
        collide_pair(j, t, z1, v1, z2, v2, w, params, options,
                     t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i)
    return True


@njit(cache=True, inline="always", _nrt=False)
def collide_pair(j, t, z1, v1, z2, v2, w, params, options,
                 t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Eq. (4) for beads j, j+1 at (z1, v1), (z2, v2), approach speed w = v1 - v2 > 0.

    TC model: elastic if either bead collided less than tc ago.  Cluster: the bonds of
    both beads break (release).  Then the neighbouring pairs (or the plate event) are
    predicted again."""
    N = z_ref.shape[0]
    m = int(state[S_RIDING])
    mode = options[OPT_MODE]
    tcm = params[TC]
    ee = params[E]
    if mode == MODE_TC and (t - t_last[j] < tcm or t - t_last[j + 1] < tcm):
        ee = 1.0
        counts[C_TC_ELASTIC] += 1
    u1 = 0.5 * ((1.0 - ee) * v1 + (1.0 + ee) * v2)
    u2 = 0.5 * ((1.0 + ee) * v1 + (1.0 - ee) * v2)
    _restart(j, t, z1, u1, t_ref, z_ref, v_ref)
    _restart(j + 1, t, z2, u2, t_ref, z_ref, v_ref)
    t_last[j] = t
    t_last[j + 1] = t
    if mode == MODE_CLUSTER:
        bond[j] = 0
        if j >= 1:
            bond[j - 1] = 0
        if j + 1 < N - 1:
            bond[j + 1] = 0
    counts[C_PAIR] += 1
    _note_collision(state, counts, t)
    _log(options, counts, log_f, log_i, t, L_PAIR, j, w, u2 - u1)
    pair_t[j] = INF  # the pair itself separates now
    if j + 1 < N - 1:
        _predict_pair(j + 1, t, params, t_ref, z_ref, v_ref, pair_t)
    if j == m:
        predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)
    elif j > m:
        _predict_pair(j - 1, t, params, t_ref, z_ref, v_ref, pair_t)


@njit(cache=True, inline="always", _nrt=False)
def form_cluster(j, t, w, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts,
                 log_f, log_i):
    """Cluster formation: the pair (j, j+1) would separate slower than v_stick, so the
    contact is enduring -- the rigid chains of beads j and j+1 merge at their common
    (momentum-conserving) velocity."""
    N = z_ref.shape[0]
    m = int(state[S_RIDING])
    g = params[G]
    lo = j
    while lo > m and bond[lo - 1] != 0:
        lo -= 1
    hi = j + 1
    while hi < N - 1 and bond[hi] != 0:
        hi += 1
    vs = 0.0
    for q in range(lo, hi + 1):
        _, vq = _pos(q, t, t_ref, z_ref, v_ref, g)
        vs += vq
    vc = vs / (hi - lo + 1)
    for q in range(lo, hi + 1):
        zq, _ = _pos(q, t, t_ref, z_ref, v_ref, g)
        _restart(q, t, zq, vc, t_ref, z_ref, v_ref)
    for q in range(lo, hi):
        bond[q] = 1
        pair_t[q] = INF
    counts[C_STICK] += 1
    _log(options, counts, log_f, log_i, t, L_STICK_PAIR, j, w, 0.0)
    if hi < N - 1:
        _predict_pair(hi, t, params, t_ref, z_ref, v_ref, pair_t)
    if lo == m:
        predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)
    elif lo > m:
        _predict_pair(lo - 1, t, params, t_ref, z_ref, v_ref, pair_t)


# ---------------------------------------------------------------- plate contact


@njit(cache=True, inline="always", _nrt=False)
def on_plate_event(t, params, options,
                   t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Execution: the predicted plate event of bead m (the lowest free bead) at t.

    K_RECHECK: search again (a lazy bound or a capped window ran out).  K_JOIN: bead m
    starts riding (:func:`join_plate`).  K_COLLIDE: with the cluster regularization and
    a separation speed below v_stick, :func:`stick_to_plate`; else a collision with the
    plate (m = 0, :func:`collide_plate`) or with the riding stack's top
    (:func:`collide_stack_top`).  Returns True after a collision."""
    kind = state[S_PLATE_KIND]
    m = int(state[S_RIDING])
    lazy = options[OPT_LAZY]
    if kind == K_RECHECK:
        counts[C_RECHECK] += 1
        predict_plate(t, params, 0, t_ref, z_ref, v_ref, state, -1.0)
        return False
    if kind == K_JOIN:
        counts[C_JOIN] += 1
        _log(options, counts, log_f, log_i, t, L_JOIN, m, 0.0, 0.0)
        join_plate(t, params, options, bond, pair_t, state)
        predict_plate(t, params, lazy, t_ref, z_ref, v_ref, state, -1.0)
        return False
    w = state[S_PLATE_W]
    zm, _ = _pos(m, t, t_ref, z_ref, v_ref, params[G])
    zp, vp, _ = plate_state(t, params)
    _note_gap(state, zm - (m + 0.5) - zp, t)
    if options[OPT_MODE] == MODE_CLUSTER and (params[EW] if m == 0 else params[E]) * w < params[VST]:
        stick_to_plate(t, w, vp, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts,
                       log_f, log_i)
        return False
    _note_collision(state, counts, t)
    if m == 0:
        collide_plate(t, zm, vp, w, params, options,
                      t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i)
    else:
        collide_stack_top(t, zm, zp, vp, w, params, options,
                          t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i)
    return True


@njit(cache=True, inline="always", _nrt=False)
def collide_plate(t, z0, vp, w, params, options,
                  t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Eq. (3) for bead 0 at height z0, approach speed w, the plate moving at vp (TC model:
    elastic if the bead collided less than tc ago)."""
    ee = params[EW]
    if options[OPT_MODE] == MODE_TC and t - t_last[0] < params[TC]:
        ee = 1.0
        counts[C_TC_ELASTIC] += 1
    u = vp + ee * w
    _restart(0, t, z0, u, t_ref, z_ref, v_ref)
    t_last[0] = t
    bond[0] = 0
    counts[C_PLATE] += 1
    _log(options, counts, log_f, log_i, t, L_PLATE, 0, w, ee * w)
    predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)
    if z_ref.shape[0] > 1:
        _predict_pair(0, t, params, t_ref, z_ref, v_ref, pair_t)


@njit(cache=True, _nrt=False)
def collide_stack_top(t, zm, zp, vp, w, params, options,
                      t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Bead m (at zm, approach speed w) hits bead m-1, which rides on the plate at zp.

    Eq. (4) with v_{m-1} = v_p; bead m-1 is knocked off the stack (independent-collision
    model: the impulse travels down as zero-time binary collisions), so m drops by one."""
    N = z_ref.shape[0]
    m = int(state[S_RIDING])
    tcm = params[TC]
    ee = params[E]
    if options[OPT_MODE] == MODE_TC and (t - t_last[m] < tcm or t - t_last[m - 1] < tcm):
        ee = 1.0
        counts[C_TC_ELASTIC] += 1
    vme = vp - w
    ulo = 0.5 * ((1.0 - ee) * vp + (1.0 + ee) * vme)
    uhi = 0.5 * ((1.0 + ee) * vp + (1.0 - ee) * vme)
    _restart(m - 1, t, zp + (m - 1) + 0.5, ulo, t_ref, z_ref, v_ref)
    _restart(m, t, zm, uhi, t_ref, z_ref, v_ref)
    t_last[m - 1] = t
    t_last[m] = t
    bond[m - 1] = 0
    if m < N - 1:
        bond[m] = 0
    counts[C_TOP] += 1
    _log(options, counts, log_f, log_i, t, L_TOP, m, w, uhi - ulo)
    m -= 1
    state[S_RIDING] = m
    if m == 0:
        state[S_TAKEOFF_T] = INF
    pair_t[m] = INF  # the pair (m, m+1) just separated
    if m + 1 < N - 1:
        _predict_pair(m + 1, t, params, t_ref, z_ref, v_ref, pair_t)
    predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)


# ---------------------------------------------------------------- cluster formation and release


@njit(cache=True, _nrt=False)
def join_plate(t, params, options, bond, pair_t, state):
    """Bead m (and, in cluster mode, the enduring chain above it) starts riding on the plate.

    The first bead to ride schedules the stack's take-off (:func:`next_takeoff`)."""
    N = bond.shape[0]
    m = int(state[S_RIDING])
    hi = m
    if options[OPT_MODE] == MODE_CLUSTER:
        while hi < N - 1 and bond[hi] != 0:
            hi += 1
    if m == 0:
        state[S_TAKEOFF_T] = next_takeoff(t, params)
    for q in range(m, hi + 1):
        if q < N - 1:
            bond[q] = 0
        if q >= 1:
            pair_t[q - 1] = INF
    if hi < N - 1:
        pair_t[hi] = INF
    state[S_RIDING] = hi + 1


@njit(cache=True, _nrt=False)
def stick_to_plate(t, w, vp, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts,
                   log_f, log_i):
    """Cluster: bead m meets the plate or the stack with a separation speed below v_stick.

    If the plate pushes, it rides (:func:`join_plate`); if the plate falls faster than g,
    its chain takes the plate's velocity and leaves."""
    counts[C_STICK] += 1
    m = int(state[S_RIDING])
    _log(options, counts, log_f, log_i, t, L_STICK_PLATE, m, w, 0.0)
    if pushing_at(phase_r(t, params), params):
        counts[C_JOIN] += 1
        _log(options, counts, log_f, log_i, t, L_JOIN, m, 0.0, 0.0)
        join_plate(t, params, options, bond, pair_t, state)
    else:
        N = z_ref.shape[0]
        hi = m
        while hi < N - 1 and bond[hi] != 0:
            hi += 1
        for q in range(m, hi + 1):
            zq, _ = _pos(q, t, t_ref, z_ref, v_ref, params[G])
            _restart(q, t, zq, vp, t_ref, z_ref, v_ref)
        if hi < N - 1:
            _predict_pair(hi, t, params, t_ref, z_ref, v_ref, pair_t)
    predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)


@njit(cache=True, _nrt=False)
def on_takeoff(t, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts, log_f, log_i):
    """Execution: the riding stack leaves the plate together, with the plate's velocity, at
    the phase where z_p'' drops below -g.  In cluster mode it stays one bonded chain in
    flight; its top is released from the free bead above."""
    N = z_ref.shape[0]
    m = int(state[S_RIDING])
    cluster = options[OPT_MODE] == MODE_CLUSTER
    zp, vp, _ = plate_state(t, params)
    for q in range(m):
        _restart(q, t, zp + q + 0.5, vp, t_ref, z_ref, v_ref)
        if q < m - 1:
            bond[q] = 1 if cluster else 0
            pair_t[q] = INF
    counts[C_TAKEOFF] += 1
    _log(options, counts, log_f, log_i, t, L_TAKEOFF, m, 0.0, 0.0)
    if m < N:
        bond[m - 1] = 0
        _predict_pair(m - 1, t, params, t_ref, z_ref, v_ref, pair_t)
    state[S_RIDING] = 0
    state[S_TAKEOFF_T] = INF
    # exactly at the inflection phase: the first piece is the convex one
    predict_plate(t, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, 0.0)


# ---------------------------------------------------------------- the dispatcher


@njit(cache=True, inline="always", _nrt=False)
def next_event(npair, pair_t, state, t_sample):
    """The earliest predicted event: (time, EV_*, pair index).  On a tie the plate goes
    before a pair, the take-off before both, and the sample before any event."""
    tmin = INF
    jmin = -1
    for j in range(npair):
        if pair_t[j] < tmin:
            tmin = pair_t[j]
            jmin = j
    ev = EV_PAIR
    if state[S_PLATE_T] < tmin:
        tmin = state[S_PLATE_T]
        ev = EV_PLATE
    if state[S_TAKEOFF_T] < tmin:
        tmin = state[S_TAKEOFF_T]
        ev = EV_TAKEOFF
    if t_sample <= tmin:
        tmin = t_sample
        ev = EV_SAMPLE
    return tmin, ev, jmin


@njit(cache=True, _nrt=False)
def run_exact(params, options, budget_rate,
              t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i,
              t_samples, k_stop, z_samples, e_samples):
    """Advance until sample k_stop - 1 (of the times t_samples) has been taken.

    ``budget_rate``: events allowed per period elapsed (+1), the hang guard.  Returns
    ST_OK, or ST_BUDGET, ST_NAN, ST_OVERLAP (the state is left where it stopped)."""
    inv_period = 1.0 / params[PER]
    check = options[OPT_CHECK]
    k = counts[C_SAMPLES]
    status = ST_OK
    while k < k_stop:
        t, ev, j = next_event(z_ref.shape[0] - 1, pair_t, state, t_samples[k])
        if t != t:
            status = ST_NAN
            break
        if t < state[S_CLOCK]:
            t = state[S_CLOCK]  # rounding of a zero-time event
        state[S_CLOCK] = t
        if ev == EV_SAMPLE:
            status = observe_sample(k, t, params, t_ref, z_ref, v_ref, state, z_samples, e_samples)
            k += 1
            counts[C_SAMPLES] = k
            if status != ST_OK:
                break
            continue
        counts[C_ITER] += 1
        if counts[C_ITER] > budget_rate * (t * inv_period + 1.0):
            status = ST_BUDGET
            break
        if ev == EV_PAIR:
            collided = on_pair_contact(j, t, params, options, t_ref, z_ref, v_ref, t_last, bond,
                                       pair_t, state, counts, log_f, log_i)
        elif ev == EV_PLATE:
            collided = on_plate_event(t, params, options, t_ref, z_ref, v_ref, t_last, bond,
                                      pair_t, state, counts, log_f, log_i)
        else:
            on_takeoff(t, params, options, t_ref, z_ref, v_ref, bond, pair_t, state, counts,
                       log_f, log_i)
            collided = True
        if collided:
            if check != 0:
                check_invariants(t, params, options, t_ref, z_ref, v_ref, state)
            if state[S_MIN_GAP] < -OVERLAP_TOL:
                status = ST_OVERLAP
                break
    return status


@njit(cache=True, _nrt=False)
def init_exact(params, options, t0,
               t_ref, z_ref, v_ref, t_last, bond, pair_t, state, counts, log_f, log_i):
    """Predict every event for a fresh state at time t0 (every bead free)."""
    state[S_CLOCK] = t0
    state[S_RIDING] = 0
    state[S_TAKEOFF_T] = INF
    state[S_MIN_GAP] = INF
    state[S_MIN_GAP_T] = t0
    state[S_MAX_ENERGY] = -INF
    state[S_LAST_COLLISION_T] = -INF
    for j in range(z_ref.shape[0] - 1):
        _predict_pair(j, t0, params, t_ref, z_ref, v_ref, pair_t)
    predict_plate(t0, params, options[OPT_LAZY], t_ref, z_ref, v_ref, state, -1.0)
