"""The exact event-driven reference solver against exact results.

Each test compares with a closed-form answer (energy conservation, the bouncing
ball, the take-off phase, the period doubling of the completely inelastic ball,
the column resting on the plate), never with numbers the solver printed once.
"""

import json
import math

import numpy as np
import pytest

from analysis.errors import SceneError, SimulationError, UnsupportedEffect
from analysis.reference import run, simulate
from analysis.reference.engine import Column, integrate_exact
from analysis.run import Trajectory
from analysis.scene import Scene
from analysis.stats import classify_regime

OVERLAP = 1e-9


def scene(**kw):
    base = dict(N=10, omega=0.9, a=2.0, e=0.95, e_wall=0.95, transient=5, measure=10,
                samples_per_period=20)
    ref = kw.pop("reference", {})
    base.update(kw)
    base["reference"] = ref
    return Scene.from_dict(base)


def energy_bound(N, a, omega, e_wall, g=1.0):
    """What the plate can inject, for e' < 1 (generous but finite).

    A bead meeting the plate at speed <= W leaves at <= (1+e') a w + e' W, and falls
    back to the plate's range gaining at most 2 sqrt(g a) of speed, so W never exceeds
    W* = ((1+e') a w + 2 sqrt(g a)) / (1 - e'); bead-bead collisions (Eq. 4) are convex
    combinations of the two speeds and never raise the largest one.  The energy is then
    at most N (W*^2/2 + g (a + N + 1)) plus the same again for heights reached by it.
    """
    W = ((1 + e_wall) * a * omega + 2 * math.sqrt(g * a)) / (1 - e_wall)
    return N * (W * W + g * (a + N + 1))


# --------------------------------------------------------------------------- exact invariants


@pytest.mark.parametrize("reg", ["none", "tc"])
def test_energy_conserved_elastic_static_plate(reg):
    N = 10
    col = Column(N=N, omega=1.0, a=0.0, e=1.0, e_wall=1.0, regularization=reg)
    rng = np.random.default_rng(7)
    z0 = 0.5 + np.arange(N) + np.cumsum(rng.uniform(0.0, 0.4, N))
    v0 = rng.uniform(-1.5, 1.5, N)
    E0 = float(np.sum(0.5 * v0**2 + z0))
    ts = np.linspace(0.0, 5000.0, 5001)
    raw = integrate_exact(col, z0, v0, ts, check_every_event=True)
    assert raw.counts["collisions"] >= 100_000
    assert raw.min_gap > -OVERLAP
    rel = np.max(np.abs(raw.energy - E0)) / E0
    assert rel < 1e-10, rel


def test_energy_conserved_through_the_scene_api():
    s = scene(a=0.0, e=1.0, e_wall=1.0, initial="random", initial_gap=0.4, transient=0,
              measure=300, reference=dict(regularization="none"))
    tr = simulate(s)
    z0, _ = __import__("analysis.reference", fromlist=["initial_state"]).initial_state(s)
    E0 = float(np.sum(z0))
    res = tr.result(s)
    assert tr.events > 10_000
    assert abs(res["energy_final"] - E0) / E0 < 1e-10
    assert abs(res["max_energy"] - E0) / E0 < 1e-10
    assert res["min_gap"] > -OVERLAP


@pytest.mark.parametrize("reg", ["none", "cluster"])
@pytest.mark.parametrize("e", [0.9, 0.5])
def test_single_bead_on_a_static_plate(reg, e):
    """Rebound ratio e at every bounce; impact times a geometric series; rest at t_inf."""
    h = 3.0
    col = Column(N=1, omega=1.0, a=0.0, e=0.9, e_wall=e, regularization=reg, v_stick=1e-9)
    v0 = math.sqrt(2 * h)
    raw = integrate_exact(col, [0.5 + h], [0.0], np.array([2.0 * v0 * (1 + e) / (1 - e)]),
                          log_events=5000)
    hits = [(t, w, u) for (t, kind, _, w, u) in raw.log if kind == "plate"]
    t = np.array([x[0] for x in hits])
    w = np.array([x[1] for x in hits])
    u = np.array([x[2] for x in hits])
    n = len(hits)
    assert n > 20
    # speed ratio e at every bounce (the rebound speed, and the next impact speed)
    np.testing.assert_allclose(u / w, e, rtol=1e-12)
    # (the clock resolves t to ~1e-14, so impact speeds carry an absolute error ~g 1e-14)
    np.testing.assert_allclose(w[1:], e * w[:-1], rtol=1e-9, atol=1e-13)
    assert w[0] == pytest.approx(v0, rel=1e-12)
    # impact times: t_1 = v0/g, t_{k+1} = t_k + 2 v0 e^k / g
    k = np.arange(n)
    expect = v0 + 2 * v0 * e * (1 - e**k) / (1 - e)
    np.testing.assert_allclose(t, expect, rtol=0, atol=1e-11)
    # the flights sum to t_inf = (v0/g)(1+e)/(1-e), where the bead comes to rest
    t_inf = v0 * (1 + e) / (1 - e)
    rest = [tt for (tt, kind, *_) in raw.log if kind == "join"]
    assert len(rest) == 1
    # (the cluster rule stops the last bounces, of rebound speed < v_stick, which would
    # have lasted at most 2 v_stick / (g (1 - e)) in all)
    slack = 2 * col.v_stick / (1 - e) if reg == "cluster" else 0.0
    assert rest[0] == pytest.approx(t_inf, abs=1e-9 + slack)
    assert raw.z[-1, 0] == pytest.approx(0.5, abs=1e-14)
    assert raw.min_gap > -OVERLAP


def test_tc_model_bounces_elastically_once_bounces_are_closer_than_tc():
    e, tc, h = 0.8, 1e-3, 1.0
    col = Column(N=1, omega=1.0, a=0.0, e=0.9, e_wall=e, regularization="tc", tc=tc)
    t_inf = math.sqrt(2 * h) * (1 + e) / (1 - e)  # without TC it would rest here
    raw = integrate_exact(col, [0.5 + h], [0.0], np.array([t_inf + 5.0]), log_events=3000)
    hits = [(t, w, u) for (t, kind, _, w, u) in raw.log if kind == "plate"]
    for (t0, _, _), (t1, w1, u1) in zip(hits, hits[1:]):
        expected = 1.0 if t1 - t0 < tc else e
        assert u1 / w1 == pytest.approx(expected, rel=1e-12)
    # the bead never comes to rest: it chatters with bounces about tc apart
    assert not any(kind == "join" for (_, kind, *_) in raw.log)
    assert raw.counts["tc_elastic"] > 1000


@pytest.mark.parametrize("law", ["sin", "one_minus_cos"])
@pytest.mark.parametrize("Gamma", [1.2, 2.0, 4.0, 8.0])
def test_resting_bead_takes_off_where_the_plate_acceleration_is_minus_g(law, Gamma):
    omega = 1.0
    col = Column(N=1, omega=omega, a=Gamma / omega**2, e=0.9, e_wall=0.0, plate_law=law,
                 regularization="none")
    raw = integrate_exact(col, [0.5 + 1.0], [0.0], np.array([60.0]), log_events=2000)
    takeoffs = [t for (t, kind, *_) in raw.log if kind == "takeoff"]
    assert len(takeoffs) >= 3
    delta = 0.0 if law == "sin" else -0.5 * math.pi
    for t in takeoffs:
        phase = (omega * t + delta) % (2 * math.pi)
        assert phase == pytest.approx(math.asin(1 / Gamma), abs=1e-12)
        acc = -col.a * omega**2 * math.sin(omega * t + delta)
        assert acc == pytest.approx(-1.0, abs=1e-11)
    assert raw.min_gap > -OVERLAP


def test_column_takes_off_together_at_arcsin_one_over_gamma():
    """e = e' = 0 with the cluster regularization: the column is one perfectly inelastic body."""
    s = scene(N=6, omega=1.0, a=2.0, e=0.0, e_wall=0.0, transient=3, measure=5,
              reference=dict(regularization="cluster"))
    tr = simulate(s)
    assert tr.extra["counts"]["takeoff"] >= 7
    col = Column(N=6, omega=1.0, a=2.0, e=0.0, e_wall=0.0, regularization="cluster")
    raw = integrate_exact(col, 0.5 + np.arange(6), np.zeros(6), np.array([50.0]), log_events=500)
    to = [(t, m) for (t, kind, m, *_) in raw.log if kind == "takeoff"]
    assert len(to) >= 6
    for t, m in to[1:]:
        assert m == 6  # every bead leaves together
        assert (t % (2 * math.pi)) == pytest.approx(math.asin(0.5), abs=1e-12)


@pytest.mark.parametrize("Gamma,regime", [(3.20, "T"), (3.70, "T"), (3.75, "2T")])
def test_completely_inelastic_ball_doubles_its_period_at_sqrt_4_plus_pi2(Gamma, regime):
    """e' = 0: period T up to Gamma = sqrt(4 + pi^2) = 3.7242, period 2T just above."""
    assert (3.70 < math.sqrt(4 + math.pi**2) < 3.75)
    omega = 1.0
    col = Column(N=1, omega=omega, a=Gamma, e=0.9, e_wall=0.0, regularization="none")
    T = 2 * math.pi
    ts = np.arange(1500, 2000) * T + 0.3  # stroboscope after a long transient (multiplier near -1)
    raw = integrate_exact(col, [0.5], [0.0], ts)
    assert classify_regime(raw.z) == regime
    if regime == "2T":
        assert np.ptp(raw.z[-100:]) > 0.1  # a genuine two-cycle, not noise
    assert raw.events / 2000 < 5


# --------------------------------------------------------------------------- the resting column


@pytest.mark.parametrize("reg,tc", [("cluster", 1e-4), ("tc", 1e-3)])
def test_column_below_gamma_one_rides_on_the_plate(reg, tc):
    """Gamma < 1: after the start-up the column rides on the plate: zbar_i = <z_p> + i - 1/2,
    sigma_i = std(z_p(t_k)) = a/sqrt(2) exactly for whole periods of equally spaced samples."""
    s = scene(omega=0.6, a=2.0, e=0.8, e_wall=0.8, transient=20, measure=10, samples_per_period=25,
              reference=dict(regularization=reg, tc=tc, max_events_per_period=2_000_000))
    assert s.Gamma < 1
    tr = simulate(s)
    res = tr.result(s)
    zp, _ = s.plate(tr.t)
    zbar, sigma = np.array(res["zbar"]), np.array(res["sigma"])
    # exact discrete-sampling values (the plate samples themselves) ...
    tol = 1e-9 if reg == "cluster" else 1e-5  # TC never rests: it chatters at ~ g tc^2
    np.testing.assert_allclose(zbar, zp.mean() + np.arange(1, 11) - 0.5, atol=tol)
    np.testing.assert_allclose(sigma, zp.std(), atol=tol)
    # ... which for 25 samples over whole periods are 0 and a/sqrt(2) to rounding
    assert zp.mean() == pytest.approx(0.0, abs=1e-12)
    assert zp.std() == pytest.approx(2.0 / math.sqrt(2), rel=1e-12)
    assert res["regime"] == "T"
    assert res["min_gap"] > -OVERLAP


def test_dense_dissipative_column_within_its_event_budget():
    """e = 0.3, N = 14, Gamma = 2.5: stated budget 1e6 events per period (exceeding it raises)."""
    for reg in ("cluster", "tc"):
        s = scene(N=14, omega=1.0, a=2.5, e=0.3, e_wall=0.3, transient=3, measure=5,
                  reference=dict(regularization=reg, max_events_per_period=1_000_000))
        res = run(s)
        assert res["events_per_period"] < 1_000_000
        assert res["min_gap"] > -OVERLAP
        assert math.isfinite(res["max_energy"])
        assert res["max_energy"] < energy_bound(14, 2.5, 1.0, 0.3)
        assert np.all(np.isfinite(res["zbar"])) and np.all(np.isfinite(res["sigma"]))


def test_unregularized_collapse_hits_the_budget_with_a_clear_error():
    s = scene(N=14, omega=1.0, a=2.5, e=0.3, e_wall=0.3, transient=3, measure=5,
              reference=dict(regularization="none", max_events_per_period=100_000))
    with pytest.raises(SimulationError) as exc:
        run(s)
    msg = str(exc.value)
    assert s.label in msg and "t = " in msg and "budget" in msg


# --------------------------------------------------------------------------- determinism, no overlap


def test_same_seed_gives_bit_identical_output_and_chunking_does_not_matter():
    s = scene(initial="random", seed=5, transient=5, measure=20)
    r1, r2 = run(s), run(s)
    for r in (r1, r2):
        r.pop("wall_seconds"), r.pop("events_per_second")
    assert json.dumps(r1, sort_keys=True) == json.dumps(r2, sort_keys=True)
    t1, t2 = simulate(s), simulate(s, progress=True)  # progress runs in chunks
    assert np.array_equal(t1.z, t2.z) and t1.events == t2.events
    s2 = scene(initial="random", seed=6, transient=5, measure=20)
    assert not np.array_equal(simulate(s2).z, t1.z)


@pytest.mark.parametrize("reg", ["tc", "cluster", "none"])
@pytest.mark.parametrize("omega,a,e", [(0.9, 2.0, 0.95), (1.15, 2.0, 0.95), (1.05, 2.5, 0.8),
                                       (2.0, 2.5, 0.9)])
def test_no_overlap_ever_checked_after_every_event(reg, omega, a, e):
    N = 10
    col = Column(N=N, omega=omega, a=a, e=e, e_wall=e, regularization=reg,
                 max_events_per_period=200_000)
    T = 2 * math.pi / omega
    ts = np.linspace(0, 20 * T, 400)
    try:
        raw = integrate_exact(col, 0.5 + np.arange(N) * 1.2, np.zeros(N), ts, check_every_event=True)
    except SimulationError as exc:  # only the unregularized solver may give up, and only so
        assert reg == "none" and "budget" in str(exc)
        return
    assert raw.min_gap > -OVERLAP
    assert raw.counts["collisions"] > 100


# --------------------------------------------------------------------------- interface


@pytest.mark.parametrize("reg,setting", [("tc", "tc"), ("cluster", "v_stick")])
def test_result_has_the_contract_fields_and_the_solver_extras(reg, setting):
    s = scene().replace(reference={"regularization": reg})
    res = run(s)
    for key in ("beta", "beta_err", "lambda", "zbar", "sigma", "regime", "events", "wall_seconds",
                "events_per_second", "scene", "min_gap", "max_energy", "energy_final",
                "events_per_period", "regularization", setting):
        assert key in res, key
    assert res["regularization"] == reg and res[setting] == getattr(s.reference, setting)
    assert res["method"] == "exact" and res["solver"] == "reference"
    assert len(res["zbar"]) == s.N
    assert res["scene"] == s.to_dict()
    json.dumps(res)
    tr = simulate(s)
    assert isinstance(tr, Trajectory)
    assert tr.z.shape == (round(s.measure * s.samples_per_period), s.N)
    np.testing.assert_allclose(tr.t, s.transient * s.period + np.arange(tr.z.shape[0]) * s.period
                               / s.samples_per_period)
    assert np.all(np.diff(tr.z, axis=1) >= 1 - 1e-9)  # bead 1 lowest, no overlap


def test_cluster_result_names_v_stick_and_stepped_names_dt():
    assert run(scene(reference=dict(regularization="cluster", v_stick=1e-3)))["v_stick"] == 1e-3
    res = run(scene(reference=dict(method="stepped", dt=2e-3)))
    assert res["method"] == "stepped" and res["dt"] == 2e-3 and res["steps"] > 0


@pytest.mark.parametrize("effect", ["friction", "drag", "cohesion"])
def test_refuses_effects_it_cannot_simulate_before_starting(effect):
    effects = ["gravity", "plate", "normal", effect] + (["rotation"] if effect == "friction" else [])
    s = scene(effects=effects)
    with pytest.raises(UnsupportedEffect) as exc:
        simulate(s)
    assert effect in str(exc.value) and "reference" in str(exc.value)


def test_refuses_the_quasi2d_geometry():
    s = Scene.from_dict(dict(geometry="quasi2d", N=50))
    with pytest.raises(SceneError) as exc:
        simulate(s)
    assert exc.value.field == "geometry"


def test_the_state_arrays_are_named_in_the_order_the_kernels_take_them():
    """The engine passes an ExactState unpacked (``*st``): its fields must be the kernels'
    parameters, in order, or arrays would silently change roles."""
    import inspect

    from analysis.reference import _kernels as kern

    for f in (kern.run_exact, kern.init_exact):
        names = list(inspect.signature(f.py_func).parameters)
        start = names.index("t_ref")
        assert tuple(names[start:start + len(kern.ExactState._fields)]) == kern.ExactState._fields


def test_without_gravity_a_bead_flies_at_constant_speed():
    s = scene(effects=["plate", "normal"], a=0.5, transient=0, measure=3)
    res = run(s)
    assert res["min_gap"] > -OVERLAP and s.g == 0.0


# --------------------------------------------------------------------------- the stepped scheme


def test_stepped_scheme_converges_to_the_exact_trajectory():
    """Single bead bouncing on a sin plate (not chaotic over this horizon): err ~ dt^p, p ~ 2
    (the plate contact time is a linear interpolation of the gap over the step)."""
    from analysis.reference.convergence import trajectory_convergence

    col = Column(N=1, omega=1.0, a=1.0, e=0.9, e_wall=0.8, regularization="none")
    out = trajectory_convergence(col, [2.5], [0.0], np.linspace(0, 12, 200), [1e-2, 1e-3, 1e-4])
    err = out["max_error"]
    assert err[0] > err[1] > err[2]
    assert out["order"] > 1.5
    assert err[2] < 1e-7


def test_stepped_scheme_with_too_large_a_step_stops_with_a_clear_error():
    s = scene(omega=2.0, a=2.5, e=0.9, e_wall=0.9, reference=dict(method="stepped", dt=0.1))
    with pytest.raises(SimulationError) as exc:
        run(s)
    assert "dt = 0.1" in str(exc.value) and s.label in str(exc.value)


def test_the_stepped_kernel_has_the_exact_kernels_plate_law_to_the_bit():
    """The stepped scheme's module calls nothing jitted from _kernels.py (numba's cache would not
    see an edit there): its copy of the plate's law gives the same bits as plate_state, for both
    plate laws, over many periods and at extreme amplitudes and frequencies."""
    from analysis.reference import _kernels as kern
    from analysis.reference import _stepped
    from analysis.reference.engine import make_params

    rng = np.random.default_rng(37)
    for law in ("sin", "one_minus_cos"):
        for omega, a in [(1.0, 2.0), (0.3, 0.01), (7.5, 40.0), (1e-3, 1e3), (math.pi, 1e-9)]:
            params = make_params(1.0, omega, a, law, 0.9, 0.8)
            ts = np.concatenate([[0.0, -0.0, 1e-300, 2 * math.pi / omega], rng.uniform(-1e3, 1e6, 400),
                                 rng.uniform(0, 20, 400)])
            for t in ts:
                mine = np.array(_stepped._plate(t, params))
                theirs = np.array(kern.plate_state(t, params))
                assert mine.view(np.int64).tolist() == theirs.view(np.int64).tolist(), (law, omega, a, t)


def test_the_stepped_kernel_refuses_to_import_with_another_parameter_layout(monkeypatch):
    """Its copy of the parameter layout is compared with _kernels' at import: a layout changed in one
    file only stops the import, naming the file to edit (so no stale compiled copy can run)."""
    import importlib.util

    from analysis.reference import _kernels as kern
    from analysis.reference import _stepped

    monkeypatch.setattr(kern, "EVERY", kern.EVERY + 1)
    spec = importlib.util.spec_from_file_location("analysis.reference._stepped_copy", _stepped.__file__)
    with pytest.raises(ImportError, match="_stepped.py: its copy of the parameter layout"):
        spec.loader.exec_module(importlib.util.module_from_spec(spec))
    monkeypatch.undo()
    spec.loader.exec_module(importlib.util.module_from_spec(spec))  # the real layout imports


def test_stepped_convergence_table_has_every_dt():
    from analysis.reference.convergence import stepped_convergence

    s = scene(initial="random", seed=3, transient=5, measure=20)
    rows = stepped_convergence(s, [1e-2, 1e-3])
    assert [r["dt"] for r in rows] == [None, 1e-2, 1e-3]
    assert rows[0]["beta_diff"] == 0.0
    assert all(r["beta"] is not None and math.isfinite(r["beta"]) for r in rows)
    assert rows[2]["min_gap"] > rows[1]["min_gap"]  # smaller steps, smaller overlaps
