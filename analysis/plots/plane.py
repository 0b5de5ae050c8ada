"""Figures over the (omega, a) plane, drawn from the map tables (analysis.map_tables):
the beta maps (Sano 2014, Figs. 4, 6, 8), the local maxima (Fig. 9), lambda against a and a omega
(Figs. 11, 12) and the quality of the exponential fit over the maps.

Each function takes tables, draws them and saves one PNG; it computes nothing that a verdict
reads.  Numbers with an error bar are drawn with it.
"""
from __future__ import annotations

import numpy as np

from .. import fmt as F
from .. import maps as M
from ..map_tables import ALL_CELLS, MAP_COLUMNS, line_of, significant_cells
from ..paper import PAPER_AOMEGA_C, paper_lambda, paper_line_label
from .style import (AMP, AOMEGA, BETA, LAMBDA, OMEGA, REGIME_STYLE, empty, log_ticks, mpl, n_style, note,
                    padded_limits, save_png)


def _grid(tab, col):
    omegas = np.array(sorted(tab["omega"].unique()))
    amps = np.array(sorted(tab["a"].unique()))
    v = tab.pivot_table(index="a", columns="omega", values=col, dropna=False, aggfunc="first")
    return omegas, amps, v.reindex(index=amps, columns=omegas).to_numpy(dtype=float)


def _cells(ax, omegas, amps, values, **kw):
    """Cell-wise pcolormesh on the grid's cell centres (no interpolation between cells)."""
    W, A = np.meshgrid(omegas, amps)
    return ax.pcolormesh(W, A, np.ma.masked_invalid(values), shading="nearest", **kw)


def _frame(ax, tab, title):
    dw = float(tab["omega_step"].iloc[0]) if "omega_step" in tab else np.nan
    da = float(tab["a_step"].iloc[0]) if "a_step" in tab else np.nan
    ax.set_xlim(*padded_limits(tab["omega"], dw))
    ax.set_ylim(*padded_limits(tab["a"], da))
    ax.set_xlabel(OMEGA)
    ax.set_ylabel(AMP)
    ax.set_title(title, fontsize=9)


def _rejected_cells(ax, tab):
    """Hatch the cells where the exponential was fitted and the χ² test rejects it
    (analysis.maps.EXP_P_MIN); rigid-block and failed cells have no test (``exponential`` empty)."""
    from matplotlib.patches import Rectangle

    bad = tab[tab["exponential"].astype("boolean").fillna(True) == False]  # noqa: E712
    dw, da = float(tab["omega_step"].iloc[0]), float(tab["a_step"].iloc[0])
    for _, r in bad.iterrows():
        ax.add_patch(Rectangle((r["omega"] - dw / 2, r["a"] - da / 2), dw, da, fill=False, hatch="////",
                               ec="0.35", lw=0, zorder=2))
    return len(bad)


RIGID_HATCH = "...."


def _rigid_cells(ax, tab):
    """Dot the rigid-block cells (exp_model rigid, analysis.maps.compare_models: the same σᵢ for every bead), where the
    exponential is not tested; they are neither accepted nor rejected."""
    from matplotlib.patches import Rectangle

    rig = tab[tab["rigid"].astype("boolean").fillna(False)] if "rigid" in tab else tab.iloc[0:0]
    dw, da = float(tab["omega_step"].iloc[0]), float(tab["a_step"].iloc[0])
    for _, r in rig.iterrows():
        ax.add_patch(Rectangle((r["omega"] - dw / 2, r["a"] - da / 2), dw, da, fill=False, hatch=RIGID_HATCH,
                               ec="0.55", lw=0, zorder=2))
    return len(rig)


def _markers(ax, tab):
    for reg, st in REGIME_STYLE.items():
        sel = tab[(tab["status"] == "ok") & (tab["regime"] == reg)]
        if len(sel):
            ax.scatter(sel["omega"], sel["a"], s=22 if reg != "irregular" else 5, marker=st["marker"],
                       c=st["color"], edgecolors=st["edgecolor"], linewidths=0.6, label=st["label"],
                       zorder=3, clip_on=False)
    bad = tab[tab["status"] != "ok"]
    if len(bad):
        ax.scatter(bad["omega"], bad["a"], marker="x", c="magenta", s=30, label="failed scene", zorder=4, clip_on=False)
    nofit = tab[(tab["status"] == "ok") & ~np.isfinite(tab["beta"].astype(float))]
    if len(nofit):
        ax.scatter(nofit["omega"], nofit["a"], marker="+", c="k", s=25, label="no β fit", zorder=4, clip_on=False)
    mx = tab[tab["counted"].astype(bool)]
    if len(mx):
        ax.errorbar(mx["omega"], mx["a"], xerr=mx["omega_step"] / 2, yerr=mx["a_step"] / 2, fmt="*",
                    color="red", ms=11, mec="k", capsize=2, label="local maximum of β (counted: above its errors, with λ)",
                    zorder=5, clip_on=False)


def beta_map(tab, slice_id, out_png):
    """β cell by cell in the (ω, a) plane with the regimes, the maxima and the cells where the
    exponential does not describe the profile (Figs. 4, 6, 8); right: the 1σ error of β."""
    from matplotlib.colors import CenteredNorm
    from matplotlib.patches import Patch

    plt = mpl()
    name = F.slice_name(slice_id)
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(11.5, 5.2), layout="constrained")
    if tab.empty:
        empty(ax, f"no scenes in the map {name}", OMEGA, AMP)
        empty(ax2, "no scenes", OMEGA, AMP)
        save_png(fig, out_png)
        return
    omegas, amps, B = _grid(tab, "beta")
    _, _, E = _grid(tab, "beta_total_err")
    if np.isfinite(B).any():
        pc = _cells(ax, omegas, amps, B, cmap="RdBu_r", norm=CenteredNorm(vcenter=0.0))
        fig.colorbar(pc, ax=ax, label=BETA + "; white: β = 0")
    n_bad = _rejected_cells(ax, tab)
    n_rigid = _rigid_cells(ax, tab)
    _markers(ax, tab)
    _frame(ax, tab, f"β, {name} (reference solver)")
    handles, labels = ax.get_legend_handles_labels()
    if n_bad:
        handles.append(Patch(fill=False, hatch="////", ec="0.35", lw=0))
        labels.append(f"exp(βz) fitted and rejected by the χ² test (p < {M.EXP_P_MIN:g}): {n_bad} "
                      + ("cell" if n_bad == 1 else "cells"))
    if n_rigid:
        handles.append(Patch(fill=False, hatch=RIGID_HATCH, ec="0.55", lw=0))
        labels.append(f"rigid block (the same σᵢ for every bead, β ≈ 0): {n_rigid} cells, not tested")
    if handles:
        fig.legend(handles, labels, loc="outside lower center", ncol=min(len(handles), 4), fontsize=7,
                   frameon=False)
    if np.isfinite(E).any():
        pe = _cells(ax2, omegas, amps, E, cmap="magma_r", vmin=0)
        fig.colorbar(pe, ax=ax2, label="1σ error of β (fit and sampling)  (1/d)")
    _frame(ax2, tab, "1σ error of β (one scene: fit ⊕ 10 blocks; seed ensemble: combined)")
    save_png(fig, out_png)


def _not_rigid(t):
    return t[~t["rigid"].astype("boolean").fillna(False)] if "rigid" in t else t


def maxima(tables, counted, out_png):
    """Fig. 9.  Left: the local maxima of β that stand above their neighbours' error bars
    (filled: counted, off the grid's edge; open: above the errors but on the edge), per N, with
    position bars of half a grid step.  Right: β at every maximum by value with its error bar against
    the highest neighbour's β + error, the test each one must pass.  Only cells with a wavelength
    (β > 2σ) are candidates: rigid blocks and period-T cells with β ~ 1e-6 are not ripple maxima."""
    import pandas as pd

    plt = mpl()
    tables = [_not_rigid(t) for t in tables if t is not None and len(t)]
    fig, (ax, axb) = plt.subplots(1, 2, figsize=(11, 4.8), layout="constrained")
    # only cells with a wavelength (β > 2σ): a period-T cell with β ~ 1e-6 over neighbours of 1e-15
    # "stands out" by value and above its errors, and is no ripple maximum
    cand = (pd.concat([t[t["is_max_by_value"].astype(bool) & (t["lambda_status"] == M.LAMBDA_OK)] for t in tables],
                      ignore_index=True) if tables else pd.DataFrame())
    if not tables or cand.empty:
        empty(ax, "no local maximum of β in the maps", OMEGA, AMP)
        empty(axb, "no local maximum of β in the maps", AOMEGA, BETA)
        save_png(fig, out_png)
        return
    allc = pd.concat(tables, ignore_index=True)
    ax.set_xlim(*padded_limits(allc["omega"], float(allc["omega_step"].max())))
    ax.set_ylim(*padded_limits(allc["a"], float(allc["a_step"].max())))
    above_col = "above_errors" if "above_errors" in cand else "counted"
    for k, (N, g) in enumerate(cand.groupby("N")):
        st = n_style(k)
        sig, above = g["counted"].astype(bool), g[above_col].astype(bool)
        for sel, fill, what in ((above & ~sig, "none", "above its errors, on the grid's edge"),
                                (sig, st["color"], "counted (above its errors, with λ)")):
            if sel.any():
                h = g[sel]
                ax.errorbar(h["omega"], h["a"], xerr=h["omega_step"] / 2, yerr=h["a_step"] / 2, fmt=st["marker"],
                            color=st["color"], mfc=fill, capsize=2, ms=6, label=f"N = {N}, {what}", clip_on=False)
        for sel, fill, what in ((~sig, "none", "β ± 1σ, by value only"), (sig, st["color"], "β ± 1σ, counted")):
            if sel.any():
                h = g[sel]
                axb.errorbar(h["a_omega"], h["beta"], yerr=h["beta_total_err"], fmt=st["marker"], color=st["color"],
                             mfc=fill, capsize=2, ms=6, label=f"N = {N}: {what}")
        up = g["neighbour_upper"].astype(float)
        fin = np.isfinite(up)
        axb.scatter(g["a_omega"][fin], up[fin], marker="_", s=200, color=st["color"], lw=2,
                    label=f"N = {N}: highest neighbour β + 1σ")
    if not cand[above_col].astype(bool).any():
        note(ax, "no maximum of β stands above its neighbours' error bars", where="center")
    n_sig = int(len(counted)) if counted is not None else 0
    ax.set_xlabel(OMEGA)
    ax.set_ylabel(AMP)
    ax.set_title(f"Maxima of β above the error bars (cf. Sano 2014, Fig. 9)\n"
                 f"{n_sig} counted; bars: half the grid step", fontsize=9)
    axb.set_xlabel(AOMEGA)
    axb.set_ylabel(BETA)
    axb.set_title(f"the {len(cand)} maxima by value with a wavelength: a maximum counts when\n"
                  "β − 1σ clears the highest neighbour's β + 1σ (bar)", fontsize=9)
    for a in (ax, axb):
        if a.get_legend_handles_labels()[0]:
            a.legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    save_png(fig, out_png)


#: colours of the maxima's branches and lines: none of them is a colour of an N (tab10 0-2)
BRANCH_COLOURS = {"f/2": "tab:red", "f/4": "tab:purple", "all maxima": "k"}


def _draw_line(ax, f, x, color, zorder=4, **kw):
    """A fitted line and its 1σ band over ``x`` (the x-range of the points it was fitted to)."""
    y = f.predict(x)
    (line,) = ax.plot(x, y, color=color, lw=1.6, zorder=zorder, **kw)
    ax.fill_between(x, y - f.band(x), y + f.band(x), color=color, alpha=0.15, lw=0, zorder=zorder - 0.5)
    return line


def _line_label(what, f, xname):
    sign = "+" if f.intercept >= 0 else "−"
    return (f"{what}: λ = ({F.pm(f.slope, f.slope_err)})·{xname} {sign} "
            f"({F.pm(abs(f.intercept), f.intercept_err)}) d")


def _branch(name: str) -> str:
    return name.replace("branch ", "")


def _span(values, n: int = 100):
    v = np.asarray(values, dtype=float)
    return np.linspace(float(v.min()), float(v.max()), n)


def _lambda_panel(ax, xcol, pts, bg, fits):
    """One of Figs. 11/12: every significant cell per N (one colour per N) with the unweighted
    least-squares line through them (grey), the maxima per branch (stars, one colour per branch,
    none an N's) and the weighted lines through the maxima, drawn above every marker.  Each line
    and its 1σ band span the x-range of the points it was fitted to, no further.  Returns the
    legend's (handle, label) pairs: one for the map cells of every N, one per branch for its
    maxima with their line, one per other line."""
    rows = fits[fits["x"] == xcol] if len(fits) else fits
    xname = "a" if xcol == "a" else "aω"
    legend = []
    if bg is not None and len(bg):
        marks, counts = [], []
        for k, (N, g) in enumerate(bg.groupby("N")):
            st = n_style(k)
            marks.append(ax.errorbar(g[xcol], g["lambda"], yerr=g["lambda_err"], fmt=st["marker"], color=st["color"],
                                     ms=3, mfc="none", elinewidth=0.5, alpha=0.6, zorder=2))
            counts.append((N, len(g)))
        legend.append((tuple(marks), "map cells with β > 2σ, N = " + ", ".join(f"{N:g}" for N, _ in counts)
                       + " (" + ", ".join(str(c) for _, c in counts) + ")"))
        r = rows[rows["group"] == ALL_CELLS] if len(rows) else rows
        f = line_of(r.iloc[0]) if len(r) else None
        if f is not None:
            legend.append((_draw_line(ax, f, _span(bg[xcol]), "0.3", zorder=3),
                           _line_label("all map cells, unweighted least squares", f, xname)))
    if not len(pts):
        return legend
    xerr = pts["a_step"] / 2 if xcol == "a" else np.hypot(pts["omega"] * pts["a_step"] / 2,
                                                          pts["a"] * pts["omega_step"] / 2)
    stars = {}
    for br, g in pts.groupby("branch"):
        stars[br] = ax.errorbar(g[xcol], g["lambda"], yerr=g["lambda_err"], xerr=xerr[g.index], fmt="*", ms=10,
                                color=BRANCH_COLOURS.get(br, "tab:brown"), mec="k", capsize=2, zorder=5)
    lines, n_all = {}, None
    for _, r in rows.iterrows():
        if r["group"] == ALL_CELLS:
            continue
        f = line_of(r)
        n_all = int(r["n"]) if r["group"] == "all maxima" else n_all
        if f is None or (r["group"] != "all maxima" and int(r["n"]) == n_all):
            continue  # a single branch: its line is the one through all maxima
        br = _branch(r["group"])
        own = pts if r["group"] == "all maxima" else pts[pts["branch"] == br]
        label = _line_label("weighted line", f, xname) + f"; x₀ = {F.pm(f.x_intercept, f.x_intercept_err)}"
        lines[br] = (_draw_line(ax, f, _span(own[xcol]), BRANCH_COLOURS.get(br, "tab:brown"), zorder=6, ls="-."),
                     label)
    for br, h in stars.items():
        if br in lines:
            legend.append(((h, lines[br][0]), f"maxima of β, branch {br}, and their {lines[br][1]}"))
        else:
            legend.append((h, f"maxima of β, branch {br}"))
    if "all maxima" in lines:
        legend.append((lines["all maxima"][0], f"maxima of β, all branches: {lines['all maxima'][1]}"))
    return legend


def _data_ylim(ax, pts, bg, paper_y):
    """y-limits (log axis) from what is measured and the paper's line, never from a band: a band
    whose lower edge reaches λ ≤ 0 would otherwise fill the plot down to its floor."""
    ys = [np.asarray(paper_y, float)]
    for t in (pts, bg):
        if t is not None and len(t):
            lam, err = t["lambda"].to_numpy(float), np.nan_to_num(t["lambda_err"].to_numpy(float))
            ys += [lam + err, np.where(lam - err > 0, lam - err, lam)]
    y = np.concatenate(ys)
    y = y[np.isfinite(y) & (y > 0)]
    if len(y):
        ax.set_ylim(float(y.min()) / 1.5, float(y.max()) * 1.5)


def lambda_fits(maxima_df, fits, cells, out_png_a, out_png_aw):
    """λ = 2πd/β against a (Fig. 11) and aω (Fig. 12): the maxima of β with their lines when there
    are maxima, every map cell with β > 2σ per N with its line, and the paper's line."""
    import pandas as pd
    from matplotlib.legend_handler import HandlerTuple

    plt = mpl()
    pts = maxima_df if maxima_df is not None and len(maxima_df) else pd.DataFrame(columns=MAP_COLUMNS)
    if len(pts):
        pts = pts[np.isfinite(pts["lambda"].astype(float))]
    bg = significant_cells(cells)
    n_bg = 0 if bg is None else len(bg)
    for xcol, out_png, xlabel, fig_no in (("a", out_png_a, AMP, 11), ("a_omega", out_png_aw, AOMEGA, 12)):
        fig, ax = plt.subplots(figsize=(7.4, 7.4), layout="constrained")
        legend = _lambda_panel(ax, xcol, pts, bg, fits)
        paper_y = []
        if xcol == "a_omega":
            xs_all = pd.concat([pts[xcol]] + ([bg[xcol]] if n_bg else [])).astype(float)
            lo = min(PAPER_AOMEGA_C, float(xs_all.min())) if len(xs_all) else PAPER_AOMEGA_C
            hi = max(float(xs_all.max()), lo + 0.5) if len(xs_all) else 3.5
            xx = np.linspace(max(lo, PAPER_AOMEGA_C + 0.05), hi, 50)  # where the paper's line is positive
            paper_y = paper_lambda(xx)
            legend.append((ax.plot(xx, paper_y, "k--", lw=1)[0], paper_line_label()))
        what = (f"{len(pts)} maxima of β and {n_bg} map cells with β > 2σ" if len(pts)
                else f"all {n_bg} map cells with β > 2σ; no maximum of β stands above its error bars")
        if not len(pts) and not n_bg:
            note(ax, "no map cell with β > 2σ and no maximum of β: nothing to draw", where="center")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(LAMBDA + ", log scale")
        if len(pts) or n_bg:  # lambda > 0 wherever it is a number: log shows the paper's line and ours
            ax.set_yscale("log")
            _data_ylim(ax, pts, bg, paper_y)
            log_ticks(ax.yaxis, *ax.get_ylim())
        ax.set_title(f"λ against {xlabel.split('  (')[0]} (cf. Sano 2014, Fig. {fig_no})\n{what}", fontsize=9)
        if legend:
            ax.legend(*zip(*legend), fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=1,
                      frameon=False, handler_map={tuple: HandlerTuple(ndivide=None)})
        save_png(fig, out_png)


HALF_LOWER = "β over the lower half of beads 3..N−2  (1/d)"
HALF_UPPER = "β over the upper half  (1/d)"


def _halves(ax, c):
    """β of the upper half of the fitted beads against β of the lower half, per N: on the
    diagonal for an exact exponential, below it where the growth of σᵢ slows with height."""
    lo, hi = c["beta_lower"].astype(float), c["beta_upper"].astype(float)
    ok = np.isfinite(lo) & np.isfinite(hi)
    for k, (N, g) in enumerate(c[ok].groupby("N")):
        st = n_style(k)
        ax.scatter(g["beta_lower"], g["beta_upper"], marker=st["marker"], facecolors="none", edgecolors=st["color"],
                   s=16, lw=0.8, label=f"N = {N}: median {F.num(float(g['beta_lower'].median()), 2)} → "
                                       f"{F.num(float(g['beta_upper'].median()), 2)}")
    if ok.any():
        v = np.concatenate([lo[ok], hi[ok]])
        span = [float(v.min()), float(v.max())]
        ax.plot(span, span, "k--", lw=1, label="equal: one exponential")
        ax.axhline(0, color="0.6", lw=0.6)
    ax.set_xlabel(HALF_LOWER)
    ax.set_ylabel(HALF_UPPER)
    ax.set_title("one growth rate over the column?\nslopes of ln σᵢ over each half of the fitted beads", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", frameon=False)


def fit_quality(cells, out_png):
    """How well σ_i ∝ exp(βz) describes the profiles over the maps: the relative fit error of β
    (the comparison's rule: median below 0.1) and the p-value of the χ² test of each profile
    against its sampling errors (the exponential is rejected where p < 0.01), per N."""
    plt = mpl()
    fig, (ax1, ax2, ax3) = plt.subplots(1, 3, figsize=(16, 4.8), layout="constrained")
    c = cells[cells["status"] == "ok"] if cells is not None and len(cells) else None
    if c is None or not len(c):
        empty(ax1, "no map cells", "relative fit error of β, σ(β) / |β|", "map cells")
        empty(ax2, "no map cells", "p-value of the χ² test", "map cells")
        empty(ax3, "no map cells", HALF_LOWER, HALF_UPPER)
        save_png(fig, out_png)
        return
    _halves(ax3, c)
    rel = c["fit_rel_err"].astype(float)
    # the χ² panel counts as the verdict table and the README do: rigid blocks are not tested
    tested, accepted, n_rigid = M.exp_chi2_tested(c)
    floor = 1e-16
    rel_ok, p_ok = rel[np.isfinite(rel) & (rel > 0)], tested["exp_p"].astype(float)
    r_lo, r_hi = 1e-3, 10.0
    bins_r = np.logspace(np.log10(r_lo), np.log10(r_hi), 29)
    bins_p = np.logspace(np.log10(floor), 0, 33)
    for k, (N, g) in enumerate(c.groupby("N")):
        st = n_style(k)
        r = g["fit_rel_err"].astype(float)
        r = np.clip(r[np.isfinite(r) & (r > 0)], r_lo, r_hi)
        ax1.hist(r, bins=bins_r, histtype="step", color=st["color"], lw=1.4, label=f"N = {N} ({len(r)} cells)")
        tn = tested[tested["N"] == N]
        pp = np.clip(tn["exp_p"].astype(float), floor, 1)
        ax2.hist(pp, bins=bins_p, histtype="step", color=st["color"], lw=1.4,
                 label=f"N = {N}: {int(accepted[tn.index].sum())} of {len(tn)} accepted")
    if len(rel_ok):
        ax1.axvline(float(np.median(rel_ok)), color="k", lw=1, label=f"median of all cells {F.num(float(np.median(rel_ok)))}")
    ax1.axvline(0.1, color="tab:red", ls="--", lw=1, label="rule: median < 0.1")
    ax2.axvline(M.EXP_P_MIN, color="tab:red", ls="--", lw=1, label=f"rule: p ≥ {M.EXP_P_MIN:g} accepts")
    for ax in (ax1, ax2):
        ax.set_xscale("log")
        log_ticks(ax.xaxis, *ax.get_xlim())
        ax.set_ylabel("map cells")
        ax.legend(fontsize=7, loc="upper left", frameon=False)
    ax1.set_xlabel("σ(β) / |β|  (clipped to 10⁻³ … 10)")
    ax2.set_xlabel("p-value of the χ² test  (below 10⁻¹⁶ drawn at 10⁻¹⁶)")
    ax1.set_title("relative fit error of β: standard error of the slope of\nln σᵢ against the mean height, over |β|, beads 3..N−2", fontsize=9)
    rigid_note = f"; {n_rigid} rigid blocks not tested" if n_rigid else ""
    ax2.set_title(f"χ² of ln σᵢ about the fitted line, each bead weighted\nby its sampling error ({len(p_ok)} cells{rigid_note})",
                  fontsize=9)
    fig.suptitle("Does σᵢ ∝ exp(βz) describe the profiles of the (ω, a) maps?", fontsize=10)
    save_png(fig, out_png)
