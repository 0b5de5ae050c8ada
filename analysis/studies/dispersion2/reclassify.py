r"""The first dispersion study's committed cells, reclassified by the second study's detector.

Nothing runs: each committed ``<point>/summary.json`` and its ``strobe.npz`` (the topmost-bead
surface and the 3rd-highest-bead surface, once per period, each at its own stored phase) go
through :func:`analysis.quasi2d.detector.analyse_point` for both surfaces.  The half-density
surface needs the heights of several beads per slice, which the first study did not store: on
those cells it cannot be computed (said in every row).

Per cell: the first study's verdicts (the S(q) maximum and its ripple rule, rule 1, rule 2) beside
the detector's on each stored surface (verdict, mode, lambda +- error, resolution, the S(q) peak
against the continuum, the cell-scale fraction), and whether the verdict changes.  A cell whose
strobe is missing or damaged is ``not analysable`` with its reason; a failed cell says so.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from analysis import fmt as F
from analysis.io import save_figure, write_json_atomic, write_text_atomic
from analysis.patterns import modes1d as det
from analysis.studyfiles import read_summary

SURFACES = ("top", "rank3")


def _old(s: dict) -> dict:
    surf = s.get("surface") or {}
    return {"old_ripple": bool(s.get("ripple")), "old_lambda": s.get("lambda_measured"),
            "old_lambda_err": s.get("lambda_measured_err"), "old_mode": surf.get("mode"),
            "old_pattern": s.get("pattern"), "old_pattern_robust": s.get("pattern_robust")}


def _new(res: dict, prefix: str) -> dict:
    if res.get("status") != "ok":
        return {f"{prefix}_verdict": "not analysable", f"{prefix}_reason": res.get("reason")}
    sq = res["components"]["S"]
    f2 = res["components"]["f2"]
    return {f"{prefix}_verdict": res["verdict"], f"{prefix}_mode": res["mode"],
            f"{prefix}_lambda": res["lambda"], f"{prefix}_lambda_err": res["lambda_err"],
            f"{prefix}_resolution": res["resolution"],
            f"{prefix}_S_peaks": sq["peaks"], f"{prefix}_f2_peaks": f2["peaks"],
            f"{prefix}_f2_coherent": f2.get("coherent_fraction"),
            f"{prefix}_cell_scale": res["broadband"]["cell_scale_fraction"],
            f"{prefix}_outliers": res["broadband"]["outlier_fraction"],
            f"{prefix}_nu_eff_f2": f2["nu_eff"]}


def reclassify_cell(point_dir: str | Path) -> dict:
    """One row: the first study's verdicts and the detector's on each stored surface."""
    d = Path(point_dir)
    try:
        s = read_summary(d / "summary.json", d.name)  # bounded, checked, its id its folder's
    except (OSError, ValueError) as exc:
        return {"id": d.name, "status": "not analysable", "reason": f"summary.json: {exc}"}
    row = {"id": s.get("id", d.name), "row": s.get("row"), "status": s.get("status")}
    p = s.get("params") or {}
    row.update({k: p.get(k) for k in ("omega", "gamma", "N", "width", "seed", "lambda_exp")})
    row["changed"] = ",".join(p.get("changed") or [])
    if s.get("status") != "ok":
        row["reason"] = s.get("reason")
        return row
    row.update(_old(s))
    for surface in SURFACES:
        row.update(_new(det.analyse_point(d, float(p["width"]), surface), surface))
    row["half_density"] = "not stored (needs several bead heights per slice)"
    v = row.get("top_verdict")
    row["ripple_new"] = v in ("f/2", "f/4")
    row["change"] = _change(row)
    return row


def _change(r: dict) -> str:
    new = r.get("top_verdict") in ("f/2", "f/4")
    if r.get("top_verdict") == "not analysable":
        return "not analysable"
    if new and not r["old_ripple"]:
        return "gains a ripple"
    if r["old_ripple"] and not new:
        return "loses its ripple"
    if new and r["old_mode"] != r["top_mode"]:
        return "ripple, other mode"
    return "same"


def reclassify(root: str | Path) -> list[dict]:
    """Every committed cell under ``root`` (sorted by id); bad cells are rows, never errors."""
    return [reclassify_cell(d) for d in sorted(Path(root).iterdir()) if d.is_dir()]


def _lam(v, e) -> str:
    """λ ± its error; an error as large as λ itself (a peak fit that failed) is no measurement."""
    if v is None:
        return "–"
    if e is not None and not (math.isfinite(e) and e < abs(v)):
        return f"{v:.3g} (error undetermined)"
    return f"{v:.3g} ± {e:.2g}" if e is not None else f"{v:.3g}"


def _pct(v) -> str:
    return "–" if v is None else f"{100 * v:.1f} %"


def table_md(rows: list[dict]) -> str:
    """A Markdown table of the reclassification (one line per cell)."""
    head = ["cell", "ω", "Γ", "N", "W (d)", "λ exp. (d)", "first study: ripple, λ (mode), rule 1",
            "top bead: verdict, λ (mode), resolution", "top: S(q) peaks, A₂ peaks",
            "3rd bead: verdict, λ (mode)", "3rd: S(q) peaks", "cell-scale share (top)", "change"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        if r.get("status") != "ok":
            out.append(f"| `{r['id']}` | " + " | ".join(["–"] * (len(head) - 2))
                       + f" | {r.get('status')}: {F.failure(r.get('reason'))} |")
            continue
        old = (("ripple, " if r["old_ripple"] else "no ripple, ")
               + (f"{_lam(r['old_lambda'], r['old_lambda_err'])} ({r['old_mode']})"
                  if r["old_ripple"] else f"(max S at {r['old_mode']})") + f", {r['old_pattern']}")
        cells = [f"`{r['id']}`", f"{r['omega']:g}", f"{r['gamma']:g}", f"{r['N']}",
                 f"{r['width']:g}", f"{r['lambda_exp']:.3g}", old]
        for s in SURFACES:
            if r.get(f"{s}_verdict") == "not analysable":
                cells += [f"not analysable: {r.get(f'{s}_reason')}", "–"] if s == "top" else \
                    ["not analysable", "–"]
                continue
            lam = _lam(r[f"{s}_lambda"], r[f"{s}_lambda_err"])
            mode = r[f"{s}_mode"] if r[f"{s}_mode"] is not None else "–"
            if s == "top":
                cells.append(f"{r['top_verdict']}, {lam} ({mode}), "
                             f"{_pct(r['top_resolution'])}")
                cells.append(f"{r['top_S_peaks'][:3]}, {r['top_f2_peaks'][:3]}")
            else:
                cells.append(f"{r[s + '_verdict']}, {lam} ({mode})")
                cells.append(f"{r[s + '_S_peaks'][:3]}")
        cells += [_pct(r.get("top_cell_scale")), r["change"]]
        out.append("| " + " | ".join(str(c) for c in cells) + " |")
    return "\n".join(out) + "\n"


def summary_lines(rows: list[dict]) -> list[str]:
    ok = [r for r in rows if r.get("status") == "ok" and r.get("top_verdict") != "not analysable"]
    bad = [r for r in rows if r not in ok]
    count = {}
    for r in ok:
        count[r["change"]] = count.get(r["change"], 0) + 1
    verdicts = {}
    for r in ok:
        verdicts[r["top_verdict"]] = verdicts.get(r["top_verdict"], 0) + 1
    rip5 = [r for r in ok if r["ripple_new"] and (r["top_mode"] or 0) >= 5]
    return [f"{len(ok)} cells reclassified, {len(bad)} not ({', '.join(r['id'] for r in bad)}).",
            "Verdicts on the top-bead surface: " + ", ".join(f"{k}: {v}" for k, v in
                                                             sorted(verdicts.items())) + ".",
            "Changes against the first study: " + ", ".join(f"{k}: {v}" for k, v in
                                                            sorted(count.items())) + ".",
            f"Ripples at mode ≥ 5: {len(rip5)}."]


#: the cells of the surface figure: one that gains a ripple, one that keeps it, one undecided
FIGURE_CELLS = ("N10_w1.2_G3_W160_s1", "N10_w1_G3_W190_s1", "N15_w1_G3_W240_s1")


def surface_figure(root: str | Path, cells=FIGURE_CELLS):
    """S(q) and the A2 spectrum of each stored surface with their fitted continua, per cell:
    how the surface candidate changes S(q).  Returns the matplotlib figure."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(cells), figsize=(4.6 * len(cells), 4.0), squeeze=False)
    for ax, cid in zip(axes[0], cells):
        d = Path(root) / cid
        s = read_summary(d / "summary.json", cid)
        W = float(s["params"]["width"])
        for surface, color in (("top", "tab:blue"), ("rank3", "tab:orange")):
            r = det.analyse_point(d, W, surface)
            if r.get("status") != "ok":
                continue
            n = np.arange(1, r["n_hi"] + 1)
            for comp, ls, lab in (("S", "-", "S(q)"), ("f2", ":", "A₂")):
                sp = r["spectra"][comp]
                ax.loglog(n, sp["P"], ls, color=color, lw=1.2,
                          label=f"{lab}, {surface} ({r['verdict']})" if comp == "S" else
                          f"{lab}, {surface}")
                ax.loglog(n, sp["C"], "--", color=color, lw=0.8, alpha=0.7)
        lam = s["params"]["lambda_exp"]
        ax.axvline(W / lam, color="grey", lw=0.8)
        ax.set_title(f"{cid}\n(grey: W/λₑₓₚ; dashed: continua)", fontsize=8)
        ax.set_xlabel("mode n (λ = W/n)")
        ax.set_ylabel("power (d²)")
        ax.legend(fontsize=7)
    fig.tight_layout()
    return fig


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.quasi2d.reclassify",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("root", help="folder of committed points (studies/quasi2d_dispersion/points)")
    ap.add_argument("--out", required=True, help="folder for reclassify.json and reclassify.md")
    ap.add_argument("--figure", help="PNG of S(q) and A2 by stored surface for FIGURE_CELLS")
    a = ap.parse_args(argv)
    if not Path(a.root).is_dir():
        ap.error(f"root: no folder {a.root}")
    rows = reclassify(a.root)
    out = Path(a.out)
    write_json_atomic(out / "reclassify.json", rows)
    write_text_atomic(out / "reclassify.md", "\n".join(summary_lines(rows)) + "\n\n" + table_md(rows))
    if a.figure:
        save_figure(a.figure, surface_figure(a.root))
    print("\n".join(summary_lines(rows)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
