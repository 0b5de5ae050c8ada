"""The second dispersion study's detector (analysis.quasi2d.detector) on synthetic surfaces with
known answers: f/2 and f/4 standing waves, the same with saltating beads, an undulation that
follows the cell, a travelling wave, noise (false-positive rate against the nominal level), the
peak estimator's coverage, the half-density surface, bad parameters and bad files."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

from analysis.quasi2d import detector as D

W, NS, K = 120.0, 120, 96
X = (np.arange(NS) + 0.5) * W / NS
KK = np.arange(K)[:, None]


def _wave(mode, kind, amp=1.0, phase=0.3):
    q = 2 * np.pi * mode * X / W
    t = {"f/2": (-1.0) ** KK, "f/4": np.cos(np.pi * KK / 2 + phase), "f": np.ones_like(KK)}[kind]
    return amp * np.cos(q)[None, :] * t


def _saltate(h, rng, frac=0.02):
    """Saltating beads: a few slices per frame 5-30 d above the layer (the topmost bead there)."""
    h = h.copy()
    m = rng.random(h.shape) < frac
    h[m] += rng.uniform(5.0, 30.0, m.sum())
    return h


def _red_noise(rng, shape, slope=2.0, amp=1.0):
    """Relief frames with a continuum ~ n^-slope (rising toward the cell scale)."""
    n = shape[-1]
    modes = np.arange(n // 2 + 1)
    env = np.where(modes > 0, np.maximum(modes, 1.0) ** (-slope / 2), 0.0)
    c = (rng.normal(size=shape[:-1] + (modes.size,)) + 1j * rng.normal(size=shape[:-1] + (modes.size,)))
    return amp * np.fft.irfft(c * env, n=n, axis=-1) * n / math.sqrt(2)


@pytest.mark.parametrize("kind,comp", [("f/2", "f2"), ("f/4", "f4")])
@pytest.mark.parametrize("mode", [5, 8, 13])
@pytest.mark.parametrize("saltating", [False, True])
def test_standing_waves(kind, comp, mode, saltating):
    rng = np.random.default_rng(mode + 100 * saltating)
    h = 10.0 + _wave(mode, kind) + rng.normal(0, 0.7, (K, NS))
    if saltating:
        h = _saltate(h, rng)
    r = D.detect(h, W)
    assert r["verdict"] == kind and r["ripple"] and r["component"] == comp
    assert r["mode"] == mode
    assert abs(r["lambda"] - W / mode) <= 2 * r["lambda_err"]
    other = {"f2": "f4", "f4": "f2"}[comp]
    assert not r["components"][other]["significant"]  # A2 and A4 are orthogonal
    if saltating:
        assert r["broadband"]["outlier_fraction"] > 0.005  # saltation reported, not a ripple


def test_local_peak_on_a_continuum_rising_to_the_cell_scale():
    """The first study's failure: S(q) largest at mode 1 (red continuum), a weaker local f/2
    peak at mode 6.  The maximum-of-S rule picks mode 1; the detector finds mode 6."""
    rng = np.random.default_rng(7)
    h = _red_noise(rng, (K, NS), slope=3.0, amp=1.2) + _wave(6, "f/2", amp=0.6)
    S = D.window_power(D.relief(h)).mean(axis=0)
    assert int(np.argmax(S[1:40])) + 1 == 1  # the old rule's peak
    r = D.detect(h, W)
    assert r["verdict"] == "f/2" and r["mode"] == 6
    assert r["broadband"]["cell_scale_fraction"] > 0.3


@pytest.mark.parametrize("width_factor", [1, 2])
def test_undulation_following_the_cell_is_not_a_ripple(width_factor):
    """An f/2 undulation of mode 1 (it follows W: mode 1 again in a 2W cell) is cell-scale
    power, reported, never a ripple."""
    rng = np.random.default_rng(width_factor)
    w, ns = W * width_factor, NS * width_factor
    x = (np.arange(ns) + 0.5) * w / ns
    h = 3.0 * np.cos(2 * np.pi * x / w)[None, :] * (-1.0) ** KK + rng.normal(0, 0.7, (K, ns))
    r = D.detect(h, w)
    assert not r["ripple"] and r["verdict"] == "none"
    assert r["broadband"]["cell_scale_fraction_f2"] > 0.5


@pytest.mark.parametrize("speed", [0.13, 0.31])
def test_travelling_wave_is_incoherent(speed):
    rng = np.random.default_rng(3)
    q = 2 * np.pi * 7 * X / W
    h = np.cos(q[None, :] - 2 * np.pi * speed * KK) + rng.normal(0, 0.7, (K, NS))
    r = D.detect(h, W)
    assert r["verdict"] == "incoherent" and not r["ripple"] and r["mode"] == 7
    assert r["lambda"] is None


def _noise(kind, rng):
    if kind == "white":
        return rng.normal(0, 1, (K, NS))
    if kind == "red":
        return _red_noise(rng, (K, NS), slope=2.5)
    g = np.empty((K, NS))  # white in x, correlated over ~5 periods in time (AR(1), rho = 0.8)
    g[0] = rng.normal(size=NS)
    for k in range(1, K):
        g[k] = 0.8 * g[k - 1] + 0.6 * rng.normal(size=NS)
    return g


@pytest.mark.parametrize("trials", [pytest.param(50, marks=pytest.mark.slow), pytest.param(400, marks=pytest.mark.slow)])
@pytest.mark.parametrize("kind", ["white", "red", "correlated"])
def test_false_positive_rate_of_noise(kind, trials):
    """Pure noise: the fraction of cells with any significant peak (4 spectra, each at alpha)
    stays within the binomial 99.9 % bound of the nominal 4 alpha; no ripple verdict beyond 2
    alpha's bound."""
    rng = np.random.default_rng({"white": 11, "red": 12, "correlated": 13}[kind] + trials)
    verdicts = [D.detect(_noise(kind, rng), W)["verdict"] for _ in range(trials)]
    anyp = sum(v != "none" for v in verdicts)
    rip = sum(v in ("f/2", "f/4") for v in verdicts)
    assert anyp <= stats.binom.ppf(0.999, trials, 4 * D.ALPHA)
    assert rip <= stats.binom.ppf(0.999, trials, 2 * D.ALPHA)


def _broad_peak(rng, n0, s, M, window, amp=1.0, noise=0.5):
    """f/2 relief whose spectrum is a Gaussian envelope around the non-integer mode n0 (width s
    modes): independent random complex amplitudes per window (domains that change)."""
    modes = np.arange(NS // 2 + 1)
    env = amp * np.exp(-0.25 * ((modes - n0) / s) ** 2)  # power ~ exp(-(n - n0)^2 / (2 s^2))
    frames = []
    for _ in range(M):
        c = (rng.normal(size=modes.size) + 1j * rng.normal(size=modes.size)) * env
        a = np.fft.irfft(c, n=NS) * NS / 2
        k = np.arange(window)[:, None]
        frames.append(a[None, :] * (-1.0) ** k + rng.normal(0, noise, (window, NS)))
    return np.concatenate(frames)


@pytest.mark.parametrize("trials", [pytest.param(60, marks=pytest.mark.slow), pytest.param(400, marks=pytest.mark.slow)])
def test_peak_estimator_covers_the_truth_at_its_nominal_rate(trials):
    """Over a seeded ensemble of broad peaks at non-integer modes, |n^ - n0| <= sigma_n in
    about 68 % of cells (binomial 99.9 % band), <= 2 sigma_n in about 95 %, without bias."""
    rng = np.random.default_rng(2024 + trials)
    hits1 = hits2 = 0
    dev = []
    for _ in range(trials):
        n0 = rng.uniform(6.0, 12.0)
        h = _broad_peak(rng, n0, s=1.2, M=12, window=8)
        r = D.detect(h, W)
        c = r["components"]["f2"]
        assert c["significant"]
        d = c["n_hat"] - n0
        dev.append(d)
        hits1 += abs(d) <= c["n_err"]
        hits2 += abs(d) <= 2 * c["n_err"]
    lo1, hi1 = stats.binom.ppf([0.0005, 0.9995], trials, 0.6827)
    assert lo1 <= hits1 <= hi1
    assert hits2 >= stats.binom.ppf(0.0005, trials, 0.9545)
    assert abs(np.mean(dev)) < 3 * np.std(dev) / math.sqrt(trials) + 0.05


def test_sharp_peak_carries_the_bin_of_the_cell():
    rng = np.random.default_rng(5)
    h = _wave(9, "f/2", amp=2.0) + rng.normal(0, 0.3, (K, NS))
    c = D.detect(h, W)["components"]["f2"]
    assert c["narrow"] and abs(c["n_hat"] - 9) < 0.05
    assert c["n_err"] >= D.QUANT_ERR
    assert c["resolution"] == pytest.approx(c["lambda_err"] / c["lambda"])


# --------------------------------------------------------------------------- the surface


def _bed(rng, h, n_per_slice=10, spacing=0.87, jitter=0.15, salt=0):
    """Stored top-8 heights zs[k, j, r]: a bed whose top follows h[k, j], plus `salt`
    saltating beads per frame 8-25 d above it in random slices."""
    Kf, n = h.shape
    r = np.arange(n_per_slice)
    zs = h[..., None] - spacing * r[None, None, :] + rng.normal(0, jitter, (Kf, n, n_per_slice))
    zs = np.sort(zs, axis=2)[..., ::-1]
    top = zs[..., :8].copy()
    for k in range(Kf):
        for j in rng.choice(n, salt, replace=False):
            top[k, j] = np.concatenate([[h[k, j] + rng.uniform(8, 25)], top[k, j, :7]])
    return top


@pytest.mark.parametrize("salt", [0, 3])
def test_half_density_surface_ignores_saltating_beads(salt):
    rng = np.random.default_rng(salt)
    h = 12.0 + _wave(6, "f/2", amp=1.5)[:16]
    zs = _bed(rng, h, salt=salt)
    cands = D.surface_candidates(zs, W)
    hd = cands["half_density"]
    assert np.all(np.isfinite(hd))
    g_true, g_hd = D.relief(h), D.relief(hd)
    # the smoothed surface follows the bed (its 1.5 d smoothing damps mode 6 by < 1 %)
    assert np.max(np.abs(g_hd - g_true)) < 0.6
    if salt:
        assert np.max(np.abs(D.relief(cands["top"]) - g_true)) > 5.0  # the top bead does not
    r = D.detect(np.concatenate([hd] * 6), W)
    assert r["verdict"] == "f/2" and r["mode"] == 6


def test_half_density_surface_needs_enough_beads():
    with pytest.raises(D.DetectorError, match="zs"):
        D.half_density_surface(np.zeros((2, 10, 3)), 10.0)
    with pytest.raises(D.DetectorError, match="rank"):
        D.rank_surface(np.zeros((2, 10, 3)), 4)


# --------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("change,name", [
    (dict(window=6), "window"), (dict(window=0), "window"), (dict(window=64), "window"),
    (dict(alpha=0.0), "alpha"), (dict(alpha=1.0), "alpha"), (dict(lambda_min=40.0), "mode_min"),
    (dict(lambda_min=-1.0), "lambda_min"), (dict(mode_min=60), "mode_min"),
    (dict(fit_mode_min=3), "fit_mode_min"), (dict(degree=7), "degree"),
])
def test_bad_parameters_are_refused_by_name(change, name):
    h = np.zeros((K, NS))
    with pytest.raises(D.DetectorError, match=f"detector: {name} ="):
        D.detect(h, W, D.with_params(**change))


def test_non_finite_strobe_refused():
    h = np.zeros((K, NS))
    h[3, 4] = np.nan
    with pytest.raises(D.DetectorError, match="strobe"):
        D.detect(h, W)


def _write_strobe(path, h):
    np.savez_compressed(path, h_centi_d=np.round(h * 100).astype(np.int16), scale=100.0, phase=3,
                        spp=20, t=np.arange(h.shape[0]), h_robust_centi_d=np.round(h * 100)
                        .astype(np.int16), phase_robust=4)


def test_missing_or_damaged_strobe_is_not_analysable_and_others_go_on(tmp_path):
    good, missing, damaged = tmp_path / "good", tmp_path / "missing", tmp_path / "damaged"
    for d in (good, missing, damaged):
        d.mkdir()
    _write_strobe(good / "strobe.npz", 10.0 + _wave(6, "f/2"))
    (damaged / "strobe.npz").write_bytes(b"PK\x03\x04 not a zip at all")
    res = {d.name: D.analyse_point(d, W) for d in (good, missing, damaged)}
    assert res["good"]["status"] == "ok" and res["good"]["verdict"] == "f/2"
    assert res["good"]["phase"] == 3
    assert D.analyse_point(good, W, surface="rank3")["phase"] == 4
    assert res["missing"]["status"] == "not analysable" and "no strobe.npz" in res["missing"]["reason"]
    assert res["damaged"]["status"] == "not analysable" and "damaged" in res["damaged"]["reason"]
    assert D.analyse_point(good, W, surface="half_density")["status"] == "not analysable"


def test_phases_divide_alpha_and_pick_the_ripple():
    rng = np.random.default_rng(9)
    wave = _wave(7, "f/2")
    strobes = {0: wave * 0.0 + rng.normal(0, 0.7, (K, NS)), 5: wave + rng.normal(0, 0.7, (K, NS))}
    r = D.detect_phases(strobes, W)
    assert r["phase"] == 5 and r["verdict"] == "f/2" and r["n_tests"] == 2
    assert r["phases"]["0"]["verdict"] == "none"
