r"""Figures of the dispersion study, from the per-point summaries and the pooled rows of
:mod:`analysis.quasi2d.collect` (nothing is run here).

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

from ..io import save_figure
from .collect import PATTERN_RULES, PREDICTIONS, predictions
from .experiment import ONSET_F2, ONSET_F4, experimental_lambda
from .figures import _plt, fig_spacetime, fig_structure_factor, log_ticks

PRED_MARKERS = {"ref_cluster": "s", "ref_tc": "D", "lammps_1d": "v", "layers": "^", "paper": "x"}
PATTERN_STYLE = {"flat": ("o", "0.6"), "f/2": ("s", "C0"), "f/4": ("D", "C3"), "f": ("^", "C2"),
                 "disordered": ("x", "k"), "failed": ("X", "m")}


def _note(ax, text: str) -> None:
    """A note in the upper left corner that hides no data (small, boxed)."""
    ax.text(0.02, 0.98, text, transform=ax.transAxes, va="top", ha="left", fontsize=7.5,
            bbox=dict(boxstyle="round", fc="white", ec="0.7", alpha=0.9))


def fig_lambda_over_H(groups: list[dict]):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.4, 4.8))
    xs = [g["f_sqrt_H"] for g in groups] or [0.4, 0.8]
    lo, hi = min(xs + [0.3]) / 1.3, max(xs + [0.9]) * 1.3
    x = np.geomspace(lo, hi, 100)
    y_exp = 1.0 + 1.1 * x ** -1.32
    ax.plot(x, y_exp, "k-", lw=1.5, label=r"experiment: $\lambda/H = 1 + 1.1\,(f\sqrt{H/g})^{-1.32}$")
    ys = list(y_exp)
    plain = [g for g in groups if not g["changed"] and g["row"] != "robust"]
    for key, mk in PRED_MARKERS.items():
        pts = [(g["f_sqrt_H"], g[f"lambda_{key}"] / g["H"]) for g in plain if g[f"lambda_{key}"]]
        if pts:
            px, py = zip(*pts)
            ax.plot(px, py, mk, ms=6, mfc="none", alpha=0.8, label=f"predicted: {PREDICTIONS[key]}")
            ys += py
    rip = [g for g in plain if g["lambda_measured"] is not None]
    for N in sorted({g["N"] for g in rip}):
        gs = [g for g in rip if g["N"] == N]
        ax.errorbar([g["f_sqrt_H"] for g in gs], [g["lambda_measured"] / g["H"] for g in gs],
                    yerr=[(g["lambda_measured_err"] or 0) / g["H"] for g in gs], fmt="o", ms=7,
                    capsize=3, label=f"measured, N = {N}")
        ys += [g["lambda_measured"] / g["H"] for g in gs]
    if not rip:
        _note(ax, "no significant ripple measured in any cell yet")
    ys = [v for v in ys if v > 0 and math.isfinite(v)]
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlim(lo, hi)
    ax.set_ylim(min(ys) / 1.5, max(ys) * 1.5)
    log_ticks(ax.xaxis, lo, hi)
    log_ticks(ax.yaxis, min(ys) / 1.5, max(ys) * 1.5)
    ax.set_xlabel(r"$f\sqrt{H/g}$  (H = N d, f = $\omega/2\pi$)")
    ax.set_ylabel(r"$\lambda / H$")
    ax.set_title("Quasi-2D dispersion: measured and predicted wavelengths", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def fig_lambda_vs_N(groups: list[dict], omega: float = 1.0, gamma: float = 3.0):
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7.4, 4.6))
    gs = sorted((g for g in groups if g["omega"] == omega and g["gamma"] == gamma
                 and not g["changed"] and g["width"] == min(
                     h["width"] for h in groups if h["N"] == g["N"] and h["omega"] == omega
                     and h["gamma"] == gamma and not h["changed"])), key=lambda g: g["N"])
    Ns = np.linspace(2, max([g["N"] for g in gs] + [20]) + 2, 100)
    ax.plot(Ns, [experimental_lambda(omega, n) for n in Ns], "k-", lw=1.5,
            label="experiment (H = N d)")
    for key, mk in PRED_MARKERS.items():
        pts = [(g["N"], g[f"lambda_{key}"]) for g in gs if g[f"lambda_{key}"]]
        if pts:
            ax.plot(*zip(*pts), mk, ms=6, mfc="none", label=f"predicted: {PREDICTIONS[key]}")
    rip = [g for g in gs if g["lambda_measured"] is not None]
    if rip:
        ax.errorbar([g["N"] for g in rip], [g["lambda_measured"] for g in rip],
                    yerr=[g["lambda_measured_err"] or 0 for g in rip], fmt="o", ms=7, capsize=3,
                    color="C0", label="measured")
    else:
        _note(ax, "no significant ripple measured at these N yet")
    ax.set_yscale("log")
    ax.set_xlabel("N (layers)")
    ax.set_ylabel(r"$\lambda$  (d)")
    lo, hi = ax.get_ylim()
    log_ticks(ax.yaxis, lo, hi)
    ax.set_title(rf"$\lambda(N)$ at $\omega$ = {omega:g}, $\Gamma$ = {gamma:g}", fontsize=9)
    ax.legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    fig.tight_layout()
    return fig


def fig_pattern_diagram(groups: list[dict]):
    """Two panels, one per pattern rule (:data:`~analysis.quasi2d.collect.PATTERN_RULES`): the
    pattern of every N = 10 point in the (Gamma, omega) plane with the experimental onsets."""
    plt = _plt()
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


def _pattern_panel(ax, cells: list[dict], key: str) -> None:
    ax.axvspan(*ONSET_F2, color="C0", alpha=0.2, label=f"experiment: f/2 onset {ONSET_F2[0]:g}-{ONSET_F2[1]:g}")
    ax.axvspan(*ONSET_F4, color="C3", alpha=0.2, label=f"experiment: f/4 onset {ONSET_F4[0]:g}-{ONSET_F4[1]:g}")
    for name, (mk, c) in PATTERN_STYLE.items():
        sel = [g for g in cells if (g.get(key) or ("failed" if g["seeds_failed"] else "")) == name]
        if sel:
            ax.plot([g["gamma"] for g in sel], [g["omega"] for g in sel], mk, color=c, ms=9,
                    mfc="none" if mk not in "xX" else c, mew=1.5, label=name)
    if key == "pattern":
        for g in cells:
            if g.get("pattern_robust") and g["pattern_robust"] != g["pattern"]:
                ax.annotate(f"3rd bead: {g['pattern_robust']}", (g["gamma"], g["omega"]),
                            fontsize=6.5, xytext=(6, 6), textcoords="offset points", color="0.3")
    mixed = [g for g in cells if g.get(key) and g[key] not in PATTERN_STYLE]
    if mixed:
        ax.plot([g["gamma"] for g in mixed], [g["omega"] for g in mixed], "*", color="C1", ms=10,
                label="seeds disagree")
    if not cells:
        _note(ax, "no cell of N = 10 has run yet")


def fig_saturation(h: np.ndarray, width: float, t0: float, title: str, block: int = 5,
                   mode: int | None = None):
    """Surface relief (robust rms per period) and the S(q) peak height (S at the peak mode
    ``mode`` of the whole window, or the max over lambda >= 3 d without one, per block of ``block``
    periods) against time over the measuring window: is the window past saturation?  (The dump
    starts after the transient, so the transient itself is not shown.)"""
    from .. import surface as surf

    plt = _plt()
    h = np.asarray(h, dtype=float)
    amp = [surf.robust_amplitude(surf.relief(h[k:k + 1])) for k in range(h.shape[0])]
    n_hi = max(1, min(int(width // surf.LAMBDA_MIN), h.shape[1] // 2))
    nb = max(1, h.shape[0] // block)
    spectra = [surf.structure_factor(h[b * block:(b + 1) * block], width)[1] for b in range(nb)]
    peaks = [float(S[mode] if mode else S[1:n_hi + 1].max()) for S in spectra]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(6.4, 5.0))
    a1.plot(t0 + np.arange(len(amp)), amp, ".-", ms=3)
    a1.set_ylabel("relief A (d)")
    a1.set_xlabel("t (periods T)")
    a2.plot(t0 + block * (np.arange(nb) + 0.5), peaks, "o-", ms=4)
    a2.set_yscale("log")
    lo, hi = min(peaks), max(peaks)
    if hi > lo * 1.01:
        log_ticks(a2.yaxis, lo, hi, max_ticks=4)
    a2.set_ylabel(rf"S(n* = {mode}) (d$^2$)" if mode else r"max S(q) (d$^2$)")
    a2.set_xlabel("t (periods T)")
    for ax in (a1, a2):  # the halves compared by the saturation check (analysis.surface.saturation)
        ax.axvline(t0 + h.shape[0] // 2, color="0.5", ls=":", lw=1)
    a1.set_title(title, fontsize=8)
    fig.tight_layout()
    return fig


def _saturation_title(s: dict, h: np.ndarray) -> str:
    from .. import surface as surf

    sat = surf.saturation(h, s["params"]["width"], mode=(s.get("surface") or {}).get("mode"))
    if sat["verdict"] == "undetermined":
        return f"saturation {s['id']}: undetermined"
    return (f"saturation {s['id']}: second / first half: relief x {sat['relief_ratio']:.2g} "
            f"({sat['relief_verdict']}), S(n*) x {sat['peak_ratio']:.2g} ({sat['peak_verdict']})")


def _sq_predictions(s: dict) -> dict:
    return {PREDICTIONS[k]: v for k, (v, _, _) in predictions(s).items() if v is not None}


def write_point_figures(s: dict, outdir: Path) -> None:
    """The space-time plot and S(q) of one cell summary (skipped for a failed cell)."""
    from .dispersion import load_strobe

    if s.get("status") != "ok" or not (Path(s["_dir"]) / "strobe.npz").exists():
        return
    p = s["params"]
    st = load_strobe(s["_dir"])
    title = (f"{s['id']}: $\\omega$ = {p['omega']:g}, $\\Gamma$ = {p['gamma']:g}, N = {p['N']}, "
             f"W = {p['width']:g} d, {s.get('pattern')}")
    save_figure(outdir / f"spacetime_{s['id']}.png",
                fig_spacetime(st["h"], p["width"], title + " (topmost bead)", t0=p["transient"]),
                dpi=110)
    if "h_robust" in st:
        rob = (f"{s['id']}: 3rd-highest bead per slice (ignores saltating beads), "
               f"{(s.get('surface_robust') or {}).get('pattern')}")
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
                                     f"S(q) {s['id']}, prominence {surf_.get('prominence', 0):.2g}",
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


