"""Figures of single columns and of the column over (N, e): the trajectories (Sano 2014, Fig. 3),
the regime atlas, and the LAMMPS-against-reference cross-check with the fitted exp(βz).

Each function reads tables (analysis.map_tables, the trajectory CSVs, profiles.csv) and saves one
PNG; nothing a verdict reads is computed here.
"""
from __future__ import annotations

import math

import numpy as np

from .. import fmt as F
from ..beta import fit_range
from ..map_tables import atlas_answer, read_trajectory
from ..paper import FIT_FIRST, FIT_LAST_FROM_TOP
from .style import BETA, REGIME_STYLE, SIGMA, ZBAR, empty, log_ticks, mpl, n_style, save_png


def _period(note):
    if "period T =" not in note:
        return None
    try:
        return float(note.split("period T =")[1].split(";")[0])
    except ValueError:
        return None


#: the beads' colours in the trajectories, from the lowest bead to the top one
BEAD_CMAP = "viridis"


def trajectories(paths, labels, out_png, titles=None):
    """z_i(t) of each point over a few periods, with the plate (paper Fig. 3)."""
    plt = mpl()
    n = len(paths)
    cols = min(3, max(n, 1))
    rows = max(1, math.ceil(n / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(4.4 * cols, 3.5 * rows), layout="constrained", squeeze=False)
    cmap, n_max = plt.get_cmap(BEAD_CMAP), 0
    for k, (p, lab) in enumerate(zip(paths, labels)):
        ax = axes[k // cols][k % cols]
        note, df = read_trajectory(p)
        title = f"{lab} {titles[k]}" if titles else lab
        ax.set_title(title, fontsize=8)
        period = _period(note)
        xlabel = "t / T after the transient" if period else "t  (units √(d/g))"
        if df.empty:
            empty(ax, note or "no samples", xlabel, r"height $z_i$ / d")
            continue
        t = df["t"].to_numpy()
        tt = (t - t[0]) / period if period else t - t[0]
        beads = [c for c in df.columns if c.startswith("z")]
        n_max = max(n_max, len(beads))
        for i, c in enumerate(beads):  # one colour per bead, bottom (dark) to top (light)
            ax.plot(tt, df[c], lw=0.8, color=cmap(i / max(len(beads) - 1, 1)))
        ax.plot(tt, df["plate"], lw=1.2, color="k")
        ax.set_xlabel(xlabel)
        ax.set_ylabel(r"height $z_i$ / d")
    for k in range(n, rows * cols):
        axes[k // cols][k % cols].axis("off")
    if n_max:
        from matplotlib.cm import ScalarMappable
        from matplotlib.colors import Normalize

        bar = fig.colorbar(ScalarMappable(Normalize(1, max(n_max, 2)), cmap), ax=axes, shrink=0.8, pad=0.01)
        bar.set_label("bead i (1 = the lowest)")
    fig.suptitle("Bead heights zᵢ(t), one colour per bead, and the plate (black) at the paper's Fig. 3 points",
                 fontsize=10)
    save_png(fig, out_png)


def _atlas_panel(ax, g, plt):
    """One forcing point of the atlas: N against e, colour = solid-like fraction, regime as marker."""
    es = sorted(g["e"].unique())
    Ns = sorted(g["N"].unique())
    F_ = np.full((len(Ns), len(es)), np.nan)
    for _, r in g.iterrows():
        i, j = Ns.index(r["N"]), es.index(r["e"])
        if r["solid_fraction"] is not None and np.isfinite(float(r["solid_fraction"])):
            F_[i, j] = float(r["solid_fraction"])
        if r["two_part"] is True or r["two_part"] == 1.0:
            ax.add_patch(plt.Rectangle((j - 0.46, i - 0.46), 0.92, 0.92, fill=False, ec="red", lw=2, zorder=3))
        if r["status"] != "ok":
            ax.plot(j, i, "x", color="red", ms=8, zorder=4)
            continue
        st = REGIME_STYLE.get(str(r["regime"]), REGIME_STYLE["irregular"])
        irregular = st is REGIME_STYLE["irregular"]
        ax.scatter(j, i, marker="o" if irregular else st["marker"], c="0.15" if irregular else st["color"],
                   edgecolors="white" if irregular else "black", linewidths=0.6, s=16 if irregular else 36, zorder=4)
    im = ax.imshow(F_, origin="lower", cmap="Blues", vmin=0, vmax=1, aspect="auto")
    ax.set_xticks(range(len(es)), [f"{x:g}" for x in es])
    ax.set_yticks(range(len(Ns)), [str(int(x)) for x in Ns])
    ax.set_xlabel("restitution e = e′")
    ax.set_ylabel("beads N")
    return im


def atlas(tab, out_png):
    """Regime atlas over (N, e): one panel per forcing point, colour = solid-like fraction nₛ/N,
    marker = motion regime, red outline = solid-like lower part under a dilated upper part; last
    panel: the solid-like fraction against N(1−e) with the onset of the two-part column."""
    from matplotlib.lines import Line2D

    plt = mpl()
    groups = list(tab.groupby(["omega", "a"], sort=True)) if len(tab) else []
    n = max(len(groups), 1)
    fig, axes = plt.subplots(1, n + 1, figsize=(4.4 * (n + 1), 4.6), layout="constrained", squeeze=False)
    axes = axes[0]
    if not groups:
        empty(axes[0], "no atlas scenes", "restitution e = e′", "beads N")
        axes[1].axis("off")
        save_png(fig, out_png)
        return
    ans = atlas_answer(tab)
    im = None
    for k, ((w, a), g) in enumerate(groups):
        im = _atlas_panel(axes[k], g, plt)
        axes[k].set_title(f"ω = {F.short(w)}, a = {F.short(a)}", fontsize=9)
        st = n_style(k)
        ok = g[g["two_part"].notna()]
        x = ok["N_1_minus_e"].astype(float)
        yes = ok["two_part"].astype(bool)
        y = ok["solid_fraction"].astype(float)
        # open markers drawn last and larger, so a filled point under an open one stays visible
        axes[-1].plot(x[yes], y[yes], st["marker"], color=st["color"], ms=6, ls="none")
        axes[-1].plot(x[~yes], y[~yes], st["marker"], mfc="none", color=st["color"], ms=8, ls="none")
        thr = ans.get((float(w), float(a)), {}).get("threshold", math.nan)
        if np.isfinite(thr):
            axes[-1].axvline(thr, color=st["color"], ls=":", lw=1)
    fig.colorbar(im, ax=list(axes[:-1]), location="bottom", shrink=0.6, aspect=40,
                 label="colour: solid-like fraction $n_s/N$ ($n_s$: beads in the solid-like lower part)")
    last = axes[-1]
    last.set_xscale("log")
    log_ticks(last.xaxis, *last.get_xlim())
    last.set_xlabel("N (1 − e)")
    last.set_ylabel("solid-like fraction $n_s/N$")
    last.set_title("against N(1 − e); dotted: onset estimate", fontsize=9)
    handles = [Line2D([], [], ls="none", **{"marker": n_style(k)["marker"], "color": n_style(k)["color"]},
                      label=f"ω = {F.short(w)}, a = {F.short(a)}") for k, ((w, a), _) in enumerate(groups)]
    handles += [Line2D([], [], ls="none", marker="o", color="0.3", label="filled: two-part column"),
                Line2D([], [], ls="none", marker="o", mfc="none", color="0.3", label="open: not two-part")]
    handles += [Line2D([], [], ls="none", marker=st["marker"], mfc=st["color"], mec="black", label=st["label"])
                for name, st in REGIME_STYLE.items() if name != "irregular"]
    handles += [Line2D([], [], ls="none", marker="o", ms=4, mfc="0.15", mec="white", label="irregular")]
    handles += [Line2D([], [], ls="none", marker="s", mfc="none", mec="red", mew=2, ms=9,
                       label="red outline: solid below, dilated above")]
    fig.legend(handles=handles, loc="outside lower center", ncol=5, fontsize=7, frameon=False)
    fig.suptitle("Regime atlas: where a solid-like lower part carries a dilated upper part", fontsize=10)
    save_png(fig, out_png)


def _profile_panel(axp, r, byid):
    """σ_i against z̄_i for both solvers, with exp(intercept + βz) over the fitted beads."""
    for who, fmt_, col in (("reference", "o", "tab:blue"), ("lammps", "s", "tab:orange")):
        p = byid.get(r.get(f"{who}_scene"))
        if p is None or not len(p):
            continue
        lab = "reference (hard spheres)" if who == "reference" else "LAMMPS (soft spheres)"
        axp.errorbar(p["zbar"], p["sigma"], yerr=p["sigma_err"], fmt=fmt_, color=col, ms=4, capsize=2,
                     mfc="none" if who == "lammps" else col, label=lab)
        b, c = r.get(f"{who}_beta"), r.get(f"{who}_exp_intercept")
        if b is not None and c is not None and np.isfinite(b) and np.isfinite(c):
            zf = p["zbar"].to_numpy(float)[fit_range(len(p), FIT_FIRST, FIT_LAST_FROM_TOP)]
            zz = np.linspace(zf.min(), zf.max(), 50)
            axp.plot(zz, np.exp(c + b * zz), color=col, lw=1.2, ls="--" if who == "lammps" else "-",
                     label=f"{lab}: exp(βz) fit, beads {FIT_FIRST}..N−{FIT_LAST_FROM_TOP}, β = {F.num(b)} / d")
    axp.set_yscale("log")
    log_ticks(axp.yaxis, *axp.get_ylim())
    axp.set_xlabel(ZBAR)
    axp.set_ylabel(SIGMA)
    chi = ""
    if np.isfinite(r.get("profile_chi2", math.nan)):
        chi = (f"\nwhole profile: χ² = {F.num(r['profile_chi2'])} over {int(r['profile_dof'])} beads, "
               f"p = {F.num(r['profile_p'], 2)}")
    axp.set_title(f"{F.scene_name(int(r['N']), r['e'], r['e_wall'], r['omega'], r['a'])}{chi}", fontsize=8)
    axp.legend(fontsize=6, loc="upper left")


def crosscheck(tab, profiles, out_png):
    """LAMMPS against the reference solver: β side by side, and per point the σ_i profiles of both
    solvers with their fitted exp(βz) and the bead-by-bead χ²."""
    plt = mpl()
    n = max(len(tab), 1)
    fig, axes = plt.subplots(1, 1 + n, figsize=(4.8 * (1 + n), 4.6), layout="constrained", squeeze=False)
    ax = axes[0][0]
    if tab.empty:
        empty(ax, "no LAMMPS/reference pairs", "cross-check point", BETA)
        save_png(fig, out_png)
        return
    x = np.arange(len(tab))
    nan = np.full(len(tab), np.nan)
    ax.errorbar(x - 0.1, tab.get("reference_beta", nan).astype(float), yerr=tab.get("reference_beta_err", nan).astype(float),
                fmt="o", capsize=3, label="reference (hard spheres)")
    ax.errorbar(x + 0.1, tab["lammps_beta"].astype(float), yerr=tab["lammps_beta_err"].astype(float), fmt="s",
                mfc="none", capsize=3, label="LAMMPS (soft spheres)")
    ax.set_xticks(x, [f"ω = {F.short(r['omega'])}\na = {F.short(r['a'])}" for _, r in tab.iterrows()], fontsize=8)
    ax.set_xlim(-0.6, len(tab) - 0.4)
    ax.set_xlabel(f"cross-check point (N = {int(tab['N'].iloc[0])}, {F.restitution(tab['e'].iloc[0], tab['e_wall'].iloc[0])})")
    ax.set_ylabel(BETA)
    ax.set_title("β ± 1σ (fit and sampling): LAMMPS against the reference", fontsize=9)
    ax.legend(fontsize=7)
    byid = {k: g.sort_values("bead") for k, g in profiles.groupby("scene_id")} if len(profiles) else {}
    for k, (_, r) in enumerate(tab.iterrows()):
        _profile_panel(axes[0][k + 1], r, byid)
    save_png(fig, out_png)
