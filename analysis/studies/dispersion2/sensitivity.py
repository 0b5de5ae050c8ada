r"""The second dispersion study under the second detector version, **post hoc (after the
re-detection of issue 31)**: a sensitivity table over the detector's settings and the verdicts
that need a decided row re-issued without the rows that flip.  Nothing runs: the inputs are the
committed heights.npz of the study's cells.

**The table** (:func:`cell_sensitivity`): for every cell of the second study (the ramp excepted:
it is no point), the verdict of :mod:`analysis.patterns.modes1d_v2` on the half-density surface
of every stored phase (the study's own surface and phase rule) under each of the
``len(WINDOWS) x len(ALPHAS) x len(FIT_MODES)`` = 16 settings: window ``WINDOWS`` = 8, 12, 16,
20 periods (8 is the study's; 20 leaves 5 windows of a 100-period run), family-wise alpha
``ALPHAS`` = 0.01, 0.05 and the continuum fit's lowest mode ``FIT_MODES`` = 1, 2.  The cell's
v2 verdict is the one at :data:`DEFAULT` (8 periods, 0.01, mode 1).

**Marginal** (:func:`marginal`): a cell whose decided state changes within these settings: its
state is the verdict (f/2, f/4, f, incoherent, none) and, for a ripple, whether its λ is
determined (σ < ``rules.PHASE_REL_ERR`` λ, the study's rule for a row); or two determined λ of
the same ripple differ beyond 2σ by :func:`analysis.inference.agree` (Gaussian errors: the peak
fit's Fisher error).  The reasons are listed.

**Re-issued verdicts** (:func:`reissue`): the study's rules (:mod:`analysis.studies.dispersion2.rules`,
unchanged) on the cells with the second study's cells read by v2 at the default setting
(λ error by V1 over its phases), twice: with every cell, and with the marginal cells kept out
(not analysable).  The first study's cells enter as before (their pre-registered
reclassification, top-bead surface, one phase): v2 reads the second study's cells only.

    python -m analysis.studies.dispersion2.sensitivity   # ≈ 20 min on one core

writes ``sensitivity.json`` (the raw table), ``sensitivity.csv``, ``sensitivity.md`` (with the
re-issued verdicts) into ``studies/quasi2d_dispersion2/report/``; ``--tables-only`` re-renders
the last two from the first.
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import warnings
from pathlib import Path

from analysis import inference
from analysis.io import write_csv_atomic, write_json_atomic, write_text_atomic
from analysis.patterns import modes1d_v2 as dv2
from analysis.studies.dispersion2 import plan, rules

WINDOWS = (8, 12, 16, 20)
ALPHAS = (0.01, 0.05)
FIT_MODES = (1, 2)
DEFAULT = (8, 0.01, 1)
#: λ of two settings disagree beyond this many σ (analysis.inference.agree)
AGREE_SIGMAS = 2.0
OUT = "studies/quasi2d_dispersion2/report"
POINTS = "studies/quasi2d_dispersion2/points"


def settings() -> list[tuple[int, float, int]]:
    return list(itertools.product(WINDOWS, ALPHAS, FIT_MODES))


def load_strobes(point_dir: str | Path) -> tuple[dict, float]:
    """(phase -> half-density strobe, width) of a stored cell (the study's surface)."""
    H = plan.load_heights(Path(point_dir) / "heights.npz")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        return plan.half_density_strobes(H), H["width"]


def _entry(res: dict) -> dict:
    sig, s_phi, nph = rules.cell_error(res)
    return {"verdict": res["verdict"], "mode": res["mode"], "lambda": res["lambda"],
            "fisher": res["lambda_err"], "err": sig, "s_phi": s_phi, "phases_used": nph,
            "phase": res.get("phase"),
            "phases": {str(k): v["verdict"] for k, v in res["phases"].items()}}


def cell_sensitivity(strobes: dict, width: float) -> dict:
    """{"window/alpha/fit": entry} over every setting (entry: verdict, mode, λ, V1 error)."""
    out = {}
    for w, a, f in settings():
        res = dv2.detect_phases(strobes, width, dv2.params(window=w, alpha=a, fit_mode_min=f))
        out[key(w, a, f)] = _entry(res)
    return out


def key(w: int, a: float, f: int) -> str:
    return f"{w}/{a:g}/{f}"


def state(e: dict) -> str:
    """The decided state of one setting: the verdict, a ripple's λ determined or not."""
    v = e["verdict"]
    if v in ("f/2", "f/4"):
        ok = e["lambda"] is not None and e["err"] is not None and e["err"] < rules.PHASE_REL_ERR * e["lambda"]
        return v if ok else f"{v} (λ undetermined)"
    return v


def marginal(table: dict) -> list[str]:
    """The reasons a cell is marginal (empty: decided under every setting)."""
    states = sorted({state(e) for e in table.values()})
    why = []
    if len(states) > 1:
        why.append("verdict " + " / ".join(states))
    det = [(k, e) for k, e in table.items() if state(e) in ("f/2", "f/4")]
    worst = None
    for (k1, e1), (k2, e2) in itertools.combinations(det, 2):
        if e1["verdict"] != e2["verdict"]:
            continue
        ag = inference.agreement(e1["lambda"], e1["err"], math.inf, e2["lambda"], e2["err"],
                                 math.inf, AGREE_SIGMAS)
        if not ag.agrees and (worst is None or ag.sigmas > worst[0]):
            worst = (ag.sigmas, k1, e1["lambda"], k2, e2["lambda"])
    if worst:
        why.append(f"λ {worst[2]:.1f} ({worst[1]}) vs {worst[4]:.1f} ({worst[3]}): "
                   f"{worst[0]:.1f}σ")
    return why


def compute(points: str | Path = POINTS, loader=load_strobes) -> dict:
    """{cell id: {"table": ..., "marginal": reasons}} over the study's cells (ramp excepted)."""
    out = {}
    for d in sorted(Path(points).iterdir()):
        if not (d / "heights.npz").exists() or "ramp" in d.name:
            continue
        strobes, width = loader(d)
        t = cell_sensitivity(strobes, width)
        out[d.name] = {"table": t, "marginal": marginal(t)}
    return out


# --------------------------------------------------------------------------- re-issued verdicts


MARGINAL_REASON = "marginal under the second detector version's sensitivity table (post hoc)"


def v2_cells(cells: list[dict], sens: dict, drop_marginal: bool) -> list[dict]:
    """The study's cells with the second study's read by v2 at DEFAULT (copies); with
    ``drop_marginal`` the marginal ones are not analysable."""
    out = []
    for c in cells:
        c = dict(c)
        s = sens.get(c["id"]) if c.get("study") == 2 else None
        if s is not None and c.get("status") == "ok":
            e = s["table"][key(*DEFAULT)]
            c.update(verdict=e["verdict"], mode=e["mode"], lambda_=e["lambda"], fisher=e["fisher"],
                     err=e["err"], s_phi=e["s_phi"], phases_used=e["phases_used"],
                     phase=e["phase"], growth=None)
            if drop_marginal and s["marginal"]:
                c.update(status="not analysable", reason=MARGINAL_REASON + ": "
                         + "; ".join(s["marginal"]))
        out.append(c)
    return out


REISSUED = ("- **Rows (V2)", "- **V4", "- **V5", "- **V6", "- **V7", "- **V8", "- **V9")


def reissue(cells: list[dict], sens: dict) -> dict:
    """{"all": lines, "decided": lines}: the verdicts V2, V4-V9 in the report's words, from v2
    with every cell and with the marginal cells kept out."""
    from analysis.studies.dispersion2 import report

    out = {}
    for name, drop in (("all", False), ("decided", True)):
        cs = v2_cells(cells, sens, drop)
        lines = report.verdict_lines(cs, rules.pool(cs))
        out[name] = [x for x in lines if x.startswith(REISSUED)]
        out[name + "_exponent"] = rules.exponent(rules.pool(cs))
    return out


# --------------------------------------------------------------------------- tables


def _lam(e: dict) -> str:
    if e["lambda"] is None:
        return ""
    err = f" ± {e['err']:.2g}" if e["err"] is not None and e["err"] < 1e4 else " ± (fit failed)"
    return f"{e['lambda']:.1f}{err}"


def _short(e: dict) -> str:
    m = f" mode {e['mode']}" if e["mode"] else ""
    lam = _lam(e)
    return f"{e['verdict']}{m}" + (f", λ = {lam}" if lam else "")


def long_rows(sens: dict) -> list[dict]:
    """One row per (cell, setting): the CSV."""
    rows = []
    for cid, s in sens.items():
        for k, e in s["table"].items():
            w, a, f = k.split("/")
            rows.append({"id": cid, "window": int(w), "alpha": float(a), "fit_mode_min": int(f),
                         "verdict": e["verdict"], "state": state(e), "mode": e["mode"],
                         "lambda": e["lambda"], "lambda_err": e["err"], "fisher": e["fisher"],
                         "phase": e["phase"], "marginal": bool(s["marginal"]),
                         "default": (int(w), float(a), int(f)) == DEFAULT})
    return rows


def table_md(sens: dict, pre: dict) -> str:
    """One line per cell: pre-registered verdict, v2 at DEFAULT, the states over the settings,
    λ over the determined settings, marginal and why."""
    head = ("| cell | pre-registered | v2 (8 periods, α 0.01, fit from 1) | states over the "
            f"{len(settings())} settings | λ range (determined) | marginal |\n|---|---|---|---|---|---|")
    lines = [head]
    for cid, s in sens.items():
        t = s["table"]
        counts = {}
        for e in t.values():
            counts[state(e)] = counts.get(state(e), 0) + 1
        cnt = ", ".join(f"{k} ×{n}" for k, n in sorted(counts.items(), key=lambda kv: -kv[1]))
        lams = [e["lambda"] for e in t.values() if state(e) in ("f/2", "f/4")]
        rng = f"{min(lams):.1f}–{max(lams):.1f}" if lams else "—"
        mg = ("**marginal**: " + "; ".join(s["marginal"])) if s["marginal"] else "decided"
        lines.append(f"| `{cid}` | {pre.get(cid, '—')} | {_short(t[key(*DEFAULT)])} | {cnt} | "
                     f"{rng} | {mg} |")
    return "\n".join(lines)


def pre_registered(cells: list[dict]) -> dict:
    """{id: the pre-registered verdict in words} of the second study's cells."""
    out = {}
    for c in cells:
        if c.get("study") != 2 or c.get("row") == "hysteresis":
            continue
        if c.get("status") != "ok":
            out[c["id"]] = c.get("status") or "—"
            continue
        e = {"verdict": c.get("verdict"), "mode": c.get("mode"), "lambda": c.get("lambda_"),
             "err": c.get("err")}
        out[c["id"]] = _short(e)
    return out


def _exp_line(ex: dict, words: str) -> str:
    r = ex["Nd"]
    if "p" not in r:
        return f"- V5 at H = N d, {words}: {r['verdict']} (ω = {', '.join(f'{o:g}' for o in ex['omegas'])})."
    return (f"- V5 at H = N d, {words}: p = {r['p']:.3g} ± {r['p_err']:.2g} ({r['verdict']}; "
            f"{r['points']} frequencies, ω = {', '.join(f'{o:g}' for o in ex['omegas'])}; "
            f"χ²/dof = {r['chi2_dof']:.2g}).")


def markdown(sens: dict, cells: list[dict]) -> str:
    """sensitivity.md: the table, the marginal cells, and the re-issued verdicts."""
    re = reissue(cells, sens)
    marg = [cid for cid, s in sens.items() if s["marginal"]]
    parts = [f"<!-- generated by `python -m analysis.studies.dispersion2.sensitivity`: {dv2.POST_HOC} -->",
             "", "### Sensitivity of the second detector version (post hoc)", "",
             f"Each cell of the second study under the second detector version "
             f"(`analysis/patterns/modes1d_v2.py`) at window ∈ {{{', '.join(map(str, WINDOWS))}}} periods, "
             f"α ∈ {{{', '.join(f'{a:g}' for a in ALPHAS)}}} and the continuum fit's lowest mode ∈ "
             f"{{{', '.join(map(str, FIT_MODES))}}}; a cell is **marginal** when its verdict, a "
             "ripple's λ being determined (σ < 0.25 λ), or its λ beyond 2σ changes within them.", "",
             table_md(sens, pre_registered(cells)), "",
             f"**{len(marg)} of {len(sens)} cells are marginal.**", "",
             "### Verdicts re-issued by the second detector version (post hoc)", "",
             "The pre-registered verdicts above stand as they were. Beside them, the same rules "
             "V2–V9 with the second study's cells read by the second detector version at its "
             "default setting; the first study's cells as before (pre-registered reclassification).",
             "", "**Every cell:**", "", *re["all"], "",
             "**Marginal cells kept out:**", "", *re["decided"], "",
             "**V5's exponent with and without the marginal cells:**", "",
             _exp_line(re["all_exponent"], "every cell"),
             _exp_line(re["decided_exponent"], "marginal cells kept out"), ""]
    return "\n".join(parts)


def write_tables(sens: dict, cells: list[dict], out: str | Path = OUT) -> None:
    import pandas as pd

    out = Path(out)
    write_csv_atomic(out / "sensitivity.csv", pd.DataFrame(long_rows(sens)),
                     comment="one row per (cell, detector setting) of the second quasi-2D study "
                             f"under analysis/patterns/modes1d_v2.py; {dv2.POST_HOC}")
    write_text_atomic(out / "sensitivity.md", markdown(sens, cells))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m analysis.studies.dispersion2.sensitivity",
                                 description="the second detector version's sensitivity table "
                                             "and re-issued verdicts (post hoc)")
    ap.add_argument("--points", default=POINTS)
    ap.add_argument("--reclassify", default="studies/quasi2d_dispersion2/reclassify/reclassify.json")
    ap.add_argument("--first", default="studies/quasi2d_dispersion/points")
    ap.add_argument("--out", default=OUT)
    ap.add_argument("--tables-only", action="store_true",
                    help="re-render sensitivity.csv/.md from the committed sensitivity.json")
    a = ap.parse_args(argv)
    if not Path(a.points).is_dir():
        ap.error(f"--points: {a.points} is not a folder")
    raw = Path(a.out) / "sensitivity.json"
    if a.tables_only:
        if not raw.is_file():
            ap.error(f"--tables-only: {raw} does not exist")
        sens = json.loads(raw.read_text())
    else:
        sens = compute(a.points)
        write_json_atomic(raw, sens)
    cells = rules.load_cells(a.points, a.reclassify, a.first)
    write_tables(sens, cells, a.out)
    print(f"{sum(bool(s['marginal']) for s in sens.values())} of {len(sens)} cells marginal; "
          f"wrote {a.out}/sensitivity.json, .csv, .md")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
