"""Pictures of one 3D layer cell: its top surface at one plate phase in two successive periods,
and the f/2 field's power |A₂(k)|² in the k-plane with the detector's shell and the six strongest
wave vectors on it marked.

They read the cell's stored files only (``surface.npz`` and ``summary.json``, written by
:mod:`analysis.cells.layer3d.runner`), so they can be redrawn without a rerun.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from ..io import save_figure
from .style import mpl

#: periods of the f/2 field shown in the k-plane (the last ones of the run)
FIELD_PERIODS = 8


def a2_field(strobe: np.ndarray, periods: int = FIELD_PERIODS) -> np.ndarray:
    """A₂(x, y): the f/2 amplitude over the last ``periods`` strobes, mean of (−1)^k h_k − mean."""
    s = np.asarray(strobe, dtype=float)[-(periods - periods % 2):]
    s = s - s.mean(axis=(1, 2), keepdims=True)
    sign = (-1.0) ** np.arange(s.shape[0])
    return np.tensordot(sign, s, axes=1) / s.shape[0]


def k_plane(field: np.ndarray, Lx: float, Ly: float):
    """|FFT|² of a field and the wave-vector axes (2π/L steps), zero mode centred."""
    ny, nx = field.shape
    P = np.abs(np.fft.fftshift(np.fft.fft2(field))) ** 2
    kx = np.fft.fftshift(np.fft.fftfreq(nx, d=Lx / nx)) * 2 * math.pi
    ky = np.fft.fftshift(np.fft.fftfreq(ny, d=Ly / ny)) * 2 * math.pi
    return P, kx, ky


def cell_pictures(workdir) -> tuple[Path, Path]:
    """surface.png and spectrum.png of the cell in ``workdir``; returns their paths."""
    from ..cells.layer3d.runner import SURFACE_FILE, load_surface

    wd = Path(workdir)
    rec = json.loads((wd / "summary.json").read_text())
    d = load_surface(wd / SURFACE_FILE)
    spp = int(d["samples_per_period"])
    Lx, Ly = float(d["Lx"]), float(d["Ly"])
    pat = rec.get("detector") or {}
    ph = int(pat.get("phase") or 0)
    strobe = d["h"][ph::spp]
    plt = mpl()
    fig, axes = plt.subplots(1, 2, figsize=(9.5, 4.4), constrained_layout=True)
    last2 = strobe[-2:] if strobe.shape[0] >= 2 else strobe[-1:].repeat(2, axis=0)
    lo, hi = np.nanpercentile(last2, [2, 98])
    for ax, h, k in zip(axes, last2, (strobe.shape[0] - 2, strobe.shape[0] - 1)):
        im = ax.imshow(h, origin="lower", extent=(0, Lx, 0, Ly), cmap="viridis", vmin=lo, vmax=hi)
        ax.set_title(f"period {k + 1} of {strobe.shape[0]}, plate phase index {ph}")
        ax.set_xlabel("x / d")
        ax.set_ylabel("y / d")
    fig.colorbar(im, ax=axes, shrink=0.85, label="surface height h / d")
    verdict = pat.get("pattern") or "no pattern"
    period = pat.get("period") or "no period"
    fig.suptitle(f"{rec.get('label', wd.name)}: {verdict}, {period}")
    p1 = wd / "surface.png"
    save_figure(p1, fig)

    fig, ax = plt.subplots(figsize=(5.6, 5.0), constrained_layout=True)
    P, kx, ky = k_plane(a2_field(strobe), Lx, Ly)
    P[P.shape[0] // 2, P.shape[1] // 2] = np.nan
    im = ax.imshow(np.log10(P + 1e-12 * np.nanmax(P)), origin="lower", cmap="magma",
                   extent=(kx[0], kx[-1], ky[0], ky[-1]))
    lam = pat.get("lambda")
    if lam:
        k0 = 2 * math.pi / lam
        t = np.linspace(0, 2 * math.pi, 200)
        ax.plot(k0 * np.cos(t), k0 * np.sin(t), color="white", lw=1.0, ls="--",
                label=f"|k| = 2π/λ, λ = {lam:.1f} d")
        KX, KY = np.meshgrid(kx, ky)
        ring = np.abs(np.hypot(KX, KY) - k0) <= 0.5 * 2 * math.pi / max(Lx, Ly)
        order = np.argsort(np.where(ring, np.nan_to_num(P, nan=0.0), 0.0), axis=None)[::-1][:6]
        for i in order:
            iy, ix = np.unravel_index(i, P.shape)
            ax.plot([0, KX[iy, ix]], [0, KY[iy, ix]], color="cyan", lw=0.8)
        ax.legend(loc="upper right", fontsize=8)
    ax.set_xlabel("k_x  (1/d)")
    ax.set_ylabel("k_y  (1/d)")
    ax.set_title(f"f/2 field power log₁₀|A₂(k)|², last {FIELD_PERIODS} periods")
    fig.colorbar(im, ax=ax, shrink=0.8, label="log₁₀ power")
    p2 = wd / "spectrum.png"
    save_figure(p2, fig)
    return p1, p2
