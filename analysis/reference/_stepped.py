r"""The paper's fixed-step scheme (numba), ``reference.method = 'stepped'``.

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

from numba import njit

from ._plate import EW, E, G, plate_state

S_MINGAP, S_TMINGAP, S_MAXE = range(3)
NSC = 3
C_STEP, C_K, C_PLATE, C_PAIR = range(4)
NCNT = 4
ST_OK, ST_NAN, ST_PASS = 0, 1, 2
PASS_TOL = 0.5


@njit(cache=True)
def run_stepped(prm, dt, z, v, work, sc, cnt, ts, k_stop, zs, en):
    """Advance the state (z, v at t = cnt[C_STEP] * dt) until sample k_stop - 1 is taken."""
    N = z.shape[0]
    g = prm[G]
    e = prm[E]
    ew = prm[EW]
    zold = work[0]
    vold = work[1]
    tcol = work[2]
    k = cnt[C_K]
    K = ts.shape[0]
    n = cnt[C_STEP]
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
                    return ST_NAN
                zs[k, j] = zj
                energy += 0.5 * vj * vj + g * zj
                gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
                if gap < sc[S_MINGAP]:
                    sc[S_MINGAP] = gap
                    sc[S_TMINGAP] = ts[k]
                zprev = zj
            en[k] = energy
            if energy > sc[S_MAXE]:
                sc[S_MAXE] = energy
            k += 1
            cnt[C_K] = k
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
            cnt[C_PLATE] += 1
        # pairs, bottom-up
        for i in range(1, N):
            gap = z[i] - z[i - 1] - 1.0
            if gap < -PASS_TOL:
                sc[S_MINGAP] = gap
                sc[S_TMINGAP] = tb
                cnt[C_STEP] = n + 1
                return ST_PASS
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
                cnt[C_PAIR] += 1
        n += 1
        cnt[C_STEP] = n
    return ST_OK
