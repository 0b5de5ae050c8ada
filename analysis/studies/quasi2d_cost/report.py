r"""The accuracy–cost ladder's table and its Pareto figure, from the committed rung summaries.

Nothing is run.  Rows (:func:`ladder_rows`): every rung under ``studies/quasi2d_cost/rungs`` and
the first study's cells it is compared with (its references, and at ω = 1 the committed kn × 10
and dt / 2 cells, themselves compared with the reference).  Per row: λ ± error, the S(q) peak
power ± error, the pattern by both rules, CPU and wall seconds, and the verdicts of
:func:`analysis.studies.quasi2d_cost.plan.accuracy`.  A **setting** (the knobs a rung changed) is accurate when
it is accurate at every ripple point of the ladder (:data:`~analysis.studies.quasi2d_cost.plan.RIPPLE_POINTS`).

The first study's cells recorded no CPU time: their cost is their wall time on one rank (an upper
bound of the CPU time; the machine was shared), marked so in the table and in the figure.

Figure (:func:`pareto_figure`): relative λ error |λ − λ_ref| / λ_ref against CPU seconds per
cell, one panel per ripple point, the conventions of the 1D accuracy study's Pareto plots
(:mod:`analysis.studies.accuracy.pareto`: decade axes, the error-0 strip, the Pareto front as a step
line, labels placed clear of the markers); filled markers are accurate settings, hollow ones are
not, the star is the reference (error 0 by definition), the dotted line the 2σ tolerance.
"""

from __future__ import annotations

import math
from pathlib import Path

from analysis.studies.quasi2d_cost.plan import (CHECK_POINTS, EXTRA_REFERENCES, REFERENCES, RIPPLE_POINTS, RUNGS, accuracy,
                   load_cell)


def setting_label(s: dict) -> str:
    """The knobs a rung changed, e.g. ``dt_fraction 15`` or ``kn 3000, dt_fraction 15``."""
    rung = s.get("rung") or {}
    knobs = {**(rung.get("physics") or {}), **(rung.get("performance") or {})}
    if not rung:
        ch = (s.get("params") or {}).get("changed") or []
        knobs = {k: s["params"][k] for k in ch}
    if not knobs:
        return "first study (kn 1e4, dt_fraction 50)"
    return ", ".join(f"{k} {v:g}" if isinstance(v, (int, float)) else f"{k} {v}"
                     for k, v in sorted(knobs.items()))


def _row(cell: dict, ref: dict | None, base: str, is_ref: bool) -> dict:
    s = cell["summary"]
    cost = s.get("cost") or {}
    cpu = cost.get("cpu_seconds")
    acc = accuracy(cell, ref) if (ref is not None and not is_ref) else {}
    lam, lref = cell.get("lambda_measured"), (ref or {}).get("lambda_measured")
    err = abs(lam - lref) / lref if lam is not None and lref else None
    return {"id": cell["id"], "base": base, "setting": setting_label(s), "status": cell["status"],
            "reason": cell.get("reason") or "", "lambda": lam,
            "lambda_err": cell.get("lambda_measured_err"), "mode": cell.get("mode"),
            "peak_power": cell.get("peak_power"), "peak_power_err": cell.get("peak_power_err"),
            "pattern": cell.get("pattern"), "pattern_band": cell.get("pattern_band"),
            "cpu_seconds": cpu if cpu is not None else cost.get("wall_seconds"),
            "cpu_measured": cpu is not None, "wall_seconds": cost.get("wall_seconds"),
            "load": cost.get("load_before"), "lambda_rel_err": 0.0 if is_ref else err,
            "tolerance": (2.0 * math.hypot(cell.get("lambda_measured_err") or 0.0,
                                           (ref or {}).get("lambda_measured_err") or 0.0) / lref
                          if lref and not is_ref else None),
            "is_reference": is_ref, "accurate": None if is_ref else acc.get("accurate"),
            "why": acc.get("why", ""), "lambda_verdict": acc.get("lambda_verdict"),
            "peak_verdict": acc.get("peak_verdict"), "settings": s.get("settings")}


def ladder_rows(rungs: str | Path = RUNGS, references: str | Path = REFERENCES) -> list[dict]:
    """The rows of the module docstring, references first, then rungs by point and CPU time."""
    refs = {b: load_cell(Path(references) / b) for b in RIPPLE_POINTS + CHECK_POINTS}
    used = {((load_cell(d.parent) or {}).get("summary") or {}).get("rung", {}).get("base")
            for d in Path(rungs).glob("*/summary.json")}
    rows = [_row(c, c, b, True) for b, c in refs.items()
            if c is not None and (b in RIPPLE_POINTS or b in used)]
    for extra in EXTRA_REFERENCES:
        c = load_cell(Path(references) / extra)
        base = extra.split("_kn")[0].split("_dt_fraction")[0]
        if c is not None and refs.get(base) is not None:
            rows.append(_row(c, refs[base], base, False))
    for d in sorted(Path(rungs).glob("*/summary.json")):
        c = load_cell(d.parent)
        base = ((c or {}).get("summary") or {}).get("rung", {}).get("base")
        if c is None or base not in refs or refs[base] is None:
            continue
        rows.append(_row(c, refs[base], base, False))
    return sorted(rows, key=lambda r: (not r["is_reference"], r["base"],
                                       r["cpu_seconds"] or math.inf))


def settings_verdicts(rows: list[dict]) -> dict[str, dict]:
    """setting -> {accurate (at every ripple point), cpu_seconds per point, missing points}."""
    out: dict[str, dict] = {}
    for r in rows:
        if r["is_reference"] or r["base"] not in RIPPLE_POINTS:
            continue
        v = out.setdefault(r["setting"], {"accurate": True, "cpu": {}, "points": set()})
        v["points"].add(r["base"])
        v["cpu"][r["base"]] = r["cpu_seconds"]
        v["accurate"] = v["accurate"] and bool(r["accurate"])
    for v in out.values():
        v["missing"] = sorted(set(RIPPLE_POINTS) - v["points"])
        v["failed_somewhere"] = not v["accurate"]
        v["accurate"] = v["accurate"] and not v["missing"]
        v["points"] = sorted(v["points"])
    return out


def _point_of(base: str) -> str:
    """The point without its seed: N10_w1_G3_W190_s2 -> N10_w1_G3_W190."""
    return base.rsplit("_s", 1)[0]


def seed_pooled(rows: list[dict], setting: str) -> list[dict]:
    """Per point with two or more seeds at ``setting`` and at the first study's settings: the
    mean over seeds of λ and of the S(q) peak power, with the standard error of the mean over
    seeds (the cell-to-cell scatter, which a single cell's block error does not contain), and
    the study's 2σ verdict between the two means."""
    import numpy as np

    from analysis.studies.dispersion1.rules import verdict

    groups: dict = {}
    for r in rows:
        if r["status"] != "ok":
            continue
        key = "reference" if r["is_reference"] else r["setting"]
        if key in ("reference", setting):
            groups.setdefault(_point_of(r["base"]), {}).setdefault(key, []).append(r)
    out = []
    for point, g in sorted(groups.items()):
        if len(g.get("reference", [])) < 2 or len(g.get(setting, [])) < 2:
            continue
        row = {"point": point, "seeds": len(g[setting])}
        for q in ("lambda", "peak_power"):
            ms = []
            for key in ("reference", setting):
                v = np.array([r[q] for r in g[key] if r[q] is not None], dtype=float)
                ms.append((float(v.mean()), float(v.std(ddof=1) / np.sqrt(v.size)))
                          if v.size > 1 else (None, None))
            row[q] = ms
            row[f"{q}_verdict"] = (verdict(ms[0][0], ms[0][1], ms[1][0], ms[1][1])
                                   if ms[0][0] is not None and ms[1][0] is not None else "–")
        out.append(row)
    return out


def _fmt(v, e=None, digits=3) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "–"
    return f"{v:.{digits}g} ± {e:.2g}" if e else f"{v:.{digits}g}"


def table_markdown(rows: list[dict]) -> str:
    """The ladder table (Markdown): one line per cell, then one line per setting."""
    head = ("| point | setting | λ (d) | mode | S(q) peak power (d²) | pattern (rule 1 / rule 2) "
            "| CPU s | wall s | load | accurate |")
    lines = [head, "|" + "---|" * 10]
    checks = [r for r in rows if r["base"] in CHECK_POINTS]
    for r in [r for r in rows if r["base"] not in CHECK_POINTS] + (
            [None] + checks if checks else []):
        if r is None:  # the chosen default on the first study's other cells
            lines += ["", "The chosen default on other cells of the first study (a second seed, "
                      "a point without ripple), each against the first study's cell:", "",
                      head, "|" + "---|" * 10]
            continue
        if r["status"] != "ok":
            why = r["reason"].split(" (log:")[0].split("LAMMPS failed: ")[-1]
            acc = "**failed**: " + why.replace("|", "/")
        elif r["is_reference"]:
            acc = "reference"
        else:
            acc = "yes" if r["accurate"] else f"**no** ({r['why']})"
        cpu = _fmt(r["cpu_seconds"], digits=4) + ("" if r["cpu_measured"] else " (wall)")
        lines.append(
            f"| {r['base']} | {r['setting']} | {_fmt(r['lambda'], r['lambda_err'])} | "
            f"{r['mode'] or '–'} | {_fmt(r['peak_power'], r['peak_power_err'])} | "
            f"{r['pattern'] or '–'} / {r['pattern_band'] or '–'} | {cpu} | "
            f"{_fmt(r['wall_seconds'], digits=4)} | {r['load'] or '–'} | {acc} |")
    pooled = [(name, seed_pooled(rows, name)) for name in
              sorted({r["setting"] for r in rows if r["base"] in CHECK_POINTS})]
    for name, pr in pooled:
        if not pr:
            continue
        lines += ["", f"Seeds pooled (mean over seeds ± its standard error, the seed-to-seed "
                  f"scatter included), first study against {name}:", "",
                  "| point | seeds | λ (d) | S(q) peak power (d²) |", "|---|---|---|---|"]
        for x in pr:
            cells = [f"{_fmt(*x[q][0])} vs {_fmt(*x[q][1])}: {x[q + '_verdict']}"
                     for q in ("lambda", "peak_power")]
            lines.append(f"| {x['point']} | {x['seeds']} | {cells[0]} | {cells[1]} |")
    lines += ["", "| setting | accurate at both ripple points | CPU s per cell (ω = 0.8 / ω = 1) |",
              "|---|---|---|"]
    for name, v in settings_verdicts(rows).items():
        acc = "yes" if v["accurate"] else "no" if v["failed_somewhere"] else (
            "accurate where run; not run at " + ", ".join(v["missing"]))
        cpu = " / ".join(_fmt(v["cpu"].get(b), digits=4) for b in RIPPLE_POINTS)
        lines.append(f"| {name} | {acc} | {cpu} |")
    return "\n".join(lines) + "\n"


def pareto_figure(rows: list[dict], path: str | Path) -> Path:
    """The figure of the module docstring, written through :func:`analysis.io.save_figure`."""
    from analysis.io import save_figure

    out = Path(path)
    save_figure(out, build_pareto(rows))
    return out


def build_pareto(rows: list[dict]):
    """The matplotlib figure of :func:`pareto_figure`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from analysis.studies.accuracy.convergence import pareto_front
    from analysis.studies.accuracy.pareto import decades, place_label, log_axes

    fig, axes = plt.subplots(1, len(RIPPLE_POINTS), figsize=(11, 4.6))
    ok = [r for r in rows if r["status"] == "ok" and r["cpu_seconds"] and r["base"] in RIPPLE_POINTS]
    failed = [r for r in rows if r["status"] != "ok" and r["cpu_seconds"]
              and r["base"] in RIPPLE_POINTS]
    costs = [r["cpu_seconds"] for r in ok + failed]
    xlim = decades(min(costs) / 1.5, max(costs) * 1.5) if costs else (10.0, 1e4)
    for ax, base in zip(np.atleast_1d(axes), RIPPLE_POINTS):
        sel = [r for r in ok if r["base"] == base]
        errs = [r["lambda_rel_err"] for r in sel if r["lambda_rel_err"]]
        tols = [r["tolerance"] for r in sel if r["tolerance"]]
        lo, hi = decades(min(errs + tols + [0.01]), max(errs + tols + [0.1]))
        zero = lo / 5.0
        y = [r["lambda_rel_err"] if r["lambda_rel_err"] else zero for r in sel]
        x = [r["cpu_seconds"] for r in sel]
        ax.axhspan(lo / 12.0, lo / 2.2, color="0.93", zorder=0, lw=0)
        for r, xi, yi in zip(sel, x, y):
            if r["is_reference"]:
                ax.scatter(xi, yi, marker="*", s=170, color="tab:blue", edgecolors="k",
                           linewidths=0.5, zorder=4)
            else:
                face = "tab:green" if r["accurate"] else "none"
                ax.scatter(xi, yi, marker="o" if r["cpu_measured"] else "s", s=45,
                           facecolors=face, edgecolors="tab:green" if r["accurate"] else "tab:red",
                           linewidths=1.2, zorder=3)
        mask = pareto_front(np.array(x, dtype=float), np.array(
            [r["lambda_rel_err"] if not r["is_reference"] else np.nan for r in sel], dtype=float))
        front = sorted((xi, yi) for xi, yi, m in zip(x, y, mask) if m)
        if front:
            ax.step([f[0] for f in front], [f[1] for f in front], where="post", color="k",
                    lw=0.8, alpha=0.6, zorder=2)
        if tols:
            ax.axhline(float(np.median(tols)), color="tab:red", ls=":", lw=1.2)
        log_axes(ax, xlim, lo, hi, zero)
        for r in [r for r in failed if r["base"] == base]:  # a failed cell: a cross at the top
            ax.scatter(r["cpu_seconds"], hi / 1.6, marker="x", s=50, color="tab:red", zorder=3)
            x.append(r["cpu_seconds"])
            y.append(hi / 1.6)
            sel.append({**r, "setting": r["setting"] + " (failed)"})
        ax.set_xlabel("CPU seconds per cell (squares: wall s, CPU not recorded)")
        ax.set_ylabel(r"$|\lambda - \lambda_\mathrm{ref}|\,/\,\lambda_\mathrm{ref}$")
        ax.set_title(base.replace("_", " "), fontsize=9)
        ax.grid(True, which="major", alpha=0.25)
        fig.canvas.draw()
        r_ = fig.canvas.get_renderer()
        placed: list = []
        avoid = []
        for xi, yi in zip(x, y):
            px, py = ax.transData.transform((xi, yi))
            avoid.append((px - 5, py - 5, px + 5, py + 5))
        for r, xi, yi in zip(sel, x, y):
            txt = "reference (wall s)" if r["is_reference"] else r["setting"]
            place_label(ax, r_, xi, yi, txt, "k", avoid, placed)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], marker="*", ls="", color="tab:blue", markersize=11,
                      label="reference (first study; error 0)"),
               Line2D([], [], marker="o", ls="", color="tab:green", label="accurate (2σ rule, pattern)"),
               Line2D([], [], marker="o", ls="", markerfacecolor="none", color="tab:red",
                      label="not accurate"),
               Line2D([], [], marker="x", ls="", color="tab:red", label="failed (at the top)"),
               Line2D([], [], color="k", lw=0.8, alpha=0.6, label="Pareto front"),
               Line2D([], [], color="tab:red", ls=":", lw=1.2, label="2σ tolerance (median)"),
               Line2D([], [], color="0.85", lw=6, label="error 0")]
    fig.legend(handles=handles, loc="lower center", ncol=7, fontsize=7, frameon=False)
    fig.suptitle("Quasi-2D cell: λ error against CPU time per cell (one knob at a time)",
                 fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 0.95))
    return fig


# --------------------------------------------------------------------------- profile and perf


def profile_markdown(prof: dict) -> str:
    """The profile split (CPU seconds per section and share), the floor and cost per bead-step
    against the bead count, from ``studies/quasi2d_cost/profile.json``."""
    from analysis.studies.quasi2d_cost.profile import SECTIONS

    runs = prof["runs"]
    cell, lines = runs.get("cell"), []
    if cell:
        tot = cell["cpu_loop"]
        guards = None
        if "no_guards" in runs:
            guards = cell["section_cpu"]["Modify"] - runs["no_guards"]["section_cpu"]["Modify"]
        lines += [f"Profile of the cell (W = {cell['width']:g} d, {cell['nbeads']} beads, "
                  f"{prof['periods']:g} periods after settling, {cell['steps']} steps, kn = "
                  f"{cell['kn']:g}, dt_fraction = {cell['dt_fraction']:g}; load "
                  f"{cell['load_before']}): CPU seconds per section (LAMMPS `timer full`: each "
                  "section's time × its CPU use).", "",
                  "| section | CPU s | share |", "|---|---|---|"]
        for k in SECTIONS:
            v = cell["section_cpu"][k]
            lines.append(f"| {k} | {v:.3g} | {100 * v / tot:.1f} % |")
            if k == "Modify" and guards is not None:
                lines.append(f"| … of which the overlap guards (Modify − Modify without guards) | "
                             f"{guards:.3g} | {100 * guards / tot:.1f} % |")
                lines.append(f"| … the other fixes (integration, gravity, plate, side walls) | "
                             f"{v - guards:.3g} | {100 * (v - guards) / tot:.1f} % |")
        lines.append(f"| total (loop) | {tot:.3g} | 100 % |")
    fl = prof.get("fix_ladder")
    if fl:
        segs = fl["segments"]
        lines += ["", f"Modify per fix (the fix ladder: after settling, the floor, then the fixes "
                  f"added back one at a time, {fl['steps']} steps = one period each; load "
                  f"{fl['load_before']}): CPU seconds of Modify that each fix adds, per period.", "",
                  "| fix | Modify CPU s per period | CPU ns per bead-step |", "|---|---|---|"]
        per = fl["steps"] * fl["nbeads"]
        lines.append(f"| time integration (nve/sphere; the floor's Modify) | "
                     f"{segs[0]['modify_cpu']:.3g} | {segs[0]['modify_cpu'] / per * 1e9:.1f} |")
        for r in segs[1:]:
            lines.append(f"| {r['segment'].lstrip('+ ')} | {r['added_modify_cpu']:.3g} | "
                         f"{r['added_modify_cpu'] / per * 1e9:.1f} |")
    floor = runs.get("floor")
    if cell and floor:
        lines += ["", f"Floor (only the pair style and the time integration, same settled packing, "
                  f"same steps): {floor['cpu_per_bead_step'] * 1e9:.1f} ns CPU per bead-step "
                  f"(Pair {floor['section_cpu']['Pair']:.3g} s, Modify "
                  f"{floor['section_cpu']['Modify']:.3g} s); the cell: "
                  f"{cell['cpu_per_bead_step'] * 1e9:.1f} ns, "
                  f"{cell['cpu_per_bead_step'] / floor['cpu_per_bead_step']:.2f} × the floor."]
    widths = sorted((r for k, r in runs.items() if k == "cell" or k.startswith("width_")),
                    key=lambda r: r["nbeads"])
    if len(widths) > 1:
        lines += ["", "| W (d) | beads | CPU µs per step | CPU ns per bead-step | load |",
                  "|---|---|---|---|---|"]
        for r in widths:
            lines.append(f"| {r['width']:g} | {r['nbeads']} | {r['cpu_loop'] / r['steps'] * 1e6:.1f} "
                         f"| {r['cpu_per_bead_step'] * 1e9:.1f} | {r['load_before']} |")
    return "\n".join(lines) + "\n"


def perf_markdown(perf: dict) -> str:
    """The performance-only knobs: CPU seconds of each short cell against the baseline's (the
    settling and set-up are the same in every variant, so the difference is the plate-running
    loop's), the physics check, from ``studies/quasi2d_cost/perf.json``."""
    runs = perf["runs"]
    base = runs.get("baseline")
    if not base:
        return "No timing run yet.\n"
    sc = perf["scene"]
    lines = [f"Short cells of {perf['periods']:g} periods (W = {sc['width']:g} d, kn = "
             f"{sc['lammps']['kn']:g}, dt_fraction = {sc['lammps']['dt_fraction']:g}; baseline "
             f"knobs {perf.get('base') or 'the defaults of the time'}), one after the other in one "
             "run.", "",
             "| variant | CPU s | − baseline | wall s | physics | load |", "|---|---|---|---|---|---|"]
    b = base["cpu_seconds"]
    for name, r in runs.items():
        if r.get("status") == "failed":
            why = (r.get("note") or r["reason"]).replace("|", "/")
            lines.append(f"| {name} | – | – | – | **failed**: {why} | – |")
            continue
        if name == "2 cells side by side":
            per = r["cpu_seconds"] / r["cells"]
            lines.append(f"| {name} | {per:.3g} per cell | {per - b:+.3g} | {r['wall_seconds']:.3g} "
                         f"for {r['cells']} cells | independent cells | "
                         f"{r['runs'][0]['load_before']} |")
            continue
        chk = (r.get("check") or {}).get("verdict", "baseline")
        lines.append(f"| {name} | {r['cpu_seconds']:.3g} | {r['cpu_seconds'] - b:+.3g} | "
                     f"{r['wall_seconds']:.3g} | {chk} | {r['load_before']} |")
    return "\n".join(lines) + "\n"


BEGIN = "<!-- quasi2d-cost {name} BEGIN (generated: python -m analysis.quasi2d.cost_report) -->"
END = "<!-- quasi2d-cost {name} END -->"


def fill_blocks(text: str, blocks: dict[str, str]) -> str:
    """``text`` with each generated block ``name`` (between its BEGIN and END lines) replaced."""
    for name, body in blocks.items():
        b, e = BEGIN.format(name=name), END.format(name=name)
        if b not in text or e not in text:
            raise ValueError(f"no generated block {name!r} ({b} … {e})")
        i, j = text.index(b) + len(b), text.index(e)
        text = text[:i] + "\n" + body.rstrip("\n") + "\n" + text[j:]
    return text


def write_report(doc: str | Path = "docs/quasi2d/cost.md", figure: str | Path | None = None,
                 rungs: str | Path = RUNGS, study: str | Path = "studies/quasi2d_cost") -> dict:
    """Rebuild the figure and the generated blocks of the cost page from the committed files."""
    import json

    from analysis.io import write_text_atomic

    rows = ladder_rows(rungs)
    figure = Path(figure) if figure else Path(doc).with_name("cost_pareto.png")
    pareto_figure(rows, figure)
    blocks = {"ladder": table_markdown(rows)}
    for name, fn in (("profile", profile_markdown), ("perf", perf_markdown)):
        path = Path(study) / f"{name}.json"
        if path.exists():
            blocks[name] = fn(json.loads(path.read_text()))
    doc = Path(doc)
    if doc.exists():
        write_text_atomic(doc, fill_blocks(doc.read_text(), blocks))
    return {"rows": rows, "figure": figure, "blocks": blocks}


def main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.quasi2d.cost_report", description=(
        "The cost page's tables and the Pareto figure from the committed summaries (runs "
        "nothing)."))
    ap.add_argument("--doc", default="docs/quasi2d/cost.md")
    ap.add_argument("--rungs", default=RUNGS)
    args = ap.parse_args(argv)
    out = write_report(args.doc, rungs=args.rungs)
    for name, v in settings_verdicts(out["rows"]).items():
        word = "accurate" if v["accurate"] else "not accurate" if v["failed_somewhere"] else \
            "accurate where run"
        print(f"{name}: {word}" + (f" (not run at {', '.join(v['missing'])})" if v["missing"] else ""))
    print(f"wrote {out['figure']} and the generated blocks of {args.doc}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
