"""Every campaign figure function renders readable figures (issue 16), on small synthetic tables:
tick labels on both axes of every axes with data, no two tick labels of an axis overlapping, axis
labels present (tests/figure_checks.py), and no legend drawn over a data point.  Also: the maps
tables behind the figures (lambda only where beta is significantly positive, the exponential
premise) against exact results.  No solver runs, no Snakemake."""
from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from campaign_fixture import campaign_tables, trajectory_csv  # noqa: E402
from figure_checks import ascii_problems, colour_problems, figure_text, hatched_centres, problems  # noqa: E402

from analysis import map_tables as T  # noqa: E402
from analysis import maps as M  # noqa: E402
from analysis import plots  # noqa: E402
from analysis.plots import style  # noqa: E402

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_figures")

SLICES = ["N~8_e~0.95_e_wall~0.95", "N~10_e~0.95_e_wall~0.95"]


def _legend_problems(fig) -> list[str]:
    """Data points (line markers and scatter offsets) that lie under a legend of the figure."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    legends = [lg.get_window_extent(r) for lg in fig.legends]
    legends += [ax.get_legend().get_window_extent(r) for ax in fig.axes if ax.get_legend() is not None]
    out = []
    for ax in fig.axes:
        pts = []
        for ln in ax.lines:
            if ln.get_marker() not in (None, "None", "", " ") and len(ln.get_xydata()):
                pts.append(ax.transData.transform(np.asarray(ln.get_xydata(), float)))
        for c in ax.collections:
            off = c.get_offsets()
            if len(off) and c.get_offset_transform() is ax.transData:
                pts.append(ax.transData.transform(np.asarray(off, float)))
        for p in pts:
            p = p[np.all(np.isfinite(p), axis=1)]
            for bb in legends:
                inside = (p[:, 0] > bb.x0) & (p[:, 0] < bb.x1) & (p[:, 1] > bb.y0) & (p[:, 1] < bb.y1)
                if inside.any():
                    out.append(f"{ax.get_title()[:40]!r}: {int(inside.sum())} points under a legend")
    return out


class Drawn(dict):
    """The problems found in every figure saved, by file name; ``figures``: the figures themselves."""


@pytest.fixture
def drawn(monkeypatch):
    """Every figure saved by analysis.plots, checked for readability before it is written."""
    seen = Drawn()
    seen.figures = figs = {}
    save = style.save_figure

    def check_and_save(path, fig, **kw):
        seen[Path(path).name] = (problems(fig) + _legend_problems(fig) + colour_problems(fig)
                                 + ascii_problems(figure_text(fig)))
        figs[Path(path).name] = fig
        save(path, fig, **kw)

    monkeypatch.setattr(style, "save_figure", check_and_save)
    return seen


@pytest.fixture(scope="module")
def tables():
    scenes, profiles = campaign_tables()
    maps = {sl: T.map_table(scenes, profiles, sl, grids=["maps"]) for sl in SLICES}
    mx = T.maxima_table(list(maps.values()))
    cells = __import__("pandas").concat(list(maps.values()), ignore_index=True)
    return dict(scenes=scenes, profiles=profiles, maps=maps, maxima=mx, cells=cells,
                fits=T.lambda_fit_table(mx, cells, min_points=3),
                atlas=T.atlas_table(scenes, profiles, ["atlas"]),
                cross=T.crosscheck_table(scenes, ["crosscheck"], profiles),
                quality=T.fit_quality_table(list(maps.values())))


def _assert_all_readable(seen, names):
    assert set(names) <= set(seen), f"not drawn: {set(names) - set(seen)}"
    bad = {k: v for k, v in seen.items() if v}
    assert not bad, bad


def test_every_figure_function_draws_readable_figures(tables, drawn, tmp_path):
    t = tables
    paths = [trajectory_csv(tmp_path / f"traj{k}.csv") for k in range(4)]
    plots.trajectories(paths, ["(a)", "(b)", "(c)", "(d)"], tmp_path / "trajectories.png",
                       titles=["N = 4, ω = 1, a = 2, e = 0.95 (reference)"] * 4)
    for sl in SLICES:
        plots.beta_map(t["maps"][sl], sl, tmp_path / f"beta_map_{sl}.png")
    plots.maxima(list(t["maps"].values()), t["maxima"], tmp_path / "beta_maxima.png")
    plots.lambda_fits(t["maxima"], t["fits"], t["cells"], tmp_path / "lambda_vs_a.png",
                      tmp_path / "lambda_vs_aomega.png")
    plots.fit_quality(t["quality"], tmp_path / "fit_quality.png")
    plots.atlas(t["atlas"], tmp_path / "regime_atlas.png")
    plots.crosscheck(t["cross"], t["profiles"], tmp_path / "crosscheck.png")
    names = ["trajectories.png", *[f"beta_map_{s}.png" for s in SLICES], "beta_maxima.png", "lambda_vs_a.png",
             "lambda_vs_aomega.png", "fit_quality.png", "regime_atlas.png", "crosscheck.png"]
    _assert_all_readable(drawn, names)
    for n in names:
        assert (tmp_path / n).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_figures_without_maxima_keep_their_ticks(tables, drawn, tmp_path):
    """The old `_note_empty` cleared the ticks of lambda_vs_a when there were no maxima although
    the map cells and their line were drawn."""
    t = tables
    none = t["maxima"].iloc[0:0]
    plots.lambda_fits(none, T.lambda_fit_table(none, t["cells"]), t["cells"], tmp_path / "la.png", tmp_path / "law.png")
    plots.maxima([m.assign(counted=False) for m in t["maps"].values()], none, tmp_path / "mx.png")
    _assert_all_readable(drawn, ["la.png", "law.png", "mx.png"])


def test_lambda_lines_span_their_own_points_and_the_axis_spans_the_data(tables, drawn, tmp_path):
    """lambda_vs_aomega: a fitted line and its 1σ band stop at the x-range of the points behind
    them (a band extrapolated to λ ≤ 0 filled half the log plot), the y-axis is set by the data
    and the paper's line, and the legend has one entry per kind of thing drawn (it had nine)."""
    from matplotlib.collections import PolyCollection

    from analysis.paper import PAPER_AOMEGA_C, paper_lambda

    t = tables
    plots.lambda_fits(t["maxima"], t["fits"], t["cells"], tmp_path / "la.png", tmp_path / "law.png")
    _assert_all_readable(drawn, ["la.png", "law.png"])
    for name, xcol in (("la.png", "a"), ("law.png", "a_omega")):
        ax = drawn.figures[name].axes[0]
        sig = T.significant_cells(t["cells"])
        xs = np.concatenate([t["maxima"][xcol].to_numpy(float), sig[xcol].to_numpy(float)])
        polys = [c for c in ax.collections if isinstance(c, PolyCollection) and len(c.get_paths())]
        assert polys, "no band drawn"
        for c in polys:
            vx = np.concatenate([p.vertices[:, 0] for p in c.get_paths()])
            assert vx.min() >= xs.min() - 1e-9 and vx.max() <= xs.max() + 1e-9
        lam = np.concatenate([t["maxima"]["lambda"].to_numpy(float), sig["lambda"].to_numpy(float)]
                             + ([paper_lambda(np.array([PAPER_AOMEGA_C + 0.05]))] if xcol == "a_omega" else []))
        lo, hi = ax.get_ylim()
        assert lo >= np.nanmin(lam) / 10 and hi <= np.nanmax(lam) * 10
        entries = ax.get_legend().get_texts()
        assert len(entries) <= 6, [e.get_text() for e in entries]
        assert sum(e.get_text().startswith("map cells with β > 2σ, N = ") for e in entries) == 1


def test_trajectories_draw_each_bead_in_its_own_colour(drawn, tmp_path):
    from matplotlib.colors import to_hex

    paths = [trajectory_csv(tmp_path / f"traj{k}.csv", N=5) for k in range(2)]
    plots.trajectories(paths, ["(a)", "(b)"], tmp_path / "trajectories.png")
    _assert_all_readable(drawn, ["trajectories.png"])
    fig = drawn.figures["trajectories.png"]
    for ax in [a for a in fig.axes if a.lines]:
        colours = [to_hex(ln.get_color()) for ln in ax.lines]
        beads = [c for c in colours if c != "#000000"]  # the plate is black
        assert len(beads) == 5 and len(set(beads)) == 5, colours
    assert any("bead" in a.get_ylabel() for a in fig.axes if not a.lines)  # the colour bar says what


def test_empty_tables_still_draw_labelled_axes(drawn, tmp_path):
    import pandas as pd

    empty = pd.DataFrame(columns=T.MAP_COLUMNS)
    plots.beta_map(empty, SLICES[0], tmp_path / "b.png")
    plots.atlas(pd.DataFrame(), tmp_path / "a.png")
    plots.crosscheck(pd.DataFrame(), pd.DataFrame(), tmp_path / "c.png")
    plots.fit_quality(empty, tmp_path / "f.png")
    assert set(drawn) == {"b.png", "a.png", "c.png", "f.png"}
    assert all(not v for v in drawn.values()), drawn


# --------------------------------------------------------------------------- the tables behind them


def test_no_absurd_wavelength_in_the_map_table(tables):
    """beta = 4e-32 +- 2e-15 (a resting column) gives lambda = inf with a reason, never 1.6e32;
    a significant beta gives exactly 2 pi / beta."""
    m = tables["cells"]
    lam = m["lambda"].astype(float)
    assert not (np.isfinite(lam) & (lam.abs() > 1e6)).any()
    rest = m[(m["beta"].astype(float).abs() < 1e-20)]
    assert len(rest) == 2 and np.isinf(rest["lambda"].astype(float)).all()
    assert (rest["lambda_status"] == M.LAMBDA_ZERO).all()
    sig = m[m["lambda_status"] == M.LAMBDA_OK]
    assert np.allclose(sig["lambda"], 2 * np.pi / sig["beta"], rtol=1e-14)
    failed = m[m["status"] != "ok"]
    assert len(failed) == 1 and np.isnan(failed["lambda"].iloc[0]) and "failed" in failed["lambda_status"].iloc[0]


def test_wavelength_statuses():
    assert M.wavelength(0.02, 0.001) == (2 * math.pi / 0.02, 2 * math.pi * 0.001 / 0.02**2, M.LAMBDA_OK)
    lam, err, st = M.wavelength(0.002, 0.001)  # 2 sigma exactly: not significant
    assert math.isinf(lam) and math.isnan(err) and st == M.LAMBDA_ZERO
    lam, err, st = M.wavelength(1.2e-7, 1.3e-8)  # a periodic column: significant but no wavelength
    assert math.isinf(lam) and math.isnan(err) and st == M.LAMBDA_HUGE
    assert M.wavelength(2 * math.pi / 9.9e5, 0.0)[0] == pytest.approx(9.9e5)
    lam, _, st = M.wavelength(-0.01, 0.001)
    assert math.isnan(lam) and st == M.LAMBDA_NEGATIVE
    assert M.wavelength(float("nan"), 0.1)[2] == M.LAMBDA_NO_BETA


def test_exponential_premise_is_tested_against_exact_profiles(tables):
    """An exact exponential has chi2 = 0 and p = 1; the profile that rises and falls is rejected."""
    m = tables["cells"]
    ok = m[m["status"] == "ok"]
    bumped = ok[(ok["omega"] == 1.0) & (ok["a"] == 3.0)]
    clean = ok.drop(bumped.index)
    assert np.allclose(clean["exp_chi2"].astype(float), 0.0, atol=1e-12)
    rigid = clean["rigid"].astype(bool)  # the resting columns: a flat profile, not tested
    assert rigid.sum() == 2 and clean[rigid]["exponential"].isna().all()
    assert (clean[~rigid]["exponential"] == True).all()  # noqa: E712
    assert (bumped["exponential"] == False).all() and (bumped["exp_p"].astype(float) < M.EXP_P_MIN).all()  # noqa: E712
    assert np.allclose(clean["exp_intercept"].astype(float), -3.0)


def test_exp_fit_and_profile_chi2_exact():
    z = np.arange(10) + 0.5
    s = np.exp(-2 + 0.05 * z)
    f = M.exp_fit(z, s, 0.01 * s)
    assert f.beta == pytest.approx(0.05, rel=1e-12) and f.intercept == pytest.approx(-2, rel=1e-12)
    assert f.dof == 4 and f.chi2 == pytest.approx(0, abs=1e-18) and f.p == pytest.approx(1.0)
    a = np.ones(5)
    b = a.copy()
    b[3] += 1.0
    c = M.profile_chi2(a, np.full(5, 0.6), b, np.full(5, 0.8))  # combined error 1 at every bead
    from scipy import stats

    assert (c.chi2, c.dof, c.worst_bead, c.worst_z) == (pytest.approx(1.0), 5, 4, pytest.approx(-1.0))
    assert c.p == pytest.approx(stats.chi2.sf(1.0, 5))
    assert M.profile_chi2(a, np.full(5, 0.1), a, np.full(5, 0.1)).chi2 == 0.0


def test_crosscheck_table_compares_whole_profiles(tables):
    """The LAMMPS top bead is 1.6 x the reference's with 2 % errors: the beta agree, the profiles do not."""
    c = tables["cross"].iloc[0]
    assert abs(c["z_score"]) < 2
    assert c["worst_bead"] == 8 and c["profile_p"] < 1e-6
    assert c["lammps_sigma_top"] == pytest.approx(1.6 * c["reference_sigma_top"])
    assert np.isfinite(c["reference_exp_intercept"]) and np.isfinite(c["lammps_exp_intercept"])


def test_the_one_maximum_is_found_and_counted(tables):
    mx = tables["maxima"]
    assert sorted(zip(mx["N"], mx["omega"], mx["a"])) == [(8, 1.0, 2.5), (10, 1.0, 2.5)]
    m = tables["cells"]
    up = m[(m["N"] == 8) & (m["omega"] == 1.0) & (m["a"] == 2.5)]["neighbour_upper"].iloc[0]
    # its highest neighbour is (1.1, 2.5) or (1.1, 2.0)/(1.1, 3.0): beta 0.022 + error 0.002
    assert up == pytest.approx(0.022 + 0.002)


def test_half_slopes_exact():
    """One exponential: both halves give beta; a kink at the middle bead: each half its own slope."""
    z = np.arange(12) + 0.5  # N = 12: fitted beads 3..10, halves 3..6 and 7..10
    lo, hi = M.half_slopes(z, np.exp(0.04 * z))
    assert lo == pytest.approx(0.04) and hi == pytest.approx(0.04)
    y = np.where(z < z[6], 0.05 * z, 0.05 * z[6] + 0.01 * (z - z[6]))  # kink between beads 6 and 7
    lo, hi = M.half_slopes(z, np.exp(y))
    assert lo == pytest.approx(0.05) and hi == pytest.approx(0.01)


def test_hatching_marks_only_cells_whose_exponential_was_fitted_and_rejected(tables, drawn, tmp_path):
    """The β map hatches "exp(βz) rejected" only on cells with a fit that the χ² test rejects;
    rigid-block cells (the resting columns of the fixture, β ~ 1e-32) and failed scenes carry no
    such hatch, and the rigid ones are dotted instead."""
    from analysis.plots.plane import RIGID_HATCH

    for sl in SLICES:
        tab = tables["maps"][sl]
        plots.beta_map(tab, sl, tmp_path / f"b_{sl}.png")
        ax = drawn.figures[f"b_{sl}.png"].axes[0]
        rejected = {(round(x, 6), round(y, 6)) for x, y in hatched_centres(ax, "////")}
        fitted_and_rejected = tab[(tab["exponential"] == False) & ~tab["rigid"].astype(bool)]  # noqa: E712
        assert rejected == {(round(w, 6), round(a, 6)) for w, a in zip(fitted_and_rejected["omega"], fitted_and_rejected["a"])}
        not_fitted = tab[tab["rigid"].astype(bool) | (tab["status"] != "ok")]
        assert not rejected & {(round(w, 6), round(a, 6)) for w, a in zip(not_fitted["omega"], not_fitted["a"])}
        dotted = {(round(x, 6), round(y, 6)) for x, y in hatched_centres(ax, RIGID_HATCH)}
        rigid = tab[tab["rigid"].astype(bool)]
        assert dotted == {(round(w, 6), round(a, 6)) for w, a in zip(rigid["omega"], rigid["a"])}
    assert sum(int(t["rigid"].sum()) for t in tables["maps"].values()) == 2  # the two resting columns


def test_rigid_cells_are_not_rejected_and_is_max_is_what_the_figures_show(tables):
    m = tables["cells"]
    rigid = m[m["rigid"].astype(bool)]
    assert len(rigid) == 2 and rigid["exponential"].isna().all()
    assert (m["is_max"] == m["counted"]).all() and (m["above_errors"] | ~m["counted"]).all()


def test_the_checks_can_fail():
    """figure_checks flags a colour with two meanings, ASCII stand-ins and finds hatched cells."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    fig, ax = plt.subplots()
    ax.plot([1, 2], [1, 2], "o", color="C0", label="N = 10: map cells")
    ax.plot([1, 2], [2, 1], "*", color="C0", label="maxima of β, branch f/2")
    ax.plot([1, 2], [1, 1], "-", color="C0", label="N = 10: line")
    ax.add_patch(Rectangle((0.5, 0.5), 1, 1, hatch="////", fill=False))
    ax.set_title("chi2/dof = 6.95 +- 0.63, differs: x 1.2 (43x)")
    assert len(colour_problems(fig)) == 1 and "maxima of β" in colour_problems(fig)[0]
    found = " ".join(ascii_problems(figure_text(fig)))
    assert all(w in found for w in ("'+-'", "'chi2'", "' x '", "'(43x)'"))
    assert hatched_centres(ax, "////") == [(1.0, 1.0)] and hatched_centres(ax, "....") == []
    assert ascii_problems("χ²/dof = 6.95 ± 0.63, differs: × 1.2 (43×), 30 × 30, x (d)") == []
    plt.close(fig)


def test_the_chi2_acceptance_is_one_count_in_the_figure_the_table_and_the_text(tables, drawn, tmp_path):
    """Issue 36: the fit-quality figure once counted rigid blocks as accepted (372 of 450) while the
    verdict table left them out (356 of 434).  The figure's per-N labels, the verdict row and the
    README's sentence now count with analysis.maps.exp_chi2_tested: the same numbers, rigid blocks
    left out of all three."""
    import re

    from analysis import report as R
    from analysis import verdicts as V

    cells = tables["cells"]
    tested, accepted, n_rigid = M.exp_chi2_tested(cells)
    assert n_rigid == 2 and len(tested) == int(((cells["status"] == "ok") & ~cells["rigid"].astype(bool)).sum())
    plots.fit_quality(tables["quality"], tmp_path / "fq.png")
    labels = [t.get_text() for t in drawn.figures["fq.png"].axes[1].get_legend().get_texts()]
    per_n = [tuple(map(int, m.groups())) for m in (re.search(r"(\d+) of (\d+) accepted", x) for x in labels) if m]
    assert (sum(a for a, _ in per_n), sum(n for _, n in per_n)) == (int(accepted.sum()), len(tested))
    row = {x["id"]: x for x in V.exponential_claims(None, cells)}["exponential_chi2"]
    assert f"accepts the exponential in {int(accepted.sum())} of {len(tested)} map cells" in row["ours"]
    assert f"accepts σᵢ ∝ exp(βz) in {int(accepted.sum())} of {len(tested)} map cells" in R.exponential_where(cells)
