r"""Figures of the dispersion study, from the per-point summaries and the pooled rows of
:mod:`analysis.studies.dispersion1.rules` (nothing is run here).

* ``lambda_over_H_vs_f.png``: lambda/H against f sqrt(H/g) on log axes, the experimental curve,
  the measured ripples (seeds pooled) and every finite prediction of the same points;
* ``lambda_vs_N.png``: lambda against N at omega = 1, Gamma = 3 with the experimental curve;
* ``pattern_diagram.png``: the pattern of every cell in the (Gamma, omega) plane with the
  experimental onsets of f/2 and f/4, one panel per pattern rule (rule 2, the band-passed relief,
  was added after seeing the data, and says so);
* ``figures/spacetime_<id>.png`` and ``figures/sq_<id>.png``: per cell, the stored stroboscopic
  h(x, t), S(q) with its significance band and the predicted wavelengths, and the
  relief and S(q) peak against time over the measuring window (``saturation_<id>.png``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.io import save_figure
from analysis.studies.dispersion1.rules import PATTERN_RULES, PREDICTIONS, predictions
from analysis.cells.quasi2d.experiment import MIN_WAVELENGTHS, ONSET_F2, ONSET_F4, experimental_lambda
from analysis.plots.quasi2d import (PRED_COLOURS, PRED_LABELS, PRED_MARKERS, fig_spacetime,
                                    fig_structure_factor, log_ticks, pyplot)

#: colours of the measured points, by N (none of them is a prediction's colour)
N_COLOURS = {5: "C0", 10: "k", 15: "C8", 20: "C9"}
PATTERN_STYLE = {"flat": ("o", "0.6"), "f/2": ("s", "C0"), "f/4": ("D", "C3"), "f": ("^", "C2"),
                 "disordered": ("x", "k"), "failed": ("X", "m")}
#: how the pattern diagram names each class
PATTERN_WORDS = {"flat": "flat", "f/2": "f/2 (inverted every T)", "f/4": "f/4", "f": "f",
                 "disordered": "disordered: no ripple, no periodic relief", "failed": "run failed"}


def _note(ax, text: str) -> None:
    """A note in the upper left corner that hides no data (small, boxed)."""
    ax.text(0.02, 0.98, text, transform=ax.transAxes, va="top", ha="left", fontsize=7.5,
            bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))


def _note_beside(ax, text: str) -> None:
    """A note to the right of the axes, under the legend (it hides no data)."""
    ax.text(1.02, 0.02, text, transform=ax.transAxes, va="bottom", ha="left", fontsize=7,
            bbox=dict(boxstyle="round", fc="white", ec="0.7"))


def _gamma_offsets(gs: list[dict]) -> dict:
    """Points of one f√(H/g) (same ω and N) at several Γ share an x: each Γ gets a small
    multiplicative offset so they stand apart, the same for measurement and predictions."""
    gammas = sorted({g["gamma"] for g in gs})
    k = len(gammas)
    return {G: 1.0 + 0.035 * (i - (k - 1) / 2) for i, G in enumerate(gammas)}


def _by_n_and_resolution(rip: list[dict]) -> dict:
    """Measured ripples grouped by (N, resolved): resolved when the S(q) peak is at mode ≥ 5."""
    out: dict = {}
    for g in sorted(rip, key=lambda g: g["N"]):
        out.setdefault((g["N"], (g.get("ripple_min_mode") or 0) >= MIN_WAVELENGTHS), []).append(g)
    return out


def fig_lambda_over_H(groups: list[dict]):
    """λ/H against f√(H/g): the experimental curve, every measured ripple with its error bar and
    its Γ, and every finite 2πd/β of the same points with its error bar."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.2, 5.0))
    xs = [g["f_sqrt_H"] for g in groups] or [0.4, 0.8]
    lo, hi = min(xs + [0.3]) / 1.3, max(xs + [0.9]) * 1.3
    x = np.geomspace(lo, hi, 100)
    y_exp = 1.0 + 1.1 * x ** -1.32
    ax.plot(x, y_exp, "k-", lw=1.5, label="experiment (Umbanhowar & Swinney 2000):\n"
                                          r"$\lambda/H = 1 + 1.1\,(f\sqrt{H/g})^{-1.32}$")
    ys = list(y_exp)
    plain = [g for g in groups if not g["changed"] and g["row"] != "robust"]
    off = _gamma_offsets(plain)
    for key, mk in PRED_MARKERS.items():
        pts = [(g["f_sqrt_H"] * off[g["gamma"]], g[f"lambda_{key}"] / g["H"], (g[f"lambda_{key}_err"] or 0) / g["H"])
               for g in plain if g[f"lambda_{key}"] and g["lambda_measured"] is not None]
        if pts:
            px, py, pe = zip(*pts)
            ax.errorbar(px, py, yerr=pe, fmt=mk, ms=6, mfc="none", color=PRED_COLOURS[key], capsize=2,
                        elinewidth=0.8, label=PRED_LABELS[key])
            ys += [a - b for a, b in zip(py, pe)] + [a + b for a, b in zip(py, pe)]
    rip = [g for g in plain if g["lambda_measured"] is not None]
    for (N, resolved), gs in _by_n_and_resolution(rip).items():
        gx = [g["f_sqrt_H"] * off[g["gamma"]] for g in gs]
        gy = [g["lambda_measured"] / g["H"] for g in gs]
        colour = N_COLOURS.get(N, "0.3")
        ax.errorbar(gx, gy, yerr=[(g["lambda_measured_err"] or 0) / g["H"] for g in gs], fmt="o", ms=7,
                    capsize=3, color=colour, mfc=colour if resolved else "white", zorder=5,
                    label=f"measured ripple, N = {N}" + ("" if resolved else
                          f": peak at mode < {MIN_WAVELENGTHS}\n(fewer than {MIN_WAVELENGTHS} wavelengths in the cell)"))
        for g, px, py in zip(gs, gx, gy):
            ax.annotate(f"Γ = {g['gamma']:g}", (px, py), fontsize=6.5, xytext=(5, -9),
                        textcoords="offset points", color="0.25")
        ys += gy
    if not rip:
        _note(ax, "no significant ripple measured in any cell yet")
    ys = [v for v in ys if v > 0 and math.isfinite(v)]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(min(ys) / 1.5, max(ys) * 1.5)
    log_ticks(ax.xaxis, lo, hi)
    log_ticks(ax.yaxis, min(ys) / 1.5, max(ys) * 1.5)
    ax.set_xlabel("f√(H/g)  (H = N d, f = ω/2π; points of one ω and N spread sideways by Γ)")
    ax.set_ylabel("λ / H")
    ax.set_title("Quasi-2D ripples follow the experimental relation, not 2πd/β\n"
                 "(measured: circles; 2πd/β at the same points: other markers; error bars 1σ)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def _no_ripple_reason(g: dict) -> str:
    """Why a point has no measured λ, in a few words (for the figure)."""
    if g.get("seeds_ok", 0) == 0:
        return "run failed"
    if g.get("pattern") == "flat":
        return "flat surface"
    peak = g.get("peak_n2")
    return ("no ripple: the maximum of S(q) is\n  mode 1, the cell itself"
            + (f"; the highest peak\n  at n ≥ 2: {peak.split(', ')[0].replace(' (', ' d (').replace(')', ' the median)')}"
               if peak else ""))


def fig_lambda_vs_N(groups: list[dict], omega: float = 1.0, gamma: float = 3.0):
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(8.0, 4.8))
    gs = sorted((g for g in groups if g["omega"] == omega and g["gamma"] == gamma
                 and not g["changed"] and g["width"] == min(
                     h["width"] for h in groups if h["N"] == g["N"] and h["omega"] == omega
                     and h["gamma"] == gamma and not h["changed"])), key=lambda g: g["N"])
    Ns = np.linspace(2, max([g["N"] for g in gs] + [20]) + 2, 100)
    ax.plot(Ns, [experimental_lambda(omega, n) for n in Ns], "k-", lw=1.5,
            label="experiment (H = N d)")
    for key, mk in PRED_MARKERS.items():
        pts = [(g["N"], g[f"lambda_{key}"], g[f"lambda_{key}_err"] or 0) for g in gs if g[f"lambda_{key}"]]
        if pts:
            px, py, pe = zip(*pts)
            ax.errorbar(px, py, yerr=pe, fmt=mk, ms=6, mfc="none", color=PRED_COLOURS[key], capsize=2,
                        elinewidth=0.8, label=PRED_LABELS[key])
    rip = [g for g in gs if g["lambda_measured"] is not None]
    if rip:
        ax.errorbar([g["N"] for g in rip], [g["lambda_measured"] for g in rip],
                    yerr=[g["lambda_measured_err"] or 0 for g in rip], fmt="o", ms=7, capsize=3,
                    color="k", label="measured ripple", zorder=5)
    else:
        _note(ax, "no significant ripple measured at these N yet")
    none = [g for g in gs if g["lambda_measured"] is None]
    if none:  # say why there is no point, at the N where it would be
        ax.plot([g["N"] for g in none], [experimental_lambda(omega, g["N"]) for g in none], "o", ms=10,
                mfc="none", mec="0.5", ls="none", label="no ripple measured at this N (why: below)")
        _note_beside(ax, "Why no point:\n" + "\n".join(f"N = {g['N']}: {_no_ripple_reason(g)}" for g in none))
    ax.set_yscale("log")
    ax.set_xlabel("N (layers)")
    ax.set_ylabel("λ  (d)")
    lo, hi = ax.get_ylim()
    log_ticks(ax.yaxis, lo, hi)
    ax.set_title(f"λ(N) at ω = {omega:g}, Γ = {gamma:g}: measured ripples against the experimental "
                 "relation and 2πd/β\n(error bars 1σ)", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def fig_pattern_diagram(groups: list[dict]):
    """Two panels, one per pattern rule (:data:`~analysis.studies.dispersion1.rules.PATTERN_RULES`): the
    pattern of every N = 10 point in the (Gamma, omega) plane with the experimental onsets."""
    plt = pyplot()
    fig, axes = plt.subplots(2, 1, figsize=(7.4, 6.8))
    cells = [g for g in groups if not g["changed"] and g["N"] == 10 and g["row"] != "robust"]
    om = [g["omega"] for g in cells] or [1.0]
    for ax, (key, label) in zip(axes, PATTERN_RULES.items()):
        _pattern_panel(ax, cells, key)
        ax.set_ylim(min(om) - 0.15, max(om) + 0.15)
        ax.set_ylabel(r"$\omega$  ($\sqrt{g/d}$)")
        ax.set_title(f"Pattern diagram, N = 10, {label}", fontsize=8.5)
        ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
        ax.set_xlim(1.5, 6.5)
        ax.set_xlabel(r"$\Gamma = a\omega^2/g$")
    fig.tight_layout()
    return fig


def _pattern_of(g: dict, key: str) -> str:
    """The class drawn for a point: its pattern by the rule, except that a point whose surface
    has a measured ripple is a ripple, whatever its time correlations ("disordered" says only that
    the relief does not repeat every T, 2T or 4T)."""
    name = g.get(key) or ("failed" if g["seeds_failed"] else "")
    if g.get("lambda_measured") is not None and name not in ("f/2", "f/4", "f"):
        return "ripple"
    return name


def _pattern_panel(ax, cells: list[dict], key: str) -> None:
    ax.axvspan(*ONSET_F2, color="C0", alpha=0.2, label=f"experiment: f/2 onset Γ = {ONSET_F2[0]:g}–{ONSET_F2[1]:g}")
    ax.axvspan(*ONSET_F4, color="C3", alpha=0.2, label=f"experiment: f/4 onset Γ = {ONSET_F4[0]:g}–{ONSET_F4[1]:g}")
    for name, (mk, c) in PATTERN_STYLE.items():
        sel = [g for g in cells if _pattern_of(g, key) == name]
        if sel:
            ax.plot([g["gamma"] for g in sel], [g["omega"] for g in sel], mk, color=c, ms=9,
                    mfc="none" if mk not in "xX" else c, mew=1.5, label=PATTERN_WORDS[name], ls="none")
    rip = [g for g in cells if _pattern_of(g, key) == "ripple"]
    if rip:
        ax.plot([g["gamma"] for g in rip], [g["omega"] for g in rip], "*", color="C1", ms=12, mec="k",
                mew=0.6, ls="none", label="ripple measured (S(q) peak; its λ below it),\nrelief not periodic in time")
    for g in cells:  # the measured wavelength next to every point that has one
        if g.get("lambda_measured") is not None:
            ax.annotate(f"{g['lambda_measured']:.3g} d", (g["gamma"], g["omega"]), fontsize=6.5, ha="center",
                        xytext=(0, -15), textcoords="offset points", color="0.25")
    if key == "pattern":
        for g in cells:
            if g.get("pattern_robust") and g["pattern_robust"] != g["pattern"]:
                ax.annotate(f"3rd bead: {g['pattern_robust']}", (g["gamma"], g["omega"]),
                            fontsize=6.5, xytext=(6, 6), textcoords="offset points", color="0.3")
    mixed = [g for g in cells if g.get(key) and _pattern_of(g, key) not in PATTERN_STYLE
             and _pattern_of(g, key) != "ripple"]
    if mixed:
        ax.plot([g["gamma"] for g in mixed], [g["omega"] for g in mixed], "P", color="C6", ms=10,
                ls="none", label="seeds disagree")
    if not cells:
        _note(ax, "no cell of N = 10 has run yet")


def _block_means(v: np.ndarray, block: int) -> tuple[np.ndarray, np.ndarray]:
    """Means of consecutive blocks of ``block`` values and their standard errors."""
    nb = v.size // block
    b = v[:nb * block].reshape(nb, block)
    err = b.std(axis=1, ddof=1) / math.sqrt(block) if block > 1 else np.zeros(nb)
    return b.mean(axis=1), err


def fig_saturation(h: np.ndarray, width: float, t0: float, title: str, block: int = 10,
                   mode: int | None = None):
    """Surface relief (robust rms per period) and the S(q) peak power |ĝ(n*)|² per period, each as
    means ± standard error over blocks of ``block`` periods (the blocks of the saturation check,
    :func:`analysis.cells.quasi2d.surface.saturation`), with the mean ± error of each half of the window: is
    the window past saturation?  (The dump starts after the transient, so it is not shown.)"""
    from analysis.cells.quasi2d import surface as surf

    plt = pyplot()
    h = np.asarray(h, dtype=float)
    h = h[np.all(np.isfinite(h), axis=1)]
    sat = surf.saturation(h, width, mode=mode, block=block)
    mode = sat.get("mode") or mode
    block = int(sat.get("block") or block)
    g = surf.relief(h)
    amp = np.array([surf.robust_amplitude(g[k]) for k in range(g.shape[0])])
    F = np.fft.rfft(g, axis=1) / g.shape[1]
    peak = np.abs(F[:, mode]) ** 2 if mode else np.abs(F[:, 1:]).max(axis=1) ** 2
    fig, axes = plt.subplots(2, 1, figsize=(6.8, 5.6))
    half = h.shape[0] // 2
    for ax, v, key, ylabel in ((axes[0], amp, "relief", "relief A (d), robust rms"),
                               (axes[1], peak, "peak", f"|ĝ(n* = {mode})|² (d²)" if mode else "max |ĝ(n)|² (d²)")):
        ax.plot(t0 + np.arange(v.size) + 0.5, v, "-", color="0.75", lw=0.8, label="each period")
        m, e = _block_means(v, block)
        tc = t0 + block * (np.arange(m.size) + 0.5)
        ax.errorbar(tc, m, yerr=e, fmt="o", ms=4, capsize=3, color="C0",
                    label=f"mean ± standard error over {block} periods")
        for lo_, hi_, which in ((0, half, "first"), (half, 2 * half, "second")):
            mu, err = sat.get(f"{key}_{which}"), sat.get(f"{key}_{which}_err")
            if mu is not None and math.isfinite(mu):
                ax.hlines(mu, t0 + lo_, t0 + hi_, color="C3", lw=1.5,
                          label="half-window mean ± error" if which == "first" else None)
                if err:
                    ax.fill_between([t0 + lo_, t0 + hi_], mu - err, mu + err, color="C3", alpha=0.2, lw=0)
        ax.axvline(t0 + half, color="0.5", ls=":", lw=1)
        ax.set_ylabel(ylabel)
        ax.set_xlabel("t (periods T after the transient)")
        ax.set_ylim(bottom=0)
    axes[0].legend(fontsize=6.5, loc="lower right", frameon=False)
    axes[0].set_title(title, fontsize=8)
    fig.tight_layout()
    return fig


def cell_words(s: dict) -> str:
    """A cell in words for a figure title: "ω = 1, Γ = 3, N = 10, W = 190 d, seed 1 (kn = 1e5)"."""
    p = s["params"]
    knobs = [KNOB_WORDS.get(k, k + " = {:g}").format(p[k]) for k in (p.get("changed") or []) if k in p]
    return (f"ω = {p['omega']:g}, Γ = {p['gamma']:g}, N = {p['N']}, W = {p['width']:g} d, seed {p['seed']}"
            + (f" ({', '.join(knobs)})" if knobs else ""))


#: how a changed knob reads in a figure title (its value fills the braces)
KNOB_WORDS = {"kn": "kn = {:g}", "dt_fraction": "dt = $t_c$/{:g}", "mu": "μ = {:g}"}


def _saturation_title(s: dict, h: np.ndarray) -> str:
    from analysis.cells.quasi2d import surface as surf

    sat = surf.saturation(h, s["params"]["width"], mode=(s.get("surface") or {}).get("mode"))
    head = f"Is the pattern saturated? {cell_words(s)}"
    if sat["verdict"] == "undetermined":
        return head + "\nundetermined"
    return (f"{head}\nsecond half / first half: relief × {sat['relief_ratio']:.2g} "
            f"({sat['relief_verdict']}), S(n*) × {sat['peak_ratio']:.2g} ({sat['peak_verdict']})")


def _sq_predictions(s: dict) -> dict:
    return {PREDICTIONS[k]: v for k, (v, _, _) in predictions(s).items() if v is not None}


def write_point_figures(s: dict, outdir: Path) -> None:
    """The space-time plot and S(q) of one cell summary (skipped for a failed cell)."""
    from analysis.studies.dispersion1.plan import load_strobe

    if s.get("status") != "ok" or not (Path(s["_dir"]) / "strobe.npz").exists():
        return
    p = s["params"]
    st = load_strobe(s["_dir"])
    surf_ = s.get("surface") or {}
    lam = s.get("lambda_measured")
    ripple = f"ripple λ = {lam:.3g} d" if lam is not None else "no ripple measured"
    title = f"Free surface, {cell_words(s)}: {ripple}; pattern (rule 1) {s.get('pattern')}"
    save_figure(outdir / f"spacetime_{s['id']}.png",
                fig_spacetime(st["h"], p["width"], title, t0=p["transient"],
                              mode=surf_.get("mode") if lam is not None else None),
                dpi=110)
    if "h_robust" in st:
        rob = (f"Free surface by the 3rd-highest bead per slice (ignores saltating beads), {cell_words(s)}: "
               f"pattern {(s.get('surface_robust') or {}).get('pattern')}")
        save_figure(outdir / f"spacetime_robust_{s['id']}.png",
                    fig_spacetime(st["h_robust"], p["width"], rob, t0=p["transient"]), dpi=110)
    save_figure(outdir / f"saturation_{s['id']}.png",
                fig_saturation(st["h"], p["width"], p["transient"], _saturation_title(s, st["h"]),
                               mode=(s.get("surface") or {}).get("mode")),
                dpi=100)
    sq = s["sq"]
    surf_ = s["surface"]
    save_figure(outdir / f"sq_{s['id']}.png",
                fig_structure_factor(sq["lambda"], sq["S"], sq["median"], surf_.get("lambda"),
                                     bool(surf_.get("significant")), _sq_predictions(s),
                                     f"Surface structure factor, {cell_words(s)}\n"
                                     f"peak {surf_.get('prominence', 0):.2g} × the median of S",
                                     sq.get("prominence_min", 3.0), mode=surf_.get("mode")),
                dpi=110)


def write_figures(summaries: list[dict], groups: list[dict], outdir: str | Path) -> None:
    outdir = Path(outdir)
    save_figure(outdir / "lambda_over_H_vs_f.png", fig_lambda_over_H(groups), dpi=120)
    save_figure(outdir / "lambda_vs_N.png", fig_lambda_vs_N(groups), dpi=120)
    save_figure(outdir / "pattern_diagram.png", fig_pattern_diagram(groups), dpi=120)
    (outdir / "figures").mkdir(parents=True, exist_ok=True)
    for s in summaries:
        write_point_figures(s, outdir / "figures")


