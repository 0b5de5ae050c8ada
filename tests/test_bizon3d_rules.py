"""The 3D benchmark's verdict rules (analysis.studies.bizon3d.rules) and its table in project
units (analysis.studies.bizon3d.benchmark): the settling rule on synthetic fields that settle,
switch and drift; the same pattern, the same lambda under the box's quantisation; the case,
friction and dispersion verdicts."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from analysis.studies.bizon3d import benchmark as B
from analysis.studies.bizon3d import rules as R

sys.path.insert(0, str(Path(__file__).resolve().parent))
from patterns2d_fixture import L, N, X, Y, pattern, time_factor, vectors  # noqa: E402

ISSUE_TABLE = {  # issue 33's table, typed: case -> (omega, a)
    "a": (0.7287, 5.650), "b": (1.1875, 2.127), "c/d": (1.0256, 3.803),
    "f": (1.2685, 3.599), "g": (2.2670, 1.167),
}


def test_benchmark_cases_in_project_units():
    assert [c.name for c in B.CASES] == list(ISSUE_TABLE)
    for c in B.CASES:
        om, a = ISSUE_TABLE[c.name]
        assert round(c.omega, 4) == om and round(c.amplitude, 3) == a
    assert B.case("c/d").pattern == "alternating hexagons" and B.case("g").period == "f/4"
    assert [round(c.wavelength, 1) for c in B.CASES] == [33.3, 20.0, 25.0, 33.3, 20.0]
    assert abs(B.H - math.pi / 0.58) < 0.005  # the packed depth at volume fraction 0.58
    with pytest.raises(KeyError, match="no benchmark case 'e'"):
        B.case("e")
    assert "| c/d | 4 | 0.38 | 1.0256 | 3.803 | alternating hexagons, f/2 | 25 |" in B.table_markdown()


# --------------------------------------------------------------------------- settling


def _segment(rng, kind, n, periods, amp=1.0, sd=0.7):
    if kind == "flat":
        return rng.normal(0, sd, (periods, N, N))
    a = pattern(vectors(kind, n, rng), rng)
    return amp * a[None] * time_factor("f/2", periods) + rng.normal(0, sd, (periods, N, N))


def test_a_steady_pattern_is_settled_from_the_start():
    rng = np.random.default_rng(1)
    h = _segment(rng, "stripes", 5.0, 128)
    s = R.settle(h, 1, L, L)
    assert s["settled"] and s["settled_from"] == 0 and s["stable_blocks"] == 4
    assert s["measured"]["pattern"] == "stripes" and s["measured"]["period"] == "f/2"
    assert s["measured"]["n_periods"] == 128


def test_settled_after_a_transient_is_measured_after_it():
    rng = np.random.default_rng(2)
    h = np.concatenate([_segment(rng, "flat", 0, 64), _segment(rng, "squares", 5.0, 96)])
    s = R.settle(h, 1, L, L)
    assert [b["pattern"] for b in s["blocks"]] == ["flat", "flat", "squares", "squares", "squares"]
    assert s["settled"] and s["settled_from"] == 64
    assert s["measured"]["pattern"] == "squares" and s["measured"]["n_periods"] == 96


def test_a_pattern_that_changed_too_recently_is_not_settled():
    rng = np.random.default_rng(3)
    h = np.concatenate([_segment(rng, "stripes", 5.0, 96), _segment(rng, "squares", 5.0, 64)])
    s = R.settle(h, 1, L, L)
    assert not s["settled"] and s["stable_blocks"] == 2 and s["settled_from"] is None
    assert s["last_block"]["pattern"] == "squares" and "measured" not in s


def test_a_drifting_wavelength_is_not_settled():
    """Stripes whose wavelength shrinks block by block (shells 3, 4, 5, 6, 7): same class and
    period, lambda never stable."""
    rng = np.random.default_rng(4)
    h = np.concatenate([_segment(rng, "stripes", n, 32, amp=1.5) for n in (3, 4, 5, 6, 7)])
    s = R.settle(h, 1, L, L)
    assert [b["shell"] for b in s["blocks"]] == [3, 4, 5, 6, 7]
    assert all(b["pattern"] == "stripes" for b in s["blocks"])
    assert not s["settled"] and s["stable_blocks"] == 1


def test_blocks_count_back_from_the_end():
    rng = np.random.default_rng(5)
    h = _segment(rng, "stripes", 5.0, 100)  # 100 = 4 + 3 x 32: the first 4 periods are left out
    s = R.settle(h, 1, L, L)
    assert [b["start"] for b in s["blocks"]] == [4, 36, 68] and s["settled_from"] == 4
    with pytest.raises(ValueError, match="block"):
        R.settle(h, 1, L, L, block=30)
    with pytest.raises(ValueError, match="no block"):
        R.settle(h[:20], 1, L, L)


# --------------------------------------------------------------------------- the same lambda


def test_the_same_lambda_under_the_box_quantisation():
    a, b, cd = B.case("a"), B.case("b"), B.case("c/d")
    assert R.paper_lambda_err(a) == pytest.approx(100 / 9 / math.sqrt(12))
    bin_err = lambda n: 100 / n ** 2 / math.sqrt(12)  # noqa: E731
    assert R.same_lambda(100 / 3, bin_err(3), None, a)  # the paper's own shell
    assert not R.same_lambda(25.0, bin_err(4), None, a)  # one shell away
    assert not R.same_lambda(25.0, bin_err(4), None, b)
    assert R.same_lambda(24.0, 1.0, 9, cd) and not R.same_lambda(24.0, 1.0, 9, b)
    assert not R.same_lambda(None, None, None, a)


def _settled(pattern, period, lam, err, dof=None, shell=3):
    m = {"pattern": pattern, "period": period, "lambda": lam, "lambda_err": err, "dof": dof,
         "shell": shell}
    return {"settled": True, "measured": m, "last_block": m}


def test_case_verdicts():
    a = B.case("a")
    sq = _settled("squares", "f/2", 100 / 3, 100 / 9 / math.sqrt(12))
    assert R.case_verdict([sq, sq], a)["verdict"] == "reproduced"
    sq4 = _settled("squares", "f/2", 25.0, 100 / 16 / math.sqrt(12), shell=4)
    v = R.case_verdict([sq4, sq4], a)
    assert v["verdict"] == "pattern, not lambda" and v["pooled"]["lambda"] == pytest.approx(25.0)
    v = R.case_verdict([sq, sq4], a)  # one shell apart: their lambdas differ
    assert v["verdict"] == "seeds differ" and v["pooled"]["method"] == "random-effects"
    assert R.case_verdict([sq, _settled("stripes", "f/2", 100 / 3, 3.2)], a)["verdict"] == "seeds differ"
    assert R.case_verdict([_settled("squares", "f/4", 100 / 3, 3.2)], a)["verdict"] == \
        "lambda, not pattern"
    assert R.case_verdict([_settled("stripes", "f/2", 20.0, 1.2)], a)["verdict"] == "different"
    unsettled = {"settled": False, "last_block": sq["measured"]}
    assert R.case_verdict([sq, unsettled], a)["verdict"] == "not settled"
    assert R.friction_verdict(_settled("stripes", "f/2", 20.0, 1.2)) == "stripes, as reported"
    assert R.friction_verdict(sq) == "not stripes" and R.friction_verdict(unsettled) == "not settled"


def test_dispersion_verdicts():
    fs = [0.3, 0.4, 0.5, 0.6]
    lam = [R.experimental_lambda(f) for f in fs]
    assert lam[0] == pytest.approx(B.H * (1 + 1.1 * 0.3 ** -1.32))
    pts = [R.dispersion_point(f, _settled("stripes", "f/2", x, 0.02 * x, 20)) for f, x in zip(fs, lam)]
    assert all(p["verdict"] == "agrees" for p in pts)
    assert R.dispersion_verdict(pts)["verdict"] == "on the experimental relation"
    low = [R.dispersion_point(f, _settled("stripes", "f/2", 0.8 * x, 0.02 * x, 20))
           for f, x in zip(fs, lam)]
    v = R.dispersion_verdict(low)
    assert v["verdict"] == "below the experimental relation" and v["ratio"] == pytest.approx(0.8)
    wide = R.dispersion_point(0.3, _settled("stripes", "f/2", lam[0], 0.08 * lam[0], None))
    assert wide["verdict"].startswith("unresolved") and not wide["counts"]
    assert R.dispersion_verdict(pts[:3] + [wide])["verdict"].startswith("too few points")
    assert R.dispersion_point(0.3, _settled("flat", None, None, None))["verdict"] == "no ripple"
    assert R.min_box(20.0) == pytest.approx(20 / (0.05 * math.sqrt(12)))


def test_the_docs_page_shows_the_generated_table():
    page = (Path(__file__).resolve().parent.parent / "docs" / "layer3d" / "detector.md").read_text()
    assert B.table_markdown() in page
