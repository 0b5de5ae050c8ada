r"""The plan of the 3D study (issue 33): every cell in order of value, its estimated and measured cost.

The cells are 3D layers (:mod:`analysis.cells.layer3d`) unless their ``kind`` is ``quasi2d``
(the geometry question's quasi-2D cells, run by the quasi-2D cell's own tooling).  Each layer
cell is a cell entry of :func:`analysis.cells.layer3d.cell.scene_from_entry` plus an id, so the
same table runs here (``snakemake bizon3d``) and on a cluster (``snakemake --executor slurm
--profile workflow/profiles/slurm bizon3d``), one job per cell with ``NPROCS`` MPI ranks.

Estimated cost: bead-steps × :data:`NS_PER_BEAD_STEP` (the CPU cost of one bead-step measured on
this machine, ``benchmarks/layer3d_cost.py``; the settling, a few % of a 300-period cell, is
left out).  Measured cost: the committed summary's ``cost.cpu_seconds``.
:func:`table_markdown` is the plan table of docs/layer3d/study.md.

The order (issue 33's): the benchmark cases a, b, c/d with one seed, then their second seeds,
the friction control (case a at μ = 0), the f/4 cases f and g, the dispersion at Γ = 3 in boxes
wide enough for λ to 5 % (:func:`analysis.studies.bizon3d.rules.min_box`), then the geometry
question.  The periods: Bizon et al.'s squares and stripes took several hundred periods to form,
and the settling rule (:mod:`analysis.studies.bizon3d.rules`) needs 96 stable periods after that: 300 periods each.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from . import benchmark

#: CPU nanoseconds per bead-step of a 60 000-bead layer at the benchmark's contact law on one
#: core of this machine (plate running; benchmarks/layer3d_cost.py and the 60 000-bead probe of
#: docs/layer3d/cost.md)
NS_PER_BEAD_STEP = 160.0
#: periods of a benchmark cell
PERIODS = 300
#: MPI ranks per cell in the plan (the 2-rank speed-up is on docs/layer3d/cost.md)
NPROCS = 2
STUDY_DIR = Path(__file__).resolve().parents[3] / "studies" / "bizon3d"


def _case_entry(name: str, seed: int, **extra) -> dict:
    c = benchmark.case(name)
    ident = name.replace("/", "") + "".join(f"_{k}{v}" for k, v in extra.items()) + f"_s{seed}"
    return {"id": ident, "omega": round(c.omega, 6), "a": round(c.amplitude, 6), "seed": seed,
            "measure": PERIODS, "nprocs": NPROCS, **extra}


def _dispersion_entry(fstar: float, box: float) -> dict:
    omega = 2.0 * math.pi * fstar / math.sqrt(benchmark.H)
    return {"id": f"disp_f{fstar:g}_L{box:g}_s1", "omega": round(omega, 6),
            "a": round(3.0 / omega ** 2, 6), "Lx": box, "Ly": box, "seed": 1,
            "measure": PERIODS, "nprocs": NPROCS}


#: the dispersion points at Γ = 3: f* and the box side (≥ 5.8 λ_exp, rounded up to 10 d)
DISPERSION = ((0.44, 140.0), (0.6, 100.0), (0.8, 80.0), (1.0, 70.0))


def layer_cells() -> list[dict]:
    """The 3D layer cells, in order of value."""
    cells = [_case_entry(n, 1) for n in ("a", "b", "c/d")]
    cells += [_case_entry(n, 2) for n in ("a", "b", "c/d")]
    cells.append(_case_entry("a", 1, mu=0))
    cells += [_case_entry(n, 1) for n in ("f", "g")]
    cells += [_dispersion_entry(f, box) for f, box in DISPERSION]
    return cells


#: the geometry question's cells (issue 33, item 5; rules: analysis.studies.bizon3d.geometry):
#: quasi-2D cells at ω = 1, Γ = 3, W = 380 with the side walls' gap widened and the depth held
#: (N = round(10 gap / 1.1) layers of W beads: the beads per plate area of the 1.1 d cell), in
#: the order they run: seed 1 (its 1.1 d cell is the second study's committed N10_w1_G3_W380_s1),
#: the widest gap first, then seed 2
GEOMETRY = (
    [{"id": f"q2d_gap{g:g}_s{s}", "kind": "quasi2d", "N": round(10 * g / 1.1), "W": 380,
      "omega": 1.0, "Gamma": 3.0, "gap": g, "seed": s}
     for s in (1, 2) for g in (1.1, 2.0, 3.0, 5.0)]
)


def estimate_cpu_seconds(entry: dict) -> float:
    """bead-steps × NS_PER_BEAD_STEP of a layer cell entry."""
    from ...cells.layer3d import cell

    scene = cell.scene_from_entry(entry)
    tm = cell.timing(scene)
    return scene.n_beads * tm.periods * tm.M * NS_PER_BEAD_STEP * 1e-9


def measured(cell_id: str, study_dir: Path = STUDY_DIR) -> dict | None:
    """The committed summary's cost of a cell, or None."""
    p = Path(study_dir) / "cells" / cell_id / "summary.json"
    if not p.is_file():
        return None
    try:
        rec = json.loads(p.read_text())
        return {"cpu_seconds": float(rec["cost"]["cpu_seconds"])}
    except (OSError, ValueError, KeyError, TypeError):
        return None


def rows(study_dir: Path = STUDY_DIR) -> list[dict]:
    out = []
    for k, e in enumerate(layer_cells(), 1):
        m = measured(e["id"], study_dir)
        out.append({"order": k, "id": e["id"], "entry": e, "estimate_h": estimate_cpu_seconds(e) / 3600,
                    "measured_h": None if m is None else m["cpu_seconds"] / 3600})
    return out


def table_markdown(study_dir: Path = STUDY_DIR) -> str:
    lines = ["| # | cell | ω | a (d) | box (d) | μ | periods | estimated CPU h | measured CPU h |",
             "|---:|---|---:|---:|---:|---:|---:|---:|---:|"]
    total = 0.0
    for r in rows(study_dir):
        e = r["entry"]
        total += r["estimate_h"]
        meas = "—" if r["measured_h"] is None else f"{r['measured_h']:.2f}"
        lines.append(f"| {r['order']} | {r['id']} | {e['omega']:.4f} | {e['a']:.3f} | "
                     f"{e.get('Lx', 100):g} | {e.get('mu', 0.5):g} | {e['measure']} | "
                     f"{r['estimate_h']:.1f} | {meas} |")
    lines.append(f"| | **all layer cells** | | | | | | **{total:.0f}** | |")
    return "\n".join(lines)
