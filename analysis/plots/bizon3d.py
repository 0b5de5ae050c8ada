"""Figures of the 3D study's page (docs/layer3d/patterns.md), drawn from its tables: the pattern
diagram in (f*, Γ) with Bizon et al.'s cases, Melo et al.'s onsets and this project's committed
cells; λ/H against f* at Γ = 3 with the experimental relation.

Inputs are the rows of :mod:`analysis.studies.bizon3d.report` (plain dicts), never files.
"""

from __future__ import annotations

import numpy as np

from ..io import save_figure
from .style import mpl

#: Melo, Umbanhowar & Swinney's onsets (PRL 75, 3838, 1995): f/2 patterns from Γ ≈ 2.4, f/4
#: from Γ ≈ 5.7 (the values issue 33 quotes)
MELO_F2, MELO_F4 = 2.4, 5.7
MARKERS = {"stripes": "s", "squares": "D", "hexagons": "h", "alternating hexagons": "H",
           "disordered": "x", "flat": "o", None: "o"}


def pattern_diagram(cases: list[dict], cells: list[dict], path) -> None:
    """``cases``: {name, fstar, gamma, pattern, period}; ``cells``: {id, fstar, gamma, pattern,
    period, settled} of the committed cells."""
    plt = mpl()
    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    ax.axhspan(MELO_F2, MELO_F4, color="C0", alpha=0.08, lw=0)
    ax.axhspan(MELO_F4, 7.0, color="C1", alpha=0.08, lw=0)
    ax.axhline(MELO_F2, color="C0", lw=1, ls="--", label=f"f/2 onset, Melo et al. (Γ ≈ {MELO_F2})")
    ax.axhline(MELO_F4, color="C1", lw=1, ls="--", label=f"f/4 onset, Melo et al. (Γ ≈ {MELO_F4})")
    for c in cases:
        ax.plot(c["fstar"], c["gamma"], MARKERS.get(c["pattern"], "o"), ms=11, mfc="none", mec="k", mew=1.2)
        ax.annotate(f"{c['name']}: {c['pattern']}, {c['period']}", (c["fstar"], c["gamma"]),
                    xytext=(8, -3), textcoords="offset points", fontsize=7.5)
    for i, c in enumerate(cells):
        colour = "C2" if c["settled"] else "C3"
        ax.plot(c["fstar"], c["gamma"], MARKERS.get(c["pattern"], "o"), ms=6, color=colour,
                label=("this project, settled" if c["settled"] else "this project, not settled")
                if i == next(j for j, d in enumerate(cells) if d["settled"] == c["settled"]) else None)
    ax.plot([], [], "o", ms=11, mfc="none", mec="k", label="Bizon et al. 1998 (open: their pattern)")
    ax.set_xlabel("f* = f √(H/g)")
    ax.set_ylabel("Γ = aω²/g")
    ax.set_xlim(0.15, 1.2)
    ax.set_ylim(1.5, 7.0)
    ax.set_title("Patterns of the 3D layer in (f*, Γ)", fontsize=10)
    ax.legend(fontsize=7, loc="lower right", framealpha=0.9)
    fig.tight_layout()
    save_figure(path, fig)


def dispersion(points: list[dict], H: float, path, cases: list[dict] = ()) -> None:
    """λ/H against f* at Γ = 3: ``points`` {fstar, lambda, lambda_err, counts, drift} of the
    committed cells (a grey bar: λ of the first and last stable block), Bizon et al.'s cases at
    Γ = 3 (``cases``: {fstar, lambda, gamma}), beside the experimental relation."""
    from matplotlib.ticker import NullFormatter, ScalarFormatter

    plt = mpl()
    fig, ax = plt.subplots(figsize=(6.0, 4.2))
    x = np.geomspace(0.2, 1.5, 100)
    ax.plot(x, 1 + 1.1 * x ** -1.32, "k", lw=1.2, label=r"experiment: $\lambda/H = 1 + 1.1\,f^{*\,-1.32}$")
    for c in cases:
        if abs(c["gamma"] - 3.0) < 1e-9:
            ax.plot(c["fstar"], c["lambda"] / H, "s", ms=8, mfc="none", mec="k")
    if any(abs(c["gamma"] - 3.0) < 1e-9 for c in cases):
        ax.plot([], [], "s", ms=8, mfc="none", mec="k", label="Bizon et al. 1998, Γ = 3 (100 d box)")
    for p in points:
        if p.get("lambda") is None:
            continue
        d = p.get("drift")
        if d:
            ax.plot([p["fstar"]] * 2, [d["first"] / H, d["last"] / H], color="0.6", lw=4, alpha=0.6,
                    solid_capstyle="butt")
        ax.errorbar(p["fstar"], p["lambda"] / H, yerr=(p.get("lambda_err") or 0) / H, fmt="o",
                    ms=6, capsize=3, color="C0" if p.get("counts") else "C3")
    ax.plot([], [], "o", color="C0", label="3D layer, resolved (error ≤ 5 %)")
    ax.plot([], [], "o", color="C3", label="3D layer, not counted (unresolved or unsettled)")
    ax.plot([], [], color="0.6", lw=4, alpha=0.6, label="λ of its first and last stable block (post hoc)")
    ax.set_xscale("log")
    ax.set_yscale("log")
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(ScalarFormatter())
        axis.set_minor_formatter(NullFormatter())
    ax.set_xticks([0.2, 0.3, 0.5, 0.7, 1.0, 1.5])
    ax.set_yticks([2, 3, 5, 7, 10])
    ax.set_xlabel("f* = f √(H/g)")
    ax.set_ylabel("λ / H")
    ax.set_title(f"3D dispersion at Γ = 3 (H = {H:g} d)", fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    save_figure(path, fig)
