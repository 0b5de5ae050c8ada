"""The geometry question's first test (analysis.studies.bizon3d.geometry): the cells, the reading
of one cell, the pooling of a gap and the verdict, on constructed inputs."""
from __future__ import annotations

import math

import numpy as np
import pytest

from analysis import inference
from analysis.studies.bizon3d import geometry as G
from analysis.studies.bizon3d import plan as plan3d

LAM_EXP, LAM_EXP_ERR = G.experimental()


# --------------------------------------------------------------------------- the cells


def test_depth_is_held_by_the_beads_per_plate_area():
    base = G.LAYERS / G.BASE_GAP
    for gap in G.GAPS:
        n = G.layers_for_gap(gap)
        assert abs(n / gap - base) / base < 0.011
    assert G.layers_for_gap(1.1) == 10 and G.layers_for_gap(5.0) == 45
    with pytest.raises(G.GeometryError, match="gap"):
        G.layers_for_gap(0.9)


def test_cells_are_the_plan_list_with_the_walls_at_their_gap():
    ps = G.points()
    assert [p.id for p in ps] == [e["id"] for e in plan3d.GEOMETRY]
    assert sorted((p.gap, p.seed) for p in ps) == sorted((g, s) for g in G.GAPS for s in G.SEEDS)
    for p in ps:
        walls = [e for e in p.scene().to_dict()["effects"]
                 if isinstance(e, dict) and e.get("name") == "side_walls"]
        assert walls == [{"name": "side_walls", "gap": p.gap}]
        assert p.params()["lambda_exp"] == pytest.approx(LAM_EXP)  # H = 10 d at every gap
        assert p.scene().N == G.layers_for_gap(p.gap)
    # seed 1 of every gap runs before any seed 2
    seeds = [p.seed for p in ps]
    assert seeds == sorted(seeds)


def test_stored_ranks_follow_the_depth_within_the_file_budget():
    assert G.store_ranks(10) == 6
    assert G.store_ranks(18) == 11
    assert G.store_ranks(45) == G.MAX_RANKS


# --------------------------------------------------------------------------- one cell


def _summary(gap, seed, verdict="f/2", lam=30.0, err=0.6, marginal=(), status="ok"):
    entry = {"verdict": verdict, "mode": 12, "lambda": lam, "err": err}
    return {"id": f"q2d_gap{gap:g}_s{seed}", "status": status, "reason": None,
            "params": {"gap": gap, "seed": seed},
            "reading": {"default": "8/0.01/1", "table": {"8/0.01/1": entry},
                        "marginal": list(marginal)}}


def test_cell_states():
    assert G.cell_reading(_summary(2.0, 1))["state"] == G.WAVE
    m = G.cell_reading(_summary(2.0, 1, marginal=["verdict f/2 / none"]))
    assert m["state"] == G.MARGINAL and "none" in m["reason"]
    f4 = G.cell_reading(_summary(2.0, 1, verdict="f/4"))
    assert f4["state"] == G.NO_WAVE and "f/4" in f4["reason"]
    undet = G.cell_reading(_summary(2.0, 1, err=0.26 * 30.0))
    assert undet["state"] == G.NO_WAVE and "undetermined" in undet["reason"]
    at = G.cell_reading(_summary(2.0, 1, err=0.2499 * 30.0))
    assert at["state"] == G.WAVE
    failed = G.cell_reading(dict(_summary(2.0, 1), status="failed", reason="lost atoms"))
    assert failed["state"] == G.FAILED and failed["reason"] == "lost atoms"


# --------------------------------------------------------------------------- one gap


def test_gap_pools_its_wave_seeds_and_leaves_the_marginal_one_out():
    rs = [G.cell_reading(_summary(2.0, 1, lam=30.0, err=0.6)),
          G.cell_reading(_summary(2.0, 2, lam=31.0, err=0.8)),
          G.cell_reading(_summary(2.0, 3, lam=45.0, err=0.5, marginal=["λ moves"]))]
    row = G.gap_row(2.0, rs, 3, LAM_EXP)
    w = np.array([1 / 0.6 ** 2, 1 / 0.8 ** 2])
    assert row["n_wave"] == 2 and row["method"] == inference.POOL_FIXED
    assert row["lambda"] == pytest.approx(float(np.sum(w * [30.0, 31.0]) / w.sum()))
    assert row["ratio"] == pytest.approx(row["lambda"] / LAM_EXP)
    assert row["ratio_err"] == pytest.approx(row["err"] / LAM_EXP)


def test_gap_without_a_wave_and_gap_not_run():
    rs = [G.cell_reading(_summary(5.0, 1, verdict="none", lam=None, err=None)),
          G.cell_reading(_summary(5.0, 2, verdict="incoherent", lam=None, err=None))]
    assert G.gap_row(5.0, rs, 2, LAM_EXP)["state"] == G.NO_WAVE
    assert G.gap_row(3.0, rs, 2, LAM_EXP)["state"] == G.NOT_RUN
    assert G.gap_row(5.0, rs, 2, LAM_EXP)["ratio"] is None


# --------------------------------------------------------------------------- the verdict


def _rows(ratios, err=0.01, gaps=G.GAPS):
    out = []
    for g, r in zip(gaps, ratios):
        if r is None:
            out.append({"gap": g, "state": G.NO_WAVE, "ratio": None})
        else:
            out.append({"gap": g, "state": G.WAVE, "ratio": r, "ratio_err": err,
                        "dof": math.inf})
    return out


def test_trend_slope_of_an_exact_line():
    t = G.trend([1.1, 2.0, 3.0, 5.0], [0.8 + 0.05 * g for g in (1.1, 2.0, 3.0, 5.0)],
                [0.01] * 4, [math.inf] * 4)
    assert t["slope"] == pytest.approx(0.05) and t["birge"] == 1.0
    assert t["chi2"] == pytest.approx(0.0, abs=1e-18)
    w = 1 / 0.01 ** 2
    x = np.array([1.1, 2.0, 3.0, 5.0])
    assert t["se"] == pytest.approx(1 / math.sqrt(w * np.sum((x - x.mean()) ** 2)))


def test_a_trend_that_moves_and_reaches_the_relation():
    v = G.verdict(_rows([0.80, 0.86, 0.92, 1.00]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_REACHES and v["widest"]["agrees"]


def test_a_trend_that_moves_but_stays_short():
    v = G.verdict(_rows([0.80, 0.82, 0.84, 0.88]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_SHORT and not v["widest"]["agrees"]


def test_a_trend_that_does_not_move():
    v = G.verdict(_rows([0.80, 0.81, 0.79, 0.80]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_NO_TREND


def test_a_trend_that_moves_away():
    v = G.verdict(_rows([0.80, 0.75, 0.70, 0.60]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_AWAY


def test_a_trend_that_overshoots_the_relation():
    v = G.verdict(_rows([0.80, 0.95, 1.10, 1.40]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_PAST


def test_a_step_back_beyond_two_sigma_is_not_step_by_step():
    v = G.verdict(_rows([0.80, 0.92, 0.86, 1.00]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_NOT_STEPWISE and v["steps_back"][0][:2] == (2.0, 3.0)
    assert v["steps_back"][0][2] == pytest.approx(0.06 / math.hypot(0.01, 0.01))
    # the same step within 2σ is a step of noise
    v = G.verdict(_rows([0.80, 0.92, 0.905, 1.00], err=0.01), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] != G.V_NOT_STEPWISE


def test_the_scatter_about_the_line_widens_the_reported_slope_error():
    t = G.trend(list(G.GAPS), [0.80, 0.95, 0.83, 0.90], [0.005] * 4, [math.inf] * 4)
    assert t["birge"] > 1 and t["dof"] == 2.0
    plain = G.trend(list(G.GAPS), [0.80, 0.95, 0.83, 0.90], [0.1] * 4, [math.inf] * 4)
    assert plain["birge"] == 1.0 and plain["dof"] == math.inf


def test_a_saturating_trend_is_towards_whatever_a_line_says():
    v = G.verdict(_rows([0.80, 0.92, 0.95, 0.96]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_SHORT and v["ends"]["sigmas"] > 2
    assert v["trend"]["birge"] > 1  # a line misfits it: the slope decides nothing


def test_a_marginal_or_lost_widest_gap_leaves_the_verdict_undecided():
    v = G.verdict(_rows([0.80, 0.86, 0.92, None]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_UNDECIDED and v["no_wave_gaps"] == [5.0]
    v = G.verdict(_rows([0.80, None, None, 0.9]), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_UNDECIDED


def test_the_relation_error_decides_whether_the_widest_gap_reaches_it():
    rel = LAM_EXP_ERR / LAM_EXP
    r = 1.0 - 2.5 * rel  # beyond 2σ of the relation alone, within 2σ with a wide own error
    v = G.verdict(_rows([0.80, 0.85, 0.9, r], err=0.002), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_SHORT
    v = G.verdict(_rows([0.80, 0.85, 0.9, 1.0 - 1.5 * rel], err=0.002), LAM_EXP, LAM_EXP_ERR)
    assert v["verdict"] == G.V_REACHES


# --------------------------------------------------------------------------- the table, the page


def _write(study, s):
    from analysis.io import write_json_atomic

    write_json_atomic(study / s["id"] / "summary.json", s)


def _fixture(study, five=0.98):
    cells = [_summary(1.1, 1, lam=30.0, err=0.6), _summary(1.1, 2, lam=31.0, err=0.8),
             _summary(2.0, 1, lam=33.0, err=0.7),
             _summary(2.0, 2, lam=40.0, err=0.7, marginal=["λ 40.0 (8/0.01/1) vs 33.0 (20/0.05/2): 7.1σ"]),
             _summary(3.0, 1, verdict="none", lam=None, err=None)]
    if five is not None:
        cells.append(_summary(5.0, 1, lam=five * LAM_EXP, err=0.7))
    for s in cells:
        _write(study, s)


def test_table_from_fixture_summaries(tmp_path):
    _fixture(tmp_path)
    c = G.collect(tmp_path)
    rows = {r["gap"]: r for r in c["rows"]}
    w = np.array([1 / 0.6 ** 2, 1 / 0.8 ** 2])
    pooled = float(np.sum(w * [30.0, 31.0]) / w.sum())
    assert rows[1.1]["lambda"] == pytest.approx(pooled)
    assert rows[2.0]["n_wave"] == 1 and rows[2.0]["lambda"] == 33.0  # the marginal seed is out
    assert rows[3.0]["state"] == G.NO_WAVE and rows[3.0]["lambda"] is None
    md = G.table_markdown(c)
    line = {ln.split(" | ")[0].strip("| "): ln for ln in md.splitlines()[2:]}
    assert f"{pooled:.1f} ± " in line["1.1"] and "inverse-variance, 2 of 2" in line["1.1"]
    assert "marginal (40.0 ± 0.7" in line["2"] and "33.0 ± 0.7" in line["2"]
    assert "no wave (verdict none)" in line["3"] and "not run" in line["3"]
    assert f"{33.0 / LAM_EXP:.2f} ± {0.7 / LAM_EXP:.2f}" in line["2"]
    # 4 gaps, 3 with λ, the widest agreeing with the relation: towards, reaching it
    assert c["verdict"]["verdict"] == G.V_REACHES
    assert "**towards, reaching the relation**" in G.answer(c)
    assert "no f/2 wave at 3 d" in G.answer(c)


def test_answer_is_undecided_without_the_widest_gap(tmp_path):
    _fixture(tmp_path, five=None)
    c = G.collect(tmp_path)
    assert c["verdict"]["verdict"] == G.V_UNDECIDED
    assert "**undecided**" in G.answer(c) and "5 d" in G.answer(c)


def _page(tmp_path):
    page = tmp_path / "geometry.md"
    page.write_text("".join(f"x\n{G.BEGIN.format(name=n)}\nold\n{G.END.format(name=n)}\n" for n in G.BLOCKS))
    return page


def test_stale_block_is_found_and_a_fresh_one_is_not(tmp_path):
    study = tmp_path / "cells"
    _fixture(study)
    page = _page(tmp_path)
    assert G.write_docs(page, study, check=True) == [page]  # "old" is stale
    assert G.write_docs(page, study) == [page]
    assert G.write_docs(page, study, check=True) == []
    _write(study, _summary(5.0, 1, lam=0.85 * LAM_EXP, err=0.7))  # a new committed summary
    assert G.write_docs(page, study, check=True) == [page]
    assert G.main(["docs", "--check", "--page", str(page), "--studies", str(study)]) == 1


def test_the_committed_page_is_not_stale():
    assert G.write_docs(G.PAGE, G.STUDY_DIR, check=True) == []
