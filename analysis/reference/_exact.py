"""The exact event-driven kernel (numba).  See :mod:`analysis.reference` for the physics.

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
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from ._plate import (EPS, G, GAP_TOL, INF, K_COLLIDE, K_JOIN, K_NONE, K_RECHECK, PER, E, EW,
                     TC, VST, contact_floor, next_takeoff, phase_r, plate_search, plate_state,
                     pushing_at)

# scalar state sc[...]
S_T, S_PLT, S_PLK, S_PLW, S_TO, S_M, S_MINGAP, S_MAXE, S_ELAST, S_TMINGAP = range(10)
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
L_PAIR, L_PLATE, L_TOP, L_JOIN, L_TAKEOFF, L_STICK_PAIR, L_STICK_PLATE, L_RECHECK = 1, 2, 3, 4, 5, 6, 7, 8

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
def _replate(t, prm, iprm, t_ref, z_ref, v_ref, sc, N, force_full, r_override):
    m = int(sc[S_M])
    if m >= N:
        sc[S_PLT] = INF
        sc[S_PLK] = K_NONE
        sc[S_PLW] = 0.0
        return
    z, v = _pos(m, t, t_ref, z_ref, v_ref, prm[G])
    lazy = 0 if force_full else iprm[I_LAZY]
    tau, kind, w = plate_search(t, z, v, m + 0.5, prm, lazy, r_override)
    if kind == K_NONE:
        sc[S_PLT] = INF
    else:
        sc[S_PLT] = t + tau
    sc[S_PLK] = kind
    sc[S_PLW] = w


@njit(cache=True)
def _log(cnt, logf, logi, iprm, t, kind, bead, w, u):
    k = cnt[C_LOG]
    if k < iprm[I_LOGCAP]:
        logf[k, 0] = t
        logf[k, 1] = w
        logf[k, 2] = u
        logi[k, 0] = kind
        logi[k, 1] = bead
        cnt[C_LOG] = k + 1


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
def _join(t, prm, iprm, t_ref, z_ref, v_ref, bond, pt, sc, cnt, N, logf, logi):
    """Bead m (and, in cluster mode, the enduring chain above it) starts riding on the plate."""
    m = int(sc[S_M])
    hi = m
    if iprm[I_MODE] == MODE_CLUSTER:
        while hi < N - 1 and bond[hi] != 0:
            hi += 1
    if m == 0:
        sc[S_TO] = next_takeoff(t, prm)
    for q in range(m, hi + 1):
        if q < N - 1:
            bond[q] = 0
        if q >= 1:
            pt[q - 1] = INF
    if hi < N - 1:
        pt[hi] = INF
    sc[S_M] = hi + 1
    cnt[C_JOIN] += 1
    _log(cnt, logf, logi, iprm, t, L_JOIN, m, 0.0, 0.0)
    _replate(t, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)


@njit(cache=True)
def run_exact(prm, iprm, budget_rate, t_ref, z_ref, v_ref, tlast, bond, pt, sc, cnt, ts, k_stop, zs,
              en, logf, logi):
    """Advance until sample k_stop - 1 has been taken.  Returns a status code."""
    N = z_ref.shape[0]
    g = prm[G]
    T = prm[PER]
    e = prm[E]
    ew = prm[EW]
    tcm = prm[TC]
    vst = prm[VST]
    mode = iprm[I_MODE]
    check = iprm[I_CHECK]
    K = ts.shape[0]
    k = cnt[C_K]
    npair = N - 1
    while k < k_stop:
        t_now = sc[S_T]
        # ---- the next event: min-scan over pairs, plate, take-off, sample
        tmin = INF
        jmin = -1
        for j in range(npair):
            if pt[j] < tmin:
                tmin = pt[j]
                jmin = j
        ev = 0  # 0 pair, 1 plate, 2 take-off, 3 sample
        if sc[S_PLT] < tmin:
            tmin = sc[S_PLT]
            ev = 1
        if sc[S_TO] < tmin:
            tmin = sc[S_TO]
            ev = 2
        tsk = ts[k]
        if tsk <= tmin:
            tmin = tsk
            ev = 3
        if tmin != tmin:
            return ST_NAN
        if tmin < t_now:
            tmin = t_now  # rounding of a zero-time event
        sc[S_T] = tmin
        te = tmin
        if ev == 3:
            m = int(sc[S_M])
            zp, vp, _ = plate_state(te, prm)
            energy = 0.0
            zprev = 0.0
            for j in range(N):
                if j < m:
                    zj = zp + j + 0.5
                    vj = vp
                else:
                    zj, vj = _pos(j, te, t_ref, z_ref, v_ref, g)
                if zj != zj or vj != vj:
                    return ST_NAN
                zs[k, j] = zj
                energy += 0.5 * vj * vj + g * zj
                gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
                if gap < sc[S_MINGAP]:
                    sc[S_MINGAP] = gap
                    sc[S_TMINGAP] = te
                zprev = zj
            en[k] = energy
            if energy > sc[S_MAXE]:
                sc[S_MAXE] = energy
            k += 1
            cnt[C_K] = k
            if sc[S_MINGAP] < -OVERLAP_TOL:
                return ST_OVERLAP
            continue
        # ---- a physical event: the hang guard first
        cnt[C_IT] += 1
        if cnt[C_IT] > budget_rate * (te / T + 1.0):
            return ST_BUDGET
        m = int(sc[S_M])
        if ev == 0:
            j = jmin
            z1, v1 = _pos(j, te, t_ref, z_ref, v_ref, g)
            z2, v2 = _pos(j + 1, te, t_ref, z_ref, v_ref, g)
            w = v1 - v2
            gap = z2 - z1 - 1.0
            if gap < sc[S_MINGAP]:
                sc[S_MINGAP] = gap
                sc[S_TMINGAP] = te
            if w <= 0.0:
                pt[j] = _pair_time(j, te, t_ref, z_ref, v_ref, g)
                continue
            if mode == MODE_CLUSTER and w < vst:
                # enduring contact: merge the two rigid chains at their common velocity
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
                cnt[C_STICK] += 1
                _log(cnt, logf, logi, iprm, te, L_STICK_PAIR, j, w, 0.0)
                if hi < N - 1:
                    pt[hi] = _pair_time(hi, te, t_ref, z_ref, v_ref, g)
                if lo == m:
                    _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)
                elif lo > m:
                    pt[lo - 1] = _pair_time(lo - 1, te, t_ref, z_ref, v_ref, g)
            else:
                ee = e
                if mode == MODE_TC and (te - tlast[j] < tcm or te - tlast[j + 1] < tcm):
                    ee = 1.0
                    cnt[C_TCEL] += 1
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
                bond[j] = 0
                if j >= 1:
                    bond[j - 1] = 0
                if j + 1 < N - 1:
                    bond[j + 1] = 0
                cnt[C_PAIR] += 1
                if te == t_now:
                    cnt[C_ZERO] += 1
                _log(cnt, logf, logi, iprm, te, L_PAIR, j, w, u2 - u1)
                pt[j] = _pair_time(j, te, t_ref, z_ref, v_ref, g)
                if j + 1 < N - 1:
                    pt[j + 1] = _pair_time(j + 1, te, t_ref, z_ref, v_ref, g)
                if j == m:
                    _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)
                elif j > m:
                    pt[j - 1] = _pair_time(j - 1, te, t_ref, z_ref, v_ref, g)
        elif ev == 1:
            kind = int(sc[S_PLK])
            if kind == K_RECHECK:
                cnt[C_RECHECK] += 1
                _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, True, -1.0)
                continue
            if kind == K_JOIN:
                _join(te, prm, iprm, t_ref, z_ref, v_ref, bond, pt, sc, cnt, N, logf, logi)
                continue
            # a collision of bead m with the plate (m = 0) or with the riding stack's top
            w = sc[S_PLW]
            zm, vm = _pos(m, te, t_ref, z_ref, v_ref, g)
            zp, vp, ap = plate_state(te, prm)
            gap = zm - (m + 0.5) - zp
            if gap < sc[S_MINGAP]:
                sc[S_MINGAP] = gap
                sc[S_TMINGAP] = te
            if mode == MODE_CLUSTER and w < vst:
                push = pushing_at(phase_r(te, prm), prm)
                cnt[C_STICK] += 1
                _log(cnt, logf, logi, iprm, te, L_STICK_PLATE, m, w, 0.0)
                if push:
                    _join(te, prm, iprm, t_ref, z_ref, v_ref, bond, pt, sc, cnt, N, logf, logi)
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
                    _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)
                continue
            if m == 0:
                ee = ew
                if mode == MODE_TC and te - tlast[0] < tcm:
                    ee = 1.0
                    cnt[C_TCEL] += 1
                u = vp + ee * w
                t_ref[0] = te
                z_ref[0] = zm
                v_ref[0] = u
                tlast[0] = te
                bond[0] = 0
                cnt[C_PLATE] += 1
                if te == t_now:
                    cnt[C_ZERO] += 1
                _log(cnt, logf, logi, iprm, te, L_PLATE, 0, w, ee * w)
                _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)
                if N > 1:
                    pt[0] = _pair_time(0, te, t_ref, z_ref, v_ref, g)
            else:
                # bead m hits bead m-1, which rides on the plate: Eq. (4) with v_{m-1} = v_p;
                # bead m-1 is knocked off the stack (independent-collision model)
                ee = e
                if mode == MODE_TC and (te - tlast[m] < tcm or te - tlast[m - 1] < tcm):
                    ee = 1.0
                    cnt[C_TCEL] += 1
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
                cnt[C_TOP] += 1
                if te == t_now:
                    cnt[C_ZERO] += 1
                _log(cnt, logf, logi, iprm, te, L_TOP, m, w, uhi - ulo)
                sc[S_M] = m - 1
                if m - 1 == 0:
                    sc[S_TO] = INF
                pt[m - 1] = _pair_time(m - 1, te, t_ref, z_ref, v_ref, g)
                if m < N - 1:
                    pt[m] = _pair_time(m, te, t_ref, z_ref, v_ref, g)
                _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)
        else:
            # take-off: the riding stack leaves the plate together, with the plate's velocity
            zp, vp, _ = plate_state(te, prm)
            for q in range(m):
                t_ref[q] = te
                z_ref[q] = zp + q + 0.5
                v_ref[q] = vp
                if q < m - 1:
                    bond[q] = 1 if mode == MODE_CLUSTER else 0
                    pt[q] = INF
            sc[S_M] = 0
            sc[S_TO] = INF
            cnt[C_TAKEOFF] += 1
            _log(cnt, logf, logi, iprm, te, L_TAKEOFF, m, 0.0, 0.0)
            if m < N:
                bond[m - 1] = 0
                pt[m - 1] = _pair_time(m - 1, te, t_ref, z_ref, v_ref, g)
            _replate(te, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, 0.0)
        if check != 0:
            mg = _all_gaps(te, prm, t_ref, z_ref, v_ref, int(sc[S_M]), N)
            if mg < sc[S_MINGAP]:
                sc[S_MINGAP] = mg
                sc[S_TMINGAP] = te
            if check > 1:
                ee2 = _energy(te, prm, t_ref, z_ref, v_ref, int(sc[S_M]), N)
                if ee2 > sc[S_MAXE]:
                    sc[S_MAXE] = ee2
        if sc[S_MINGAP] < -OVERLAP_TOL:
            return ST_OVERLAP
    return ST_OK


@njit(cache=True)
def init_exact(prm, iprm, t0, t_ref, z_ref, v_ref, pt, sc):
    """Event times for a fresh state at time t0 (every bead free)."""
    N = z_ref.shape[0]
    g = prm[G]
    sc[S_T] = t0
    sc[S_M] = 0
    sc[S_TO] = INF
    sc[S_MINGAP] = INF
    sc[S_MAXE] = -INF
    for j in range(N - 1):
        pt[j] = _pair_time(j, t0, t_ref, z_ref, v_ref, g)
    _replate(t0, prm, iprm, t_ref, z_ref, v_ref, sc, N, False, -1.0)


@njit(cache=True)
def plate_first_contact(t0, z, v, off, prm):
    """The root finder alone (for tests): (tau, kind, w) of the first contact."""
    return plate_search(t0, z, v, off, prm, 0, -1.0)
