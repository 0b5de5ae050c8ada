r"""The hysteresis of the f/2 onset (issue 24): Γ ramped up, then down, in one run, read
segment by segment with the second study's detector (rules written before any hysteresis cell
ran; docs/quasi2d/hysteresis.md).

**The ramp.**  ``gamma_ramp = [lo, hi, step]``: Γ = lo, lo + step, ..., hi (the up branch), then
hi - step, ..., lo (the down branch), one *segment* of ``periods_per_step`` whole periods each
(:func:`ramp_gammas`).  The cell holds the plate amplitude a = Γ/ω² of a segment for the whole
segment and steps it at a lowest point of the plate (``lammps_inputs/plate_ramp.lmp``).

**Rules** (:func:`analyse_ramp`; fixed in advance, nothing here is tuned on a hysteresis cell):

1. *Segments* are the runs of consecutive periods with the same Γ (the Γ of every stored frame is
   in heights.npz; a period whose phases disagree straddles a switch and belongs to none).
2. *Transient*: the first ``SKIP`` = 8 periods of every segment are skipped (the layer adjusts
   to the new amplitude).  The detector (:mod:`analysis.quasi2d.detector`, its rules unchanged)
   runs on the remaining periods of the segment, in windows of ``WINDOW`` = 8 periods, at every
   stored phase (:func:`~analysis.quasi2d.detector.detect_phases`).  When fewer than 2 windows
   remain (fewer than 24 periods per step) the segment is ``not analysable`` and says so.
3. *Direction*: segments up to and including the first one at the highest Γ are ``up``; the
   later ones ``down``.  The top segment is the turning point: it belongs to both branches.
4. *Onset going up* = the lowest Γ of the up branch whose verdict is ``f/2``.
   *Onset going down* = the lowest Γ of the down branch (top segment included) whose verdict is
   still ``f/2``.  None when a branch has no f/2 segment (then the onset is above the ramp's
   top, or the wave never forms: said in ``reason``).
5. *Hysteresis*: ``hysteretic`` when onset down < onset up (width = the difference, resolution
   = the ramp's step), ``none`` when they are equal (no hysteresis at the ramp's resolution),
   ``reversed`` when onset down > onset up, ``undecided`` when either onset is missing.  A branch
   is ``clean`` when its f/2 segments are one unbroken run ending at the top (reported beside
   the onsets, not used to move them); a segment at or above the onset that is not analysable
   leaves its branch not clean.

Per segment: index, Γ, direction, the periods used, verdict, phase, mode, λ ± error, and the f/2
field's excess power at its peak (P - C, d², when A2 has a significant peak) and total power
(sum of the A2 spectrum over the searched band, d²).
"""

from __future__ import annotations

import math

import numpy as np

from analysis.cells.quasi2d.cell import RampError, ramp_gammas  # noqa: F401  (the ramp is a cell input)
from analysis.patterns import modes1d as det

#: periods skipped at the start of every segment (transient after the amplitude step)
SKIP = 8
#: detector window (periods); the detector's own default
WINDOW = det.WINDOW
#: the fewest periods per step that leave two windows after the skipped transient
MIN_PERIODS_PER_STEP = SKIP + 2 * WINDOW


def period_gammas(gamma: np.ndarray) -> np.ndarray:
    """Γ per period from Γ per stored frame: (K,) as given, or (phases, K) -> the common value,
    NaN where the phases of a period disagree (the period straddles a switch)."""
    g = np.asarray(gamma, dtype=float)
    if g.ndim == 1:
        return g
    same = np.all(g == g[:1], axis=0)
    return np.where(same, g[0], np.nan)


def segments(gamma_per_period: np.ndarray) -> list[tuple[int, int, float]]:
    """(start, stop, Γ) of the runs of consecutive periods with the same finite Γ."""
    g = np.asarray(gamma_per_period, dtype=float)
    out, k = [], 0
    while k < g.size:
        if not math.isfinite(g[k]):
            k += 1
            continue
        j = k
        while j + 1 < g.size and g[j + 1] == g[k]:
            j += 1
        out.append((k, j + 1, float(g[k])))
        k = j + 1
    return out


def _segment_record(strobes: dict, start: int, stop: int, width: float, params: det.Params,
                    skip: int) -> dict:
    first = start + skip
    used = max(0, stop - first)
    rec = {"periods": stop - start, "first_period": first, "analysed_periods": used,
           "windows": used // params.window}
    if used < 2 * params.window:
        rec.update(status="not analysable", verdict=None,
                   reason=f"{used} periods after the {skip}-period transient: fewer than 2 "
                          f"windows of {params.window} periods (periods_per_step must be >= "
                          f"{skip + 2 * params.window})")
        return rec
    r = det.detect_phases({ph: s[first:stop] for ph, s in strobes.items()}, width, params)
    f2 = r["components"]["f2"]
    rec.update(status="ok", reason=None, verdict=r["verdict"], phase=r["phase"], mode=r["mode"],
               **{"lambda": r["lambda"]}, lambda_err=r["lambda_err"],
               f2_significant=f2["significant"], f2_mode=f2.get("mode"),
               f2_excess=f2.get("excess"),
               f2_power=float(np.sum(r["spectra"]["f2"]["P"])),
               cell_scale_fraction=r["broadband"]["cell_scale_fraction"])
    return rec


def _branch(segs: list[dict]) -> dict:
    """Onset (lowest Γ with an f/2 verdict) and cleanliness (every segment at or above the onset
    is f/2) of one branch."""
    f2 = [s["gamma"] for s in segs if s.get("verdict") == "f/2"]
    onset = min(f2) if f2 else None
    ordered = sorted(segs, key=lambda s: s["gamma"])
    clean = onset is not None and all(s.get("verdict") == "f/2" for s in ordered
                                      if s["gamma"] >= onset)
    return {"onset": onset, "clean": bool(clean), "f2_gammas": sorted(f2),
            "not_analysable": [s["gamma"] for s in segs if s["status"] != "ok"]}


def analyse_ramp(strobes: dict, gamma, width: float, params: det.Params | None = None,
                 skip: int = SKIP) -> dict:
    """The per-segment detector and the onsets of a ramp (rules 1-5 of the module docstring).

    ``strobes``: phase -> surface h[k, j] once per period (d); ``gamma``: Γ of every period (K,)
    or of every stored frame (phases, K).  Returns {"segments": [...], "up": {...},
    "down": {...}, "onset_up", "onset_down", "hysteresis", "width", "reason"}."""
    params = params or det.with_params(window=WINDOW)
    g = period_gammas(gamma)
    K = {np.asarray(s).shape[0] for s in strobes.values()}
    if len(K) != 1 or K != {g.size}:
        raise RampError(f"gamma: {g.size} periods, the stroboscopes have {sorted(K)}")
    segs = segments(g)
    if not segs:
        raise RampError("gamma: no period with a finite Γ")
    top = max(s[2] for s in segs)
    j_top = next(i for i, s in enumerate(segs) if s[2] == top)
    out = []
    for i, (a, b, gam) in enumerate(segs):
        rec = {"index": i, "gamma": gam, "direction": "up" if i <= j_top else "down"}
        rec.update(_segment_record(strobes, a, b, width, params, skip))
        out.append(rec)
    up = _branch(out[:j_top + 1])
    down = _branch(out[j_top:])
    ou, od = up["onset"], down["onset"]
    steps = sorted({round(abs(x["gamma"] - y["gamma"]), 10) for x, y in zip(out, out[1:])})
    res = {"segments": out, "up": up, "down": down, "onset_up": ou, "onset_down": od,
           "resolution": steps[0] if steps else None, "skip": skip, "window": params.window,
           "top": top}
    if ou is None or od is None:
        which = [n for n, o in (("up", ou), ("down", od)) if o is None]
        res.update(hysteresis="undecided", width=None,
                   reason=f"no f/2 segment in the {' and '.join(which)} branch"
                          f"{'es' if len(which) > 1 else ''} (onset above Γ = {top:g}, or no wave)")
    elif od < ou:
        res.update(hysteresis="hysteretic", width=round(ou - od, 10), reason=None)
    elif od == ou:
        res.update(hysteresis="none", width=0.0, reason=None)
    else:
        res.update(hysteresis="reversed", width=round(ou - od, 10),
                   reason="the wave stops going down above the Γ where it started going up")
    return res


def summary_lines(res: dict) -> list[str]:
    """Plain lines for a log or a page: the onsets and one line per segment."""
    def f(v, fmt="g"):
        return "–" if v is None else format(v, fmt)

    lines = [f"onset going up Γ = {f(res['onset_up'])}, going down Γ = {f(res['onset_down'])} "
             f"(resolution {f(res['resolution'])}): {res['hysteresis']}"
             + (f", width {f(res['width'])}" if res.get("width") else "")
             + (f" — {res['reason']}" if res.get("reason") else "")]
    for s in res["segments"]:
        lines.append(f"  {s['index']:2d} Γ = {s['gamma']:g} {s['direction']:4s} "
                     f"{s.get('verdict') or s['status']}"
                     + (f" f/2 excess {f(s.get('f2_excess'), '.3g')} power "
                        f"{f(s.get('f2_power'), '.3g')} d²" if s["status"] == "ok" else
                        f" ({s['reason']})"))
    return lines
