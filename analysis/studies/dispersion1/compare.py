r"""The comparison campaign: measured lambda beside 2 pi d/beta of the 1D column and the layers.

:func:`comparison_row` sets a quasi-2D result beside the 1D column results
(reference solver and LAMMPS) at the same (omega, a, N); :func:`compare` runs
the points of ``python -m analysis.quasi2d compare`` and writes the CSV and the
figures (:mod:`analysis.plots.quasi2d`).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path

import numpy as np

from analysis.io import write_json_atomic, write_text_atomic
from analysis.scene import Scene, canon
from analysis.studies.dispersion1.rules import finite_beta
from analysis.cells.quasi2d.cell import DEFAULT_CONTACT, SURFACE_RANK, check_supported, default_scene, paper_lambda


# =========================================================================== comparison

COLUMNS = ("omega", "a", "N", "a_omega", "width", "nbeads", "pattern", "lambda_measured",
           "lambda_measured_err", "lambda_peak", "prominence", "significant", "mode", "resolved",
           "pattern_robust", "lambda_peak_robust", "prominence_robust", "lambda_q2d_layers", "lambda_q2d_layers_err",
           "beta_q2d_layers", "lambda_1d_reference", "lambda_1d_reference_err", "beta_1d_reference",
           "lambda_1d_lammps", "lambda_1d_lammps_err", "beta_1d_lammps", "lambda_paper_line",
           "amplitude", "regime_q2d", "regime_1d_reference", "wall_seconds_q2d",
           "wall_seconds_1d_reference", "wall_seconds_1d_lammps", "nprocs")


def _get(res: dict | None, key: str):
    if res is None:
        return None
    v = res.get(key)
    return None if (isinstance(v, float) and not math.isfinite(v)) else v


def comparison_row(q2d: dict, reference_1d: dict | None = None, lammps_1d: dict | None = None) -> dict:
    """One row of the comparison: measured lambda beside 2 pi d/beta of the 1D columns and the layer.

    ``q2d`` is a :func:`run` result; ``reference_1d`` and ``lammps_1d`` are 1D
    column results at the same (omega, a, N) (any may be missing: None).
    ``lambda_measured`` is the structure-factor peak only when
    :func:`ripple_measured` (significant, not flat, not the n = 1 mode);
    otherwise it is empty and ``lambda_peak`` still says where the maximum of S was.
    """
    from analysis.cells.quasi2d.runner import ripple_measured  # here: runner loads MDAnalysis (see the package doc)

    sc = q2d["scene"]
    s = q2d.get("surface") or {}
    sr = q2d.get("surface_robust") or {}
    measured = s.get("lambda") if ripple_measured(s) else None
    for other in (reference_1d, lammps_1d):
        if other is not None:
            o = other["scene"]
            if (o["omega"], o["a"], o["N"]) != (sc["omega"], sc["a"], sc["N"]):
                raise ValueError(f"1D result at (omega, a, N) = {(o['omega'], o['a'], o['N'])} "
                                 f"is not at the quasi-2D point {(sc['omega'], sc['a'], sc['N'])}")
    return {
        "omega": sc["omega"], "a": sc["a"], "N": sc["N"], "a_omega": sc["a"] * sc["omega"],
        "width": sc["width"], "nbeads": q2d.get("nbeads"), "pattern": s.get("pattern"),
        "lambda_measured": measured,
        "lambda_measured_err": s.get("lambda_err") if measured is not None else None,
        "lambda_peak": s.get("lambda"), "prominence": s.get("prominence"),
        "significant": s.get("significant"), "mode": s.get("mode"), "resolved": s.get("resolved"),
        "pattern_robust": sr.get("pattern"), "lambda_peak_robust": sr.get("lambda"),
        "prominence_robust": sr.get("prominence"),
        "lambda_q2d_layers": _get(q2d, "lambda"), "lambda_q2d_layers_err": _get(q2d, "lambda_err"),
        "beta_q2d_layers": _get(q2d, "beta"),
        "lambda_1d_reference": _get(reference_1d, "lambda"),
        "lambda_1d_reference_err": _get(reference_1d, "lambda_err"),
        "beta_1d_reference": _get(reference_1d, "beta"),
        "lambda_1d_lammps": _get(lammps_1d, "lambda"),
        "lambda_1d_lammps_err": _get(lammps_1d, "lambda_err"),
        "beta_1d_lammps": _get(lammps_1d, "beta"),
        "lambda_paper_line": paper_lambda(sc["a"], sc["omega"]),
        "amplitude": s.get("amplitude"), "regime_q2d": q2d.get("regime"),
        "regime_1d_reference": _get(reference_1d, "regime"),
        "wall_seconds_q2d": q2d.get("wall_seconds"),
        "wall_seconds_1d_reference": _get(reference_1d, "wall_seconds"),
        "wall_seconds_1d_lammps": _get(lammps_1d, "wall_seconds"),
        "nprocs": sc.get("lammps", {}).get("nprocs"),
    }


def column_scene(q2d: Scene, solver: str, **changes) -> Scene:
    """The 1D column partner of a quasi-2D scene: same N, omega, a, e, e', plate law, seed.

    ``solver`` is ``reference`` or ``lammps``; the LAMMPS partner keeps the
    quasi-2D contact settings (normal model, kn, dt_fraction) on one rank; the
    effects are the 1D column's default (gravity, plate, frictionless normal
    contact: the paper's model).  ``changes`` override anything (e.g. transient,
    measure, samples_per_period: the 1D column is cheap, give it long windows).
    """
    d = q2d.to_dict()
    data = dict(geometry="column1d", solver=solver, N=d["N"], omega=d["omega"], a=d["a"],
                e=d["e"], e_wall=d["e_wall"], plate_law=d["plate_law"], seed=d["seed"],
                transient=100, measure=400, samples_per_period=50)
    if solver == "lammps":
        data["lammps"] = {**d["lammps"], "nprocs": 1}
    data.update(changes)
    return Scene.from_dict(data)


def comparison_rows(q2d_results, reference_results=(), lammps_results=()) -> list[dict]:
    """Rows of :func:`comparison_row`, the 1D results matched to each quasi-2D one by (omega, a, N)."""
    def key(r):
        s = r["scene"]
        return (s["omega"], s["a"], s["N"])

    ref = {key(r): r for r in reference_results}
    lmp = {key(r): r for r in lammps_results}
    rows = [comparison_row(r, ref.get(key(r)), lmp.get(key(r))) for r in q2d_results]
    return sorted(rows, key=lambda r: (r["a_omega"], r["omega"]))


def write_csv(rows, path: str | Path) -> Path:
    """Write comparison rows (dicts with :data:`COLUMNS`) as CSV, floats via canon(); atomically."""
    path = Path(path)
    fh = io.StringIO(newline="")
    w = csv.DictWriter(fh, fieldnames=list(COLUMNS), extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else
                        canon(float(r[k])) if isinstance(r.get(k), (float, np.floating)) else r[k])
                    for k in COLUMNS})
    write_text_atomic(path, fh.getvalue())
    return path


# =========================================================================== the comparison campaign


def point_id(omega: float, a: float, N: int, width: float) -> str:
    """Identifier-safe folder name of one comparison point."""
    return f"N~{N}_W~{canon(float(width))}/omega~{canon(float(omega))}_a~{canon(float(a))}"


def _same_scene(a: Scene, b: Scene) -> bool:
    """Equal scenes, ignoring the settings of the solver a scene does not use."""
    da, db = a.to_dict(), b.to_dict()
    unused = "reference" if b.solver == "lammps" else "lammps"
    da.pop(unused)
    db.pop(unused)
    return da == db


def _cached(path: Path, compute, scene: Scene, force: bool = False) -> dict:
    """The result at ``path`` if it exists and is of exactly ``scene``; else compute and write it."""
    if path.exists() and not force:
        try:
            old = json.loads(path.read_text())
        except ValueError:
            old = None
        if old is not None and _same_scene(Scene.from_dict(old["scene"]), scene):
            return old
    res = compute()
    write_json_atomic(path, res)
    return res


def compare(points, outdir: str | Path, N: int = 10, width: float = 160.0, transient: float = 50,
            measure: float = 100, samples_per_period: int = 20, kn: float | None = None,
            dt_fraction: float | None = None, nprocs: int = 1, one_d: bool = True, force: bool = False,
            progress: bool = False, **scene_changes) -> list[dict]:
    """Run the comparison at each (omega, a) of ``points`` and write its CSV and figures.

    Per point: the quasi-2D cell (``q2d/<id>/``: LAMMPS folder + result.json), the
    1D column with the reference solver and with LAMMPS at the same contact law
    (``reference/<id>.json``, ``lammps1d/<id>.json``).  An existing result is
    reused only if it is of exactly the same scene (``force`` recomputes anyway).  Writes
    ``comparison.csv``, ``lambda_measured_vs_predicted.png`` and one space-time
    image and structure factor per point under ``figures/``.  Returns the rows.
    """
    from analysis.lammps_driver import run as run_lammps1d
    from analysis.reference import run as run_reference
    from analysis.plots.quasi2d import plot_comparison, plot_spacetime, plot_structure_factor
    from analysis.cells.quasi2d.runner import load_surface, run

    out = Path(outdir)
    # every scene is built (validated) before anything runs
    plan = []
    for omega, a in points:
        sc = default_scene(N=N, width=width, omega=omega, a=a, transient=transient,
                           measure=measure, samples_per_period=samples_per_period,
                           lammps={"kn": DEFAULT_CONTACT["kn"] if kn is None else kn,
                                   "dt_fraction": DEFAULT_CONTACT["dt_fraction"]
                                   if dt_fraction is None else dt_fraction, "nprocs": nprocs},
                           **scene_changes)
        check_supported(sc)
        partners = (column_scene(sc, "reference"), column_scene(sc, "lammps")) if one_d else None
        plan.append((omega, a, sc, partners))
    q2d_res, ref_res, lmp_res = [], [], []
    for omega, a, sc, partners in plan:
        pid = point_id(omega, a, N, width)
        wd = out / "q2d" / pid
        r = _cached(wd / "result.json", lambda: run(sc, workdir=wd, progress=progress), sc, force)
        q2d_res.append(r)
        if partners is not None:
            ref_res.append(_cached(out / "reference" / f"{pid}.json",
                                   lambda: run_reference(partners[0]), partners[0], force))
            lmp_res.append(_cached(out / "lammps1d" / f"{pid}.json",
                                   lambda: run_lammps1d(partners[1]), partners[1], force))
        s = load_surface(wd)
        tag = pid.replace("/", "_")
        ph = r["surface"]["phase"]
        plot_spacetime(s["h"], width, samples_per_period, out / "figures" / f"spacetime_{tag}.png",
                       phase=ph, title=f"h(x,t) - <h>: omega={canon(omega)}, a={canon(a)}, N={N}, "
                       f"{r['surface']['pattern']}")
        preds = {"quasi-2D layers": finite_beta(r)[0], "paper's line": paper_lambda(a, omega)}
        if partners is not None:
            preds["1D reference (cluster)"] = finite_beta(ref_res[-1])[0]
            preds["1D LAMMPS"] = finite_beta(lmp_res[-1])[0]
        plot_structure_factor(s["h"], width, samples_per_period, out / "figures" / f"sq_{tag}.png",
                              phase=ph, title=f"S(q): omega={canon(omega)}, a={canon(a)}, N={N}",
                              predictions=preds)
        if "h_robust" in s and r.get("surface_robust"):
            plot_spacetime(s["h_robust"], width, samples_per_period,
                           out / "figures" / f"spacetime_robust_{tag}.png",
                           phase=r["surface_robust"]["phase"],
                           title=f"{SURFACE_RANK}rd-highest bead: omega={canon(omega)}, a={canon(a)}, "
                           f"N={N}, {r['surface_robust']['pattern']}")
    rows = comparison_rows(q2d_res, ref_res, lmp_res)
    write_csv(rows, out / "comparison.csv")
    plot_comparison(rows, out / "lambda_measured_vs_predicted.png")
    return rows


