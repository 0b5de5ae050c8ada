"""Low-level entry points of the reference solver: a column of any N, explicit initial state.

:func:`analysis.reference.simulate` builds these from a validated scene.  Tests
use them directly for cases a scene cannot express (one bead, a constructed
grazing trajectory, an event log).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from ..errors import SimulationError
from . import _kernels as kern
from . import _stepped as stepped


def make_params(g, omega, a, plate_law, e, e_wall, tc=0.0, v_stick=0.0, wcap_periods=2.0):
    """The kernels' parameter vector (its layout: :mod:`analysis.reference._kernels`)."""
    p = np.zeros(kern.NPARAMS)
    p[kern.G] = g
    p[kern.W] = omega
    if plate_law == "sin":
        p[kern.PA], p[kern.PB], p[kern.PC], p[kern.DEL] = a, 0.0, 0.0, 0.0
    elif plate_law == "one_minus_cos":
        p[kern.PA], p[kern.PB], p[kern.PC], p[kern.DEL] = 0.0, -a, a, -0.5 * math.pi
    else:
        raise ValueError(plate_law)
    p[kern.AMP] = a
    p[kern.E], p[kern.EW], p[kern.TC], p[kern.VST] = e, e_wall, tc, v_stick
    acc = a * omega * omega
    if a > 0 and acc > g:
        p[kern.INFL] = 1.0
        p[kern.PSI1] = math.asin(g / acc)
    else:
        p[kern.INFL] = 0.0
        p[kern.PSI1] = 0.5 * math.pi
    p[kern.DCV] = math.pi - 2.0 * p[kern.PSI1]
    p[kern.PER] = 2.0 * math.pi / omega
    p[kern.WCAP] = wcap_periods * p[kern.PER]
    return p


REGULARIZATIONS = {"none": kern.MODE_NONE, "tc": kern.MODE_TC, "cluster": kern.MODE_CLUSTER}
LOG_KINDS = {kern.L_PAIR: "pair", kern.L_PLATE: "plate", kern.L_TOP: "top", kern.L_JOIN: "join",
             kern.L_TAKEOFF: "takeoff", kern.L_STICK_PAIR: "stick_pair", kern.L_STICK_PLATE: "stick_plate"}


@dataclass(frozen=True)
class Column:
    """Physical and numerical parameters of one column (units m = d = g = 1 unless g says otherwise)."""

    N: int
    omega: float
    a: float
    e: float
    e_wall: float
    g: float = 1.0
    plate_law: str = "sin"
    regularization: str = "tc"
    tc: float = 1e-4
    v_stick: float = 1e-4
    max_events_per_period: int = 10_000_000
    label: str = "column"

    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    def params(self) -> np.ndarray:
        """The kernels' parameter vector (see :mod:`analysis.reference._kernels`)."""
        return make_params(self.g, self.omega, self.a, self.plate_law, self.e, self.e_wall,
                           self.tc if self.regularization == "tc" else 0.0,
                           self.v_stick if self.regularization == "cluster" else 0.0)

    def plate(self, t):
        w, a = self.omega, self.a
        if self.plate_law == "sin":
            return a * np.sin(w * t), a * w * np.cos(w * t)
        return a * (1.0 - np.cos(w * t)), a * w * np.sin(w * t)


@dataclass
class RawRun:
    """What one integration returns."""

    z: np.ndarray  # (K, N) heights at the sample times
    energy: np.ndarray  # (K,) total energy sum(v^2/2 + g z) at the sample times
    counts: dict
    min_gap: float
    t_min_gap: float
    max_energy: float
    wall_seconds: float
    t_end: float
    log: list = field(default_factory=list)  # (t, kind, bead, approach speed, relative speed after)
    extra: dict = field(default_factory=dict)

    @property
    def events(self) -> int:
        return int(self.counts["events"])


def _fail(col: Column, status: int, t: float, counts: dict, min_gap: float, t_gap: float):
    where = f"t = {t:.10g} ({t / col.period:.6g} periods)"
    if status == kern.ST_BUDGET:
        what = (f"event budget exhausted: {counts['iterations']} events by this time exceed "
                f"max_events_per_period = {col.max_events_per_period} per period elapsed (+1); "
                f"the column is probably in a Zeno state or inelastic collapse "
                f"(regularization {col.regularization!r})")
    elif status == kern.ST_NAN:
        what = "a position or event time became NaN"
    elif status == kern.ST_OVERLAP:
        where = f"t = {t_gap:.10g} ({t_gap / col.period:.6g} periods)"
        what = f"overlap {-min_gap:.3g} d beyond the tolerance {kern.OVERLAP_TOL:g} d"
    else:
        what = f"status {status}"
    raise SimulationError(col.label, where, what)


_WARM = {"exact": False, "stepped": False}


def warm_up(method: str = "exact") -> None:
    """Load (or compile) the kernels once, so that wall_seconds measures the simulation only."""
    if _WARM[method]:
        return
    _WARM[method] = True
    col = Column(N=2, omega=1.0, a=0.5, e=0.9, e_wall=0.9)
    ts = np.array([0.1, 0.2])
    if method == "exact":
        integrate_exact(col, [0.5, 1.5], [0.0, 0.0], ts)
    else:
        integrate_stepped(col, [0.5, 1.5], [0.0, 0.0], ts, 0.01)


#: wall time a chunk of the event loop aims at when progress is reported (seconds)
CHUNK_SECONDS = 0.5
#: events of the first chunk and the fewest of any chunk (an event costs up to ~2 ms at N = 1e5,
#: its min-scan being O(N)); chunks then grow by at most 4x per call
FIRST_EVENTS = 100
MIN_EVENTS = 100


def drive_exact(advance, where, uncount, prm, budget: float, K: int, *, progress=None,
                chunk: int | None = None, clock=time.perf_counter) -> int:
    """Run the exact kernel to sample K in chunks; return its status.

    ``advance(prm, budget_rate, k_stop)`` calls the kernel, ``where()`` returns
    (events counted by its hang guard, clock, samples taken), ``uncount()`` takes
    back the count of an event the kernel stopped before doing.

    The chunks are cut by wall time (about CHUNK_SECONDS each, measured with
    ``clock``) in events as well as in samples (or in fixed chunks of ``chunk``
    samples), so a transient without samples or a period of millions of events
    still reports progress every few seconds, and Ctrl-C stops a run within a
    chunk (Python sees the signal only between kernel calls).  The event cap is the kernel's own hang guard with the
    period set to infinity (``it > cap``), kept below the real guard's threshold
    at the chunk's start, so that the real guard cannot fire unseen inside a
    chunk; when the cap stops the kernel, the real guard is evaluated at that
    event exactly as the kernel would.  Either way the dynamics, the counts and
    every statistic are those of a single call (tests/test_progress.py).
    """
    k, status = 0, kern.ST_OK
    capped = prm.copy()
    capped[kern.PER] = math.inf  # the hang guard's test becomes it > budget_rate: an event cap
    inv_period = 1.0 / prm[kern.PER]
    events, samples = FIRST_EVENTS, (1 if chunk is None else max(1, int(chunk)))
    while k < K:
        it0, t0, _ = where()
        cap = min(it0 + events, math.floor(budget * (t0 * inv_period + 1.0)))
        w0 = clock()
        status = advance(capped, float(cap), min(K, k + samples))
        spent = clock() - w0
        it, t, k = where()
        if status == kern.ST_BUDGET:
            if it > budget * (t * inv_period + 1.0):  # the real hang guard, at the same event
                return status
            uncount()  # our cap: that event is still to be done, by the next call
            status = kern.ST_OK
        if status != kern.ST_OK:
            return status
        if progress is not None:
            progress(t * inv_period)
        grow = 4.0 if spent <= 0 else min(4.0, max(0.25, CHUNK_SECONDS / spent))
        events = max(MIN_EVENTS, int(events * grow))
        if chunk is None:
            samples = max(1, int(samples * grow))
    return status


def integrate_exact(col: Column, z0, v0, ts, *, t0: float = 0.0, progress=None,
                    check_every_event: bool = False, energy_every_event: bool = False,
                    log_events: int = 0, lazy: bool = True, chunk: int | None = None,
                    clock=time.perf_counter) -> RawRun:
    """Exact event-driven integration from (z0, v0) at t0, sampled at the times ts (ascending, >= t0).

    ``progress`` is None or a callable progress(done_periods), called every
    CHUNK_SECONDS or so of work (:func:`drive_exact`; ``clock`` measures it).
    Chunking never changes the result.  ``check_every_event`` computes every gap
    after every event (slow; tests).  ``log_events`` keeps the first so many events.
    """
    N = int(col.N)
    z_ref = np.array(z0, dtype=np.float64).copy()
    v_ref = np.array(v0, dtype=np.float64).copy()
    ts = np.ascontiguousarray(ts, dtype=np.float64)
    if z_ref.shape != (N,) or v_ref.shape != (N,):
        raise ValueError("z0 and v0 must have shape (N,)")
    if ts.size and ts[0] < t0:
        raise ValueError("sample times must be >= t0")
    K = ts.size
    params = col.params()
    options = np.zeros(kern.NOPT, dtype=np.int64)
    options[kern.OPT_MODE] = REGULARIZATIONS[col.regularization]
    options[kern.OPT_LAZY] = 1 if lazy else 0
    options[kern.OPT_CHECK] = (2 if energy_every_event else 1) if (check_every_event or energy_every_event) else 0
    options[kern.OPT_LOG_CAP] = int(log_events)
    st = kern.ExactState(
        t_ref=np.full(N, float(t0)), z_ref=z_ref, v_ref=v_ref, t_last=np.full(N, -np.inf),
        bond=np.zeros(N, dtype=np.int8), pair_t=np.full(max(N - 1, 1), np.inf),
        state=np.zeros(kern.NSTATE), counts=np.zeros(kern.NCOUNT, dtype=np.int64),
        log_f=np.zeros((max(int(log_events), 1), 3)),
        log_i=np.zeros((max(int(log_events), 1), 2), dtype=np.int64))
    sc, cnt = st.state, st.counts
    zs = np.zeros((K, N))
    en = np.zeros(K)
    budget = float(col.max_events_per_period)
    warm_up("exact")
    wall0 = time.perf_counter()
    kern.init_exact(params, options, float(t0), *st)

    def advance(p, budget_rate, k_stop):
        return kern.run_exact(p, options, budget_rate, *st, ts, k_stop, zs, en)

    def where():  # (events counted by the hang guard, clock, samples taken)
        return int(cnt[kern.C_ITER]), float(sc[kern.S_CLOCK]), int(cnt[kern.C_SAMPLES])

    def uncount():
        cnt[kern.C_ITER] -= 1

    status = drive_exact(advance, where, uncount, params, budget, K, progress=progress, chunk=chunk,
                         clock=clock)
    wall = time.perf_counter() - wall0
    counts = {
        "pair": int(cnt[kern.C_PAIR]), "plate": int(cnt[kern.C_PLATE]), "top": int(cnt[kern.C_TOP]),
        "join": int(cnt[kern.C_JOIN]), "takeoff": int(cnt[kern.C_TAKEOFF]), "stick": int(cnt[kern.C_STICK]),
        "recheck": int(cnt[kern.C_RECHECK]), "tc_elastic": int(cnt[kern.C_TC_ELASTIC]),
        "zero_time": int(cnt[kern.C_ZERO_TIME]), "iterations": int(cnt[kern.C_ITER]),
    }
    counts["collisions"] = counts["pair"] + counts["plate"] + counts["top"]
    counts["events"] = counts["iterations"] - counts["recheck"]
    if status != kern.ST_OK:
        _fail(col, status, float(sc[kern.S_CLOCK]), counts, float(sc[kern.S_MIN_GAP]),
              float(sc[kern.S_MIN_GAP_T]))
    log = []
    for i in range(int(cnt[kern.C_LOGGED])):
        log.append((float(st.log_f[i, 0]), LOG_KINDS.get(int(st.log_i[i, 0]), "?"), int(st.log_i[i, 1]),
                    float(st.log_f[i, 1]), float(st.log_f[i, 2])))
    # the state at the end (the riding beads move with the plate)
    t_end = float(sc[kern.S_CLOCK])
    m = int(sc[kern.S_RIDING])
    tau = t_end - st.t_ref
    zf = z_ref + tau * (v_ref - 0.5 * col.g * tau)
    vf = v_ref - col.g * tau
    zp, vp = col.plate(t_end)
    zf[:m] = zp + np.arange(m) + 0.5
    vf[:m] = vp
    return RawRun(z=zs, energy=en, counts=counts, min_gap=float(sc[kern.S_MIN_GAP]),
                  t_min_gap=float(sc[kern.S_MIN_GAP_T]), max_energy=float(sc[kern.S_MAX_ENERGY]),
                  wall_seconds=wall, t_end=t_end, log=log,
                  extra={"z_end": zf, "v_end": vf, "riding_end": m})


def integrate_stepped(col: Column, z0, v0, ts, dt: float, *, progress=None,
                      chunk: int | None = None, every_pair: bool = False) -> RawRun:
    """The paper's fixed-step scheme from (z0, v0) at t = 0 (see :mod:`analysis.reference._stepped`).
    ``every_pair``: collide every overlapping pair (and bead 1 overlapping the plate), approaching or
    not -- the other reading of the paper's "collisions, which occur for |z_{i+1} - z_i| <= d"."""
    N = int(col.N)
    z = np.array(z0, dtype=np.float64).copy()
    v = np.array(v0, dtype=np.float64).copy()
    ts = np.ascontiguousarray(ts, dtype=np.float64)
    K = ts.size
    params = col.params()
    params[kern.EVERY] = 1.0 if every_pair else 0.0
    zs = np.zeros((K, N))
    en = np.zeros(K)
    cnt = np.zeros(stepped.NSTEPPED_COUNT, dtype=np.int64)
    sc = np.zeros(stepped.NSTEPPED_STATE)
    sc[stepped.SS_MIN_GAP] = np.inf
    sc[stepped.SS_MAX_ENERGY] = -np.inf
    scratch = np.zeros((3, N))
    warm_up("stepped")
    wall0 = time.perf_counter()
    if chunk is None:
        chunk = K if progress is None else max(1, K // 200)
    k = 0
    status = 0
    while k < K:
        k_stop = min(K, k + chunk)
        status = stepped.run_stepped(params, float(dt), z, v, scratch, sc, cnt, ts, k_stop, zs, en)
        k = int(cnt[stepped.SC_SAMPLES])
        if status != 0:
            break
        if progress is not None:
            progress(cnt[stepped.SC_STEPS] * dt / col.period)
    wall = time.perf_counter() - wall0
    counts = {"steps": int(cnt[stepped.SC_STEPS]), "plate": int(cnt[stepped.SC_PLATE]),
              "pair": int(cnt[stepped.SC_PAIR])}
    counts["collisions"] = counts["plate"] + counts["pair"]
    counts["events"] = counts["collisions"]
    if status != 0:
        t = float(cnt[stepped.SC_STEPS] * dt)
        if status == stepped.SST_NAN:
            what = "a position became NaN"
        else:
            what = (f"beads passed through each other (overlap {-sc[stepped.SS_MIN_GAP]:.3g} d): "
                    f"dt = {dt:g} is too large for this scene")
        raise SimulationError(col.label, f"step {int(cnt[stepped.SC_STEPS])} (t = {t:.10g})", what)
    return RawRun(z=zs, energy=en, counts=counts, min_gap=float(sc[stepped.SS_MIN_GAP]),
                  t_min_gap=float(sc[stepped.SS_MIN_GAP_T]), max_energy=float(sc[stepped.SS_MAX_ENERGY]),
                  wall_seconds=wall, t_end=float(cnt[stepped.SC_STEPS] * dt),
                  extra={"z_end": z, "v_end": v})
