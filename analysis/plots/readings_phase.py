"""Figures of the phase-resolved β (issue 35), drawn from the tables of `snakemake readings_phase`
(analysis.studies.readings.phase_resolved): β(φ) at the Fig. 3 points for each e, and the map of
the maximum over φ of β beside the β of the paper's line.  They compute nothing a verdict reads.
"""
from __future__ import annotations

import math

import numpy as np

from ..paper import paper_lambda
from .style import AMP, BETA, OMEGA, mpl, note, save_png


def beta_phi(curves, rows, fig3, e_values, out_png):
    """One panel per Fig. 3 point (N = 10): β(φ) ± its bootstrap error over the period, one curve per e;
    β over all phases as a dashed line of the same colour."""
    plt = mpl()
    n = len(fig3)
    ncol = 4
    nrow = int(math.ceil(n / ncol))
    fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.8 * nrow), squeeze=False, sharex=True)
    cmap = plt.get_cmap("viridis")
    for k, (lab, w, a) in enumerate(fig3):
        ax = axes[k // ncol][k % ncol]
        for q, e in enumerate(e_values):
            col = cmap(q / max(len(e_values) - 1, 1) * 0.9)
            c = curves[(np.abs(curves["e"] - e) < 1e-12) & (curves["N"] == 10) & (np.abs(curves["omega"] - w) < 1e-9)
                       & (np.abs(curves["a"] - a) < 1e-9)].sort_values("phase")
            if c.empty:
                continue
            ph, b, s = (c[k2].to_numpy(float) for k2 in ("phase", "beta", "beta_err"))
            ax.plot(ph, b, "-o", ms=2.5, lw=1, color=col, label=f"e = e′ = {e:g}")
            ax.fill_between(ph, b - s, b + s, color=col, alpha=0.25, lw=0)
            r = rows[(np.abs(rows["e"] - e) < 1e-12) & (rows["N"] == 10) & (np.abs(rows["omega"] - w) < 1e-9)
                     & (np.abs(rows["a"] - a) < 1e-9)]
            if len(r) and np.isfinite(float(r["beta_all"].iloc[0])):
                ax.axhline(float(r["beta_all"].iloc[0]), color=col, ls="--", lw=0.8)
        ax.axhline(0, color="0.6", lw=0.5)
        ax.set_title(f"Fig. 3{lab}: ω = {w:g}, a = {a:g}", fontsize=9)
        ax.set_xlim(0, 2 * math.pi)
        if k % ncol == 0:
            ax.set_ylabel(BETA)
        if k // ncol == nrow - 1 or k + ncol >= n:
            ax.set_xlabel("plate phase φ (rad)")
    for k in range(n, nrow * ncol):
        axes[k // ncol][k % ncol].axis("off")
    h, lab = axes[0][0].get_legend_handles_labels()
    if h:
        axes[-1][-1].legend(h, lab, loc="center", fontsize=8, title="band: ±1σ (bootstrap)\ndashed: β over all φ",
                            title_fontsize=7)
    fig.suptitle("β(φ): Δ at one plate phase, N = 10 (gaps: phases where the column repeats itself)", fontsize=10)
    fig.tight_layout()
    save_png(fig, out_png)


def _grid(df, col):
    ws, aa = np.sort(df["omega"].unique()), np.sort(df["a"].unique())
    v = df.pivot_table(index="a", columns="omega", values=col, aggfunc="first", dropna=False)
    return ws, aa, v.reindex(index=aa, columns=ws).to_numpy(dtype=float)


def max_map(rows, e, fig3, out_png):
    """Per N (columns): the bias-corrected max over φ of β (cells with it above 2σ coloured, the
    others grey), its bias, and the β = 2π/λ of the paper's line λ = −30.418 + 17.378 aω (the paper's
    Figs. 4, 6, 8 are contour maps without numbers; its maxima follow that line)."""
    from matplotlib.colors import LogNorm

    plt = mpl()
    g = rows[(rows["grid"] == "maps") & (np.abs(rows["e"] - e) < 1e-12) & (rows["status"] == "ok")].copy()
    Ns = sorted(int(n) for n in g["N"].unique())
    fig, axes = plt.subplots(3, max(len(Ns), 1), figsize=(4.0 * max(len(Ns), 1), 9.6), squeeze=False)
    g["shown"] = np.where(g["beta_max_significant"].astype(bool), g["beta_max_corrected"].astype(float), np.nan)
    g["grey"] = np.where(~g["beta_max_significant"].astype(bool) & np.isfinite(g["beta_max"].astype(float)), 1.0, np.nan)
    g["paper"] = [2 * math.pi / lam if lam > 0 else np.nan for lam in paper_lambda(g["omega"] * g["a"])]
    vals = np.concatenate([g["shown"].to_numpy(float), g["paper"].to_numpy(float)])
    vals = vals[np.isfinite(vals) & (vals > 0)]
    norm = LogNorm(vmin=max(float(vals.min()), 1e-3), vmax=float(vals.max())) if vals.size else None
    bmax = float(np.nanmax(np.abs(g["beta_max_bias"].astype(float)))) if np.isfinite(g["beta_max_bias"].astype(float)).any() else 1.0
    for k, N in enumerate(Ns):
        d = g[g["N"] == N]
        W, A = np.meshgrid(*_grid(d, "shown")[:2])
        ws, aa, shown = _grid(d, "shown")
        _, _, grey = _grid(d, "grey")
        _, _, bias = _grid(d, "beta_max_bias")
        _, _, pap = _grid(d, "paper")
        ax = axes[0][k]
        ax.pcolormesh(W, A, np.ma.masked_invalid(grey), shading="nearest", cmap="Greys", vmin=0, vmax=3)
        m = ax.pcolormesh(W, A, np.ma.masked_invalid(shown), shading="nearest", cmap="magma", norm=norm)
        ax.set_title(f"N = {N}, e = e′ = {e:g}: max over φ of β − bias\n(grey: not above 2σ; white: periodic)",
                     fontsize=8)
        fig.colorbar(m, ax=ax, label=BETA)
        ax2 = axes[1][k]
        m2 = ax2.pcolormesh(W, A, np.ma.masked_invalid(bias), shading="nearest", cmap="coolwarm",
                            vmin=-bmax, vmax=bmax)
        ax2.set_title(f"N = {N}: bootstrap bias of the maximum", fontsize=8)
        fig.colorbar(m2, ax=ax2, label="bias (1/d)")
        ax3 = axes[2][k]
        m3 = ax3.pcolormesh(W, A, np.ma.masked_invalid(pap), shading="nearest", cmap="magma", norm=norm)
        ax3.set_title(f"beside the paper's Fig. {dict([(10, 4), (12, 6), (14, 8)]).get(N, '?')}: "
                      "β = 2π/λ of its line", fontsize=8)
        fig.colorbar(m3, ax=ax3, label=BETA)
        for axx in (ax, ax2, ax3):
            axx.set_xlabel(OMEGA)
            axx.set_ylabel(AMP)
            if N == 10:
                axx.plot([p[1] for p in fig3], [p[2] for p in fig3], "c+", ms=7)
        if not np.isfinite(shown).any():
            note(ax, "no cell above 2σ")
    fig.suptitle("The maximum over the plate phase of β (issue 35; + the paper's Fig. 3 points)", fontsize=10)
    fig.tight_layout()
    save_png(fig, out_png)
