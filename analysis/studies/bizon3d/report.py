r"""The 3D study's generated text (issue 33): the benchmark's cases with this project's patterns,
from the committed cells alone.

A committed cell is ``studies/bizon3d/cells/<id>/`` with ``summary.json`` and ``surface.npz``
(published by ``python -m analysis.publish --study bizon3d``).  Each cell's verdict input is
:func:`analysis.studies.bizon3d.rules.settle` on its stored surface (the rule committed before
the first cell: blocks of 32 periods, settled after 3 agreeing blocks, measured on the stable
run); the case verdicts are :func:`~analysis.studies.bizon3d.rules.case_verdict` over the seeds
that have run.  Nothing is typed: a case without a committed cell says so.

    python -m analysis.studies.bizon3d report            # write the blocks of docs/layer3d/ and README.md
    python -m analysis.studies.bizon3d report --check    # exit 1 when a block differs

Pure Python (reads the committed files, bounded; writes only the pages through
:mod:`analysis.blocks`).
"""

from __future__ import annotations

import math
from pathlib import Path

from analysis import blocks
from analysis.studyfiles import read_json_object

from . import benchmark, plan, rules

CELLS = plan.STUDY_DIR / "cells"
DOCS = Path(__file__).resolve().parents[3] / "docs" / "layer3d"
README = Path(__file__).resolve().parents[3] / "README.md"
#: largest committed surface read (the publisher's budget is 5 MB per file)
MAX_SURFACE_BYTES = 8 * 2**20
#: seeds of a benchmark case in the plan (``<case>_s<seed>``)
SEEDS = (1, 2)


def _case_id(c: benchmark.Case, seed: int) -> str:
    return f"{c.name.replace('/', '')}_s{seed}"


def load_cell(cell_id: str, cells: Path | None = None) -> dict | None:
    """A committed cell: its summary, its stored surface's shape facts and the settling rule's
    result on it; None when the cell has not been committed."""
    from analysis.cells.layer3d.runner import load_surface

    d = Path(CELLS if cells is None else cells) / cell_id
    if not (d / "summary.json").is_file():
        return None
    s = read_json_object(d / "summary.json", f"the 3D cell {cell_id}'s summary")
    surf = d / "surface.npz"
    if not surf.is_file():
        raise ValueError(f"{d}: summary.json without surface.npz (a partial publish)")
    if surf.stat().st_size > MAX_SURFACE_BYTES:
        raise ValueError(f"{surf}: {surf.stat().st_size} bytes, more than {MAX_SURFACE_BYTES}")
    st = load_surface(surf)
    spp = int(st["samples_per_period"])
    h = st["h"]
    settled = rules.settle(h, spp, float(st["Lx"]), float(st["Ly"]))
    return {"id": cell_id, "summary": s, "settle": settled, "periods": h.shape[0] // spp,
            "cpu_h": float(s["cost"]["cpu_seconds"]) / 3600.0}


def load_all(cells: Path | None = None) -> dict[str, dict]:
    """Every committed cell of the plan, by id (cells not yet run are absent)."""
    out = {}
    for e in plan.layer_cells():
        c = load_cell(e["id"], cells)
        if c is not None:
            out[e["id"]] = c
    return out


def _lam(r: dict | None) -> str:
    if not r or r.get("lambda") is None:
        return "—"
    err = r.get("lambda_err")
    return f"{r['lambda']:.1f}" if err is None or not math.isfinite(err) else f"{r['lambda']:.1f} ± {err:.1f}"


def _seed_text(cell: dict) -> str:
    st = cell["settle"]
    m = st["measured"] if st["settled"] else st["last_block"]
    tag = (f"settled from period {st['settled_from']}" if st["settled"]
           else f"not settled ({st['stable_blocks']} of {rules.SETTLE_BLOCKS} blocks)")
    return f"{m['pattern']}, {m['period'] or 'no period'}, λ {_lam(m)} ({tag})"


def case_rows(loaded: dict[str, dict]) -> list[dict]:
    """One row per benchmark case: the paper's pattern, the committed seeds and the verdict."""
    rows = []
    for c in benchmark.CASES:
        seeds = [loaded[i] for i in (_case_id(c, s) for s in SEEDS) if i in loaded]
        row = {"case": c, "seeds": seeds, "verdict": None}
        if seeds:
            row["verdict"] = rules.case_verdict([s["settle"] for s in seeds], c)
        rows.append(row)
    return rows


def cases_markdown(rows: list[dict]) -> str:
    lines = ["| case | Γ | f* | Bizon et al.: pattern, λ (d) | seeds run | this project: pattern, period, λ (d) | verdict |",
             "|---|---:|---:|---|---:|---|---|"]
    for r in rows:
        c = r["case"]
        paper = f"{c.pattern}, {c.period}, {c.wavelength:.3g}"
        if not r["seeds"]:
            lines.append(f"| {c.name} | {c.gamma:g} | {c.fstar:.2f} | {paper} | 0 | not run yet | — |")
            continue
        v = r["verdict"]
        if v.get("pooled"):
            ours = f"{v['pattern']}, {v['period']}, {_lam(v['pooled'])} (seeds pooled)"
        else:
            ours = "; ".join(f"s{s['summary'].get('scene', {}).get('seed', '?')}: {_seed_text(s)}" for s in r["seeds"])
        lines.append(f"| {c.name} | {c.gamma:g} | {c.fstar:.2f} | {paper} | {len(r['seeds'])} | {ours} | "
                     f"**{v['verdict']}** |")
    lines.append("")
    lines.append("λ ± its 1σ error (the detector's, with its degrees of freedom); a case's verdict "
                 "needs every run seed settled (rules: docs/layer3d/detector.md). Bizon et al.'s λ is "
                 "read as 100 d / n in their 100 d box.")
    return "\n".join(lines)


def status_line(loaded: dict[str, dict]) -> str:
    n = len(plan.layer_cells())
    if not loaded:
        return f"**Status: 0 of {n} plan cells committed.**"
    spent = sum(c["cpu_h"] for c in loaded.values())
    ids = ", ".join(sorted(loaded))
    return (f"**Status: {len(loaded)} of {n} plan cells committed ({ids}); "
            f"{spent:.1f} CPU h measured.**")


def _shown(cell: dict) -> dict:
    st = cell["settle"]
    return st["measured"] if st["settled"] else st["last_block"]


def cell_points(loaded: dict[str, dict]) -> list[dict]:
    """Every committed cell as a point of the pattern diagram: f*, Γ and what it shows."""
    out = []
    for cid, cell in loaded.items():
        p = cell["summary"].get("params") or {}
        m = _shown(cell)
        out.append({"id": cid, "fstar": p.get("f_star"), "gamma": p.get("Gamma"), "pattern": m["pattern"],
                    "period": m["period"], "settled": cell["settle"]["settled"]})
    return out


def drift(cell: dict) -> dict | None:
    """**Post hoc** (written after the first committed cell, whose blocks' λ rose from 13.5 to
    16.9 d while the settling rule called it settled): the trend of λ over the stable run's
    blocks, an ordinary least-squares slope per 100 periods with its error from the residual
    scatter (n − 2 dof, so the blocks' own errors, at about one degree of freedom each, do not
    enter), and whether it is significant (:func:`analysis.inference.significant`, 2σ).
    None when the cell is not settled or fewer than 3 stable blocks have a λ."""
    import numpy as np

    from analysis import inference

    st = cell["settle"]
    if not st["settled"]:
        return None
    bl = [b for b in st["blocks"][-st["stable_blocks"]:] if b["lambda"] is not None]
    if len(bl) < 3:
        return None
    t = np.array([(b["start"] + b["end"]) / 2.0 for b in bl]) / 100.0
    y = np.array([b["lambda"] for b in bl])
    A = np.vstack([np.ones_like(t), t]).T
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    dof = len(y) - 2
    resid = y - A @ coef
    s2 = float(resid @ resid) / dof if dof > 0 else math.inf
    cov = s2 * np.linalg.inv(A.T @ A)
    slope, err = float(coef[1]), float(math.sqrt(cov[1, 1]))
    return {"slope": slope, "err": err, "dof": dof, "first": float(y[0]), "last": float(y[-1]),
            "n_blocks": len(y), "significant": bool(inference.significant(abs(slope), err, dof))}


def _drift_text(d: dict | None) -> str:
    if d is None:
        return "—"
    word = "drifts" if d["significant"] else "no significant drift"
    return (f"{d['first']:.1f} → {d['last']:.1f} d over {d['n_blocks']} blocks: {d['slope']:+.2f} ± {d['err']:.2f} d "
            f"per 100 periods ({word})")


def dispersion_points(loaded: dict[str, dict]) -> list[dict]:
    """The plan's dispersion cells (Γ = 3, boxes for λ to 5 %) that have been committed, judged by
    :func:`~analysis.studies.bizon3d.rules.dispersion_point`."""
    out = []
    for e in plan.layer_cells():
        if not e["id"].startswith("disp_") or e["id"] not in loaded:
            continue
        cell = loaded[e["id"]]
        fstar = float(cell["summary"]["params"]["f_star"])
        pt = rules.dispersion_point(fstar, cell["settle"])
        pt.update(id=e["id"], box=e.get("Lx", benchmark.BOX), settled_from=cell["settle"]["settled_from"],
                  periods=cell["periods"], drift=drift(cell))
        out.append(pt)
    return out


def dispersion_markdown(points: list[dict]) -> str:
    n_plan = sum(1 for e in plan.layer_cells() if e["id"].startswith("disp_"))
    lines = ["| cell | f* | box (d) | settled (periods) | pattern | λ(exp) (d) | λ (d) | λ / λ(exp) | verdict | λ per block, post hoc |",
             "|---|---:|---:|---|---|---:|---:|---:|---|---|"]
    for p in points:
        ratio = (f"{p['ratio']:.3f} ± {p['ratio_err']:.3f}" if p.get("counts") else "—")
        settled = ("no" if p.get("settled_from") is None else f"from {p['settled_from']} of {p['periods']}")
        shown = f"{p['pattern']}, {p['period']}" if p.get("pattern") else "—"
        lines.append(f"| {p['id']} | {p['fstar']:.2f} | {p['box']:g} | {settled} | {shown} | {p['lambda_exp']:.2f} | "
                     f"{_lam(p)} | {ratio} | {p['verdict']} | {_drift_text(p.get('drift'))} |")
    v = rules.dispersion_verdict(points)
    lines = lines if points else []
    lines.append("")
    if "ratio" in v:
        tail = f": pooled λ / λ(exp) = {v['ratio']:.3f} ± {v['ratio_err']:.3f}"
    else:
        tail = ""
    lines.append(f"{len(points)} of the plan's {n_plan} dispersion cells committed. Verdict: "
                 f"**{v['verdict']}**{tail}.")
    if points:
        lines.append("")
        lines.append("*Post hoc* (not a rule of the verdicts above; added after the first cell): the last "
                     "column is the trend of λ over the blocks of 32 periods that the settling rule called "
                     "stable, a least-squares slope with its error from the blocks' scatter. A significant "
                     "drift means the pattern is still coarsening or refining: its λ is then a time average, "
                     "and its error understates how far λ moves within the run.")
    return "\n".join(lines)


def surfaces_markdown(loaded: dict[str, dict]) -> str:
    """A picture per committed cell (copied next to the page by the write mode), beside the
    paper's description of its case."""
    if not loaded:
        return "No cell committed yet."
    out = []
    by_id = {_case_id(c, s): c for c in benchmark.CASES for s in SEEDS}
    for cid in sorted(loaded):
        c = by_id.get(cid)
        m = _shown(loaded[cid])
        paper = (f"Bizon et al., case {c.name}: {c.pattern}, {c.period}, λ = {c.wavelength:.3g} d"
                 if c else "a dispersion cell (no panel of Bizon et al.)")
        out.append(f"```{{figure}} figures/{cid}_surface.png\n:width: 90%\n\n{cid}: {m['pattern']}, "
                   f"{m['period'] or 'no period'}, λ {_lam(m)} d. {paper}.\n```")
    return "\n\n".join(out)


def findings_markdown(loaded: dict[str, dict]) -> str:
    """The README's lines on the 3D study (generated like the page)."""
    n = len(plan.layer_cells())
    rows = [r for r in case_rows(loaded) if r["seeds"]]
    cases = "; ".join(f"case {r['case'].name} ({r['case'].pattern}, {r['case'].period}): "
                      f"{r['verdict']['verdict']}" for r in rows) or "no benchmark case has run yet"
    pts = dispersion_points(loaded)
    disp = "; ".join(f"f* = {p['fstar']:.2f}: λ = {_lam(p)} d against {p['lambda_exp']:.1f} d "
                     f"({p['verdict']}" + (f"; post hoc, λ still drifts {p['drift']['slope']:+.1f} ± "
                                           f"{p['drift']['err']:.1f} d per 100 periods)"
                                           if p.get("drift") and p["drift"]["significant"] else ")")
                     for p in pts) or "no point yet"
    return (f"- The 3D layer against Bizon et al. 1998 ([page](docs/layer3d/patterns.md)): {len(loaded)} of "
            f"{n} planned cells committed, judged by rules fixed before the first cell. Benchmark: {cases}.\n"
            f"- The 3D dispersion at Γ = 3 (boxes for λ to 5 %): {disp}; "
            f"{rules.dispersion_verdict(pts)['verdict']}.")


def page_blocks(loaded: dict[str, dict] | None = None) -> dict:
    loaded = load_all() if loaded is None else loaded
    rows = case_rows(loaded)
    out = {}
    for name, body in (("bizon3d-status", status_line(loaded)), ("bizon3d-cases", cases_markdown(rows)),
                       ("bizon3d-dispersion", dispersion_markdown(dispersion_points(loaded))),
                       ("bizon3d-surfaces", surfaces_markdown(loaded)),
                       ("bizon3d-findings", findings_markdown(loaded))):
        out[name] = (f"<!-- {name}:begin -->", f"<!-- {name}:end -->", body)
    return out


def draw(loaded: dict[str, dict], figures: Path) -> list[Path]:
    """The page's figures (write mode only): the pattern diagram, the dispersion, each cell's
    surface picture copied next to the page."""
    from analysis.io import write_bytes_atomic
    from analysis.plots import bizon3d as figs

    figures = Path(figures)
    cases = [c.as_dict() | {"name": c.name} for c in benchmark.CASES]
    out = [figures / "pattern_diagram.png", figures / "dispersion.png"]
    figs.pattern_diagram(cases, cell_points(loaded), out[0])
    figs.dispersion(dispersion_points(loaded), benchmark.H, out[1], cases)
    for cid in loaded:
        src = CELLS / cid / "surface.png"
        if src.is_file():
            write_bytes_atomic(figures / f"{cid}_surface.png", src.read_bytes())
            out.append(figures / f"{cid}_surface.png")
    return out


def main(argv=None) -> int:
    import argparse
    import sys

    p = argparse.ArgumentParser(prog="python -m analysis.studies.bizon3d report", allow_abbrev=False,
                                description="the 3D study's generated blocks, from its committed cells")
    p.add_argument("--check", action="store_true", help="only compare; exit 1 when a block differs")
    a = p.parse_args(argv)
    try:
        loaded = load_all()
        bl = page_blocks(loaded)
        bl["bizon3d-plan"] = ("<!-- bizon3d-plan:begin -->", "<!-- bizon3d-plan:end -->", plan.table_markdown())
        changed = blocks.update_blocks(sorted(DOCS.glob("*.md")) + [README], bl, check=a.check)
        if not a.check:
            draw(loaded, DOCS / "figures")
    except (OSError, ValueError) as exc:
        print(f"python -m analysis.studies.bizon3d report: {exc}", file=sys.stderr)
        return 2
    for path in changed:
        print(f"{path}: {'differs from the committed cells' if a.check else 'updated'}",
              file=sys.stderr if a.check else sys.stdout)
    return 1 if (a.check and changed) else 0
