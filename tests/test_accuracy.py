"""Accuracy and cost bookkeeping (analysis/studies/accuracy/, issue 5).

* errors are zero against themselves and grow when a setting is made coarse (synthetic profiles
  with a known bias; real LAMMPS runs of a resting column whose error must fall with kn);
* the ensemble statistics: pooled profile = the one statistics path on all samples; jackknife
  errors vanish for identical runs and match the textbook error for independent Gaussian runs;
* the Pareto front, the reference choice, the cheapest-setting table, the CSV columns;
* the column-drop evidence against results exact for its models (TC: only the first collision
  dissipates; ICM at e = 0.7 collapses);
* a tiny quick-mode run of the pipeline functions end to end, and the Snakemake target's dry run.
"""
from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.studies import accuracy as A
from analysis.errors import SceneError
from analysis.io import write_csv_atomic
from analysis.scene import Scene
from analysis.stats import summarize

REPO = Path(__file__).resolve().parent.parent
CRIT = {"rel_tol": 0.02, "n_sigma": 2.0, "beta_zero": 1e-6}


# --------------------------------------------------------------------------- synthetic measurements


def synthetic_runs(beta=0.1, N=10, K=4000, R=4, bias=0.0, seed=0):
    """R runs of N beads with sigma_i = exp(beta zbar_i) * (1 + bias * i), Gaussian, independent samples."""
    rng = np.random.default_rng(seed)
    zbar = np.arange(N) * 1.2 + 0.5
    sig = np.exp(beta * zbar) * (1.0 + bias * np.arange(N))
    return [zbar + sig * rng.standard_normal((K, N)) for _ in range(R)]


def as_measurement(zs, label="x", order=(1.0,), spp=20):
    st = A.ensemble_stats(zs, spp)
    m = {"setting": {"method": "tc", "label": label, "order": list(order), "transient": 0, "window": 1,
                     "value": 1.0 / order[0], "value2": None},
         "status": "ok", "seeds_done": list(range(len(zs))), "cpu_seconds": 1.0}
    m.update(A.jsonable(st))
    return m


def test_errors_are_zero_against_itself():
    m = as_measurement(synthetic_runs())
    c = A.compare(m, m, CRIT)
    assert c["beta_diff"] == 0.0 and c["sigma_rms"] == 0.0
    assert c["beta_resolved"] and c["criterion"] == "beta"
    assert c["reach"] is True and c["reach_sigma"] is True
    assert c["beta_floor"] > 0 and c["sigma_floor"] > 0  # two independent copies would differ by this


def test_errors_grow_when_the_setting_is_coarse():
    best = as_measurement(synthetic_runs(seed=1, R=8))
    errs = []
    for bias in (0.0, 0.01, 0.05, 0.2):
        c = A.compare(as_measurement(synthetic_runs(seed=2, bias=bias)), best, CRIT)
        errs.append((c["beta_rel_err"], c["sigma_rms"], c["reach"]))
    b, s, reach = zip(*errs)
    assert list(s) == sorted(s) and s[-1] > 10 * s[0]
    assert b[-1] > b[1] > b[0] * 0.5  # beta error grows with the bias (the unbiased one is noise)
    assert reach[0] is True and reach[-1] is False


def test_zero_beta_uses_the_profile_and_the_shape_tolerance():
    # rigid column: every bead has the same sigma, beta_best = 0
    rng = np.random.default_rng(3)
    K, N = 2000, 10
    common = rng.standard_normal(K)
    zs = [np.arange(N)[None, :] + 1.5 * common[:, None] + 0 * rng.standard_normal((K, N))]
    best = as_measurement(zs)
    assert abs(best["beta"]) < 1e-12
    same = A.compare(best, best, CRIT)
    assert same["criterion"].startswith("sigma") and same["reach"] is True
    # a tilted profile: ln sigma changes by 0.1 over the fit range -> beta ~ 0.1/H, beyond 0.02/H
    tilt = [np.arange(N)[None, :] + 1.5 * np.exp(0.1 / 5.0 * np.arange(N))[None, :] * common[:, None]]
    c = A.compare(as_measurement(tilt), best, CRIT)
    assert math.isnan(c["beta_rel_err"])
    assert c["beta_tol_abs"] == pytest.approx(0.02 / 5.0)  # H_fit = zbar_8 - zbar_3 = 5
    assert c["reach_beta"] is False and c["reach"] is False
    small = [np.arange(N)[None, :] + 1.5 * np.exp(0.002 / 5.0 * np.arange(N))[None, :] * common[:, None]]
    c2 = A.compare(as_measurement(small), best, CRIT)
    assert c2["reach_beta"] is True and c2["reach"] is True


# --------------------------------------------------------------------------- ensemble statistics


def test_pooled_profile_is_the_one_statistics_path():
    zs = synthetic_runs(R=3, K=500)
    st = A.ensemble_stats(zs, 20)
    ref = summarize(np.concatenate(zs), 20)
    assert np.allclose(st["sigma"], ref["sigma"]) and np.allclose(st["zbar"], ref["zbar"])
    assert st["beta"] == ref["beta"]
    assert len(st["betas"]) == 3 and st["se_kind"].startswith("jackknife")


def test_jackknife_errors():
    z = synthetic_runs(R=1, K=500)[0]
    st = A.ensemble_stats([z, z.copy(), z.copy()], 20)  # identical runs: no scatter
    assert np.allclose(st["sigma_se"], 0, atol=1e-12) and st["beta_se"] == pytest.approx(0, abs=1e-12)
    # independent Gaussian samples: SE(zbar_i) = sigma_i / sqrt(total samples) within sampling noise
    zs = synthetic_runs(R=16, K=2000, seed=5)
    st = A.ensemble_stats(zs, 20)
    expect = st["sigma"] / math.sqrt(16 * 2000)
    ratio = np.asarray(st["zbar_se"]) / expect
    assert 0.6 < ratio.mean() < 1.4
    # one run: block errors of analysis.stats
    one = A.ensemble_stats(zs[:1], 20)
    assert one["se_kind"].startswith("blocks")
    assert np.allclose(one["sigma_se"], summarize(zs[0], 20)["sigma_err"])


# --------------------------------------------------------------------------- Pareto front, reference choice


def test_pareto_front():
    cost = [1, 2, 3, 4, 5, 2, np.nan]
    err = [0.5, 0.4, 0.45, 0.1, 0.1, 0.6, 0.01]
    m = A.pareto_front(cost, err)
    assert m.tolist() == [True, True, False, True, False, False, False]
    # equal points: neither dominates the other
    assert A.pareto_front([1, 1], [0.2, 0.2]).tolist() == [True, True]


def _ladder(method, betas, ses, sig_scale=None):
    rows = []
    for k, (b, se) in enumerate(zip(betas, ses)):
        sig = np.exp(b * np.arange(10.0)) * (1 if sig_scale is None else sig_scale[k])
        rows.append({"setting": {"method": method, "label": f"{method}{k}", "order": [float(k)],
                                 "transient": 0, "window": 1, "value": 10.0 ** -k, "value2": None},
                     "status": "ok", "beta": b, "beta_se": se, "sigma": sig.tolist(),
                     "sigma_se": (0.001 * sig).tolist(), "zbar": np.arange(10.0).tolist()})
    return rows


def test_choose_reference_is_the_first_converged_ladder():
    conv = _ladder("cluster", [0.05, 0.041, 0.0401], [0.001] * 3)
    wobbly = _ladder("tc", [0.02, 0.06, 0.1], [0.001] * 3)
    r = A.choose_reference({"cluster": conv, "tc": wobbly}, ["cluster", "tc"], CRIT)
    assert r["method"] == "cluster" and r["converged"] and r["setting"]["label"] == "cluster2"
    r = A.choose_reference({"cluster": wobbly, "tc": conv}, ["cluster", "tc"], CRIT)
    assert r["method"] == "tc" and r["converged"]
    r = A.choose_reference({"cluster": wobbly, "tc": wobbly}, ["cluster", "tc"], CRIT)
    assert r["method"] == "cluster" and not r["converged"] and "no reference ladder converged" in r["reason"]
    # a sigma profile that still moves is not converged even if beta agrees
    moving = _ladder("cluster", [0.04, 0.04, 0.04], [0.001] * 3, sig_scale=[1.0, 1.1, 1.2])
    assert not A.ladder_convergence(moving, CRIT)["converged"]


def test_cheapest_and_csv_columns():
    best = as_measurement(synthetic_runs(seed=1, R=8), "best")
    ladders = {"tc": [], "lammps_hooke": []}
    for k, bias in enumerate((0.2, 0.0, 0.0)):
        m = as_measurement(synthetic_runs(seed=10 + k, bias=bias), f"tc{k}", order=(float(k + 1),))
        m["cpu_seconds"] = [1.0, 5.0, 2.0][k]
        ladders["tc"].append(m)
    failed = {"setting": {"method": "lammps_hooke", "label": "kn=1e4 df=50", "order": [1e4, 50],
                          "transient": 0, "window": 1, "value": 1e4, "value2": 50.0},
              "status": "failed", "error_message": "overlap", "cpu_seconds": 0.5}
    ladders["lammps_hooke"].append(failed)
    best["setting"]["label"] = "tc2 [best]"
    best_doc = {"best": best, "reference": {"method": "tc", "setting": ladders["tc"][2]["setting"]},
                "windows": []}
    rows, prof = A.scene_table("s", True, ladders, best_doc, CRIT)
    df = pd.DataFrame(rows, columns=A.CSV_COLUMNS)
    assert list(df.columns) == A.CSV_COLUMNS and set(rows[0]) == set(A.CSV_COLUMNS)
    for col in ("scene", "method", "setting", "beta_rel_err", "sigma_rms", "beta_se", "cpu_seconds",
                "events", "reach"):
        assert col in df.columns
    assert len(df) == 5 and df["is_best"].sum() == 1 and len(prof) == 4 * 10
    ch = A.cheapest(df).set_index("method")
    assert ch.loc["tc", "setting"] == "tc2"  # the biased tc0 is cheapest but does not reach
    assert not ch.loc["lammps_hooke", "reached"] and "none ran" in ch.loc["lammps_hooke", "note"]
    table = A.readme_table(df)
    assert "| s | tc | tc2 |" in table


# --------------------------------------------------------------------------- configuration


def test_config_yaml_section_loads_and_bad_keys_are_named():
    sec = yaml.safe_load((REPO / "config" / "accuracy.yaml").read_text())["accuracy"]
    for mode in ("full", "quick"):
        cfg = A.load_config(sec, mode)
        assert {"fluid", "dense_e08", "dense_e07", "dense_e05", "resting", "p2T"} <= set(cfg.scenes)
        assert cfg.scenes["resting"].Gamma < 1 and 4.5 < cfg.scenes["p2T"].Gamma < 5.5
        assert set(cfg.methods()) == set(A.METHODS)
    # the defaults the code uses are config.yaml's section (there is no other copy of them)
    for mode in sec["modes"]:
        assert A.load_config(sec, mode).spec == A.load_config(None, mode).spec, mode
    assert A.load_config(sec, "precise").scene_names == ["fluid"]
    with pytest.raises(SceneError, match="accuracy.modes.quick.windowz"):
        A.load_config({"modes": {"quick": {**sec["modes"]["quick"], "windowz": 3}}}, "quick")
    with pytest.raises(SceneError, match=r"accuracy.scenes.x.e"):
        A.load_config({"scenes": {"x": {"e": 2.0}}})
    with pytest.raises(SceneError, match="accuracy.mode"):
        A.load_config({"mode": "nope"})
    with pytest.raises(SceneError, match="ladders.lammps_hooke.kn"):
        A.load_config({"modes": {"full": {**sec["modes"]["full"],
                                          "ladders": {"lammps_hooke": {"kn": [-1]}}}}}, "full")
    with pytest.raises(SceneError, match="accuracy.criteria.rel_tol"):
        A.load_config({"criteria": {"rel_tol": "two percent"}})
    with pytest.raises(SceneError, match="accuracy.modes.quick.scenes"):
        A.load_config({"modes": {"quick": {**sec["modes"]["quick"], "scenes": ["nowhere"]}}}, "quick")


def test_config_yaml_schema_and_code_agree():
    """config.yaml's section validates against the schema, gives every key the code reads, and the
    schema's defaults are what the code fills in; every key the schema allows is one the code uses."""
    sec = yaml.safe_load((REPO / "config" / "accuracy.yaml").read_text())["accuracy"]
    A.check_section(sec)  # raises ConfigError naming the key on disagreement
    schema = A.section_schema()
    props = schema["properties"]
    assert set(props) == set(A.config.SECTION_KEYS) == set(sec), "top-level keys: schema, code, config.yaml"
    assert set(props["criteria"]["properties"]) == set(A.config.CRITERIA) == set(sec["criteria"])
    cfg = A.load_config(None)
    assert cfg.criteria == {k: float(v) for k, v in sec["criteria"].items()}
    assert cfg.reference_order == sec["reference_order"] and cfg.mode == sec["mode"]
    assert set(props["reference_order"]["items"]["enum"]) == set(A.REFERENCE_LADDERS)
    mode_schema = props["modes"]["additionalProperties"]
    assert set(mode_schema["properties"]["ladders"]["properties"]) == set(A.METHODS)
    for mode, spec in sec["modes"].items():
        resolved = A.load_config(None, mode).spec
        assert set(resolved) <= set(mode_schema["properties"]), mode
        for k, v in spec.items():  # config.yaml's values are used as given
            if k != "ladders":
                assert resolved[k] == v, (mode, k)
        for m, ls in spec["ladders"].items():
            for k, v in ls.items():
                assert resolved["ladders"][m][k] == v, (mode, m, k)
    # a mode that leaves the optional keys out gets the schema's defaults (and the documented rules)
    bare = {"transient": 1, "window": 2, "seeds": 1,
            "ladders": {"cluster": {"values": [1e-3]}, "lammps_hertz": {"kn": [1e4]}}}
    spec = A.load_config({"modes": {"bare": bare}}, "bare").spec
    mp = mode_schema["properties"]
    assert spec["max_events_per_period"] == mp["max_events_per_period"]["default"]
    assert spec["windows"] == mp["windows"]["default"]
    lp = mp["ladders"]["properties"]["lammps_hertz"]["properties"]
    assert spec["ladders"]["lammps_hertz"]["dt_fraction"] == lp["dt_fraction"]["default"]
    assert spec["ladders"]["lammps_hertz"]["extra"] == lp["extra"]["default"]
    assert spec["best"] == {"window": 8.0, "seeds": 2} and spec["max_cpu_seconds"] == math.inf


def test_ladder_settings():
    cfg = A.load_config(None, "full")
    tc = A.ladder(cfg, "dense_e07", "tc")
    assert [s.label for s in tc] == ["tc=1e-3", "tc=3e-4", "tc=1e-4", "tc=3e-5", "tc=1e-5"]
    sc = tc[-1].scene(cfg.scenes["dense_e07"], 3)
    assert sc.reference.tc == 1e-5 and sc.seed == 3 and sc.e == 0.7 and sc.reference.regularization == "tc"
    hk = A.ladder(cfg, "fluid", "lammps_hooke")
    assert [(s.value, s.value2) for s in hk] == [(1e4, 50), (1e5, 20), (1e5, 50), (1e5, 100), (1e6, 50), (1e7, 50)]
    assert hk[0].scene(cfg.scenes["fluid"], 1).solver == "lammps" and len(hk[0].seeds) == 3
    w = A.window_ladder(cfg, tc[-1])
    assert [s.window for s in w] == [50, 100, 200, 400, 800, 1600]
    assert min(w[0].seeds) > A.WINDOW_SEED0 and min(A.best_setting(cfg, tc[-1]).seeds) > A.BEST_SEED0


# --------------------------------------------------------------------------- evidence


def test_column_drop_models():
    tc = A.column_drop(10, 0.7, 0.7, "tc", 1e-4)
    # gaps (1e-9) << t_c: only bead 1's first collision with the plate dissipates
    assert tc["restitution"] == pytest.approx((0.7 + 9) / 10, abs=1e-9)
    icm = A.column_drop(10, 0.7, 0.7, "icm")
    assert icm["collapse"] and icm["restitution"] == 0.0
    clu = A.column_drop(10, 0.7, 0.7, "cluster", 1e-6)
    assert clu["restitution"] == pytest.approx(0.0, abs=1e-9)  # collapse continued by sticking
    # no collapse at e = 0.95: the cluster model is the ICM
    assert A.column_drop(10, 0.95, 0.95, "cluster", 1e-6)["restitution"] == pytest.approx(
        A.column_drop(10, 0.95, 0.95, "icm")["restitution"], abs=1e-9)


# --------------------------------------------------------------------------- tiny real runs


def test_measure_records_failures_and_costs():
    base = Scene.from_dict(dict(N=10, omega=0.9, a=2.0, e=0.5, e_wall=0.5, initial="random",
                                samples_per_period=10, transient=2, measure=3))
    s = A.Setting("stepped", "dt=1e-2", A.reference_changes("stepped", 1e-2, 10**6), (100.0,), (1,), 2.0, 20.0, 1e-2)
    m = A.measure(base, s, log=lambda _: None)
    assert m["status"] in ("ok", "failed") and m["cpu_seconds"] >= 0
    b = A.Setting("tc", "tc=1e-4", A.reference_changes("tc", 1e-4, 1000), (1e4,), (1, 2), 2.0, 3.0, 1e-4)
    m = A.measure(base, b, log=lambda _: None)  # ~1e5 events per period: over a budget of 1000
    assert m["status"] == "failed" and "budget" in m["error_message"]
    assert m["failed_events_per_period"] > 1000 and m.get("sigma") is None


def test_resting_column_lammps_error_falls_with_kn():
    """A real, deterministic case: a column riding a plate at Gamma < 1.  Hard spheres ride it
    exactly; soft ones are compressed by ~ (g + plate acceleration) / kn, so the sigma error must
    fall with kn, and the reference measured against itself has error 0."""
    base = Scene.from_dict(dict(N=6, omega=0.9, a=1.0, e=0.9, e_wall=0.9, initial="touching",
                                samples_per_period=10, transient=2, measure=4))
    ref = A.Setting("cluster", "v_stick=1e-6", A.reference_changes("cluster", 1e-6, 10**6), (1e6,), (1,), 2.0, 4.0)
    best = A.measure(base, ref, log=lambda _: None)
    assert A.compare(best, best, CRIT)["sigma_rms"] == 0.0
    errs = []
    for kn in (3e3, 3e4):
        s = A.Setting("lammps_hooke", f"kn={kn:g}", {"solver": "lammps", "lammps": {"kn": kn, "dt_fraction": 30}},
                      (kn, 30.0), (1,), 2.0, 4.0, kn, 30.0)
        m = A.measure(base, s, log=lambda _: None)
        assert m["status"] == "ok", m["error_message"]
        errs.append(A.compare(m, best, CRIT)["sigma_rms"])
    assert 0 < errs[1] < errs[0]


def test_tiny_pipeline(tmp_path):
    sec = {"mode": "tiny", "scenes": {"dense": {"e": 0.7, "e_wall": 0.7, "dense": True,
                                                "description": "tiny dense"}},
           "base": {"N": 8, "omega": 0.9, "a": 2.0, "samples_per_period": 10, "initial": "random"},
           "modes": {"tiny": {"transient": 3, "window": 6, "seeds": 2, "best": {"window": 12, "seeds": 2},
                              "windows": [3, 6], "max_events_per_period": 200000,
                              "ladders": {"tc": {"values": [1e-3, 3e-4]}, "cluster": {"values": [1e-3, 1e-5]},
                                          "stepped": {"values": [1e-3]}}}}}
    cfg = A.load_config(sec)
    docs, best = A.run_scene_all(cfg, "dense", log=lambda _: None)
    assert best["reference"]["method"] in ("cluster", "tc")
    df, prof = A.build_tables(cfg, {"dense": docs}, {"dense": best})
    assert list(df.columns) == A.CSV_COLUMNS
    assert set(df["method"]) == {"tc", "cluster", "stepped", "window"}
    bestrow = df[df["is_best"]].iloc[0]
    assert bestrow["sigma_rms"] == 0 and bestrow["reach"]
    ok = df[df["status"] == "ok"]
    assert (ok["cpu_seconds"] > 0).all() and (ok["events"] > 0).all()
    write_csv_atomic(tmp_path / "accuracy.csv", df)
    back = pd.read_csv(tmp_path / "accuracy.csv")
    fronts = A.pareto_plot(back, tmp_path / "pareto.png", "tiny", cfg.criteria)
    assert (tmp_path / "pareto.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and fronts["y1"]
    text = A.verdict("dense", cfg.scenes["dense"], "tiny dense", True, back, prof, best,
                     [A.column_drop(8, 0.7, 0.7, "tc", 1e-4), A.column_drop(8, 0.7, 0.7, "icm")], cfg.criteria)
    for part in ("## Best converged answer", "## 1. Do the reference", "## 2. Does LAMMPS", "## 3. Why",
                 "## 4. The reference here"):
        assert part in text
    summary = A.summary_markdown(cfg, back, {"dense": A.verdict_headline("dense", back, best)})
    assert "| dense | cluster |" in summary


def test_snakemake_target_dry_run(tmp_path):
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"), "--directory", str(tmp_path),
           "--configfile", str(REPO / "config.yaml"), "-n", "accuracy_cost", "--config", "accuracy={mode: quick}"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    cfg = A.load_config(yaml.safe_load((REPO / "config" / "accuracy.yaml").read_text())["accuracy"], "quick")
    n, m = len(cfg.scenes), len(cfg.methods())
    for rule, count in (("accuracy_ladder", n * m), ("accuracy_best", n), ("accuracy_evidence", n),
                        ("accuracy_pareto", n), ("accuracy_verdict", n), ("accuracy_table", 1),
                        ("accuracy_summary", 1), ("accuracy_cost", 1)):
        assert f"{rule}" in out and any(line.split() == [rule, str(count)] for line in out.splitlines()), rule
    assert "results/accuracy/quick/summary.md" in out


# --------------------------------------------------------------------------- verdict texts (issue 16)


def _q1_table(tc_betas, cluster_betas, tc_ses=(0.001, 0.001)):
    """CSV rows (read back through a CSV file, as the rules do) and the best document of a synthetic
    dense scene whose best answer is cluster's finest rung: tc ladder with the given betas."""
    ladders = {"tc": _ladder("tc", tc_betas, list(tc_ses)), "cluster": _ladder("cluster", cluster_betas, [0.001] * 2)}
    for r in ladders["tc"] + ladders["cluster"]:
        r["cpu_seconds"], r["events_per_period"], r["regime"] = 1.0, 1e3, "T"
    ref = A.choose_reference(ladders, ["cluster", "tc"], CRIT)
    best = dict(ladders[ref["method"]][-1])
    best["setting"] = {**best["setting"], "label": best["setting"]["label"] + " [best]"}
    best_doc = {"reference": ref, "best": best, "windows": []}
    rows, prof = A.scene_table("s", True, ladders, best_doc, CRIT)
    return pd.DataFrame(rows, columns=A.CSV_COLUMNS), pd.DataFrame(prof), best_doc


def _answer(text):
    return next(line for line in text.splitlines() if line.startswith("Answer:"))


def _roundtrip(df, tmp_path, name="a.csv"):
    write_csv_atomic(tmp_path / name, df)
    return pd.read_csv(tmp_path / name)


def test_verdict_says_which_regularization_converges(tmp_path):
    """The dense_e08 case: the cluster ladder converged, the TC ladder did not (and its finest rung
    is far from the cluster answer).  The answer must not be a bare "No"."""
    sc = Scene.from_dict(dict(N=10, omega=0.9, a=2.0, e=0.8, e_wall=0.8))
    df, prof, best_doc = _q1_table([0.01, 0.04], [0.0, 0.0])
    assert best_doc["reference"]["method"] == "cluster" and best_doc["reference"]["converged"]
    assert not best_doc["reference"]["ladders"]["tc"]["converged"]
    back = _roundtrip(df, tmp_path)
    ans = _answer(A.verdict("s", sc, "synthetic", True, back, prof, best_doc, None, CRIT))
    assert ans.startswith("Answer: **Only the cluster ladder converges**"), ans
    assert "**No**" not in ans
    # both converge, to different answers: "No"
    df2, prof2, doc2 = _q1_table([0.04, 0.04], [0.0, 0.0])
    assert doc2["reference"]["ladders"]["tc"]["converged"]
    ans2 = _answer(A.verdict("s", sc, "synthetic", True, _roundtrip(df2, tmp_path), prof2, doc2, None, CRIT))
    assert ans2.startswith("Answer: **No**: both ladders converge, to different answers"), ans2
    # both converge to one answer: "Yes"
    df3, prof3, doc3 = _q1_table([0.0, 0.0], [0.0, 0.0])
    ans3 = _answer(A.verdict("s", sc, "synthetic", True, _roundtrip(df3, tmp_path), prof3, doc3, None, CRIT))
    assert ans3.startswith("Answer: **Yes**"), ans3


def test_regularization_answer_cases():
    f = A.regularization_answer
    assert f(True, True, True, True).startswith("**Yes**")
    assert f(True, True, False, True).startswith("**No**")
    assert f(False, True, False, True).startswith("**Only the cluster ladder converges**")
    assert f(True, False, True, False).startswith("**Only the TC ladder converges**")
    assert f(False, True, True, True).startswith("**Not shown**")
    assert f(False, False, False, False).startswith("**Not shown**")
    assert not any(f(a, b, c, d).startswith("**No**") for a in (True, False) for b in (True, False)
                   for c in (True, False) for d in (True, False) if not (a and b))


def test_texts_print_no_nan_and_cut_no_word(tmp_path):
    sc = Scene.from_dict(dict(N=10, omega=0.9, a=2.0, e=0.8, e_wall=0.8))
    df, prof, best_doc = _q1_table([0.01, 0.04], [0.0, 0.0])
    long = ("scene column1d_N10_w0.9_a2_e0.5_ew0.5_reference_s1: beads passed through each other "
            "(gap -3.2e-05 d) at event 12345 after 17.3 periods, an unusually long explanation follows here")
    failed = {"scene": "s", "dense": True, "method": "stepped", "setting": "dt=1e-2", "value": 1e-2,
              "is_reference": False, "is_best": False, "status": "failed", "error_message": long,
              "cpu_seconds": 0.1, "seeds": 0, "transient": 0, "window": 1}
    df = pd.concat([df, pd.DataFrame([failed], columns=A.CSV_COLUMNS)], ignore_index=True)
    back = _roundtrip(df, tmp_path)
    text = A.verdict("s", sc, "synthetic", True, back, prof, best_doc, None, CRIT)
    summary = A.summary_markdown(A.load_config(None, "quick"), back,
                                 {"s": A.verdict_headline("s", back, best_doc)})
    words = set(long.replace(",", " ").split())
    for doc in (text, summary):
        for line in doc.splitlines():
            if line.startswith("|"):
                cells = [c.strip() for c in line.strip("|").split("|")]
                assert "nan" not in [c.lower() for c in cells], line
                for c in cells:
                    if "beads passed" in c or c.startswith("scene column1d") or "none ran" in c:
                        for w in c.replace("none ran:", "").replace("…", "").replace(",", " ").split():
                            assert w in words, (w, c)  # whole words of the message only
    assert "…" in summary  # the long message was shortened, at a word boundary
    assert A.text.clip("abc def ghi", 5) == "abc …" and A.text.clip(float("nan")) == ""


# --------------------------------------------------------------------------- the Pareto figure (issue 16)


def _pareto_rows(resolved: bool):
    """Synthetic CSV rows of one scene: ladders with errors falling with cost, numerically-zero
    errors (deterministic rungs equal to the best) crowded at nearly the same cost, and the best."""
    rows = []

    def add(method, setting, cpu, err, floor=0.01, best=False):
        r = {k: None for k in A.CSV_COLUMNS}
        r.update(scene="s", method=method, setting=setting, status="ok", cpu_seconds=cpu, is_best=best,
                 is_reference=best, beta_resolved=resolved, sigma_rms=err, sigma_floor=floor,
                 beta_rel_err=err if resolved else None, beta_rel_floor=floor if resolved else None,
                 beta_diff=(err if not resolved else err * 0.04), beta_floor=floor * 0.04,
                 beta_tol_abs=None if resolved else 0.004)
        rows.append(r)

    for k, (v, c, e) in enumerate([("1e-3", 0.07, 0.3), ("1e-4", 1.1, 0.5)]):
        add("tc", f"tc={v}", c, e)
    for v, c in (("1e-3", 0.0087), ("1e-4", 0.02), ("1e-5", 0.043)):
        add("cluster", f"v_stick={v}", c, 1e-14 if not resolved else 0.05)
    for w, c in (("15", 0.048), ("30", 0.066), ("60", 0.085)):
        add("window", f"W={w}T", c, 1e-14 if not resolved else 0.1)
    add("stepped", "dt=1e-2", 0.008, 0.026)
    add("stepped", "dt=1e-3", 0.064, 0.0026)
    add("lammps_hooke", "kn=1e4 df=50", 1.6, 0.016)
    add("lammps_hooke", "kn=1e5 df=50", 3.3, 0.044)
    add("lammps_hertz", "kn=1e4 df=50", 0.55, 0.22)
    add("cluster", "v_stick=1e-5 [best: W=120T, R=3]", 0.18, 0.0, best=True)
    return pd.DataFrame(rows, columns=A.CSV_COLUMNS)


@pytest.mark.parametrize("resolved", [True, False])
def test_pareto_figure_is_readable(resolved):
    from figure_checks import assert_readable

    import matplotlib.pyplot as plt

    d = _pareto_rows(resolved)
    fig, fronts = A.pareto_figure(d, "synthetic", CRIT)
    try:
        assert_readable(fig)
        fig.canvas.draw()
        r = fig.canvas.get_renderer()
        for ax in fig.axes:
            # point labels: one per point, none overlapping another
            boxes = [(t.get_text(), t.get_window_extent(r)) for t in ax.texts]
            assert len(boxes) == len(d)
            for i in range(len(boxes)):
                for j in range(i + 1, len(boxes)):
                    a, b = boxes[i][1], boxes[j][1]
                    ov = min(a.x1, b.x1) - max(a.x0, b.x0) > 1 and min(a.y1, b.y1) - max(a.y0, b.y0) > 1
                    assert not ov, (boxes[i][0], boxes[j][0])
            # one convention for zero errors: every zero (the best included) on the strip labelled 0
            ys = np.concatenate([c.get_offsets()[:, 1] for c in ax.collections if len(c.get_offsets())])
            zero_tick = [t for t in ax.get_yticks() if ax.yaxis.get_major_formatter()(t, 0) == "0"]
            assert len(zero_tick) == 1
            n_zero = int(np.isclose(ys, zero_tick[0]).sum())
            expect_zero = 1 + (0 if resolved else 6)
            assert n_zero == expect_zero, (n_zero, expect_zero)
            # the legend is off the data: below the axes, no point inside it
            leg = ax.get_legend().get_window_extent(r)
            assert leg.y1 <= ax.get_window_extent(r).y0
            # the tolerance line of an absolute axis is not a relative one
            labels = [t.get_text() for t in ax.get_legend().get_texts()]
            tol = [t for t in labels if "tolerance" in t]
            assert len(tol) == 1
            absolute = ax is fig.axes[0] and not resolved
            assert ("absolute" in tol[0]) == absolute and ("%" in tol[0]) == (not absolute), tol
            assert ("absolute" in ax.get_ylabel()) == absolute
        figleg = fig.legends[0].get_window_extent(r)
        for ax in fig.axes:
            assert figleg.x0 >= ax.get_window_extent(r).x1  # the methods legend is right of both panels
        assert fronts["y1"] and all("best" not in s for s in fronts["y0"] + fronts["y1"])
    finally:
        plt.close(fig)


def test_a_failed_lammps_rung_leaves_no_file(tmp_path, monkeypatch):
    """A LAMMPS rung that fails (here: a bead-bead overlap beyond the guard at kn = 1e4, Gamma = 5)
    is recorded with LAMMPS's message, and its run directory is removed (no file outside the rules'
    declared outputs and logs)."""
    import tempfile

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))
    base = Scene.from_dict(dict(N=10, omega=1.15, a=3.75, e=0.95, e_wall=0.95, initial="random",
                                samples_per_period=20, transient=2, measure=2))
    s = A.Setting("lammps_hertz", "kn=1e4 df=50", {"solver": "lammps", "lammps": {"normal": "hertz", "kn": 1e4,
                                                                                  "dt_fraction": 50.0}},
                  (1e4, 50.0), (1,), 2.0, 2.0, 1e4, 50.0)
    m = A.measure(base, s, log=lambda _: None)
    assert m["status"] == "failed" and "overlap" in m["error_message"], m
    assert "(log:" not in m["error_message"]
    assert list(tmp_path.iterdir()) == []
