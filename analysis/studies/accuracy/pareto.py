"""The Pareto plot of one scene: error against CPU time, every method and setting labelled.

Stage 7 of the accuracy study (figures; reads the CSV rows, computes nothing but the front).

Conventions of the figure:

* log-log axes spanning whole decades, so each axis has labelled ticks;
* an error that is numerically 0 (below 1e-9, or below beta_zero for an absolute beta error), and
  the best answer itself (error 0 by definition), is drawn on the shaded strip at the bottom whose
  y tick reads ``0``, with its method's marker; the best answer is the star;
* dashed: the statistical floor; dotted: the tolerance of the axis's own kind (relative on a
  relative axis, rel_tol / H_fit on the absolute beta axis); the step line is the Pareto front;
* the legends sit outside the axes (methods on the right of the figure, each panel's lines under
  it); point labels are placed where they overlap no other label and no marker.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np

from analysis.io import save_figure
from analysis.scene import canon
from analysis.studies.accuracy.convergence import pareto_front
from analysis.studies.accuracy.text import pct

_MSTYLE = {"tc": ("o", "tab:blue"), "cluster": ("s", "tab:green"), "stepped": ("^", "tab:purple"),
           "lammps_hooke": ("D", "tab:red"), "lammps_hertz": ("P", "tab:orange"), "window": ("x", "tab:gray")}
_PREFIX = {"lammps_hooke": "hooke ", "lammps_hertz": "hertz "}
#: label offsets (points) tried in turn: beside the marker first, then on rings further out (with a
#: leader line), right before left and up before down at each distance
_OFFSETS = [(8, 1), (8, -8), (-8, 1), (-8, -8), (0, 8), (0, -16)] + [
    (round(r * math.cos(math.radians(a))), round(r * math.sin(math.radians(a))) - 3)
    for r in (16, 26, 38, 52, 68) for a in (0, 180, 30, 150, -30, -150, 60, 120, -60, -120, 90, -90)]


def decades(lo: float, hi: float) -> tuple[float, float]:
    """(10^floor(log10 lo), 10^ceil(log10 hi)), at least one decade apart."""
    a = 10.0 ** math.floor(math.log10(lo))
    b = 10.0 ** math.ceil(math.log10(hi))
    return a, max(b, 10 * a)


def _log_ticks(ax, axis: str, lo: float, hi: float, zero: float | None = None) -> None:
    """Decade ticks from lo to hi (every k-th decade if there are many), labelled 10^n; a tick ``0``
    at ``zero`` (the error-0 strip) if given."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    n0, n1 = round(math.log10(lo)), round(math.log10(hi))
    step = max(1, math.ceil((n1 - n0) / 6))
    ticks = [10.0 ** n for n in range(n0, n1 + 1) if (n - n0) % step == 0]
    if zero is not None:
        ticks = [zero] + ticks
    ax_ = ax.yaxis if axis == "y" else ax.xaxis
    ax_.set_major_locator(FixedLocator(ticks))
    ax_.set_minor_locator(NullLocator())
    ax_.set_major_formatter(FuncFormatter(
        lambda v, _pos: "0" if zero is not None and v == zero else f"$10^{{{round(math.log10(v))}}}$"))


def log_axes(ax, xlim, lo: float, hi: float, zero: float) -> None:
    """Log-log axes over whole decades: x over ``xlim``, y from the error-0 strip below ``lo``
    (its tick ``0`` at ``zero``) to ``hi``."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(*xlim)
    ax.set_ylim(lo / 12.0, hi)
    _log_ticks(ax, "x", *xlim)
    _log_ticks(ax, "y", lo, hi, zero=zero)


def place_label(ax, renderer, x, y, text, color, avoid, placed, fontsize=6.5):
    """Annotate (x, y) at the first offset where the label overlaps no box of ``avoid``/``placed``
    and stays inside the axes; else where it overlaps least.  Appends the label's box to ``placed``."""
    axbox = ax.get_window_extent(renderer)
    ann = ax.annotate(text, (x, y), textcoords="offset points", xytext=_OFFSETS[0], fontsize=fontsize,
                      color=color, va="bottom")
    best = None
    for dx, dy in _OFFSETS:
        ann.set_position((dx, dy))
        ann.set_ha("left" if dx > 0 else "right" if dx < 0 else "center")
        bb = ann.get_window_extent(renderer).padded(2.0)  # a little air between labels
        outside = (max(0.0, axbox.x0 - bb.x0) + max(0.0, bb.x1 - axbox.x1) +
                   max(0.0, axbox.y0 - bb.y0) + max(0.0, bb.y1 - axbox.y1)) * 100.0
        hit = sum(max(0.0, min(bb.x1, o[2]) - max(bb.x0, o[0])) * max(0.0, min(bb.y1, o[3]) - max(bb.y0, o[1]))
                  for o in list(avoid) + placed)
        score = outside + hit
        if best is None or score < best[0]:
            best = (score, dx, dy, (bb.x0, bb.y0, bb.x1, bb.y1))
        if score == 0:
            break
    _, dx, dy, box = best
    ann.remove()
    far = abs(dy) > 10 or abs(dx) > 10
    ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy), fontsize=fontsize, color=color,
                va="bottom", ha="left" if dx > 0 else "right" if dx < 0 else "center",
                arrowprops=dict(arrowstyle="-", lw=0.4, color="0.55", shrinkA=0, shrinkB=3) if far else None)
    placed.append(box)


def _panel_values(d, y: str, resolved: bool, criteria: Mapping):
    """(errors with numerical zeros and the best row set to 0, floor line, tolerance line, its label)."""
    vals = d[y].astype(float)
    zero_level = criteria["beta_zero"] if (y == "y0" and not resolved) else 1e-9
    vals = vals.where(~(vals <= zero_level), 0.0)
    vals = vals.where(~d["is_best"].astype(bool), 0.0)
    f = "f0" if y == "y0" else "f1"
    floors = d.loc[~d["is_best"].astype(bool), f].astype(float)
    floors = floors[np.isfinite(floors) & (floors > zero_level)]
    floor = criteria["n_sigma"] * float(np.median(floors)) if len(floors) else math.nan
    if y == "y1" or resolved:
        tol, tol_label = criteria["rel_tol"], f"{pct(criteria['rel_tol'])} tolerance (relative)"
    elif "beta_tol_abs" in d and d["beta_tol_abs"].notna().any():
        tol = float(d["beta_tol_abs"].dropna().median())
        tol_label = f"tolerance rel_tol / H_fit = {tol:.2g} (absolute, beta_best = 0)"
    else:
        tol, tol_label = math.nan, ""
    return vals, floor, tol, tol_label


def _panel(ax, d, y: str, ylab: str, resolved: bool, criteria: Mapping, xlim):
    """One panel without its point labels; returns (the settings on its Pareto front, plotted y)."""
    from matplotlib.lines import Line2D

    vals, floor, tol, tol_label = _panel_values(d, y, resolved, criteria)
    pos = vals[(vals > 0) & np.isfinite(vals)]
    lo_c = [x for x in (pos.min() if len(pos) else math.nan, floor, tol) if math.isfinite(x) and x > 0]
    hi_c = [x for x in (pos.max() if len(pos) else math.nan, floor, tol) if math.isfinite(x) and x > 0]
    lo, hi = decades(min(lo_c), max(hi_c)) if lo_c else (1e-3, 1.0)
    zero_y = lo / 5.0
    yplot = vals.where(vals > 0, zero_y)
    cost = d["cpu_seconds"].astype(float).clip(lower=1e-6)
    ax.axhspan(lo / 12.0, lo / 2.2, color="0.93", zorder=0, lw=0)
    for m, g in d.groupby("method", sort=False):
        mk, col = _MSTYLE.get(m, ("o", "k"))
        best = g["is_best"].astype(bool)
        ax.scatter(cost[g.index[~best]], yplot[g.index[~best]], marker=mk, color=col, s=40, zorder=3)
        if best.any():
            ax.scatter(cost[g.index[best]], yplot[g.index[best]], marker="*", color=col, s=170, zorder=4,
                       edgecolors="k", linewidths=0.5)
    # the best answer's own error is 0 by definition: it is not a competitor on the front
    notbest = ~d["is_best"].astype(bool).values
    mask = np.zeros(len(d), dtype=bool)
    mask[notbest] = pareto_front(cost.values[notbest], vals.values[notbest])
    front = d[mask].assign(c=cost[mask], yy=yplot[mask]).sort_values("c")
    handles = []
    if len(front):
        ax.step(front["c"], front["yy"], where="post", color="k", lw=0.8, alpha=0.6, zorder=2)
        handles.append(Line2D([], [], color="k", lw=0.8, alpha=0.6, label="Pareto front"))
    if math.isfinite(floor):
        ax.axhline(floor, color="k", ls="--", lw=1)
        handles.append(Line2D([], [], color="k", ls="--", lw=1,
                              label=f"statistical floor ({canon(criteria['n_sigma'])} x median SE)"))
    if math.isfinite(tol):
        ax.axhline(tol, color="tab:red", ls=":", lw=1.2)
        handles.append(Line2D([], [], color="tab:red", ls=":", lw=1.2, label=tol_label))
    handles.append(Line2D([], [], color="0.85", lw=6, label="error 0 (numerically, and the best answer)"))
    log_axes(ax, xlim, lo, hi, zero_y)
    ax.set_xlabel("CPU seconds (ensemble, transient included)")
    ax.set_ylabel(ylab)
    ax.grid(True, which="major", alpha=0.25)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=2, fontsize=7,
              frameon=False)
    return front["setting"].tolist(), yplot


def _label_all(ax, d, cost, yplot) -> None:
    """Label every point with its setting (the layout must be final: placement is in display space)."""
    fig = ax.figure
    r = fig.canvas.get_renderer()
    pt = fig.dpi / 72.0
    xy = {i: ax.transData.transform((float(cost[i]), float(yplot[i]))) for i in d.index}
    rad = {i: (7.0 if bool(d.at[i, "is_best"]) else 4.5) * pt for i in d.index}
    avoid = [(x - rad[i], y - rad[i], x + rad[i], y + rad[i]) for i, (x, y) in xy.items()]
    placed: list = []
    for i in sorted(d.index, key=lambda i: (float(yplot[i]), float(cost[i]))):
        m = d.at[i, "method"]
        txt = _PREFIX.get(m, "") + str(d.at[i, "setting"]).split(" [best")[0]
        if bool(d.at[i, "is_best"]):
            txt = "BEST " + txt
        place_label(ax, r, float(cost[i]), float(yplot[i]), txt, _MSTYLE.get(m, ("o", "k"))[1], avoid, placed)


def pareto_figure(d, title: str, criteria: Mapping):
    """The figure (matplotlib Figure, Pareto fronts per panel) of one scene's CSV rows ``d``.

    Left panel: beta error against the best (relative when beta_best is resolved, else
    |beta - beta_best|); right panel: RMS relative error of the sigma profile.  The Pareto front
    (no other setting is both cheaper and more accurate; the best answer itself is not a
    competitor) is a step line.  See the module docstring for the conventions.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    d = d[d["status"].isin(["ok", "partial"])].copy()
    resolved = bool(d["beta_resolved"].fillna(False).astype(bool).any())
    if resolved:
        d["y0"], d["f0"] = d["beta_rel_err"], d["beta_rel_floor"]
        ylab0 = "|beta - beta_best| / |beta_best|  (relative)"
    else:
        d["y0"], d["f0"] = d["beta_diff"].abs(), d["beta_floor"]
        ylab0 = "|beta - beta_best|  (absolute; beta_best = 0)"
    d["y1"], d["f1"] = d["sigma_rms"], d["sigma_floor"]
    cost = d["cpu_seconds"].astype(float).clip(lower=1e-6)
    xlim = decades(float(cost.min()), float(cost.max())) if len(d) else (1e-3, 1.0)
    fig, axes = plt.subplots(1, 2, figsize=(15, 6.5), constrained_layout=True)
    f0, y0 = _panel(axes[0], d, "y0", ylab0, resolved, criteria, xlim)
    f1, y1 = _panel(axes[1], d, "y1", "RMS_i (sigma_i / sigma_best,i - 1)  (relative)", resolved, criteria, xlim)
    handles = [Line2D([], [], ls="", marker=_MSTYLE.get(m, ("o", "k"))[0], color=_MSTYLE.get(m, ("o", "k"))[1],
                      markersize=7, label=m) for m in d["method"].drop_duplicates()]
    handles.append(Line2D([], [], ls="", marker="*", color="0.4", markeredgecolor="k", markersize=12,
                          label="best answer"))
    fig.legend(handles=handles, loc="outside right upper", fontsize=8, title="method", title_fontsize=8)
    fig.suptitle(title, fontsize=10)
    fig.canvas.draw()  # the final layout, then freeze it: labels are placed in display space
    fig.set_layout_engine("none")
    for ax, yplot in ((axes[0], y0), (axes[1], y1)):
        _label_all(ax, d, cost, yplot)
    return fig, {"y0": f0, "y1": f1}


def pareto_plot(d, path, title: str, criteria: Mapping) -> dict:
    """Draw :func:`pareto_figure` and save it to ``path``; returns the fronts."""
    fig, fronts = pareto_figure(d, title, criteria)
    save_figure(path, fig, dpi=130)
    return fronts
