r"""The geometry question's first test (issue 33, item 5): the quasi-2D cell's gap between its
front and back walls widened step by step.  **The rules below were committed before any gap cell
ran**; a later change to them is labelled post hoc where it is made.

The question
------------
The quasi-2D cell (:mod:`analysis.cells.quasi2d`) holds spheres between frictionless walls
``gap`` = 1.1 d apart.  At ω = 1, Γ = 3, N = 10, W = 380 its f/2 wave has λ ≈ 0.8 λ_exp, λ_exp
the experimental relation λ/H = 1.0 + 1.1 f*^(−1.32) of 3D layers
(:mod:`analysis.cells.quasi2d.experiment`, H = N d).  Widen the gap (:data:`GAPS` = 1.1, 2, 3,
5 d; 2 seeds each): does λ move towards λ_exp?

The cells (:func:`points`; their list is :data:`analysis.studies.bizon3d.plan.GEOMETRY`)
------------------------------------------------------------------------------------------
* **The depth is held, not the bead count.**  The cell holds round(N W) beads (``scene.N`` "layers"
  of W beads).  With N = 10 kept, a 5 d gap would spread the same beads over 4.5 times the plate
  area: a layer about 2 beads deep, whose λ_exp is half the 10 d layer's, so gap and depth would
  change together and the test could not say which moved λ.  So the number of beads per unit of
  plate area is held at its 1.1 d value, 10 / 1.1 = 9.09 d⁻²: ``scene.N`` = round(10 gap / 1.1)
  = 10, 18, 27, 45 (:func:`layers_for_gap`; beads per area within 1 % of 9.09 d⁻²) and H = 10 d
  for λ_exp at every gap (:data:`DEPTH`).  The cost of a cell grows with its beads (× 1, 1.8,
  2.7, 4.5).  The rest height of each cell's settled packing is recorded beside it
  (``rest_height``), not used by a verdict.
* Everything else is the second quasi-2D study's physics (config/quasi2d_dispersion2.yaml: e = e'
  = 0.7, μ = 0.5 with rotation, kn = 10⁴, dt = t_c/15, 50 + 100 periods, 20 samples per period,
  one MPI rank), ω = 1, Γ = 3, W = 380 d (10 λ_exp).  The walls stay frictionless at every gap.
* **The 1.1 d cell of seed 1 is not rerun**: it is the second study's committed cell
  N10_w1_G3_W380_s1, whose scene is this one's (:data:`REUSED`; the parameters are compared
  before it is used); it is read here from its stored heights.npz like every other cell.
* **Stored heights.**  heights.npz as the second study's (4 phases per period, 0.05 d), with the
  highest ``round(6 N / 10)`` beads of every 1 d slice (6 at 1.1 d, where they span about 5 d of
  the bed), so that the stored beads span about the same depth at every gap, but at most
  :data:`MAX_RANKS` = 24 (the repository's 5 MB file budget; 27 at 5 d would be about 4.8 MB).

Reading λ of one cell (:func:`cell_reading`)
--------------------------------------------
* The detector: the second version, :mod:`analysis.patterns.modes1d_v2` (written after issue 31's
  re-detection; chosen here before the runs), on the half-density surface of the 4 stored phases
  (the second study's surface, :func:`analysis.studies.dispersion2.plan.half_density_strobes`),
  the pre-registered phase rule, at its default setting (window 8 periods, family-wise α = 0.01,
  continuum fitted from mode 1).  The pre-registered detector (:mod:`analysis.patterns.modes1d`)
  runs too and its verdict is recorded beside it; it decides nothing here.
* λ's error: the second study's V1 cell error, the peak fit's Fisher error ⊕ the spread over
  the phases read f/2 with σ < 0.25 λ (:func:`analysis.studies.dispersion2.rules.cell_error`), as
  a Gaussian error (dof = ∞).
* **Sensitivity**: the same detector at the 16 settings of the second study's sensitivity table
  (window 8, 12, 16, 20 periods × α 0.01, 0.05 × fit from mode 1, 2;
  :func:`analysis.studies.dispersion2.sensitivity.cell_sensitivity`).  A cell is **marginal**
  when its verdict, its λ being determined (σ < 0.25 λ), or its λ beyond 2σ changes within them
  (:func:`analysis.studies.dispersion2.sensitivity.marginal`).
* A cell's **state**: ``wave`` (default verdict f/2, λ determined, not marginal: its λ counts);
  ``marginal`` (shown, never pooled); ``no wave`` (any other decided verdict: none, incoherent,
  f, f/4, or f/2 with λ undetermined; named in the table); ``failed`` (the run failed: its
  reason).  At Γ = 3 the experimental relation is the f/2 wave's, so an f/4 cell is a cell with
  no f/2 wave.

One gap (:func:`gap_row`)
-------------------------
The λ of its ``wave`` seeds pooled by :func:`analysis.inference.pool` (inverse-variance where
the seeds agree by Cochran's Q at 0.05, else random effects with Student-t; one seed passes
through).  ratio = λ / λ_exp with error σ_λ / λ_exp (λ_exp's own error, from the exponent's
± 0.03, :func:`analysis.studies.dispersion2.rules.experimental`, is common to every gap: it
enters the comparison with the relation, not the trend).  A gap whose cells all ran and none
has a wave is ``no wave``; one with no finished cell is ``not run``.

What "moves towards the experimental relation" means (:func:`verdict`)
----------------------------------------------------------------------
Over the gaps with a pooled λ (at least :data:`MIN_GAPS` = 3, the narrowest and the widest
planned gap among them, else **undecided**):

1. **Moves**: the widest gap's ratio against the narrowest's, by
   :func:`analysis.inference.agreement` at 2σ (Welch's dof).  The direction *towards* is the
   sign of 1 − ratio at the narrowest gap; they differ beyond 2σ that way (towards) or the other
   (away), or they agree (no trend).  The ends, not a fitted line: λ need not be linear in the
   gap (it may saturate), and a line's misfit would be read as noise.  The weighted
   least-squares slope of ratio against gap is reported beside it (:func:`trend`: its error
   scaled by √(χ²/(n − 2)) when that is above 1, at n − 2 dof then), and decides nothing.
2. **Step by step**: no step between neighbouring gaps goes against that direction beyond 2σ
   (:func:`analysis.inference.agreement` of the two ratios).
3. **Reaches**: the widest gap's ratio agrees with 1 within 2σ, λ_exp's own error included
   (:func:`analysis.inference.agreement`).

Verdicts: **towards, reaching the relation** (1 towards, 2, 3); **towards, short of the
relation** (1 towards, 2, not 3: at the widest gap the ratio is still below (above) 1 beyond
2σ); **past the relation** (1 towards, 2, and the widest ratio beyond 1 on the other side
beyond 2σ); **towards, not step by step** (1 towards, not 2); **no trend** (the ends agree within 2σ);
**away from the relation** (1 beyond 2σ the other way).  The per-gap column says whether that
gap's ratio agrees with 1.  A gap with no wave is reported as such (the wave lost when the gap
widens is a finding of its own), is no point of the trend, and if it is the widest planned gap
the verdict is undecided.
"""

from __future__ import annotations

import math
import resource
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis import inference
from analysis.cells.quasi2d.cell import DEFAULT_EFFECTS, default_scene
from analysis.cells.quasi2d.experiment import experimental_lambda, reduced_frequency
from analysis.io import write_bytes_atomic, write_json_atomic
from analysis.scene import Scene
from analysis.studyfiles import read_summary
from analysis.studies.dispersion1 import plan as disp
from analysis.studies.dispersion2 import plan as plan2
from analysis.studies.dispersion2 import rules as rules2

from . import plan as plan3d

REPO = Path(__file__).resolve().parents[3]
#: where the committed cells of the geometry question live (one folder per cell id)
STUDY_DIR = REPO / "studies" / "bizon3d" / "geometry"
GAPS = (1.1, 2.0, 3.0, 5.0)
SEEDS = (1, 2)
BASE_GAP = 1.1
#: layers of the 1.1 d cell; the beads per unit of plate area N / BASE_GAP are held at every gap
LAYERS = 10
#: H of λ_exp at every gap (d): the depth is held (module docstring)
DEPTH = float(LAYERS)
OMEGA, GAMMA, WIDTH = 1.0, 3.0, 380.0
#: the second study's physics (config/quasi2d_dispersion2.yaml)
PHYSICS = dict(e=0.7, e_wall=0.7, mu=0.5, kn=1.0e4, dt_fraction=15.0, transient=50.0,
               measure=100.0, samples_per_period=20)
BASE_RANKS = plan2.STORE_RANKS
MAX_RANKS = 24
#: the cell of seed 1 at 1.1 d is the second study's committed cell (module docstring)
REUSED = {"q2d_gap1.1_s1": REPO / "studies" / "quasi2d_dispersion2" / "points" / "N10_w1_G3_W380_s1"}
#: the sensitivity settings and the default: the second study's (window, α, fit's lowest mode)
SENS_DEFAULT = (8, 0.01, 1)
N_SIGMA = 2.0
MIN_GAPS = 3
PHASE_REL_ERR = rules2.PHASE_REL_ERR

WAVE, MARGINAL, NO_WAVE, FAILED, NOT_RUN = "wave", "marginal", "no wave", "failed", "not run"
V_REACHES = "towards, reaching the relation"
V_SHORT = "towards, short of the relation"
V_PAST = "past the relation"
V_NOT_STEPWISE = "towards, not step by step"
V_NO_TREND = "no trend"
V_AWAY = "away from the relation"
V_UNDECIDED = "undecided"


class GeometryError(ValueError):
    """A bad input of the geometry question; the message names it."""


# --------------------------------------------------------------------------- the cells


def layers_for_gap(gap: float) -> int:
    """scene.N at ``gap``: round(LAYERS gap / BASE_GAP), the beads per plate area held."""
    if isinstance(gap, bool) or not isinstance(gap, (int, float)) or not math.isfinite(gap) \
            or not gap >= 1.0:
        raise GeometryError(f"gap must be a number >= 1 d (a bead between the walls), got {gap!r}")
    return int(round(LAYERS * gap / BASE_GAP))


def store_ranks(layers: int) -> int:
    """The beads stored per slice in heights.npz: round(6 N / 10), at most MAX_RANKS."""
    return int(min(MAX_RANKS, max(BASE_RANKS, round(BASE_RANKS * layers / LAYERS))))


def gap_effects(gap: float, mu: float = PHYSICS["mu"]) -> list:
    """The quasi-2D effects (friction mu, rotation) with the side walls at ``gap``."""
    out = []
    for e in disp.effects_for_mu(mu):
        if isinstance(e, dict) and e.get("name") == "side_walls":
            e = {**e, "gap": float(gap)}
        out.append(e)
    if not any(isinstance(e, dict) and e.get("name") == "side_walls" for e in out):
        raise GeometryError(f"the default effects {DEFAULT_EFFECTS} have no side walls")
    return out


@dataclass(frozen=True)
class GapPoint(disp.Point):
    """A quasi-2D point of the first study's kind with the side walls at ``gap`` (d)."""

    gap: float = BASE_GAP

    @property
    def id(self) -> str:
        return f"q2d_gap{self.gap:g}_s{self.seed}"

    @property
    def lambda_exp(self) -> float:
        return experimental_lambda(self.omega, DEPTH)

    def params(self) -> dict:
        d = super().params()
        d.update(id=self.id, gap=self.gap, H=DEPTH, f_sqrt_H=reduced_frequency(self.omega, DEPTH),
                 lambda_exp=self.lambda_exp, narrow=self.narrow,
                 beads_per_area=round(self.N * self.width) / (self.width * self.gap),
                 store_ranks=store_ranks(self.N))
        return d

    def scene(self) -> Scene:
        return default_scene(N=self.N, width=self.width, omega=self.omega, a=self.a, e=self.e,
                             e_wall=self.e_wall, transient=self.transient, measure=self.measure,
                             samples_per_period=self.samples_per_period, seed=self.seed,
                             effects=gap_effects(self.gap, self.mu),
                             lammps={"kn": self.kn, "dt_fraction": self.dt_fraction,
                                     "nprocs": self.nprocs})


def point(gap: float, seed: int) -> GapPoint:
    """The geometry cell at ``gap`` and ``seed`` (validated like a study point)."""
    p = GapPoint(row="geometry", omega=OMEGA, gamma=GAMMA, N=layers_for_gap(gap), width=WIDTH,
                 seed=int(seed), kn=PHYSICS["kn"], dt_fraction=PHYSICS["dt_fraction"],
                 mu=PHYSICS["mu"], e=PHYSICS["e"], e_wall=PHYSICS["e_wall"],
                 transient=PHYSICS["transient"], measure=PHYSICS["measure"],
                 samples_per_period=PHYSICS["samples_per_period"], gap=float(gap))
    disp.check_point(p)
    return p


def points() -> list[GapPoint]:
    """The cells in the order of :data:`analysis.studies.bizon3d.plan.GEOMETRY` (the run order)."""
    out = []
    for e in plan3d.GEOMETRY:
        p = point(e["gap"], e["seed"])
        if p.id != e["id"] or p.N != e["N"] or p.width != e["W"]:
            raise GeometryError(f"plan.GEOMETRY entry {e['id']} is not the cell {p.id} "
                                f"(N {p.N}, W {p.width:g}) of these rules")
        out.append(p)
    return out


def reused_matches(p: GapPoint, source: str | Path) -> bool:
    """Does the committed second-study cell at ``source`` have ``p``'s scene (the same physics)?"""
    s = read_summary(Path(source) / "summary.json", Path(source).name)
    prm = s.get("params") or {}
    keys = ("omega", "gamma", "N", "width", "seed", "kn", "dt_fraction", "mu", "e", "e_wall",
            "transient", "measure", "samples_per_period", "nprocs")
    same = all(prm.get(k) == getattr(p, k) for k in keys)
    gaps = [e.get("gap", 1.1) for e in (s.get("scene") or {}).get("effects", [])
            if isinstance(e, dict) and e.get("name") == "side_walls"]
    return same and gaps == [p.gap]


# --------------------------------------------------------------------------- one cell's reading


def read_heights_v2(path: str | Path) -> dict:
    """The reading of one stored cell: v2 at the 16 settings, the default entry, marginal."""
    from analysis.studies.dispersion2 import sensitivity as sens

    strobes, width = sens.load_strobes(Path(path).parent if Path(path).name == "heights.npz"
                                       else path)
    table = sens.cell_sensitivity(strobes, width)
    return {"detector": "analysis.patterns.modes1d_v2", "surface": "half_density",
            "setting": "window/alpha/fit_mode_min", "default": sens.key(*SENS_DEFAULT),
            "table": table, "marginal": sens.marginal(table)}


def cell_reading(summary: dict) -> dict:
    """{id, gap, seed, state, verdict, lambda, err, reason} of a committed cell's summary."""
    prm = summary.get("params") or {}
    out = {"id": summary.get("id"), "gap": prm.get("gap"), "seed": prm.get("seed"),
           "verdict": None, "lambda": None, "err": None, "reason": None,
           "cpu_seconds": summary.get("cpu_seconds")}
    if summary.get("status") != "ok":
        return dict(out, state=FAILED, reason=summary.get("reason") or "the run failed")
    rd = summary.get("reading")
    if not isinstance(rd, dict) or rd.get("default") not in (rd.get("table") or {}):
        return dict(out, state=FAILED, reason="no detector reading")
    e = rd["table"][rd["default"]]
    out.update(verdict=e.get("verdict"), mode=e.get("mode"))
    lam, err = e.get("lambda"), e.get("err")
    determined = (e.get("verdict") == "f/2" and lam is not None and err is not None
                  and math.isfinite(err) and err < PHASE_REL_ERR * lam)
    if rd.get("marginal"):
        return dict(out, state=MARGINAL, **{"lambda": lam, "err": err},
                    reason="; ".join(rd["marginal"]))
    if not determined:
        why = (f"{e.get('verdict')} with λ undetermined" if e.get("verdict") == "f/2"
               else f"verdict {e.get('verdict')}")
        return dict(out, state=NO_WAVE, reason=why)
    return dict(out, state=WAVE, **{"lambda": float(lam), "err": float(err)})


# --------------------------------------------------------------------------- one gap, the verdict


def experimental() -> tuple[float, float]:
    """(λ_exp, its error from the exponent's ± 0.03) at ω = OMEGA, H = DEPTH."""
    return rules2.experimental(OMEGA, DEPTH)


def gap_row(gap: float, readings: list[dict], planned: int, lam_exp: float) -> dict:
    """One gap: its cells' states, the pooled λ of its wave cells, ratio = λ / λ_exp."""
    mine = [r for r in readings if r["gap"] == gap]
    waves = [r for r in mine if r["state"] == WAVE]
    row = {"gap": gap, "cells": mine, "planned": planned, "n_wave": len(waves),
           "lambda": None, "err": None, "dof": None, "method": None, "ratio": None,
           "ratio_err": None}
    if waves:
        pl = inference.pool([r["lambda"] for r in waves], [r["err"] for r in waves],
                            [math.inf] * len(waves))
        row.update({"lambda": pl.value, "err": pl.err, "dof": pl.dof, "method": pl.method,
                    "ratio": pl.value / lam_exp, "ratio_err": pl.err / lam_exp}, state=WAVE)
    elif not mine:
        row["state"] = NOT_RUN
    elif all(r["state"] in (NO_WAVE, FAILED) for r in mine) and any(r["state"] == NO_WAVE for r in mine):
        row["state"] = NO_WAVE
    elif any(r["state"] == MARGINAL for r in mine):
        row["state"] = MARGINAL
    else:
        row["state"] = FAILED
    return row


def trend(xs, ratios, errs, dofs) -> dict:
    """Weighted least-squares slope of ratio against gap: {slope, err (published), dof, se,
    chi2, birge}.  Errors are published errors at their dof (:mod:`analysis.inference`)."""
    x = np.asarray(xs, dtype=float)
    y = np.asarray(ratios, dtype=float)
    if x.size < 2 or len(set(x.tolist())) < 2:
        raise GeometryError(f"a trend needs 2 distinct gaps, got {x.tolist()}")
    s = np.array([inference.standard_error(e, d) for e, d in zip(errs, dofs)])
    if np.any(~(s > 0)):
        raise GeometryError(f"a trend needs errors > 0, got {list(errs)}")
    w = 1.0 / s ** 2
    xm = float(np.sum(w * x) / np.sum(w))
    sxx = float(np.sum(w * (x - xm) ** 2))
    b = float(np.sum(w * (x - xm) * y) / sxx)
    a = float(np.sum(w * y) / np.sum(w)) - b * xm
    se = math.sqrt(1.0 / sxx)
    chi2 = float(np.sum(w * (y - a - b * x) ** 2))
    dof = float(min(dofs))
    birge = 1.0
    if x.size > 2 and chi2 / (x.size - 2) > 1.0:
        birge = math.sqrt(chi2 / (x.size - 2))
        se *= birge
        dof = min(dof, float(x.size - 2))
    return {"slope": b, "intercept": a, "se": se, "err": inference.t_factor(dof) * se,
            "dof": dof, "chi2": chi2, "birge": birge, "n": int(x.size)}


def verdict(rows: list[dict], lam_exp: float, lam_exp_err: float, gaps=GAPS) -> dict:
    """The verdict of the module docstring over the gap rows (:func:`gap_row`)."""
    pts = sorted((r for r in rows if r.get("ratio") is not None), key=lambda r: r["gap"])
    out = {"verdict": V_UNDECIDED, "points": len(pts), "trend": None, "steps_back": [],
           "widest": None, "towards_sign": None}
    lost = [r["gap"] for r in rows if r.get("state") == NO_WAVE]
    out["no_wave_gaps"] = lost
    if len(pts) < MIN_GAPS or pts[0]["gap"] != min(gaps) or pts[-1]["gap"] != max(gaps):
        out["reason"] = (f"{len(pts)} of {len(gaps)} gaps have a pooled λ; the verdict needs "
                         f"{MIN_GAPS}, the narrowest {min(gaps):g} d and the widest {max(gaps):g} d "
                         "among them")
        return out
    try:  # descriptive only
        t = trend([r["gap"] for r in pts], [r["ratio"] for r in pts],
                  [r["ratio_err"] for r in pts], [r["dof"] for r in pts])
    except GeometryError:
        t = None
    sign = 1.0 if pts[0]["ratio"] < 1.0 else -1.0
    out.update(trend=t, towards_sign=sign)
    back = []
    for p, q in zip(pts, pts[1:]):
        ag = inference.agreement(q["ratio"], q["ratio_err"], q["dof"], p["ratio"], p["ratio_err"],
                                 p["dof"], N_SIGMA)
        if not ag.agrees and sign * ag.diff < 0:
            back.append((p["gap"], q["gap"], ag.sigmas))
    out["steps_back"] = back
    w = pts[-1]
    rel = lam_exp_err / lam_exp
    ag = inference.agreement(w["ratio"], w["ratio_err"], w["dof"], 1.0, rel, math.inf, N_SIGMA)
    out["widest"] = {"gap": w["gap"], "ratio": w["ratio"], "ratio_err": w["ratio_err"],
                     "agrees": ag.agrees, "sigmas": ag.sigmas, "diff": ag.diff}
    ends = inference.agreement(w["ratio"], w["ratio_err"], w["dof"], pts[0]["ratio"],
                               pts[0]["ratio_err"], pts[0]["dof"], N_SIGMA)
    out["ends"] = {"diff": ends.diff, "err": ends.err, "dof": ends.dof, "sigmas": ends.sigmas}
    towards = not ends.agrees and sign * ends.diff > 0
    away = not ends.agrees and sign * ends.diff < 0
    if away:
        out["verdict"] = V_AWAY
    elif not towards:
        out["verdict"] = V_NO_TREND
    elif back:
        out["verdict"] = V_NOT_STEPWISE
    elif ag.agrees:
        out["verdict"] = V_REACHES
    elif sign * ag.diff > 0:
        out["verdict"] = V_PAST
    else:
        out["verdict"] = V_SHORT
    return out


def agrees_with_relation(row: dict, lam_exp: float, lam_exp_err: float) -> dict | None:
    """The per-gap column: does the gap's ratio agree with 1 within 2σ (λ_exp's error in)?"""
    if row.get("ratio") is None:
        return None
    ag = inference.agreement(row["ratio"], row["ratio_err"], row["dof"], 1.0,
                             lam_exp_err / lam_exp, math.inf, N_SIGMA)
    return {"agrees": ag.agrees, "sigmas": ag.sigmas, "diff": ag.diff}


# --------------------------------------------------------------------------- running one cell


def cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its finished children (LAMMPS)."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def rest_height(cell_dir: str | Path) -> dict:
    """Mean rest height (d above the plate's rest level) of the settled packing's top bead and
    3rd bead per slice (the cell's surface.npz)."""
    from analysis.cells.quasi2d.runner import load_surface

    s = load_surface(cell_dir)
    return {"top": float(np.nanmean(s["h_rest"])), "rank3": float(np.nanmean(s["h_rest_robust"]))}


def rerun_command(p: GapPoint) -> str:
    return (f"PYTHONPATH=. nice -n 5 python -m analysis.studies.bizon3d.geometry run {p.id} "
            "--results results/bizon3d_geometry")


def run_cell(p: GapPoint, outdir: str | Path, cell_dir: str | Path, progress: bool = False) -> dict:
    """One cell: the first study's run and summary, heights.npz (:func:`store_ranks` beads per
    slice), the pre-registered detector and the v2 reading; the dump deleted.  A failure at any
    stage is the summary's status and reason."""
    outdir, cell_dir = Path(outdir), Path(cell_dir)
    t0, cpu0 = time.perf_counter(), cpu_seconds()
    summary = disp.run_point(p, outdir, cell_dir, predictions=None, progress=progress,
                             keep_cell=True)
    dcd = cell_dir / "quasi2d.dcd"
    if summary["status"] == "ok":
        try:
            from analysis.cells.quasi2d.runner import load_surface

            t = load_surface(cell_dir)["t"]
            blob = plan2.heights_npz(plan2.dcd_frames(p.scene(), dcd), p.width,
                                     p.samples_per_period, t, ranks=store_ranks(p.N))
            write_bytes_atomic(outdir / "heights.npz", blob)
            summary["rest_height"] = rest_height(cell_dir)
            summary["detector"] = plan2.detect_heights(outdir / "heights.npz")
            summary["reading"] = read_heights_v2(outdir / "heights.npz")
        except (OSError, ValueError) as exc:
            summary["reading"] = {"status": "not analysable", "reason": f"{type(exc).__name__}: {exc}"}
        summary["stored"] = {"heights.npz": {"ranks": store_ranks(p.N), "phases": plan2.STORE_PHASES,
                                             "scale": plan2.SCALE}}
    summary["detector_commit"] = plan2.detector_commit()
    summary["total_wall_seconds"] = time.perf_counter() - t0
    summary["cpu_seconds"] = cpu_seconds() - cpu0
    summary["command"] = rerun_command(p)
    write_json_atomic(outdir / "summary.json", summary)
    if dcd.exists():
        dcd.unlink()
    return summary


def reuse_cell(p: GapPoint, source: str | Path, outdir: str | Path) -> dict:
    """The summary of a reused committed cell (:data:`REUSED`): its own summary's run, cost and
    pre-registered detector, the v2 reading from its heights.npz, and where it lives."""
    source = Path(source)
    if not reused_matches(p, source):
        raise GeometryError(f"{source} is not the cell {p.id}: its parameters differ")
    s = read_summary(source / "summary.json", source.name)
    keep = ("status", "reason", "scene", "cost", "detector", "detector_commit", "cpu_seconds",
            "total_wall_seconds", "commit", "stored")
    out = {k: s.get(k) for k in keep}
    out.update(id=p.id, row="geometry", params=p.params(),
               source=str(source.relative_to(REPO)), source_id=s.get("id"),
               reading=read_heights_v2(source / "heights.npz"), command=s.get("command"))
    write_json_atomic(Path(outdir) / "summary.json", out)
    return out


# --------------------------------------------------------------------------- the table, the answer

#: CPU seconds per bead-step of the estimate: the reused 1.1 d cell's measured cost (384.8 CPU s
#: for 2.41e9 bead-steps, settling included); a probe of the 5 d cell measured twice that while
#: settling (module plan.GEOMETRY's comment)
CPU_PER_BEAD_STEP = 1.6e-7
PAGE = REPO / "docs" / "layer3d" / "geometry.md"
FIGURE = REPO / "docs" / "images" / "layer3d_geometry.png"
BLOCKS = ("geometry-table", "geometry-answer", "geometry-cost")
BEGIN = "<!-- {name}: begin (generated by python -m analysis.studies.bizon3d.geometry docs; do not edit) -->"
END = "<!-- {name}: end -->"


def estimate_cpu_seconds(p: GapPoint) -> float:
    """beads × plate steps × CPU_PER_BEAD_STEP."""
    from analysis.cells.quasi2d.cell import timing

    tm = timing(p.scene())
    return tm.nbeads * tm.steps * CPU_PER_BEAD_STEP


def load_readings(study_dir: str | Path = STUDY_DIR) -> list[dict]:
    """The reading of every committed cell (``<study_dir>/<id>/summary.json``) of the plan."""
    out = []
    for p in points():
        f = Path(study_dir) / p.id / "summary.json"
        if f.is_file():
            out.append(cell_reading(read_summary(f, p.id)))
    return out


def collect(study_dir: str | Path = STUDY_DIR) -> dict:
    """{readings, rows, verdict, lam_exp, lam_exp_err} from the committed cells."""
    lam, lam_err = experimental()
    rd = load_readings(study_dir)
    rows = [gap_row(g, rd, len(SEEDS), lam) for g in GAPS]
    for r in rows:
        r["relation"] = agrees_with_relation(r, lam, lam_err)
    return {"readings": rd, "rows": rows, "verdict": verdict(rows, lam, lam_err),
            "lam_exp": lam, "lam_exp_err": lam_err}


def _cell_text(r: dict | None) -> str:
    if r is None:
        return "not run"
    if r["state"] == WAVE:
        return f"{r['lambda']:.1f} ± {r['err']:.1f}"
    if r["state"] == MARGINAL:
        lam = f"{r['lambda']:.1f} ± {r['err']:.1f}, " if r.get("lambda") is not None and r.get("err") is not None else ""
        return f"marginal ({lam}{r['reason']})"
    return f"{r['state']} ({r['reason']})"


def table_markdown(c: dict) -> str:
    """The geometry table: gap, beads, λ ± error per seed, pooled, λ/λ_exp, against the relation."""
    head = ["gap (d)", "N (beads per slice of 1 d)"] + [f"seed {s}: λ (d)" for s in SEEDS] + \
        ["pooled λ (d)", "λ / λ_exp", "against the relation"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for row in c["rows"]:
        by_seed = {r["seed"]: r for r in row["cells"]}
        if row["lambda"] is not None:
            pooled = f"{row['lambda']:.1f} ± {row['err']:.1f} ({row['method']}, {row['n_wave']} of {row['planned']})"
            ratio = f"{row['ratio']:.2f} ± {row['ratio_err']:.2f}"
            rel = row["relation"]
            against = ("agrees within 2σ" if rel["agrees"] else
                       f"{'below' if rel['diff'] < 0 else 'above'} by {rel['sigmas']:.1f}σ")
        else:
            pooled, ratio, against = row["state"], "–", "–"
        cells = [f"{row['gap']:g}", f"{layers_for_gap(row['gap'])}"] + \
            [_cell_text(by_seed.get(s)) for s in SEEDS] + [pooled, ratio, against]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


def answer(c: dict) -> str:
    """The one-sentence answer of this first test, from the verdict."""
    v, rows = c["verdict"], c["rows"]
    have = [r for r in rows if r["ratio"] is not None]
    vals = "; ".join(f"{r['ratio']:.2f} ± {r['ratio_err']:.2f} at {r['gap']:g} d" for r in have)
    lost = ", ".join(f"{g:g} d" for g in v["no_wave_gaps"])
    head = (f"At ω = 1, Γ = 3, W = 380 d and a held depth (H = 10 d, λ_exp = "
            f"{c['lam_exp']:.1f} ± {c['lam_exp_err']:.1f} d), λ/λ_exp is {vals or 'not measured'}")
    if lost:
        head += f" (no f/2 wave at {lost})"
    if v["verdict"] == V_UNDECIDED:
        missing = [f"{r['gap']:g} d" for r in rows if r["ratio"] is None]
        return (f"{head}; no λ at {', '.join(missing)}: the first test is **undecided** "
                f"({v['reason']}).")
    e = v["ends"]
    return (f"{head}: from {min(GAPS):g} d to {max(GAPS):g} d it changes by {e['diff']:+.2f} ± "
            f"{e['err']:.2f} ({e['sigmas']:.1f}σ), so λ moves **{v['verdict']}**.")


def cost_markdown(study_dir: str | Path = STUDY_DIR) -> str:
    """Per cell: beads, estimated and measured CPU minutes (measured: the committed summary's)."""
    out = ["| cell | beads | estimated CPU (min) | measured CPU (min) |", "|---|---:|---:|---:|"]
    tot_e = tot_m = 0.0
    for p in points():
        f = Path(study_dir) / p.id / "summary.json"
        meas = None
        if f.is_file():
            s = read_summary(f, p.id)
            meas = s.get("cpu_seconds")
        est = estimate_cpu_seconds(p)
        reused = " (reused, not rerun)" if p.id in REUSED else ""
        if not reused:
            tot_e += est
            tot_m += meas or 0.0
        out.append(f"| `{p.id}`{reused} | {round(p.N * p.width)} | {est / 60:.0f} | "
                   f"{'–' if meas is None else format(meas / 60, '.1f')} |")
    out.append(f"| **run here** | | **{tot_e / 60:.0f}** | **{tot_m / 60:.1f}** |")
    return "\n".join(out) + "\n"


def blocks(study_dir: str | Path = STUDY_DIR) -> dict:
    c = collect(study_dir)
    body = {"geometry-table": table_markdown(c), "geometry-answer": answer(c) + "\n",
            "geometry-cost": cost_markdown(study_dir)}
    return {n: (BEGIN.format(name=n), END.format(name=n), body[n]) for n in BLOCKS}


def write_docs(page: str | Path = PAGE, study_dir: str | Path = STUDY_DIR, check: bool = False) -> list:
    """The page's generated blocks from the committed cells; with ``check`` only the stale pages."""
    from analysis.blocks import update_blocks

    return update_blocks([page], blocks(study_dir), check=check)


def figure(c: dict, path: str | Path = FIGURE) -> None:
    """λ against the gap: each seed, the pooled value, the experimental λ with its error."""
    from analysis.io import save_figure
    from analysis.plots.style import mpl

    plt = mpl()
    fig, ax = plt.subplots(figsize=(6, 4))
    ax.axhspan(c["lam_exp"] - c["lam_exp_err"], c["lam_exp"] + c["lam_exp_err"], color="0.85",
               label="experimental relation (H = 10 d)")
    ax.axhline(c["lam_exp"], color="0.4", lw=1)
    for r in c["readings"]:
        if r.get("lambda") is not None and r["state"] in (WAVE, MARGINAL):
            ax.errorbar(r["gap"] + 0.08 * (r["seed"] - 1.5) - 0.1, r["lambda"], yerr=r["err"], fmt="o",
                        mfc="white" if r["state"] == MARGINAL else "tab:blue", color="tab:blue",
                        ms=5, capsize=2)
    pooled = [r for r in c["rows"] if r["lambda"] is not None]
    if pooled:
        ax.errorbar([r["gap"] for r in pooled], [r["lambda"] for r in pooled],
                    yerr=[r["err"] for r in pooled], fmt="s-", color="black", ms=6, capsize=3,
                    label="pooled over seeds")
    ax.errorbar([], [], fmt="o", color="tab:blue", label="one seed (open: marginal)")
    ax.set_xlabel("gap between the front and back walls (d)")
    ax.set_ylabel("λ (d)")
    ax.set_xticks(list(GAPS), [f"{g:g}" for g in GAPS])
    ax.set_xlim(0.7, max(GAPS) + 0.4)
    lo = min([c["lam_exp"]] + [r["lambda"] - r["err"] for r in c["readings"]
                               if r.get("lambda") is not None and r.get("err") is not None])
    ax.set_ylim(0.9 * lo, 1.08 * (c["lam_exp"] + c["lam_exp_err"]))
    ax.set_title("quasi-2D cell, ω = 1, Γ = 3, W = 380 d, depth held", fontsize=10)
    ax.legend(fontsize=8, loc="lower right")
    save_figure(path, fig)


# --------------------------------------------------------------------------- command line


def main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m analysis.studies.bizon3d.geometry",
                                 description=__doc__.splitlines()[0], allow_abbrev=False)
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("plan", help="print the cell ids in the run order")
    a = sub.add_parser("docs", help="write (or --check) docs/layer3d/geometry.md's blocks and figure")
    a.add_argument("--check", action="store_true", help="exit 1 if a block is stale; write nothing")
    a.add_argument("--studies", default=str(STUDY_DIR))
    a.add_argument("--page", default=str(PAGE))
    a = sub.add_parser("run", help="run one cell and write its summary into --out/<id>")
    a.add_argument("id")
    a.add_argument("--results", default="results/bizon3d_geometry",
                   help="LAMMPS working folders (cells/<id>)")
    a.add_argument("--out", default=str(STUDY_DIR), help="the summaries' folder")
    args = ap.parse_args(argv)
    cells = {p.id: p for p in points()}
    if args.cmd == "plan":
        print("\n".join(cells))
        return 0
    if args.cmd == "docs":
        stale = write_docs(args.page, args.studies, check=args.check)
        if args.check:
            if stale:
                print(f"{ap.prog}: stale generated blocks in {', '.join(map(str, stale))}: rerun "
                      f"`python -m analysis.studies.bizon3d.geometry docs`", file=sys.stderr)
                return 1
            return 0
        figure(collect(args.studies))
        print(f"wrote {args.page} ({len(stale)} changed) and {FIGURE}")
        return 0
    if args.id not in cells:
        print(f"{ap.prog}: error: id: {args.id!r} is not a cell of the geometry question "
              f"({', '.join(cells)})", file=sys.stderr)
        return 2
    p, out = cells[args.id], Path(args.out) / args.id
    if p.id in REUSED:
        s = reuse_cell(p, REUSED[p.id], out)
    else:
        s = run_cell(p, out, Path(args.results) / "cells" / p.id, progress=True)
    r = cell_reading(s)
    print(f"cell {p.id}: {s['status']} {s.get('reason') or ''} state {r['state']}: "
          f"{r['verdict']} λ = {r['lambda']} ± {r['err']}; CPU {s.get('cpu_seconds')} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
