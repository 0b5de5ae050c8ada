"""The generated block ``readings-phase`` at the end of docs/paper/readings.md (issue 35): β(φ) at
the Fig. 3 points and at the maps' maxima, the max-over-φ map with its error and bias, and the
two-part column at Fig. 3(b, c).

    python -m analysis.studies.readings.phase_report [--results results/readings_phase] [--doc docs/paper/readings.md] [--check]

writes (or, with --check, only compares: exit 1 when the page differs) the block from the tables of
`snakemake readings_phase` (rows.csv, curves.csv, two_part.csv).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from analysis import fmt as F
from analysis.blocks import BEGIN, END
from analysis.paper import paper_lambda
from analysis.stats import REGIME_TOL
from analysis.verdicts import FIG3
from analysis.studies.readings import phase_resolved as PH
from analysis.studies.readings import two_part as TP

BLOCK = "readings-phase"
RESULTS = "results/readings_phase"
TABLES = ("rows.csv", "curves.csv", "two_part.csv")
#: the figures of the block (copies of results/readings_phase/*.png, committed under docs/images)
FIGURES = (("max_beta_map.png", "readings_phase_max_beta.png"), ("beta_phi.png", "readings_phase_beta_phi.png"))


def _num(x, digits=3) -> str:
    return F.num(float(x), digits) if x is not None and np.isfinite(float(x)) else "—"


def _pm(v, e) -> str:
    if v is None or not np.isfinite(float(v)):
        return "—"
    return F.pm(float(v), float(e)) if e is not None and np.isfinite(float(e)) and float(e) > 0 else F.num(float(v))


def _at(df, N, w, a):
    return df[(df["N"] == N) & (np.abs(df["omega"] - w) < 1e-9) & (np.abs(df["a"] - a) < 1e-9)]


def _cell(r) -> str:
    """β(φ) of one run in one table cell: its max over φ ± error (bias), where, the min, β over all phases."""
    if r is None or r["status"] != "ok":
        return "failed"
    if not np.isfinite(float(r["beta_max"])):
        return f"periodic at every phase ({r['regime']})"
    return (f"{_pm(r['beta_max'], r['beta_max_err'])} at φ = {_num(r['beta_max_phase'], 2)} (bias "
            f"{_num(r['beta_max_bias'], 2)}); min {_num(r['beta_min'], 2)}; all φ {_pm(r['beta_all'], r['beta_all_err'])}")


def map_maxima(rows, e, N, size: int = 3, n_sigma: float = 1.0):
    """The local maxima (analysis.maps.local_maxima, off the grid's edge) of β over all phases in the
    map of (e, N): rows of ``rows``."""
    from analysis import maps as M

    g = rows[(rows["grid"] == "maps") & (np.abs(rows["e"] - e) < 1e-12) & (rows["N"] == N)]
    if g.empty:
        return g
    ws, aa = np.sort(g["omega"].unique()), np.sort(g["a"].unique())
    b = g.pivot_table(index="a", columns="omega", values="beta_all", aggfunc="first").reindex(index=aa, columns=ws)
    s = g.pivot_table(index="a", columns="omega", values="beta_all_err", aggfunc="first").reindex(index=aa, columns=ws)
    is_max, edge = M.local_maxima(b.to_numpy(float), s.to_numpy(float), size, n_sigma)
    ii, jj = np.nonzero(is_max & ~edge)
    keys = {(round(float(aa[i]), 9), round(float(ws[j]), 9)) for i, j in zip(ii, jj)}
    sel = [(round(float(a), 9), round(float(w), 9)) in keys for a, w in zip(g["a"], g["omega"])]
    return g[np.asarray(sel, dtype=bool)]


def map_summary(rows, e) -> list[dict]:
    """Per N of the max-over-φ map at e: cells, cells with a significant bias-corrected maximum, the
    largest of them, the median bias over error, the median λ / λ_paper from the corrected maxima."""
    out = []
    for N in sorted(rows["N"].unique()):
        g = rows[(rows["grid"] == "maps") & (np.abs(rows["e"] - e) < 1e-12) & (rows["N"] == N) & (rows["status"] == "ok")]
        if g.empty:
            continue
        fin = g[np.isfinite(g["beta_max"].astype(float))]
        sig = fin[fin["beta_max_significant"].astype(bool)]
        rec = dict(N=int(N), n=len(g), n_defined=len(fin), n_sig=len(sig), top=None, median_bias_err=math.nan,
                   median_ratio=math.nan, n_ratio=0, median_ratio_moving=math.nan, n_moving=0)
        if len(fin):
            be = fin["beta_max_bias"].astype(float) / fin["beta_max_err"].astype(float)
            rec["median_bias_err"] = float(np.nanmedian(be)) if np.isfinite(be).any() else math.nan
        if len(sig):
            rec["top"] = sig.loc[sig["beta_max_corrected"].astype(float).idxmax()]
            lam = 2 * math.pi / sig["beta_max_corrected"].astype(float)
            line = paper_lambda(sig["omega"].astype(float) * sig["a"].astype(float))
            pos = line > 0
            if pos.any():
                rec["median_ratio"] = float(np.median(lam[pos] / line[pos]))
                rec["n_ratio"] = int(pos.sum())
            moving = pos & (sig["beta_max_sigma_min"].astype(float) >= REGIME_TOL)
            if moving.any():
                rec["median_ratio_moving"] = float(np.median(lam[moving] / line[moving]))
                rec["n_moving"] = int(moving.sum())
        out.append(rec)
    return out


def _fig3_lines(rows, st) -> list[str]:
    es = [e for e in PH.E_VALUES if (np.abs(rows["e"] - e) < 1e-12).any()]
    head = ["Fig. 3"] + [F.restitution(e, e) for e in es]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for lab, w, a in st.fig3:
        cells = [f"{lab} (ω = {F.short(w)}, a = {F.short(a)})"]
        for e in es:
            r = _at(rows[np.abs(rows["e"] - e) < 1e-12], 10, w, a)
            cells.append(_cell(r.iloc[0] if len(r) else None))
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def _maxima_lines(rows) -> list[str]:
    lines = ["| e = e′ | N | maxima of β over all φ (ω, a): max over φ ± error (bias); β over all φ |", "|---|---|---|"]
    for e in PH.E_VALUES:
        for N in sorted(rows["N"].unique()):
            mx = map_maxima(rows, e, N)
            if not (np.abs(rows["e"] - e) < 1e-12).any():
                continue
            items = [f"({F.short(r['omega'])}, {F.short(r['a'])}): {_pm(r['beta_max'], r['beta_max_err'])} "
                     f"({_num(r['beta_max_bias'], 2)}); {_pm(r['beta_all'], r['beta_all_err'])}"
                     for _, r in mx.sort_values(["omega", "a"]).iterrows()]
            lines.append(f"| {F.short(e)} | {int(N)} | {'; '.join(items) if items else 'none'} |")
    return lines


def _map_lines(rows) -> list[str]:
    e = PH.BEST_E
    lines = [f"**The map of max over φ of β at {F.restitution(e, e)}** (the one-change study's best reading), "
             f"N = 10, 12, 14 beside the paper's Figs. 4, 6, 8: ![max over φ of β]"
             f"(../images/{FIGURES[0][1]})", ""]
    for s in map_summary(rows, e):
        t = s["top"]
        top = "no cell has a bias-corrected maximum above 2σ"
        if t is not None:
            lam = 2 * math.pi / float(t["beta_max_corrected"])
            top = (f"largest {_pm(t['beta_max'], t['beta_max_err'])} at ω = {F.short(t['omega'])}, a = "
                   f"{F.short(t['a'])}, φ = {_num(t['beta_max_phase'], 2)}; bias {_num(t['beta_max_bias'], 2)}, "
                   f"so {_num(t['beta_max_corrected'])} corrected (λ = {_num(lam)} d; the paper's line "
                   f"{_num(paper_lambda(float(t['omega']) * float(t['a'])))} d)")
        lines.append(f"- N = {s['N']}: β(φ) defined at some phase in {s['n_defined']} of {s['n']} cells, the "
                     f"bias-corrected maximum above 2σ in {s['n_sig']}; {top}; median bias / error "
                     f"{_num(s['median_bias_err'], 2)}; median λ / λ_paper from the corrected maxima "
                     f"{_num(s['median_ratio'])} ({s['n_ratio']} cells); over the cells where every fitted bead "
                     f"moves at the maximum's phase (Δᵢ ≥ 10⁻² d) {_num(s['median_ratio_moving'])} "
                     f"({s['n_moving']} cells).")
    return lines


def _ratio_lines(rows) -> list[str]:
    """The median λ / λ_paper from the bias-corrected maxima over φ, per e and N (every map)."""
    Ns = sorted(int(n) for n in rows[rows["grid"] == "maps"]["N"].unique())
    lines = ["Median λ / λ_paper, λ = 2πd / (bias-corrected max over φ of β), over the map cells where that "
             "maximum is above 2σ (cells), for every e:", "",
             "| e = e′ | " + " | ".join(f"N = {N}" for N in Ns) + " |", "|---|" + "---|" * len(Ns)]
    for e in PH.E_VALUES:
        if not (np.abs(rows["e"] - e) < 1e-12).any():
            continue
        by = {s["N"]: s for s in map_summary(rows, e)}
        cells = [f"{_num(by[N]['median_ratio'])} ({by[N]['n_ratio']})" if N in by else "—" for N in Ns]
        lines.append(f"| {F.short(e)} | " + " | ".join(cells) + " |")
    return lines


def _two_part_lines(tp) -> list[str]:
    dec = TP.decide(tp)
    lines = []
    n_grid = (f"e ∈ {{{', '.join(F.short(e) for e in TP.E_VALUES)}}}, e′ ∈ {{{', '.join(F.short(e) for e in TP.E_WALL_VALUES)}}}, "
              f"N ∈ {{{', '.join(str(n) for n in TP.N_VALUES)}}}")
    lines.append(f"**The two-part column at Fig. 3(b, c)** ({n_grid}; the criterion of analysis/maps.py "
                 "two_part_profile; the test of analysis/studies/readings/two_part.py, committed before the grid; "
                 "each regularization judged apart):")
    lines.append("")
    for (p, reg), d in dec.items():
        w, a = next((w, a) for q, w, a in TP.POINTS if q == p)
        g = tp[(tp["point"] == p) & ((tp["regularization"] == reg) if "regularization" in tp else True)]
        yes = ", ".join(f"({F.short(e)}, {F.short(ew)}, {N})" for e, ew, N in sorted(d["yes"])) or "none"
        paper = g[(g["N"] == 10) & (np.abs(g["e"] - 0.95) < 1e-12) & (np.abs(g["e_wall"] - 0.95) < 1e-12)]
        pp = ("yes" if bool(paper["two_part"].iloc[0]) else "no") if len(paper) and paper["two_part"].notna().any() else "—"
        n_fail = int((g["status"] != "ok").sum())
        expect = next((f[3] for f in FIG3 if abs(f[1] - w) < 1e-9 and abs(f[2] - a) < 1e-9), ())
        tpy = g[g["two_part"].fillna(False).astype(bool)]
        in_reg = tpy[tpy["regime"].isin(expect)]
        reg_txt = (f"; of them in the paper's regime ({' or '.join(expect)}): "
                   + (", ".join(f"({F.short(r['e'])}, {F.short(r['e_wall'])}, {int(r['N'])})"
                                for _, r in in_reg.sort_values(["e", "e_wall", "N"]).iterrows()) or "none")) if len(tpy) else ""
        rule = "no threshold to test" if d["verdict"] == TP.NONE or d["n_x"] is None else (
            f"the best threshold on N(1 − e) ({d['direction']} {_num(d['x_star'], 3)}"
            + ("; a cut outside the data, which calls every run alike" if d["degenerate"] else "")
            + f") misses {d['n_x']} of {d['n']} runs, on N alone {d['n_N']}, on e alone {d['n_e']}")
        lines.append(f"- {p} (ω = {F.short(w)}, a = {F.short(a)}), {reg} regularization: two-part in {d['n_yes']} of "
                     f"{d['n']} runs ({n_fail} failed); (e, e′, N) two-part: {yes}{reg_txt}.  The paper's own column (N = 10, "
                     f"e = e′ = 0.95): {pp}.  Verdict: **{d['verdict']}**; {rule}; e′ changes the answer at "
                     f"{d['wall_diff']} of {d['wall_pairs']} (e, N); n_s / N about its best monotone curve of "
                     f"N(1 − e): RMS {_num(d['rms_x'], 2)} ({'collapses' if d['collapses'] else 'no collapse'}; "
                     f"about N alone {_num(d['rms_N'], 2)}).")
    return lines


def block(rows, curves, tp, st) -> str:
    """The Markdown of the generated block."""
    nb = int(st.measure) // PH.BLOCK_PERIODS
    lines = [f"β(φ): Δᵢ at each of the {st.samples_per_period} plate phases φⱼ = 2πj/{st.samples_per_period} "
             f"(one sample per period each; {int(st.transient)} + {int(st.measure)} periods, the readings' runs); "
             f"error: block bootstrap over periods ({nb} blocks of {PH.BLOCK_PERIODS} periods, {PH.N_BOOT} "
             f"replicates, published at {nb - 1} dof); a phase where every fitted bead returns within "
             f"10⁻² d each period has no β.  The maximum over φ: bias = mean of the replicates' maxima − the "
             "maximum of the estimates (corrected = maximum − bias); on flat noisy phases this bootstrap sees "
             "only part of the bias (tests/test_readings_phase.py).  β in 1/d.", "",
             f"**β(φ) at the paper's Fig. 3 points (N = 10)**: ![β(φ)](../images/{FIGURES[1][1]})", ""]
    lines += _fig3_lines(rows, st) + [""]
    lines += ["**At the maxima of the maps** (local maxima of β over all phases, 3 × 3 neighbourhoods, "
              "1σ, off the edge):", ""]
    lines += _maxima_lines(rows) + [""]
    lines += _map_lines(rows) + [""]
    lines += _ratio_lines(rows) + [""]
    lines += _two_part_lines(tp)
    n_fail = int((rows["status"] != "ok").sum())
    lines += ["", f"- {len(rows)} β(φ) runs ({n_fail} failed), {len(tp)} two-part runs."]
    return "\n".join(lines)


def config_of(path) -> dict:
    """The resolved config (its paper_readings section laid over config/paper_readings.yaml); a
    ValueError naming the file or the missing section."""
    from analysis.campaign import read_config_file, resolve_data

    if not Path(path).is_file():
        raise ValueError(f"--config: {path} is not a file (run from the repository root?)")
    cfg = resolve_data(read_config_file(Path(path)))
    if not cfg.get("paper_readings"):
        raise ValueError(f"--config: {path} has no paper_readings section")
    return cfg


def settings_of(cfg):
    """The readings study's Settings (grid, window, sampling, fit) of a resolved config."""
    from analysis.studies.readings.plan import settings

    return settings(cfg["paper_readings"], cfg["base"])


def main(argv=None) -> int:
    from analysis.blocks import splice
    from analysis.io import read_bytes_bounded, write_text_atomic
    from analysis.map_tables import read_table

    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.studies.readings.phase_report",
                                 description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=RESULTS, help="the tables' folder (default: %(default)s)")
    ap.add_argument("--doc", default="docs/paper/readings.md", help="the page (default: %(default)s)")
    ap.add_argument("--config", default="config.yaml", help="the config (default: %(default)s)")
    ap.add_argument("--check", action="store_true", help="only check; exit 1 when the page differs")
    args = ap.parse_args(argv)
    prog = "analysis.studies.readings.phase_report"
    try:
        st = settings_of(config_of(args.config))
        doc, root = Path(args.doc), Path(args.results)
        if not doc.is_file():
            raise ValueError(f"--doc: {doc} is not a file")
        missing = [str(root / f) for f in TABLES if not (root / f).is_file()]
        if missing:
            print(f"{prog}: no {missing[0]}: run `snakemake readings_phase` first", file=sys.stderr)
            return 2
        rows, curves, tp = (read_table(root / f) for f in TABLES)
        text = read_bytes_bounded(doc, 16 * 2**20).decode("utf-8")
        new = splice(text, BLOCK, block(rows, curves, tp, st), BEGIN.format(name=BLOCK), END.format(name=BLOCK))
    except (ValueError, OSError, KeyError) as exc:
        print(f"{prog}: {' '.join(str(exc).split())}", file=sys.stderr)
        return 2
    if args.check:
        if new != text:
            print(f"{doc}: its block {BLOCK} differs from {root}; refresh it with `python -m {prog}`")
            return 1
        print(f"{doc}: block {BLOCK} agrees with {root}")
        return 0
    if new != text:
        write_text_atomic(doc, new)
    print(f"{doc}: block {BLOCK} {'updated' if new != text else 'unchanged'} from {root}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
