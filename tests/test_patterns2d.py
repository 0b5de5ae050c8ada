"""The 3D layer's detector (analysis.patterns.shells2d) and surface (analysis.patterns.surface2d)
on synthetic fields with known answers: stripes, squares and hexagons at f/2 and f/4 at random
orientations on the box's lattice, alternating hexagons against 'triangles', defects,
saltation, travelling and broad patterns; noise white, spatially red and correlated in time
(false-positive rates against the family-wise alpha), the coverage of lambda's error; the
surface with a saltating bead and on a sinusoidal bed; bad input."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy import stats

from analysis import inference
from analysis.patterns import shells2d as D
from analysis.patterns import surface2d as S

sys.path.insert(0, str(Path(__file__).resolve().parent))
from patterns2d_fixture import (K, L, N, X, Y, broad_ring, noise, pattern, saltate,  # noqa: E402
                                time_factor, vectors)

EXPECT = {"stripes": "stripes", "squares": "squares", "hexagons": "hexagons"}


def _h(ms, period, rng, amp=1.0, sd=0.7, n_periods=K, triad_phase=0.0):
    a = pattern(ms, rng, triad_phase)
    return 5.0 + amp * a[None] * time_factor(period, n_periods) + rng.normal(0, sd, (n_periods, N, N))


@pytest.mark.parametrize("period", ["f/2", "f/4"])
@pytest.mark.parametrize("kind", ["stripes", "squares", "hexagons"])
@pytest.mark.parametrize("seed", [1, 2])
def test_patterns_at_random_orientations(kind, period, seed):
    rng = np.random.default_rng(seed + 10 * len(kind) + (period == "f/4"))
    n = rng.uniform(4.0, 7.0)
    ms = vectors(kind, n, rng)
    r = D.detect(_h(ms, period, rng), 1, L, L)
    want = EXPECT[kind]
    if kind == "hexagons" and period == "f/2":
        want = "alternating hexagons"
    assert (r["pattern"], r["period"]) == (want, period)
    assert r["ripple"] and r["component"] == {"f/2": "f2", "f/4": "f4"}[period]
    other = {"f2": "f4", "f4": "f2"}[r["component"]]
    assert not r["components"][other]["significant"]  # A2 and A4 are orthogonal
    mods = [math.hypot(*m) for m in ms]
    assert r["shell"] in {int(round(x)) for x in mods}
    assert min(abs(r["lambda"] - L / x) for x in mods) <= 2 * r["lambda_err"]
    k = r["components"][r["component"]]["k_peak"]
    assert any(np.allclose(np.abs(k), np.abs(m) / L) for m in ms)  # a vector of the pattern


@pytest.mark.parametrize("triad_phase,want,sign", [(0.0, "alternating hexagons", 1),
                                                   (np.pi, "alternating hexagons", -1),
                                                   (np.pi / 2, "hexagons", 0)])
def test_alternating_hexagons_from_the_third_order_correlation(triad_phase, want, sign):
    """Peaks (phase 0) or holes (pi) alternate with their complement every period at f/2; the
    'triangles' phase pi/2 looks the same each period: hexagons, not alternating."""
    rng = np.random.default_rng(4)
    ms = vectors("hexagons", 5.0, rng)
    r = D.detect(_h(ms, "f/2", rng, triad_phase=triad_phase), 1, L, L)
    assert r["pattern"] == want and r["period"] == "f/2"
    if sign:
        assert np.sign(r["skewness"]) == sign and abs(r["skewness"]) >= D.SKEW_MIN
    else:
        assert abs(r["skewness"]) < D.SKEW_MIN


def test_the_angular_harmonics_of_ideal_patterns():
    th = np.array([0.3, 0.3 + np.pi])
    w = np.ones(2)
    assert D.harmonics(w, th)["Q2"] == pytest.approx(1.0)
    sq = np.concatenate([th, th + np.pi / 2])
    q = D.harmonics(np.ones(4), sq)
    assert q["Q2"] == pytest.approx(0.0, abs=1e-12) and q["Q4"] == pytest.approx(1.0)
    hx = np.concatenate([th, th + 2 * np.pi / 3, th + 4 * np.pi / 3])
    q = D.harmonics(np.ones(6), hx)
    assert q["Q2"] < 1e-12 and q["Q4"] < 1e-12 and q["Q6"] == pytest.approx(1.0)
    # squares whose two directions differ 4x in power sit on the stripes boundary
    assert D.harmonics(np.array([4, 4, 1, 1.0]), sq)["Q2"] == pytest.approx(D.Q_MIN)
    assert D.classify({"Q2": 0.0, "Q4": 0.0, "Q6": 0.0}, "f/2", 0.0) == "disordered"


def test_stripes_with_a_dislocation_pair():
    """Two dislocations of opposite sign (a defect pair, periodic far from it): stripes, and
    lambda within its error of the stripes' own."""
    rng = np.random.default_rng(8)
    th = np.arctan2(Y - 0.4 * L, X - 0.35 * L) - np.arctan2(Y - 0.6 * L, X - 0.65 * L)
    a = np.cos(2 * np.pi * 5 * X / L + th)
    h = 5.0 + a[None] * time_factor("f/2") + rng.normal(0, 0.7, (K, N, N))
    r = D.detect(h, 1, L, L)
    assert (r["pattern"], r["period"]) == ("stripes", "f/2") and r["shell"] == 5
    assert abs(r["lambda"] - L / 5) <= 2 * r["lambda_err"]


def test_saltation_neither_hides_a_pattern_nor_makes_one():
    rng = np.random.default_rng(5)
    ms = vectors("squares", 5.0, rng)
    r = D.detect(saltate(_h(ms, "f/2", rng), rng), 1, L, L)
    assert (r["pattern"], r["period"]) == ("squares", "f/2")
    r = D.detect(saltate(5.0 + rng.normal(0, 0.7, (K, N, N)), rng), 1, L, L)
    assert r["pattern"] == "flat" and not r["ripple"]


def test_travelling_stripes_have_no_period():
    rng = np.random.default_rng(6)
    k = np.arange(K)[:, None, None]
    h = np.cos(2 * np.pi * 5 * X / L - 2 * np.pi * 0.13 * k) + rng.normal(0, 0.7, (K, N, N))
    r = D.detect(h, 1, L, L)
    assert r["period"] is None and r["pattern"] == "disordered" and r["lambda"] is None
    assert r["components"]["S"]["shell"] == 5


def test_broad_ring_is_disordered_with_its_wavelength():
    rng = np.random.default_rng(7)
    h = broad_ring(rng, 6.3, 1.2, M=6, window=8)
    r = D.detect(h, 1, L, L)
    assert (r["pattern"], r["period"]) == ("disordered", "f/2")
    assert abs(r["lambda"] - L / 6.3) <= 3 * r["lambda_err"]


def test_phases_divide_alpha_and_pick_the_pattern():
    """spp = 4 samples per period; the pattern is visible at two of them."""
    rng = np.random.default_rng(9)
    ms = vectors("stripes", 5.0, rng)
    a = pattern(ms, rng)[None] * time_factor("f/2")
    h = np.empty((4 * K, N, N))
    for ph in range(4):
        h[ph::4] = (ph in (1, 2)) * a + rng.normal(0, 0.7, (K, N, N))
    r = D.detect(h, 4, L, L)
    assert r["phase"] in (1, 2) and r["n_tests"] == 16 and r["pattern"] == "stripes"
    assert r["phases"]["0"]["pattern"] == "flat" and r["phases"]["3"]["pattern"] == "flat"
    assert r["components"]["f2"]["threshold_p"] == pytest.approx(
        D.ALPHA / (16 * (r["n_hi"] - D.SHELL_MIN + 1)))


def test_effective_windows_from_the_time_autocorrelation():
    """AR(1) frames with rho: the frames' power counts ~ (1 - rho^2) / (1 + rho^2) per frame."""
    rng = np.random.default_rng(10)
    lat = D.lattice(N, N, L, L, D.LAMBDA_MIN)
    shells = np.arange(1, lat.n_hi + 1)
    for rho in (0.0, 0.5, 0.8):
        g = noise({0.0: "white", 0.5: "ar05", 0.8: "ar08"}[rho], rng, n_periods=128)
        m = D.effective_windows(D.coefficients(g), lat, shells)
        want = 128 * (1 - rho ** 2) / (1 + rho ** 2)
        assert m == pytest.approx(want, rel=0.15)
    steady = np.broadcast_to(pattern(vectors("stripes", 5, rng), rng), (128, N, N))
    g = steady + rng.normal(0, 0.5, (128, N, N))  # a steady pattern is no correlation
    assert D.effective_windows(D.coefficients(g), lat, shells) > 100


def test_record_is_json():
    import json
    rng = np.random.default_rng(11)
    r = D.detect(_h(vectors("squares", 5.0, rng), "f/2", rng), 1, L, L)
    back = json.loads(json.dumps(r))
    assert back["pattern"] == "squares" and back["shell_lambdas"][4] == pytest.approx(L / 5)


# --------------------------------------------------------------------------- noise


def _any_and_ripple(kind, trials, seed):
    rng = np.random.default_rng(seed)
    verdicts = [D.detect(noise(kind, rng), 1, L, L) for _ in range(trials)]
    anyp = sum(r["pattern"] != "flat" for r in verdicts)
    rip = sum(r["ripple"] for r in verdicts)
    by = {}
    for r in verdicts:
        by[(r["pattern"], r["period"])] = by.get((r["pattern"], r["period"]), 0) + 1
    return anyp, rip, by


@pytest.mark.parametrize("kind", ["white", "red", "ar05", "ar08"])
def test_false_positive_rate_of_noise_quick(kind):
    """Few trials: no more false patterns than the binomial 99.9 % bound of alpha."""
    trials = 30
    anyp, rip, _ = _any_and_ripple(kind, trials, {"white": 1, "red": 2, "ar05": 3, "ar08": 4}[kind])
    assert anyp <= stats.binom.ppf(0.999, trials, D.ALPHA)


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["white", "red", "ar05", "ar08"])
def test_false_positive_rate_of_noise(kind):
    """2000 trials per noise: any verdict other than flat (any class, any period) in at most
    1.5 alpha of them, a ripple (f/2 or f/4) in at most 1.5 alpha / 2 (two of the four
    components): a detector miscalibrated by 2x exceeds these bounds (its expected counts
    are 2 alpha and alpha: 40 and 20 against bounds of 30 and 15)."""
    trials = 2000
    anyp, rip, by = _any_and_ripple(kind, trials, {"white": 21, "red": 22, "ar05": 23,
                                                   "ar08": 24}[kind])
    print(kind, anyp, rip, by)
    assert anyp <= 1.5 * D.ALPHA * trials
    assert rip <= 1.5 * D.ALPHA / 2 * trials


# --------------------------------------------------------------------------- lambda's error


def _coverage(trials, seed):
    rng = np.random.default_rng(seed)
    hits1 = hits2 = missed = 0
    dev = []
    for _ in range(trials):
        n0 = rng.uniform(4.5, 10.0)  # lambda = 10-22 d in Bizon's box
        r = D.detect(broad_ring(rng, n0, 1.2, M=4, window=8, n=50), 1, 100.0, 100.0)
        c = r["components"]["f2"]
        if not c["significant"]:
            missed += 1
            continue
        d = c["n_hat"] - n0
        dev.append(d)
        hits1 += abs(d) <= c["n_err"]
        dof = math.inf if c["dof"] is None else c["dof"]
        hits2 += abs(d) <= inference.k_sigma(2.0, dof) * c["n_err"]  # 2 sigma at its dof
    print(f"coverage: {hits1} within 1 sigma, {hits2} within 2, of {len(dev)} found "
          f"({missed} of {trials} not significant); mean deviation {np.mean(dev):+.3f}")
    assert missed <= 0.05 * trials  # a strong broad ring is found (4 windows only)
    return hits1, hits2, np.array(dev)


@pytest.mark.parametrize("trials", [pytest.param(12, marks=pytest.mark.slow), pytest.param(400, marks=pytest.mark.slow)])
def test_lambda_error_covers_the_truth_at_its_nominal_rate(trials):
    """Broad peaks (domains that change every window) at non-integer shells in a 100 d box on
    a 50 x 50 grid: |n^ - n0| <= sigma_n in 68 % of them (binomial 99.9 % band), within
    2 sigma at the record's dof (analysis.inference.k_sigma: a published error of M_eff - 1
    dof) in 95 %, without bias.  (With 4 windows the error has ~3 dof: 2 plain sigma covered
    357 of 394, 90.6 %, as a Student-t of 3 dof predicts, 90.2 %.)"""
    hits1, hits2, dev = _coverage(trials, 300 + trials)
    n = len(dev)
    lo1, hi1 = stats.binom.ppf([0.0005, 0.9995], n, 0.6827)
    assert lo1 <= hits1 <= hi1
    assert hits2 >= stats.binom.ppf(0.0005, n, 0.9545)
    assert abs(np.mean(dev)) < 3 * np.std(dev) / math.sqrt(trials) + 0.05


def test_sharp_peak_carries_the_bin_of_the_box():
    rng = np.random.default_rng(12)
    r = D.detect(_h([np.array([3, 4])], "f/2", rng, amp=2.0, sd=0.3), 1, L, L)
    c = r["components"]["f2"]
    assert c["narrow"] and c["n_hat"] == pytest.approx(5.0) and c["n_err"] == D.QUANT_ERR
    assert r["lambda_err"] == pytest.approx(L * D.QUANT_ERR / 25)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("change,name", [
    (dict(window=6), "window"), (dict(window=0), "window"), (dict(window=32), "window"),
    (dict(alpha=0.0), "alpha"), (dict(alpha=1.0), "alpha"), (dict(lambda_min=20.0), "shell_min"),
    (dict(lambda_min=-1.0), "lambda_min"), (dict(shell_min=30), "shell_min"),
    (dict(fit_shell_min=2), "fit_shell_min"), (dict(degree=7), "degree"),
])
def test_bad_parameters_are_refused_by_name(change, name):
    h = np.zeros((K, N, N))
    with pytest.raises(D.DetectorError, match=f"shells2d: {name} ="):
        D.detect(h, 1, L, L, D.with_params(**change))


def test_bad_input_is_refused_by_name():
    h = np.zeros((K, N, N))
    with pytest.raises(D.DetectorError, match="shells2d: h ="):
        D.detect(h[0], 1, L, L)
    h[3, 4, 5] = np.nan
    with pytest.raises(D.DetectorError, match="non-finite"):
        D.detect(h, 1, L, L)
    with pytest.raises(D.DetectorError, match="spp"):
        D.detect(np.zeros((K, N, N)), 0, L, L)
    with pytest.raises(D.DetectorError, match="phases"):
        D.detect(np.zeros((2 * K, N, N)), 2, L, L, phases=[2])


# --------------------------------------------------------------------------- the surface


def _lattice_bed(rng, top, box=L, a=0.97, jitter=0.15, depth=9.0):
    """A jittered simple-cubic packing (number density 1.1 d^-3) below the height top(x, y)."""
    g = np.arange(0, box, a)
    X3, Y3, Z3 = np.meshgrid(g, g, np.arange(0.5, depth, a), indexing="ij")
    x, y, z = (v.ravel() + rng.normal(0, jitter, v.size) for v in (X3, Y3, Z3))
    keep = z < top(x, y)
    return np.mod(x[keep], box), np.mod(y[keep], box), z[keep]


def test_surface_of_a_flat_bed_ignores_a_saltating_bead():
    rng = np.random.default_rng(13)
    x, y, z = _lattice_bed(rng, lambda x, y: 5.4 + 0 * x)
    h = S.height_field(x, y, z, L, L)
    assert h.shape == S.grid_shape(L, L) == (32, 32)
    assert abs(h.mean() - 5.4) < 0.1 and h.std() < 0.3  # the half-density crossing
    h2 = S.height_field(np.append(x, 20.5), np.append(y, 30.5), np.append(z, 18.0), L, L)
    assert np.max(np.abs(h2 - h)) < 1e-9  # a bead in flight moves no column
    top = np.zeros_like(h)  # the topmost bead of each column does move
    ix, iy = (x // 2).astype(int), (y // 2).astype(int)
    np.maximum.at(top, (iy, ix), z)
    assert top[15, 10] < 7.0


def test_surface_follows_a_sinusoidal_bed():
    rng = np.random.default_rng(14)
    lam, amp = 16.0, 1.5
    x, y, z = _lattice_bed(rng, lambda x, y: 5.4 + amp * np.cos(2 * np.pi * (x + y) / lam))
    h = S.height_field(x, y, z, L, L)
    ny, nx = h.shape
    xc = (np.arange(nx) + 0.5) * L / nx
    XX, YY = np.meshgrid(xc, xc)
    g = h - h.mean()
    c = 2 * np.mean(g * np.cos(2 * np.pi * (XX + YY) / lam))
    s = 2 * np.mean(g * np.sin(2 * np.pi * (XX + YY) / lam))
    kappa = 2 * np.pi * math.sqrt(2) / lam  # damped by the smoothing and the 2 d columns
    want = amp * math.exp(-0.5 * (kappa * S.SIGMA_XY) ** 2)
    assert abs(c - want) < 0.1 * want and abs(s) < 0.1 * want
    assert np.std(g - c * np.cos(2 * np.pi * (XX + YY) / lam)) < 0.35


def test_surface_bad_input():
    with pytest.raises(S.SurfaceError, match="different lengths"):
        S.height_field(np.zeros(3), np.zeros(2), np.zeros(3), L, L)
    with pytest.raises(S.SurfaceError, match="Lx"):
        S.grid_shape(-1.0, 5.0)
    with pytest.raises(S.SurfaceError, match="non-finite"):
        S.height_field(np.array([1.0, np.nan]), np.zeros(2), np.zeros(2), L, L)
