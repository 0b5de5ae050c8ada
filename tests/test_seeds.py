"""Seed ensembles: a maps grid with several seeds (config, schema, the where: band) and the rule
that combines the runs of one (omega, a) cell before maxima and lines (analysis.map_tables.
combine_seeds).  Synthetic tables only, no solver runs."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from scipy import stats as _st

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from campaign_fixture import _row, campaign_tables  # noqa: E402
from wfhelpers import REPO  # noqa: E402

from analysis import campaign as C  # noqa: E402
from analysis import maps as M  # noqa: E402
from analysis import map_tables as T  # noqa: E402
from analysis import verdicts as V  # noqa: E402
from analysis.errors import SceneError  # noqa: E402

SCHEMA = REPO / "workflow" / "schemas" / "config.schema.yaml"
SLICE = "N~8_e~0.95_e_wall~0.95"


def cfg(*grids):
    base = {"transient": 1, "measure": 2, "samples_per_period": 10}
    return {"campaign": "t", "base": base, "grids": list(grids)}


# --------------------------------------------------------------------------- config


def test_where_band_keeps_the_cells_inside_it_bounds_inclusive():
    g = {"name": "s", "use": ["maps"], "N": 8, "omega": [1.0, 1.1, 1.2], "a": [1.5, 2.0, 2.5],
         "where": {"Gamma": {"min": 2.0, "max": 2.5}}, "initial": "random", "seed": [1, 2]}
    camp = C.load_campaign(cfg(g), SCHEMA)
    cells = {(r.scene.omega, r.scene.a) for r in camp.rows}
    want = {(w, a) for w in (1.0, 1.1, 1.2) for a in (1.5, 2.0, 2.5) if 2.0 - 1e-12 <= a * w * w <= 2.5 + 1e-12}
    assert cells == want and (1.0, 2.0) in cells and (1.0, 2.5) in cells  # both bounds kept
    assert len(camp.rows) == 2 * len(want)
    assert all(r.scene.initial == "random" and "initial~random" in r.scene_id for r in camp.rows)
    # a bound written as the value of a grid point keeps it (2.0 * 1.1**2 = 2.4200000000000004)
    g3 = dict(g, where={"Gamma": {"min": 2.42, "max": 2.42}})
    assert {(r.scene.omega, r.scene.a) for r in C.load_campaign(cfg(g3), SCHEMA).rows} == {(1.1, 2.0)}
    # a_omega and one-sided bounds
    g2 = dict(g, where={"a_omega": {"max": 2.0}})
    assert {(r.scene.omega, r.scene.a) for r in C.load_campaign(cfg(g2), SCHEMA).rows} == \
        {(w, a) for w in (1.0, 1.1, 1.2) for a in (1.5, 2.0, 2.5) if a * w <= 2.0 + 1e-12}


def test_default_campaign_has_seed_ensembles_on_a_strip_only():
    import yaml

    camp = C.load_campaign(yaml.safe_load((REPO / "config.yaml").read_text()), SCHEMA)
    seeds = camp.rows_of("maps_seeds")
    maps = camp.rows_of("maps")
    assert seeds and all(r.scene.initial == "random" for r in seeds)
    per_cell: dict = {}
    for r in seeds:
        per_cell.setdefault((r.scene.N, r.scene.omega, r.scene.a), set()).add(r.scene.seed)
    assert min(len(v) for v in per_cell.values()) >= 2
    assert len(per_cell) < len(maps)  # a strip, not everywhere
    assert set(per_cell) <= {(r.scene.N, r.scene.omega, r.scene.a) for r in maps}  # on the map's cells


def _assert_grid_refused(key: str, **extra) -> None:
    g = {"name": "s", "use": ["maps"], "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5], **extra}
    with pytest.raises(SceneError) as info:
        C.load_campaign(cfg(g), SCHEMA)
    msg = str(info.value)
    assert key in msg and "allowed" in msg, msg


@pytest.mark.parametrize("where, key", [
    ({"Gamma": {"min": 3.0, "max": 2.0}}, "grids[0].where.Gamma"),
    ({"Gamma": {"min": "low"}}, "grids[0].where.Gamma.min"),
    ({"Gamma": {}}, "grids[0].where.Gamma"),
    ({"Gamma": {"min": 1, "top": 2}}, "grids[0].where.Gamma.top"),
    ({"speed": {"min": 1}}, "grids[0].where.speed"),
    ({}, "grids[0].where"),
    ({"Gamma": {"min": 100.0}}, "grids[0].where"),  # keeps no point
    ({"Gamma": {"min": float("nan")}}, "grids[0].where.Gamma.min"),
])
def test_bad_bands_are_refused_naming_the_key(where, key):
    _assert_grid_refused(key, where=where)


@pytest.mark.parametrize("seed, key", [
    ([1, 2], "grids[0].seed"),                              # touching: copies, not samples
    ({"start": 1, "stop": 3, "step": 1}, "grids[0].seed"),
    ([1, -2], "grids[0].seed"),
    ([1, 2.5], "grids[0].seed"),
    ({"start": 1, "stop": 3, "step": 0}, "grids[0].seed"),
])
def test_bad_seed_ensembles_are_refused_naming_the_key(seed, key):
    _assert_grid_refused(key, seed=seed)


def test_seeds_of_a_random_start_and_of_a_non_map_grid_are_accepted():
    g = {"name": "s", "use": ["maps"], "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5], "seed": [1, 2],
         "initial": "random"}
    assert len(C.load_campaign(cfg(g), SCHEMA).rows) == 8
    g = {"name": "s", "N": 8, "omega": 1.0, "a": 2.0, "seed": [1, 2]}  # not combined: allowed as before
    assert len(C.load_campaign(cfg(g), SCHEMA).rows) == 2


def test_the_cli_refuses_a_bad_band_with_one_line(tmp_path):
    import subprocess

    import yaml

    g = {"name": "s", "use": ["maps"], "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5],
         "where": {"Gamma": {"min": 3, "max": 1}}}
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(cfg(g)))
    r = subprocess.run([sys.executable, "-m", "analysis.campaign", str(p)], capture_output=True, text=True,
                       cwd=REPO)
    assert r.returncode != 0
    assert "grids[0].where.Gamma" in r.stderr + r.stdout and "Traceback" not in r.stderr


# --------------------------------------------------------------------------- combining seeds


def _cell(w, a, seed, beta, err, initial="random", status="ok", regime="irregular", N=8, grids="maps"):
    sid = f"reference/N~{N}_e~0.95_e_wall~0.95/omega~{w:g}_a~{a:g}_seed~{seed}" + (
        "_initial~random" if initial == "random" else "")
    return _row(sid, grids, N, w, a, status=status, regime=regime, beta=beta, beta_err=err / 2,
                beta_total_err=err, seed=seed, initial=initial)


def test_a_single_run_cell_keeps_its_numbers_exactly():
    scenes, profiles = campaign_tables()
    scenes = scenes.assign(initial="touching")
    for sl in (SLICE, "N~10_e~0.95_e_wall~0.95"):
        tab = T.map_table(scenes, profiles, sl, grids=["maps"])
        raw = T.slice_table(scenes, sl, ["maps"]).set_index("scene_id")
        assert (tab["n_runs"] == 1).all()
        for _, r in tab.iterrows():
            src = raw.loc[r["scene_id"]]
            for c in ("beta", "beta_err", "beta_total_err"):
                assert (r[c] == src[c]) or (np.isnan(r[c]) and np.isnan(src[c])), (c, r[c], src[c])
            assert r["regime"] == src["regime"] or src["status"] != "ok"
        # the maxima are those of the raw grid (today's rule, nothing combined)
        g = M.to_grid(T.slice_table(scenes, sl, ["maps"]))
        is_max, _ = M.local_maxima(g.beta, g.err)
        assert sorted(tab.loc[tab["is_max"], "scene_id"]) == sorted(g.scene_id[is_max])
        assert tab["is_max"].sum() >= 1  # the fixture's maximum is there


def test_seed_mean_and_the_stated_error():
    rows = [_cell(1.0, 2.0, 1, 0.030, 0.004, initial="touching"),
            _cell(1.0, 2.0, 1, 0.034, 0.002), _cell(1.0, 2.0, 2, 0.026, 0.003)]
    out = T.combine_seeds(pd.DataFrame(rows))
    assert len(out) == 1
    r = out.iloc[0]
    b = np.array([0.030, 0.034, 0.026])
    prop = math.sqrt(0.004**2 + 0.002**2 + 0.003**2) / 3
    t2 = _st.t.ppf(_st.norm.cdf(1.0), 2)  # the scatter of 3 seeds: Student's t of 2 degrees of freedom
    sem = t2 * np.std(b, ddof=1) / math.sqrt(3)
    assert r["beta"] == pytest.approx(b.mean(), rel=1e-12)
    assert r["beta_prop_err"] == pytest.approx(prop, rel=1e-12)
    assert r["beta_seed_sem"] == pytest.approx(sem, rel=1e-12)
    assert r["beta_total_err"] == pytest.approx(max(prop, sem), rel=1e-12)
    assert r["beta_err"] == pytest.approx(math.sqrt(0.002**2 + 0.001**2 + 0.0015**2) / 3, rel=1e-12)
    assert (r["n_runs"], r["n_seeds"]) == (3, 3)
    assert r["scene_id"].endswith("seed~1")  # the touching run names the cell
    # scatter larger than the runs' errors: the scatter wins
    rows = [_cell(1.0, 2.0, s, beta, 1e-4) for s, beta in ((1, 0.02), (2, 0.03), (3, 0.04))]
    r = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert r["beta_total_err"] == pytest.approx(t2 * 0.01 / math.sqrt(3), rel=1e-12)


def test_failed_runs_are_left_out_and_copies_of_a_touching_run_count_once():
    rows = [_cell(1.0, 2.0, 1, 0.030, 0.004, initial="touching"),
            _cell(1.0, 2.0, 7, 0.030, 0.004, initial="touching"),  # the same touching column again
            _cell(1.0, 2.0, 1, 0.020, 0.004, status="failed"),
            _cell(1.0, 2.0, 2, 0.040, 0.004, regime="T"), _cell(1.0, 2.0, 3, 0.050, 0.004, regime="T")]
    r = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert (r["n_runs"], r["n_seeds"]) == (4, 3)
    assert r["beta"] == pytest.approx(0.04, rel=1e-12)
    assert r["regime"] == "T" and r["regime_share"] == pytest.approx(2 / 3)
    assert r["status"] == "ok"
    # every run failed: the cell failed, no beta
    rows = [_cell(1.0, 2.0, s, 0.02, 0.004, status="failed") for s in (1, 2)]
    r = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert r["status"] == "failed" and not np.isfinite(r["beta"])


def _ensemble_map(n_seeds, noise, rng):
    """A 5 x 5 slice with a true peak at the centre (beta 0.030 against 0.026 around it); every run
    has error `noise` and is off by Gaussian noise of that size."""
    rows = []
    omegas, amps = [0.9, 1.0, 1.1, 1.2, 1.3], [2.0, 2.5, 3.0, 3.5, 4.0]
    for i, a in enumerate(amps):
        for j, w in enumerate(omegas):
            true = 0.030 if (i, j) == (2, 2) else 0.026
            for s in range(1, n_seeds + 1):
                rows.append(_cell(w, a, s, true + noise * rng.standard_normal(), noise))
    return pd.DataFrame(rows)


def test_a_maximum_that_is_significant_only_after_averaging():
    rng = np.random.default_rng(3)
    noise = 0.002  # the peak stands 2 errors above its neighbours: needs > 2 (1 sigma each side)
    many = _ensemble_map(16, noise, rng)
    one = many[many["seed"] == 1]  # the first seed alone
    t1 = T.map_table(one, None, SLICE)
    t16 = T.map_table(many, None, SLICE)
    centre = (t16["omega"] == 1.1) & (t16["a"] == 3.0)
    assert not t1.loc[(t1["omega"] == 1.1) & (t1["a"] == 3.0), "is_max"].item()
    assert not t1["counted"].any()
    assert t16.loc[centre, "is_max"].item() and t16["counted"].sum() == 1
    assert t16.loc[centre, "counted"].item()
    assert (t16["n_seeds"] == 16).all()
    err = t16["beta_total_err"]  # fell by about sqrt(16): never below the runs' own noise / 4
    assert (err >= noise / 4 * (1 - 1e-12)).all() and (err < noise / 2.5).all()
    # and the counted maximum is what the Fig. 9 table and the verdicts read
    mx = T.maxima_table([t16])
    assert len(mx) == 1 and mx["n_seeds"].iloc[0] == 16
    rows = V.maxima_claims(mx, Ns=[8])
    assert rows[0]["id"] == "maxima_curve_N8" and "1 maxima" in rows[0]["ours"]


def test_seed_scatter_alone_does_not_make_a_maximum_significant():
    """Runs whose own error is tiny but whose seeds disagree: the scatter is the error."""
    rows = []
    for i, a in enumerate([2.0, 2.5, 3.0]):
        for j, w in enumerate([1.0, 1.1, 1.2]):
            for s, d in ((1, -0.01), (2, 0.0), (3, 0.01)):
                bump = 0.004 if (i, j) == (1, 1) else 0.0
                rows.append(_cell(w, a, s, 0.03 + bump + d, 1e-5))
    tab = T.map_table(pd.DataFrame(rows), None, SLICE)
    assert tab["is_max_by_value"].sum() == 1
    assert not tab["is_max"].any()  # with the runs' own errors (1e-5 / sqrt 3) it would be


def test_maxima_claims_are_inconclusive_where_a_map_has_none():
    rows = V.maxima_claims(pd.DataFrame(columns=T.MAP_COLUMNS), Ns=[10, 12])
    ids = [r["id"] for r in rows]
    assert ids == ["maxima_curve_N10", "maxima_curve_N12"]
    assert all(r["verdict"] == "inconclusive" and r["ours"].startswith("0 maxima") for r in rows)
    assert all(T.SEED_RULE in r["rule"] for r in rows)


def test_fit_quality_and_the_exponential_verdict_take_one_run_per_cell():
    """The premise of exp(beta z) is a property of a profile's shape: a cell of many seeds keeps
    its representative run's fit quality, and the verdict counts cells, not seeds."""
    scenes, profiles = campaign_tables()
    scenes = scenes.assign(initial="touching")
    base = T.map_table(scenes, profiles, SLICE, grids=["maps"])
    cell = scenes[(scenes["N"] == 8) & (scenes["omega"] == 1.0) & (scenes["a"] == 2.5)].iloc[0]
    extra = pd.DataFrame([dict(cell, scene_id=cell["scene_id"] + f"_s{s}_initial~random", seed=s, initial="random",
                               beta=cell["beta"] * f, beta_err=cell["beta_err"] * 3)
                          for s, f in ((2, 0.9), (3, 1.1))])
    more = pd.concat([scenes, extra], ignore_index=True)
    tab = T.map_table(more, profiles, SLICE, grids=["maps"])
    cols = ["fit_rel_err", "exp_chi2", "exp_p", "beta_lower", "beta_upper", "exp_model", "exp_delta_chi2"]
    pd.testing.assert_frame_equal(tab[cols], base[cols])
    i = (tab["omega"] == 1.0) & (tab["a"] == 2.5)
    assert tab.loc[i, "n_seeds"].item() == 3 and tab.loc[i, "beta_err"].item() != base.loc[i, "beta_err"].item()
    rows = {r["id"]: r for r in V.exponential_claims(more[more["status"] == "ok"], tab)}
    compared = tab.loc[tab["status"] == "ok", "exp_model"].isin([M.EXP_PREFERRED, M.EXP_CURVED, M.EXP_REJECTED])
    assert f"of {int(compared.sum())} map cells" in rows["exponential"]["ours"]


# --------------------------------------------------------------------------- the verdict rules the ensembles feed


def test_spearman_p_is_exact_for_few_maxima():
    from scipy import stats

    rho, p = V.spearman([0.9, 1.0, 1.1, 1.2], [4.0, 3.0, 2.0, 1.0])
    assert rho == pytest.approx(-1.0) and p == pytest.approx(2 / 24)  # orderings as extreme: 2 of 4!
    rho, p = V.spearman([1, 2, 3, 4, 5], [5, 4, 3, 2, 1])
    assert p == pytest.approx(2 / 120)
    x = np.arange(10.0)
    y = x[::-1].copy()
    y[[0, 1]] = y[[1, 0]]
    assert V.spearman(x, y) == pytest.approx(tuple(stats.spearmanr(x, y)))  # n > 8: scipy's


def test_four_falling_maxima_are_not_yet_a_curve_but_eight_are():
    def mx(n):
        w = np.linspace(0.9, 1.2, n)
        return pd.DataFrame(dict(N=10, omega=w, a=4.0 - 2 * w, a_omega=w * (4.0 - 2 * w), n_seeds=1))
    assert V.maxima_claims(mx(4))[0]["verdict"] == "inconclusive"  # exact p = 1/12
    assert V.maxima_claims(mx(5))[0]["verdict"] == "agrees"        # exact p = 1/60


def _fits(slope, slope_err, n=5):
    return pd.DataFrame([dict(x="a_omega", group="branch f/2", n=n, slope=slope, slope_err=slope_err,
                              intercept=-30.0, intercept_err=5.0, x_intercept=30.0 / slope,
                              x_intercept_err=0.2, chi2_red=1.0, weighted=True, cov=0.0)])


def test_a_line_with_a_slope_not_distinguishable_from_zero_tests_nothing():
    rows = {r["id"]: r for r in V.lambda_line_claims(_fits(60.0, 110.0))}
    assert rows["lambda_line"]["verdict"] == rows["aomega_c"]["verdict"] == "inconclusive"
    assert "not distinguishable from 0" in rows["lambda_line"]["ours"]
    assert V.FLAT_RULE in rows["lambda_line"]["rule"]
    rows = {r["id"]: r for r in V.lambda_line_claims(_fits(17.0, 2.0))}
    assert rows["lambda_line"]["verdict"] == "agrees"
    rows = {r["id"]: r for r in V.lambda_line_claims(_fits(60.0, 10.0))}
    assert rows["lambda_line"]["verdict"] == "differs"


def test_a_rigid_column_is_no_counted_maximum():
    """beta ~ 1e-6 over neighbours of 1e-15 (a periodic column whose sigma is constant) stands
    above its neighbours but has no wavelength: it is not counted (Fig. 9)."""
    rows = []
    for w in (0.9, 1.0, 1.1):
        for a in (1.0, 1.2, 1.4):
            b = 1e-6 if (w, a) == (1.0, 1.2) else 1e-15
            rows.append(_cell(w, a, 1, b, 1e-8 if b > 1e-9 else 1e-17, initial="touching", regime="T"))
    tab = T.map_table(pd.DataFrame(rows), None, SLICE)
    c = (tab["omega"] == 1.0) & (tab["a"] == 1.2)
    assert tab.loc[c, "above_errors"].item() and not tab.loc[c, "on_edge"].item()
    assert not tab["counted"].any() and not tab["is_max"].any()


def test_the_scatter_claim_uses_the_maxima_only_where_they_determine_the_lines():
    def fits(maxima_slope_err):
        rows = []
        for x, sc_max, sc_all in (("a", 0.10, 0.40), ("a_omega", 0.12, 0.30)):
            rows.append(dict(x=x, group="all maxima", n=6, slope=60.0, slope_err=maxima_slope_err, intercept=0.0,
                             intercept_err=1.0, rel_scatter=sc_max))
            rows.append(dict(x=x, group=T.ALL_CELLS, n=900, slope=150.0, slope_err=2.0, intercept=-90.0,
                             intercept_err=5.0, rel_scatter=sc_all))
        return pd.DataFrame(rows)
    flat = V.lambda_scatter_claims(fits(110.0))[0]
    assert flat["verdict"] == "agrees" and "900 points" in flat["ours"]   # every map cell
    steep = V.lambda_scatter_claims(fits(10.0))[0]
    assert steep["verdict"] == "differs" and "6 points" in steep["ours"]  # the maxima
