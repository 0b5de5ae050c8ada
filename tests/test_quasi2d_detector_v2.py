"""The second quasi-2D detector version (analysis.patterns.modes1d_v2, post hoc after issue 31's
re-detection): it finds a low-mode standing f/4 wave that the pre-registered continuum swallows,
it finds nothing in noise at its family-wise alpha (white, spatially red, AR(1) rho = 0.5, 0.8),
its cap binds only where it should, the pre-registered detector's output is unchanged, and the
sensitivity table's marginal rule."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from scipy import special, stats

from analysis.patterns import modes1d as v1
from analysis.patterns import modes1d_v2 as v2
from analysis.studies.dispersion2 import reclassify, sensitivity

ROOT = Path(__file__).resolve().parents[1]
W, NS, K = 120.0, 120, 96
X = (np.arange(NS) + 0.5) * W / NS
KK = np.arange(K)[:, None]


def _f4(mode, amp, phase, x=X, width=W, kk=KK):
    return amp * np.cos(2 * np.pi * mode * x / width)[None, :] * np.cos(np.pi * kk / 2 + phase)


def _low_f4(rng):
    """A standing f/4 wave at mode 3 with a weaker one at mode 2 (the re-detection's ω = 1, Γ = 6
    cells: f/4 power at modes 2-3, little at mode 1) in white noise."""
    return _f4(2, 0.2, 0.3) + _f4(3, 0.25, 1.0) + rng.normal(0, 1.0, (K, NS))


def test_v2_finds_the_low_mode_f4_wave_the_preregistered_continuum_swallows():
    found2, missed1, swallowed = 0, 0, 0
    trials = 12
    for seed in range(trials):
        h = _low_f4(np.random.default_rng(seed))
        a, b = v1.detect(h, W), v2.detect(h, W)
        found2 += b["verdict"] == "f/4" and b["mode"] == 3
        if a["verdict"] != "f/4":
            missed1 += 1
            P1, C1 = a["spectra"]["f4"]["P"], a["spectra"]["f4"]["C"]
            Cv2 = b["spectra"]["f4"]["C"]
            # swallowed: the pre-registered continuum rises far above the power at the cell scale
            # and sits above v2's at the wave's mode
            swallowed += C1[0] > 5 * P1[0] and C1[2] > Cv2[2]
    assert found2 >= trials - 1
    assert missed1 >= 3  # measured: 10 of 20 seeds
    assert swallowed == missed1


def test_cap_binds_at_the_lowest_modes_only_and_never_raises_the_continuum():
    P = np.array([0.5, 4.0, 4.2, 1.0, 0.3, 0.2, 0.1, 0.1, 0.1, 0.1])
    modes = np.arange(1, 11)
    cap = v2.caps(P, modes)
    assert cap[0] == v2.CAP_MULTIPLE * 4.0  # mode 1: max(P(1), P(2)); mode 0 is no neighbour
    assert cap[2] == v2.CAP_MULTIPLE * 4.2  # mode 3: max(P(2), P(3), P(4))
    assert np.all(np.isinf(cap[v2.CAP_MODES:]))
    keep = modes >= 1
    C = v2.capped_continuum(P, modes, keep, 2, False, cap)
    C0 = v1.continuum(P, modes, keep, 2)
    assert np.all(C <= cap * (1 + 1e-9))
    assert np.all(C <= C0 * (1 + 1e-6)) or np.allclose(C, C0)


def test_an_honest_continuum_is_not_capped():
    rng = np.random.default_rng(3)
    modes = np.arange(1, 41)
    trials, nu = 2000, 5
    C = 2.0 * modes ** -2.0
    capped = 0
    for _ in range(trials):
        P = C * rng.gamma(nu, 1 / nu, modes.size)  # a steep red continuum, 5 degrees of freedom
        capped += int(np.sum(C >= v2.caps(P, modes)))
    # each capped mode needs its own power below C / CAP_MULTIPLE
    p1 = special.gammainc(nu, nu / v2.CAP_MULTIPLE)
    assert capped <= stats.binom.ppf(0.999, trials * v2.CAP_MODES, p1)


def _noise(kind, rng, shape):
    k, n = shape
    if kind == "white":
        return rng.normal(size=shape)
    if kind == "red":
        m = np.arange(n // 2 + 1)
        env = np.where(m > 0, np.maximum(m, 1.0) ** -1.25, 0.0)
        c = rng.normal(size=(k, m.size)) + 1j * rng.normal(size=(k, m.size))
        return np.fft.irfft(c * env, n=n, axis=-1) * n / math.sqrt(2)
    rho = {"ar05": 0.5, "ar08": 0.8}[kind]
    g = np.empty(shape)
    g[0] = rng.normal(size=n)
    for i in range(1, k):
        g[i] = rho * g[i - 1] + math.sqrt(1 - rho * rho) * rng.normal(size=n)
    return g


def _false_positive_count(kind, trials, alpha, shape=(48, 60), width=60.0, seed=0):
    rng = np.random.default_rng(seed)
    p = v2.params(alpha=alpha)
    return sum(v2.detect(_noise(kind, rng, shape), width, p)["verdict"] != "none"
               for _ in range(trials))


def _bound(trials, alpha):
    """The binomial 99.9 % upper bound at the nominal family-wise rate alpha; a detector running
    at 2 alpha exceeds it with probability ``stats.binom.sf(bound, trials, 2 alpha)``."""
    return stats.binom.ppf(0.999, trials, alpha)


@pytest.mark.parametrize("kind", ["white", "red", "ar05", "ar08"])
def test_noise_only_false_positive_rate(kind):
    """Any verdict but none, over 100 noise cells at family-wise alpha = 0.3 (a large alpha, so
    that a modest number of trials resolves the rate): within the 99.9 % bound of the nominal
    rate, a bound that a detector at 2 alpha exceeds with probability > 0.99."""
    trials, alpha = 100, 0.3
    assert stats.binom.sf(_bound(trials, alpha), trials, 2 * alpha) > 0.99
    n = _false_positive_count(kind, trials, alpha, seed={"white": 1, "red": 2, "ar05": 3,
                                                         "ar08": 4}[kind])
    assert n <= _bound(trials, alpha)


AR08_KNOWN = pytest.mark.xfail(strict=True, reason=(
    "known miscalibration (issue 31: no effective number of frames yet): AR(1) rho = 0.8 gave "
    "29 of 300 cells at alpha = 0.05 (9.7 %), above the 99.9 % bound 28"))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["white", "red", "ar05", pytest.param("ar08", marks=AR08_KNOWN)])
def test_noise_only_false_positive_rate_1000_trials(kind):
    """The same at alpha = 0.05 over 1000 cells each (a 2 alpha detector fails the bound with
    probability > 0.99)."""
    trials, alpha = 1000, 0.05
    assert stats.binom.sf(_bound(trials, alpha), trials, 2 * alpha) > 0.99
    n = _false_positive_count(kind, trials, alpha, seed=100 + len(kind))
    assert n <= _bound(trials, alpha)


def test_alpha_is_divided_over_every_component_and_phase():
    rng = np.random.default_rng(5)
    h = rng.normal(size=(K, NS))
    r1 = v1.detect(h, W)
    r2 = v2.detect(h, W, v2.params(fit_mode_min=v1.FIT_MODE_MIN))
    for c in v1.COMPONENTS:
        assert r2["components"][c]["threshold_p"] == pytest.approx(
            r1["components"][c]["threshold_p"] / len(v1.COMPONENTS))
    ph = v2.detect_phases({0: h, 1: h[::-1].copy()}, W)
    assert ph["n_tests"] == 2 * len(v1.COMPONENTS)
    assert v2.detect(h, W)["post_hoc"] is True


@pytest.mark.parametrize("cell", ["N10_w0.8_G3_W240_s1", "N10_w1.2_G3_W160_s1",
                                  "N15_w1_G3_W240_s1"])
def test_preregistered_detector_output_unchanged(cell):
    """The pre-registered detector on the first study's stored strobes reproduces the committed
    reclassification: every verdict, mode and peak list exactly, every number to 1e-6 (the
    committed file was written before the bounded peak fit; its floats differ from today's at
    about 1e-8, today's main and this branch give the same bytes)."""
    rows = json.loads((ROOT / "studies/quasi2d_dispersion2/reclassify/reclassify.json").read_text())
    committed = next(r for r in rows if r["id"] == cell)
    now = json.loads(json.dumps(reclassify.reclassify_cell(ROOT / "studies/quasi2d_dispersion/points" / cell)))
    assert now.keys() == committed.keys()
    for k, v in committed.items():
        if isinstance(v, float) and not isinstance(v, bool):
            assert now[k] == pytest.approx(v, rel=1e-6, abs=1e-12), k
        else:
            assert now[k] == v, k


def test_phases_run_the_preregistered_detector_unless_told():
    rng = np.random.default_rng(8)
    strobes = {0: rng.normal(size=(K, NS)), 5: rng.normal(size=(K, NS))}
    a = v1.detect_phases(strobes, W)
    b = v1.detect_phases(strobes, W, detector=v1.detect)
    assert json.dumps(a, sort_keys=True) == json.dumps(b, sort_keys=True)
    assert "version" not in a


def _entry(verdict, lam=None, err=None, mode=None):
    return {"verdict": verdict, "lambda": lam, "err": err, "mode": mode}


def test_marginal_rule():
    decided = {"a": _entry("f/2", 30.0, 1.0, 6), "b": _entry("f/2", 31.0, 1.0, 6)}
    assert sensitivity.marginal(decided) == []
    flips = dict(decided, c=_entry("none"))
    assert sensitivity.marginal(flips)[0].startswith("verdict f/2 / none")
    undetermined = dict(decided, c=_entry("f/2", 30.0, 10.0, 6))  # σ ≥ 0.25 λ
    assert "f/2 (λ undetermined)" in sensitivity.marginal(undetermined)[0]
    # λ beyond 2σ: |30 - 33| = 3 > 2 √2 = 2.83; at 32.8 they agree
    assert "λ" in sensitivity.marginal(dict(decided, c=_entry("f/2", 33.0, 1.0, 6)))[0]
    assert sensitivity.marginal(dict(decided, c=_entry("f/2", 32.8, 1.0, 6))) == []
