"""The second quasi-2D study's figures read as they claim (issue 36), on synthetic cells and one
committed cell, through matplotlib's own objects (tests/figure_checks.py): λ(N) spans the cells
and marks the cells without a row where they can be seen; every marker of the onsets has its
legend entry; the spectra say "undetermined" for a failed peak fit's error and use readable type;
the hysteresis title explains its verdict; no raw ^ or _ in a legend.  Nothing is run."""
from __future__ import annotations

import json
import re
import shutil
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from figure_checks import ascii_problems, assert_readable, figure_text  # noqa: E402

from analysis.studies.dispersion2 import rules as v2  # noqa: E402
from analysis.studies.dispersion2 import report as rep  # noqa: E402

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_quasi2d_figures2")

ROOT = Path(__file__).resolve().parents[1]
N7 = "N7_w1_G3_W320_s1"


def cell(N=10, omega=1.0, gamma=3.0, width=400.0, seed=1, lam=None, err=None, mode=8, verdict=None,
         row="N", kn=1e4, status="ok"):
    """One synthetic new cell as verdicts2.load_cells gives it."""
    verdict = verdict or ("f/2" if lam is not None else "none")
    return {"id": f"N{N}_w{omega:g}_G{gamma:g}_W{width:g}_s{seed}_kn{kn:g}", "study": 2, "row": row, "N": N,
            "omega": omega, "gamma": gamma, "width": width, "seed": seed, "kn": kn, "dt_fraction": 15.0,
            "mu": 0.5, "e": 0.7, "e_wall": 0.7, "a": gamma / omega ** 2, "a_omega": gamma / omega,
            "changed": "", "status": status, "reason": "" if status == "ok" else "guard", "surface": "half-density",
            "verdict": verdict, "mode": mode, "lambda_": lam, "err": err, "phases_used": 2, "preds": {},
            "n_rest": 1.0, "n_rest_from": "measured", "max_S_mode": [1]}


@pytest.fixture(scope="module")
def depth_cells():
    return [cell(N=5, lam=21.0, err=0.5), cell(N=7, lam=26.0, err=0.6), cell(N=10, lam=29.0, err=0.5),
            cell(N=20, width=280.0), cell(N=20, width=560.0, row="robust")]


def _raw_markup(text: str) -> list[str]:
    """Bits of ``text`` outside $…$ mathtext that are raw markup: ^ exponents, _ subscripts."""
    bare = re.sub(r"\$[^$]*\$", "", text)
    return re.findall(r"\S*[\^_]\S*", bare)


def test_lambda_against_N_spans_the_cells_and_shows_the_cells_without_a_row(depth_cells):
    fig = rep.fig_lambda_vs_N(v2.pool(depth_cells))
    assert_readable(fig)
    ax = fig.axes[0]
    lo, hi = ax.get_xlim()
    assert 20 <= hi <= 23 and lo >= 2, (lo, hi)  # the axis ran to N = 32 with data up to 15
    crosses = [ln for ln in ax.lines if ln.get_marker() == "x"]
    assert len(crosses) == 2  # both N = 20 cells, drawn where the axes show them
    for ln in crosses:
        (y,) = ln.get_ydata()
        assert ln.get_transform() == ax.get_xaxis_transform() and 0 < y < 1
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert any(t.startswith("no row") for t in labels)
    assert not [b for t in labels for b in _raw_markup(t)], labels


def test_every_onset_marker_has_its_legend_entry_and_the_y_label_is_a_label():
    cells = [cell(row="pattern", lam=30.0, err=0.5), cell(row="pattern", seed=2),
             cell(row="pattern", gamma=6.0, kn=1e5, verdict="f/4", mode=4),
             cell(row="pattern", gamma=6.5, kn=1e5, status="failed"),
             cell(row="pattern", gamma=7.0, kn=1e5, verdict="incoherent"),
             dict(cell(row="hysteresis", gamma=3.2), verdict=None)]
    fig = rep.fig_onsets(cells)
    assert_readable(fig)
    ax = fig.axes[0]
    drawn = {(ln.get_marker(), ln.get_color()) for ln in ax.lines if ln.get_marker() not in ("None", "", None)}
    legend = {(h.get_marker(), h.get_color()) for h in ax.get_legend().legend_handles if hasattr(h, "get_marker")}
    assert drawn <= legend, drawn - legend
    assert len(ax.lines) == 5  # the ramp cell sweeps Γ: it is the hysteresis figure's
    xs = sorted(ln.get_xdata()[0] for ln in ax.lines if abs(ln.get_ydata()[0] - 1.0) < 1e-9)
    assert len(xs) == 2 and xs[1] - xs[0] > 0.05  # two cells of one point side by side, not on top
    assert len(ax.get_ylabel()) <= 10


def test_spectra_say_undetermined_for_a_failed_fit_and_use_readable_type(tmp_path):
    pts = tmp_path / "points"
    shutil.copytree(ROOT / "studies/quasi2d_dispersion2/points" / N7, pts / N7)
    good = v2.new_cell(pts / N7)
    assert good["status"] == "ok" and good["lambda_"] and good["err"] < 0.25 * good["lambda_"]
    failed_fit = dict(good, err=6000.0 * good["lambda_"])  # what a failed peak fit left: ± 2.2e+05 d
    fig = rep.fig_spectra([good, failed_fit], pts)
    text = figure_text(fig)
    assert "e+" not in text and "error undetermined" in text
    assert not ascii_problems(text)
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert len(titles) == 2 and "±" in titles[0] and "±" not in titles[1]
    for ax in fig.axes:
        if ax.get_title():
            assert ax.title.get_fontsize() >= 8
            assert all(t.get_fontsize() >= 8 for t in ax.get_xticklabels() + ax.get_yticklabels())
    (legend,) = fig.legends
    assert all(t.get_fontsize() >= 8 for t in legend.get_texts())
    assert not [b for t in legend.get_texts() for b in _raw_markup(t.get_text())]


def test_the_hysteresis_title_says_what_its_verdict_means(tmp_path):
    d = tmp_path / "N10_w1_G2to3.2by0.1_W190_s1_ramp24"
    d.mkdir()
    segs = [{"index": i, "gamma": g, "direction": dr, "status": "ok", "verdict": v, "f2_excess": 0.1,
             "f2_power": 0.2} for i, (g, dr, v) in enumerate([(2.1, "up", "f/2"), (2.2, "up", "f/2"),
                                                               (2.1, "down", "none")])]
    hyst = {"segments": segs, "onset_up": 2.1, "onset_down": 2.2, "resolution": 0.1, "hysteresis": "reversed",
            "width": -0.1, "reason": "the wave stops going down above the Γ where it started going up"}
    params = {"row": "hysteresis", "omega": 1.0, "gamma": 3.2, "N": 10, "width": 190.0, "seed": 1, "kn": 1e4,
              "dt_fraction": 15.0, "mu": 0.5, "e": 0.7, "e_wall": 0.7, "a": 3.2, "a_omega": 3.2,
              "lambda_exp": 37.2, "changed": []}
    (d / "summary.json").write_text(json.dumps({"id": d.name, "params": params, "status": "ok",
                                                "hysteresis": hyst}))
    fig = rep.fig_hysteresis([v2.new_cell(d)])
    assert_readable(fig)
    title = " ".join(fig.axes[0].get_title().split())
    assert not title.endswith("reversed") and "reversed (the wave stops going down above" in title


def test_the_lambda_over_H_legend_has_no_raw_markup(depth_cells):
    pts = v2.pool([dict(c, omega=om) for c, om in zip(depth_cells[:3], (0.8, 1.0, 1.2))])
    fig = rep.fig_lambda_over_H(pts)
    texts = [t.get_text() for ax in fig.axes if ax.get_legend() for t in ax.get_legend().get_texts()]
    assert texts and not [b for t in texts for b in _raw_markup(t)], texts
