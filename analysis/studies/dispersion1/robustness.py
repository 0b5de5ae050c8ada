r"""The dispersion study's checks that read the stored stroboscope, and its robustness verdicts.

Nothing is run: everything comes from the committed ``summary.json`` and ``strobe.npz`` of each
cell (the T stroboscope at the analysis phase, quantized to 0.01 d; :func:`~analysis.quasi2d.
dispersion.load_strobe`).

**Per cell** (:func:`strobe_metrics`, columns of ``dispersion.csv``):

* ``pattern_band``: the second pattern rule, the correlations of the relief band-passed around the
  S(q) peak mode (:func:`analysis.cells.quasi2d.surface.classify_pattern_band`; added after seeing the first
  cells), with the cell's own flat threshold and the same correlation threshold as the first rule;
* ``peak_height`` +- ``peak_height_err``: S at the cell's peak mode n*, the mean over blocks of
  10 periods and the standard error of the block means (units d^2);
* ``peak_power`` +- ``peak_power_err``: the S(q) peak's power, the sum of S over the modes n with
  |n / n* - 1| <= 0.2 (the relief variance carried by wavelengths within 20 % of the peak), with
  the same block error.  This is the peak's size that compares across widths: S is normalised so
  that a sinusoid of amplitude A gives S = A^2/4 at any W, but a peak of finite width in q puts
  its power into twice as many modes at 2W, so S(n*) of the same surface halves when W doubles,
  while the power in a fixed band of q does not;
* ``saturation``: relief and S(q) peak height in the first vs the second half of the measuring
  window (:func:`analysis.cells.quasi2d.surface.saturation`): ``saturated`` when both agree within 2 sigma or 20 %.

**Robustness verdicts** (:func:`robustness_rows`), one per point of the config row ``robust``:
its **base** is the point of another row with the same omega, Gamma, N and seed and the study's
default knobs (kn, dt_fraction, mu), the narrowest if there are several.  Compared: lambda
measured (the rule of :mod:`analysis.studies.dispersion1.rules`), the peak mode n*, the S(q) peak power
(and, listed, its height S(n*)), both patterns.  lambda and peak power use the verdict rule of :mod:`~analysis.studies.dispersion1.rules`:
``agrees`` when |x - x_base| <= 2 sqrt(sigma^2 + sigma_base^2), otherwise ``differs: x k`` with
k = x / x_base.  **Cell size** (W vs 2W, the same knobs): ``independent of W`` when lambda agrees
and the mode is >= 5 in both cells; ``lambda stays, mode < 5`` when lambda agrees with fewer
modes; ``follows the cell`` when lambda instead agrees with (W / W_base) lambda_base; otherwise
the lambda verdict.  A point not committed yet says ``not run yet``; a failed cell says so with
its reason; a cell without a measured ripple says which one.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from analysis.cells.quasi2d import surface as surf
from analysis.studies.dispersion1.rules import AGREE_SIGMAS, verdict

BLOCK = 10  # periods per block of the peak-height error and of the saturation halves

KNOB_LABELS = {"kn": "kn", "dt_fraction": "dt_fraction", "mu": "μ"}


# --------------------------------------------------------------------------- per cell


def _empty_metrics() -> dict:
    return {"pattern_band": None, "band_mode": None, "band_corr1": None, "band_corr2": None,
            "band_corr4": None, "peak_height": None, "peak_height_err": None, "peak_power": None,
            "peak_power_err": None, "saturation": None,
            "relief_first": None, "relief_second": None, "relief_ratio": None,
            "relief_saturation": None, "peak_first": None, "peak_second": None,
            "peak_ratio": None, "peak_saturation": None}


def strobe_metrics(s: dict) -> dict:
    """The per-cell columns of the module docstring from a summary's stored stroboscope (all
    None for a failed cell or one without strobe.npz)."""
    from analysis.studies.dispersion1.plan import load_strobe

    out = _empty_metrics()
    d = s.get("_dir")
    if s.get("status") != "ok" or not d or not (Path(d) / "strobe.npz").exists():
        return out
    h = load_strobe(d)["h"]
    surf_ = s.get("surface") or {}
    width = float(s["params"]["width"])
    flat = surf_.get("flat_amplitude", surf.FLAT_AMPLITUDE)
    corr = surf_.get("corr_min", surf.CORR_MIN)
    lmin = surf_.get("lambda_min", surf.LAMBDA_MIN)
    bp = surf.classify_pattern_band(h, width, flat, corr, lmin)
    out.update(pattern_band=bp.pattern, band_mode=bp.mode, band_corr1=bp.corr1,
               band_corr2=bp.corr2, band_corr4=bp.corr4)
    mode = surf_.get("mode") or bp.mode
    if mode:
        P = _mode_power(h)  # one transform for both
        out["peak_height"], out["peak_height_err"] = _height_of(P, mode, BLOCK)
        out["peak_power"], out["peak_power_err"] = _power_of(P, mode, BLOCK, PEAK_BAND)
    sat = surf.saturation(h, width, mode=mode, block=BLOCK, lambda_min=lmin)
    out.update(saturation=sat["verdict"], saturation_t=sat.get("verdict_t", sat["verdict"]))
    for key in ("relief", "peak"):
        out.update({f"{key}_first": sat.get(f"{key}_first"), f"{key}_second": sat.get(f"{key}_second"),
                    f"{key}_ratio": sat.get(f"{key}_ratio"),
                    f"{key}_saturation": sat.get(f"{key}_verdict")})
    return out


PEAK_BAND = 0.2  # peak_power: modes with |n / n* - 1| <= PEAK_BAND


def peak_height(h: np.ndarray, mode: int, block: int = BLOCK) -> tuple[float, float | None]:
    """S(mode) over all frames and the standard error of its block means (units d^2)."""
    return _height_of(_mode_power(h), mode, block)


def peak_power(h: np.ndarray, mode: int, block: int = BLOCK,
               band: float = PEAK_BAND) -> tuple[float, float | None]:
    """Sum of S over the modes n >= 1 with |n / mode - 1| <= band, and its block error (d^2)."""
    return _power_of(_mode_power(h), mode, block, band)


def _height_of(P: np.ndarray, mode: int, block: int) -> tuple[float, float | None]:
    return _block_mean(P[:, mode], block)


def _power_of(P: np.ndarray, mode: int, block: int, band: float) -> tuple[float, float | None]:
    n = np.arange(P.shape[1])
    sel = (n >= 1) & (np.abs(n / mode - 1.0) <= band + 1e-12)
    return _block_mean(P[:, sel].sum(axis=1), block)


def _mode_power(h: np.ndarray) -> np.ndarray:
    """|rfft(g)/n|^2 per frame (S of each frame)."""
    g = surf.relief(np.atleast_2d(h))
    return np.abs(np.fft.rfft(g, axis=1) / g.shape[1]) ** 2


def _block_mean(p: np.ndarray, block: int) -> tuple[float, float | None]:
    nb = p.size // block
    if nb < 2:
        return float(p.mean()), None
    b = p[:nb * block].reshape(nb, block).mean(axis=1)
    return float(p.mean()), float(b.std(ddof=1) / math.sqrt(nb))


# --------------------------------------------------------------------------- robustness


def _key(x: dict) -> tuple:
    return (float(x["omega"]), float(x["gamma"]), int(x["N"]), int(x["seed"]))


def _changed(x) -> tuple:
    c = x.get("changed") or ()
    return tuple(c.split(",")) if isinstance(c, str) else tuple(c)


def _points(cells: list[dict], planned) -> list[dict]:
    """Point parameter dicts of the plan (or, without one, of the cells that ran)."""
    if planned is None:
        return [{**c, "changed": _changed(c)} for c in cells]
    return [p.params() if hasattr(p, "params") else dict(p) for p in planned]


def base_of(point: dict, points: list[dict]) -> dict | None:
    """The base point of a robustness point (module docstring), or None."""
    cands = [q for q in points if q.get("row") != "robust" and not _changed(q)
             and _key(q) == _key(point)]
    return min(cands, key=lambda q: q["width"]) if cands else None


def _what(p: dict, b: dict) -> str:
    ch = _changed(p)
    if not ch:
        return f"W = {p['width']:g} vs {b['width']:g} d"
    return ", ".join(f"{KNOB_LABELS.get(k, k)} = {p[k]:g} vs {b[k]:g}" for k in ch)


def _fmt(v, e=None) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.3g} ± {e:.2g}" if e else f"{v:.3g}"


def _cell_size(r: dict, b: dict, lam_v: str) -> str:
    """The W vs 2W verdict of the module docstring (both cells have a measured ripple)."""
    f = r["width"] / b["width"]
    lr, er = r["lambda_measured"], r["lambda_measured_err"] or 0.0
    lb, eb = b["lambda_measured"], b["lambda_measured_err"] or 0.0
    follows = abs(lr - f * lb) <= AGREE_SIGMAS * math.hypot(er, f * eb)
    if lam_v == "agrees":
        if (r["mode"] or 0) >= 5 and (b["mode"] or 0) >= 5:
            return "independent of W (the peak stays at the same λ, mode ≥ 5)"
        return "λ stays, mode < 5"
    if follows:
        return "follows the cell"
    return lam_v


def robustness_rows(cells: list[dict], planned=None) -> list[dict]:
    """One dict per robustness point: its base, what changed and every comparison."""
    by_id = {c["id"]: c for c in cells}
    points = _points(cells, planned)
    out = []
    for p in points:
        if p.get("row") != "robust":
            continue
        b = base_of(p, points)
        row = {"id": p["id"], "base": b["id"] if b else None,
               "what": _what(p, b) if b else ", ".join(_changed(p)) or "W",
               "kind": "cell size" if not _changed(p) else ",".join(_changed(p))}
        r, rb = by_id.get(p["id"]), by_id.get(b["id"]) if b else None
        if b is None:
            row["status"] = "no base point in the study"
        elif r is None or rb is None:
            row["status"] = "not run yet" + ("" if r is None else f" (base `{b['id']}` not run yet)")
        elif r["status"] != "ok" or rb["status"] != "ok":
            bad = r if r["status"] != "ok" else rb
            row["status"] = f"failed: `{bad['id']}`: {bad['reason']}"
        else:
            row["status"] = "ok"
            row.update(compare_to_base(r, rb, cell_size=not _changed(p)))
        out.append(row)
    return out


def compare_to_base(r: dict, b: dict, cell_size: bool) -> dict:
    out = {"lambda": r["lambda_measured"], "lambda_err": r["lambda_measured_err"],
           "lambda_base": b["lambda_measured"], "lambda_base_err": b["lambda_measured_err"],
           "mode": r["mode"], "mode_base": b["mode"], "peak": r.get("peak_power"),
           "peak_err": r.get("peak_power_err"), "peak_base": b.get("peak_power"),
           "peak_base_err": b.get("peak_power_err"), "height": r.get("peak_height"),
           "height_base": b.get("peak_height"),
           "patterns": f"{r['pattern']} / {r.get('pattern_band') or '–'}",
           "patterns_base": f"{b['pattern']} / {b.get('pattern_band') or '–'}"}
    if r["lambda_measured"] is None or b["lambda_measured"] is None:
        which = [n for n, c in (("this cell", r), ("the base", b)) if c["lambda_measured"] is None]
        out["lambda_verdict"] = "no ripple in " + " and ".join(which)
    else:
        out["lambda_verdict"] = verdict(b["lambda_measured"], b["lambda_measured_err"],
                                        r["lambda_measured"], r["lambda_measured_err"])
    out["peak_verdict"] = (verdict(out["peak_base"], out["peak_base_err"], out["peak"],
                                   out["peak_err"]) if out["peak"] is not None
                           and out["peak_base"] is not None else "–")
    if cell_size:
        out["cell_size_verdict"] = (_cell_size(r, b, out["lambda_verdict"])
                                    if r["lambda_measured"] is not None
                                    and b["lambda_measured"] is not None
                                    else "not tested: " + out["lambda_verdict"])
    return out


def robustness_lines(rows: list[dict]) -> list[str]:
    """Lines of text for verdicts.md and the README block."""
    lines = []
    for x in rows:
        head = f"Robustness `{x['id']}` ({x['what']}; base `{x['base']}`)"
        if x["status"] != "ok":
            lines.append(f"{head}: {x['status']}.")
            continue
        lam = (f"λ {_fmt(x['lambda'], x['lambda_err'])} vs {_fmt(x['lambda_base'], x['lambda_base_err'])}"
               f" d: {x['lambda_verdict']}")
        parts = [lam, f"peak mode {x['mode']} vs {x['mode_base']}",
                 f"S(q) peak power {_fmt(x['peak'], x['peak_err'])} vs "
                 f"{_fmt(x['peak_base'], x['peak_base_err'])} d²: {x['peak_verdict']} "
                 f"(height S(n*) {_fmt(x['height'])} vs {_fmt(x['height_base'])} d²)",
                 f"pattern (rule 1 / rule 2) {x['patterns']} vs {x['patterns_base']}"]
        if "cell_size_verdict" in x:
            parts.append(f"cell size: {x['cell_size_verdict']}")
        lines.append(f"{head}: " + "; ".join(parts) + ".")
    return lines


def saturation_line(cells: list[dict]) -> str:
    """One line: how many cells have a saturated window, and which do not."""
    ok = [c for c in cells if c.get("saturation")]
    if not ok:
        return "Saturation (first vs second half of the window): no stored stroboscope yet."
    bad = [c for c in ok if c["saturation"] != "saturated"]
    text = (f"Saturation (relief and S(q) peak height, first vs second half of the measuring "
            f"window, agree within 2σ or 20 %): {len(ok) - len(bad)} of {len(ok)} cells saturated")
    if bad:
        text += "; not: " + ", ".join(
            f"`{c['id']}` (relief × {c['relief_ratio']:.2g} {c['relief_saturation']}, "
            f"peak × {c['peak_ratio']:.2g} {c['peak_saturation']})" for c in bad)
    flips = [c for c in ok if c.get("saturation_t", c["saturation"]) != c["saturation"]]
    text += (". Post hoc, with the two-sample test at its Student-t quantile (issue 31; the 2σ above is "
             "the pre-registered plain 2): " + (", ".join(f"`{c['id']}` {c['saturation_t']}" for c in flips)
                                                if flips else "no cell changes"))
    return text + "."
