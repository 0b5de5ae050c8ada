"""The generated blocks of docs/paper/readings.md ("Why our β differs from the paper's", issues 25, 35).

    python -m analysis.readings_doc [--results results/paper_readings] [--doc docs/paper/readings.md]
                                    [--readme README.md] [--check]

writes (or, with --check, only compares: exit 1 when a page differs) the block between the page's
``readings`` markers (analysis.blocks.splice) from the tables of `snakemake paper_readings`, and,
when the config has a ``paper_readings.combos`` section, the page's ``readings-combos`` block and
the README's ``readings-combos-headline`` line from the combinations' runs.csv and scores.csv
(:mod:`analysis.studies.readings.combos_report`): by default their committed copies in
studies/paper_combos/, so `make checks` needs no run of them; ``--combos
results/paper_readings/combos`` reads those of `make combos` (and, writing, refreshes the committed
copies; checking, fails when they differ).  A missing results table is an error (exit 2).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

from analysis import fmt as F
from analysis.paper import paper_lambda

MARK = {"agrees": "✓", "differs": "✗", "inconclusive": "?"}
BLOCK = "readings"


def _num(x, digits=3) -> str:
    return F.num(float(x), digits) if x is not None and np.isfinite(float(x)) else "—"


def _pm(v, e, digits=2) -> str:
    if v is None or not np.isfinite(float(v)):
        return "—"
    if e is None or not np.isfinite(float(e)):
        return F.num(float(v), digits)
    return F.pm(float(v), float(e))


def _point(rows, reading, N, w, a) -> str:
    r = rows[(rows["reading"] == reading) & (rows["N"] == N) & (np.abs(rows["omega"] - w) < 1e-9)
             & (np.abs(rows["a"] - a) < 1e-9)]
    if r.empty or r["status"].iloc[0] != "ok":
        return "—"
    r = r.iloc[0]
    lam = _pm(r["lambda"], r["lambda_err"]) if np.isfinite(float(r["lambda"])) else "no λ"
    return f"{_pm(r['beta'], r['beta_total_err'])}; {lam}"


def _phase_lines(curves, rows, st) -> list[str]:
    out = []
    for name, N, w, a in st.points:
        cv = curves.astype({k: float for k in ("N", "omega", "a", "phase", "beta", "impact_phase")})
        c = cv[(cv["N"] == N) & (np.abs(cv["omega"] - w) < 1e-9) & (np.abs(cv["a"] - a) < 1e-9)]
        if c.empty or not np.isfinite(c["beta"].to_numpy(float)).any():
            continue
        k = int(np.nanargmax(c["beta"].to_numpy(float)))
        imp = float(c["impact_phase"].iloc[0])
        at = c.iloc[int(np.argmin(np.abs(c["phase"].to_numpy(float) - imp)))]
        d = rows[(rows["reading"] == "default") & (rows["N"] == N) & (np.abs(rows["omega"] - w) < 1e-9)
                 & (np.abs(rows["a"] - a) < 1e-9)]
        allb = _num(d["beta"].iloc[0]) if len(d) else "—"
        out.append(f"- {name} ({F.scene_name(N, omega=w, a=a)}): β over all phases {allb} / d; β(φ) ranges "
                   f"{_num(np.nanmin(c['beta']))} … {_num(c['beta'].iloc[k])} / d over the period, largest at "
                   f"φ = {_num(c['phase'].iloc[k])}; the plate–layer impact is at φ = {_num(imp)}, where "
                   f"β = {_num(at['beta'])} / d (λ(paper) = {_num(paper_lambda(w * a))} d there)")
    return out


def block(rows, scores, curves, st) -> str:
    """The Markdown of the generated block: the headline, the table (one row per reading, one column
    per statement, β and λ at the two named points), β(φ) at the named points, the half-column factor."""
    from analysis.studies.readings.plan import READINGS
    from analysis.studies.readings.rules import N_STATEMENTS, STATEMENTS, closest

    best = closest(scores)
    sc = scores.set_index("reading")
    d = sc.loc["default"]
    b = sc.loc[best]
    lines = [f"Closest reading: **`{best}`** ({READINGS[best].label}): {int(b['score'])} of {N_STATEMENTS} statements "
             f"agree (today's default: {int(d['score'])}); median λ / λ(paper) over the map cells with β > 2σ "
             f"{_num(b['median_ratio'])} (default {_num(d['median_ratio'])}).", ""]
    pts = list(st.points)[:2]
    head = ["reading", "Fig. 3 (of 7)", "T & 2T (N = 10, 12, 14)", "λ at maxima", "slope", "critical aω", "score",
            "median λ / λ(paper)", "β(lower half) / β(upper half)"] + [f"β; λ at {p[0]}" for p in pts]
    lines += ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in scores["reading"]:
        s = sc.loc[r]
        fig3 = [s[k] for k, _ in STATEMENTS if k.startswith("fig3")]
        reg = "".join(MARK[s[f"regular_N{N}"]] for N in (10, 12, 14))
        cells = [f"`{r}`", f"{fig3.count('agrees')} {''.join(MARK[v] for v in fig3)}", reg,
                 f"{MARK[s['lambda_scale']]} {_num(s['maxima_ratio'])}",
                 f"{MARK[s['lambda_line']]} {_pm(s['slope'], s['slope_err'])}",
                 f"{MARK[s['aomega_c']]} {_pm(s['aomega_c_value'], s['aomega_c_err'])}",
                 f"**{int(s['score'])}**", _num(s["median_ratio"]), _num(s["half_ratio"])]
        cells += [_point(rows, r, N, w, a) for _, N, w, a in pts]
        lines.append("| " + " | ".join(cells) + " |")
    lines += ["", f"✓ agrees, ✗ differs, ? inconclusive (the rules of comparison.html); the paper: slope 17.378, "
              "critical aω ≈ 1.75, λ / λ(paper) = 1.  β in units 1/d, λ in d; β ± its published 1σ error.", ""]
    lines += _phase_lines(curves, rows, st)
    h = float(d["half_ratio"])
    if math.isfinite(h):
        lines += [f"- λ depends on which beads are fitted: today's default gives β from the lower half of beads "
                  f"3..N−2 {_num(h)} times β from the upper half (median over its map cells with β > 2σ), so λ "
                  f"from the upper half is {_num(h)} times λ from the lower half."]
    n_fail = int((rows["status"] != "ok").sum())
    lines += [f"- {len(rows)} rows from {rows['scene_id'].nunique()} runs; {n_fail} rows of failed runs."]
    return "\n".join(lines)


class EmptyResults(Exception):
    """A results folder whose rows or scores are empty."""


def _load(root, names, what):
    """The tables ``names`` of a results folder (ValueError naming the first missing one and the target)."""
    from analysis.map_tables import read_table

    need = [root / f for f in names]
    missing = [str(p) for p in need if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"no {missing[0]}: run {what} first")
    tabs = [read_table(p) for p in need]
    if tabs[0].empty or tabs[1].empty:
        raise EmptyResults(f"{root}: no rows or no scores were loaded")
    return tabs


def pages(args, cfg_st) -> tuple[dict, dict]:
    """({page: text now}, {page: text with every generated block of the readings}): the first block
    (the one-change study) and, when the config has a ``combos`` subsection, the second block of the
    page and the README's line (the combinations, analysis.studies.readings.combos_report)."""
    from analysis.blocks import splice
    from analysis.io import read_bytes_bounded
    from analysis.studies.readings import combos as C
    from analysis.studies.readings import combos_report as CR

    st, root, doc, text, cfg = cfg_st
    rows, scores, curves = _load(root, ("rows.csv", "scores.csv", "curves.csv"), "`snakemake paper_readings`")
    old, new = {doc: text}, {doc: splice(text, BLOCK, block(rows, scores, curves, st))}
    if not cfg.get("combos") or args.no_combos:
        return old, new
    cs = C.settings(cfg, st.base)
    croot = Path(args.combos)
    runs, cscores = _load(croot, ("runs.csv", "scores.csv"), "`make combos`")
    new[doc] = splice(new[doc], CR.BLOCK, CR.block(runs, cscores, cs))
    if croot.resolve() != Path(COMMITTED).resolve():  # fresh results: their committed copies go with the page
        for name, tab in (("runs.csv", runs), ("scores.csv", cscores)):
            p = Path(COMMITTED) / name
            old[p] = read_bytes_bounded(p, 64 * 2**20).decode("utf-8") if p.is_file() else None
            new[p] = tab.to_csv(index=False)
    readme = Path(args.readme)
    if not readme.is_file():
        raise ValueError(f"--readme: {readme} is not a file")
    old[readme] = read_bytes_bounded(readme, 16 * 2**20).decode("utf-8")
    new[readme] = splice(old[readme], CR.README_BLOCK, CR.readme_line(cscores, cs))
    return old, new


#: the committed copies of the combinations' two tables (what `make checks` checks the block against)
COMMITTED = "studies/paper_combos"


def main(argv=None) -> int:
    from analysis.campaign import read_config_file, resolve_data
    from analysis.io import write_text_atomic
    from analysis.studies.readings.plan import settings

    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.readings_doc", description=__doc__.splitlines()[0])
    ap.add_argument("--results", default=None, help="the study's results folder (default: results/<paper_readings.name>)")
    ap.add_argument("--doc", default="docs/paper/readings.md", help="the page (default: %(default)s)")
    ap.add_argument("--readme", default="README.md", help="the page with the combinations' line (default: %(default)s)")
    ap.add_argument("--combos", default=COMMITTED, help="the combinations' runs.csv and scores.csv (default: their "
                    "committed copies, %(default)s; results/paper_readings/combos after `make combos`: the "
                    "write mode then refreshes the committed copies too)")
    ap.add_argument("--no-combos", action="store_true", help="the first block alone (not the combinations')")
    ap.add_argument("--config", default="config.yaml", help="the config (default: %(default)s)")
    ap.add_argument("--check", action="store_true", help="only check; exit 1 when a page differs")
    args = ap.parse_args(argv)
    try:  # everything checked before any work, in one line naming the key or the file
        old, new = pages(args, _arguments(args, read_config_file, resolve_data, settings))
    except EmptyResults as exc:
        print(f"analysis.readings_doc: {exc}; nothing to {'check the block against' if args.check else 'write'}",
              file=sys.stderr)
        return 1 if args.check else 2
    except (ValueError, OSError, KeyError) as exc:  # SceneError and YamlError are ValueErrors
        why = f"{exc.filename}: {exc.strerror}" if isinstance(exc, OSError) and exc.strerror else exc
        print(f"analysis.readings_doc: {' '.join(str(why).split())}", file=sys.stderr)
        return 2
    stale = [p for p in new if new[p] != old[p]]
    if args.check:
        for p in stale:
            print(f"{p}: its generated block differs from the results; refresh it with `python -m analysis.readings_doc`")
        if not stale:
            print(f"{', '.join(str(p) for p in new)}: generated blocks agree with the results")
        return 1 if stale else 0
    try:
        for p in stale:
            Path(p).parent.mkdir(parents=True, exist_ok=True)
            write_text_atomic(p, new[p])
    except OSError as exc:
        print(f"analysis.readings_doc: {exc.filename or ''}: {exc.strerror or exc}", file=sys.stderr)
        return 2
    print(f"generated blocks {'updated: ' + ', '.join(map(str, stale)) if stale else 'unchanged'}")
    return 0


def _arguments(args, read_config_file, resolve_data, settings):
    """(settings, results folder, page, its text, the paper_readings section) from the command line; ValueError naming the
    option or the key otherwise."""
    from analysis.io import read_bytes_bounded

    if not Path(args.config).is_file():
        raise ValueError(f"--config: {args.config} is not a file (run from the repository root?)")
    doc = Path(args.doc)
    if not doc.is_file():
        raise ValueError(f"--doc: {doc} is not a file")
    try:
        text = read_bytes_bounded(doc, 16 * 2**20).decode("utf-8")
    except UnicodeDecodeError:
        raise ValueError(f"--doc: {doc} is not UTF-8 text") from None
    cfg = resolve_data(read_config_file(Path(args.config)))
    if not cfg.get("paper_readings"):
        raise ValueError(f"--config: {args.config} has no paper_readings section")
    st = settings(cfg["paper_readings"], cfg["base"])
    root = Path(args.results or f"results/{cfg['paper_readings']['name']}")
    if args.results and not root.is_dir():
        raise ValueError(f"--results: {root} is not a folder")
    return st, root, doc, text, cfg["paper_readings"]


if __name__ == "__main__":
    sys.exit(main())
