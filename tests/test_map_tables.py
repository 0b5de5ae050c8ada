"""The maps stage's tables (analysis.map_tables), function by function, on small hand-made tables.

Every expected value comes from the documented rule, computed here independently: lambda = 2 pi / beta
only where beta > 2 total errors, a maximum found by comparing a cell with each neighbour in a plain
loop, the nearest regular cell by brute-force distance, line fits against numpy.polyfit and
scipy.stats.linregress, exponential fits against numpy and scipy.stats.chi2.  No solver runs, no
Snakemake, no files but a few tiny CSVs in tmp_path."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from analysis import map_tables as T

SLICE = "N~8_e~0.95_e_wall~0.95"
TWO_PI = 2 * math.pi


def _run(sid, w, a, beta=0.02, err=0.002, *, N=8, e=0.95, e_wall=0.95, status="ok", regime="irregular",
         seed=1, initial="touching", solver="reference", grids="maps", beta_err=None, **extra):
    """One row of campaign.csv (the columns the maps stage reads)."""
    ok = status == "ok"
    row = dict(scene_id=sid, grids=grids, solver=solver, status=status, regime=regime if ok else None,
               beta=beta if ok else np.nan, beta_err=(err / 2 if beta_err is None else beta_err) if ok else np.nan,
               beta_total_err=err if ok else np.nan, N=N, e=e, e_wall=e_wall, omega=w, a=a, seed=seed,
               initial=initial, transient=10, measure=20, samples_per_period=10, plate_law="sin",
               wall_seconds=1.5, error=None if ok else "SimulationError: budget", lammps_kn=1e5,
               lammps_normal="hooke")
    row.update(extra)
    return row


def _profile(sid, N, beta, c=-3.0, rel_err=0.02, noise=None, order=None):
    """Profile rows: zbar_i = i - 0.5, sigma_i = exp(c + beta zbar_i) * (1 + noise_i)."""
    z = np.arange(1, N + 1) - 0.5
    s = np.exp(c + beta * z) * (1 + (np.zeros(N) if noise is None else np.asarray(noise)))
    rows = [dict(scene_id=sid, bead=i + 1, zbar=z[i], zbar_err=1e-3, sigma=s[i], sigma_err=rel_err * s[i])
            for i in range(N)]
    return [rows[i] for i in order] if order is not None else rows


def _nan_eq(x, y):
    return (x == y) or (x is None and y is None) or (
        isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y))


# --------------------------------------------------------------------------- reading


def test_read_table_skips_comments_and_gives_an_empty_frame_for_an_empty_file(tmp_path):
    p = tmp_path / "t.csv"
    p.write_text("# a note\nx,y\n1,2.5\n# inside\n3,4.5\n")
    df = T.read_table(p)
    assert list(df.columns) == ["x", "y"] and df["x"].tolist() == [1, 3] and df["y"].tolist() == [2.5, 4.5]
    (tmp_path / "e.csv").write_text("")
    empty = T.read_table(tmp_path / "e.csv")
    assert isinstance(empty, pd.DataFrame) and empty.empty


def _traj(tmp_path, name, rows, header=("scene a", "solver reference")):
    p = tmp_path / name
    lines = [f"# {h}" for h in header] + ["t,plate,z1,z2"] + [",".join(map(str, r)) for r in rows]
    p.write_text("\n".join(lines) + "\n")
    return p


def test_read_trajectory_joins_the_header_comments(tmp_path):
    p = _traj(tmp_path, "a.csv", [(0.0, 0.1, 0.5, 1.5), (0.1, 0.2, 0.6, 1.7)])
    note, df = T.read_trajectory(p)
    assert note == "scene a solver reference"
    assert list(df.columns) == ["t", "plate", "z1", "z2"] and len(df) == 2
    p = tmp_path / "f.csv"
    p.write_text("# failed run\n#nospace\nt,plate,z1\n")
    note, df = T.read_trajectory(p)
    assert note == "failed run" and df.empty


def test_trajectory_table_is_long_form_and_skips_failed_runs(tmp_path):
    a = _traj(tmp_path, "a.csv", [(0.0, 0.1, 0.5, 1.5), (0.1, 0.2, 0.6, 1.7)])
    f = tmp_path / "f.csv"
    f.write_text("# failed\nt,plate,z1,z2\n")
    b = _traj(tmp_path, "b.csv", [(0.0, 0.0, 0.4, 1.4)])
    out = T.trajectory_table([a, f, b], ["A", "F", "B"])
    assert list(out.columns) == ["label", "trajectory", "t", "plate", "bead", "z"]
    assert len(out) == 2 * 2 + 1 * 2  # samples x beads, the failed run left out
    assert set(out["label"]) == {"A", "B"} and set(out["trajectory"]) == {str(a), str(b)}
    sa = out[out["label"] == "A"]
    assert sorted(zip(sa["t"], sa["bead"], sa["z"])) == [(0.0, "z1", 0.5), (0.0, "z2", 1.5),
                                                          (0.1, "z1", 0.6), (0.1, "z2", 1.7)]
    assert sorted(sa["plate"]) == [0.1, 0.1, 0.2, 0.2]
    assert out["t"].dtype == float and out["z"].dtype == float  # a failed run's empty CSV adds no text column
    assert out.index.tolist() == [0, 1, 2, 3, 0, 1]  # each run's own rows
    none = T.trajectory_table([f], ["F"])
    assert none.empty and list(none.columns) == ["label", "trajectory", "t", "plate", "bead", "z"]


# --------------------------------------------------------------------------- selecting a slice


def test_in_grids_matches_whole_grid_names_in_the_semicolon_list():
    s = pd.DataFrame(dict(grids=["maps", "maps;atlas", "atlas", None, "maps_seeds", "x;maps"]))
    assert T.in_grids(s, ["maps"]).tolist() == [True, True, False, False, False, True]
    assert T.in_grids(s, ["atlas", "maps_seeds"]).tolist() == [False, True, True, False, True, False]
    assert not T.in_grids(s, []).any()


def test_canon_and_slice_key():
    assert T._canon(0.95) == "0.95" and T._canon(1) == "1" and T._canon(1.0) == "1"
    assert T._canon(1.0000004) == "1.0000004" and T._canon("0.5") == "0.5"
    assert T.slice_key(dict(N=10.0, e=0.95, e_wall=0.9)) == "N~10_e~0.95_e_wall~0.9"
    assert T.slice_key(pd.Series(dict(N=8, e=1.0, e_wall=0.95))) == "N~8_e~1_e_wall~0.95"


def test_slice_table_keeps_the_reference_rows_of_one_slice_in_the_grids():
    rows = [_run("a", 1.0, 2.0), _run("b", 1.1, 2.0, grids="maps;atlas"),
            _run("c", 1.0, 2.0, solver="lammps"), _run("d", 1.0, 2.0, N=10),
            _run("f", 1.0, 2.0, e=0.9), _run("g", 1.0, 2.0, e_wall=0.9),
            _run("h", 1.0, 2.0, grids="atlas"), _run("i", 1.2, 2.0, status="failed")]
    s = pd.DataFrame(rows)
    assert T.slice_table(s, SLICE)["scene_id"].tolist() == ["a", "b", "h", "i"]
    assert T.slice_table(s, SLICE, ["maps"])["scene_id"].tolist() == ["a", "b", "i"]
    assert T.slice_table(s, "N~10_e~0.95_e_wall~0.95")["scene_id"].tolist() == ["d"]
    assert T.slice_table(s, SLICE, ["nothing"]).empty
    assert T.slice_table(s[s["solver"] == "lammps"], SLICE).empty


# --------------------------------------------------------------------------- combining the runs of a cell


def test_distinct_runs_counts_copies_of_a_touching_run_once_keeping_the_lowest_seed():
    rows = [_run("t5", 1, 2, seed=5), _run("r1", 1, 2, seed=1, initial="random"),
            _run("t2", 1, 2, seed=2), _run("t9", 1, 2, seed=9, transient=99),  # differs in physics
            _run("r2", 1, 2, seed=2, initial="random")]
    g = pd.DataFrame(rows, index=[10, 11, 12, 13, 14])
    out = T._distinct_runs(g)
    assert out["scene_id"].tolist() == ["r1", "t2", "t9", "r2"]  # original order, t5 a copy of t2
    # a solver-specific column makes two touching runs different
    g2 = pd.DataFrame([_run("t1", 1, 2, seed=1, reference_dt=1e-3), _run("t2", 1, 2, seed=2, reference_dt=2e-3)])
    assert len(T._distinct_runs(g2)) == 2
    g3 = pd.DataFrame([_run("t1", 1, 2, seed=1, reference_dt=1e-3), _run("t2", 1, 2, seed=2, reference_dt=1e-3)])
    assert T._distinct_runs(g3)["scene_id"].tolist() == ["t1"]
    # nothing to do: one run, one touching run, no initial column
    one = pd.DataFrame([_run("t1", 1, 2)])
    assert T._distinct_runs(one) is one
    mixed = pd.DataFrame([_run("t1", 1, 2), _run("r1", 1, 2, initial="random")])
    assert T._distinct_runs(mixed) is mixed
    bare = pd.DataFrame([_run("t1", 1, 2), _run("t2", 1, 2, seed=2)]).drop(columns="initial")
    assert T._distinct_runs(bare) is bare


def test_representative_is_the_touching_run_else_the_lowest_seed():
    g = pd.DataFrame([_run("r3", 1, 2, seed=3, initial="random"), _run("t7", 1, 2, seed=7),
                      _run("r1", 1, 2, seed=1, initial="random"), _run("t4", 1, 2, seed=4)])
    assert T._representative(g)["scene_id"] == "t4"
    assert T._representative(g[g["initial"] == "random"])["scene_id"] == "r1"
    assert T._representative(g.drop(columns="seed"))["scene_id"] == "t7"  # first touching run
    assert T._representative(g.drop(columns="initial"))["scene_id"] == "r1"


def test_modal_regime_and_its_share():
    assert T._modal_regime(["T", "2T", "T", None, math.nan], "2T") == ("T", pytest.approx(2 / 3))
    assert T._modal_regime(["T", "2T"], "2T") == ("2T", 0.5)           # a tie: the representative's
    assert T._modal_regime(["x", "c", "b", "c", "b"], "x") == ("b", 0.4)  # a tie without it: the first name
    r, share = T._modal_regime([None, math.nan], "T")
    assert r == "T" and math.isnan(share)
    assert T._modal_regime(["T"], None) == ("T", 1.0)


def test_combine_seeds_keeps_a_single_run_cell_and_combines_several():
    rows = [_run("one", 1.0, 2.0, 0.021, 0.003, beta_err=0.0011),
            _run("s1", 1.1, 2.0, 0.030, 0.004, seed=1, initial="random", regime="T", beta_err=0.001),
            _run("s2", 1.1, 2.0, 0.034, 0.002, seed=2, initial="random", regime="2T", beta_err=0.002),
            _run("s3", 1.1, 2.0, 0.025, 0.003, seed=3, initial="random", regime="T", beta_err=np.nan),
            _run("s4", 1.1, 2.0, 0.099, 0.003, seed=0, initial="random", status="failed")]
    out = T.combine_seeds(pd.DataFrame(rows))
    assert out["scene_id"].tolist() == ["one", "s1"]  # cells in their order; the lowest ok seed names it
    one, c = out.iloc[0], out.iloc[1]
    assert (one["beta"], one["beta_total_err"], one["beta_err"]) == (0.021, 0.003, 0.0011)
    assert (one["n_runs"], one["n_seeds"], one["regime_share"], one["beta_prop_err"]) == (1, 1, 1.0, 0.003)
    assert math.isnan(one["beta_seed_sem"])
    b, E = np.array([0.030, 0.034, 0.025]), np.array([0.004, 0.002, 0.003])  # mean != median
    # the seeds' scatter is published as a Student-t 68.27 % interval of k - 1 = 2 degrees of freedom
    prop, sem = np.sqrt(np.sum(E**2)) / 3, stats.t.ppf(stats.norm.cdf(1), 2) * np.std(b, ddof=1) / np.sqrt(3)
    assert c["beta"] == pytest.approx(b.mean(), rel=1e-12)
    assert c["beta_prop_err"] == pytest.approx(prop, rel=1e-12)
    assert c["beta_seed_sem"] == pytest.approx(sem, rel=1e-12)
    assert c["beta_total_err"] == pytest.approx(max(prop, sem), rel=1e-12) and sem > prop
    assert c["beta_err"] == pytest.approx(math.sqrt(0.001**2 + 0.002**2) / 3, rel=1e-12)  # NaN counts 0
    assert (c["n_runs"], c["n_seeds"], c["status"]) == (4, 3, "ok")
    assert c["regime"] == "T" and c["regime_share"] == pytest.approx(2 / 3)


def test_combine_seeds_prop_error_wins_and_one_ok_run_among_failures():
    rows = [_run("s1", 1, 2, 0.0300, 0.004, seed=1, initial="random"),
            _run("s2", 1, 2, 0.0302, 0.004, seed=2, initial="random"),
            _run("x1", 2, 2, 0.04, 0.005, seed=1, initial="random"),
            _run("x2", 2, 2, 0.04, 0.005, seed=2, initial="random", status="failed"),
            _run("y1", 3, 2, seed=1, initial="random", status="failed"),
            _run("y2", 3, 2, seed=2, initial="random", status="failed"),
            _run("z1", 4, 2, np.nan, 0.005, seed=1, initial="random"),
            _run("z2", 4, 2, 0.05, 0.006, seed=2, initial="random")]
    out = T.combine_seeds(pd.DataFrame(rows)).set_index("scene_id")
    p = out.loc["s1"]
    assert p["beta_total_err"] == pytest.approx(math.sqrt(2) * 0.004 / 2, rel=1e-12)  # > the tiny scatter
    assert p["beta_seed_sem"] == pytest.approx(stats.t.ppf(stats.norm.cdf(1), 1) * 0.0001, rel=1e-9)
    x = out.loc["x1"]  # one ok run of two: its own numbers, no scatter
    assert (x["n_runs"], x["n_seeds"]) == (2, 1) and x["beta"] == 0.04
    assert x["beta_total_err"] == pytest.approx(0.005, rel=1e-12) and math.isnan(x["beta_seed_sem"])
    assert x["regime_share"] == 1.0
    y = out.loc["y1"]  # every run failed
    assert y["status"] == "failed" and (y["n_runs"], y["n_seeds"]) == (2, 0)
    assert all(math.isnan(y[c]) for c in ("beta", "beta_prop_err", "beta_seed_sem", "regime_share"))
    z = out.loc["z2"]  # a run without beta does not count as a seed
    assert (z["n_runs"], z["n_seeds"], z["beta"]) == (2, 1, 0.05)
    # the regime is the mode over the runs that count: not a failed run's, not a run without beta
    rows = [_run("m1", 1, 2, 0.03, 0.004, seed=1, initial="random", regime="T"),
            _run("m2", 1, 2, 0.03, 0.004, seed=2, initial="random", regime="irregular"),
            _run("m3", 1, 2, 0.03, 0.004, seed=3, initial="random", regime="irregular"),
            dict(_run("m4", 1, 2, seed=4, initial="random", status="failed"), regime="T"),
            _run("m5", 1, 2, np.nan, 0.004, seed=5, initial="random", regime="T"),
            _run("m6", 1, 2, np.nan, 0.004, seed=6, initial="random", regime="T")]
    m = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert (m["regime"], m["n_runs"], m["n_seeds"]) == ("irregular", 6, 3)
    assert m["regime_share"] == pytest.approx(2 / 3)
    assert T.combine_seeds(None) is None
    # cells keep the order they come in; a run's NaN total error adds nothing to the propagated one
    rows = [_run("b1", 2.0, 3.0, 0.03, 0.004, seed=1, initial="random"),
            _run("b2", 2.0, 3.0, 0.03, np.nan, seed=2, initial="random"),
            _run("a1", 1.0, 2.0, 0.02, 0.002)]
    out = T.combine_seeds(pd.DataFrame(rows))
    assert out["scene_id"].tolist() == ["b1", "a1"] and out.index.tolist() == [0, 1]
    assert out.iloc[0]["beta_prop_err"] == pytest.approx(0.004 / 2, rel=1e-12)
    empty = pd.DataFrame(columns=["omega", "a"])
    assert T.combine_seeds(empty) is empty


# --------------------------------------------------------------------------- fit quality of one cell


def _expected_exp(prof, first=3, last=2):
    """Independent exponential fit of ln sigma over beads first..N-last: slope, intercept, chi2, dof, p."""
    N = len(prof)
    z, s, se = (np.array([r[k] for r in prof]) for k in ("zbar", "sigma", "sigma_err"))
    sl = slice(first - 1, N - last)
    slope, icpt = np.polyfit(z[sl], np.log(s[sl]), 1)
    chi2 = float(np.sum(((np.log(s[sl]) - icpt - slope * z[sl]) / (se[sl] / s[sl])) ** 2))
    dof = z[sl].size - 2
    return slope, icpt, chi2, dof, float(stats.chi2.sf(chi2, dof)), z[sl], np.log(s[sl])


def test_fit_quality_of_a_noisy_exponential_against_an_independent_fit():
    noise = 0.02 * np.array([0.3, -0.5, 1.0, -1.2, 0.4, 0.9, -0.7, 0.2, -0.3, 0.6])
    prof = _profile("a", 10, 0.3, noise=noise, rel_err=0.01)
    row = pd.Series(_run("a", 1, 2, beta=-0.04, beta_err=0.002))
    out = T._fit_quality(row, pd.DataFrame(prof))
    slope, icpt, chi2, dof, p, z, y = _expected_exp(prof)
    assert out["fit_rel_err"] == pytest.approx(0.002 / 0.04, rel=1e-12)  # |beta|
    assert out["exp_intercept"] == pytest.approx(icpt, rel=1e-9)
    assert out["exp_chi2"] == pytest.approx(chi2, rel=1e-9) and out["exp_dof"] == dof == 4
    assert out["exp_chi2_red"] == pytest.approx(chi2 / dof, rel=1e-9)
    assert out["exp_p"] == pytest.approx(p, rel=1e-9)
    assert out["exponential"] is bool(p >= 0.01)
    h = 3  # 6 fitted beads: halves of 3
    assert out["beta_lower"] == pytest.approx(stats.linregress(z[:h], y[:h]).slope, rel=1e-9)
    assert out["beta_upper"] == pytest.approx(stats.linregress(z[-h:], y[-h:]).slope, rel=1e-9)
    assert out["beta_lower"] != pytest.approx(out["beta_upper"], rel=1e-3)


def test_fit_quality_exponential_flag_follows_the_p_threshold():
    exact = pd.DataFrame(_profile("a", 9, 0.25, rel_err=0.05))
    out = T._fit_quality(pd.Series(_run("a", 1, 2)), exact)
    assert out["exp_chi2"] == pytest.approx(0.0, abs=1e-18) and out["exponential"] is True
    assert out["exp_p"] == pytest.approx(1.0)
    # odd number of fitted beads (5): the middle bead in both halves
    z = np.arange(1, 10) - 0.5
    assert out["beta_lower"] == pytest.approx(0.25) and out["beta_upper"] == pytest.approx(0.25)
    bumpy = _profile("b", 9, 0.25, rel_err=0.001, noise=0.05 * np.array([0, 0, 1, -1, 1, -1, 1, 0, 0]))
    out = T._fit_quality(pd.Series(_run("b", 1, 2)), pd.DataFrame(bumpy))
    _, _, chi2, dof, p, zs, y = _expected_exp(bumpy)
    assert p < 0.01 and out["exp_p"] == pytest.approx(p) and out["exponential"] is False
    assert out["beta_lower"] == pytest.approx(np.polyfit(zs[:3], y[:3], 1)[0])
    assert out["beta_upper"] == pytest.approx(np.polyfit(zs[2:], y[2:], 1)[0])
    assert len(z) == 9


def test_fit_quality_without_profile_fit_or_ok_status_is_nan():
    keys = ["fit_rel_err", "exp_intercept", "exp_chi2", "exp_dof", "exp_chi2_red", "exp_p", "exponential",
            "beta_lower", "beta_upper", "half_ratio", "exp_model", "exp_delta_chi2", "exp_curvature"]
    prof = pd.DataFrame(_profile("a", 8, 0.3))
    for row, p in ((_run("a", 1, 2, beta=0.03, beta_err=0.003), None),
                   (_run("a", 1, 2, beta=0.03, beta_err=0.003), prof.iloc[:0]),
                   (_run("a", 1, 2, status="failed"), prof)):
        out = T._fit_quality(pd.Series(row), p)
        assert list(out) == keys and out["exponential"] is None and out["exp_model"] == ""
        assert all(math.isnan(out[k]) for k in keys if k not in ("fit_rel_err", "exponential", "exp_model"))
        if row["status"] == "ok":
            assert out["fit_rel_err"] == pytest.approx(0.1)
        else:
            assert math.isnan(out["fit_rel_err"])
    # beta 0 or no fit error: no relative error, the fit columns still come
    assert math.isnan(T._fit_quality(pd.Series(_run("a", 1, 2, beta=0.0)), prof)["fit_rel_err"])
    out = T._fit_quality(pd.Series(_run("a", 1, 2, beta_err=np.inf)), prof)
    assert math.isnan(out["fit_rel_err"]) and out["exponential"] is True
    # a sigma of 0 in the fit range: no fit (FitError), NaN columns
    bad = prof.copy()
    bad.loc[3, "sigma"] = 0.0
    out = T._fit_quality(pd.Series(_run("a", 1, 2)), bad)
    assert math.isnan(out["exp_chi2"]) and out["exponential"] is None and math.isnan(out["beta_lower"])
    # too few fitted beads for a chi2 (N = 6: beads 3..4): p is NaN, so no verdict; halves of one bead
    out = T._fit_quality(pd.Series(_run("a", 1, 2)), pd.DataFrame(_profile("a", 6, 0.3)))
    assert math.isnan(out["exp_p"]) and out["exponential"] is None and out["exp_dof"] == 0
    assert out["exp_intercept"] == pytest.approx(-3.0) and math.isnan(out["beta_lower"])
    assert math.isnan(out["beta_upper"]) and math.isnan(out["exp_chi2_red"])
    # too few for any fit (N = 4: no bead in 3..2): FitError, NaN columns
    out = T._fit_quality(pd.Series(_run("a", 1, 2)), pd.DataFrame(_profile("a", 4, 0.3)))
    assert math.isnan(out["exp_intercept"]) and math.isnan(out["exp_dof"])


def test_profiles_by_scene_sorts_each_profile_by_bead():
    rows = _profile("a", 4, 0.3, order=[2, 0, 3, 1]) + _profile("b", 3, 0.2)
    d = T._profiles_by_scene(pd.DataFrame(rows))
    assert sorted(d) == ["a", "b"] and d["a"]["bead"].tolist() == [1, 2, 3, 4]
    assert T._profiles_by_scene(None) == {} and T._profiles_by_scene(pd.DataFrame()) == {}


# --------------------------------------------------------------------------- the map table

OMEGAS = [0.5, 0.75, 1.0, 1.5, 2.0]  # steps 0.25 and 0.5: the table gives the smallest
AMPS = [1.0, 2.0, 2.5, 3.5]          # steps 1, 0.5, 1
BETA = np.array([[0.0015, -0.005, 0.012, 0.011, 0.010],
                 [0.011, 0.030, 0.012, 0.020, 0.012],
                 [0.012, 0.013, 0.014, 0.0165, 0.013],
                 [np.nan, 0.014, np.nan, 0.016, 0.050]])
ERR = np.full(BETA.shape, 0.001)
ERR[1, 3] = 0.003  # c13 stands above its neighbours by value, not by 1 error each side
REGIME = np.array([["T", "T", "irregular", "irregular", "2T"],
                   ["T", "T", "irregular", "irregular", "2T"],
                   ["T", "T", "irregular", "irregular", "2T"],
                   [None, "T", None, "irregular", "4T"]], dtype=object)
FAILED, MISSING = (3, 2), (3, 0)


def _grid_scenes():
    rows = []
    for i, a in enumerate(AMPS):
        for j, w in enumerate(OMEGAS):
            if (i, j) == MISSING:
                continue
            st = "failed" if (i, j) == FAILED else "ok"
            rows.append(_run(f"c{i}{j}", w, a, BETA[i, j], ERR[i, j], status=st, regime=REGIME[i, j],
                             beta_err=ERR[i, j] / 4))
    # not in this slice, not reference, not in the grids
    rows += [_run("n10", 1.0, 2.0, 0.5, N=10), _run("lmp", 0.75, 2.0, 0.9, solver="lammps"),
             _run("atl", 0.75, 2.0, 0.9, grids="atlas")]
    return pd.DataFrame(rows)


def _brute_maxima(beta, err, n_sigma, size=3):
    """(is_max, neighbour_upper) by the documented rule, one neighbour at a time."""
    h = size // 2
    na, nw = beta.shape
    up = np.full(beta.shape, -np.inf)
    is_max = np.zeros(beta.shape, bool)
    for i in range(na):
        for j in range(nw):
            for di in range(-h, h + 1):
                for dj in range(-h, h + 1):
                    k, m = i + di, j + dj
                    if (di, dj) == (0, 0) or not (0 <= k < na and 0 <= m < nw):
                        continue
                    v = beta[k, m] + n_sigma * err[k, m] if np.isfinite(beta[k, m]) else np.inf
                    up[i, j] = max(up[i, j], v)
            is_max[i, j] = np.isfinite(beta[i, j]) and beta[i, j] - n_sigma * err[i, j] > up[i, j]
    return is_max, up


def _brute_nearest(regime):
    reg = [(i, j) for i in range(regime.shape[0]) for j in range(regime.shape[1])
           if regime[i, j] in ("T", "2T", "4T")]
    out = np.empty(regime.shape, dtype=object)
    for i in range(regime.shape[0]):
        for j in range(regime.shape[1]):
            d = sorted((math.hypot(i - k, j - m), regime[k, m]) for k, m in reg)
            assert d[0][0] < d[1][0] or d[0][1] == d[1][1], "the test grid must have no ties"
            out[i, j] = d[0][1]
    return out


def test_map_table_cell_by_cell_against_the_documented_rules():
    tab = T.map_table(_grid_scenes(), None, SLICE, grids=["maps"])
    assert list(tab.columns) == T.MAP_COLUMNS and len(tab) == 19  # 4 x 5 less the missing cell
    beta = BETA.copy()
    beta[FAILED] = np.nan
    grid_regime = np.where([[r is not None for r in row] for row in REGIME], REGIME, "")
    grid_regime[FAILED] = ""
    is_max, up = _brute_maxima(beta, ERR, 1.0)
    is_max0, _ = _brute_maxima(beta, ERR, 0.0)
    near = _brute_nearest(grid_regime)
    assert tab["scene_id"].tolist() == [f"c{i}{j}" for i in range(4) for j in range(5) if (i, j) != MISSING]
    for _, r in tab.iterrows():
        i, j = int(r["scene_id"][1]), int(r["scene_id"][2])
        w, a = OMEGAS[j], AMPS[i]
        assert (r["slice"], r["N"], r["e"], r["e_wall"]) == (SLICE, 8, 0.95, 0.95)
        assert (r["omega"], r["a"]) == (w, a)
        assert r["a_omega"] == pytest.approx(w * a, rel=1e-15) and r["Gamma"] == pytest.approx(a * w * w, rel=1e-15)
        assert (r["omega_step"], r["a_step"]) == (0.25, 0.5)
        assert (r["n_runs"], r["n_seeds"]) == (1, 0 if (i, j) == FAILED else 1)
        edge = i in (0, 3) or j in (0, 4)
        assert r["above_errors"] == is_max[i, j] and r["is_max_by_value"] == is_max0[i, j]
        assert r["is_max"] == r["counted"]  # what the figures show
        assert r["on_edge"] == (is_max[i, j] and edge)
        assert r["neighbour_upper"] == pytest.approx(up[i, j], rel=1e-12)
        assert r["nearest_regular"] == near[i, j]
        assert r["branch"] == {"T": "f/2", "2T": "f/4", "4T": "f/4"}[near[i, j]]
        if (i, j) == FAILED:
            assert r["status"] == "failed" and r["lambda_status"] == "scene failed"
            assert math.isnan(r["beta"]) and math.isnan(r["lambda"]) and r["regime"] == ""
            assert not r["counted"]
            continue
        b, E = BETA[i, j], ERR[i, j]
        assert r["status"] == "ok" and r["regime"] == REGIME[i, j]
        assert (r["beta"], r["beta_total_err"], r["beta_err"]) == (b, E, E / 4)
        if b > 2 * E:
            assert r["lambda_status"] == "ok"
            assert r["lambda"] == pytest.approx(TWO_PI / b, rel=1e-12)
            assert r["lambda_err"] == pytest.approx(TWO_PI * E / b**2, rel=1e-12)
        else:
            assert r["lambda_status"] != "ok" and not np.isfinite(r["lambda"]) and math.isnan(r["lambda_err"])
            assert (r["lambda"] == math.inf) == (b > 0)
        assert r["counted"] == (is_max[i, j] and not edge and b > 2 * E)
    # what the rules give on this grid, spelled out
    byid = tab.set_index("scene_id")
    assert sorted(tab.loc[tab["above_errors"], "scene_id"]) == ["c11", "c34"]
    assert sorted(tab.loc[tab["is_max_by_value"], "scene_id"]) == ["c11", "c13", "c34"]
    assert tab.loc[tab["counted"], "scene_id"].tolist() == tab.loc[tab["is_max"], "scene_id"].tolist() == ["c11"]
    assert byid.loc["c34", "on_edge"] and byid.loc["c34", "branch"] == "f/4"
    assert byid.loc["c11", "branch"] == "f/2" and byid.loc["c13", "nearest_regular"] == "2T"
    assert byid.loc["c33", "nearest_regular"] == "4T"
    assert byid.loc["c00", "lambda"] == math.inf and math.isnan(byid.loc["c01", "lambda"])
    assert byid.loc["c33", "neighbour_upper"] == math.inf and byid.loc["c20", "neighbour_upper"] == math.inf
    # the fit-quality columns without profiles: NaN but for the relative fit error
    assert byid.loc["c11", "fit_rel_err"] == pytest.approx(0.25 * 0.001 / 0.030)
    assert byid.loc["c11", "exponential"] is None and math.isnan(byid.loc["c11", "exp_p"])


def test_map_table_options_edge_n_sigma_and_footprint():
    s = _grid_scenes()
    edge = T.map_table(s, None, SLICE, grids=["maps"], include_edge=True)
    assert sorted(edge.loc[edge["counted"], "scene_id"]) == ["c11", "c34"]
    half = T.map_table(s, None, SLICE, grids=["maps"], n_sigma=0.5)
    beta = BETA.copy()
    beta[FAILED] = np.nan
    want, up = _brute_maxima(beta, ERR, 0.5)
    assert sorted(half.loc[half["above_errors"], "scene_id"]) == sorted(
        f"c{i}{j}" for i, j in zip(*np.nonzero(want))) == ["c11", "c13", "c34"]
    assert half.set_index("scene_id").loc["c13", "neighbour_upper"] == pytest.approx(up[1, 3], rel=1e-12)
    assert half["counted"].sum() == 2
    big = T.map_table(s, None, SLICE, grids=["maps"], size=5)
    want5, up5 = _brute_maxima(beta, ERR, 1.0, size=5)
    assert sorted(big.loc[big["above_errors"], "scene_id"]) == sorted(f"c{i}{j}" for i, j in zip(*np.nonzero(want5)))
    assert big["neighbour_upper"].tolist() == pytest.approx(
        [up5[int(x[1]), int(x[2])] for x in big["scene_id"]], rel=1e-12)
    assert not big["counted"].any()  # a 4 x 5 grid is all edge for a 5 x 5 footprint
    e = T.map_table(s, None, "N~12_e~0.95_e_wall~0.95")
    assert e.empty and list(e.columns) == T.MAP_COLUMNS


def test_map_table_a_maximum_without_a_wavelength_is_not_counted():
    rows = [_run(f"c{i}{j}", w, a, -0.01, 0.001) for i, a in enumerate((1.0, 1.5, 2.0))
            for j, w in enumerate((0.9, 1.0, 1.1)) if (i, j) != (1, 1)]
    rows.append(_run("c11", 1.0, 1.5, 0.010, 0.006))  # stands out, but beta < 2 errors
    tab = T.map_table(pd.DataFrame(rows), None, SLICE).set_index("scene_id")
    c = tab.loc["c11"]
    assert c["above_errors"] and not c["on_edge"] and c["lambda"] == math.inf and not c["counted"]
    assert not c["is_max"]  # the figures do not show it
    assert c["omega_step"] == pytest.approx(0.1) and c["a_step"] == 0.5
    two = T.map_table(pd.DataFrame([_run("p", 0.9, 1.0), _run("q", 1.3, 1.75)]), None, SLICE)
    assert two["omega_step"].tolist() == pytest.approx([0.4, 0.4]) and two["a_step"].tolist() == [0.75, 0.75]
    other = T.map_table(pd.DataFrame([_run("p", 0.9, 1.0, N=12, e=0.9, e_wall=0.8)]), None, "N~12_e~0.9_e_wall~0.8")
    assert (other["N"].item(), other["e"].item(), other["e_wall"].item()) == (12, 0.9, 0.8)
    assert other["slice"].item() == "N~12_e~0.9_e_wall~0.8"
    one = T.map_table(pd.DataFrame(rows[:1]), None, SLICE)  # one cell: no grid step
    assert math.isnan(one["omega_step"].item()) and math.isnan(one["a_step"].item())


def test_map_table_combines_seeds_and_keeps_the_representatives_fit():
    rows = [_run(f"c{i}{j}", w, a, 0.01, 0.001, regime="T") for i, a in enumerate((1.0, 1.5, 2.0))
            for j, w in enumerate((0.9, 1.0, 1.1)) if (i, j) != (1, 1)]
    rows += [_run("s2", 1.0, 1.5, 0.036, 0.002, seed=2, initial="random", beta_err=0.003),
             _run("s1", 1.0, 1.5, 0.030, 0.002, seed=1, initial="random", beta_err=0.001)]
    profs = _profile("s1", 10, 0.030) + _profile("s2", 10, 0.036, c=-2.0) + _profile("c00", 10, 0.01)
    tab = T.map_table(pd.DataFrame(rows), pd.DataFrame(profs), SLICE).set_index("scene_id")
    c = tab.loc["s1"]
    assert "s2" not in tab.index and (c["n_runs"], c["n_seeds"]) == (2, 2)
    b = np.array([0.036, 0.030])
    assert c["beta"] == pytest.approx(0.033, rel=1e-12)
    prop, sem = math.sqrt(2) * 0.002 / 2, stats.t.ppf(stats.norm.cdf(1), 1) * np.std(b, ddof=1) / math.sqrt(2)
    assert c["beta_total_err"] == pytest.approx(max(prop, sem), rel=1e-12)
    assert c["beta_prop_err"] == pytest.approx(prop) and c["beta_seed_sem"] == pytest.approx(sem)
    assert c["beta_err"] == pytest.approx(math.sqrt(0.001**2 + 0.003**2) / 2)
    assert c["lambda"] == pytest.approx(TWO_PI / 0.033, rel=1e-12) and c["regime_share"] == 1.0
    assert c["fit_rel_err"] == pytest.approx(0.001 / 0.030)  # the representative run's own, not the mean's
    assert c["exp_intercept"] == pytest.approx(-3.0, abs=1e-9) and c["exponential"] is True  # s1's profile
    assert c["beta_lower"] == pytest.approx(0.030) and c["beta_upper"] == pytest.approx(0.030)
    assert tab.loc["c00", "exp_intercept"] == pytest.approx(-3.0, abs=1e-9)
    assert math.isnan(tab.loc["c01", "exp_intercept"])  # no profile
    assert c["is_max"] and c["counted"] and c["branch"] == "f/2" and c["nearest_regular"] == "T"


# --------------------------------------------------------------------------- tables over slices


def test_fit_quality_and_maxima_tables_over_slices():
    t1 = T.map_table(_grid_scenes(), None, SLICE, grids=["maps"])
    other = _grid_scenes().assign(N=10)
    t2 = T.map_table(other, None, "N~10_e~0.95_e_wall~0.95", grids=["maps"])
    fq = T.fit_quality_table([t1, None, t2.iloc[:0], t2])
    assert list(fq.columns) == T.FIT_QUALITY_COLUMNS == [
        "slice", "scene_id", "N", "e", "e_wall", "omega", "a", "status", "regime", "beta", "beta_err", "rigid",
        "fit_rel_err", "exp_chi2", "exp_dof", "exp_chi2_red", "exp_p", "exponential", "beta_lower", "beta_upper",
        "half_ratio", "exp_model", "exp_delta_chi2", "exp_curvature"]
    assert len(fq) == len(t1) + len(t2) and fq.index.tolist() == list(range(len(fq)))
    assert fq["N"].tolist() == [8] * len(t1) + [10] * len(t2)
    none = T.fit_quality_table([None, t1.iloc[:0]])
    assert none.empty and list(none.columns) == T.FIT_QUALITY_COLUMNS
    mx = T.maxima_table([t1, None, t2])
    assert mx["scene_id"].tolist() == ["c11", "c11"] and mx["slice"].tolist() == [SLICE, "N~10_e~0.95_e_wall~0.95"]
    assert mx.index.tolist() == [0, 1] and list(mx.columns) == T.MAP_COLUMNS
    none = T.maxima_table([])
    assert none.empty and list(none.columns) == T.MAP_COLUMNS


def test_significant_cells_need_beta_above_two_sigma_status_ok_and_a_finite_lambda():
    """2 sigma of a published error (Student's t, 9 degrees of freedom) is 2.191 errors."""
    k2 = stats.t.ppf(stats.norm.cdf(2), 9) / stats.t.ppf(stats.norm.cdf(1), 9)
    cells = pd.DataFrame(dict(
        beta=[0.03, 0.001 * k2, 0.001 * k2 * 1.001, 0.03, 0.03, 1e-8],
        beta_total_err=[0.001, 0.001, 0.001, 0.001, 0.001, 1e-10],
        status=["ok", "ok", "ok", "failed", "ok", "ok"],
        **{"lambda": [TWO_PI / 0.03, math.inf, TWO_PI / 0.0022, TWO_PI / 0.03, math.nan, math.inf]}))
    assert T.significant_cells(cells).index.tolist() == [0, 2]  # exactly 2 sigma is not above
    cells.loc[1, "lambda"] = TWO_PI / 0.002  # even with a number in the lambda column
    assert T.significant_cells(cells).index.tolist() == [0, 2]
    assert T.significant_cells(None) is None
    assert T.significant_cells(cells.iloc[:0]).empty


# --------------------------------------------------------------------------- lambda lines


def _maxima(a, w, branch, lam_err_rel=0.05, noise=None):
    a, w = np.asarray(a, float), np.asarray(w, float)
    lam = 60.0 * a * w - 30.0 + (0 if noise is None else np.asarray(noise))
    return pd.DataFrame(dict(a=a, omega=w, a_omega=a * w, branch=branch, **{"lambda": lam},
                             lambda_err=lam_err_rel * np.abs(lam)))


def _check_weighted_line(row, x, y, yerr):
    (m, b), cov = np.polyfit(x, y, 1, w=1 / yerr, cov="unscaled")
    chi2_red = float(np.sum(((y - m * x - b) / yerr) ** 2) / (len(x) - 2))
    cov = cov * max(chi2_red, 1.0)
    assert row["slope"] == pytest.approx(m, rel=1e-9) and row["intercept"] == pytest.approx(b, rel=1e-9)
    assert row["slope_err"] == pytest.approx(math.sqrt(cov[0, 0]), rel=1e-9)
    assert row["intercept_err"] == pytest.approx(math.sqrt(cov[1, 1]), rel=1e-9)
    assert row["cov"] == pytest.approx(cov[0, 1], rel=1e-9)
    assert row["chi2_red"] == pytest.approx(chi2_red, rel=1e-9) and row["weighted"] == True  # noqa: E712
    assert row["n"] == len(x) and row["x_intercept"] == pytest.approx(-b / m, rel=1e-9)
    var = cov[1, 1] / m**2 + b**2 / m**4 * cov[0, 0] - 2 * b / m**3 * cov[0, 1]
    assert row["x_intercept_err"] == pytest.approx(math.sqrt(var), rel=1e-9)
    assert row["rel_scatter"] == pytest.approx(np.std(y - (m * x + b)) / np.mean(y), rel=1e-9)


def test_lambda_fit_table_lines_per_group_against_numpy():
    f2 = _maxima([2.0, 2.5, 3.0, 3.5], [1.0, 1.1, 0.9, 1.2], "f/2", noise=[1.0, -2.0, 0.5, 1.5])
    f4 = _maxima([2.0, 2.5], [1.3, 1.4], "f/4")
    bad = _maxima([4.0], [1.0], "f/4").assign(**{"lambda": math.nan})  # no wavelength: left out
    gone = _maxima([4.5], [1.0], "unassigned").assign(**{"lambda": math.inf})  # a branch of none: no row
    maxima = pd.concat([f2, f4, bad, gone], ignore_index=True)
    out = T.lambda_fit_table(maxima)
    assert list(out.columns) == ["x", "group", "n", "slope", "slope_err", "intercept", "intercept_err", "x_intercept", "x_intercept_err", "chi2_red", "weighted", "cov", "rel_scatter"]
    assert out[["x", "group"]].values.tolist() == [
        ["a", "all maxima"], ["a", "branch f/2"], ["a", "branch f/4"],
        ["a_omega", "all maxima"], ["a_omega", "branch f/2"], ["a_omega", "branch f/4"]]
    fin = maxima.iloc[:6]
    for x in ("a", "a_omega"):
        rows = out[out["x"] == x].set_index("group")
        _check_weighted_line(rows.loc["all maxima"], fin[x].to_numpy(), fin["lambda"].to_numpy(),
                             fin["lambda_err"].to_numpy())
        _check_weighted_line(rows.loc["branch f/2"], f2[x].to_numpy(), f2["lambda"].to_numpy(),
                             f2["lambda_err"].to_numpy())
        r4 = rows.loc["branch f/4"]  # two points: fewer than min_points, no line
        assert r4["n"] == 2 and pd.isna(r4["slope"]) and pd.isna(r4["weighted"]) and pd.isna(r4["chi2_red"])
        assert pd.isna(r4["intercept"]) and pd.isna(r4["x_intercept_err"]) and pd.isna(r4["cov"])
    two = T.lambda_fit_table(maxima, min_points=2).set_index(["x", "group"])
    r = two.loc[("a_omega", "branch f/4")]
    assert r["slope"] == pytest.approx(60.0, rel=1e-9) and r["intercept"] == pytest.approx(-30.0, rel=1e-9)
    assert math.isnan(r["chi2_red"])
    # every x equal: no line, whatever the number of points
    same = _maxima([2.0, 2.0, 2.0], [1.0, 1.1, 1.2], "f/2")
    out = T.lambda_fit_table(same).set_index(["x", "group"])
    assert pd.isna(out.loc[("a", "all maxima"), "slope"]) and out.loc[("a", "all maxima"), "n"] == 3
    assert np.isfinite(out.loc[("a_omega", "all maxima"), "slope"])


def test_lambda_fit_table_line_through_every_significant_cell_and_unweighted_fits():
    cells = _maxima([1.0, 1.5, 2.0, 2.5, 3.0, 3.5], [1.0] * 6, "f/2", noise=[0, 1, -1, 2, 0, -2])
    cells = cells.assign(beta=TWO_PI / cells["lambda"], beta_total_err=1e-4, status="ok", lambda_err=0.0)
    cells.loc[5, "status"] = "failed"
    out = T.lambda_fit_table(None, cells)
    assert out["group"].tolist() == [T.ALL_CELLS, T.ALL_CELLS] and T.ALL_CELLS == "all map cells, beta > 2 sigma"
    r = out.set_index("x").loc["a"]
    x, y = cells["a"].to_numpy()[:5], cells["lambda"].to_numpy()[:5]
    lr = stats.linregress(x, y)  # lambda_err 0: an unweighted fit, errors from the scatter
    assert r["weighted"] == False and r["n"] == 5  # noqa: E712
    assert r["slope"] == pytest.approx(lr.slope, rel=1e-9) and r["intercept"] == pytest.approx(lr.intercept, rel=1e-9)
    assert r["slope_err"] == pytest.approx(lr.stderr, rel=1e-9)
    assert r["intercept_err"] == pytest.approx(lr.intercept_stderr, rel=1e-9)
    empty = T.lambda_fit_table(pd.DataFrame(columns=T.MAP_COLUMNS), cells.iloc[:0])
    assert empty.empty
    # maxima and cells together: the cells' line comes after each x's maxima lines
    both = T.lambda_fit_table(_maxima([2.0, 2.5, 3.0], [1.0, 1.1, 0.9], "f/2"), cells)
    assert both["group"].tolist() == ["all maxima", "branch f/2", T.ALL_CELLS] * 2
    assert np.isfinite(both["slope"]).all() and (both["n"] == [3, 3, 5] * 2).all()  # 3 points make a line
    few = T.lambda_fit_table(_maxima([2.0, 2.5], [1.0, 1.1], "f/2"))
    assert list(few.columns) == ["x", "group", "n", "slope", "slope_err", "intercept", "intercept_err", "x_intercept", "x_intercept_err", "chi2_red", "weighted"] and few["slope"].isna().all()


def test_line_of_rebuilds_the_fit_of_a_row():
    maxima = _maxima([2.0, 2.5, 3.0, 3.5], [1.0, 1.1, 0.9, 1.2], "f/2", noise=[1.0, -2.0, 0.5, 1.5])
    row = T.lambda_fit_table(maxima).iloc[0]
    f = T.line_of(row)
    assert (f.slope, f.slope_err, f.intercept, f.intercept_err, f.cov, f.n, f.chi2_red, f.weighted) == (
        row["slope"], row["slope_err"], row["intercept"], row["intercept_err"], row["cov"], 4, row["chi2_red"], True)
    assert f.x_intercept == pytest.approx(row["x_intercept"], rel=1e-12)
    g = T.line_of(dict(row, chi2_red=None, weighted=False, n=4.0))
    assert math.isnan(g.chi2_red) and g.weighted is False and isinstance(g.n, int)
    assert math.isnan(T.line_of(dict(row, chi2_red=math.nan)).chi2_red)
    assert T.line_of(dict(row, slope=None)) is None and T.line_of(dict(row, slope=math.nan)) is None
    assert T.line_of({}) is None


# --------------------------------------------------------------------------- atlas


def _column(gaps, N_sigma=None):
    z = np.concatenate([[0.5], 0.5 + np.cumsum(1.0 + np.asarray(gaps))])
    s = np.arange(1.0, z.size + 1) if N_sigma is None else N_sigma
    return z, s


def test_atlas_table_the_two_part_criterion_per_scene():
    z, s = _column([0.5, 0.1, 0.1, 0.1, 0.8, 0.8, 0.8])  # bead 1 kicked; beads 2-5 solid; 6-8 dilated
    zf, sf = _column([0.1] * 7)                          # solid throughout
    profs = [dict(scene_id=sid, bead=i + 1, zbar=zz[i], sigma=ss[i], sigma_err=0.01)
             for sid, zz, ss in (("A", z, s), ("B", zf, sf), ("F", z, s))
             for i in range(8)][::-1]  # beads in reverse order: the table sorts them
    scenes = pd.DataFrame([_run("A", 1.0, 2.0, N=8, e=0.9, grids="atlas", regime="2T"),
                           _run("B", 1.0, 2.0, N=8, e=0.7, grids="atlas;maps"),
                           _run("F", 1.0, 2.0, N=8, e=0.5, grids="atlas", status="failed"),
                           _run("C", 1.0, 2.0, N=12, e=0.6, grids="atlas"),       # no profile
                           _run("L", 1.0, 2.0, N=8, e=0.9, grids="atlas", solver="lammps"),
                           _run("M", 1.0, 2.0, N=8, e=0.9, grids="maps")])
    out = T.atlas_table(scenes, pd.DataFrame(profs), ["atlas"])
    assert out["scene_id"].tolist() == ["A", "B", "F", "C"]
    assert list(out.columns) == ["scene_id", "N", "e", "e_wall", "omega", "a", "N_1_minus_e", "status", "regime",
                                 "beta", "beta_total_err", "n_solid", "solid_fraction", "solid_gap_mean",
                                 "upper_gap_mean", "sigma_ratio", "two_part"]
    r = out.set_index("scene_id")
    assert r["N_1_minus_e"].tolist() == pytest.approx([8 * 0.1, 8 * 0.3, 8 * 0.5, 12 * 0.4])
    a = r.loc["A"]
    assert (a["n_solid"], a["solid_fraction"], a["two_part"]) == (4, 0.5, True)
    assert a["solid_gap_mean"] == pytest.approx(0.1) and a["upper_gap_mean"] == pytest.approx(0.8)
    assert a["sigma_ratio"] == pytest.approx(8.0 / np.mean([2.0, 3.0, 4.0, 5.0]))
    assert (a["regime"], a["beta"], a["beta_total_err"]) == ("2T", 0.02, 0.002)
    assert (a["N"], a["e"], a["e_wall"], a["omega"], a["a"], a["status"]) == (8, 0.9, 0.95, 1.0, 2.0, "ok")
    assert r.loc["F", "status"] == "failed" and r.loc["C", "N"] == 12
    b = r.loc["B"]
    assert b["n_solid"] == 7 and b["two_part"] == False  # noqa: E712  nothing above the solid part
    for sid in ("F", "C"):
        assert r.loc[sid, ["solid_fraction", "solid_gap_mean", "upper_gap_mean", "sigma_ratio"]].isna().all()
        assert r.loc[sid, "two_part"] is None and pd.isna(r.loc[sid, "n_solid"])
    # the criterion's settings reach it
    strict = T.atlas_table(scenes, pd.DataFrame(profs), ["atlas"], solid_gap=0.05).set_index("scene_id")
    assert strict.loc["A", "n_solid"] == 0 and not strict.loc["A", "two_part"]
    loose = T.atlas_table(scenes, pd.DataFrame(profs), ["atlas"], dilated_gap=0.9).set_index("scene_id")
    assert loose.loc["A", "n_solid"] == 4 and not loose.loc["A", "two_part"]


def test_atlas_answer_the_onset_per_forcing_point():
    atlas = pd.DataFrame(dict(
        omega=[1.0] * 5 + [1.2] * 3 + [1.4],
        a=[2.0] * 5 + [2.0] * 3 + [2.0],
        N_1_minus_e=[0.4, 0.8, 1.2, 1.6, 2.0, 0.4, 1.0, 1.5, 1.0],
        two_part=[False, False, True, None, True, False, True, False, None]))
    out = T.atlas_answer(atlas)
    assert sorted(out) == [(1.0, 2.0), (1.2, 2.0)]  # the point without any verdict is left out
    p = out[(1.0, 2.0)]
    assert (p["n"], p["n_yes"], p["first_yes"], p["last_no_below"], p["clean"]) == (4, 2, 1.2, 0.8, True)
    assert p["threshold"] == pytest.approx(1.0)
    q = out[(1.2, 2.0)]
    assert (q["n"], q["n_yes"], q["first_yes"], q["last_no_below"], q["clean"]) == (3, 1, 1.0, 0.4, False)
    assert q["threshold"] == pytest.approx(0.7)
    assert T.atlas_answer(None) == {} and T.atlas_answer(atlas.iloc[:0]) == {}


# --------------------------------------------------------------------------- cross-check


def test_crosscheck_table_pairs_the_solvers_and_compares_beta_and_profiles():
    ref = _run("r", 1.0, 2.0, 0.030, 0.003, grids="cross", wall_seconds=2.0)
    lmp = _run("l", 1.0, 2.0, 0.034, 0.004, grids="cross", solver="lammps", wall_seconds=9.0)
    ref2 = _run("r2", 1.1, 2.0, 0.030, 0.0, grids="cross")
    lmp2 = _run("l2", 1.1, 2.0, 0.030, 0.0, grids="cross", solver="lammps", status="ok")
    lone = _run("l3", 1.2, 2.0, 0.02, 0.001, grids="cross", solver="lammps")
    lfail = _run("l4", 1.0, 2.0, grids="cross", solver="lammps", status="failed", lammps_kn=2e5)
    other = _run("r5", 1.0, 2.0, 0.5, 0.1, grids="maps")
    pr = _profile("r", 8, 0.030, noise=0.01 * np.array([1, -1, 0, 1, 0, -1, 1, 0]))
    pl = _profile("l", 8, 0.034, noise=0.01 * np.array([0, 1, -1, 0, 1, 0, -1, 1]), order=list(range(8))[::-1])
    out = T.crosscheck_table(pd.DataFrame([lone, lmp, ref, ref2, lmp2, lfail, other]), ["cross"],
                             pd.DataFrame(pr + pl + _profile("l4", 8, 0.03)))
    assert out["lammps_scene"].tolist() == ["l", "l4", "l2", "l3"]  # grouped by the keys, sorted by omega
    r = out.set_index("lammps_scene")
    x = r.loc["l"]
    assert {k: x[k] for k in T.CROSS_KEYS} == dict(N=8, omega=1.0, a=2.0, e=0.95, e_wall=0.95, seed=1,
                                                   transient=10, measure=20, samples_per_period=10, plate_law="sin")
    assert (x["reference_scene"], x["reference_beta"], x["reference_beta_err"], x["reference_wall_seconds"]) == (
        "r", 0.030, 0.003, 2.0)
    assert (x["lammps_beta"], x["lammps_beta_err"], x["lammps_wall_seconds"], x["lammps_kn"]) == (0.034, 0.004, 9.0, 1e5)
    # the difference's published error at its Welch–Satterthwaite dof (records without
    # beta_total_dof: 9 each, so 9 (4² + 3²)² / (4⁴ + 3⁴)): the standard errors 0.004/t(9) and
    # 0.003/t(9) in quadrature, times t(that dof)
    from analysis.inference import t_factor as tf
    nu = 9 * 25**2 / (4**4 + 3**4)
    assert x["delta_beta"] == pytest.approx(0.004) and x["z_dof"] == pytest.approx(nu)
    assert x["delta_beta_err"] == pytest.approx(0.005 * tf(nu) / tf(9))
    assert x["z_score"] == pytest.approx(0.8 * tf(9) / tf(nu))
    sr = np.array([p["sigma"] for p in pr])
    sl = np.array([p["sigma"] for p in pl])[::-1]
    zz = (sl - sr) / np.hypot(0.02 * sl, 0.02 * sr)
    chi2 = float(np.sum(zz**2))
    assert x["profile_chi2"] == pytest.approx(chi2, rel=1e-9) and x["profile_dof"] == 8
    assert x["profile_p"] == pytest.approx(stats.chi2.sf(chi2, 8), rel=1e-9)
    assert x["worst_bead"] == int(np.argmax(np.abs(zz))) + 1 and x["worst_z"] == pytest.approx(zz[np.argmax(np.abs(zz))])
    assert (x["reference_sigma_top"], x["lammps_sigma_top"]) == (sr[-1], sl[-1])
    assert x["reference_sigma_top_err"] == pytest.approx(0.02 * sr[-1]) and x["lammps_sigma_top_err"] == pytest.approx(0.02 * sl[-1])
    assert x["reference_exp_intercept"] == pytest.approx(_expected_exp(pr)[1], rel=1e-9)
    assert x["lammps_exp_p"] == pytest.approx(_expected_exp(sorted(pl, key=lambda p: p["bead"]))[4], rel=1e-9)
    f = r.loc["l4"]  # a failed lammps run: its profile is not compared
    assert f["lammps_status"] == "failed" and f["lammps_kn"] == 2e5 and f["reference_scene"] == "r"
    assert math.isnan(f["profile_chi2"]) and math.isnan(f["lammps_exp_p"]) and pd.isna(f["worst_bead"])
    z = r.loc["l2"]  # both errors 0: no z-score
    assert z["delta_beta"] == 0.0 and z["delta_beta_err"] == 0.0 and math.isnan(z["z_score"])
    assert math.isnan(z["profile_chi2"])  # no profiles
    assert pd.isna(r.loc["l3", "reference_scene"]) and pd.isna(r.loc["l3", "delta_beta"])  # no reference run
    assert list(out.columns) == T.CROSS_KEYS + ["initial"] + [  # the extra keys the table has
        "lammps_scene", "lammps_status", "lammps_beta", "lammps_beta_err", "lammps_regime", "lammps_kn",
        "lammps_normal", "lammps_wall_seconds", "lammps_error", "reference_scene", "reference_status",
        "reference_beta", "reference_beta_err", "reference_regime", "reference_wall_seconds", "delta_beta",
        "delta_beta_err", "z_score", "z_dof", "profile_chi2", "profile_dof", "profile_p", "worst_bead", "worst_z",
        "reference_sigma_top", "reference_sigma_top_err", "lammps_sigma_top", "lammps_sigma_top_err",
        "reference_exp_intercept", "lammps_exp_intercept", "reference_exp_p", "lammps_exp_p"]
    assert (x["lammps_status"], x["lammps_regime"], x["lammps_normal"], x["reference_status"]) == (
        "ok", "irregular", "hooke", "ok")
    assert x["reference_regime"] == "irregular" and pd.isna(x["lammps_error"]) and f["lammps_error"].startswith("Sim")
    assert x["lammps_exp_intercept"] == pytest.approx(_expected_exp(sorted(pl, key=lambda p: p["bead"]))[1])
    assert x["reference_exp_p"] == pytest.approx(_expected_exp(pr)[4], rel=1e-9)
    assert T.CROSS_KEYS == ["N", "omega", "a", "e", "e_wall", "seed", "transient", "measure",
                            "samples_per_period", "plate_law"]
    assert T.CROSS_EXTRA_KEYS == ["initial", "initial_gap", "width", "geometry"]


def test_profile_columns_need_two_profiles_of_one_length():
    pr, pl = pd.DataFrame(_profile("r", 8, 0.03)), pd.DataFrame(_profile("l", 8, 0.03))
    for a, b in ((None, pl), (pr, None), (pr, pl.iloc[:7]), (pr.iloc[:0], pl.iloc[:0])):
        out = T._profile_columns(a, b)
        assert math.isnan(out["profile_chi2"]) and out["worst_bead"] is None
        assert math.isnan(out["reference_exp_intercept"]) and math.isnan(out["lammps_sigma_top"])
    out = T._profile_columns(pr, pl)
    assert out["profile_chi2"] == pytest.approx(0.0, abs=1e-20) and out["profile_p"] == pytest.approx(1.0)
    assert out["reference_exp_intercept"] == pytest.approx(-3.0) and out["lammps_exp_p"] == pytest.approx(1.0)
    short = pd.DataFrame(_profile("r", 3, 0.03))  # too short for beta: no exponential columns
    out = T._profile_columns(short, short)
    assert math.isnan(out["reference_exp_intercept"]) and math.isnan(out["lammps_exp_p"])
    assert out["profile_dof"] == 3 and out["worst_bead"] == 1


def test_fit_rows_leave_out_points_without_a_wavelength():
    pts = _maxima([2.0, 2.5, 3.0, 3.5, 4.0], [1.0] * 5, "f/2", noise=[1.0, -2.0, 0.5, 1.5, 0.0])
    pts.loc[4, "lambda"] = math.inf
    extra = [("mine", pts.assign(**{"lambda": [1.0, math.nan, math.nan, 2.0, math.inf]}))]
    rows = T._fit_rows(pts, "a", 3, extra)
    assert [(r["group"], r["n"]) for r in rows] == [("all maxima", 4), ("branch f/2", 4), ("mine", 2)]
    assert rows[2]["slope"] is None and rows[2]["x"] == "a" and rows[2]["x_intercept"] is None
    f = pts.iloc[:4]
    _check_weighted_line(rows[0], f["a"].to_numpy(), f["lambda"].to_numpy(), f["lambda_err"].to_numpy())
    assert T._fit_rows(pts.iloc[:0], "a", 3) == []
    assert rows[2] == dict(x="a", group="mine", n=2, slope=None, slope_err=None, intercept=None, intercept_err=None,
                           x_intercept=None, x_intercept_err=None, chi2_red=None, weighted=None)


@pytest.mark.parametrize("col", ["solver", "N", "e", "e_wall", "omega", "a", "transient", "measure",
                                 "samples_per_period", "plate_law", "initial_gap", "width", "geometry",
                                 "reference_dt", "lammps_kn"])
def test_touching_runs_that_differ_in_a_physics_column_are_two_runs(col):
    base = dict(initial_gap=0.0, width=1.0, geometry="column", reference_dt=1e-3)
    one, two = _run("t1", 1, 2, seed=1, **base), _run("t2", 1, 2, seed=2, **base)
    assert T._distinct_runs(pd.DataFrame([one, two]))["scene_id"].tolist() == ["t1"]
    two[col] = "other" if isinstance(two[col], str) else two[col] * 2 + 1
    assert T._distinct_runs(pd.DataFrame([one, two]))["scene_id"].tolist() == ["t1", "t2"]


def test_crosscheck_pairs_only_runs_of_one_initial_state():
    """A cross-check grid may list initial: [touching, random] (or several initial gaps); the
    LAMMPS run of each initial state is compared with the reference run of that state."""
    rows = [_run("r-touch", 0.9, 2.0, 0.030, 0.001, grids="cross"),
            _run("r-rand", 0.9, 2.0, 0.050, 0.001, grids="cross", initial="random"),
            _run("r-rand2", 0.9, 2.0, 0.060, 0.001, grids="cross", initial="random", initial_gap=0.3),
            _run("l-rand2", 0.9, 2.0, 0.061, 0.001, grids="cross", initial="random", initial_gap=0.3,
                 solver="lammps"),
            _run("l-rand", 0.9, 2.0, 0.051, 0.001, grids="cross", initial="random", solver="lammps"),
            _run("l-touch", 0.9, 2.0, 0.031, 0.001, grids="cross", solver="lammps")]
    rows = [dict(r, initial_gap=r.get("initial_gap", 0.5), width=100.0, geometry="column1d") for r in rows]
    out = T.crosscheck_table(pd.DataFrame(rows), ["cross"])
    pairs = dict(zip(out["lammps_scene"], out["reference_scene"]))
    assert pairs == {"l-touch": "r-touch", "l-rand": "r-rand", "l-rand2": "r-rand2"}
    assert out["delta_beta"].tolist() == pytest.approx([0.001] * 3)
    assert set(zip(out["lammps_scene"], out["initial"], out["initial_gap"])) == {
        ("l-touch", "touching", 0.5), ("l-rand", "random", 0.5), ("l-rand2", "random", 0.3)}


def test_crosscheck_pairs_runs_whose_key_column_is_empty_for_both():
    rows = [_run("r", 0.9, 2.0, 0.030, 0.001, grids="cross", initial_gap=np.nan),
            _run("l", 0.9, 2.0, 0.031, 0.001, grids="cross", initial_gap=np.nan, solver="lammps")]
    out = T.crosscheck_table(pd.DataFrame(rows), ["cross"])
    assert out["lammps_scene"].tolist() == ["l"] and out["reference_scene"].tolist() == ["r"]
    assert out["delta_beta"].item() == pytest.approx(0.001)


# --------------------------------------------------------------------------- second round of mutants


def test_trajectory_table_melts_only_the_bead_columns(tmp_path):
    p = tmp_path / "x.csv"
    p.write_text("# scene x\nt,plate,z1,step,z2\n0.0,0.1,0.5,7,1.5\n")  # a column that is no bead
    out = T.trajectory_table([p], ["X"])
    assert sorted(zip(out["bead"], out["z"])) == [("z1", 0.5), ("z2", 1.5)]
    assert "step" not in out.columns and len(out) == 2


def test_in_grids_a_scene_without_grids_is_in_no_grid_whatever_its_name():
    s = pd.DataFrame(dict(grids=[None, "XXXX", math.nan, ""]))
    assert T.in_grids(s, ["XXXX"]).tolist() == [False, True, False, False]
    assert T.in_grids(s, [""]).tolist() == [True, False, True, True]  # only the empty name matches nothing


def test_distinct_runs_without_seed_column_and_with_an_unsorted_index():
    g = pd.DataFrame([_run("t1", 1, 2), _run("t2", 1, 2), _run("r1", 1, 2, initial="random")]).drop(columns="seed")
    assert T._distinct_runs(g)["scene_id"].tolist() == ["t1", "r1"]  # the first copy kept
    rows = [_run("r9", 1, 2, seed=9, initial="random"), _run("t5", 1, 2, seed=5), _run("r1", 1, 2, seed=1, initial="random"),
            _run("t2", 1, 2, seed=2), _run("r4", 1, 2, seed=4, initial="random")]
    g = pd.DataFrame(rows, index=[40, 7, 30, 2, 11])
    out = T._distinct_runs(g)
    assert out["scene_id"].tolist() == ["r9", "r1", "t2", "r4"] and out.index.tolist() == [40, 30, 2, 11]


def test_modal_regime_a_tie_keeps_the_representatives_regime_even_when_it_sorts_last():
    assert T._modal_regime(["T", "2T"], "T") == ("T", 0.5)
    assert T._modal_regime(["2T", "irregular", "irregular", "2T"], "irregular") == ("irregular", 0.5)
    rows = [_run("s1", 1, 2, 0.03, 0.004, seed=1, initial="random", regime="T"),
            _run("s2", 1, 2, 0.03, 0.004, seed=2, initial="random", regime="2T")]
    c = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert (c["scene_id"], c["regime"], c["regime_share"]) == ("s1", "T", 0.5)  # s1 names the cell


def test_combine_seeds_columns_of_single_run_and_all_failed_cells():
    added = {"n_runs", "n_seeds", "beta_seed_sem", "beta_prop_err", "regime_share"}
    single = pd.DataFrame([_run("a", 1, 2, 0.02, 0.002), _run("b", 2, 2, 0.03, 0.003)], index=[5, 9])
    out = T.combine_seeds(single)
    assert set(out.columns) == set(single.columns) | added and out.index.tolist() == [0, 1]
    assert out["beta_seed_sem"].isna().all() and out["regime_share"].tolist() == [1.0, 1.0]
    failed = pd.DataFrame([_run("f1", 1, 2, seed=1, initial="random", status="failed"),
                           _run("f2", 1, 2, seed=2, initial="random", status="failed")], index=[3, 8])
    out = T.combine_seeds(failed)
    assert set(out.columns) == set(failed.columns) | added and out.index.tolist() == [0]
    r = out.iloc[0]
    for c in ("beta_prop_err", "beta_seed_sem", "regime_share"):
        assert isinstance(r[c], float) and math.isnan(r[c]), c
    assert (r["n_runs"], r["n_seeds"], r["scene_id"]) == (2, 0, "f1")


def test_combine_seeds_one_ok_run_among_several_warns_of_nothing():
    import warnings

    rows = [_run("x1", 1, 2, 0.04, 0.005, seed=1, initial="random"),
            _run("x2", 1, 2, seed=2, initial="random", status="failed")]
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no std of one value (ddof=1: a RuntimeWarning and NaN)
        c = T.combine_seeds(pd.DataFrame(rows)).iloc[0]
    assert math.isnan(c["beta_seed_sem"]) and c["beta_total_err"] == 0.005


def test_fit_quality_p_equal_to_the_threshold_is_exponential(monkeypatch):
    noise = 0.02 * np.array([0.3, -0.5, 1.0, -1.2, 0.4, 0.9, -0.7, 0.2, -0.3, 0.6])
    prof = pd.DataFrame(_profile("a", 10, 0.3, noise=noise, rel_err=0.01))
    row = pd.Series(_run("a", 1, 2))
    p = T._fit_quality(row, prof)["exp_p"]
    assert p == pytest.approx(_expected_exp(_profile("a", 10, 0.3, noise=noise, rel_err=0.01))[4], rel=1e-9)
    monkeypatch.setattr(T.M, "EXP_P_MIN", p)  # the documented rule: p >= EXP_P_MIN accepts
    assert T._fit_quality(row, prof)["exponential"] is True
    monkeypatch.setattr(T.M, "EXP_P_MIN", float(np.nextafter(p, 1.0)))
    assert T._fit_quality(row, prof)["exponential"] is False


def test_map_table_maxima_by_value_use_the_footprint_size():
    beta = BETA.copy()
    beta[FAILED] = np.nan
    for size in (3, 5):
        tab = T.map_table(_grid_scenes(), None, SLICE, grids=["maps"], size=size)
        want0, _ = _brute_maxima(beta, ERR, 0.0, size=size)
        assert sorted(tab.loc[tab["is_max_by_value"], "scene_id"]) == sorted(
            f"c{i}{j}" for i, j in zip(*np.nonzero(want0))) == (["c11", "c13", "c34"] if size == 3 else [])  # 5 x 5: a cell without beta next to each


def test_lambda_fit_table_a_group_too_small_for_a_line_does_not_end_the_table():
    few = T.lambda_fit_table(_maxima([2.0, 2.5], [1.0, 1.1], "f/2"))
    assert few[["x", "group", "n"]].values.tolist() == [["a", "all maxima", 2], ["a", "branch f/2", 2],
                                                       ["a_omega", "all maxima", 2], ["a_omega", "branch f/2", 2]]
    cells = _maxima([1.0, 1.5, 2.0], [1.0] * 3, "f/2", noise=[0.5, -1, 0.5])
    cells = cells.assign(beta=TWO_PI / cells["lambda"], beta_total_err=1e-4, status="ok")
    mx = pd.concat([_maxima([2.0, 2.5, 3.0], [1.0, 1.1, 0.9], "f/2", noise=[1, -1, 0.5]),
                    _maxima([2.0, 3.0], [1.3, 1.4], "f/4")], ignore_index=True)
    out = T.lambda_fit_table(mx, cells)
    assert out["group"].tolist() == ["all maxima", "branch f/2", "branch f/4", T.ALL_CELLS] * 2
    r = out.set_index(["x", "group"]).loc[("a", T.ALL_CELLS)]  # after the f/4 group without a line
    # the cells' line is unweighted although every cell has an error (weights ~ 1/λ⁴ would pull it
    # along the bottom of the cloud)
    lr = stats.linregress(cells["a"].to_numpy(), cells["lambda"].to_numpy())
    assert r["weighted"] == False and r["n"] == 3  # noqa: E712
    assert r["slope"] == pytest.approx(lr.slope, rel=1e-9) and r["intercept"] == pytest.approx(lr.intercept, rel=1e-9)
    assert r["slope_err"] == pytest.approx(lr.stderr, rel=1e-9)


def test_atlas_answer_a_point_without_verdict_before_others():
    atlas = pd.DataFrame(dict(omega=[0.8, 0.8, 1.0, 1.0], a=[2.0] * 4, N_1_minus_e=[0.4, 0.8, 0.4, 0.8],
                              two_part=[None, None, False, True]))
    out = T.atlas_answer(atlas)
    assert sorted(out) == [(1.0, 2.0)]
    p = out[(1.0, 2.0)]
    assert (p["n"], p["n_yes"], p["first_yes"], p["last_no_below"], p["clean"]) == (2, 1, 0.8, 0.4, True)
    assert p["threshold"] == pytest.approx(0.6)


def test_profile_columns_defaults_are_nan_and_a_failed_reference_fit_leaves_the_lammps_fit():
    out = T._profile_columns(None, None)
    assert out["worst_bead"] is None
    for k, v in out.items():
        if k != "worst_bead":
            assert isinstance(v, float) and math.isnan(v), k
    pr, pl = pd.DataFrame(_profile("r", 8, 0.03)), pd.DataFrame(_profile("l", 8, 0.034))
    pr.loc[3, "sigma"] = 0.0  # bead 4 in the fit range: no exponential fit of the reference
    out = T._profile_columns(pr, pl)
    assert math.isnan(out["reference_exp_intercept"]) and math.isnan(out["reference_exp_p"])
    assert out["lammps_exp_intercept"] == pytest.approx(-3.0, abs=1e-9) and out["lammps_exp_p"] == pytest.approx(1.0)
    (sr, er), (sl, el) = (p[["sigma", "sigma_err"]].to_numpy().T for p in (pr, pl))
    assert out["profile_chi2"] == pytest.approx(float(np.sum((sl - sr) ** 2 / (el**2 + er**2))), rel=1e-9)
