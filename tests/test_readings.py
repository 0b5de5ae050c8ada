"""The readings study of issue 25 (analysis.studies.readings.plan, analysis.studies.readings.rules, analysis.readings_doc):
each reading changes what it claims and nothing else, the score against hand-built tables, the
refusals of bad input."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis.studies.readings import plan as RD
from analysis.studies.readings import rules as RS
from analysis.beta import fit_beta
from analysis.errors import SceneError
from analysis.reference.engine import Column, integrate_stepped
from analysis.stats import classify_regime, summarize

BASE = {"geometry": "column1d", "plate_law": "sin", "transient": 100, "measure": 300, "samples_per_period": 20,
        "seed": 1, "initial": "touching", "solver": "reference",
        "reference": {"method": "exact", "regularization": "cluster", "v_stick": 1e-4, "tc": 1e-4,
                      "max_events_per_period": 1000000}}


def cfg(**over):
    c = dict(readings=list(RD.READINGS), N=[10, 12, 14], omega={"start": 0.8, "stop": 1.0, "step": 0.1},
             a=[2.0, 3.0], transient=10, measure=20, samples_per_period=10, dt=1e-3, phase=0.0,
             fit={"first": 3, "last_from_top": 2}, points=[{"name": "P", "N": 10, "omega": 0.925, "a": 2.5}],
             batches=3)
    c.update(over)
    return c


ST = RD.settings(cfg(), BASE)


# --------------------------------------------------------------------------- refusals


def test_an_unknown_reading_is_refused_with_the_known_ones():
    with pytest.raises(SceneError) as exc:
        RD.settings(cfg(readings=["default", "e_0.5"]), BASE)
    msg = str(exc.value)
    assert "paper_readings.readings" in msg and "e_0.5" in msg
    assert all(name in msg for name in RD.READINGS)


@pytest.mark.parametrize("phase", [-0.1, 2 * math.pi, 7.0, math.nan, "0", True])
def test_a_phase_outside_0_2pi_is_refused_with_its_name(phase):
    with pytest.raises(SceneError, match=r"paper_readings\.phase"):
        RD.settings(cfg(phase=phase), BASE)
    assert RD.check_phase(0.0) == 0.0 and RD.check_phase(math.pi) == math.pi


@pytest.mark.parametrize("fit,N", [({"first": 3, "last_from_top": 6}, 10), ({"first": 8, "last_from_top": 1}, 10),
                                   ({"first": 5, "last_from_top": 4}, 10)])
def test_a_fit_range_of_fewer_than_3_beads_is_refused_with_its_name(fit, N):
    with pytest.raises(SceneError, match=r"paper_readings\.fit.*at least 3 beads"):
        RD.settings(cfg(fit=fit, N=[N]), BASE)
    with pytest.raises(SceneError, match=r"paper_readings\.fit\.first"):
        RD.check_fit_range(0, 2, 10)
    assert RD.check_fit_range(3, 2, 8) == (3, 2)  # beads 3..6: 4 beads


def test_default_is_always_scored():
    st = RD.settings(cfg(readings=["log10"]), BASE)
    assert st.readings == ("default", "log10")


# --------------------------------------------------------------------------- physics readings: the scene


def _diff(a, b):
    da, db = a.to_dict(), b.to_dict()
    out = {k for k in da if da[k] != db[k] and k != "reference"}
    out |= {f"reference.{k}" for k in da["reference"] if da["reference"][k] != db["reference"][k]}
    return out


@pytest.mark.parametrize("name,changed", [("e_0.9", {"e", "e_wall"}), ("e_0.7", {"e", "e_wall"}),
                                          ("stepped_approaching", {"reference.method"}),
                                          ("stepped_every_pair", {"reference.method"})])
def test_a_physics_reading_changes_its_scene_field_alone(name, changed):
    d = RD.scene_of(ST, "default", 10, 0.9, 2.0)
    s = RD.scene_of(ST, name, 10, 0.9, 2.0)
    assert _diff(d, s) == changed
    assert d.e == d.e_wall == 0.95 and d.reference.method == "exact" and d.reference.regularization == "cluster"
    if name.startswith("e_"):
        assert s.e == s.e_wall == float(name[2:])
    else:
        assert s.reference.dt == 1e-3  # the paper's dt (the default's dt is the same number)


def test_analysis_readings_read_the_default_runs():
    assert all(RD.physics_of(r) == "default" for r in RD.ANALYSIS)
    assert all(RD.physics_of(r) == r for r in RD.READINGS if r not in RD.ANALYSIS)
    batches = RD.plan(ST)
    runs = [r for b in batches for r in b]
    assert len(batches) == 3 and {r["physics"] for r in runs} == {r for r in RD.READINGS if r not in RD.ANALYSIS}
    default = [r for r in runs if r["physics"] == "default"]
    assert all(set(r["readings"]) == {"default", *RD.ANALYSIS} for r in default)
    keys = [(r["physics"], r["N"], r["omega"], r["a"]) for r in runs]
    assert len(keys) == len(set(keys))  # one run per physics and cell
    n_cells = 3 * 3 * 2 + 7 + 1 - 2  # maps + Fig. 3 + the named point; Fig. 3(a) is a map cell, P is Fig. 3(b)
    assert len(default) == n_cells and len(runs) == 7 * n_cells


# --------------------------------------------------------------------------- the stepped collision rule


def test_every_pair_collides_an_overlapping_separating_pair_and_approaching_leaves_it():
    """Two free beads overlapping by 0.01 d and separating (no gravity): the approaching reading
    leaves them alone, the every-pair reading applies Eq. (4) in the first step."""
    col = Column(N=2, omega=1.0, a=0.0, e=0.5, e_wall=0.5, g=0.0, regularization="none")
    z0, v0 = [5.0, 5.99], [-0.1, 0.1]
    ts = np.array([0.05])
    a = integrate_stepped(col, z0, v0, ts, 1e-3)
    b = integrate_stepped(col, z0, v0, ts, 1e-3, every_pair=True)
    assert a.counts["pair"] == 0 and b.counts["pair"] >= 1
    np.testing.assert_allclose(a.extra["v_end"], v0, rtol=0, atol=1e-15)
    assert b.extra["v_end"][1] - b.extra["v_end"][0] < 0.2  # the relative speed changed


def test_the_two_stepped_readings_agree_without_overlapping_separating_pairs():
    """A head-on collision of two beads: both readings collide once at the same exact time."""
    col = Column(N=2, omega=1.0, a=0.0, e=0.5, e_wall=0.5, regularization="none")
    z0, v0 = [5.0, 8.0], [2.0, -1.0]
    ts = np.linspace(0.0, 1.5, 151)
    a = integrate_stepped(col, z0, v0, ts, 1e-2)
    b = integrate_stepped(col, z0, v0, ts, 1e-2, every_pair=True)
    np.testing.assert_array_equal(a.z, b.z)


# --------------------------------------------------------------------------- analysis readings: the samples


class _Scene:
    N, omega, samples_per_period = 10, 1.0, 10

    def plate(self, t):
        return 2.0 * np.sin(self.omega * t), 2.0 * self.omega * np.cos(self.omega * t)


def _samples(K=4000, seed=0):
    """Heights with an exponential spread that depends on the plate phase (a larger spread in the
    first half of the period), 10 samples per period starting at phase 0."""
    rng = np.random.default_rng(seed)
    spp = 10
    t = np.arange(K) * (2 * math.pi / spp)
    mu = np.arange(10) + 1.5
    ph = np.arange(K) % spp
    amp = np.where(ph < 5, 1.0, 0.5)[:, None]
    z = mu + amp * 0.02 * np.exp(0.3 * mu) * rng.standard_normal((K, 10))
    return t, z


@pytest.mark.parametrize("reading", ["default", *RD.ANALYSIS])
def test_every_analysis_reading_keeps_the_regime_of_the_positions(reading):
    t, z = _samples()
    res = RD.analyse(z, t, _Scene(), reading, ST)
    assert res["regime"] == classify_regime(z[::10])


def test_default_is_summarize_and_log10_divides_beta_by_ln10():
    t, z = _samples()
    d = RD.analyse(z, t, _Scene(), "default", ST)
    s = summarize(z, 10)
    assert d["beta"] == s["beta"] and d["beta_total_err"] == s["beta_total_err"] and d["lambda"] == s["lambda"]
    g = RD.analyse(z, t, _Scene(), "log10", ST)
    for k in ("beta", "beta_err", "beta_stat_err", "beta_total_err", "beta_lower", "beta_upper"):
        assert g[k] == pytest.approx(d[k] / math.log(10), rel=1e-12)
    assert g["lambda"] == pytest.approx(d["lambda"] * math.log(10), rel=1e-12)
    assert g["sigma"] == d["sigma"] and g["zbar"] == d["zbar"]


def test_top_half_and_bead_index_change_the_fit_alone():
    t, z = _samples()
    d = RD.analyse(z, t, _Scene(), "default", ST)
    top = RD.analyse(z, t, _Scene(), "top_half", ST)
    assert top["sigma"] == d["sigma"] and top["zbar"] == d["zbar"]
    assert top["beta"] == pytest.approx(fit_beta(d["zbar"], d["sigma"], 6, 0).beta, rel=1e-12)  # beads 6..10
    idx = RD.analyse(z, t, _Scene(), "bead_index", ST)
    np.testing.assert_allclose(idx["sigma"], d["sigma"], rtol=1e-12)
    np.testing.assert_allclose(idx["zbar"], np.arange(1, 11), rtol=0, atol=1e-12)
    assert idx["beta"] == pytest.approx(fit_beta(np.arange(1, 11), d["sigma"]).beta, rel=1e-9)


def test_gaps_fit_the_spread_of_the_gaps_against_the_mid_heights():
    t, z = _samples()
    g = RD.analyse(z, t, _Scene(), "gaps", ST)
    gaps, mid = np.diff(z, axis=1), 0.5 * (z[:, 1:] + z[:, :-1])
    np.testing.assert_allclose(g["sigma"], gaps.std(axis=0), rtol=1e-10)
    np.testing.assert_allclose(g["zbar"], mid.mean(axis=0), rtol=1e-12)
    assert g["beta"] == pytest.approx(fit_beta(mid.mean(axis=0), gaps.std(axis=0)).beta, rel=1e-9)  # pairs 3..7


def test_phase_readings_use_the_samples_of_one_plate_phase():
    t, z = _samples()
    bins = RD.phase_bins(t, 1.0, 10)
    np.testing.assert_array_equal(bins, np.arange(len(t)) % 10)
    st = RD.settings(cfg(phase=2 * math.pi * 0.7), BASE)  # bin 7: the small spread
    f = RD.analyse(z, t, _Scene(), "phase_fixed", st)
    sel = z[bins == 7]
    np.testing.assert_allclose(f["sigma"], sel.std(axis=0), rtol=1e-12)
    assert f["phase"] == pytest.approx(2 * math.pi * 0.7) and f["beta"] == pytest.approx(
        fit_beta(sel.mean(axis=0), sel.std(axis=0)).beta, rel=1e-12)
    phis, betas = RD.beta_of_phase(z, t, 1.0, 10)
    m = RD.analyse(z, t, _Scene(), "phase_max", ST)
    assert m["phase"] == phis[int(np.argmax(betas))] and m["beta"] == pytest.approx(np.max(betas), rel=1e-12)


def test_impact_phase_is_where_bead_1_comes_closest_to_the_plate():
    spp = 10
    t = np.arange(200) * (2 * math.pi / spp)
    zp = 2.0 * np.sin(t)
    z = np.column_stack([zp + 0.5 + 0.3 * (1 + np.cos(t - 2 * math.pi * 0.3)), zp + 2.0])  # closest at phase 0.8 pi
    sc = _Scene()
    sc.N = 2
    assert RD.impact_phase(z, t, sc) == pytest.approx(2 * math.pi * 0.8)


# --------------------------------------------------------------------------- the score, against hand-built tables


def _rows(reading, regime_of, two_part):
    """Rows and profiles of one reading: the Fig. 3 points at N = 10 with regime_of(label) and a
    two-part column where two_part(label), maps N = 10, 12, 14 of 3 x 3 cells with regimes T, 2T."""
    from analysis.verdicts import FIG3

    rows, profs = [], []
    for lab, w, a, *_ in FIG3:
        sid = f"{reading}/fig3{lab}"
        rows.append(dict(reading=reading, physics="default", grid="fig3", scene_id=sid, N=10, e=0.95, e_wall=0.95,
                         omega=w, a=a, status="ok", regime=regime_of(lab), beta=0.01, beta_err=0.001,
                         beta_total_err=0.001, beta_lower=0.01, beta_upper=0.01,
                         **{"lambda": 2 * math.pi / 0.01, "lambda_err": 2 * math.pi * 0.001 / 0.01**2}))
        gaps = [0.1] * 4 + [0.8] * 5 if two_part(lab) else [0.1] * 9
        zb = 0.5 + np.concatenate([[0.0], np.cumsum(1.0 + np.array(gaps))])
        profs += [dict(scene_id=sid, bead=i + 1, zbar=zb[i], zbar_err=0.01, sigma=0.1, sigma_err=0.01) for i in range(10)]
    for N in (10, 12, 14):
        for i, w in enumerate((1.0, 1.1, 1.2)):
            for j, a in enumerate((3.0, 3.5, 4.0)):
                rows.append(dict(reading=reading, physics="default", grid="maps", scene_id=f"{reading}/{N}/{w}/{a}",
                                 N=N, e=0.95, e_wall=0.95, omega=w, a=a, status="ok",
                                 regime=regime_of("map")[(i + j) % 2], beta=0.01, beta_err=0.001,
                                 beta_total_err=0.001, beta_lower=0.02, beta_upper=0.01))
    return pd.DataFrame(rows), pd.DataFrame(profs)


def _paper_regime(lab):
    from analysis.verdicts import FIG3

    if lab == "map":
        return ("T", "2T")
    return {x[0]: x[3][0] for x in FIG3}[lab]


def test_the_score_counts_the_statements_the_verdict_rules_accept():
    good_rows, good_prof = _rows("default", _paper_regime, lambda lab: lab in ("(b)", "(c)"))
    bad_rows, bad_prof = _rows("log10", lambda lab: ("irregular", "irregular") if lab == "map" else "irregular",
                               lambda lab: False)
    rows, prof = pd.concat([good_rows, bad_rows]), pd.concat([good_prof, bad_prof])
    scores, long = RS.score_table(rows, prof, ["default", "log10"])
    s = scores.set_index("reading")
    good = s.loc["default"]
    assert all(good[f"fig3{lab}"] == "agrees" for lab in ("(a)", "(b)", "(b')", "(c)", "(d)", "(e)", "(e')"))
    assert all(good[f"regular_N{N}"] == "agrees" for N in (10, 12, 14))
    # equal betas everywhere: no maximum of beta, so the line statements cannot be tested
    assert (good["lambda_scale"], good["lambda_line"], good["aomega_c"]) == ("inconclusive",) * 3
    assert good["score"] == 10 and good["n_inconclusive"] == 3 and good["n_maxima"] == 0
    bad = s.loc["log10"]
    # every point irregular, no two-part column: only (b'), (e), (e') keep the paper's regime
    assert [lab for lab in ("(a)", "(b)", "(b')", "(c)", "(d)", "(e)", "(e')") if bad[f"fig3{lab}"] == "agrees"] \
        == ["(b')", "(e)", "(e')"]
    assert all(bad[f"regular_N{N}"] == "differs" for N in (10, 12, 14)) and bad["score"] == 3
    assert RS.closest(scores) == "default"
    assert good["half_ratio"] == pytest.approx(2.0)  # beta_lower / beta_upper over the significant map cells
    assert len(long) == 2 * RS.N_STATEMENTS and set(long["verdict"]) <= {"agrees", "differs", "inconclusive"}


def test_closest_breaks_ties_by_the_size_of_lambda():
    scores = pd.DataFrame(dict(reading=["default", "a", "b"], score=[3, 5, 5], closeness=[2.7, 1.5, 0.4]))
    assert RS.closest(scores) == "b"
    scores.loc[2, "score"] = 4
    assert RS.closest(scores) == "a"


def test_an_e_reading_is_judged_at_the_papers_points():
    rows, prof = _rows("e_0.8", _paper_regime, lambda lab: lab in ("(b)", "(c)"))
    rows["e"] = rows["e_wall"] = 0.8
    scenes, _ = RS.campaign_frames(rows, prof, "e_0.8")
    assert (scenes["e"] == 0.95).all() and (scenes["e_true"] == 0.8).all()
    scores, _ = RS.score_table(rows, prof, ["e_0.8"])
    assert int(scores["score"].iloc[0]) == 10


# --------------------------------------------------------------------------- the page's block


def test_the_block_names_every_reading_and_the_check_finds_a_stale_page(tmp_path):
    from analysis.studies.readings import report as DOC
    from analysis.blocks import BEGIN, END

    good_rows, good_prof = _rows("default", _paper_regime, lambda lab: lab in ("(b)", "(c)"))
    scores, _ = RS.score_table(good_rows, good_prof, ["default"])
    curves = pd.DataFrame(columns=list(RD.CURVE_KEYS))
    text = DOC.block(good_rows, scores, curves, ST)
    assert "Closest reading: **`default`**" in text and "| `default` |" in text and "**10**" in text
    res = tmp_path / "results"
    res.mkdir()
    good_rows.to_csv(res / "rows.csv", index=False)
    scores.to_csv(res / "scores.csv", index=False)
    curves.to_csv(res / "curves.csv", index=False)
    doc = tmp_path / "readings.md"
    doc.write_text(f"# page\n\n{BEGIN.format(name='readings')}\nold\n{END.format(name='readings')}\n", encoding="utf-8")
    import yaml

    conf = tmp_path / "config.yaml"
    c = yaml.safe_load(open("config.yaml", encoding="utf-8"))
    c["paper_readings"] = yaml.safe_load(open("config/paper_readings.yaml", encoding="utf-8"))["paper_readings"]
    c["paper_readings"]["points"] = [{"name": "P", "N": 10, "omega": 0.925, "a": 2.5}]
    conf.write_text(yaml.safe_dump(c), encoding="utf-8")
    args = ["--results", str(res), "--doc", str(doc), "--config", str(conf), "--no-combos"]  # the combinations:
    assert DOC.main(args + ["--check"]) == 1  # tests/test_readings_combos.py
    assert DOC.main(args) == 0
    assert DOC.main(args + ["--check"]) == 0
    assert "old" not in doc.read_text(encoding="utf-8")
    assert DOC.main(["--results", str(tmp_path / "none"), "--doc", str(doc), "--config", str(conf)]) == 2


def test_a_batch_is_looked_up_by_its_number():
    batches = RD.plan(ST)
    assert RD.batch_of(batches, "002") == batches[2]
    with pytest.raises(SceneError, match="a batch 000..002"):
        RD.batch_of(batches, "003")
    with pytest.raises(SceneError, match="no paper_readings section"):
        RD.batch_of([], "000")
