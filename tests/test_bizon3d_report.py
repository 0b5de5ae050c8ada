"""The 3D study's generated page (analysis.studies.bizon3d.report) from committed cells: synthetic
cells in a 100 d box with known patterns are committed into a temporary study folder, and the
case table must give the verdict the rules imply; a stale page fails the check."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.cells.layer3d import runner
from analysis.studies.bizon3d import report

sys.path.insert(0, str(Path(__file__).resolve().parent))
from patterns2d_fixture import pattern, time_factor, vectors  # noqa: E402

BOX, NG, PERIODS = 100.0, 50, 96  # 96 periods: the 3 blocks the settling rule needs
XC = (np.arange(NG) + 0.5) * BOX / NG
X, Y = np.meshgrid(XC, XC)


def _commit(cells: Path, cell_id: str, kind: str, n: int, period: str, seed: int, params=None) -> None:
    rng = np.random.default_rng(seed)
    a = pattern(vectors(kind, n, rng), rng, box=BOX, x=X, y=Y)
    h = 3.0 + a[None] * time_factor(period, PERIODS) + rng.normal(0, 0.7, (PERIODS, NG, NG))
    d = cells / cell_id
    d.mkdir(parents=True)
    np.savez_compressed(d / "surface.npz", **runner.quantise(h), samples_per_period=1, Lx=BOX, Ly=BOX)
    (d / "summary.json").write_text(json.dumps({"id": cell_id, "scene": {"seed": seed}, "params": params or {},
                                                "cost": {"cpu_seconds": 3600.0}}))


@pytest.fixture
def study(tmp_path, monkeypatch):
    cells, docs = tmp_path / "cells", tmp_path / "docs"
    docs.mkdir()
    monkeypatch.setattr(report, "CELLS", cells)
    monkeypatch.setattr(report, "DOCS", docs)
    monkeypatch.setattr(report, "README", docs / "README.md")
    (docs / "README.md").write_text("<!-- bizon3d-findings:begin -->\n<!-- bizon3d-findings:end -->\n")
    return cells, docs


def _verdicts(cells) -> dict:
    return {r["case"].name: (r["verdict"] or {}).get("verdict") for r in report.case_rows(report.load_all(cells))}


def test_cases_from_committed_cells(study):
    cells, _ = study
    _commit(cells, "b_s1", "stripes", 5, "f/2", 1)   # case b: stripes, f/2, 100/5 d
    _commit(cells, "b_s2", "stripes", 5, "f/2", 2)
    _commit(cells, "g_s1", "stripes", 4, "f/4", 3)   # case g is 100/5 d: one shell away
    _commit(cells, "a_s1", "stripes", 3, "f/2", 4)   # case a is squares
    v = _verdicts(cells)
    assert v == {"a": "lambda, not pattern", "b": "reproduced", "c/d": None, "f": None,
                 "g": "pattern, not lambda"}
    md = report.cases_markdown(report.case_rows(report.load_all(cells)))
    assert "| c/d | 4 | 0.38 | alternating hexagons, f/2, 25 | 0 | not run yet | — |" in md
    assert "(seeds pooled)" in md.split("| b |")[1].split("\n")[0]
    assert "4 of 13 plan cells committed (a_s1, b_s1, b_s2, g_s1); 4.0 CPU h" in report.status_line(report.load_all(cells))
    f = report.findings_markdown(report.load_all(cells))
    assert "case b (stripes, f/2): reproduced" in f and "case c/d" not in f and "no point yet" in f


def test_seeds_with_different_patterns_differ(study):
    cells, _ = study
    _commit(cells, "b_s1", "stripes", 5, "f/2", 5)
    _commit(cells, "b_s2", "squares", 5, "f/2", 6)
    assert _verdicts(cells)["b"] == "seeds differ"


def test_a_summary_without_its_surface_is_refused(study):
    cells, _ = study
    _commit(cells, "b_s1", "stripes", 5, "f/2", 7)
    (cells / "b_s1" / "surface.npz").unlink()
    with pytest.raises(ValueError, match="without surface.npz"):
        report.load_all(cells)


def test_the_page_check_fails_when_stale_and_passes_after_writing(study, capsys):
    cells, docs = study
    page = docs / "patterns.md"
    page.write_text("# 3D patterns\n\n<!-- bizon3d-status:begin -->\nold\n<!-- bizon3d-status:end -->\n\n"
                    "<!-- bizon3d-cases:begin -->\n<!-- bizon3d-cases:end -->\n\n"
                    "<!-- bizon3d-plan:begin -->\n<!-- bizon3d-plan:end -->\n"
                    "<!-- bizon3d-dispersion:begin -->\n<!-- bizon3d-dispersion:end -->\n"
                    "<!-- bizon3d-surfaces:begin -->\n<!-- bizon3d-surfaces:end -->\n")
    assert report.main(["--check"]) == 1
    assert "differs from the committed cells" in capsys.readouterr().err
    assert "old" in page.read_text()
    assert report.main([]) == 0
    assert "0 of 13 plan cells committed" in page.read_text() and report.main(["--check"]) == 0
    _commit(cells, "b_s1", "stripes", 5, "f/2", 8)  # a newly committed cell makes the page stale
    assert report.main(["--check"]) == 1


def test_the_committed_pages_match_the_committed_cells():
    assert report.main(["--check"]) == 0


def test_a_dispersion_cell_is_judged_against_the_experimental_relation_and_drawn(study):
    from analysis.studies.bizon3d import rules

    cells, docs = study
    lam_exp = rules.experimental_lambda(1.0)  # 11.4 d at f* = 1: 9 wavelengths in 100 d is 11.1 d
    _commit(cells, "disp_f1_L70_s1", "stripes", 9, "f/2", 9, params={"f_star": 1.0, "Gamma": 3.0})
    pts = report.dispersion_points(report.load_all(cells))
    assert len(pts) == 1 and pts[0]["counts"] and pts[0]["verdict"] == "agrees"
    assert 10.0 < pts[0]["lambda"] < 12.0  # |m| ≈ 9 on the box's lattice at a random orientation
    assert abs(pts[0]["ratio"] - pts[0]["lambda"] / lam_exp) < 1e-12
    md = report.dispersion_markdown(pts)
    assert "1 of the plan's 4 dispersion cells committed" in md and "too few points: 1 resolved" in md
    assert "| disp_f1_L70_s1 | 1.00 | 70 | from 0 of 96 | stripes, f/2 |" in md
    out = report.draw(report.load_all(cells), docs / "figures")
    assert [p.name for p in out] == ["pattern_diagram.png", "dispersion.png"]  # no surface.png committed
    assert all(p.read_bytes().startswith(b"\x89PNG") for p in out)


def _blocks_cell(lams, errs=None):
    bl = [{"pattern": "stripes", "period": "f/2", "lambda": x, "lambda_err": 0.3, "dof": 1.0,
           "start": 32 * k, "end": 32 * (k + 1)} for k, x in enumerate(lams)]
    return {"settle": {"settled": True, "blocks": bl, "stable_blocks": len(bl)}}


@pytest.mark.parametrize("lams, significant", [
    ([13.5, 14.4, 15.1, 15.5, 15.8, 15.9, 16.9], True),     # a coarsening pattern
    ([16.9, 15.9, 15.8, 15.5, 15.1, 14.4, 13.5], True),     # a refining one: either sign counts
    ([15.0, 15.3, 14.8, 15.1, 14.9, 15.2, 15.0], False),    # scatter about a constant
])
def test_the_post_hoc_drift_over_the_stable_blocks(lams, significant):
    d = report.drift(_blocks_cell(lams))
    assert d["significant"] is significant and d["n_blocks"] == 7 and d["dof"] == 5
    slope = np.polyfit([(32 * k + 16) / 100 for k in range(7)], lams, 1)[0]
    assert abs(d["slope"] - slope) < 1e-9
    assert report.drift({"settle": {"settled": False}}) is None
    assert report.drift(_blocks_cell(lams[:2])) is None
