"""Numba kernels of the reference solver: the plate and its root finder, the exact
event-driven loop, the paper's stepped scheme.

One module on purpose: numba's on-disk cache (cache=True) is keyed on the file
that defines a function, not on the files it calls, so kernels split over several
modules could keep running stale code after an edit.

The plate and the root finder
=============================
The plate: its law, its phase bookkeeping, and the first-contact root finder.

Everything here is numba-compiled and shared by the exact and stepped kernels.

Parameter vector ``prm`` (float64), see :data:`NPRM`::

    prm[G]      gravity g (>= 0)
    prm[W]      plate angular frequency omega (> 0)
    prm[PA], prm[PB], prm[PC]   z_p(t) = PA sin(wt) + PB cos(wt) + PC
                 ('sin': PA = a, PB = PC = 0; 'one_minus_cos': PA = 0, PB = -a, PC = a)
    prm[AMP]    a = hypot(PA, PB)
    prm[E], prm[EW]            restitution e (bead-bead), e' (bead-plate)
    prm[TC], prm[VST]          TC-model time, cluster threshold speed
    prm[INFL]   1 if the plate acceleration ever drops below -g (Gamma > 1), else 0
    prm[PSI1]   arcsin(1/Gamma) (0 without gravity)
    prm[DEL]    plate phase offset delta: z_p'' = -a w^2 sin(wt + delta)
    prm[DCV]    length (in phase) of the convex part of a period, pi - 2 psi1
    prm[PER]    period 2 pi / w
    prm[WCAP]   longest time window one root search covers before it re-schedules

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
The exact event-driven kernel (numba).  See :mod:`analysis.reference` for the physics.

State (all arrays, kept between calls so a run can be chunked for progress
without changing a single bit of the result):

* free bead j >= m: reference time, height and velocity ``t_ref[j], z_ref[j],
  v_ref[j]``; its height at t is z_ref + v_ref (t - t_ref) - g (t - t_ref)^2 / 2
  (lazy, delayed-state update: only beads that collide are touched);
* beads 0 .. m-1 ride on the plate (persistent contact): z_j = z_p(t) + j + 1/2;
* ``pt[j]``: next collision time of the free pair (j, j+1) (inf if none);
* the plate event of bead m (the lowest free bead) against the plate or the top
  of the riding stack: time, kind (collide / join / recheck), approach speed;
* the take-off time of the riding stack (the next time z_p'' drops below -g);
* ``bond[j]`` (cluster regularization): pair (j, j+1) is an enduring contact.


The stepped scheme
==================
The paper's fixed-step scheme (numba), ``reference.method = 'stepped'``.

Sano (2014), Sec. 2: "a time step was chosen as dt = 1e-3.  Particles are assumed
to move freely under the gravity force when they are isolated from each other.
For collisions, which occur for |z_{i+1} - z_i| <= d (for the lowest particle and
the bottom wall, |z_1 - z_0| <= d/2), we interpolated the exact time of collision,
applied Eqs. (3) and (4), and calculated the positions and velocities of the
particles i and i+1 after one time step dt."

The reading implemented here (each assumption is one the text leaves open):

1. Time advances in fixed steps t_n = n dt.  In a step every bead first moves in
   exact free flight under gravity from t_n to t_{n+1} (the paper's "move freely").
2. Collisions are then detected by overlap at t_{n+1}: the plate contact if
   z_1 - z_p(t_{n+1}) <= 1/2, a pair if z_{i+1} - z_i <= 1.  A pair (or bead and
   plate) that overlaps but already separates is left alone (otherwise an overlap
   left by a previous step would collide twice).
3. Contacts are processed once per step, in a single sweep from the plate upward
   (plate, then pairs (1,2), (2,3), ...), so a velocity passed upward in a chain
   is passed on within the same step; one passed downward waits for the next step.
4. "Interpolated the exact time of collision": for a pair, both beads fly freely
   since their last event, their gap is linear in time and the contact time is
   t_c = t_{n+1} - overlap / approach speed (exact), bounded below by the later of
   the two beads' previous event times in this step.  For the plate the gap is
   not linear; the contact time is the linear interpolation of the gap between
   t_n and t_{n+1} (error O(dt^2)).
5. At t_c the beads' free-flight states (and the plate's velocity at t_c) enter
   Eqs. (3)-(4); the beads then fly freely from t_c to t_{n+1}.
6. There is no regularization: a bead resting on the plate collides once every
   step or so (the scheme's own implicit one, like a TC model with t_c ~ dt).
7. Samples at times inside a step are the free-flight positions from the state at
   the start of that step.

The scheme is not overlap-free: overlaps of order (approach speed) * dt are normal
and reported as ``min_gap``.  Beads that pass through each other (an overlap of
more than half a diameter) stop the run with a SimulationError.
"""


from __future__ import annotations

import math

import numpy as np
from numba import njit

G, W, PA, PB, PC, AMP, E, EW, TC, VST, INFL, PSI1, DEL, DCV, PER, WCAP = range(16)
NPRM = 16

TWO_PI = 2.0 * math.pi
EPS = 2.220446049250313e-16
#: a gap below GAP_TOL * (1 + |z|) counts as contact (rounding of positions)
GAP_TOL = 1e-14
INF = math.inf

# kinds returned by plate_search
K_NONE, K_COLLIDE, K_RECHECK, K_JOIN = 0, 1, 2, 3


def make_prm(g, omega, a, plate_law, e, e_wall, tc=0.0, v_stick=0.0, wcap_periods=2.0):
    """The parameter vector of the kernels (see the module docstring)."""
    p = np.zeros(NPRM)
    p[G] = g
    p[W] = omega
    if plate_law == "sin":
        p[PA], p[PB], p[PC], p[DEL] = a, 0.0, 0.0, 0.0
    elif plate_law == "one_minus_cos":
        p[PA], p[PB], p[PC], p[DEL] = 0.0, -a, a, -0.5 * math.pi
    else:
        raise ValueError(plate_law)
    p[AMP] = a
    p[E], p[EW], p[TC], p[VST] = e, e_wall, tc, v_stick
    acc = a * omega * omega
    if a > 0 and acc > g:
        p[INFL] = 1.0
        p[PSI1] = math.asin(g / acc)
    else:
        p[INFL] = 0.0
        p[PSI1] = 0.5 * math.pi
    p[DCV] = math.pi - 2.0 * p[PSI1]
    p[PER] = 2.0 * math.pi / omega
    p[WCAP] = wcap_periods * p[PER]
    return p


@njit(cache=True)
def plate_state(t, prm):
    """Plate position, velocity and acceleration at time t."""
    w = prm[W]
    s = math.sin(w * t)
    c = math.cos(w * t)
    zp = prm[PA] * s + prm[PB] * c + prm[PC]
    vp = w * (prm[PA] * c - prm[PB] * s)
    ap = -w * w * (prm[PA] * s + prm[PB] * c)
    return zp, vp, ap


@njit(cache=True)
def phase_r(t, prm):
    """Phase of t measured from the last take-off phase psi1, in [0, 2 pi).

    The plate acceleration is below -g (f convex, beads leave it) for r in (0, DCV)
    and at or above -g (the plate pushes) for r >= DCV, or r = 0 exactly.  Without
    inflections (Gamma <= 1) the plate always pushes and r is meaningless (-1).
    """
    if prm[INFL] == 0.0:
        return -1.0
    u = prm[W] * t + prm[DEL] - prm[PSI1]
    r = u - TWO_PI * math.floor(u / TWO_PI)
    if r >= TWO_PI:
        r -= TWO_PI
    if r < 0.0:
        r += TWO_PI
    return r


@njit(cache=True)
def pushing_at(r, prm):
    """True if the plate pushes (z_p'' >= -g) at phase r (see :func:`phase_r`)."""
    if prm[INFL] == 0.0:
        return True
    return r >= prm[DCV]


@njit(cache=True)
def next_takeoff(t, prm):
    """The next time after t at which the plate acceleration drops below -g (inf if never)."""
    if prm[INFL] == 0.0:
        return INF
    r = phase_r(t, prm)
    if r == 0.0:
        return t
    return t + (TWO_PI - r) / prm[W]


@njit(cache=True)
def contact_floor(t, A, vp, v):
    """Relative speed below which a contact cannot be resolved by the clock.

    A bead leaving a surface that pushes with relative acceleration A at relative
    speed d returns after 2 d / A; below a few ulps of t that return time cannot be
    represented, so such a contact is a persistent one.
    """
    tt = abs(t) if abs(t) > 1.0 else 1.0
    aa = A if A > 0.0 else 0.0
    return 32.0 * EPS * (tt * aa + abs(vp) + abs(v))


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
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


@njit(cache=True)
def plate_search(t0, z, v, off, prm, lazy, r_override):
    """First contact of a bead at (z, v) at time t0 with the surface z_p(t) + off.

    Returns (tau, kind, w): the contact is at t0 + tau, ``kind`` is K_COLLIDE
    (approach speed w >= 0), K_JOIN (persistent contact now), K_RECHECK (no root
    up to tau; search again from there) or K_NONE.  ``lazy`` > 0 returns a cheap
    lower bound as a K_RECHECK instead of searching (the caller searches only if
    nothing else changes the bead first).  ``r_override`` >= 0 replaces the plate
    phase at t0 (used at take-off, which happens exactly at an inflection phase).
    """
    g = prm[G]
    w = prm[W]
    zp0, vp0, ap0 = plate_state(t0, prm)
    pz = zp0 - prm[PC]
    vpw = vp0 / w
    gap = z - off - zp0
    f0 = gap if gap > GAP_TOL * (1.0 + abs(z)) else 0.0
    d0 = v - vp0
    infl = prm[INFL] != 0.0
    if infl:
        r0 = r_override if r_override >= 0.0 else phase_r(t0, prm)
        push = r0 >= prm[DCV]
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
    amp = prm[AMP]
    # padded so that f < 0 strictly at the window's end (a root at a band edge, e.g.
    # a static plate, stays inside the window)
    pad = 1e-6 * (1.0 + amp)
    hi_l = prm[PC] + amp + off + pad
    lo_l = prm[PC] - amp + off - pad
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
    wcap = prm[WCAP]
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
                r = phase_r(t0 + ta, prm)
        else:
            r = -1.0
        first = True
        while ta < sb:
            if infl:
                if r < prm[DCV]:
                    convex = True
                    tb = ta + (prm[DCV] - r) / w
                    rnext = prm[DCV]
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

# scalar state sc[...]
S_T, S_PLT, S_PLK, S_PLW, S_TO, S_M, S_MINGAP, S_MAXE, S_TLASTC, S_TMINGAP = range(10)
NSC = 10
# counters cnt[...]
C_IT, C_PAIR, C_PLATE, C_TOP, C_JOIN, C_TAKEOFF, C_STICK, C_RECHECK, C_TCEL, C_K, C_LOG, C_ZERO = range(12)
NCNT = 12
# iprm[...]
I_MODE, I_LAZY, I_CHECK, I_LOGCAP = range(4)
NIPRM = 4
MODE_NONE, MODE_TC, MODE_CLUSTER = 0, 1, 2
# status
ST_OK, ST_BUDGET, ST_NAN, ST_OVERLAP = 0, 1, 2, 3
# log kinds
L_PAIR, L_PLATE, L_TOP, L_JOIN, L_TAKEOFF, L_STICK_PAIR, L_STICK_PLATE = 1, 2, 3, 4, 5, 6, 7

OVERLAP_TOL = 1e-9


@njit(cache=True, inline="always")
def _pos(j, t, t_ref, z_ref, v_ref, g):
    tau = t - t_ref[j]
    return z_ref[j] + tau * (v_ref[j] - 0.5 * g * tau), v_ref[j] - g * tau


@njit(cache=True, inline="always")
def _pair_time(j, t, t_ref, z_ref, v_ref, g):
    z1, v1 = _pos(j, t, t_ref, z_ref, v_ref, g)
    z2, v2 = _pos(j + 1, t, t_ref, z_ref, v_ref, g)
    dv = v2 - v1
    if dv >= 0.0:
        return INF
    gap = z2 - z1 - 1.0
    if gap <= GAP_TOL * (1.0 + abs(z2)):
        return t
    return t + gap / (-dv)


@njit(cache=True)
def _plate_event(t, m, N, prm, lazy, t_ref, z_ref, v_ref, r_override):
    """(time, kind, approach speed) of the next plate event of bead m (the lowest free one)."""
    if m >= N:
        return INF, K_NONE, 0.0
    z, v = _pos(m, t, t_ref, z_ref, v_ref, prm[G])
    tau, kind, w = plate_search(t, z, v, m + 0.5, prm, lazy, r_override)
    if kind == K_NONE:
        return INF, kind, w
    return t + tau, kind, w


@njit(cache=True, inline="always")
def _log(logf, logi, nlog, cap, t, kind, bead, w, u):
    if nlog < cap:
        logf[nlog, 0] = t
        logf[nlog, 1] = w
        logf[nlog, 2] = u
        logi[nlog, 0] = kind
        logi[nlog, 1] = bead
        return nlog + 1
    return nlog


@njit(cache=True)
def _all_gaps(t, prm, t_ref, z_ref, v_ref, m, N):
    """Smallest bead-plate or bead-bead gap at time t."""
    g = prm[G]
    zp, _, _ = plate_state(t, prm)
    mg = INF
    zprev = 0.0
    for j in range(N):
        if j < m:
            zj = zp + j + 0.5
        else:
            zj, _ = _pos(j, t, t_ref, z_ref, v_ref, g)
        if j == 0:
            gap = zj - 0.5 - zp
        else:
            gap = zj - zprev - 1.0
        if gap < mg:
            mg = gap
        zprev = zj
    return mg


@njit(cache=True)
def _energy(t, prm, t_ref, z_ref, v_ref, m, N):
    g = prm[G]
    zp, vp, _ = plate_state(t, prm)
    en = 0.0
    for j in range(N):
        if j < m:
            zj = zp + j + 0.5
            vj = vp
        else:
            zj, vj = _pos(j, t, t_ref, z_ref, v_ref, g)
        en += 0.5 * vj * vj + g * zj
    return en


@njit(cache=True)
def _join(t, m, to_t, prm, cluster, bond, pt, N):
    """Bead m (and, in cluster mode, the enduring chain above it) starts riding on the plate.

    Returns the new number of riding beads and take-off time."""
    hi = m
    if cluster:
        while hi < N - 1 and bond[hi] != 0:
            hi += 1
    if m == 0:
        to_t = next_takeoff(t, prm)
    for q in range(m, hi + 1):
        if q < N - 1:
            bond[q] = 0
        if q >= 1:
            pt[q - 1] = INF
    if hi < N - 1:
        pt[hi] = INF
    return hi + 1, to_t


@njit(cache=True)
def run_exact(prm, iprm, budget_rate, t_ref, z_ref, v_ref, tlast, bond, pt, sc, cnt, ts, k_stop, zs,
              en, logf, logi):
    """Advance until sample k_stop - 1 has been taken.  Returns a status code.

    The hot scalars live in locals for the duration of the call and are stored back
    into ``sc`` and ``cnt`` before it returns (chunking does not change the result)."""
    N = z_ref.shape[0]
    g = prm[G]
    invT = 1.0 / prm[PER]
    e = prm[E]
    ew = prm[EW]
    tcm = prm[TC]
    vst = prm[VST]
    mode = iprm[I_MODE]
    cluster = mode == MODE_CLUSTER
    tcmode = mode == MODE_TC
    lazy = iprm[I_LAZY]
    check = iprm[I_CHECK]
    cap = iprm[I_LOGCAP]
    npair = N - 1
    # ---- locals
    t_now = sc[S_T]
    plt = sc[S_PLT]
    plk = int(sc[S_PLK])
    plw = sc[S_PLW]
    to_t = sc[S_TO]
    m = int(sc[S_M])
    mingap = sc[S_MINGAP]
    tmingap = sc[S_TMINGAP]
    maxe = sc[S_MAXE]
    tlastc = sc[S_TLASTC]
    it = cnt[C_IT]
    n_pair = cnt[C_PAIR]
    n_plate = cnt[C_PLATE]
    n_top = cnt[C_TOP]
    n_join = cnt[C_JOIN]
    n_to = cnt[C_TAKEOFF]
    n_stick = cnt[C_STICK]
    n_re = cnt[C_RECHECK]
    n_tcel = cnt[C_TCEL]
    k = cnt[C_K]
    nlog = cnt[C_LOG]
    n_zero = cnt[C_ZERO]
    status = ST_OK
    while k < k_stop:
        # ---- the next event: min-scan over pairs, plate, take-off, sample
        tmin = INF
        jmin = -1
        for j in range(npair):
            if pt[j] < tmin:
                tmin = pt[j]
                jmin = j
        ev = 0  # 0 pair, 1 plate, 2 take-off, 3 sample
        if plt < tmin:
            tmin = plt
            ev = 1
        if to_t < tmin:
            tmin = to_t
            ev = 2
        if ts[k] <= tmin:
            tmin = ts[k]
            ev = 3
        if tmin != tmin:
            status = ST_NAN
            break
        if tmin < t_now:
            tmin = t_now  # rounding of a zero-time event
        t_now = tmin
        te = tmin
        if ev == 3:
            zp, vp, _ = plate_state(te, prm)
            energy = 0.0
            zprev = 0.0
            bad = False
            for j in range(N):
                if j < m:
                    zj = zp + j + 0.5
                    vj = vp
                else:
                    zj, vj = _pos(j, te, t_ref, z_ref, v_ref, g)
                if zj != zj or vj != vj:
                    bad = True
                zs[k, j] = zj
                energy += 0.5 * vj * vj + g * zj
                gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
                if gap < mingap:
                    mingap = gap
                    tmingap = te
                zprev = zj
            en[k] = energy
            if energy > maxe:
                maxe = energy
            k += 1
            if bad:
                status = ST_NAN
                break
            if mingap < -OVERLAP_TOL:
                status = ST_OVERLAP
                break
            continue
        # ---- a physical event: the hang guard first
        it += 1
        if it > budget_rate * (te * invT + 1.0):
            status = ST_BUDGET
            break
        if ev == 0:
            j = jmin
            z1, v1 = _pos(j, te, t_ref, z_ref, v_ref, g)
            z2, v2 = _pos(j + 1, te, t_ref, z_ref, v_ref, g)
            w = v1 - v2
            gap = z2 - z1 - 1.0
            if gap < mingap:
                mingap = gap
                tmingap = te
            if w <= 0.0:
                pt[j] = _pair_time(j, te, t_ref, z_ref, v_ref, g)
                continue
            if cluster and e * w < vst:
                # enduring contact (the pair would separate slower than v_stick):
                # merge the two rigid chains at their common velocity
                lo = j
                while lo > m and bond[lo - 1] != 0:
                    lo -= 1
                hi = j + 1
                while hi < N - 1 and bond[hi] != 0:
                    hi += 1
                vs = 0.0
                for q in range(lo, hi + 1):
                    _, vq = _pos(q, te, t_ref, z_ref, v_ref, g)
                    vs += vq
                vc = vs / (hi - lo + 1)
                for q in range(lo, hi + 1):
                    zq, _ = _pos(q, te, t_ref, z_ref, v_ref, g)
                    t_ref[q] = te
                    z_ref[q] = zq
                    v_ref[q] = vc
                for q in range(lo, hi):
                    bond[q] = 1
                    pt[q] = INF
                n_stick += 1
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_STICK_PAIR, j, w, 0.0)
                if hi < N - 1:
                    pt[hi] = _pair_time(hi, te, t_ref, z_ref, v_ref, g)
                if lo == m:
                    plt, plk, plw = _plate_event(te, m, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
                elif lo > m:
                    pt[lo - 1] = _pair_time(lo - 1, te, t_ref, z_ref, v_ref, g)
            else:
                ee = e
                if tcmode and (te - tlast[j] < tcm or te - tlast[j + 1] < tcm):
                    ee = 1.0
                    n_tcel += 1
                u1 = 0.5 * ((1.0 - ee) * v1 + (1.0 + ee) * v2)
                u2 = 0.5 * ((1.0 + ee) * v1 + (1.0 - ee) * v2)
                t_ref[j] = te
                z_ref[j] = z1
                v_ref[j] = u1
                t_ref[j + 1] = te
                z_ref[j + 1] = z2
                v_ref[j + 1] = u2
                tlast[j] = te
                tlast[j + 1] = te
                if cluster:
                    bond[j] = 0
                    if j >= 1:
                        bond[j - 1] = 0
                    if j + 1 < N - 1:
                        bond[j + 1] = 0
                n_pair += 1
                if te == tlastc:
                    n_zero += 1
                tlastc = te
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_PAIR, j, w, u2 - u1)
                # the pair itself separates now: no new collision of (j, j+1)
                pt[j] = INF
                if j + 1 < npair:
                    pt[j + 1] = _pair_time(j + 1, te, t_ref, z_ref, v_ref, g)
                if j == m:
                    plt, plk, plw = _plate_event(te, m, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
                elif j > m:
                    pt[j - 1] = _pair_time(j - 1, te, t_ref, z_ref, v_ref, g)
        elif ev == 1:
            if plk == K_RECHECK:
                n_re += 1
                plt, plk, plw = _plate_event(te, m, N, prm, 0, t_ref, z_ref, v_ref, -1.0)
                continue
            if plk == K_JOIN:
                n_join += 1
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_JOIN, m, 0.0, 0.0)
                m, to_t = _join(te, m, to_t, prm, cluster, bond, pt, N)
                plt, plk, plw = _plate_event(te, m, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
                continue
            # a collision of bead m with the plate (m = 0) or with the riding stack's top
            w = plw
            zm, vm = _pos(m, te, t_ref, z_ref, v_ref, g)
            zp, vp, ap = plate_state(te, prm)
            gap = zm - (m + 0.5) - zp
            if gap < mingap:
                mingap = gap
                tmingap = te
            if cluster and (ew if m == 0 else e) * w < vst:
                push = pushing_at(phase_r(te, prm), prm)
                n_stick += 1
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_STICK_PLATE, m, w, 0.0)
                if push:
                    n_join += 1
                    if cap > 0:
                        nlog = _log(logf, logi, nlog, cap, te, L_JOIN, m, 0.0, 0.0)
                    m, to_t = _join(te, m, to_t, prm, cluster, bond, pt, N)
                else:
                    # the plate falls faster than g: the chain takes the plate's velocity and leaves
                    hi = m
                    while hi < N - 1 and bond[hi] != 0:
                        hi += 1
                    for q in range(m, hi + 1):
                        zq, _ = _pos(q, te, t_ref, z_ref, v_ref, g)
                        t_ref[q] = te
                        z_ref[q] = zq
                        v_ref[q] = vp
                    if hi < N - 1:
                        pt[hi] = _pair_time(hi, te, t_ref, z_ref, v_ref, g)
                plt, plk, plw = _plate_event(te, m, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
                continue
            if te == tlastc:
                n_zero += 1
            tlastc = te
            if m == 0:
                ee = ew
                if tcmode and te - tlast[0] < tcm:
                    ee = 1.0
                    n_tcel += 1
                u = vp + ee * w
                t_ref[0] = te
                z_ref[0] = zm
                v_ref[0] = u
                tlast[0] = te
                bond[0] = 0
                n_plate += 1
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_PLATE, 0, w, ee * w)
                plt, plk, plw = _plate_event(te, 0, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
                if npair > 0:
                    pt[0] = _pair_time(0, te, t_ref, z_ref, v_ref, g)
            else:
                # bead m hits bead m-1, which rides on the plate: Eq. (4) with v_{m-1} = v_p;
                # bead m-1 is knocked off the stack (independent-collision model)
                ee = e
                if tcmode and (te - tlast[m] < tcm or te - tlast[m - 1] < tcm):
                    ee = 1.0
                    n_tcel += 1
                vme = vp - w
                ulo = 0.5 * ((1.0 - ee) * vp + (1.0 + ee) * vme)
                uhi = 0.5 * ((1.0 + ee) * vp + (1.0 - ee) * vme)
                t_ref[m - 1] = te
                z_ref[m - 1] = zp + (m - 1) + 0.5
                v_ref[m - 1] = ulo
                t_ref[m] = te
                z_ref[m] = zm
                v_ref[m] = uhi
                tlast[m - 1] = te
                tlast[m] = te
                bond[m - 1] = 0
                if m < N - 1:
                    bond[m] = 0
                n_top += 1
                if cap > 0:
                    nlog = _log(logf, logi, nlog, cap, te, L_TOP, m, w, uhi - ulo)
                m -= 1
                if m == 0:
                    to_t = INF
                pt[m] = INF  # the pair (m, m+1) just separated
                if m + 1 < npair:
                    pt[m + 1] = _pair_time(m + 1, te, t_ref, z_ref, v_ref, g)
                plt, plk, plw = _plate_event(te, m, N, prm, lazy, t_ref, z_ref, v_ref, -1.0)
        else:
            # take-off: the riding stack leaves the plate together, with the plate's velocity
            zp, vp, _ = plate_state(te, prm)
            for q in range(m):
                t_ref[q] = te
                z_ref[q] = zp + q + 0.5
                v_ref[q] = vp
                if q < m - 1:
                    bond[q] = 1 if cluster else 0
                    pt[q] = INF
            n_to += 1
            if cap > 0:
                nlog = _log(logf, logi, nlog, cap, te, L_TAKEOFF, m, 0.0, 0.0)
            if m < N:
                bond[m - 1] = 0
                pt[m - 1] = _pair_time(m - 1, te, t_ref, z_ref, v_ref, g)
            m = 0
            to_t = INF
            # exactly at the inflection phase: the first piece is the convex one
            plt, plk, plw = _plate_event(te, 0, N, prm, lazy, t_ref, z_ref, v_ref, 0.0)
        if check != 0:
            mg = _all_gaps(te, prm, t_ref, z_ref, v_ref, m, N)
            if mg < mingap:
                mingap = mg
                tmingap = te
            if check > 1:
                ee2 = _energy(te, prm, t_ref, z_ref, v_ref, m, N)
                if ee2 > maxe:
                    maxe = ee2
        if mingap < -OVERLAP_TOL:
            status = ST_OVERLAP
            break
    # ---- store the locals back
    sc[S_T] = t_now
    sc[S_PLT] = plt
    sc[S_PLK] = plk
    sc[S_PLW] = plw
    sc[S_TO] = to_t
    sc[S_M] = m
    sc[S_MINGAP] = mingap
    sc[S_TMINGAP] = tmingap
    sc[S_MAXE] = maxe
    sc[S_TLASTC] = tlastc
    cnt[C_IT] = it
    cnt[C_PAIR] = n_pair
    cnt[C_PLATE] = n_plate
    cnt[C_TOP] = n_top
    cnt[C_JOIN] = n_join
    cnt[C_TAKEOFF] = n_to
    cnt[C_STICK] = n_stick
    cnt[C_RECHECK] = n_re
    cnt[C_TCEL] = n_tcel
    cnt[C_K] = k
    cnt[C_LOG] = nlog
    cnt[C_ZERO] = n_zero
    return status


@njit(cache=True)
def init_exact(prm, iprm, t0, t_ref, z_ref, v_ref, pt, sc):
    """Event times for a fresh state at time t0 (every bead free)."""
    N = z_ref.shape[0]
    g = prm[G]
    sc[S_T] = t0
    sc[S_M] = 0
    sc[S_TO] = INF
    sc[S_MINGAP] = INF
    sc[S_TMINGAP] = t0
    sc[S_MAXE] = -INF
    sc[S_TLASTC] = -INF
    for j in range(N - 1):
        pt[j] = _pair_time(j, t0, t_ref, z_ref, v_ref, g)
    plt, plk, plw = _plate_event(t0, 0, N, prm, iprm[I_LAZY], t_ref, z_ref, v_ref, -1.0)
    sc[S_PLT] = plt
    sc[S_PLK] = plk
    sc[S_PLW] = plw


@njit(cache=True)
def plate_first_contact(t0, z, v, off, prm):
    """The root finder alone (for tests): (tau, kind, w) of the first contact."""
    return plate_search(t0, z, v, off, prm, 0, -1.0)


# =========================================================================== stepped scheme

SS_MINGAP, SS_TMINGAP, SS_MAXE = range(3)
NSSC = 3
SC_STEP, SC_K, SC_PLATE, SC_PAIR = range(4)
NSCNT = 4
SST_OK, SST_NAN, SST_PASS = 0, 1, 2
PASS_TOL = 0.5


@njit(cache=True)
def run_stepped(prm, dt, z, v, work, sc, cnt, ts, k_stop, zs, en):
    """Advance the state (z, v at t = cnt[SC_STEP] * dt) until sample k_stop - 1 is taken."""
    N = z.shape[0]
    g = prm[G]
    e = prm[E]
    ew = prm[EW]
    zold = work[0]
    vold = work[1]
    tcol = work[2]
    k = cnt[SC_K]
    K = ts.shape[0]
    n = cnt[SC_STEP]
    while k < k_stop:
        ta = n * dt
        tb = (n + 1) * dt
        # samples inside [ta, tb): free flight from the state at ta
        while k < k_stop and ts[k] < tb:
            tau = ts[k] - ta
            zp, _, _ = plate_state(ts[k], prm)
            energy = 0.0
            zprev = 0.0
            for j in range(N):
                zj = z[j] + tau * (v[j] - 0.5 * g * tau)
                vj = v[j] - g * tau
                if zj != zj or vj != vj:
                    return SST_NAN
                zs[k, j] = zj
                energy += 0.5 * vj * vj + g * zj
                gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
                if gap < sc[SS_MINGAP]:
                    sc[SS_MINGAP] = gap
                    sc[SS_TMINGAP] = ts[k]
                zprev = zj
            en[k] = energy
            if energy > sc[SS_MAXE]:
                sc[SS_MAXE] = energy
            k += 1
            cnt[SC_K] = k
        if k >= k_stop:
            break
        h = tb - ta
        for j in range(N):
            zold[j] = z[j]
            vold[j] = v[j]
            z[j] = z[j] + h * (v[j] - 0.5 * g * h)
            v[j] = v[j] - g * h
            tcol[j] = ta
        # plate
        zpb, vpb, _ = plate_state(tb, prm)
        gb = z[0] - 0.5 - zpb
        if gb <= 0.0 and v[0] < vpb:
            zpa, _, _ = plate_state(ta, prm)
            ga = zold[0] - 0.5 - zpa
            s = ga / (ga - gb) if ga > 0.0 else 0.0
            tc = ta + s * h
            t1 = tc - ta
            zc = zold[0] + t1 * (vold[0] - 0.5 * g * t1)
            vc = vold[0] - g * t1
            _, vpc, _ = plate_state(tc, prm)
            u = (1.0 + ew) * vpc - ew * vc
            t2 = tb - tc
            z[0] = zc + t2 * (u - 0.5 * g * t2)
            v[0] = u - g * t2
            tcol[0] = tc
            cnt[SC_PLATE] += 1
        # pairs, bottom-up
        for i in range(1, N):
            gap = z[i] - z[i - 1] - 1.0
            if gap < -PASS_TOL:
                sc[SS_MINGAP] = gap
                sc[SS_TMINGAP] = tb
                cnt[SC_STEP] = n + 1
                return SST_PASS
            w = v[i - 1] - v[i]
            if gap <= 0.0 and w > 0.0:
                back = -gap / w
                tc = tb - back
                lo = tcol[i - 1] if tcol[i - 1] > tcol[i] else tcol[i]
                if tc < lo:
                    tc = lo
                back = tb - tc
                z1 = z[i - 1] - back * (v[i - 1] + 0.5 * g * back)
                v1 = v[i - 1] + g * back
                z2 = z[i] - back * (v[i] + 0.5 * g * back)
                v2 = v[i] + g * back
                u1 = 0.5 * ((1.0 - e) * v1 + (1.0 + e) * v2)
                u2 = 0.5 * ((1.0 + e) * v1 + (1.0 - e) * v2)
                z[i - 1] = z1 + back * (u1 - 0.5 * g * back)
                v[i - 1] = u1 - g * back
                z[i] = z2 + back * (u2 - 0.5 * g * back)
                v[i] = u2 - g * back
                tcol[i - 1] = tc
                tcol[i] = tc
                cnt[SC_PAIR] += 1
        n += 1
        cnt[SC_STEP] = n
    return SST_OK
