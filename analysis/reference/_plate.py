r"""The plate: its law, its phase bookkeeping, and the first-contact root finder.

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
        f, fp, _ = _fe(x, f0, d0, pz, vpw, vp0, g, w)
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
        if step <= 4.0 * EPS * abs(xn) or r - l <= 4.0 * EPS * abs(r):
            return xn, (-fp if fp < 0.0 else 0.0)
        if newton and step <= 1e-8 * abs(xn) and step <= 1e-2 * prev:
            # quadratic convergence: the error of xn is below rounding; f' barely changes
            return xn, (-fp if fp < 0.0 else 0.0)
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
    hi_l = prm[PC] + amp + off
    lo_l = prm[PC] - amp + off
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
