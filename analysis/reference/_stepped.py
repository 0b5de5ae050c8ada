"""Numba kernel of the paper's stepped scheme (``reference.method = 'stepped'``), on its own.

Why a module of its own is safe with numba's on-disk cache (``cache=True``), which is keyed on the
file that defines a function and not on the files its jitted callees come from: nothing jitted
here comes from another file.  The two things the scheme shares with the exact kernels of
:mod:`._kernels` are copied, and checked:

* the parameter vector's layout (the indices below): compared with :mod:`._kernels`' at import,
  so a layout changed there and not here stops the import (a stale compiled copy cannot run);
* the plate's law, :func:`_plate` (the formulas of :func:`._kernels.plate_state`, in the same
  order, so the same floating-point operations): ``tests/test_reference.py`` checks that both
  give the same bits over many times, both plate laws and extreme parameters.

An edit of this file recompiles it; an edit of :mod:`._kernels` cannot change what runs here.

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
   z_1 - z_p(t_{n+1}) <= 1/2, a pair if z_{i+1} - z_i <= 1.  One that overlaps but separates is left
   alone (else an overlap left by a step collides again); params[EVERY] = 1 collides it too, at
   t_{n+1} (the reading "every pair with |z_{i+1} - z_i| <= d", issue 25).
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

from . import _kernels as _exact

# the parameter vector's layout (analysis.reference._kernels, whose docstring documents it)
G, W, PA, PB, PC, E, EW, EVERY = 0, 1, 2, 3, 4, 6, 7, 16
if (G, W, PA, PB, PC, E, EW, EVERY) != (_exact.G, _exact.W, _exact.PA, _exact.PB, _exact.PC, _exact.E,
                                        _exact.EW, _exact.EVERY):
    raise ImportError("analysis/reference/_stepped.py: its copy of the parameter layout is not the one of "
                      "_kernels.py: update the indices at the top of _stepped.py")


@njit(cache=True, _nrt=False)
def _plate(t, params):
    """Plate position, velocity and acceleration at time t: :func:`._kernels.plate_state`'s formulas."""
    w = params[W]
    s = math.sin(w * t)
    c = math.cos(w * t)
    zp = params[PA] * s + params[PB] * c + params[PC]
    vp = w * (params[PA] * c - params[PB] * s)
    ap = -w * w * (params[PA] * s + params[PB] * c)
    return zp, vp, ap


SS_MIN_GAP, SS_MIN_GAP_T, SS_MAX_ENERGY = range(3)
NSTEPPED_STATE = 3
SC_STEPS, SC_SAMPLES, SC_PLATE, SC_PAIR = range(4)
NSTEPPED_COUNT = 4
SST_OK, SST_NAN, SST_PASS = 0, 1, 2
PASS_TOL = 0.5


@njit(cache=True, _nrt=False)
def run_stepped(params, dt, z, v, scratch, state, counts, t_samples, k_stop, z_samples, e_samples):
    """Advance the state (z, v at t = counts[SC_STEPS] * dt) until sample k_stop - 1 is taken."""
    N = z.shape[0]
    g = params[G]
    e = params[E]
    ew = params[EW]
    zold = scratch[0]
    vold = scratch[1]
    tcol = scratch[2]
    k = counts[SC_SAMPLES]
    n = counts[SC_STEPS]
    while k < k_stop:
        ta = n * dt
        tb = (n + 1) * dt
        # samples inside [ta, tb): free flight from the state at ta
        while k < k_stop and t_samples[k] < tb:
            tau = t_samples[k] - ta
            zp, _, _ = _plate(t_samples[k], params)
            energy = 0.0
            zprev = 0.0
            for j in range(N):
                zj = z[j] + tau * (v[j] - 0.5 * g * tau)
                vj = v[j] - g * tau
                if zj != zj or vj != vj:
                    return SST_NAN
                z_samples[k, j] = zj
                energy += 0.5 * vj * vj + g * zj
                gap = (zj - 0.5 - zp) if j == 0 else (zj - zprev - 1.0)
                if gap < state[SS_MIN_GAP]:
                    state[SS_MIN_GAP] = gap
                    state[SS_MIN_GAP_T] = t_samples[k]
                zprev = zj
            e_samples[k] = energy
            if energy > state[SS_MAX_ENERGY]:
                state[SS_MAX_ENERGY] = energy
            k += 1
            counts[SC_SAMPLES] = k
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
        zpb, vpb, _ = _plate(tb, params)
        gb = z[0] - 0.5 - zpb
        every = params[EVERY] != 0.0
        if gb <= 0.0 and (v[0] < vpb or every):
            zpa, _, _ = _plate(ta, params)
            ga = zold[0] - 0.5 - zpa
            s = ga / (ga - gb) if ga > 0.0 else (0.0 if v[0] < vpb else 1.0)
            tc = ta + s * h
            t1 = tc - ta
            zc = zold[0] + t1 * (vold[0] - 0.5 * g * t1)
            vc = vold[0] - g * t1
            _, vpc, _ = _plate(tc, params)
            u = (1.0 + ew) * vpc - ew * vc
            t2 = tb - tc
            z[0] = zc + t2 * (u - 0.5 * g * t2)
            v[0] = u - g * t2
            tcol[0] = tc
            counts[SC_PLATE] += 1
        # pairs, bottom-up
        for i in range(1, N):
            gap = z[i] - z[i - 1] - 1.0
            if gap < -PASS_TOL:
                state[SS_MIN_GAP] = gap
                state[SS_MIN_GAP_T] = tb
                counts[SC_STEPS] = n + 1
                return SST_PASS
            w = v[i - 1] - v[i]
            if gap <= 0.0 and (w > 0.0 or every):
                back = -gap / w if w > 0.0 else 0.0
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
                counts[SC_PAIR] += 1
        n += 1
        counts[SC_STEPS] = n
    return SST_OK
