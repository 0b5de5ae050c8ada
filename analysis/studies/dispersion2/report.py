r"""The second quasi-2D study's dispersion section, generated from the committed cells by the
rules of :mod:`analysis.studies.dispersion2.rules` (nothing runs):

* ``verdicts.md``: the dispersion table (one line per point, seeds pooled: λ ± error, the
  experimental relation at both depths, every 2πd/β prediction, the verdicts) and the verdicts
  V4-V9 in words;
* ``dispersion.csv``: one row per cell (both studies);
* ``lambda_over_H.png``, ``lambda_vs_N.png``, ``onsets.png``: the figures.

    python -m analysis.quasi2d.verdicts2_report --out studies/quasi2d_dispersion2/report
"""

from __future__ import annotations

import argparse
import math
import textwrap
from pathlib import Path

import numpy as np

from analysis import fmt as F
from analysis.io import save_figure, write_csv_atomic, write_text_atomic
from analysis.studies.dispersion2 import rules as v2
from analysis.cells.quasi2d.experiment import drive_frequency
from analysis.plots.quasi2d import PRED_COLOURS, PRED_LABELS, PRED_MARKERS, log_ticks, pyplot

DEPTH_WORDS = {"Nd": "H = N d", "packed": "H = packed depth"}
BETA_WORDS = {"lammps_1d": "1D LAMMPS", "ref_tc": "1D reference (TC)", "layers": "the cell's layers"}


def _pm(v, e, fmt=".3g") -> str:
    if v is None:
        return "–"
    return f"{v:{fmt}} ± {e:.2g}" if e is not None else f"{v:{fmt}}"


def _yes(a) -> str:
    return "–" if a is None else ("agrees" if a else "differs")


def short_reason(r: str, n: int = 140) -> str:
    """A failure's reason in plain words (a LAMMPS halt as the guard that stopped it, no log
    pointer, no '|'), cut to ``n`` characters (the summary keeps it whole)."""
    r = F.failure(r)
    return r if len(r) <= n else r[: n - 1] + "…"


def _ratio(g, key) -> str:
    lp = g.get(key)
    if g["lambda_"] is None or lp is None:
        return "–"
    return f"{lp / g['lambda_']:.2g}×"


def points_table(points: list[dict]) -> str:
    head = ["study", "point", "N", "ω", "Γ", "W (d)", "seeds (rows)", "λ (d)", "modes",
            "λₑₓₚ, H = N d", "V3", "λₑₓₚ, packed (H)", "V3", "1D LAMMPS", "1D ref. TC",
            "layers"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for g in points:
        name = g["ids"][0].rsplit("_s", 1)[0] if "_s" in g["ids"][0] else g["ids"][0]
        knobs = f" ({g['changed']})" if g["changed"] else ""
        lam = _pm(g["lambda_"], g["err"]) + (" (one phase)" if g["lambda_"] and g["one_phase"] else "")
        cells = [str(g["study"]), f"`{name}`{knobs}", f"{g['N']}", f"{g['omega']:g}",
                 f"{g['gamma']:g}", f"{g['width']:g}", f"{g['seeds']} ({g['seeds_row']})", lam,
                 ",".join(str(m) for m in g["modes"]) or "–",
                 _pm(g["exp_Nd"], g["exp_Nd_err"]), _yes(g["agree_exp_Nd"]),
                 (_pm(g["exp_packed"], g["exp_packed_err"]) + f" ({g['H_packed']:.3g})"
                  if g["exp_packed"] else "–"), _yes(g["agree_exp_packed"])]
        cells += [_ratio(g, k) for k in ("lammps_1d", "ref_tc", "layers")]
        if not g["seeds_ok"]:
            cells[7] = "failed: " + "; ".join(short_reason(r.split(": ", 1)[1]) for r in g["reasons"])
        elif g["lambda_"] is None:
            cells[7] = "no row: " + ", ".join(sorted({str(x) for x in g["verdicts"]}))
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def _readings(fn, points, per: str, lines: list[str], extra: tuple = ()):
    """(result, tag) of the rule's reading of ``fn`` (V5 or V6) and, when they pick other
    cells, of the post hoc ones: the widest cell *with* a row, and the ``extra`` readings
    ((keyword arguments, words) pairs); else a line saying they pick the same cells."""
    first = fn(points)
    yield first, ""
    for kw, words in (({"need_row": True}, f"the widest cell *with* a row {per}"),) + extra:
        other = fn(points, **kw)
        if other["cells"] == first["cells"]:
            lines.append(f"  Another reading (post hoc: {words}) picks the same cells.")
        else:
            yield other, f" Another reading (post hoc): {words}."


def verdict_lines(cells, points) -> list[str]:
    rows = [c for c in cells if v2.is_row(c)]
    n1 = sum(c["study"] == 1 for c in rows)
    und = [c["id"] for c in cells if v2.undetermined(c)]
    lines = [f"- **Rows (V2): {len(rows)} cells with an f/2 verdict at mode ≥ {v2.MIN_MODE}** "
             f"({n1} of the first study, reclassified; {len(rows) - n1} new), in "
             f"{sum(g['lambda_'] is not None for g in points)} points with seeds pooled."
             + (f" Left out (post hoc), f/2 at mode ≥ {v2.MIN_MODE} with an undetermined λ "
                f"(σ ≥ {v2.PHASE_REL_ERR:g} λ): " + ", ".join(f"`{i}`" for i in und) + "."
                if und else "")]
    nr = sorted({round(c["n_rest"], 3) for c in cells if c.get("n_rest_from") == "measured"})
    if nr:
        lines.append(f"- **Rest packing (V3):** nᵣₑₛₜ = {min(nr):.3g}–{max(nr):.3g} beads per d² "
                     "in the new cells, so the packed depth is "
                     f"{1 / max(nr):.2f}–{1 / min(nr):.2f} N d.")
    fo = v2.follows(points)
    seen = f"{fo['seen'][0]} of these {fo['seen'][1]} points rest only on cells seen before the rules"
    for w in v2.DEPTHS:
        r = fo[w]
        lines.append(f"- **V4, {DEPTH_WORDS[w]}: {r['verdict']}.** The experimental relation "
                     f"agrees at {r['agree']} of {r['of']} points ({fo['robust']} of them "
                     f"robustness repeats or changed knobs; {seen}).")
    beta = "; ".join(f"{BETA_WORDS[k]} at {a} of {n}" for k, (a, n) in fo["beta"].items())
    lines.append(f"- **V4, 2πd/β:** {fo['beta_verdict']} ({beta}).")
    for ex, tag in _readings(v2.exponent, points, "of each ω", lines):
        mix = (" Cells of both studies (dt = 1/50 and 1/15 of the contact time, top-bead and half-density "
               "surfaces) are mixed." if len(ex["studies"]) > 1 else "")
        for w in v2.DEPTHS:
            r = ex[w]
            head = f"- **V5, the exponent, {DEPTH_WORDS[w]}: {r['verdict']}.**{tag}"
            if "p" in r:
                lines.append(f"{head} p = {r['p']:.3g} ± {r['p_err']:.2g} against 1.32 ± 0.03 "
                             f"({r['points']} frequencies, ω = {', '.join(f'{o:g}' for o in ex['omegas'])}; "
                             f"χ²/dof = {r['chi2_dof']:.2g}; {r['left_out']} left out with λ ≤ H; "
                             f"{ex['seen'][0]} of {ex['seen'][1]} points seen before the rules). "
                             f"With the error scaled by √(χ²/dof) (post hoc): ± "
                             f"{r['p_err_scaled']:.2g}, {r['verdict_scaled']}. The pure power law "
                             f"λ ∝ f^−p′ gives p′ = {r['pure_p']:.3g} ± {r['pure_p_err']:.2g}.{mix}")
            else:
                lines.append(f"{head} (ω with a cell: {', '.join(f'{o:g}' for o in ex['omegas'])}.)")
    for sa, tag in _readings(v2.saturation, points, "per N", lines,
                             (({"need_row": True, "with_2w": True},
                               "the widest cell with a row per N, the 2W cells included"),)):
        ns = ", ".join(f"N = {n}: {_pm(l, e)} (study {st})"
                       for n, l, e, st in zip(sa["N"], sa["lambda"], sa["err"], sa["studies"]))
        for w in v2.DEPTHS:
            extra = (f" r = λ({sa['N2']})/λ({sa['N1']}) = {sa['r']:.3g} ± {sa['r_err']:.2g}; "
                     f"experiment {sa.get(f'r_exp_{w}', math.nan):.3g}; {sa['seen'][0]} of these 2 "
                     "points seen before the rules." if "r" in sa else "")
            lines.append(f"- **V6, λ(N) saturation, {DEPTH_WORDS[w]}: {sa['verdict'][w]}.**{tag}{extra}")
        lines.append(f"  λ at ω = 1, Γ = 3 ({ns or 'no N with a row'}).")
    for r in v2.undulation(points):
        det = (f" λ = {_pm(r.get('lambda_W'), None)} at W = {r.get('W', 0):g} and "
               f"{_pm(r.get('lambda_2W'), None)} at 2W; largest S(q) at modes "
               f"{r.get('modes_W')} and {r.get('modes_2W')}." if "W" in r else "")
        lines.append(f"- **V7, N = {r['N']}: {r['verdict']}.**{det}")
    f4 = v2.f4_onset(points, cells)
    lo, hi = f4["range"]
    for om in (1.0, 1.2):
        r = f4[om]
        seq = ", ".join(f"Γ = {g:g}: {vv}" for g, vv in zip(r["gammas"], r["verdicts"])) or "no cell yet"
        conv = ""
        if r.get("convergence"):
            conv = f" kn = 10⁵ against 3 × 10⁵ at Γ = 6: {r['convergence'][0]} / {r['convergence'][1]}."
        reasons = (" Failed: " + "; ".join(short_reason(x) for x in r["reasons"]) + ".") if r["reasons"] else ""
        lines.append(f"- **V8, the f/4 onset at ω = {om:g}: {r['verdict']}** (range "
                     f"{lo:g}–{hi:g}; {seq}).{conv}{reasons}")
    sc = v2.scaling(points)
    if "verdict" in sc:
        lines.append(f"- **V9, scaling: {sc['verdict']}.**")
    for w in v2.DEPTHS:
        if w not in sc:
            continue
        r = sc[w]
        parts = "; ".join(f"{k}: χ²/dof = {c:.3g}" for k, (c, d) in r["lines"].items())
        txt = (f"- **V9, scaling, {DEPTH_WORDS[w]} ({sc['points']} points, {sc['seen'][0]} seen "
               f"before the rules):** straight lines: {parts}. "
               f"Smallest: {r['best_line']}{r['decides']}.")
        if not r["line_fits"]:
            pw = "; ".join(f"{k}: χ²/dof = {c:.3g}" for k, (c, d) in r["powers"].items())
            txt += (f" No straight line fits. Power laws: {pw}; best {r['best_power']}"
                    f"{r['power_decides']}" + ("." if r["power_fits"] else
                    "; no power law fits either, so the standard errors √(2/dof) understate how "
                    "uncertain the ranking is."))
        lines.append(txt)
    for c in cells:
        if c.get("row") != "hysteresis":
            continue
        if c.get("status") != "ok" or not isinstance(c.get("hysteresis"), dict) \
                or "onset_up" not in c["hysteresis"]:
            why = c.get("reason") or (c.get("hysteresis") or {}).get("reason") or "no analysis"
            lines.append(f"- **Hysteresis (`{c['id']}`): not analysable**: {short_reason(why, 300)}")
            continue
        from analysis.studies.dispersion2.hysteresis import summary_lines

        h = summary_lines(c["hysteresis"])
        segs = "; ".join(x.strip() for x in h[1:])
        lines.append(f"- **Hysteresis of the f/2 onset (`{c['id']}`, rules of "
                     f"docs/quasi2d/hysteresis.md): {h[0]}.** Experiment: about 2.6 up, 2.2 down. "
                     f"Segments: {segs}.")
    grow = [(c["id"], c["growth"]) for c in cells if c.get("growth")]
    if grow:
        lines.append("- **Stationarity (a diagnostic added after cells were seen; no verdict "
                     "rests on it):** A₂ power at the ripple's mode, last third of the run over "
                     "its first third: " + ", ".join(f"`{i}` {r:.2g}" for i, r in grow) + ".")
    failed = [c for c in cells if c.get("status") not in ("ok", None)]
    for c in failed:
        lines.append(f"- **{c['status']}: `{c['id']}`**: {short_reason(c['reason'], 400)}")
    return lines


HEADLINE = ("<!-- quasi2d2-headline: generated by `python -m analysis.quasi2d.verdicts2_report "
            "--readme README.md`; do not edit by hand -->", "<!-- end of quasi2d2-headline -->")


V4_WORDS = {"holds": "the cells follow it (V4)",
            "partly": "the rule V4 finds them following it only in part",
            "fails for experiment": "the cells do not follow it by the rule V4",
            "inconclusive: no point": "nothing is decided"}


def _span(vals, fmt=".2g") -> str:
    vals = sorted(vals)
    return f"{vals[0]:{fmt}}" if len(vals) == 1 or f"{vals[0]:{fmt}}" == f"{vals[-1]:{fmt}}" else \
        f"{vals[0]:{fmt}}–{vals[-1]:{fmt}}"


def headline(cells, points) -> str:
    """The README's lines on the second study: its rows, V4, V6 and V8, from the rules' code."""
    rows = [c for c in cells if v2.is_row(c)]
    pts = [g for g in points if g["lambda_"] is not None]
    if not pts:
        return "- The second study has no cell with a ripple yet.\n"
    res = [c["err"] / c["lambda_"] * 100 for c in rows]
    ratio = [g["lambda_"] / g["exp_Nd"] for g in pts]
    fo, sa, f4 = v2.follows(points), v2.saturation(points), v2.f4_onset(points, cells)
    n_new = sum(c["study"] == 2 for c in rows)
    beta = []
    for k in v2.BETA_KEYS:
        r = [g[k] / g["lambda_"] for g in pts if g[k]]
        if r:
            beta.append(f"{BETA_WORDS[k]} {_span(r)}×")
    after = sum(not c.get("seen_before") for c in rows)
    out = [f"- Second study: {len(rows)} cells with an f/2 ripple at mode ≥ {v2.MIN_MODE} "
           f"({len(rows) - n_new} of the first study re-read, {n_new} new), λ resolved to "
           f"{_span(res)} %, in {len(pts)} points. The detector was fixed before any new cell ran; "
           f"the verdict rules were written after {len(rows) - after} of these cells had been seen, "
           f"so only {after} of them {'was' if after == 1 else 'were'} judged blind.",
           f"- Against experiment at H = N d: λ is {_span(ratio)} × the experimental relation, "
           f"which agrees (2σ) at {fo['Nd']['agree']} of {fo['Nd']['of']} points, so "
           f"{V4_WORDS[fo['Nd']['verdict']]} (the packed depth: {fo['packed']['agree']} of "
           f"{fo['packed']['of']}).",
           f"- Against 2πd/β: {fo['beta_verdict']} (at the same points: {'; '.join(beta)} the "
           "measured λ).",
           f"- λ(N) saturation at ω = 1, Γ = 3: {sa['verdict']['Nd']}; the f/4 onset: "
           f"{f4[1.0]['verdict']} at ω = 1, {f4[1.2]['verdict']} at ω = 1.2."]
    ph = v2.pool(cells, v2.POST)
    fp, sp = v2.follows(ph), v2.saturation(ph)
    out.append(f"- These are the pre-registered rules' verdicts. With the statistics of issue 31 (post hoc: "
               f"seeds pooled by inverse variance, Student-t at each error's degrees of freedom) experiment "
               f"agrees at {fp['Nd']['agree']} of {fp['Nd']['of']} points ({fp['Nd']['verdict']}) and "
               f"λ(N) {sp['verdict']['Nd']}.")
    return "\n".join(out) + "\n"


SUMMARY = ("<!-- quasi2d2-summary: generated by `python -m analysis.quasi2d.verdicts2_report "
           "--readme README.md`; do not edit by hand -->", "<!-- end of quasi2d2-summary -->")
#: where the summary's evidence is, from the README
STUDY_PAGE = "docs/quasi2d/second_study.md"
V4_VERDICT = {"holds": "agrees", "partly": "partly", "fails for experiment": "differs",
              "inconclusive: no point": "inconclusive"}
#: V6's verdict as a verdict on Sano's claim that λ saturates
SATURATION_VERDICT = {"saturates": "**agrees**",
                      "keeps growing as experiment does": "**differs**: λ keeps growing, as experiment does"}


def summary_table(cells, points) -> str:
    """The README's first table: claim, verdict, error, evidence, in plain words, from the same
    verdicts (V4, V5, V6, V8) as the headline; beside each verdict, the same rule with the
    statistics of issue 31 (post hoc)."""
    pts = [g for g in points if g["lambda_"] is not None]
    if not pts:
        return "The second study has no cell with a ripple yet.\n"
    rows = [c for c in cells if v2.is_row(c)]
    res = _span([c["err"] / c["lambda_"] * 100 for c in rows])
    fo, ex, sa, f4 = v2.follows(points), v2.exponent(points), v2.saturation(points), v2.f4_onset(points, cells)
    ph = v2.pool(cells, v2.POST)
    fp, ep, sp = v2.follows(ph), v2.exponent(ph), v2.saturation(ph)
    link = f"[second study]({STUDY_PAGE})"
    beta = [g[k] / g["lambda_"] for g in pts for k in v2.BETA_KEYS if g[k]]
    out = ["| claim | verdict (pre-registered rule) | error | evidence | with the statistics of issue 31 "
           "(post hoc) |", "|---|---|---|---|---|"]
    if beta:
        word = "differs" if fo["beta_verdict"].startswith("no ") else "partly"
        wp = "differs" if fp["beta_verdict"].startswith("no ") else "partly"
        out.append(f"| Sano: the ripple wavelength is λ = 2πd/β of the 1D column | **{word}**: 2πd/β is "
                   f"{_span(beta)} × the measured λ | λ measured to {res} % (1σ) | {link} | {wp} |")
    nd, npd = fo["Nd"], fp["Nd"]
    out.append(f"| Experiment: λ follows the dispersion relation of Umbanhowar & Swinney | "
               f"**{V4_VERDICT[nd['verdict']]}**: λ is {_span([g['lambda_'] / g['exp_Nd'] for g in pts])} × "
               f"the relation, within 2σ at {nd['agree']} of {nd['of']} points | 2σ of λ and of the "
               f"relation's exponent (± 0.03) | {link} | {V4_VERDICT[npd['verdict']]}: within 2σ at "
               f"{npd['agree']} of {npd['of']} points |")
    e, e2 = ex["Nd"], ep["Nd"]
    if "p" in e:
        out.append(f"| Experiment: the relation's exponent in the frequency, 1.32 ± 0.03 | **{e['verdict']}**: "
                   f"{e['p']:.2f} | ± {e['p_err']:.2f} (1σ, {e['points']} frequencies) | {link} | "
                   + (f"{e2['verdict']}: {e2['p']:.2f} ± {e2['p_err']:.2f} |" if "p" in e2 else f"{e2['verdict']} |"))
    if "r" in sa and "r_exp_Nd" in sa:
        word = SATURATION_VERDICT.get(sa["verdict"]["Nd"], f"**{sa['verdict']['Nd']}**")
        post = (f"{sp['verdict']['Nd']}: r = {sp['r']:.2f} ± {sp['r_err']:.2f}" if "r" in sp
                else sp["verdict"]["Nd"])
        out.append(f"| Sano: λ stops growing with the depth N | {word} | "
                   f"λ(N = {sa['N2']}) / λ(N = {sa['N1']}) = {sa['r']:.2f} ± {sa['r_err']:.2f} against "
                   f"{sa['r_exp_Nd']:.2f} by experiment | {link} | {post} |")
    lo, hi = f4["range"]
    out.append(f"| Experiment: f/4 waves appear near Γ ≈ {v2.ONSET_F4[0]:g}–{v2.ONSET_F4[1]:g} | **{f4[1.0]['verdict']}** at ω = 1; "
               f"**{f4[1.2]['verdict']}** at ω = 1.2 | Γ in steps of 0.5 (accepted {lo:g}–{hi:g}) | {link} | "
               "the same (no error enters) |")
    return "\n".join(out) + "\n"


def update_readme(path, cells, points, check: bool = False) -> bool:
    """Splice the headline and the summary table between their markers in ``path``; True when
    the text differs."""
    from analysis.blocks import update_blocks

    return bool(update_blocks([path], {"quasi2d2-headline": (*HEADLINE, headline(cells, points)),
                                       "quasi2d2-summary": (*SUMMARY, summary_table(cells, points))},
                              check=check))


def cost_markdown(new_points, config: str | Path | None) -> str:
    """The new cells with their detector verdicts and measured against estimated CPU time
    (:func:`analysis.studies.dispersion2.plan.collect_table`), and the study's total."""
    from analysis.studies.dispersion2 import plan as study2

    section = study2.study_section(str(config)) if config and Path(config).is_file() else None
    rows = study2.collect_rows(new_points, section)
    cpu = [r["cpu_seconds"] for r in rows if r.get("cpu_seconds")]
    est = [(r["cpu_seconds"], r["estimated_seconds"]) for r in rows
           if r.get("cpu_seconds") and r.get("estimated_seconds")]
    wall = [r.get("total_wall_seconds") or r.get("wall_seconds") or 0.0 for r in rows]
    line = (f"**Cost.** {len(rows)} new cells, {sum(cpu) / 3600:.2f} CPU hours measured "
            f"({len(cpu)} cells with a CPU count) and {sum(wall) / 3600:.2f} hours of wall time")
    if est:
        line += (f"; measured / estimated CPU: median {np.median([a / b for a, b in est]):.2f} "
                 f"(range {min(a / b for a, b in est):.2f}–{max(a / b for a, b in est):.2f})")
    return line + ".\n\n" + study2.collect_table(rows)


def post_hoc_lines(cells, points, ph=None) -> list[str]:
    """V2-V7 again with the statistics of issue 31 (post hoc, :data:`analysis.quasi2d.verdicts2.POST`),
    each beside the pre-registered verdict of ``points``."""
    ph = v2.pool(cells, v2.POST) if ph is None else ph
    lines = ["- **Post hoc: the same rules with the statistics of issue 31** (analysis.inference: "
             "seeds pooled by inverse variance where they agree, random effects where they scatter; "
             "Student-t at each error's degrees of freedom). The verdicts above are the pre-registered "
             "ones and stay the study's; these stand beside them."]
    pre = {tuple(g["ids"]): g for g in points}
    multi = [(g, pre[tuple(g["ids"])]) for g in ph if g["lambda_"] is not None and g["seeds_row"] > 1]
    if multi:
        lines.append("  V2, seeds pooled: " + "; ".join(
            f"`{g['ids'][0].rsplit('_s', 1)[0]}` {_pm(g['lambda_'], g['err'])} ({g['pool_method']}; "
            f"pre-registered {_pm(q['lambda_'], q['err'])})" for g, q in multi) + ".")
    fo, fo0 = v2.follows(ph), v2.follows(points)
    for w in v2.DEPTHS:
        r, r0 = fo[w], fo0[w]
        lines.append(f"  V4, {DEPTH_WORDS[w]}: **{r['verdict']}**, the relation agrees at {r['agree']} of "
                     f"{r['of']} points (pre-registered: {r0['verdict']}, {r0['agree']} of {r0['of']}).")
    beta = "; ".join(f"{BETA_WORDS[k]} at {a} of {n}" for k, (a, n) in fo["beta"].items())
    lines.append(f"  V4, 2πd/β: {fo['beta_verdict']} ({beta}).")
    ex, ex0 = v2.exponent(ph), v2.exponent(points)
    for w in v2.DEPTHS:
        r, r0 = ex[w], ex0[w]
        if "p" in r:
            lines.append(f"  V5, {DEPTH_WORDS[w]}: **{r['verdict']}**, p = {r['p']:.3g} ± {r['p_err']:.2g} "
                         f"(scaled: ± {r['p_err_scaled']:.2g}, {r['verdict_scaled']}; pre-registered: "
                         f"{r0.get('verdict')}, p = {r0.get('p', math.nan):.3g} ± {r0.get('p_err', math.nan):.2g}).")
    sa, sa0 = v2.saturation(ph), v2.saturation(points)
    if "r" in sa:
        for w in v2.DEPTHS:
            lines.append(f"  V6, {DEPTH_WORDS[w]}: **{sa['verdict'][w]}**, r = λ({sa['N2']})/λ({sa['N1']}) = "
                         f"{sa['r']:.3g} ± {sa['r_err']:.2g} ({sa['r_dof']:.2g} dof) against "
                         f"{sa.get(f'r_exp_{w}', math.nan):.3g} (pre-registered: {sa0['verdict'][w]}, "
                         f"r = {sa0.get('r', math.nan):.3g} ± {sa0.get('r_err', math.nan):.2g}).")
    for r, r0 in zip(v2.undulation(ph), v2.undulation(points)):
        lines.append(f"  V7, N = {r['N']}: **{r['verdict']}** (pre-registered: {r0['verdict']}).")
    return lines


def report_markdown(cells, points, cost: str = "") -> str:
    return ("\n".join(verdict_lines(cells, points) + post_hoc_lines(cells, points)) + "\n\n"
            + points_table(points) + ("\n" + cost if cost else ""))


# --------------------------------------------------------------------------- figures


def fig_lambda_over_H(points: list[dict]):
    """λ/H against f√(H/g), one panel per depth: the experimental relation with its exponent's
    ±0.03 band, every point with a row, and every 2πd/β of those points, all with 1σ bars."""
    plt = pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.8), sharey=True)
    rows = [g for g in points if g["lambda_"] is not None]
    xs = [drive_frequency(g["omega"]) * math.sqrt(g[f"H_{w}"]) for g in rows for w in v2.DEPTHS
          if g[f"H_{w}"]] or [0.3, 1.0]
    lo, hi = min(xs) / 1.4, max(xs) * 1.4
    ys = [1.0]
    for ax, w in zip(axes, v2.DEPTHS):
        x = np.geomspace(lo, hi, 100)
        ys += list(1 + 1.1 * x ** -1.32)
        for p, ls in ((1.32, "-"), (1.29, ":"), (1.35, ":")):
            ax.plot(x, 1 + 1.1 * x ** -p, "k", ls=ls, lw=1.2 if ls == "-" else 0.8,
                    label=(r"experiment, $\lambda/H = 1 + 1.1\,(f\sqrt{H/g})^{-1.32}$" if ls == "-" else
                           ("exponent ± 0.03" if p == 1.29 else None)))
        for key in ("lammps_1d", "ref_tc", "layers"):
            pts = [(drive_frequency(g["omega"]) * math.sqrt(g[f"H_{w}"]), g[key] / g[f"H_{w}"],
                    (g[f"{key}_err"] or 0) / g[f"H_{w}"]) for g in rows if g[key] and g[f"H_{w}"]]
            if pts:
                px, py, pe = zip(*pts)
                ys += [a + b for a, b in zip(py, pe)]
                ax.errorbar(px, py, yerr=pe, fmt=PRED_MARKERS[key], mfc="none", ms=5, capsize=2,
                            color=PRED_COLOURS[key], elinewidth=0.8, label=PRED_LABELS[key])
        for study, mk, col in ((1, "o", "0.45"), (2, "o", "C0")):
            s = [g for g in rows if g["study"] == study and g[f"H_{w}"]]
            if s:
                ax.errorbar([drive_frequency(g["omega"]) * math.sqrt(g[f"H_{w}"]) for g in s],
                            [g["lambda_"] / g[f"H_{w}"] for g in s],
                            yerr=[g["err"] / g[f"H_{w}"] for g in s], fmt=mk, color=col, ms=6,
                            capsize=3, zorder=5,
                            label=("first study's cells, reclassified (top bead)" if study == 1
                                   else "new cells (half-density surface)"))
        ys += [g["lambda_"] / g[f"H_{w}"] for g in rows if g[f"H_{w}"]]
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(lo, hi)
        log_ticks(ax.xaxis, lo, hi)
        ax.set_xlabel(f"f√(H/g), {DEPTH_WORDS[w]}")
        ax.set_title(f"λ/H against the reduced frequency, {DEPTH_WORDS[w]}", fontsize=9)
    ylo, yhi = min(y for y in ys if y > 0) / 1.3, max(ys) * 1.3
    axes[0].set_ylim(ylo, yhi)
    log_ticks(axes[0].yaxis, ylo, yhi)
    axes[0].set_ylabel("λ / H")
    axes[1].legend(fontsize=6.5, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def fig_lambda_vs_N(points: list[dict]):
    """λ against N at ω = 1, Γ = 3 (all widths), with the experimental λ at both depths."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 4.6))
    pts = [g for g in points if g["omega"] == 1.0 and g["gamma"] == 3.0 and v2.default_knobs(g)]
    Ns = [g["N"] for g in pts] or [5, 20]
    N = np.linspace(max(1.0, min(Ns) - 2), max(Ns) + 2, 100)  # the axis spans the cells, no more
    ax.plot(N, [v2.experimental(1.0, n)[0] for n in N], "k-", lw=1.2, label="experiment, H = N d")
    nr = [g["n_rest"] for g in pts if g.get("n_rest")]
    if nr:
        n0 = float(np.median(nr))
        ax.plot(N, [v2.experimental(1.0, n / n0)[0] for n in N], "k--", lw=1.0,
                label=f"experiment, packed depth H = N d / {n0:.3g} (beads per d² at rest)")
    for study, col in ((1, "0.45"), (2, "C0")):
        for robust, mk in ((False, "o"), (True, "s")):
            s = [g for g in pts if g["study"] == study and (g["row"] == "robust") == robust
                 and g["lambda_"] is not None]
            if s:
                ax.errorbar([g["N"] + (0.25 if robust else 0) for g in s], [g["lambda_"] for g in s],
                            yerr=[g["err"] for g in s], fmt=mk, color=col, capsize=3, ms=6,
                            label=("first study" if study == 1 else "new cells")
                            + (", robustness widths (2W)" if robust else ""))
    none = sorted({(g["N"], g["width"]): g for g in pts if g["lambda_"] is None}.values(),
                  key=lambda g: (g["N"], g["width"]))
    if none:  # cells with no row: a red cross on the axis floor, labelled with their width
        floor = ax.get_xaxis_transform()  # x in data, y in axes fractions
        for k, g in enumerate(none):
            x = g["N"] + 0.25 * (k - [h["N"] for h in none].index(g["N"]))
            ax.plot(x, 0.04, "x", color="C3", ms=7, mew=1.5, transform=floor,
                    label=None if k else f"no row (no f/2 ripple at mode ≥ {v2.MIN_MODE}), W in d")
            ax.annotate(f"W = {g['width']:g}", (x, 0.07), xycoords=floor, fontsize=7, rotation=90,
                        ha="center", va="bottom", color="C3")
    ax.set_xlabel("N (layers)")
    ax.set_ylabel("λ (d)")
    ax.set_title("λ against the depth at ω = 1, Γ = 3 (1σ error bars)", fontsize=9)
    ax.legend(fontsize=7, frameon=False)
    fig.tight_layout()
    return fig


VERDICT_STYLE = {"f/2": ("s", "C0"), "f/4": ("D", "C3"), "f": ("^", "C2"),
                 "incoherent": ("x", "k"), "none": ("o", "0.6")}


def fig_onsets(cells: list[dict]):
    """Every new cell's verdict in the (Γ, ω) plane, with the experimental onsets."""
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(7.5, 3.8))
    # the ramp cell sweeps Γ (fig_hysteresis shows it); every other cell sits at one (Γ, ω)
    new = [c for c in cells if c.get("study") == 2 and c.get("N") == 10 and c.get("row") != "hysteresis"]
    seen, at = set(), {}
    for c in new:
        at.setdefault((c["gamma"], c["omega"], c.get("kn")), []).append(c)
    for (gamma, omega, kn), group in at.items():
        for k, c in enumerate(group):  # cells of one point (seeds, one-knob checks) side by side
            vv = (c.get("verdict") or "no verdict") if c.get("status") == "ok" else "failed"
            mk, col = VERDICT_STYLE.get(vv, ("X", "m"))
            off = {1e4: 0.0, 1e5: 0.012, 3e5: 0.024}.get(kn, 0.0)
            ax.plot(gamma + 0.07 * (k - (len(group) - 1) / 2), omega + off, mk, color=col, ms=7,
                    mfc="none" if vv == "none" else col, label=None if vv in seen else vv)
            seen.add(vv)
    ax.axvspan(2.4, 2.5, color="C0", alpha=0.15, label="experiment: f/2 onset")
    ax.axvspan(5.7, 6.0, color="C3", alpha=0.15, label="experiment: f/4 onset")
    ax.set_xlabel("Γ")
    ax.set_ylabel("ω")
    ax.set_title("Detector verdicts of the new cells, N = 10", fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.text(0.01, 0.01, "Cells of one point (seeds, one-knob checks) side by side; kn = 10⁵ and "
             "3 × 10⁵ drawn slightly higher than kn = 10⁴.", fontsize=7, color="0.3")
    fig.tight_layout()
    return fig


def _cell_spectra(point_dir: Path, phase) -> dict:
    """The detector's spectra (P and its continuum C per component) of one new cell at the
    phase of its verdict, recomputed from heights.npz (the summary keeps no spectra)."""
    from analysis.patterns import modes1d as det
    from analysis.cells.quasi2d.surface import fill_empty

    h, width, phases = v2.half_density(point_dir / "heights.npz", phase)
    if not np.all(np.isfinite(h)):
        h, _ = fill_empty(h)
    return det.detect(np.array(h), width, n_tests=phases)["spectra"]


def fig_spectra(cells: list[dict], new_points: str | Path):
    """One panel per new cell: the A₂ spectrum and its fitted continuum (the detector's test),
    S(q) of the frames, the mode of the verdict and W/λ_exp (H = N d)."""
    plt = pyplot()
    new = [c for c in cells if c.get("study") == 2 and c.get("status") == "ok"
           and c.get("row") != "hysteresis" and c.get("phase") is not None]
    if not new:
        fig, ax = plt.subplots(figsize=(4, 2))
        ax.text(0.5, 0.5, "no new cell yet", ha="center", va="center")
        ax.set_axis_off()
        return fig
    cols = 4
    rows = math.ceil(len(new) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.2 * cols, 3.3 * rows), squeeze=False)
    for ax, c in zip(axes.flat, new):
        try:
            sp = _cell_spectra(Path(new_points) / c["id"], c["phase"])
        except (OSError, ValueError, KeyError) as exc:
            ax.text(0.5, 0.5, f"{c['id']}\nno spectra: {type(exc).__name__}", ha="center",
                    va="center", fontsize=7, transform=ax.transAxes)
            continue
        n = np.arange(1, len(sp["f2"]["P"]) + 1)
        ax.plot(n, sp["S"]["P"], color="0.7", lw=0.8, label="S(q) of the frames")
        ax.plot(n, sp["f2"]["P"], color="C0", lw=1.0, label="A₂ (f/2 field)")
        ax.plot(n, sp["f2"]["C"], color="C0", ls="--", lw=0.8, label="A₂ continuum")
        ax.plot(n, sp["f4"]["P"], color="C3", lw=0.7, alpha=0.7, label="A₄ (f/4 field)")
        ax.axvline(c["width"] / v2.experimental(c["omega"], c["N"])[0], color="k", lw=0.8,
                   ls=":", label=r"W/$\lambda_\mathrm{exp}$ (H = N d)")
        if c.get("mode") and c.get("verdict") in ("f/2", "f/4"):
            ax.axvline(c["mode"], color="r", lw=0.8, alpha=0.6, label="mode of the verdict")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_title(f"{c['id']}\n{c.get('verdict')}"
                     + (f", λ = {F.pm_determined(c['lambda_'], c['err'], v2.PHASE_REL_ERR, 'd')}"
                        if c.get("lambda_") else ""), fontsize=9)
        ax.tick_params(labelsize=8)
    for ax in list(axes.flat)[len(new):]:
        ax.set_axis_off()
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.supxlabel("mode n (λ = W/n)", fontsize=10)
    fig.supylabel("power (d²)", fontsize=10)
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.45 / (3.3 * rows)))
    fig.legend(handles, labels, loc="upper center", ncol=len(labels), fontsize=9, frameon=False)
    return fig


#: the ramp's hysteresis verdict (analysis.quasi2d.hysteresis, rule 5) in words, for the figure
HYSTERESIS_WORDS = {"hysteretic": "hysteretic (the wave persists going down below its onset going up)",
                    "none": "no hysteresis at the ramp's step",
                    "reversed": "reversed (the wave stops going down above the Γ where it started going up)",
                    "undecided": "undecided (a branch has no f/2 segment)"}


def fig_hysteresis(cells: list[dict]):
    """The ramp cell(s): the f/2 field's power against Γ going up and going down, each segment's
    verdict (filled: f/2), the onsets by the rules and the experimental ones."""
    plt = pyplot()
    ramps = [c for c in cells if c.get("row") == "hysteresis" and c.get("status") == "ok"
             and isinstance(c.get("hysteresis"), dict) and c["hysteresis"].get("segments")]
    fig, ax = plt.subplots(figsize=(7.2, 4.2))
    if not ramps:
        ax.text(0.5, 0.5, "no ramp cell yet", ha="center", va="center", transform=ax.transAxes)
        ax.set_axis_off()
        return fig
    h = ramps[0]["hysteresis"]
    for d, col, mk, words in (("up", "C0", ">", "Γ going up"), ("down", "C3", "<", "Γ going down")):
        seg = [x for x in h["segments"] if x["direction"] == d and x.get("f2_power") is not None]
        if d == "down":  # the top segment belongs to both branches
            seg = [x for x in h["segments"] if x["direction"] == "up"][-1:] + seg
        g = [x["gamma"] for x in seg]
        pw = [x["f2_power"] for x in seg]
        ax.plot(g, pw, "-", color=col, lw=1, label=words)
        for x in seg:
            f2 = x.get("verdict") == "f/2"
            ax.plot(x["gamma"], x["f2_power"], mk, color=col, ms=7, mfc=col if f2 else "white")
    for v, ls, words in ((h.get("onset_up"), "-", "onset going up (rules)"),
                         (h.get("onset_down"), "--", "onset going down (rules)")):
        if v is not None:
            ax.axvline(v, color="0.3", ls=ls, lw=0.9, label=f"{words}: Γ = {v:g}")
    ax.axvspan(2.55, 2.65, color="C0", alpha=0.12, label="experiment: onset up ≈ 2.6")
    ax.axvspan(2.15, 2.25, color="C3", alpha=0.12, label="experiment: waves persist down to ≈ 2.2")
    ax.plot([], [], "o", color="0.4", label="filled: the segment's verdict is f/2")
    ax.set_yscale("log")
    ax.set_xlabel(f"Γ (stepped every {ramps[0].get('periods_per_step') or '?'} periods)")
    ax.set_ylabel("A₂ power, summed over the band (d²)")
    words = HYSTERESIS_WORDS.get(h.get("hysteresis"), h.get("hysteresis"))
    ax.set_title(textwrap.fill(f"Hysteresis ramp {ramps[0]['id']}, by the rules: {words}", 66), fontsize=9)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), frameon=False)
    fig.tight_layout()
    return fig


def cells_frame(cells: list[dict]):
    import pandas as pd

    keep = ("id", "study", "row", "status", "reason", "N", "omega", "gamma", "width", "seed", "kn",
            "dt_fraction", "mu", "changed", "surface", "verdict", "mode", "lambda_", "fisher",
            "s_phi", "phases_used", "err", "n_rest", "n_rest_from", "cell_scale", "max_S_mode", "growth",
            "cpu_seconds", "wall_seconds")
    return pd.DataFrame([{k: c.get(k) for k in keep} for c in cells]).rename(
        columns={"lambda_": "lambda"})


def write_report(out: str | Path, new_points, reclassify_json, first_points, readme=None,
                 check: bool = False, config: str | Path | None = "config.yaml", figures: bool = True,
                 cells: list[dict] | None = None) -> list[dict]:
    """Write the report into ``out``; with ``readme``, also its headline block (``check``: only
    compare it, and write nothing at all; the points' ``readme_differs`` says the answer).
    ``figures=False``: verdicts.md and dispersion.csv only; ``cells``: already loaded ones."""
    out = Path(out)
    cells = v2.load_cells(new_points, reclassify_json, first_points) if cells is None else cells
    points = v2.pool(cells)
    if readme:
        differs = update_readme(readme, cells, points, check=check)
        for g in points:
            g["readme_differs"] = differs
        if check:
            return points
    write_text_atomic(out / "verdicts.md", report_markdown(cells, points,
                                                          cost_markdown(new_points, config)))
    write_csv_atomic(out / "dispersion.csv", cells_frame(cells),
                     comment="one row per cell of both quasi-2D studies; rules V1-V10 of "
                             "docs/quasi2d/second_study.md (analysis/quasi2d/verdicts2.py)")
    if not figures:
        return points
    save_figure(out / "lambda_over_H.png", fig_lambda_over_H(points))
    save_figure(out / "lambda_vs_N.png", fig_lambda_vs_N(points))
    save_figure(out / "onsets.png", fig_onsets(cells))
    save_figure(out / "spectra.png", fig_spectra(cells, new_points), dpi=100)
    save_figure(out / "hysteresis.png", fig_hysteresis(cells))
    return points


def build_parser() -> argparse.ArgumentParser:
    """The command line (also rendered on docs/cli.md)."""
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.quasi2d.verdicts2_report",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--points", default="studies/quasi2d_dispersion2/points",
                    help="the new cells' folders (summary.json, heights.npz)")
    ap.add_argument("--reclassify", default="studies/quasi2d_dispersion2/reclassify/reclassify.json",
                    help="the first study's cells reclassified by the detector")
    ap.add_argument("--first", default="studies/quasi2d_dispersion/points",
                    help="the first study's cells (their predictions)")
    ap.add_argument("--out", default="studies/quasi2d_dispersion2/report",
                    help="where verdicts.md, dispersion.csv and the figures go")
    ap.add_argument("--config", default="config.yaml",
                    help="the config whose section quasi2d_dispersion2 gives the cost estimates")
    ap.add_argument("--readme", help="also write the headline block into this file (README.md)")
    ap.add_argument("--check", action="store_true",
                    help="with --readme: write nothing, exit 1 when the block differs")
    return ap


def _refuse(text: str) -> int:
    import sys

    print(f"python -m analysis.quasi2d.verdicts2_report: error: {' '.join(str(text).split())}", file=sys.stderr)
    return 2


def _check_args(a) -> str:
    """'' when every argument names what it must, else the one line that says which does not
    (all checked before any work)."""
    if a.check and not a.readme:
        return "--check needs --readme"
    if a.readme and not Path(a.readme).is_file():
        return f"--readme: {a.readme} is not a file"
    for name in ("points", "first"):
        if not Path(getattr(a, name)).is_dir():
            return f"--{name}: {getattr(a, name)} is not a folder"
    if not Path(a.reclassify).is_file():
        return f"--reclassify: {a.reclassify} is not a file"
    from analysis.studyfiles import StudyFileError, read_json

    try:
        rows = read_json(a.reclassify)
    except StudyFileError as exc:
        return str(exc)
    if not isinstance(rows, list) or not all(isinstance(r, dict) and isinstance(r.get("id"), str) for r in rows):
        return f"--reclassify: {a.reclassify} is not a list of rows with an id each"
    if a.config != "config.yaml" and not Path(a.config).is_file():
        return f"--config: {a.config} is not a file"
    if not a.check:
        out = Path(a.out)
        if out.exists() and not out.is_dir():
            return f"--out: {out} exists and is not a folder"
        try:
            out.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            return f"--out: cannot create {out}: {exc.strerror or exc}"
    return ""


def main(argv=None) -> int:
    import sys

    a = build_parser().parse_args(argv)
    why = _check_args(a)
    if why:
        return _refuse(why)
    try:
        pts = write_report(a.out, a.points, a.reclassify, a.first, readme=a.readme, check=a.check,
                           config=a.config)
    except (ValueError, OSError) as exc:  # a damaged file named (analysis.studyfiles), a full disk
        return _refuse(getattr(exc, "strerror", None) and f"{exc.filename}: {exc.strerror}" or exc)
    if a.check:
        if not pts:  # no cell loaded: there is nothing the block could be checked against
            print(f"{a.readme}: nothing to check the quasi2d2-headline and quasi2d2-summary blocks against: "
                  f"no cell of {a.points} or {a.first} was loaded", file=sys.stderr)
            return 1
        differs = pts[0].get("readme_differs")
        print(f"{a.readme}: the quasi2d2-headline and quasi2d2-summary blocks "
              + ("differ" if differs else "match") + f" ({len(pts)} points)")
        return 1 if differs else 0
    print(f"{sum(g['lambda_'] is not None for g in pts)} points with a row; wrote {a.out}/"
          "verdicts.md, dispersion.csv and 5 figures")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
