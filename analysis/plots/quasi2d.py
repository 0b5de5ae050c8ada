r"""Figures of the quasi-2D cell: lambda measured vs predicted, h(x, t), S(q).

Each ``fig_*`` function builds and returns a matplotlib figure (testable with
``tests/figure_checks.assert_readable``); each ``plot_*`` saves it through
:func:`analysis.io.save_figure`.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.cells.quasi2d import surface as surf
from analysis.io import save_figure
from analysis.scene import canon


def _finite_prediction(row: dict, key: str) -> bool:
    """A prediction 2 pi/beta worth plotting: beta > 0 by more than its error (lambda_err < lambda)."""
    lam, err = row.get(key), row.get(key + "_err")
    return lam is not None and lam > 0 and (err is None or err < lam)


def fig_comparison(rows, title: str | None = None):
    """lambda measured on the quasi-2D surface against each prediction, with the identity line.

    A prediction whose beta is not positive beyond its error (a rigid or
    inverted column: no finite 2 pi/beta) is left out of the plot; it stays in
    the CSV.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    preds = [("lambda_1d_reference", "1D reference solver", "o"),
             ("lambda_1d_lammps", "1D LAMMPS", "s"),
             ("lambda_q2d_layers", "quasi-2D layers", "^"),
             ("lambda_paper_line", "paper's line -30.4 + 17.4 a$\\omega$", "x")]
    fig, ax = plt.subplots(figsize=(5.6, 5.0))
    lo, hi = math.inf, -math.inf
    for key, label, mk in preds:
        xs, ys, xe, ye = [], [], [], []
        for r in rows:
            # beta not significantly > 0 predicts no finite wavelength: nothing to plot against
            if r.get(key) is None or r.get("lambda_measured") is None or not _finite_prediction(r, key):
                continue
            xs.append(r[key])
            xe.append(r.get(key + "_err") or 0.0)
            ys.append(r["lambda_measured"])
            ye.append(r.get("lambda_measured_err") or 0.0)
        if xs:
            ax.errorbar(xs, ys, xerr=xe, yerr=ye, fmt=mk, label=label, capsize=2, ms=6,
                        mfc="none" if mk != "x" else None)
            lo, hi = min(lo, *xs, *ys), max(hi, *xs, *ys)
    # no significant ripple: where the maximum of S was, against each prediction, in grey
    for key, label, mk in preds:
        sel = [r for r in rows if r.get(key) is not None and _finite_prediction(r, key)
               and r.get("lambda_measured") is None and r.get("lambda_peak") is not None]
        xs = [r[key] for r in sel]
        ys = [r["lambda_peak"] for r in sel]
        if xs:
            ax.plot(xs, ys, mk, color="0.6", mfc="none", ms=6,
                    label=f"{label}: no ripple measured (max of S shown)")
            lo, hi = min(lo, *xs, *ys), max(hi, *xs, *ys)
    for r in rows:
        if r.get("lambda_measured") is not None and r.get("pattern"):
            ax.annotate(f"{r['pattern']} ({canon(r['omega'])},{canon(r['a'])})",
                        (r.get("lambda_paper_line") or r["lambda_measured"], r["lambda_measured"]),
                        fontsize=7, alpha=0.7, xytext=(4, -10), textcoords="offset points")
    logscale = math.isfinite(lo) and lo > 0 and hi / lo > 20
    if logscale:
        lo, hi = lo / 1.5, hi * 1.5
        ax.set_xscale("log")
        ax.set_yscale("log")
    elif math.isfinite(lo):
        pad = 0.1 * (hi - lo + 1.0)
        lo, hi = max(0.0, lo - pad), hi + pad
    else:
        lo, hi = 0.0, 1.0
    ax.plot([lo, hi], [lo, hi], "k--", lw=1, label="identity")
    ax.set_xlim(lo, hi)
    ax.set_ylim(lo, hi)
    ax.set_xlabel(r"$\lambda$ predicted $= 2\pi d/\beta$  (d)")
    ax.set_ylabel(r"$\lambda$ measured on the quasi-2D surface  (d)")
    ax.set_title(title or r"Quasi-2D ripples: measured vs predicted $\lambda$")
    if not any(r.get("lambda_measured") is not None for r in rows):
        ax.text(0.03, 0.97, "no significant ripple: no cell has a measured wavelength\n"
                "(grey: where the maximum of S was)" if any(r.get("lambda_peak") for r in rows)
                else "no significant ripple: no cell has a measured wavelength",
                transform=ax.transAxes, va="top", ha="left", fontsize=8,
                bbox=dict(boxstyle="round", fc="white", ec="0.7"))
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="lower right", framealpha=0.85)
    if logscale:
        log_ticks(ax.xaxis, lo, hi)
        log_ticks(ax.yaxis, lo, hi)
    fig.tight_layout()
    return fig


def plot_comparison(rows, path: str | Path, title: str | None = None) -> Path:
    """:func:`fig_comparison`, saved."""
    save_figure(path, fig_comparison(rows, title), dpi=130)
    return Path(path)


#: each 2 pi d / beta prediction's marker and colour (one colour per meaning in every figure of
#: both dispersion studies)
PRED_MARKERS = {"ref_cluster": "s", "ref_tc": "D", "lammps_1d": "v", "layers": "^", "paper": "x"}
PRED_COLOURS = {"ref_cluster": "C1", "ref_tc": "C2", "lammps_1d": "C3", "layers": "C4", "paper": "C5"}
#: the labels of the figures: what each prediction is, with the TC model spelled out
PRED_LABELS = {"ref_cluster": "2πd/β, 1D hard spheres, cluster regularization",
               "ref_tc": "2πd/β, 1D hard spheres, TC model (a collision within $t_c$ of\n"
                         "the last one is elastic)",
               "lammps_1d": "2πd/β, 1D soft spheres (LAMMPS)",
               "layers": "2πd/β of the cell's own layers",
               "paper": "the paper's line −30.4 + 17.4 aω"}

def pyplot():
    """matplotlib's pyplot on the Agg backend (imported on first use)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def log_ticks(axis, lo: float, hi: float, max_ticks: int = 7) -> None:
    """Readable ticks on a log axis from lo to hi: 1-2-5 values (fewer if they would crowd),
    written as plain numbers; no minor labels (they run together on a short log axis)."""
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    lo, hi = min(lo, hi), max(lo, hi)
    ticks = []
    for steps in ((1, 2, 3, 5), (1, 2, 5), (1, 3), (1,)):
        ticks = [m * 10.0 ** k for k in range(math.floor(math.log10(lo)) - 1,
                                               math.ceil(math.log10(hi)) + 1)
                 for m in steps if lo <= m * 10.0 ** k <= hi]
        if len(ticks) <= max_ticks:
            break
    if len(ticks) < 2:  # less than one 1-2-5 step inside: the two ends
        ticks = [lo, hi]
    axis.set_major_locator(FixedLocator(ticks))
    fmt = ScalarFormatter()
    fmt.set_scientific(False)
    axis.set_major_formatter(fmt)
    axis.set_minor_formatter(NullFormatter())


def fig_spacetime(strobe: np.ndarray, width: float, title: str | None = None, t0: float = 0.0,
                  every: int = 1, mode: int | None = None):
    """Space-time image of stroboscopic frames strobe[k, j]: h - <h>_x, x across, periods up.

    With ``mode`` (the S(q) peak mode n*), a second panel shows the same relief band-passed to
    the modes n* - 1 .. n* + 1 (:func:`analysis.cells.quasi2d.surface.band_pass`, what pattern rule 2 reads):
    the ripple of wavelength W/n*, which saltating beads hide in the raw relief."""
    plt = pyplot()
    g = surf.relief(np.asarray(strobe, dtype=float))
    panels = [(g, "free surface h(x, t) − ⟨h⟩ₓ (topmost bead of each slice)")]
    if mode and mode >= 1 and g.size:
        lo, hi = max(1, mode - surf.BAND_HALF_WIDTH), mode + surf.BAND_HALF_WIDTH
        gb = surf.band_pass(np.nan_to_num(g), lo, hi)
        panels.append((gb, f"the same, modes n = {lo}…{hi} only: the ripple at λ = W/{mode} = "
                           f"{width / mode:.3g} d"))
    fig, axes = plt.subplots(len(panels), 1, figsize=(7.0, 3.0 + 2.6 * len(panels)), squeeze=False)
    for ax, (v, what) in zip(axes[:, 0], panels):
        # colour range: the 98th percentile of |value|, so that a few saltating beads do not wash
        # out the relief (they saturate the scale instead)
        lim = float(np.nanpercentile(np.abs(v), 98)) if v.size else 1.0
        lim = lim if lim > 0 else 1.0
        im = ax.imshow(v, aspect="auto", origin="lower", cmap="RdBu_r", vmin=-lim, vmax=lim,
                       extent=[0, width, t0, t0 + v.shape[0] * every], interpolation="nearest")
        ax.set_xlabel("x (d)")
        ax.set_ylabel(f"t (periods T, one row per {every} T)" if every > 1 else "t (periods T, stroboscopic)")
        ax.set_title(what, fontsize=8.5)
        fig.colorbar(im, ax=ax, label="height (d)")
    fig.suptitle(title or "free surface, stroboscopic", fontsize=9)
    fig.tight_layout()
    return fig


def plot_spacetime(h: np.ndarray, width: float, samples_per_period: int, path: str | Path,
                   phase: int = 0, every: int = 1, title: str | None = None,
                   t0: float = 0.0) -> Path:
    """Space-time image of the stroboscopic surface h[phase::spp*every] (see :func:`fig_spacetime`)."""
    strobe = np.asarray(h)[phase::samples_per_period * every]
    save_figure(path, fig_spacetime(strobe, width, title, t0, every), dpi=130)
    return Path(path)


#: marker styles of the predicted wavelengths on S(q)
PREDICTION_STYLES = {"experimental relation": ("k", "-"), "1D reference (cluster)": ("C1", "--"),
                     "1D reference (TC)": ("C2", "--"), "1D LAMMPS": ("C3", "-."),
                     "quasi-2D layers": ("C4", ":"), "paper's line": ("C5", ":")}


def fig_structure_factor(lam, S, median: float, peak: float | None, significant: bool,
                         predictions: dict | None = None, title: str | None = None,
                         prominence_min: float = surf.PROMINENCE_MIN, mode: int | None = None):
    """S(lambda) on log axes with the significance band and the predicted wavelengths.

    ``lam``, ``S``: the searched modes (lambda = W/n >= lambda_min) and their power; the band
    below ``prominence_min`` x the median of S is shaded ("not significant"); the peak is marked
    only when ``significant``; ``predictions`` maps a label to a wavelength (units d), each drawn
    as a vertical line where it falls inside the plotted range, and listed as off the axis
    otherwise.
    """
    plt = pyplot()
    lam = np.asarray(lam, dtype=float)
    S = np.asarray(S, dtype=float)
    fig, ax = plt.subplots(figsize=(6.4, 5.2))
    ok = S > 0
    ax.plot(lam[ok], S[ok], ".-", color="C0", lw=1, ms=4, label="S(q), time average")
    thr = prominence_min * median
    lo_x, hi_x = float(lam[ok].min()), float(lam[ok].max())
    ymin = float(S[ok].min()) / 2 if ok.any() else 1e-6
    ymax = max(float(S[ok].max()) * 3, thr * 3) if ok.any() else 1.0
    ax.fill_between([lo_x, hi_x], [ymin] * 2, [thr] * 2, color="0.85", zorder=0,
                    label=f"not significant (< {prominence_min:g} × median S)")
    if significant and peak:
        note = "significant" if mode != 1 else "significant, but mode 1 = the cell: no ripple"
        ax.axvline(peak, color="r", lw=1.5, label=f"peak {peak:.1f} d ({note})")
    off = []
    for label, value in (predictions or {}).items():
        if value is None or not math.isfinite(value) or value <= 0:
            continue
        c, ls = PREDICTION_STYLES.get(label, ("0.4", ":"))
        if lo_x <= value <= hi_x:
            ax.axvline(value, color=c, ls=ls, lw=1.2, label=f"{label}: {value:.3g} d")
        else:
            off.append(f"{label} {value:.3g} d")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo_x / 1.05, hi_x * 1.05)
    ax.set_ylim(ymin, ymax)
    log_ticks(ax.xaxis, lo_x, hi_x)
    ax.set_xlabel(r"$\lambda = W/n$  (d)")
    ax.set_ylabel(r"$S(q)$  (d$^2$)")
    t = title or "surface structure factor"
    if not significant:
        t += "\nno significant peak"
    if off:
        t += "\noff the axis: " + ", ".join(off)
    ax.set_title(t, fontsize=8)
    ax.legend(fontsize=6.5, loc="upper center", bbox_to_anchor=(0.5, -0.16), ncol=2,
              framealpha=0.9)
    fig.tight_layout()
    return fig


def plot_structure_factor(h: np.ndarray, width: float, samples_per_period: int, path,
                          phase: int = 0, title: str | None = None,
                          predictions: dict | None = None) -> Path:
    """The time-averaged S(lambda) of h[phase::spp] (see :func:`fig_structure_factor`)."""
    strobe = np.asarray(h)[phase::samples_per_period]
    n, S = surf.structure_factor(strobe, width)
    n_hi = min(int(math.floor(width / surf.LAMBDA_MIN)), S.size - 1)
    wl = surf.wavelength(strobe, width)
    band = S[1:n_hi + 1]
    fig = fig_structure_factor(width / n[1:n_hi + 1], band, float(np.median(band)), wl.wavelength,
                               wl.significant, predictions, title, mode=wl.mode)
    save_figure(path, fig, dpi=130)
    return Path(path)
