"""The generated second block of docs/paper/readings.md (the readings in combination, issue 35) and
the README's line on the 15×: the combinations' table, their scores and median λ / λ(paper), and
the diagnosis paragraph, all from two tables of `snakemake paper_combos` (scores.csv, runs.csv), which
are committed in studies/paper_combos/ so that `make checks` checks the block without the runs.

Written (or checked) by ``python -m analysis.readings_doc`` beside the first block
(:mod:`analysis.studies.readings.report`).  Pure: strings from DataFrames.
"""
from __future__ import annotations

import math

import numpy as np

from analysis import fmt as F
from analysis.studies.readings import combos as C
from analysis.studies.readings.rules import N_STATEMENTS, STATEMENTS

MARK = {"agrees": "✓", "differs": "✗", "inconclusive": "?"}
BLOCK = "readings-combos"
README_BLOCK = "readings-combos-headline"
PHASE_WORDS = {"all": "all phases", "fixed": "a fixed phase", "impact": "the impact", "max": "the phase of largest β"}
Z_WORDS = {"height": "mean height", "index": "bead index"}
FIT_WORDS = {"paper": "3..N−2", "top": "top half", "lower": "lower half"}


def _num(x, digits=3) -> str:
    try:
        v = float(x)
    except (TypeError, ValueError):
        return "—"
    return F.num(v, digits) if math.isfinite(v) else "—"


def _pm(v, e) -> str:
    if v is None or not np.isfinite(float(v)):
        return "—"
    return F.pm(float(v), float(e)) if e is not None and np.isfinite(float(e)) else F.num(float(v), 2)


def describe(name: str, cs) -> str:
    """A combination in words: its physics, then Δ at which phase, z and the fit range."""
    p, a = C.split_name(name)
    ph = {x.name: x for x in cs.physics}[p]
    phase, z, fit = a.split("/")
    return f"{ph.label}; Δ at {PHASE_WORDS[phase]}, z = {Z_WORDS[z]}, beads {FIT_WORDS[fit]}"


def closest(scores) -> str:
    """The closest combination (the tie-break of rules.closest, unchanged)."""
    from analysis.studies.readings.rules import closest as rules_closest

    return rules_closest(scores)


def ranked(scores):
    """The scores in the order of the tie-break: score down, then closeness, then the table's order."""
    s = scores.reset_index(drop=True)
    order = sorted(range(len(s)), key=lambda i: (-int(s.loc[i, "score"]), float(s.loc[i, "closeness"]), i))
    return s.loc[order].reset_index(drop=True)


def _cell(s) -> str:
    return f"**{int(s['score'])}** · {_num(s['median_ratio'])} {MARK[s['lambda_scale']]}"


def matrix(scores, cs) -> list[str]:
    """The table of every combination: one row per physics reading and phase, one column per (z,
    fit range); a cell is the score, the median λ / λ(paper) and the verdict on λ at the maxima."""
    sc = scores.set_index("reading")
    cols = [(z, f) for z in C.ZS for f in C.FITS if any(a.z == z and a.fit == f for a in cs.analyses)]
    head = ["physics", "Δ at", "Fig. 3 (of 7)", "T & 2T"] + [f"{Z_WORDS[z]}, {FIT_WORDS[f]}" for z, f in cols]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    phases = [p for p in C.PHASES if any(a.phase == p for a in cs.analyses)]
    for ph in cs.physics:
        for p in phases:
            names = [C.combo_name(ph, C.Analysis(p, z, f)) for z, f in cols]
            s0 = sc.loc[names[0]]
            fig3 = [s0[k] for k, _ in STATEMENTS if k.startswith("fig3")]
            reg = "".join(MARK[s0[f"regular_N{N}"]] for N in (10, 12, 14))
            cells = [ph.label, PHASE_WORDS[p], f"{fig3.count('agrees')} {''.join(MARK[v] for v in fig3)}", reg]
            lines.append("| " + " | ".join(cells + [_cell(sc.loc[n]) for n in names]) + " |")
    return lines


def top_table(scores, k: int = 10) -> list[str]:
    """The k closest combinations with the verdict of each statement."""
    head = ["rank", "combination", "Fig. 3 (of 7)", "T & 2T", "λ at maxima", "slope", "critical aω", "score",
            "median λ / λ(paper)"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for i, s in ranked(scores).head(k).iterrows():
        fig3 = [s[key] for key, _ in STATEMENTS if key.startswith("fig3")]
        reg = "".join(MARK[s[f"regular_N{N}"]] for N in (10, 12, 14))
        lines.append("| " + " | ".join([
            str(i + 1), f"`{s['reading']}`", f"{fig3.count('agrees')} {''.join(MARK[v] for v in fig3)}", reg,
            f"{MARK[s['lambda_scale']]} {_num(s['maxima_ratio'])}", f"{MARK[s['lambda_line']]} {_pm(s['slope'], s['slope_err'])}",
            f"{MARK[s['aomega_c']]} {_pm(s['aomega_c_value'], s['aomega_c_err'])}", f"**{int(s['score'])}**",
            _num(s["median_ratio"])]) + " |")
    return lines


def _best_ratio(sub, key="median_ratio"):
    """(ratio, name) of the row whose ratio lies nearest 1 in log (NaN, '' if none)."""
    r = sub[key].astype(float)
    good = r[np.isfinite(r) & (r > 0)]
    if good.empty:
        return math.nan, ""
    i = (np.abs(np.log(good))).idxmin()
    return float(good[i]), str(sub.loc[i, "reading"])


def facts(scores) -> dict:
    """The numbers the diagnosis cites (pure: from the score table)."""
    s = scores.reset_index(drop=True)
    repro = [i for i in range(len(s)) if C.reproduces(s.loc[i])]
    reg = s[[all(s.loc[i, k] == "agrees" for k in C.REGIME_STATEMENTS) for i in range(len(s))]]
    lam = s[s["lambda_scale"] == "agrees"]
    n_reg = lambda r: sum(r[k] == "agrees" for k in C.REGIME_STATEMENTS)  # noqa: E731
    paper = s[[C.split_name(n)[0] == "e0.95" for n in s["reading"]]]
    return dict(
        n=len(s), repro=[str(s.loc[i, "reading"]) for i in repro],
        n_regimes=len(reg), regime_physics=sorted({C.split_name(n)[0] for n in reg["reading"]}),
        regimes_best=_best_ratio(reg), regimes_best_max=_best_ratio(reg, "maxima_ratio"),
        n_lambda=len(lam), lambda_physics=sorted({C.split_name(n)[0] for n in lam["reading"]}),
        lambda_max_regimes=max((n_reg(r) for _, r in lam.iterrows()), default=0),
        best_any=_best_ratio(s), slope_agrees=int((s["lambda_line"] == "agrees").sum()),
        slope_differs=int((s["lambda_line"] == "differs").sum()),
        aomega_agrees=int((s["aomega_c"] == "agrees").sum()), aomega_differs=int((s["aomega_c"] == "differs").sum()),
        paper_best=ranked(paper).loc[0, "reading"] if len(paper) else "", paper_best_score=int(paper["score"].max()) if len(paper) else 0,
        best=closest(s), best_score=int(ranked(s).loc[0, "score"]))


def _line_words(s) -> str:
    """The verdicts on the slope and the critical aω of one combination, in words."""
    if not np.isfinite(float(s["slope"])):
        return "no line (too few maxima of β above 2σ), so the slope 17.378 and the critical aω ≈ 1.75 are not tested"
    return (f"slope {_pm(s['slope'], s['slope_err'])} ({s['lambda_line']}), critical aω "
            f"{_pm(s['aomega_c_value'], s['aomega_c_err'])} ({s['aomega_c']}; the paper: 17.378 and 1.75)")


def _repro_words(scores, f) -> str:
    """What the reproducing combinations have in common, and what the paper says it did, in numbers."""
    rep = scores[scores["reading"].isin(f["repro"])]
    phys = sorted({C.split_name(n)[0] for n in rep["reading"]})
    by = {k: sorted(set(rep[k])) for k in ("phase_reading", "z", "fit")}
    stated = rep[[C.split_name(n)[0] == "e0.95" for n in rep["reading"]]]
    as_paper = rep[(rep["phase_reading"] == "all") & (rep["z"] == "height") & (rep["fit"] == "paper")]
    line = rep[rep["lambda_line"] != "inconclusive"]
    return (f"They are of the physics readings {', '.join(f'`{p}`' for p in phys)}; Δ at "
            f"{', '.join(PHASE_WORDS[p] for p in by['phase_reading'])}; z = {', '.join(Z_WORDS[z] for z in by['z'])}; "
            f"beads {', '.join(FIT_WORDS[x] for x in by['fit'])}. {len(stated)} of them are at the paper's stated "
            f"e = e′ = 0.95 (the best combination there scores {f['paper_best_score']} of {N_STATEMENTS}), and "
            f"{len(as_paper)} read Δ over all phases against the mean height over beads 3..N−2, as the paper describes "
            f"its fit. The verdicts on the line through the maxima are inconclusive under {len(rep) - len(line)} of "
            f"them; its slope agrees under {int((rep['lambda_line'] == 'agrees').sum())}, its critical aω under "
            f"{int((rep['aomega_c'] == 'agrees').sum())}.")


def diagnosis(scores, cs) -> str:
    """The one-paragraph diagnosis (the rule of combos.reproduces, fixed before the runs)."""
    f = facts(scores)
    sc = scores.set_index("reading")
    if f["repro"]:
        best = ranked(scores[scores["reading"].isin(f["repro"])]).iloc[0]
        return (f"**Diagnosis.** {len(f['repro'])} of {f['n']} combinations reproduce the paper's size of λ and its "
                f"regimes together (λ at the maxima of β within [0.5, 2] of the paper's line, T and 2T in all three "
                f"maps). The closest of them is `{best['reading']}` ({describe(best['reading'], cs)}): {int(best['score'])} "
                f"of {N_STATEMENTS} statements agree, λ at the maxima is {_num(best['maxima_ratio'])} × the paper's line "
                f"(median), the median λ / λ(paper) over its map cells with β > 2σ is {_num(best['median_ratio'])}, "
                f"and Fig. 3 agrees at {sum(best[k] == 'agrees' for k, _ in STATEMENTS if k.startswith('fig3'))} of 7. "
                f"Its line through the maxima: {_line_words(best)}. {_repro_words(scores, f)}")
    r1, n1 = f["regimes_best"]
    r2, n2 = f["regimes_best_max"]
    parts = [f"**Diagnosis.** None of the {f['n']} combinations reproduces the paper's size of λ and its regimes "
             f"together (λ at the maxima of β within [0.5, 2] of the paper's line and T and 2T in all three maps)."]
    if f["n_regimes"]:
        parts.append(f"The {f['n_regimes']} combinations with T and 2T in all three maps (physics: "
                     f"{', '.join(f['regime_physics'])}) give a median λ / λ(paper) over the map cells with β > 2σ of at "
                     f"best {_num(r1)} (`{n1}`), and λ at the maxima of β at best {_num(r2)} × the paper's line"
                     f"{f' (`{n2}`)' if n2 else ''}.")
    else:
        parts.append("No combination has T and 2T in all three maps.")
    if f["n_lambda"]:
        parts.append(f"The {f['n_lambda']} combinations whose λ at the maxima agrees with the paper's size (physics: "
                     f"{', '.join(f['lambda_physics'])}) have T and 2T in at most {f['lambda_max_regimes']} of the 3 maps.")
    else:
        ra, na = f["best_any"]
        parts.append(f"No combination's λ at the maxima agrees with the paper's size; the median λ / λ(paper) over the "
                     f"map cells closest to 1 is {_num(ra)} (`{na}`).")
    parts.append(f"The paper's slope 17.378 agrees under {f['slope_agrees']} combinations (differs under "
                 f"{f['slope_differs']}, inconclusive under the rest) and its critical aω ≈ 1.75 under "
                 f"{f['aomega_agrees']} (differs under {f['aomega_differs']}).")
    parts.append("So the paper's size of λ together with the regimes it shows cannot come from a 1D column as the "
                 "paper describes it, under any of these readings: the readings that give its regimes do not give its "
                 "λ, and those that give its λ do not give its regimes." if f["n_regimes"] and f["n_lambda"] else
                 "So the paper's size of λ together with the regimes it shows cannot come from a 1D column as the "
                 "paper describes it, under any of these readings.")
    best = sc.loc[f["best"]]
    parts.append(f"The closest combination by the score is `{f['best']}` ({describe(f['best'], cs)}): "
                 f"{int(best['score'])} of {N_STATEMENTS}, median λ / λ(paper) {_num(best['median_ratio'])}.")
    return " ".join(parts)


RUN_KEYS = ("scene_id", "physics", "model", "grid", "N", "e", "e_wall", "omega", "a", "status", "error",
            "cpu_seconds", "wall_seconds", "n_rows")


def runs_table(rows):
    """One row per run (its first row), with the number of rows (combinations) it fed: the small
    table the block needs, committed in studies/paper_combos/ beside scores.csv."""
    import pandas as pd

    n = rows.groupby("scene_id").size().rename("n_rows")
    r = rows.drop_duplicates("scene_id").set_index("scene_id").join(n).reset_index()
    return pd.DataFrame({k: r[k] if k in r else None for k in RUN_KEYS})


def failure_kind(message) -> str:
    """The kind of a failed run's error, in a few words (the solver's messages)."""
    m = str(message)
    if "passed through each other" in m:
        return "beads passed through each other at dt = 10⁻³"
    if "event budget" in m:
        return "event budget exhausted"
    return m.split(":")[-1].strip()[:60] or "failed"


def cpu_seconds(runs) -> float:
    """CPU seconds of the runs themselves (the simulations)."""
    return float(runs["cpu_seconds"].astype(float).fillna(0.0).sum()) if "cpu_seconds" in runs else math.nan


def block(runs, scores, cs) -> str:
    """The Markdown of the second generated block, from the runs (:func:`runs_table`) and the scores."""
    best = closest(scores)
    sc = scores.set_index("reading")
    b = sc.loc[best]
    d_name = C.combo_name(C.Physics(0.95, 0.95, "cluster"), C.Analysis("all", "height", "paper"))
    d = sc.loc[d_name] if d_name in sc.index else None
    lines = [f"Closest combination: `{best}` ({describe(best, cs)}): {int(b['score'])} of {N_STATEMENTS} statements "
             f"agree" + (f" (today's default on these maps: {int(d['score'])})" if d is not None else "")
             + f"; median λ / λ(paper) over the map cells with β > 2σ {_num(b['median_ratio'])}"
             + (f" (default {_num(d['median_ratio'])})." if d is not None else "."), ""]
    lines += [diagnosis(scores, cs), "", "All combinations: a cell is the **score** (of 13) · the median λ / λ(paper) "
              "over the map cells with β > 2σ · the verdict on λ at the maxima of β.", ""]
    lines += matrix(scores, cs)
    lines += ["", "The ten closest combinations (the score, then the tie-break):", ""]
    lines += top_table(scores)
    n_runs, n_fail = len(runs), int((runs["status"] != "ok").sum())
    lines += ["", "✓ agrees, ✗ differs, ? inconclusive (the rules of comparison.html); the paper: slope 17.378, "
              "critical aω ≈ 1.75, λ / λ(paper) = 1.  β ± its published 1σ error.", "",
              f"- {int(runs['n_rows'].sum())} rows ({len(scores)} combinations) from {n_runs} runs ({len(cs.physics)} physics readings × "
              f"{n_runs // max(len(cs.physics), 1)} cells: {len(cs.st.omegas)} × {len(cs.st.amps)} per map, N = "
              f"{', '.join(str(n) for n in cs.st.Ns)}, and the Fig. 3 points); {n_fail} runs failed; the runs took "
              f"{_num(cpu_seconds(runs))} CPU s (the simulations; analysis and scoring not included)."]
    fails = runs[runs["status"] != "ok"]
    if len(fails):
        lines += ["- failed runs (no row of theirs is scored): " + "; ".join(
            f"`{k}` {len(g)} ({', '.join(f'{n}× {why}' for why, n in g['error'].map(failure_kind).value_counts().items())})"
            for k, g in fails.groupby("physics", sort=False)) + "."]
    return "\n".join(lines)


def readme_line(scores, cs) -> str:
    """The README's line on the 15×, below the findings block."""
    f = facts(scores)
    sc = scores.set_index("reading")
    b = sc.loc[f["best"]]
    r1, n1 = f["regimes_best"]
    if f["repro"]:
        rep = scores[scores["reading"].isin(f["repro"])]
        phys = sorted({C.split_name(n)[0] for n in rep["reading"]})
        n_line = int((rep["lambda_line"] == "agrees").sum())
        return (f"- Why about 15×: of {f['n']} combinations of the paper's readings (restitution, plate restitution, "
                f"collapse model × the phase, z and beads of the fit), {len(f['repro'])} give both its size of λ at the "
                f"maxima of β and its regimes (T and 2T in all three maps), all of them at {' or '.join(f'`{p}`' for p in phys)}; "
                f"the closest, `{f['best']}`, scores {int(b['score'])} of {N_STATEMENTS} with median λ / λ(paper) "
                f"{_num(b['median_ratio'])}; the slope of the paper's line agrees under {n_line} of them, and its test is "
                f"inconclusive under {int((rep['lambda_line'] == 'inconclusive').sum())} "
                f"([the readings](docs/paper/readings.md)).")
    else:
        head = (f"Why about 15×: none of {f['n']} combinations of the paper's readings (restitution, plate restitution, "
                f"collapse model × phase, z and fit range of the fit) reproduces the paper's size of λ and its regimes "
                f"together")
    tail = (f"; with T and 2T in all three maps the median λ / λ(paper) is at best {_num(r1)}" if f["n_regimes"] else "")
    return (f"- {head}{tail}; the closest, `{f['best']}`, scores {int(b['score'])} of {N_STATEMENTS} with median "
            f"λ / λ(paper) {_num(b['median_ratio'])} ([the readings](docs/paper/readings.md)).")
