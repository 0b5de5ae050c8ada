"""The free surface h(x, t): extraction from beads, the FFT wavelength and the pattern classes,
all on synthetic surfaces whose answers are known exactly."""

import math

import numpy as np
import pytest

from analysis.cells.quasi2d.surface import (analyse_surface, band_pass, best_phase, classify_pattern,
                              classify_pattern_band, fill_empty, n_slices, saturation,
                              rest_amplitude,
                              slice_centres, slice_index, structure_factor, surface_heights,
                              wavelength)

W = 120.0
NS = 120
X = slice_centres(W, NS)


def standing_wave(lam, K, spp, period_multiple, amp=2.0, phase=0.3, noise=0.0, seed=0, base=10.0):
    """h(x, t_k) = base + amp cos(2 pi x/lam) cos(2 pi t/(p T) + phase), t_k = k T/spp."""
    rng = np.random.default_rng(seed)
    t = np.arange(K) / spp  # units of T
    h = base + amp * np.cos(2 * np.pi * X / lam)[None, :] * np.cos(2 * np.pi * t / period_multiple + phase)[:, None]
    return h + noise * rng.standard_normal(h.shape)


# ----------------------------------------------------------------------------- extraction


def test_surface_is_the_topmost_bead_of_each_slice():
    x = np.array([0.2, 0.7, 1.5, 1.1, 2.9, 119.99, 120.0])
    z = np.array([1.0, 3.0, 2.0, 5.0, 0.5, 7.0, 4.0])
    h = surface_heights(x, z, W, NS)
    assert h[0] == 4.0 and h[1] == 5.0 and h[2] == 0.5  # x = 120 wraps into slice 0
    assert h[119] == 7.0
    assert np.isnan(h[3:119]).all()


def test_surface_of_many_frames_matches_frame_by_frame():
    rng = np.random.default_rng(1)
    x = rng.uniform(0, W, size=(5, 700))
    z = rng.uniform(0, 12, size=(5, 700))
    hh = surface_heights(x, z, W, NS)
    for k in range(5):
        np.testing.assert_array_equal(hh[k], surface_heights(x[k], z[k], W, NS))
        j = slice_index(x[k], W, NS)
        for s in (0, 17, 119):
            sel = z[k][j == s]
            assert hh[k, s] == (sel.max() if sel.size else np.nan) or (sel.size == 0 and np.isnan(hh[k, s]))


def test_empty_slices_filled_periodically_and_counted():
    h = np.full(10, np.nan)
    h[2], h[6] = 1.0, 3.0
    f, nfill = fill_empty(h)
    assert nfill == 8
    np.testing.assert_allclose(f[[3, 4, 5]], [1.5, 2.0, 2.5])
    np.testing.assert_allclose(f[[7, 8, 9, 0, 1]], 3.0 - 2.0 * np.arange(1, 6) / 6)


# ----------------------------------------------------------------------------- wavelength


@pytest.mark.parametrize("m", [5, 8, 12, 24])
def test_fft_peak_of_a_sinusoid_recovers_lambda_exactly(m):
    lam = W / m  # m whole wavelengths in the cell
    h = standing_wave(lam, K=40, spp=1, period_multiple=2)
    wl = wavelength(h, W)
    assert wl.mode == m
    assert wl.wavelength == pytest.approx(lam, rel=1e-12)
    assert wl.resolved is True
    assert wl.stat_err == pytest.approx(0.0, abs=1e-9)  # every block sees the same sinusoid


def test_structure_factor_normalisation():
    h = 3.0 + 1.5 * np.cos(2 * np.pi * 7 * X / W)
    n, S = structure_factor(h[None], W)
    assert S[7] == pytest.approx(1.5**2 / 4)
    assert np.sum(S) - S[7] == pytest.approx(0.0, abs=1e-20)


def test_wavelength_between_modes_is_interpolated_and_its_error_covers_the_truth():
    lam = W / 9.5  # not a whole number of wavelengths: power leaks to modes 9 and 10
    h = standing_wave(lam, K=60, spp=1, period_multiple=2, noise=0.3, seed=4)
    wl = wavelength(h, W)
    assert wl.mode in (9, 10)
    assert abs(wl.wavelength - lam) < 3 * wl.wavelength_err
    assert wl.res_err > 0


def test_noise_gives_a_statistical_error_that_shrinks_with_more_frames():
    lam = W / 10
    short = wavelength(standing_wave(lam, 20, 1, 2, amp=0.5, noise=1.0, seed=2), W)
    long = wavelength(standing_wave(lam, 320, 1, 2, amp=0.5, noise=1.0, seed=2), W)
    assert long.mode == 10
    assert long.stat_err < short.stat_err


def test_lambda_min_excludes_grain_scale_modes():
    h = 10 + 2.0 * np.cos(2 * np.pi * X / 4.0) + 0.5 * np.cos(2 * np.pi * X / 15.0)
    assert wavelength(h[None], W, lambda_min=3.0).wavelength == pytest.approx(4.0)
    assert wavelength(h[None], W, lambda_min=5.0).wavelength == pytest.approx(15.0)


def test_a_perfectly_flat_surface_has_no_wavelength():
    wl = wavelength(np.full((10, NS), 4.2), W)
    assert wl.wavelength is None and wl.mode is None


# ----------------------------------------------------------------------------- patterns


def test_flat_noise_is_flat():
    rng = np.random.default_rng(0)
    h = 10 + 0.1 * rng.standard_normal((100, NS))
    assert classify_pattern(h).pattern == "flat"


@pytest.mark.parametrize("p,name", [(2, "f/2"), (4, "f/4")])
def test_standing_waves_at_f_over_p(p, name):
    spp = 8
    h = standing_wave(W / 10, K=60 * spp, spp=spp, period_multiple=p, noise=0.2, seed=p)
    res = analyse_surface(h, W, spp)
    assert res["pattern"] == name
    assert res["lambda"] == pytest.approx(12.0, rel=1e-3)


def test_static_relief_is_period_T():
    h = standing_wave(W / 6, K=50, spp=1, period_multiple=1, phase=0.0)  # cos(2 pi k) = 1
    pat = classify_pattern(h)
    assert pat.pattern == "f" and pat.corr1 == pytest.approx(1.0)


def test_relief_without_temporal_order_is_disordered():
    rng = np.random.default_rng(5)
    h = 10 + 2.0 * rng.standard_normal((200, NS))
    pat = classify_pattern(h)
    assert pat.pattern == "disordered"
    assert abs(pat.corr1) < 0.2


def test_travelling_waves_are_not_standing_waves():
    # h = A cos(q x - w t) with w T = 2 pi / 7: the relief shifts by 1/7 wavelength each period
    k = np.arange(200)[:, None]
    h = 10 + 2.0 * np.cos(2 * np.pi * X[None, :] / 12.0 - 2 * np.pi * k / 7)
    assert classify_pattern(h).pattern == "disordered"


def test_stroboscope_at_a_temporal_node_is_avoided():
    # f/2 wave with cos(pi t/T + pi/2): at plate phase 0 the relief vanishes
    spp = 10
    h = standing_wave(W / 10, K=40 * spp, spp=spp, period_multiple=2, phase=np.pi / 2, noise=0.05)
    res = analyse_surface(h, W, spp)
    assert res["pattern_phase0"] == "flat"
    assert res["pattern"] == "f/2"
    assert res["phase"] == best_phase(h, spp) == spp // 2
    assert res["amplitude"] > 1.0


def test_analysis_at_a_fixed_phase_and_bad_phase():
    spp = 4
    h = standing_wave(W / 8, K=20 * spp, spp=spp, period_multiple=2)
    assert analyse_surface(h, W, spp, phase=0)["phase"] == 0
    with pytest.raises(ValueError):
        analyse_surface(h, W, spp, phase=spp)


def test_slices_are_about_one_diameter():
    assert n_slices(100.0) == 100 and n_slices(100.4, 1.0) == 100 and n_slices(150.0, 2.0) == 75
    with pytest.raises(ValueError):
        n_slices(0.0)


def test_a_noise_peak_is_not_significant_but_a_ripple_is():
    rng = np.random.default_rng(11)
    noise = 10 + 1.0 * rng.standard_normal((100, NS))
    assert wavelength(noise, W).significant is False
    ripple = standing_wave(W / 10, K=100, spp=1, period_multiple=2, amp=1.0, noise=1.0, seed=3)
    wl = wavelength(ripple, W)
    assert wl.significant is True and wl.mode == 10


def test_a_few_saltating_beads_do_not_make_a_flat_surface_rough():
    rng = np.random.default_rng(8)
    h = 10 + 0.2 * rng.standard_normal((100, NS))
    fly = rng.random(h.shape) < 0.02
    h[fly] += rng.uniform(5, 15, size=fly.sum())  # 2% of the slices topped by a flying bead
    pat = classify_pattern(h)
    assert pat.amplitude_rms > 1.0  # a plain rms would call this rough
    assert pat.pattern == "flat" and pat.amplitude < 0.3


def test_flat_threshold_follows_the_roughness_at_rest():
    rng = np.random.default_rng(9)
    rest = 10 + 0.6 * rng.standard_normal(NS)  # a settled random packing: ~0.6 d relief
    shaken = 10 + 0.7 * rng.standard_normal((80, NS))
    a_rest = rest_amplitude(rest)
    assert 0.45 < a_rest < 0.75
    assert analyse_surface(shaken, W, 1)["pattern"] == "disordered"  # absolute 0.5 d default
    res = analyse_surface(shaken, W, 1, rest_amplitude=a_rest)
    assert res["pattern"] == "flat" and res["flat_amplitude"] == pytest.approx(2 * a_rest)
    waves = standing_wave(W / 10, K=80 * 4, spp=4, period_multiple=2, amp=3.0, noise=0.7)
    assert analyse_surface(waves, W, 4, rest_amplitude=a_rest)["pattern"] == "f/2"


# ----------------------------------------------------------------------------- the second rule


def _strobe(signs, K=100, amp=2.0, noise=0.3, seed=0, lam=W / 6):
    """Once-per-period frames of a standing wave whose sign follows ``signs`` period by period."""
    rng = np.random.default_rng(seed)
    s = np.array([signs[k % len(signs)] for k in range(K)], dtype=float)
    wave = amp * np.cos(2 * np.pi * X / lam)
    return 10 + s[:, None] * wave[None, :] + noise * rng.standard_normal((K, NS))


def _saltating(h, fraction=0.03, lo=5.0, hi=30.0, seed=1):
    """Sparse large outliers: ``fraction`` of the slices topped by a bead lo..hi d above."""
    rng = np.random.default_rng(seed)
    h = h.copy()
    fly = rng.random(h.shape) < fraction
    h[fly] += rng.uniform(lo, hi, size=fly.sum())
    return h


def test_band_pass_keeps_exactly_the_modes_of_the_band():
    h = 1.0 * np.cos(2 * np.pi * 6 * X / W) + 0.5 * np.cos(2 * np.pi * 20 * X / W)
    g = band_pass(h[None], 5, 7)[0]
    np.testing.assert_allclose(g, np.cos(2 * np.pi * 6 * X / W), atol=1e-12)
    assert np.abs(band_pass(h[None], 8, 19)).max() < 1e-12


@pytest.mark.parametrize("case, rule1, rule2", [
    ("flat + noise", "flat", "flat"),
    ("alternating every T (f/2)", "f/2", "f/2"),
    ("alternating every 2T (f/4)", "f/4", "f/4"),
    ("pure noise", "disordered", "disordered"),
    # the case that made rule 2 necessary: rule 1 fails on it, rule 2 does not
    ("f/2 + saltating beads", "disordered", "f/2"),
])
def test_both_pattern_rules_on_synthetic_surfaces(case, rule1, rule2):
    rng = np.random.default_rng(4)
    h = {"flat + noise": lambda: 10 + 0.1 * rng.standard_normal((100, NS)),
         "alternating every T (f/2)": lambda: _strobe((1, -1)),
         "alternating every 2T (f/4)": lambda: _strobe((1, 1, -1, -1)),
         "pure noise": lambda: 10 + 2.0 * rng.standard_normal((100, NS)),
         "f/2 + saltating beads": lambda: _saltating(_strobe((1, -1)))}[case]()
    one = classify_pattern(h)
    two = classify_pattern_band(h, W)
    assert one.pattern == rule1, one
    assert two.pattern == rule2, two
    if case == "f/2 + saltating beads":
        assert one.corr1 > -0.5  # the outliers decorrelate the whole relief
        assert two.mode == 6 and (two.band_lo, two.band_hi) == (5, 7) and two.corr1 < -0.8


def test_second_rule_on_the_stored_quantized_stroboscope(tmp_path):
    """The committed strobe.npz (0.01 d, int16, one phase) is what rule 2 reads."""
    from analysis.studies.dispersion1 import plan as D

    spp = 4
    full = np.repeat(_saltating(_strobe((1, -1), K=60)), spp, axis=0)  # spp samples per period
    blob, _ = D._strobe_bytes({"h": full, "t": np.arange(full.shape[0]) / spp}, spp, 0, None)
    (tmp_path / "strobe.npz").write_bytes(blob)
    st = D.load_strobe(tmp_path)
    assert st["h"].shape == (60, NS)
    np.testing.assert_allclose(st["h"], full[::spp], atol=0.005 + 1e-9)
    assert classify_pattern_band(st["h"], W).pattern == "f/2"
    assert classify_pattern(st["h"]).pattern == "disordered"


def test_second_rule_keeps_travelling_waves_disordered():
    k = np.arange(200)[:, None]
    h = 10 + 2.0 * np.cos(2 * np.pi * X[None, :] / 12.0 - 2 * np.pi * k / 7)
    assert classify_pattern_band(h, W).pattern == "disordered"


# ----------------------------------------------------------------------------- saturation


def test_a_steady_pattern_is_saturated_and_a_growing_one_is_not():
    steady = _strobe((1, -1), K=100, noise=0.5, seed=2)
    s = saturation(steady, W)
    assert s["verdict"] == "saturated" and s["mode"] == 6
    assert s["relief_ratio"] == pytest.approx(1.0, abs=0.1) and s["peak_ratio"] == pytest.approx(1.0, abs=0.1)
    growth = np.linspace(0.5, 2.0, 100)[:, None]  # the amplitude grows 4x over the window
    growing = 10 + growth * (_strobe((1, -1), K=100, noise=0.0) - 10)
    g = saturation(growing + 0.3 * np.random.default_rng(3).standard_normal(growing.shape), W)
    assert g["verdict"] == "not saturated"
    assert g["peak_verdict"] == "grows" and g["peak_ratio"] > 2
    assert g["relief_verdict"] == "grows"
    d = saturation(growing[::-1], W)
    assert d["peak_verdict"] == "decays" and d["peak_ratio"] < 0.5


def test_saturation_of_too_short_a_window_is_undetermined():
    assert saturation(_strobe((1, -1), K=3), W)["verdict"] == "undetermined"


@pytest.mark.slow  # a false-alarm simulation over 200 cells: make test-slow
def test_saturation_false_alarms_on_stationary_cells(monkeypatch):
    """Why the 20 % tolerance: 200 stationary synthetic cells (an f/2 wave of mode 6 with
    saltating beads, 100 periods, W = 190 d).  A 2-sigma test alone flagged 34 of them, with the
    tolerance none (the README quotes these counts; -s prints them).  A 4x growth is still caught
    (above)."""
    from analysis.cells.quasi2d import surface

    xs = (np.arange(190) + 0.5)

    def flagged():
        bad = 0
        for seed in range(200):
            rng = np.random.default_rng(seed)
            s = np.where(np.arange(100) % 2 == 0, 1.0, -1.0)
            h = 10 + 2.0 * s[:, None] * np.cos(2 * np.pi * 6 * xs / 190)[None, :]
            h = h + 0.3 * rng.standard_normal(h.shape)
            fly = rng.random(h.shape) < 0.03
            h[fly] += rng.uniform(5, 30, size=fly.sum())
            bad += saturation(h, 190.0)["verdict"] != "saturated"
        return bad

    with_tolerance = flagged()
    monkeypatch.setattr(surface, "SATURATION_TOLERANCE", 0.0)
    sigma_only = flagged()
    assert with_tolerance <= 4  # <= 2 %
    assert sigma_only >= 10  # >= 5 %: the 2-sigma test alone is too eager with 5 blocks per half
    print(f"flagged of 200 stationary cells: 2 sigma alone {sigma_only}, with 20 % {with_tolerance}")


def test_saturation_trend_student_t_beside_the_preregistered_2_sigma():
    """Two halves of 4 blocks each (6 dof): a difference of 2.27σ is beyond the pre-registered
    plain 2σ (grows) and within Student-t's 2σ at 6 dof (2.52σ), the post hoc verdict_t."""
    from analysis.inference import t_factor
    from analysis.cells.quasi2d.surface import _trend

    d = 0.2
    pat = np.array([1.0, -1.0, 1.0, -1.0])
    sig = d * math.sqrt(8 / 12)
    m2 = 1.0 + 2.27 * sig
    out = _trend(1.0 + d * pat, m2 + d * pat)
    assert out["dof"] == 6.0 and math.hypot(out["first_err"], out["second_err"]) == pytest.approx(sig)
    assert 2.0 < 2.27 < t_factor(6, 2.0)
    assert out["verdict"] == "grows" and out["verdict_t"] == "saturated"
    far = _trend(1.0 + d * pat, 1.0 + 2.6 * sig + d * pat)
    assert far["verdict"] == far["verdict_t"] == "grows"
