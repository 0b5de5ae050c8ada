"""analysis.maps on small hand-made grids and profiles whose answers follow from the definitions in
its docstring: branches, local maxima above the error bars, nearest regular regime, the (weighted)
line fit against independent formulas, the two-part criterion at its thresholds, and onsets."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats as st

from analysis import maps as M
from analysis.beta import fit_beta as fit_beta_of


# --------------------------------------------------------------------------- branches


@pytest.mark.parametrize("regime,branch", [("T", "f/2"), ("2T", "f/4"), ("4T", "f/4"),
                                           ("irregular", "unassigned"), ("", "unassigned"),
                                           ("8T", "unassigned")])
def test_branch_of_each_regime(regime, branch):
    """f/2 next to period-T motion, f/4 next to period-2T or 4T motion (the paper's two groups)."""
    assert M.branch_of(regime) == branch


# --------------------------------------------------------------------------- local maxima


def peak(n=5, centre=(2, 2), height=1.0, base=0.5):
    b = np.full((n, n), base)
    b[centre] = height
    return b


def test_isolated_peak_is_a_maximum_and_not_on_the_edge():
    beta = peak()
    is_max, edge = M.local_maxima(beta, np.zeros_like(beta))
    assert is_max.sum() == 1 and is_max[2, 2] and not edge.any()


def test_maximum_must_stand_above_the_neighbours_error_bars():
    beta = peak(height=1.0, base=0.5)
    err = np.full(beta.shape, 0.2)  # 1.0 - 0.2 = 0.8 > 0.5 + 0.2 = 0.7: confirmed at 1 sigma
    assert M.local_maxima(beta, err)[0][2, 2]
    assert not M.local_maxima(beta, err, n_sigma=2.0)[0].any()  # 0.6 < 0.9
    err[2, 2] = 0.3  # 0.7 vs 0.7: standing *above* means strictly above
    assert not M.local_maxima(beta, err)[0].any()
    err[2, 2] = 0.2
    err[1, 3] = 0.31  # one diagonal neighbour's bar reaches 0.81 > 0.8
    assert not M.local_maxima(beta, err)[0].any()


def test_neighbours_bars_are_taken_at_n_sigma_too():
    beta = peak(height=1.0, base=0.5)
    err = np.full(beta.shape, 0.2)
    err[2, 2] = 0.0
    assert not M.local_maxima(beta, err, n_sigma=3.0)[0].any()  # 1.0 < 0.5 + 3 * 0.2
    assert M.local_maxima(beta, err, n_sigma=2.0)[0][2, 2]  # 1.0 > 0.5 + 2 * 0.2


def test_unknown_neighbour_forbids_a_maximum_and_nan_error_counts_as_zero():
    beta = peak()
    beta[3, 1] = np.nan  # a failed scene next to the peak
    assert not M.local_maxima(beta, np.zeros_like(beta))[0].any()
    beta = peak()
    err = np.full(beta.shape, np.nan)
    assert M.local_maxima(beta, err)[0][2, 2]


def test_plateau_has_no_maximum_and_nan_cell_is_never_one():
    assert not M.local_maxima(np.ones((4, 4)), np.zeros((4, 4)))[0].any()
    beta = np.full((3, 3), np.nan)
    assert not M.local_maxima(beta, np.zeros((3, 3)))[0].any()


def test_maximum_on_the_edge_counts_only_grid_neighbours_and_is_flagged():
    for centre in [(0, 2), (4, 2), (2, 0), (2, 4), (0, 0)]:
        beta = peak(centre=centre)
        is_max, edge = M.local_maxima(beta, np.zeros_like(beta))
        assert is_max[centre] and edge[centre] and is_max.sum() == 1 and edge.sum() == 1


def test_larger_footprint_sees_farther_neighbours():
    beta = peak(n=7, centre=(3, 3))
    beta[1, 5] = 2.0  # two cells away diagonally: outside 3x3, inside 5x5
    assert M.local_maxima(beta, np.zeros_like(beta), size=3)[0][3, 3]
    is_max, edge = M.local_maxima(beta, np.zeros_like(beta), size=5)
    assert not is_max[3, 3]
    assert is_max[1, 5] and edge[1, 5]  # within 2 cells of the edge for size 5
    is_max, edge = M.local_maxima(peak(n=7, centre=(2, 2)), np.zeros((7, 7)), size=5)
    assert is_max[2, 2] and not edge[2, 2]


@pytest.mark.parametrize("size", [1, 2, 4])
def test_footprint_size_must_be_odd_and_at_least_3(size):
    with pytest.raises(ValueError, match=r"^size must be an odd integer >= 3$"):
        M.local_maxima(peak(), np.zeros((5, 5)), size=size)


# --------------------------------------------------------------------------- nearest regular regime


def test_nearest_regular_regime():
    reg = np.full((5, 6), "irregular", dtype=object)
    reg[0, 0] = "T"
    reg[4, 5] = "2T"
    reg[0, 5] = "4T"
    near = M.nearest_regular(reg)
    assert near[1, 1] == "T" and near[3, 4] == "2T" and near[1, 4] == "4T"
    assert near[0, 0] == "T" and near[4, 5] == "2T"
    assert near.shape == reg.shape
    reg[2, 2] = ""  # a cell without a scene is not regular either
    assert M.nearest_regular(reg)[2, 2] in ("T", "2T", "4T")


def test_no_regular_cell_gives_empty_strings():
    reg = np.array([["irregular", ""], ["irregular", "irregular"]], dtype=object)
    near = M.nearest_regular(reg)
    assert near.shape == (2, 2) and all(v == "" for v in near.ravel())


# --------------------------------------------------------------------------- to_grid


def test_to_grid_places_each_scene_by_omega_and_a():
    df = pd.DataFrame([
        {"omega": 1.0, "a": 2.0, "status": "ok", "scene_id": "s1", "regime": "T", "beta": 0.1, "beta_total_err": 0.01},
        {"omega": 0.9, "a": 2.0, "status": "ok", "scene_id": "s2", "regime": "2T", "beta": 0.2, "beta_total_err": np.nan},
        {"omega": 0.9, "a": 3.0, "status": "failed", "scene_id": "s3", "regime": None, "beta": np.nan, "beta_total_err": np.nan},
        {"omega": 1.0, "a": 3.0, "status": "ok", "scene_id": "s4", "regime": np.nan, "beta": np.nan, "beta_total_err": np.nan},
    ])
    g = M.to_grid(df)
    np.testing.assert_array_equal(g.omegas, [0.9, 1.0])
    np.testing.assert_array_equal(g.amps, [2.0, 3.0])
    assert g.beta.shape == (2, 2)  # index [a, omega]
    assert g.beta[0, 1] == 0.1 and g.err[0, 1] == 0.01
    assert g.beta[0, 0] == 0.2 and g.err[0, 0] == 0.0  # ok scene without an error: 0, not NaN
    assert np.isnan(g.beta[1, 0]) and np.isnan(g.err[1, 0]) and g.status[1, 0] == "failed"
    assert g.regime[1, 0] == "" and g.regime[1, 1] == ""  # failed, or ok without a regime
    assert np.isnan(g.beta[1, 1]) and np.isnan(g.err[1, 1])
    assert g.regime[0, 1] == "T" and g.regime[0, 0] == "2T"
    assert g.scene_id.tolist() == [["s2", "s1"], ["s3", "s4"]]
    assert g.status.tolist() == [["ok", "ok"], ["failed", "ok"]]


def test_to_grid_leaves_missing_cells_empty():
    df = pd.DataFrame([{"omega": 1.0, "a": 2.0, "status": "ok", "scene_id": "x", "regime": "T",
                        "beta": 0.3, "beta_total_err": 0.1},
                       {"omega": 1.1, "a": 2.5, "status": "ok", "scene_id": "y", "regime": "T",
                        "beta": 0.4, "beta_total_err": 0.1}])
    g = M.to_grid(df)
    assert g.status[1, 0] == "" and g.scene_id[0, 1] == "" and np.isnan(g.beta[0, 1])


# --------------------------------------------------------------------------- line fits


def weighted_reference(x, y, yerr):
    """Weighted least squares by the textbook sums (independent of maps.fit_line)."""
    w = 1.0 / np.asarray(yerr) ** 2
    S, Sx, Sy, Sxx, Sxy = w.sum(), (w * x).sum(), (w * y).sum(), (w * x * x).sum(), (w * x * y).sum()
    D = S * Sxx - Sx**2
    m = (S * Sxy - Sx * Sy) / D
    b = (Sxx * Sy - Sx * Sxy) / D
    chi2_red = float(np.sum(w * (y - m * x - b) ** 2) / (len(x) - 2))
    scale = max(chi2_red, 1.0)
    return m, b, math.sqrt(S / D * scale), math.sqrt(Sxx / D * scale), -Sx / D * scale, chi2_red


def test_unweighted_line_is_scipy_linregress():
    rng = np.random.default_rng(0)
    x = np.linspace(1, 4, 12)
    y = 17.4 * x - 30.4 + rng.standard_normal(12)
    f = M.fit_line(x, y)
    r = st.linregress(x, y)
    assert not f.weighted and f.n == 12
    assert f.slope == pytest.approx(r.slope, rel=1e-12)
    assert f.intercept == pytest.approx(r.intercept, rel=1e-12)
    assert f.slope_err == pytest.approx(r.stderr, rel=1e-10)
    assert f.intercept_err == pytest.approx(r.intercept_stderr, rel=1e-10)
    _, cov = np.polyfit(x, y, 1, cov=True)
    assert f.cov == pytest.approx(cov[0, 1], rel=1e-10)
    assert f.chi2_red == pytest.approx(np.sum((y - r.slope * x - r.intercept) ** 2) / 10, rel=1e-10)


@pytest.mark.parametrize("noise", [0.3, 3.0], ids=["scatter-below-bars", "scatter-above-bars"])
def test_weighted_line_against_the_textbook_sums(noise):
    rng = np.random.default_rng(1)
    x = np.linspace(1, 4, 10)
    yerr = 0.5 + rng.random(10)
    y = 2.0 * x + 1.0 + noise * yerr * rng.standard_normal(10)
    f = M.fit_line(x, y, yerr)
    m, b, sm, sb, cov, chi2 = weighted_reference(x, y, yerr)
    assert f.weighted
    assert (f.slope, f.intercept) == (pytest.approx(m, rel=1e-12), pytest.approx(b, rel=1e-12))
    assert f.slope_err == pytest.approx(sm, rel=1e-10) and f.intercept_err == pytest.approx(sb, rel=1e-10)
    assert f.cov == pytest.approx(cov, rel=1e-10) and f.chi2_red == pytest.approx(chi2, rel=1e-10)
    assert (chi2 > 1) == (noise > 1)  # both branches of the scaling are exercised


@pytest.mark.parametrize("yerr", [[1.0, 0.0, 1.0, 1.0], [1.0, np.nan, 1.0, 1.0], [1.0, -1.0, 1.0, 1.0]])
def test_unusable_errors_give_an_unweighted_fit(yerr):
    x = np.array([1.0, 2.0, 3.0, 4.0])
    y = np.array([1.0, 2.5, 2.9, 4.2])
    f = M.fit_line(x, y, yerr)
    r = st.linregress(x, y)
    assert not f.weighted and f.slope == pytest.approx(r.slope, rel=1e-12)
    assert f.slope_err == pytest.approx(r.stderr, rel=1e-10)


def test_two_points_and_exact_lines():
    f = M.fit_line([1.0, 3.0], [2.0, 6.0])
    assert f.slope == pytest.approx(2.0) and f.intercept == pytest.approx(0.0, abs=1e-12)
    assert f.slope_err == 0.0 and f.intercept_err == 0.0 and math.isnan(f.chi2_red) and f.n == 2
    f = M.fit_line([1.0, 3.0], [2.0, 6.0], [0.5, 0.5])  # weighted, two points: the bars themselves
    S, Sx, Sxx = 8.0, 16.0, 40.0
    assert f.slope_err == pytest.approx(math.sqrt(S / (S * Sxx - Sx**2)), rel=1e-12)
    assert math.isnan(f.chi2_red)
    f = M.fit_line([-1.0, 0.0, 1.0], [-2.0, 0.0, 2.0])  # exact, unweighted: no scatter, no error
    assert (f.slope, f.intercept, f.slope_err, f.chi2_red) == (2.0, 0.0, 0.0, 0.0)
    assert f.x_intercept == 0.0 and f.x_intercept_err == 0.0


@pytest.mark.parametrize("x", [[1.0], [2.0, 2.0, 2.0]])
def test_a_line_needs_two_distinct_x(x):
    with pytest.raises(ValueError, match=r"^a line needs at least two points with distinct x$"):
        M.fit_line(x, np.arange(len(x), dtype=float))


def test_x_intercept_band_and_predict_by_the_delta_method():
    rng = np.random.default_rng(2)
    x = np.linspace(1.5, 4.0, 9)
    y = 17.378 * x - 30.418 + 2.0 * rng.standard_normal(9)
    f = M.fit_line(x, y, np.full(9, 1.0))
    m, b = f.slope, f.intercept
    C = np.array([[f.slope_err**2, f.cov], [f.cov, f.intercept_err**2]])
    assert f.x_intercept == pytest.approx(-b / m, rel=1e-14)
    J = np.array([b / m**2, -1.0 / m])  # gradient of -b/m in (m, b)
    assert f.x_intercept_err == pytest.approx(math.sqrt(J @ C @ J), rel=1e-10)
    xs = np.array([0.0, 1.0, 2.5, 5.0])
    np.testing.assert_allclose(f.predict(xs), m * xs + b, rtol=1e-14)
    band = [math.sqrt(np.array([u, 1.0]) @ C @ np.array([u, 1.0])) for u in xs]
    np.testing.assert_allclose(f.band(xs), band, rtol=1e-10)
    assert f.band(0.0) == pytest.approx(f.intercept_err, rel=1e-12)


def test_flat_line_has_no_x_intercept():
    f = M.LineFit(0.0, 0.1, 2.0, 0.1, 0.0, 5, 1.0, True)
    assert math.isnan(f.x_intercept) and math.isnan(f.x_intercept_err)
    g = M.LineFit(2.0, 0.0, -4.0, 0.0, 0.0, 5, 1.0, True)
    assert g.x_intercept == 2.0 and g.x_intercept_err == 0.0


# --------------------------------------------------------------------------- the two-part criterion


def column(gaps, z0=0.5):
    """zbar from the mean free gaps delta_i (exact binary fractions keep the thresholds exact)."""
    return z0 + np.concatenate([[0.0], np.cumsum(1.0 + np.asarray(gaps, dtype=float))])


def test_solid_below_dilated_above():
    # bead 1 skipped; pairs 2-3, 3-4, 4-5 solid (gap 0.125); three dilated pairs above (gap 1)
    z = column([2.0, 0.125, 0.125, 0.125, 1.0, 1.0, 1.0])
    sigma = np.array([5.0, 1.0, 1.0, 1.0, 1.0, 2.0, 3.0, 4.0])
    tp = M.two_part_profile(z, sigma)
    assert tp.n_solid == 4 and tp.solid_fraction == 0.5 and tp.two_part
    assert tp.solid_gap_mean == 0.125 and tp.upper_gap_mean == 1.0
    assert tp.sigma_ratio == 4.0  # sigma_N / mean sigma of beads 2..5


def test_thresholds_are_inclusive():
    z = column([1.0, 0.25, 0.25, 0.5, 0.5])  # 6 beads: solid 2..4, beads 5, 6 above
    tp = M.two_part_profile(z, solid_gap=0.25, dilated_gap=0.5, min_solid=3)
    assert tp.n_solid == 3 and tp.two_part  # gap == solid_gap is solid; mean == dilated_gap is dilated
    assert not M.two_part_profile(z, solid_gap=0.25, dilated_gap=0.5, min_solid=4).two_part
    assert not M.two_part_profile(z, solid_gap=0.25, dilated_gap=0.5000001).two_part
    tp = M.two_part_profile(z, solid_gap=0.2499999)
    assert tp.n_solid == 0 and not tp.two_part and math.isnan(tp.solid_gap_mean)
    assert math.isnan(tp.sigma_ratio) and tp.upper_gap_mean == 0.375  # every pair above bead 1


def test_two_beads_must_lie_above_the_solid_part():
    z = column([1.0, 0.25, 0.25, 1.0])  # solid 2..4, only bead 5 above
    assert M.two_part_profile(z).n_solid == 3 and not M.two_part_profile(z).two_part
    z = column([1.0, 0.25, 0.25, 1.0, 1.0])  # beads 5 and 6 above
    assert M.two_part_profile(z).two_part


def test_skip_bottom_moves_the_start_of_the_run():
    z = column([0.0, 0.0, 0.0, 1.0, 1.0])
    assert M.two_part_profile(z, skip_bottom=0).n_solid == 4
    assert M.two_part_profile(z, skip_bottom=1).n_solid == 3
    assert M.two_part_profile(z, skip_bottom=2).n_solid == 2
    assert M.two_part_profile(z, skip_bottom=-3).n_solid == 4  # clipped to 0
    tp = M.two_part_profile(z, skip_bottom=99)  # clipped to the top bead: no pair left
    assert tp.n_solid == 0 and math.isnan(tp.upper_gap_mean)


def test_whole_column_solid_and_degenerate_profiles():
    tp = M.two_part_profile(column([0.0] * 7), np.ones(8))
    assert tp.n_solid == 7 and not tp.two_part and math.isnan(tp.upper_gap_mean)
    assert tp.sigma_ratio == 1.0
    for z in ([0.5], [0.5, np.nan, 2.5], [0.5, 1.5, 2.5, 3.5, np.nan], [np.inf, 1.5, 2.5]):
        tp = M.two_part_profile(z, np.ones(len(z)))
        assert (tp.n_solid, tp.solid_fraction, tp.two_part) == (0, 0.0, False)
        assert math.isnan(tp.solid_gap_mean) and math.isnan(tp.upper_gap_mean) and math.isnan(tp.sigma_ratio)
    tp = M.two_part_profile(column([1.0, 0.0, 0.0, 1.0, 1.0]), np.zeros(6))
    assert math.isnan(tp.sigma_ratio)  # solid part without spread: no ratio


# --------------------------------------------------------------------------- onset


def test_onset_clean_threshold():
    assert M.onset([1, 2, 3, 4], [False, False, True, True]) == (3.0, 2.0, True, 2.5)


def test_onset_not_clean_and_unsorted():
    assert M.onset([4, 1, 3, 2], [True, False, False, True]) == (2.0, 1.0, False, 1.5)


def test_onset_at_the_bottom_and_never():
    x_yes, x_no, clean, mid = M.onset([0.5, 1.0], [True, True])
    assert x_yes == 0.5 and math.isnan(x_no) and clean and mid == 0.5
    x_yes, x_no, clean, mid = M.onset([1, 2], [False, False])
    assert math.isnan(x_yes) and math.isnan(x_no) and clean is False and math.isnan(mid)


# --------------------------------------------------------------------------- inputs as they come


def test_none_marks_an_unknown_cell_in_lists():
    """Lists with None (a failed scene) work like NaN: no maximum next to it, None error = 0."""
    beta = peak().tolist()
    err = np.zeros((5, 5)).tolist()
    err[2][2] = None
    assert M.local_maxima(beta, err)[0][2, 2]
    beta[1][2] = None
    assert not M.local_maxima(beta, err)[0].any()


def test_negative_betas_on_the_edge():
    """Cells outside the grid do not count, also when every beta is negative."""
    beta = peak(centre=(0, 2), height=-0.1, base=-0.5)
    is_max, edge = M.local_maxima(beta, np.full((5, 5), 0.05))
    assert is_max[0, 2] and edge[0, 2] and is_max.sum() == 1


def test_nearest_regular_is_an_object_array_either_way():
    none = M.nearest_regular(np.full((2, 3), "irregular", dtype=object))
    some = M.nearest_regular(np.array([["T", "irregular", "irregular"]] * 2, dtype=object))
    assert none.dtype == object and some.dtype == object
    none[0, 0] = "irregular"  # a string array of '' would cut this to 'i'
    assert none[0, 0] == "irregular"


def test_float32_inputs_give_the_float64_fit():
    rng = np.random.default_rng(4)
    x = np.linspace(1.3, 3.9, 11).astype(np.float32)
    y = (17.378 * x - 30.418 + rng.standard_normal(11)).astype(np.float32)
    e = (0.5 + rng.random(11)).astype(np.float32)
    for yerr in (None, e):
        f = M.fit_line(x, y, yerr)
        g = M.fit_line(x.astype(float), y.astype(float), None if yerr is None else e.astype(float))
        assert f == g
        xs = np.array([1.1, 2.2, 3.3], dtype=np.float32)
        np.testing.assert_array_equal(f.band(xs), g.band(xs.astype(float)))


@pytest.mark.parametrize("yerr", [None, [0.1, 0.1, 0.1], [10.0, 10.0, 10.0]],
                         ids=["unweighted", "scatter-above-bars", "scatter-below-bars"])
def test_three_points_have_one_degree_of_freedom(yerr):
    x = np.array([1.0, 2.0, 4.0])
    y = np.array([1.0, 3.0, 4.0])
    f = M.fit_line(x, y, yerr)
    if yerr is None:
        r = st.linregress(x, y)
        assert f.chi2_red == pytest.approx(np.sum((y - r.slope * x - r.intercept) ** 2) / 1, rel=1e-12)
        assert f.slope_err == pytest.approx(r.stderr, rel=1e-10)
        assert f.intercept_err == pytest.approx(r.intercept_stderr, rel=1e-10)
    else:
        m, b, sm, sb, cov, chi2 = weighted_reference(x, y, np.asarray(yerr))
        assert f.chi2_red == pytest.approx(chi2, rel=1e-12)
        assert (f.slope_err, f.intercept_err, f.cov) == (pytest.approx(sm, rel=1e-10),
                                                         pytest.approx(sb, rel=1e-10),
                                                         pytest.approx(cov, rel=1e-10))


def test_two_part_of_a_two_bead_column():
    z = column([0.125])
    assert M.two_part_profile(z, skip_bottom=0).n_solid == 2
    assert M.two_part_profile(z).n_solid == 0


def test_two_part_of_float32_profiles_is_computed_in_float64():
    z = column([1.0, 0.1, 0.2, 0.3, 0.7, 0.9]).astype(np.float32)
    s = np.array([3.0, 0.1, 0.2, 0.3, 0.4, 0.6, 0.7], dtype=np.float32)
    tp = M.two_part_profile(z, s)
    gaps = np.diff(z.astype(float)) - 1.0
    assert tp.n_solid == 4
    assert tp.solid_gap_mean == float(np.mean(gaps[1:4])) and tp.upper_gap_mean == float(np.mean(gaps[4:]))
    assert tp.sigma_ratio == float(np.float64(s[-1]) / np.mean(s[1:5].astype(float)))


def test_sigma_ratio_is_top_over_the_solid_mean():
    z = column([1.0, 0.0, 0.0, 1.0, 1.0])
    assert M.two_part_profile(z, [9.0, 0.5, 0.5, 0.5, 1.0, 2.0]).sigma_ratio == 4.0
    tp = M.two_part_profile(z, [9.0, 0.0, 0.0, 0.0, 1.0, 2.0])  # a solid part that does not move
    assert math.isnan(tp.sigma_ratio)


def test_degenerate_profiles_raise_no_numpy_warnings():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        M.two_part_profile(column([1.0, 1.0, 1.0]), np.ones(4))  # no solid part
        M.two_part_profile(column([1.0, 0.0, 0.0]), np.ones(4))  # nothing above it
        M.two_part_profile([0.5])


def test_onset_with_integer_flags_and_repeated_x():
    """Flags as 0/1 (a CSV column) are booleans; a False at x_yes itself is neither below nor above."""
    assert M.onset([1, 2, 3, 4], [0, 0, 1, 1]) == (3.0, 2.0, True, 2.5)
    assert M.onset([1.0, 2.0, 2.0, 3.0], [False, True, False, True]) == (2.0, 1.0, True, 1.5)


# --------------------------------------------------------------------------- neighbour_upper


def brute_neighbour_upper(beta, err, size, n_sigma):
    """max over the size x size neighbours (centre excluded, inside the grid) of beta + k err."""
    beta, err = np.asarray(beta, float), np.nan_to_num(np.asarray(err, float), nan=0.0)
    h = size // 2
    out = np.full(beta.shape, -np.inf)
    for i in range(beta.shape[0]):
        for j in range(beta.shape[1]):
            for di in range(-h, h + 1):
                for dj in range(-h, h + 1):
                    ii, jj = i + di, j + dj
                    if (di, dj) == (0, 0) or not (0 <= ii < beta.shape[0] and 0 <= jj < beta.shape[1]):
                        continue
                    v = beta[ii, jj] + n_sigma * err[ii, jj] if np.isfinite(beta[ii, jj]) else np.inf
                    out[i, j] = max(out[i, j], v)
    return out


@pytest.mark.parametrize("size,n_sigma", [(3, 1.0), (3, 2.5), (5, 1.0)])
def test_neighbour_upper_against_brute_force(size, n_sigma):
    rng = np.random.default_rng(size)
    beta = rng.normal(0.02, 0.01, (6, 7))
    err = rng.uniform(0, 0.005, (6, 7))
    beta[2, 3] = np.nan
    err[4, 1] = np.nan
    np.testing.assert_array_equal(M.neighbour_upper(beta, err, size, n_sigma),
                                  brute_neighbour_upper(beta, err, size, n_sigma))
    bl, el = beta.tolist(), err.tolist()
    bl[2][3], el[4][1] = None, None  # None in lists (null in a table) is NaN
    np.testing.assert_array_equal(M.neighbour_upper(bl, el, size, n_sigma),
                                  brute_neighbour_upper(beta, err, size, n_sigma))


def test_neighbour_upper_defaults_and_a_lone_cell():
    beta = np.arange(25, dtype=float).reshape(5, 5) ** 1.5 % 7
    err = np.full((5, 5), 0.01)
    np.testing.assert_array_equal(M.neighbour_upper(beta, err), brute_neighbour_upper(beta, err, 3, 1.0))
    assert M.neighbour_upper(np.array([[0.5]]), np.array([[0.1]]))[0, 0] == -np.inf


# --------------------------------------------------------------------------- the exponential premise


def test_exp_fit_is_fit_beta_with_the_chi2_of_the_sampling_errors():
    rng = np.random.default_rng(11)
    z = np.arange(12) + 0.5 + 0.2 * rng.random(12)
    s = 0.05 * np.exp(0.3 * z + 0.03 * rng.standard_normal(12))
    se = s * (0.02 + 0.02 * rng.random(12))
    f = M.exp_fit(z, s, se)
    r = st.linregress(z[2:10], np.log(s[2:10]))
    assert f.beta == pytest.approx(r.slope, rel=1e-11) and f.intercept == pytest.approx(r.intercept, rel=1e-11)
    resid = (np.log(s[2:10]) - r.intercept - r.slope * z[2:10]) / (se[2:10] / s[2:10])
    chi2 = float(np.sum(resid**2))
    assert (f.n, f.dof) == (8, 6)
    assert f.chi2 == pytest.approx(chi2, rel=1e-9) and f.p == pytest.approx(st.chi2.sf(chi2, 6), rel=1e-8)
    assert f.chi2_red == pytest.approx(chi2 / 6, rel=1e-9)
    g = M.exp_fit(z, s, se, first=2, last_from_top=1)  # the fit range is passed on
    assert (g.n, g.dof) == (10, 8)
    rg = st.linregress(z[1:11], np.log(s[1:11]))
    chi2g = float(np.sum(((np.log(s[1:11]) - rg.intercept - rg.slope * z[1:11]) / (se[1:11] / s[1:11])) ** 2))
    assert g.chi2 == pytest.approx(chi2g, rel=1e-9)
    assert g.beta == pytest.approx(st.linregress(z[1:11], np.log(s[1:11])).slope, rel=1e-11)


def test_exp_fit_p_is_uniform_for_exact_exponentials_with_the_stated_errors():
    """With ln sigma_i scattered by exactly its stated error, chi2 follows chi2_6: P(p < 0.1) = 10 %."""
    ps = []
    for seed in range(1000):
        rng = np.random.default_rng(seed)
        z = np.arange(10) + 0.5
        rel = 0.05
        s = 0.05 * np.exp(0.3 * z + rel * rng.standard_normal(10))
        ps.append(M.exp_fit(z, s, rel * s).p)
    assert np.mean(np.array(ps) < 0.1) == pytest.approx(0.1, abs=0.03)
    assert np.mean(np.array(ps) < 0.5) == pytest.approx(0.5, abs=0.05)


def test_exp_fit_without_usable_errors_has_no_chi2():
    z = np.arange(10) + 0.5
    s = 0.05 * np.exp(0.3 * z + 0.01 * np.sin(7 * z))  # not exact: residuals are not 0
    ref = fit_beta_of(z, s)
    se_none = [0.01] * 10
    se_none[5] = None  # a bead without an error (null in a table)
    for se in (np.zeros(10), np.where(np.arange(10) == 4, 0.0, 0.01), np.full(10, np.nan),
               np.where(np.arange(10) == 4, -1.0, 0.01), se_none):
        f = M.exp_fit(z, s, se)
        assert (f.beta, f.intercept, f.n) == (ref.beta, ref.intercept, ref.n)
        assert math.isnan(f.chi2) and math.isnan(f.p)
    seven = M.exp_fit(z[:7], s[:7], 0.01 * s[:7])  # three beads in the fit: one degree of freedom
    assert seven.dof == 1 and math.isfinite(seven.chi2) and seven.chi2_red == seven.chi2
    six = M.exp_fit(z[:6], s[:6], 0.01 * s[:6])  # two beads in the fit: no degree of freedom
    assert (six.n, six.dof) == (2, 0) and math.isnan(six.chi2) and math.isnan(six.chi2_red)
    se = np.full(10, 0.01)
    se[[0, 9]] = np.nan  # outside the fit range: irrelevant
    assert math.isfinite(M.exp_fit(z, s, se).chi2)
    from analysis.errors import FitError
    with pytest.raises(FitError):
        M.exp_fit(z[:5], s[:5], s[:5])


def test_profile_chi2_against_the_formula():
    rng = np.random.default_rng(12)
    a, b = rng.random(9), rng.random(9)
    ea, eb = 0.05 + 0.1 * rng.random(9), 0.05 + 0.1 * rng.random(9)
    c = M.profile_chi2(a, ea, b, eb)
    zz = (a - b) / np.sqrt(ea**2 + eb**2)
    assert c.chi2 == pytest.approx(np.sum(zz**2), rel=1e-12) and c.dof == 9
    assert c.p == pytest.approx(st.chi2.sf(np.sum(zz**2), 9), rel=1e-10)
    k = int(np.argmax(np.abs(zz)))
    assert c.worst_bead == k + 1 and c.worst_z == pytest.approx(zz[k], rel=1e-12)
    d = M.profile_chi2(b, eb, a, ea)
    assert d.worst_z == pytest.approx(-zz[k], rel=1e-12)  # signed: first minus second


def test_profile_chi2_of_lists_with_missing_values():
    c = M.profile_chi2([1.0, None, 2.0], [0.1, 0.1, 0.1], [1.0, 1.0, 2.0], [0.1, None, 0.1])
    assert math.isnan(c.chi2) and c.dof == 3
    d = M.profile_chi2([1.0, 1.5], [0.3, 0.4], [1.0, 1.0], [0.4, 0.3])  # plain lists
    assert d.chi2 == pytest.approx(0.25 / 0.25) and d.worst_bead == 2


def test_half_slopes():
    z = np.arange(12) + 0.5
    lo, hi = M.half_slopes(z, 0.05 * np.exp(0.3 * z))
    assert lo == pytest.approx(0.3, rel=1e-10) and hi == pytest.approx(0.3, rel=1e-10)
    rng = np.random.default_rng(13)
    s = 0.05 * np.exp(0.3 * z + 0.2 * rng.standard_normal(12))
    lo, hi = M.half_slopes(z, s)  # beads 3..10: lower 3..6, upper 7..10
    y = np.log(s)
    assert lo == pytest.approx(st.linregress(z[2:6], y[2:6]).slope, rel=1e-9)
    assert hi == pytest.approx(st.linregress(z[6:10], y[6:10]).slope, rel=1e-9)
    lo, hi = M.half_slopes(z[:11], s[:11])  # beads 3..9, seven: the middle bead 6 in both halves
    assert lo == pytest.approx(st.linregress(z[2:6], y[2:6]).slope, rel=1e-9)
    assert hi == pytest.approx(st.linregress(z[5:9], y[5:9]).slope, rel=1e-9)
    lo, hi = M.half_slopes(z, s, first=1, last_from_top=0)  # all 12 beads
    assert lo == pytest.approx(st.linregress(z[:6], y[:6]).slope, rel=1e-9)
    assert hi == pytest.approx(st.linregress(z[6:], y[6:]).slope, rel=1e-9)
    lo, hi = M.half_slopes(z[:8], s[:8])  # beads 3..6, four: two per half
    assert hi == pytest.approx(st.linregress(z[4:6], y[4:6]).slope, rel=1e-9)
    assert math.isfinite(lo)
    # slower growth higher up: beta_upper < beta_lower
    bent = 0.05 * np.exp(np.where(z < 6, 0.4 * z, 2.4 + 0.1 * (z - 6)))
    lo, hi = M.half_slopes(z, bent)
    assert hi < lo


@pytest.mark.parametrize("case", ["too-few", "zero", "negative", "nan-sigma", "nan-z", "inf-z"])
def test_half_slopes_undefined(case):
    z = np.arange(10) + 0.5
    s = 0.05 * np.exp(0.3 * z)
    if case == "too-few":
        z, s = z[:6], s[:6]  # beads 3, 4: one per half
    elif case == "zero":
        s[4] = 0.0
    elif case == "negative":
        s[4] = -0.1
    elif case == "nan-sigma":
        s[4] = np.nan
    elif case == "nan-z":
        z = z.copy()
        z[4] = np.nan
    else:
        z = z.copy()
        z[7] = np.inf
    lo, hi = M.half_slopes(z, s)
    assert math.isnan(lo) and math.isnan(hi)
    s_ok = 0.05 * np.exp(0.3 * (np.arange(10) + 0.5))
    s_ok[[0, 9]] = 0.0  # outside beads 3..N-2: irrelevant
    assert math.isfinite(M.half_slopes(np.arange(10) + 0.5, s_ok)[0])


def test_profile_chi2_refuses_different_lengths_and_flags_unusable_errors():
    with pytest.raises(ValueError, match=r"^profiles of different lengths: 3 and 4 beads$"):
        M.profile_chi2(np.ones(3), np.ones(3), np.ones(4), np.ones(4))
    with pytest.raises(ValueError, match=r"^profiles of different lengths: 0 and 0 beads$"):
        M.profile_chi2([], [], [], [])
    for ea, b in ((np.zeros(4), np.ones(4)), (np.full(4, np.nan), np.ones(4)),
                  (np.ones(4), np.array([1.0, np.nan, 1.0, 1.0])), (-np.ones(4) * 0.0, np.ones(4))):
        c = M.profile_chi2(np.ones(4) * 2, ea, b, np.zeros(4))
        assert math.isnan(c.chi2) and math.isnan(c.p) and math.isnan(c.worst_z)
        assert (c.dof, c.worst_bead) == (4, 0)


def test_float32_profiles_give_the_float64_premise_tests():
    """Profiles from float32 frames are tested in float64 (exp_fit, half_slopes, profile_chi2)."""
    rng = np.random.default_rng(14)
    z = (np.arange(12) + 20.5 + 0.3 * rng.random(12)).astype(np.float32)
    s = (0.05 * np.exp(0.3 * z.astype(float) + 0.05 * rng.standard_normal(12))).astype(np.float32)
    se = (s * 0.03).astype(np.float32)
    z64, s64, se64 = z.astype(float), s.astype(float), se.astype(float)
    assert M.exp_fit(z, s, se) == M.exp_fit(z64, s64, se64)
    assert M.half_slopes(z, s) == M.half_slopes(z64, s64)
    t = (s * 1.01).astype(np.float32)
    assert M.profile_chi2(s, se, t, se) == M.profile_chi2(s64, se64, t.astype(float), se64)


@pytest.mark.parametrize("where", range(4))
def test_profile_chi2_with_none_in_any_one_argument(where):
    args = [[1.0, 1.5, 2.0], [0.1, 0.1, 0.1], [1.0, 1.2, 2.0], [0.1, 0.1, 0.1]]
    args[where][1] = None
    c = M.profile_chi2(*args)
    assert math.isnan(c.chi2) and math.isnan(c.p) and (c.dof, c.worst_bead) == (3, 0)


# --------------------------------------------------------------------------- the exponential premise as a model comparison


def _profile_with(curv, N=10, rel_err=0.01, seed=0, noise=True):
    """ln sigma_i = ln 0.05 + 0.3 z + curv (z - 5)^2, scattered by its sampling error rel_err."""
    rng = np.random.default_rng(seed)
    z = np.arange(N) + 0.5
    y = np.log(0.05) + 0.3 * z + curv * (z - 5.0) ** 2 + (rel_err * rng.standard_normal(N) if noise else 0.0)
    s = np.exp(y)
    return z, s, rel_err * s


def test_an_exponential_profile_is_preferred_and_a_curved_one_rejected():
    z, s, se = _profile_with(0.0, noise=False)
    mc = M.compare_models(z, s, se)
    assert mc.status == M.EXP_PREFERRED and mc.delta_chi2 == pytest.approx(0.0, abs=1e-12) and mc.n == 6
    z, s, se = _profile_with(-0.02, noise=False)  # growth slows with height, errors 1 %
    mc = M.compare_models(z, s, se)
    assert mc.status == M.EXP_REJECTED and mc.curvature == pytest.approx(-0.02, rel=1e-9)
    # delta chi2 is chi2_lin - chi2_quad, computed here from numpy's weighted polyfit
    x = z[2:8] - z[2:8].mean()
    y, w = np.log(s[2:8]), 1 / 0.01
    c1 = np.sum(((y - np.polyval(np.polyfit(x, y, 1), x)) * w) ** 2)
    assert mc.delta_chi2 == pytest.approx(c1, rel=1e-9) and mc.delta_aic == pytest.approx(c1 - 2, rel=1e-9)


def test_the_rule_between_preferred_curved_and_rejected():
    """Delta chi2 <= 2: preferred (AIC); 2 < delta chi2 <= 6.63 (chi2_1 at 99 %): curved; above: rejected."""
    assert M.REJECT_DCHI2 == pytest.approx(st.chi2.ppf(0.99, 1), rel=1e-12)
    z, s0, _ = _profile_with(0.0, noise=False)
    x = z - 5.0
    # a pure quadratic bump of amplitude c in ln sigma gives delta chi2 = (c / err)^2 * sum of the
    # squared residual of (x^2) about a line over beads 3..8: scale c to hit chosen values
    xx = x[2:8]
    r = xx**2 - np.polyval(np.polyfit(xx, xx**2, 1), xx)
    unit = float(np.sum(r**2))
    for target, status in ((1.5, M.EXP_PREFERRED), (4.0, M.EXP_CURVED), (7.0, M.EXP_REJECTED)):
        c = math.sqrt(target / unit) * 0.01
        s = s0 * np.exp(c * x**2)
        mc = M.compare_models(z, s, 0.01 * s)
        assert mc.delta_chi2 == pytest.approx(target, rel=1e-6) and mc.status == status


def test_a_rigid_block_is_neither_exponential_nor_rejected():
    z = np.arange(10) + 0.5
    s = np.full(10, 0.3) * (1 + 1e-13 * np.random.default_rng(1).standard_normal(10))
    mc = M.compare_models(z, s, np.full(10, 1e-15))
    assert mc.status == M.EXP_RIGID and math.isnan(mc.delta_chi2)


def test_no_comparison_without_errors_or_beads():
    z, s, se = _profile_with(0.0)
    assert M.compare_models(z, s, np.full(10, np.nan)).status == M.EXP_NONE
    assert M.compare_models(z, s, np.zeros(10)).status == M.EXP_NONE
    assert M.compare_models(z[:7], s[:7], se[:7]).status == M.EXP_NONE  # 3 beads: no quadratic with a dof
    s2 = s.copy()
    s2[4] = 0.0
    assert M.compare_models(z, s2, se).status == M.EXP_NONE
