"""The readings in combination (issue 35, analysis.studies.readings.combos and combos_report): the grid,
the analysis readings reading the physics readings' runs, each combination's analysis against the
one-change readings it combines, the score and the diagnosis on constructed inputs, and the check
of the page's second block."""
from __future__ import annotations

import copy
import math

import numpy as np
import pandas as pd
import pytest
import yaml

from analysis.beta import fit_beta
from analysis.errors import SceneError
from analysis.studies.readings import combos as C
from analysis.studies.readings import combos_report as CR
from analysis.studies.readings import plan as RD
from analysis.studies.readings import rules as RS
from analysis.verdicts import FIG3

BASE = {"geometry": "column1d", "plate_law": "sin", "transient": 100, "measure": 300, "samples_per_period": 20,
        "seed": 1, "initial": "touching", "solver": "reference",
        "reference": {"method": "exact", "regularization": "cluster", "v_stick": 1e-4, "tc": 1e-4,
                      "max_events_per_period": 1000000}}
SECTION = yaml.safe_load(open("config/paper_readings.yaml", encoding="utf-8"))["paper_readings"]


def section(**combos):
    s = copy.deepcopy(SECTION)
    s["combos"].update(combos)
    return s


CS = C.settings(SECTION, BASE)


# --------------------------------------------------------------------------- the grid


def test_the_committed_grid_has_216_combinations_of_9_physics_readings():
    assert len(CS.physics) == 9 and len(CS.analyses) == 4 * 2 * 3 and len(CS.combos) == 216
    assert len(set(CS.combos)) == 216
    assert [C.Physics(*p).name for p in C.PHYSICS] == [p.name for p in CS.physics]  # the config is the plan
    names = [p.name for p in CS.physics]
    assert names == ["e0.95", "e0.9", "e0.85", "e0.8", "e0.95_ew0.8", "e0.95_ew0.7", "tc_e0.85", "stepped_e0.85",
                     "stepped_e0.8"]
    # the collapse model is read where today's default turns columns rigid (e <= 0.85)
    assert all(p.e <= 0.85 for p in CS.physics if p.model != "cluster")
    # the combinations' maps: every other cell of the one-change study's 9 x 13
    one = RD.settings(SECTION, BASE)
    assert set(CS.st.omegas) <= set(one.omegas) and set(CS.st.amps) <= set(one.amps)
    assert (len(CS.st.omegas), len(CS.st.amps)) == (5, 7)


def test_analysis_readings_make_no_runs_of_their_own():
    runs = [r for b in C.plan(CS) for r in b]
    per = pd.Series([r["physics"] for r in runs]).value_counts()
    cells = {(r["N"], r["omega"], r["a"]) for r in runs}
    # one run per physics reading and cell, whatever the number of analysis readings
    assert set(per.index) == {p.name for p in CS.physics} and set(per) == {len(cells)}
    assert len(runs) == len(CS.physics) * len(cells)
    assert len({(r["physics"], r["N"], r["omega"], r["a"]) for r in runs}) == len(runs)
    assert all(r["analyses"] == [a.name for a in CS.analyses] for r in runs)
    fewer = C.settings(section(phase=["all"], z=["height"], fit=["paper"]), BASE)
    assert len([r for b in C.plan(fewer) for r in b]) == len(runs)  # 1 or 24 analyses: the same runs


def test_each_physics_reading_sets_its_scene_fields():
    sc = {p.name: C.scene_of(CS, p, 10, 0.92, 2.35) for p in CS.physics}
    assert (sc["e0.95_ew0.7"].e, sc["e0.95_ew0.7"].e_wall) == (0.95, 0.7)
    assert sc["e0.85"].reference.regularization == "cluster" and sc["e0.85"].reference.method == "exact"
    assert sc["tc_e0.85"].reference.regularization == "tc" and sc["tc_e0.85"].reference.tc == 1e-4
    assert sc["stepped_e0.85"].reference.method == "stepped" and sc["stepped_e0.85"].reference.dt == 1e-3
    assert (sc["tc_e0.85"].e, sc["tc_e0.85"].e_wall) == (0.85, 0.85)


@pytest.mark.parametrize("key,value,where", [("phase", ["never"], "combos.phase"), ("z", ["log"], "combos.z"),
                                             ("fit", ["middle"], "combos.fit"),
                                             ("physics", [{"e": 0.9, "model": "soft"}], r"physics\[0\]\.model"),
                                             ("physics", [{"e": 1.5}], r"physics\[0\]\.e"),
                                             ("physics", [{"e": 0.9}, {"e": 0.9}], "combos.physics")])
def test_bad_choices_are_refused_by_name(key, value, where):
    with pytest.raises(SceneError, match=where):
        C.settings(section(**{key: value}), BASE)


def test_fit_ranges():
    assert C.fit_of("paper", 10, CS.st) == (3, 2)
    assert C.fit_of("top", 10, CS.st) == (6, 0) and C.fit_of("lower", 10, CS.st) == (1, 5)  # 6..10, 1..5
    assert C.fit_of("lower", 14, CS.st) == (1, 7)


# --------------------------------------------------------------------------- one run, every analysis


class _Scene:
    N, omega, samples_per_period = 10, 1.0, 10

    def plate(self, t):
        return 2.0 * np.sin(self.omega * t), 2.0 * self.omega * np.cos(self.omega * t)


def _samples(K=4000, seed=0):
    """Heights with an exponential spread that depends on the plate phase, 10 samples a period."""
    rng = np.random.default_rng(seed)
    t = np.arange(K) * (2 * math.pi / 10)
    mu = np.arange(10) + 1.5
    amp = np.where(np.arange(K) % 10 < 5, 1.0, 0.5)[:, None] * (1 + 0.5 * np.sin(np.arange(K) % 10))[:, None]
    return t, mu + amp * 0.02 * np.exp(0.3 * mu) * rng.standard_normal((K, 10))


ST10 = RD.settings({**SECTION, "readings": None}, BASE)
CS10 = C.Combos(st=ST10, physics=CS.physics, analyses=CS.analyses, tc=1e-4, batches=1, name="c")


@pytest.mark.parametrize("combo,reading", [("all/height/paper", "default"), ("all/height/top", "top_half"),
                                           ("all/index/paper", "bead_index"), ("fixed/height/paper", "phase_fixed"),
                                           ("impact/height/paper", "phase_impact"), ("max/height/paper", "phase_max")])
def test_a_combination_of_one_change_is_that_reading(combo, reading):
    t, z = _samples()
    a = C.analyse(z, t, _Scene(), C.Analysis(*combo.split("/")), CS10)
    b = RD.analyse(z, t, _Scene(), reading, ST10)
    for k in ("beta", "beta_total_err", "lambda", "beta_lower", "beta_upper", "regime"):
        assert a[k] == (pytest.approx(b[k], rel=1e-12) if isinstance(b[k], float) else b[k]), k
    np.testing.assert_allclose(a["sigma"], b["sigma"], rtol=1e-12)


def test_the_phase_is_chosen_before_z_becomes_the_bead_index():
    t, z = _samples()
    an = C.Analysis("max", "index", "lower")
    r = C.analyse(z, t, _Scene(), an, CS10)
    bins = RD.phase_bins(t, 1.0, 10)
    j = int(round(r["phase"] / (2 * math.pi) * 10)) % 10
    sel = z[bins == j]
    np.testing.assert_allclose(r["zbar"], np.arange(1, 11), atol=1e-12)  # the index, not the phase's heights
    assert r["beta"] == pytest.approx(fit_beta(np.arange(1, 11), sel.std(axis=0), 1, 5).beta, rel=1e-9)
    # the phase of largest beta under the combination's own z and fit range
    betas = [fit_beta(np.arange(1, 11), z[bins == k].std(axis=0), 1, 5).beta for k in range(10)]
    assert j == int(np.argmax(betas))


# --------------------------------------------------------------------------- the score on constructed inputs


def _rows(names, regimes, physics="e0.95"):
    """Rows and profiles of the combinations ``names`` (one physics reading): the Fig. 3 points with the
    paper's regime, maps N = 10, 12, 14 of 3 x 3 cells whose regimes alternate between ``regimes``."""
    rows, profs = [], []
    for lab, w, a, reg, *_ in FIG3:
        sid = f"{physics}/fig3{lab}"
        for n in names:
            rows.append(dict(reading=n, physics=physics, grid="fig3", scene_id=sid, N=10, e=0.95, e_wall=0.95,
                             omega=w, a=a, status="ok", regime=reg[0], beta=0.01, beta_err=0.001,
                             beta_total_err=0.001, beta_lower=0.01, beta_upper=0.01,
                             **{"lambda": 2 * math.pi / 0.01, "lambda_err": 2 * math.pi * 0.001 / 0.01**2}))
        two = lab in ("(b)", "(c)")
        zb = 0.5 + np.concatenate([[0.0], np.cumsum(1.0 + np.array([0.1] * 4 + [0.8] * 5 if two else [0.1] * 9))])
        profs += [dict(scene_id=sid, bead=i + 1, zbar=zb[i], zbar_err=0.01, sigma=0.1, sigma_err=0.01) for i in range(10)]
    for N in (10, 12, 14):
        for i, w in enumerate((1.0, 1.1, 1.2)):
            for j, a in enumerate((3.0, 3.5, 4.0)):
                for n in names:
                    rows.append(dict(reading=n, physics=physics, grid="maps", scene_id=f"{physics}/{N}/{w}/{a}", N=N,
                                     e=0.95, e_wall=0.95, omega=w, a=a, status="ok", regime=regimes[(i + j) % 2],
                                     beta=0.01, beta_err=0.001, beta_total_err=0.001, beta_lower=0.02, beta_upper=0.01))
    return pd.DataFrame(rows), pd.DataFrame(profs)


def test_the_score_is_the_one_change_studys_with_the_combinations_parts():
    names = ["e0.95|all/height/paper", "e0.95|max/index/lower"]
    rows, prof = _rows(names, ("T", "2T"))
    bad, bprof = _rows(["e0.8|all/height/paper"], ("irregular", "irregular"), physics="e0.8")
    rows, prof = pd.concat([rows, bad]), pd.concat([prof, bprof])
    scores, long = C.score_table(rows, prof, names + ["e0.8|all/height/paper"])
    ref, _ = RS.score_table(rows, prof, names + ["e0.8|all/height/paper"])
    pd.testing.assert_frame_equal(scores.drop(columns=["physics", "phase_reading", "z", "fit"]), ref)
    s = scores.set_index("reading")
    assert list(s["score"]) == [10, 10, 7]  # 7 + 3 regimes; the e0.8 maps have no T and 2T
    assert s.loc["e0.95|max/index/lower", ["physics", "phase_reading", "z", "fit"]].tolist() == \
        ["e0.95", "max", "index", "lower"]
    assert len(long) == 3 * RS.N_STATEMENTS


def _score_row(name, score=5, ratio=10.0, lam="differs", regular=("agrees",) * 3, maxima=12.0):
    r = dict(reading=name, score=score, closeness=abs(math.log(ratio)), median_ratio=ratio, maxima_ratio=maxima,
             lambda_scale=lam, lambda_line="inconclusive", aomega_c="inconclusive", slope=math.nan,
             slope_err=math.nan, aomega_c_value=math.nan, aomega_c_err=math.nan)
    r.update({f"regular_N{N}": v for N, v in zip((10, 12, 14), regular)})
    r.update({f"fig3{lab}": "agrees" for lab in ("(a)", "(b)", "(b')", "(c)", "(d)", "(e)", "(e')")})
    phys, an = C.split_name(name)
    r.update(physics=phys, **dict(zip(("phase_reading", "z", "fit"), an.split("/"))))
    return r


def test_reproduces_needs_the_size_of_lambda_and_both_regimes_in_every_map():
    assert C.reproduces(_score_row("x", lam="agrees"))
    assert not C.reproduces(_score_row("x", lam="inconclusive"))
    assert not C.reproduces(_score_row("x", lam="agrees", regular=("agrees", "differs", "agrees")))
    assert not C.reproduces(_score_row("x", lam="agrees", regular=("agrees", "agrees", "inconclusive")))


def test_the_diagnosis_says_none_or_names_the_combination():
    two = C.Combos(st=CS.st, physics=CS.physics[:1], analyses=(C.Analysis("all", "height", "paper"),
                                                              C.Analysis("max", "index", "lower")),
                   tc=1e-4, batches=1, name="c")
    a, b = two.combos
    none = pd.DataFrame([_score_row(a, ratio=30.0, maxima=40.0),
                         _score_row(b, score=4, ratio=1.5, lam="agrees", regular=("agrees", "differs", "differs"))])
    text = CR.diagnosis(none, two)
    assert text.startswith("**Diagnosis.** None of the 2 combinations")
    assert "at best 30" in text and "at most 1 of the 3 maps" in text and f"`{a}`" in text
    yes = none.copy()
    yes.loc[1, ["regular_N12", "regular_N14"]] = "agrees"
    text = CR.diagnosis(yes, two)
    assert text.startswith("**Diagnosis.** 1 of 2 combinations reproduce") and f"`{b}`" in text
    assert "1.5" in text and "1 of them are at the paper's stated e = e′ = 0.95" in text
    assert "0 read Δ over all phases" in text  # max/index/lower is not the paper's stated analysis


# --------------------------------------------------------------------------- the page's second block


def test_a_stale_combinations_block_fails_the_check(tmp_path, monkeypatch):
    from analysis.blocks import BEGIN, END
    from analysis.studies.readings import report as DOC

    names = ["e0.95|all/height/paper", "e0.95|all/height/top"]
    one_rows, one_prof = _rows(["default"], ("T", "2T"), physics="default")
    one_scores, _ = RS.score_table(one_rows, one_prof, ["default"])
    rows, prof = _rows(names, ("T", "2T"))
    rows["cpu_seconds"] = 0.5
    scores, _ = C.score_table(rows, prof, names)
    res = tmp_path / "results"
    (res / "combos").mkdir(parents=True)
    one_rows.to_csv(res / "rows.csv", index=False)
    one_scores.to_csv(res / "scores.csv", index=False)
    pd.DataFrame(columns=list(RD.CURVE_KEYS)).to_csv(res / "curves.csv", index=False)
    CR.runs_table(rows).to_csv(res / "combos" / "runs.csv", index=False)
    scores.to_csv(res / "combos" / "scores.csv", index=False)
    committed = tmp_path / "committed"
    monkeypatch.setattr(DOC, "COMMITTED", str(committed))
    mark = lambda n: f"{BEGIN.format(name=n)}\nSTALE-TEXT\n{END.format(name=n)}\n"  # noqa: E731
    doc, readme = tmp_path / "readings.md", tmp_path / "README.md"
    doc.write_text("# page\n\n" + mark("readings") + "\n## combos\n\n" + mark("readings-combos") + "\n# the end\n",
                   encoding="utf-8")
    readme.write_text("# readme\n" + mark("readings-combos-headline"), encoding="utf-8")
    c = yaml.safe_load(open("config.yaml", encoding="utf-8"))
    c["paper_readings"] = section(physics=[{"e": 0.95}], phase=["all"], z=["height"], fit=["paper", "top"])
    c["paper_readings"]["points"] = [{"name": "P", "N": 10, "omega": 0.925, "a": 2.5}]
    conf = tmp_path / "config.yaml"
    conf.write_text(yaml.safe_dump(c, allow_unicode=True), encoding="utf-8")
    args = ["--results", str(res), "--doc", str(doc), "--readme", str(readme), "--config", str(conf)]
    fresh = args + ["--combos", str(res / "combos")]
    assert DOC.main(args + ["--check"]) == 2  # no committed copies yet: an error, not a pass
    assert DOC.main(fresh + ["--check"]) == 1
    assert DOC.main(fresh) == 0  # the page, the README and the committed copies
    assert (committed / "scores.csv").is_file() and (committed / "runs.csv").is_file()
    assert DOC.main(fresh + ["--check"]) == 0 and DOC.main(args + ["--check"]) == 0
    page = doc.read_text(encoding="utf-8")
    assert "STALE-TEXT" not in page and page.endswith("# the end\n") and "| `e0.95|all/height/top` |" in page
    assert "**Diagnosis.**" in page and "`e0.95|all/height/paper`" in page and "λ_paper" not in page
    assert "STALE-TEXT" not in readme.read_text(encoding="utf-8")
    # one changed number in the committed scores makes the page stale
    cs = pd.read_csv(committed / "scores.csv")
    cs.loc[1, "median_ratio"] = 99.0
    cs.to_csv(committed / "scores.csv", index=False)
    assert DOC.main(args + ["--check"]) == 1
    # fresh results that differ from the committed copies fail too, though the page is theirs
    assert DOC.main(fresh) == 0 and DOC.main(fresh + ["--check"]) == 0
    scores.loc[1, "median_ratio"] = 99.0
    scores.to_csv(res / "combos" / "scores.csv", index=False)
    assert DOC.main(fresh + ["--check"]) == 1
    DOC.main(fresh)
    # an edited README line is stale
    readme.write_text(readme.read_text(encoding="utf-8").replace("closest", "nearest"), encoding="utf-8")
    assert DOC.main(args + ["--check"]) == 1
