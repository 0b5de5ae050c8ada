"""The comparison with the paper as a person reads it: comparison.html, the findings at a glance
and the README's results blocks, all rendered from the verdict table (analysis.verdicts,
``comparison.csv``) and the map tables; nothing is computed here that a verdict depends on.

* :func:`findings`: 4–6 lines of results at a glance (Unicode), from the verdict rows;
* :func:`render_html`: the page (summary count first, coloured verdicts, figures embedded);
* :func:`readme_blocks` / ``python -m analysis.report readme``: the README's generated blocks,
  written or checked against a results folder.
"""
from __future__ import annotations

import argparse
import base64
import html
import math
import re
import sys
from pathlib import Path

import numpy as np

from . import fmt as F
from . import maps as M
from .blocks import BEGIN, END, update_blocks
from .io import write_text_atomic
from .map_tables import atlas_answer, read_table

COLOURS = {"agrees": "#1a7f37", "differs": "#c0392b", "inconclusive": "#9a6700"}
BACKGROUND = {"agrees": "#dafbe1", "differs": "#ffebe9", "inconclusive": "#fff8c5"}
#: The figures embedded in comparison.html, in order, with what each shows.
KEY_FIGURES = [
    ("beta_map", "β over the (ω, a) plane, cell by cell, with the motion regimes, the maxima and the "
                 "cells where exp(βz) is rejected (Figs. 4, 6, 8)"),
    ("lambda_vs_aomega", "λ = 2πd/β against aω with the paper's line (Fig. 12)"),
    ("beta_maxima", "local maxima of β, and why they do or do not stand above their error bars (Fig. 9)"),
    ("fit_quality", "how well σᵢ ∝ exp(βz) describes the profiles over the maps"),
    ("crosscheck", "LAMMPS against the reference solver: β and the whole σᵢ profiles with the fitted exp(βz)"),
    ("regime_atlas", "the regime atlas over (N, e)"),
]


def key_figures(figdir, map_slices, crosscheck: bool, atlas: bool) -> dict[str, str]:
    """The PNGs comparison.html embeds (KEY_FIGURES keys -> paths), those a campaign makes: the β
    map of every slice (``beta_map_<slice>``), so that every piece of evidence has its figure."""
    out = {}
    if map_slices:
        out.update({f"beta_map_{sl}": f"{figdir}/beta_map_{sl}.png" for sl in map_slices})
        out.update(lambda_vs_aomega=f"{figdir}/lambda_vs_aomega.png",
                   beta_maxima=f"{figdir}/beta_maxima.png", fit_quality=f"{figdir}/fit_quality.png")
    if crosscheck:
        out["crosscheck"] = f"{figdir}/crosscheck.png"
    if atlas:
        out["regime_atlas"] = f"{figdir}/regime_atlas.png"
    return out


def existing_outputs(rules, names) -> list[str]:
    """The final files of the named workflow rules that all exist on disk: each rule's outputs, or
    for a target rule without outputs its inputs.  ``rules`` is any object with those rules as
    attributes holding ``output`` and ``input`` sequences (the workflow's ``rules``); a name it
    lacks is skipped.  So the report shows an optional study whenever it was run, never runs it."""
    out = []
    for name in names:
        rule = getattr(rules, name, None)
        if rule is None:
            continue
        files = [str(f) for f in (list(rule.output) or list(rule.input)) if isinstance(f, str)]
        if files and all(Path(f).exists() for f in files):
            out += files
    return out


def _rows(df, prefix):
    return df[df["id"].astype(str).str.startswith(prefix)] if len(df) else df


def _one(df, cid):
    r = df[df["id"] == cid] if len(df) else df
    return r.iloc[0] if len(r) else None


def counts(df, checks=False) -> dict:
    """Verdict counts of the paper's claims (or, with checks=True, of our solver checks)."""
    if not len(df):
        return {}
    is_check = df["id"].astype(str).str.startswith("crosscheck_")
    sel = df[is_check] if checks else df[~is_check]
    return {v: int((sel["verdict"] == v).sum()) for v in ("agrees", "differs", "inconclusive")
            if (sel["verdict"] == v).any()}


_WORDS = {"agrees": ("agrees", "agree"), "differs": ("differs", "differ"),
          "inconclusive": ("inconclusive", "inconclusive")}


def _count_text(c) -> str:
    return ", ".join(f"{n} {_WORDS[v][0 if n == 1 else 1]}" for v, n in c.items())


def _lambda_lines(df) -> list[str]:
    out = []
    r = _one(df, "lambda_scale")
    if r is not None:
        v = float(r["value"])
        size = (f"about {F.num(v, 2)}× the paper's line" if r["verdict"] == "differs"
                else f"on the paper's line (median ratio {F.num(v, 2)})")
        n = re.search(r"over (\d+) map cells", str(r["ours"]))
        out.append(f"The wavelength the 1D column predicts, λ = 2πd/β, is {size} λ = −30.418 + 17.378 aω "
                   f"(median over {n.group(1) if n else 'the'} map cells where β > 2σ).")
    r = _one(df, "lambda_line")
    if r is not None:
        if r["verdict"] == "inconclusive" and "not distinguishable from 0" in str(r["ours"]):
            slope = re.search(r"slope ([^,]+)", str(r["ours"]))
            out.append("At the few maxima of β, λ shows no trend with aω within the errors"
                       + (f" (slope {slope.group(1)} d)" if slope else "")
                       + ", so the paper's line through the maxima and its threshold aω ≈ 1.75 are not tested.")
        elif r["verdict"] == "inconclusive":
            n = int(r["value"]) if np.isfinite(r["value"]) else 0
            lead = ("No local maximum of β stands" if n == 0 else
                    f"Only {n} local maximum of β stands" if n == 1 else f"Only {n} local maxima of β stand")
            out.append(f"{lead} above the error bars, so the paper's line through the maxima and "
                       "the critical aω ≈ 1.75 cannot be tested.")
        else:
            word = {"agrees": "agrees with", "differs": "differs from"}[r["verdict"]]
            out.append(f"The line through the maxima of β {word} the paper's: {r['ours']}.")
    return out


def _exp_line(df) -> list[str]:
    r, c = _one(df, "exponential"), _one(df, "exponential_chi2")
    if r is None and c is None:
        return []
    parts = []
    if r is not None:
        holds = "grows as exp(βz)" if r["verdict"] == "agrees" else "grows only roughly as exp(βz)"
        parts.append(f"The spread σᵢ of the beads' heights {holds}: a straight ln σᵢ is preferred to a curved one "
                     f"(AIC) in {F.num(100 * r['value'], 2)} % of the map cells that are not rigid blocks "
                     "(rule: at least 90 %)")
    if c is not None:
        m = re.search(r"accepts the exponential in (\d+) of (\d+)", str(c["ours"]))
        if m:
            parts.append(f"the χ² test against the sampling errors accepts it in {m.group(1)} of {m.group(2)} map cells")
    return ["; ".join(parts) + "."]


def _regime_line(df) -> list[str]:
    f3, reg = _rows(df, "fig3"), _rows(df, "regular_")
    if not len(f3) and not len(reg):
        return []
    parts = []
    tested = f3[f3["ours"] != "not in this campaign"] if len(f3) else f3
    if len(tested):  # none of the Fig. 3 points in this campaign: no "at 0 of 0"
        parts.append(f"the motion at the paper's Fig. 3 points is as the paper says at "
                     f"{int((tested['verdict'] == 'agrees').sum())} of {len(tested)}")
    if len(reg):
        parts.append(f"regular motion with both periods T and 2T appears in {int((reg['verdict'] == 'agrees').sum())} "
                     f"of {len(reg)} (ω, a) maps")
    if not parts:
        return []
    text = "; ".join(parts)
    return [text[0].upper() + text[1:] + "."]


def _crosscheck_line(df) -> list[str]:
    b, p = _rows(df, "crosscheck_beta"), _rows(df, "crosscheck_profile")
    if not len(b):
        return []
    text = f"LAMMPS gives the reference solver's β at {int((b['verdict'] == 'agrees').sum())} of {len(b)} cross-check points"
    if len(p):
        text += f", and the whole σᵢ profile (bead-by-bead χ²) at {int((p['verdict'] == 'agrees').sum())} of {len(p)}"
    return [text + "."]


def findings(df) -> list[str]:
    """Results at a glance, one sentence a line, from the verdict table (comparison.csv)."""
    if df is None or not len(df):
        return ["No claim of the paper was evaluated in this campaign."]
    c = counts(df)
    head = f"Of {sum(c.values())} claims of the paper tested here, {_count_text(c)} (comparison.html)."
    return [head] + _lambda_lines(df) + _exp_line(df) + _regime_line(df) + _crosscheck_line(df)


def glance_rst(lines) -> str:
    """The findings as an RST bullet list (the report's landing page reads it)."""
    return "".join(f"- {ln}\n" for ln in lines)


# --------------------------------------------------------------------------- where exp(βz) holds


def exponential_where(cells) -> str:
    """Where σ_i ∝ exp(βz) describes the map profiles by the χ² test, by regime and by N."""
    if cells is None or not len(cells) or "exp_p" not in cells:
        return ""
    c, acc, n_rigid = M.exp_chi2_tested(cells)  # the one count of the figure, the verdict and this text
    if not len(c):
        return ""
    by = lambda col: ", ".join(f"{k}: {int(acc[g.index].sum())} of {len(g)}" for k, g in c.groupby(col))  # noqa: E731
    text = (f"The χ² test (p ≥ {M.EXP_P_MIN:g}) accepts σᵢ ∝ exp(βz) in {int(acc.sum())} of {len(c)} map cells; "
            f"by regime, {by('regime')}; by N, {by('N')}"
            + (f"; {n_rigid} rigid-block cells (the same σᵢ for every bead) are not tested." if n_rigid else "."))
    if "beta_lower" in c:
        halves = ", ".join(f"N = {N}: {F.num(float(g['beta_lower'].median()), 2)} → {F.num(float(g['beta_upper'].median()), 2)}"
                           for N, g in c.groupby("N"))
        text += (" Median β (1/d) over the lower → the upper half of beads 3..N−2 (one exponential would keep "
                 f"it): {halves}.")
    return text


# --------------------------------------------------------------------------- HTML


def _badge(verdict) -> str:
    v = str(verdict)
    return (f"<span class='v' style='color:{COLOURS.get(v, '#333')};background:{BACKGROUND.get(v, '#eee')}'>"
            f"{html.escape(F.verdict_word(v))}</span>")


#: the figure that shows a table named as evidence (the CSV behind it)
TABLE_FIGURE = {"beta_maxima.csv": "beta_maxima", "lambda_fit.csv": "lambda_vs_aomega",
                "crosscheck.csv": "crosscheck", "regime_atlas.csv": "regime_atlas",
                "fit_quality.csv": "fit_quality"}


def _figure_of(item: str, figures) -> str | None:
    """The key of the embedded figure an evidence item points to, if any."""
    name = Path(item).name
    stem = Path(item).stem
    if stem in figures:
        return stem
    if name in TABLE_FIGURE and TABLE_FIGURE[name] in figures:
        return TABLE_FIGURE[name]
    if "*" in name and name.startswith("beta_map_"):  # every map: the first one on the page
        return next((k for k in figures if k.startswith("beta_map_")), None)
    return None


def _links(evidence, figures) -> str:
    """Each piece of evidence by name, linked to the figure on this page that shows it.  Links go
    only to anchors of this page: they work in comparison.html and inside the Snakemake report
    (which embeds the page as a data: URL, where a relative link to a file goes nowhere).  The files
    themselves are under the campaign's results folder."""
    out = []
    for item in str(evidence).split(", "):
        item = item.strip()
        m = re.fullmatch(r"(?:figures/)?beta_map_(N~.+)\.(csv|png)", item)
        text = f"β map {m.group(2).upper()}, {F.slice_name(m.group(1))}" if m else item
        key = _figure_of(item, figures)
        out.append(f"<a href='#fig-{html.escape(key)}'>{html.escape(text)}</a>" if key
                   else f"<code>{html.escape(text)}</code>")
    return ", ".join(out)


def _claims_table(df, figures) -> str:
    head = "<tr><th>Claim</th><th>The paper</th><th>Ours</th><th>Verdict</th><th>Rule</th><th>Evidence</th></tr>"
    body = "".join(
        f"<tr id='claim-{html.escape(str(r['id']))}'><td>{html.escape(str(r['claim']))}</td>"
        f"<td>{html.escape(str(r['paper']))}</td><td>{html.escape(str(r['ours']))}</td>"
        f"<td>{_badge(r['verdict'])}</td><td class='rule'>{html.escape(str(r['rule']))}</td>"
        f"<td class='ev'>{_links(r['evidence'], figures)}</td></tr>" for _, r in df.iterrows())
    return f"<table class='claims'>{head}{body}</table>"


def _table(headers, rows) -> str:
    h = "".join(f"<th>{html.escape(x)}</th>" for x in headers)
    b = "".join("<tr>" + "".join(f"<td>{html.escape(str(x))}</td>" for x in r) + "</tr>" for r in rows)
    return f"<table><tr>{h}</tr>{b}</table>"


def _atlas_section(atlas, crit) -> str:
    ans = atlas_answer(atlas)
    if not ans:
        return ""
    items = []
    for (w, a), v in ans.items():
        where = f"ω = {F.short(w)}, a = {F.short(a)}"
        if not v["n_yes"]:
            items.append(f"{where}: no scene of the atlas shows a solid-like lower part under a dilated upper "
                         f"part ({v['n']} scenes).")
            continue
        text = f"{where}: first seen at N(1 − e) = {F.num(v['first_yes'])}"
        if math.isfinite(v["last_no_below"]):
            text += (f" (the largest N(1 − e) below it without: {F.num(v['last_no_below'])}; threshold "
                     f"estimate {F.num(v['threshold'])})")
        text += ("; a clean threshold (no scene above it lacks the structure)" if v["clean"]
                 else "; not a clean threshold: some scenes above it lack the structure")
        items.append(text + f" [{v['n_yes']} of {v['n']} scenes].")
    crit_words = ", ".join(f"{k.replace('_', ' ')} = {v}" for k, v in (crit or {}).items()) or "the defaults"
    return ("<h3 id='atlas'>Regime atlas: at which N(1 − e) does a solid-like lower part carry a dilated "
            "upper part?</h3><p>Criterion (analysis/maps.py, two_part_profile): a run of at least min solid "
            "beads above bead 1 whose mean gaps are at most solid gap, with at least two beads above it whose "
            f"mean gap is at least dilated gap; settings: {html.escape(crit_words)}.</p><ul>"
            + "".join(f"<li>{html.escape(x)}</li>" for x in items) + "</ul>")


def _crosscheck_section(cross) -> str:
    if cross is None or not len(cross):
        return ""
    rows = []
    for _, r in cross.iterrows():
        g = lambda k: r.get(k, math.nan)  # noqa: E731
        rows.append([F.scene_name(int(r["N"]), r["e"], r["e_wall"], r["omega"], r["a"]),
                     F.pm(g("reference_beta"), g("reference_beta_err"), "/ d"),
                     F.pm(g("lammps_beta"), g("lammps_beta_err"), "/ d"), F.signed(g("z_score")),
                     f"{F.num(g('profile_chi2'))} / {F.num(g('profile_dof'))} (p = {F.num(g('profile_p'), 2)})",
                     F.pm(g("reference_sigma_top"), g("reference_sigma_top_err"), "d"),
                     F.pm(g("lammps_sigma_top"), g("lammps_sigma_top_err"), "d"),
                     f"{g('reference_regime')} / {g('lammps_regime')}", F.num(g("lammps_kn")),
                     f"{F.num(g('reference_wall_seconds'), 2, 's')} / {F.num(g('lammps_wall_seconds'), 2, 's')}"])
    return ("<h3 id='crosscheck'>LAMMPS (soft spheres) against the reference solver (hard spheres)</h3>"
            "<p>z = (β(LAMMPS) − β(reference)) / combined error; χ² compares the whole σᵢ profiles bead by bead "
            "(Σᵢ (σᵢ(LAMMPS) − σᵢ(reference))² / combined error², N degrees of freedom). Soft spheres are not hard "
            "spheres: a finite kn and the detachment effect of enduring contacts are physics, not noise.</p>"
            + _table(["Scene", "β reference", "β LAMMPS", "z", "profile χ² / beads", "top bead σ, reference",
                      "top bead σ, LAMMPS", "regime reference / LAMMPS", "LAMMPS kn", "wall time reference / LAMMPS"],
                     rows))


def _scenes_section(scenes) -> str:
    if scenes is None or not len(scenes):
        return ""
    st = scenes["status"].value_counts().to_dict()
    out = (f"<h3 id='scenes'>Scenes</h3><p>{len(scenes)} scenes: "
           + ", ".join(f"{n} {html.escape(str(k))}" for k, n in st.items()) + ".</p>")
    bad = scenes[scenes["status"] != "ok"]
    if len(bad):
        out += ("<p>Scenes that did not finish (their numbers are left out of every figure):</p>"
                + _table(["Scene", "Scene id", "Status", "Error"],
                         [[F.scene_id_name(r["scene_id"]), r["scene_id"], r["status"], r["error"]]
                          for _, r in bad.iterrows()]))
    return out


def _figure_text(key: str) -> str:
    """What a key figure shows (KEY_FIGURES), for the β map of one slice with the slice named."""
    if key.startswith("beta_map_"):
        return dict(KEY_FIGURES)["beta_map"] + f"; {F.slice_name(key[len('beta_map_'):])}"
    return dict(KEY_FIGURES).get(key, key)


def _figures_section(figures) -> str:
    parts = []
    order = [k for k, _ in KEY_FIGURES]
    keys = sorted(figures, key=lambda k: (order.index("beta_map") if k.startswith("beta_map") else
                                          order.index(k) if k in order else len(order), k))
    for key in keys:
        p = figures.get(key)
        if not p or not Path(p).exists():
            continue
        data = base64.b64encode(Path(p).read_bytes()).decode("ascii")
        what = _figure_text(key)
        parts.append(f"<figure id='fig-{html.escape(key)}'><img alt='{html.escape(what)}' "
                     f"src='data:image/png;base64,{data}'><figcaption>"
                     f"{html.escape(what[0].upper() + what[1:] if what[0].isascii() else what)} "
                     f"(<code>figures/{html.escape(Path(p).name)}</code>).</figcaption></figure>")
    return "<h3 id='figures'>Key figures</h3>" + "".join(parts) if parts else ""


STYLE = ("body{font-family:sans-serif;font-size:14px;max-width:1250px;margin:1em auto;line-height:1.4}"
         "table{border-collapse:collapse;font-size:13px;margin:0.5em 0}td,th{padding:4px 7px;border:1px solid #ccc;"
         "vertical-align:top}th{background:#f3f3f3;text-align:left}.v{font-weight:bold;padding:1px 6px;"
         "border-radius:4px;white-space:nowrap}.rule,.ev{font-size:12px;color:#444}"
         ".summary{font-size:17px;padding:0.6em 0.9em;background:#f6f8fa;border:1px solid #ddd;border-radius:6px}"
         "figure{margin:1em 0}img{max-width:100%;border:1px solid #ddd}figcaption{font-size:13px;color:#333}")


def render_html(df, *, scenes=None, crosscheck=None, atlas=None, campaign="", description="", crit=None,
                figures=None) -> str:
    """The comparison page (see the module docstring); ``figures`` maps a KEY_FIGURES key to a PNG."""
    figures = figures or {}
    e = html.escape
    c, checks = counts(df), counts(df, checks=True)
    summary = " · ".join(f"{_badge(v)} {n}" for v, n in c.items()) or "no claims evaluated"
    check_text = (" &nbsp; Solver checks: " + " · ".join(f"{_badge(v)} {n}" for v, n in checks.items())) if checks else ""
    parts = [f"<h2>Campaign {e(campaign)}: our results against Sano (2014), point by point</h2>",
             f"<p class='summary'><b>{sum(c.values())} claims of the paper</b>: {summary}{check_text}</p>",
             "<h3>At a glance</h3><ul>" + "".join(f"<li>{e(x)}</li>" for x in findings(df)) + "</ul>",
             f"<p>{e(description)}</p>" if description else "",
             "<p>Every verdict is computed from this campaign's results by the rule in its row "
             "(analysis/verdicts.py); nothing is fitted or tuned toward the paper. Units: m = d = g = 1; "
             "lengths in bead diameters d, ω in √(g/d), β in 1/d. Errors are 1σ (fit residuals and 10 blocks "
             "of the window in quadrature).</p>",
             f"<p>Files named on this page are in the campaign's results folder (results/{e(campaign)}/); "
             "the links go to the figures below.</p>",
             "<p>Contents: <a href='#claims'>claim by claim</a> · <a href='#atlas'>regime atlas</a> · "
             "<a href='#crosscheck'>LAMMPS against the reference</a> · <a href='#figures'>key figures</a> · "
             "<a href='#scenes'>scenes</a></p>",
             "<h3 id='claims'>Claim by claim</h3>" + _claims_table(df, figures),
             _atlas_section(atlas, crit), _crosscheck_section(crosscheck), _figures_section(figures),
             _scenes_section(scenes)]
    return ("<!DOCTYPE html><html><head><meta charset='utf-8'><title>Comparison with the paper</title>"
            f"<style>{STYLE}</style></head><body>" + "\n".join(p for p in parts if p) + "</body></html>\n")


def write_html(path, df, **kw) -> None:
    """Write comparison.html (render_html) atomically."""
    write_text_atomic(path, render_html(df, **kw))


# --------------------------------------------------------------------------- generated blocks


#: where the blocks of ``readme_blocks`` live: the findings on the README's first screen, the
#: claim-by-claim results on the documentation page of the model against the paper
PAGES = ("README.md", "docs/paper/findings.md")


def readme_blocks(results_dir) -> dict[str, str]:
    """The README's generated blocks from a campaign's results folder: ``findings`` (the first
    screen) and ``results`` (the section "What the model gives, against the paper")."""
    import pandas as pd

    root = Path(results_dir)
    df = read_table(root / "comparison.csv")
    maps = [read_table(p) for p in sorted((root / "figures").glob("beta_map_*.csv"))]
    cells = pd.concat([m for m in maps if len(m)], ignore_index=True) if any(len(m) for m in maps) else None
    found = findings(df)
    lines = [f"From the default campaign (`{root}`): {found[0][0].lower() + found[0][1:]}", ""]
    for _, r in df.iterrows():
        lines.append(f"- **{F.verdict_word(r['verdict'])}**: {r['claim']}. Ours: {r['ours']}.")
    where = exponential_where(cells)
    ans = atlas_answer(read_table(root / "figures" / "regime_atlas.csv"))
    extra = [where] if where else []
    for (w, a), v in ans.items():
        extra.append(f"Regime atlas at ω = {F.short(w)}, a = {F.short(a)}: the two-part column (solid-like below, "
                     "dilated above) " + (f"first appears at N(1 − e) = {F.num(v['first_yes'])}"
                                          + ("" if v["clean"] else ", not as a clean threshold")
                                          if v["n_yes"] else f"appears in none of the {v['n']} scenes") + ".")
    lines += [""] + [f"- {x}" for x in extra] if extra else []
    return {"findings": "\n".join(f"- {x}" for x in found[1:5]), "results": "\n".join(lines)}


def build_parser() -> argparse.ArgumentParser:
    """The command line of ``python -m analysis.report`` (the documentation renders it too)."""
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.report",
                                 description="Write or check the blocks of the README and the documentation "
                                             "generated from a results folder.")
    sub = ap.add_subparsers(dest="command", required=True)
    rd = sub.add_parser("readme", help="write (or --check) the generated blocks of the README and the docs")
    rd.add_argument("--results", default="results/default", help="campaign results folder (default: %(default)s)")
    rd.add_argument("--readme", nargs="+", metavar="PAGE",
                    help="the pages holding the blocks (default: " + " ".join(PAGES) + ")")
    rd.add_argument("--check", action="store_true", help="only check; exit 1 when a page differs")
    return ap


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    if not (Path(args.results) / "comparison.csv").exists():
        print(f"analysis.report: no {Path(args.results) / 'comparison.csv'}: run the campaign first", file=sys.stderr)
        return 2
    pages = args.readme or list(PAGES)
    blocks = {name: (BEGIN.format(name=name), END.format(name=name), body)
              for name, body in readme_blocks(args.results).items()}
    try:
        changed = update_blocks(pages, blocks, check=args.check)
    except (ValueError, OSError) as exc:
        print(f"analysis.report: {exc}", file=sys.stderr)
        return 2
    names = ", ".join(str(p) for p in pages)
    if args.check:
        if changed:
            print(f"{', '.join(str(p) for p in changed)}: generated blocks differ from {args.results}; refresh "
                  f"them with `python -m analysis.report readme --results {args.results}`")
            return 1
        print(f"{names}: generated blocks agree with {args.results}/comparison.csv")
        return 0
    print(f"{names}: generated blocks {'updated in ' + ', '.join(str(p) for p in changed) if changed else 'unchanged'}"
          f" from {args.results}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
