r"""The quasi-2D dispersion study (issue 14): its points, one point's run and its summary.

A **point** is one quasi-2D cell: (omega, Gamma, N, W, seed) plus, for the robustness rows, one
changed knob (kn, dt_fraction, mu, e or e_wall; its id ends in ``_<knob><value>``, e.g.
``_e0.8``; e is the restitution between beads, which the frictionless side walls share, e_wall
the one with the plate).  a = Gamma / omega^2.  The physics is fixed for the whole
study by the ``physics`` block of the config section ``quasi2d_dispersion`` (N = 10, e = e' =
0.7, mu = 0.5 with rotation, side walls; kn = 1e4, dt_fraction = 50 in the first study, the default
contact of analysis.cells.quasi2d.cell.DEFAULT_CONTACT otherwise, issue 23); nothing here is adjusted
toward any wavelength.

**Width.**  Unless a row gives ``width``, W = the smallest multiple of ``width_step`` (10 d) that
holds ``wavelengths`` (5) wavelengths of the experimental relation at the point's (omega, H = N d)
(:func:`analysis.cells.quasi2d.experiment.min_width`), and at least the row's ``min_width``.  A cell
narrower than 5 experimental wavelengths is kept but marked ``narrow`` in its summary and in the
table.

**Order.**  :func:`plan` lists the points in the order of value: the rows in the order of the
config, and inside a row all points of the first seed, then of the second, ...  A point that
appears in two rows (the N = 10 point of the lambda(N) row is a lambda(f) point) is run once.

**One point** (:func:`run_point`): the cell through :func:`analysis.quasi2d.run` (LAMMPS under
MPI), then :func:`summarize_point` writes ``summary.json`` (parameters, commit, command, lambda
and its error, the pattern, the quasi-2D layers' beta, S(q) with its significance threshold,
cost) and ``strobe.npz`` (the stroboscopic surface h(x, t) once per period at the analysis phase,
in units of 0.01 d, int16: a few tens of kB).  A cell that blows up, loses atoms or fails in any
other way (:class:`~analysis.errors.SimulationError`) gives ``status: failed`` with the reason;
the study goes on.  The 1D predictions of the same (N, omega, a, e, e') come from
:func:`predict` (one job per (N, omega, a), shared by seeds and widths) and are copied into the
summary.
"""

from __future__ import annotations

import io as _io
import json
import math
import os
import subprocess
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

from analysis.cells.quasi2d import surface as surf
from analysis.errors import SceneError, SimulationError
from analysis.codehash import stamped
from analysis.io import write_bytes_atomic, write_json_atomic
from analysis.scene import Scene, canon
from analysis.cells.quasi2d.cell import DEFAULT_CONTACT, DEFAULT_EFFECTS, default_scene
from analysis.cells.quasi2d.experiment import MIN_WAVELENGTHS, experimental_lambda, min_width, reduced_frequency

#: physics of the whole study unless the config says otherwise (issue 14: fixed before the runs)
PHYSICS = dict(N=10, e=0.7, e_wall=0.7, mu=0.5, **DEFAULT_CONTACT, transient=50,
               measure=100, samples_per_period=20)
#: the knobs a robustness point may change, with their physics name (appended at the end only:
#: a point's id lists its changed knobs in this order, so the ids of earlier points never change)
KNOBS = ("kn", "dt_fraction", "mu", "e", "e_wall")
#: knobs that are restitution coefficients: in (0, 1] (LAMMPS's coeff_restitution needs ln e)
RESTITUTION_KNOBS = ("e", "e_wall")
#: windows of the 1D column partners (cheap: long windows)
PREDICTION_WINDOWS = dict(transient=100, measure=400, samples_per_period=50)
#: the stroboscopic surface is stored in units of 1/STROBE_SCALE d as int16
STROBE_SCALE = 100.0

REPO = Path(__file__).resolve().parents[3]


class StudyError(ValueError):
    """A bad value in the quasi2d_dispersion section; the message names the parameter."""


@dataclass(frozen=True)
class Point:
    """One cell of the study (units d, sqrt(d/g))."""

    row: str
    omega: float
    gamma: float
    N: int
    width: float
    seed: int
    kn: float
    dt_fraction: float
    mu: float
    e: float
    e_wall: float
    transient: float
    measure: float
    samples_per_period: int
    nprocs: int = 1
    changed: tuple = field(default=())  # names of the knobs changed from the study's physics
    prediction_windows: tuple = field(default=tuple(sorted(PREDICTION_WINDOWS.items())))
    #: the hysteresis ramp (second study): (start, top, step) of Gamma, up then down, and the
    #: periods of each step; empty for a cell at one Gamma (then gamma is the top of the ramp)
    gamma_ramp: tuple = field(default=())
    periods_per_step: int = 0

    @property
    def a(self) -> float:
        return self.gamma / self.omega ** 2

    @property
    def id(self) -> str:
        g = canon(self.gamma)
        if self.gamma_ramp:
            lo, hi, step = self.gamma_ramp
            g = f"{canon(lo)}to{canon(hi)}by{canon(step)}"
        base = (f"N{self.N}_w{canon(self.omega)}_G{g}_W{canon(self.width)}_s{self.seed}"
                + (f"_ramp{self.periods_per_step}" if self.gamma_ramp else ""))
        return base + "".join(f"_{k}{canon(getattr(self, k))}" for k in self.changed)

    def ramp_gammas(self) -> list[float]:
        """Gamma of every segment of the ramp (empty without a ramp)."""
        from analysis.cells.quasi2d.cell import ramp_gammas

        return ramp_gammas(*self.gamma_ramp) if self.gamma_ramp else []

    def ramp(self) -> dict | None:
        """The cell's ramp (analysis.cells.quasi2d.cell.check_ramp): amplitude per segment, periods."""
        if not self.gamma_ramp:
            return None
        return {"a": [g / self.omega ** 2 for g in self.ramp_gammas()],
                "periods": self.periods_per_step}

    @property
    def prediction_id(self) -> str:
        """The 1D partners depend on (N, omega, a, e, e', kn, dt_fraction) only."""
        return (f"N{self.N}_w{canon(self.omega)}_G{canon(self.gamma)}_e{canon(self.e)}"
                f"_ew{canon(self.e_wall)}_kn{canon(self.kn)}_dtf{canon(self.dt_fraction)}")

    @property
    def lambda_exp(self) -> float:
        return experimental_lambda(self.omega, self.N)

    @property
    def narrow(self) -> bool:
        return self.width < MIN_WAVELENGTHS * self.lambda_exp

    def params(self) -> dict:
        d = asdict(self)
        d["changed"] = list(self.changed)
        d["prediction_windows"] = dict(self.prediction_windows)
        if self.gamma_ramp:
            d.update(gamma_ramp=list(self.gamma_ramp), ramp_gammas=self.ramp_gammas())
        else:  # cells at one Gamma keep the parameters they had before ramps existed
            del d["gamma_ramp"], d["periods_per_step"]
        d.update(id=self.id, a=self.a, a_omega=self.a * self.omega, H=float(self.N),
                 f_sqrt_H=reduced_frequency(self.omega, self.N), lambda_exp=self.lambda_exp,
                 narrow=self.narrow, prediction_id=self.prediction_id)
        return d

    def scene(self) -> Scene:
        """The quasi-2D LAMMPS scene of this point (validated)."""
        return default_scene(N=self.N, width=self.width, omega=self.omega, a=self.a, e=self.e,
                             e_wall=self.e_wall, transient=self.transient, measure=self.measure,
                             samples_per_period=self.samples_per_period, seed=self.seed,
                             effects=effects_for_mu(self.mu),
                             lammps={"kn": self.kn, "dt_fraction": self.dt_fraction,
                                     "nprocs": self.nprocs},
                             **({"plate_law": "one_minus_cos"} if self.gamma_ramp else {}))


def effects_for_mu(mu: float) -> list:
    """The default quasi-2D effects with friction mu; mu = 0 drops friction and rotation (a
    frictionless sphere between frictionless walls never spins): only what the scene needs."""
    if mu == 0:
        return [e for e in DEFAULT_EFFECTS if not (e == "rotation" or
                                                   (isinstance(e, dict) and e["name"] == "friction"))]
    return [{"name": "friction", "mu": mu} if isinstance(e, dict) and e["name"] == "friction" else e
            for e in DEFAULT_EFFECTS]


# --------------------------------------------------------------------------- the plan


def _number(where: str, value, integer: bool = False, positive: bool = True) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise StudyError(f"quasi2d_dispersion: {where} must be a number, got {value!r}")
    if integer and not float(value).is_integer():
        raise StudyError(f"quasi2d_dispersion: {where} must be an integer, got {value!r}")
    if not math.isfinite(value) or (positive and not value > 0):
        raise StudyError(f"quasi2d_dispersion: {where} must be > 0, got {value!r}")
    return int(value) if integer else float(value)


def _values(row: dict, key: str, default=None) -> list:
    v = row.get(key, default)
    return list(v) if isinstance(v, (list, tuple)) else [v]


#: Most points of a study, and of one row (seeds x N x omega x gamma, counted before any is made).
MAX_POINTS = 10_000
#: Most periods of one cell (transient + measure), most beads deep, widest cell (bead diameters).
MAX_PERIODS = 1_000_000
MAX_N = 10_000
MAX_WIDTH = 100_000.0


def check_point(p: Point) -> None:
    """Refuse, naming the parameter, what the study cannot run."""
    if p.N < 2:
        raise StudyError(f"quasi2d_dispersion: N must be >= 2 (layers of beads), got {p.N}")
    if p.N > MAX_N:
        raise StudyError(f"quasi2d_dispersion: N must be at most {MAX_N}, got {p.N}")
    if not p.width <= MAX_WIDTH:
        raise StudyError(f"quasi2d_dispersion: width must be at most {MAX_WIDTH:g}, got {p.width}")
    if not (p.transient >= 0 and p.measure > 0 and p.transient + p.measure <= MAX_PERIODS):
        raise StudyError(f"quasi2d_dispersion: transient + measure must be at most {MAX_PERIODS} periods "
                         f"(transient >= 0, measure > 0), got {p.transient!r} + {p.measure!r}")
    if not p.gamma > 0:
        raise StudyError(f"quasi2d_dispersion: gamma must be > 0, got {p.gamma}")
    if not p.width > 0:
        raise StudyError(f"quasi2d_dispersion: width must be > 0, got {p.width}")
    if not (isinstance(p.seed, int) and not isinstance(p.seed, bool)):
        raise StudyError(f"quasi2d_dispersion: seed must be an integer, got {p.seed!r}")


def plan(section: dict) -> list[Point]:
    """The study's points in the order of value (see the module docstring); validated."""
    if not isinstance(section, dict):
        raise StudyError(f"quasi2d_dispersion must be a mapping, got {section!r}")
    phys = {**PHYSICS, **(section.get("physics") or {})}
    wavelengths = _number("wavelengths", section.get("wavelengths", MIN_WAVELENGTHS), True)
    step = _number("width_step", section.get("width_step", 10.0))
    nprocs = _number("nprocs", section.get("nprocs", 1), True)
    win = {**PREDICTION_WINDOWS, **(section.get("prediction_windows") or {})}
    for key, v in win.items():
        _number(f"prediction_windows.{key}", v, integer=key == "samples_per_period",
                positive=key != "transient")
    win = tuple(sorted(win.items()))
    points, seen = [], set()
    for k, row in enumerate(section.get("rows") or []):
        if not isinstance(row, dict):
            raise StudyError(f"quasi2d_dispersion: rows[{k}] must be a mapping, got {row!r}")
        name = str(row.get("row", f"row{k + 1}"))
        count = math.prod(len(_values(row, key, d)) for key, d in (("seeds", [1]), ("N", phys["N"]),
                                                                    ("omega", None), ("gamma", None)))
        if count + len(points) > MAX_POINTS:
            raise StudyError(f"quasi2d_dispersion: rows[{k}]: seeds x N x omega x gamma = {count} points, "
                             f"{count + len(points)} with the rows before: at most {MAX_POINTS}")
        seeds = _values(row, "seeds", [1])
        for seed in seeds:
            if isinstance(seed, bool) or not isinstance(seed, int):
                raise StudyError(f"quasi2d_dispersion: rows[{k}].seeds: seed must be an integer, "
                                 f"got {seed!r}")
        for seed in seeds:
            for N in _values(row, "N", phys["N"]):
                N = _number(f"rows[{k}].N", N, integer=True, positive=False)
                if N < 2:
                    raise StudyError(f"quasi2d_dispersion: rows[{k}].N must be >= 2, got {N}")
                for omega in _values(row, "omega"):
                    omega = _number(f"rows[{k}].omega", omega)
                    for gamma in _values(row, "gamma"):
                        if isinstance(gamma, (int, float)) and not isinstance(gamma, bool) \
                                and gamma <= 0:
                            raise StudyError(f"quasi2d_dispersion: rows[{k}].gamma must be > 0, "
                                             f"got {gamma}")
                        gamma = _number(f"rows[{k}].gamma", gamma)
                        p = _point(row, k, name, phys, omega, gamma, N, seed, wavelengths, step,
                                   nprocs, win)
                        if p.id not in seen:
                            seen.add(p.id)
                            points.append(p)
    return points


def _point(row, k, name, phys, omega, gamma, N, seed, wavelengths, step, nprocs, win) -> Point:
    if "width" in row:
        width = _number(f"rows[{k}].width", row["width"])
    else:
        width = step * math.ceil(min_width(omega, N, wavelengths) / step - 1e-9)
        width = max(width, float(row.get("min_width", 0.0)))
    knobs = {kn: row.get(kn, phys[kn]) for kn in KNOBS}
    changed = tuple(kn for kn in KNOBS if kn in row and row[kn] != phys[kn])
    for kn in RESTITUTION_KNOBS:
        where = f"rows[{k}].{kn}" if kn in row else f"physics.{kn}"
        if not 0.0 < _number(where, knobs[kn], positive=False) <= 1.0:
            raise StudyError(f"quasi2d_dispersion: {where} must be in (0, 1] (a restitution "
                             f"coefficient), got {knobs[kn]!r}")
    p = Point(row=name, omega=omega, gamma=gamma, N=N, width=width, seed=int(seed),
              kn=_number(f"rows[{k}].kn", knobs["kn"]),
              dt_fraction=_number(f"rows[{k}].dt_fraction", knobs["dt_fraction"]),
              mu=_number(f"rows[{k}].mu", knobs["mu"], positive=False),
              e=float(knobs["e"]), e_wall=float(knobs["e_wall"]),
              transient=float(row.get("transient", phys["transient"])),
              measure=float(row.get("measure", phys["measure"])),
              samples_per_period=int(phys["samples_per_period"]), nprocs=nprocs, changed=changed,
              prediction_windows=win)
    check_point(p)
    return p


def points_by_id(section: dict) -> dict[str, Point]:
    return {p.id: p for p in plan(section)}


# --------------------------------------------------------------------------- provenance


def commit() -> str:
    """The git commit of the code tree this module is imported from (+ '-dirty' if modified)."""
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True,
                              text=True, timeout=20).stdout.strip()
        dirty = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--", "analysis",
                                "lammps_inputs", "workflow"], capture_output=True, text=True,
                               timeout=20).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return (head or "unknown") + ("-dirty" if dirty else "")


def rerun_command(p: Point, results: str = "results/quasi2d_dispersion") -> str:
    """The one command that reruns this point through the workflow."""
    return (f"snakemake --profile workflow/profiles/local --cores 1 --forcerun "
            f"quasi2d_dispersion_point {results}/points/{p.id}/summary.json")


# --------------------------------------------------------------------------- predictions


def prediction_scenes(p: Point) -> dict[str, Scene]:
    """The 1D column partners: reference (cluster), reference (TC) and 1D LAMMPS.

    Same N, omega, a, e, e', plate law and seed as the cell; the LAMMPS column keeps the cell's
    kn and dt_fraction on one rank; frictionless normal contacts (the paper's model).  Raises
    SceneError (e.g. N < 6: beta over beads 3..N-2 needs a longer column).
    """
    from analysis.studies.dispersion1.compare import column_scene

    sc = p.scene()
    win = dict(p.prediction_windows)
    return {
        "reference_cluster": column_scene(sc, "reference", reference={"regularization": "cluster"},
                                          **win),
        "reference_tc": column_scene(sc, "reference", reference={"regularization": "tc"}, **win),
        "lammps_1d": column_scene(sc, "lammps", **win),
    }


def _prediction_entry(res: dict) -> dict:
    keys = ("beta", "beta_err", "beta_total_err", "lambda", "lambda_err", "regime", "wall_seconds",
            "method")
    out = {k: res.get(k) for k in keys}
    out["status"] = "ok"
    return out


def predict(p: Point, progress: bool = False) -> dict:
    """2 pi d / beta of the 1D columns at the point's (N, omega, a, e, e'); failures recorded."""
    from analysis.run import run_scene

    out = {"prediction_id": p.prediction_id, "N": p.N, "omega": p.omega, "gamma": p.gamma,
           "a": p.a, "e": p.e, "e_wall": p.e_wall, "commit": commit(),
           "windows": dict(p.prediction_windows)}
    try:
        scenes = prediction_scenes(p)
    except SceneError as exc:
        reason = f"no 1D column for this point: {exc}"
        for key in ("reference_cluster", "reference_tc", "lammps_1d"):
            out[key] = {"status": "unavailable", "reason": reason}
        return out
    for key, sc in scenes.items():
        t0 = time.perf_counter()
        try:
            out[key] = _prediction_entry(run_scene(sc, progress=progress))
        except (SimulationError, SceneError) as exc:
            out[key] = {"status": "failed", "reason": str(exc),
                        "wall_seconds": time.perf_counter() - t0}
        out[key]["scene"] = sc.to_dict()
    return out


# --------------------------------------------------------------------------- one point


def structure_factor_record(strobe: np.ndarray, width: float) -> dict:
    """S(q) of a stroboscope over the searched band, with the significance threshold."""
    n, S = surf.structure_factor(strobe, width)
    n_hi = min(int(math.floor(width / surf.LAMBDA_MIN)), S.size - 1)
    band = S[1:n_hi + 1]
    med = float(np.median(band)) if band.size else math.nan
    return {"n": n[1:n_hi + 1].tolist(), "lambda": (width / n[1:n_hi + 1]).tolist(),
            "S": band.tolist(), "median": med, "threshold": surf.PROMINENCE_MIN * med,
            "prominence_min": surf.PROMINENCE_MIN}


def _quantize(strobe: np.ndarray) -> np.ndarray:
    return np.clip(np.round(strobe * STROBE_SCALE), -32768, 32767).astype(np.int16)


def _strobe_bytes(surface: dict, spp: int, phase: int, phase_robust: int | None
                  ) -> tuple[bytes, np.ndarray]:
    """strobe.npz: the T stroboscope of the topmost-bead surface h at ``phase`` and, when present,
    of the robust surface (SURFACE_RANK-th highest bead, ignores saltating beads) at its own phase."""
    strobe = np.asarray(surface["h"], dtype=float)[phase::spp]
    arrays = dict(h_centi_d=_quantize(strobe), scale=STROBE_SCALE, phase=phase, spp=spp,
                  t=np.asarray(surface["t"])[phase::spp])
    if phase_robust is not None and "h_robust" in surface:
        arrays.update(h_robust_centi_d=_quantize(np.asarray(surface["h_robust"], dtype=float)
                                                 [phase_robust::spp]),
                      phase_robust=phase_robust)
    buf = _io.BytesIO()
    np.savez_compressed(buf, **arrays)
    return buf.getvalue(), strobe


def summarize_point(p: Point, res: dict | None, surface: dict | None, predictions: dict | None,
                    error: str | None = None, wall: float | None = None) -> tuple[dict, bytes | None]:
    """(summary dict, strobe.npz bytes) of a finished or failed point."""
    out = {"id": p.id, "row": p.row, "params": p.params(), "commit": commit(),
           "command": rerun_command(p), "predictions": predictions,
           "status": "failed" if error else "ok", "reason": error}
    from analysis.cells.quasi2d.cell import PERFORMANCE

    out["settings"] = {"normal": (res or {}).get("normal") or "hooke", "kn": p.kn,
                       "dt_fraction": p.dt_fraction, "nprocs": p.nprocs,
                       **((res or {}).get("performance") or PERFORMANCE)}
    if error or res is None:
        out["cost"] = {"wall_seconds": wall, "nprocs": p.nprocs, "bead_steps": None}
        return out, None
    s = res["surface"]
    sr = res.get("surface_robust") or {}
    blob, strobe = _strobe_bytes(surface, p.samples_per_period, int(s["phase"]),
                                 int(sr["phase"]) if sr.get("phase") is not None else None)
    from analysis.cells.quasi2d.runner import ripple_measured

    measured = ripple_measured(s)
    out.update(
        scene=res["scene"], pattern=s["pattern"], ripple=measured,
        lambda_measured=s["lambda"] if measured else None,
        lambda_measured_err=s["lambda_err"] if measured else None,
        lambda_peak=s["lambda"], surface=s, surface_robust=res.get("surface_robust"),
        pattern_robust=sr.get("pattern"), ripple_robust=ripple_measured(sr) if sr else None,
        layers={k: res.get(k) for k in ("beta", "beta_err", "beta_total_err", "lambda",
                                        "lambda_err", "layers_used", "layer_coverage")},
        regime=res.get("regime"), sq=structure_factor_record(strobe, p.width),
        cost={"wall_seconds": res.get("wall_seconds"), "nprocs": res.get("nprocs"),
              "bead_steps": res.get("bead_steps"), "nbeads": res.get("nbeads"),
              "steps": res.get("steps"), "seconds_per_bead_step": res.get("seconds_per_bead_step")},
    )
    return out, blob


def run_point(p: Point, outdir: str | Path, cell_dir: str | Path, predictions: dict | None = None,
              progress: bool = False, keep_cell: bool = True) -> dict:
    """Run one point's cell and write ``outdir/summary.json`` (+ ``strobe.npz``); never raises
    for a failed simulation: the failure is the summary (status failed, reason)."""
    from analysis.cells.quasi2d.runner import load_surface, run

    outdir, cell_dir = Path(outdir), Path(cell_dir)
    t0 = time.perf_counter()
    try:
        ramp = {"ramp": p.ramp()} if p.gamma_ramp else {}  # cells at one Γ: the call of before
        res = run(p.scene(), workdir=cell_dir, progress=progress, **ramp)
        summary, blob = summarize_point(p, res, load_surface(cell_dir), predictions)
    except (SimulationError, SceneError) as exc:  # blew up, lost atoms, refused time step, ...
        summary, blob = summarize_point(p, None, None, predictions,
                                        error=f"{type(exc).__name__}: {exc}",
                                        wall=time.perf_counter() - t0)
    if blob is not None:
        write_bytes_atomic(outdir / "strobe.npz", blob)
    summary = stamped(summary, "quasi2d-point")
    write_json_atomic(outdir / "summary.json", summary)
    if not keep_cell and summary["status"] == "ok":
        for name in ("quasi2d.dcd",):  # the dump is large; surface.npz and result.json stay
            with_path = cell_dir / name
            if with_path.exists():
                os.unlink(with_path)
    return summary


def load_strobe(point_dir: str | Path) -> dict:
    """The stored stroboscopic surface of a point: h (K, n_slices) in d, t, phase, spp (read
    bounded and checked: analysis.studyfiles; StudyFileError, a ValueError, for a damaged file)."""
    from analysis.studyfiles import read_strobe

    f = read_strobe(Path(point_dir) / "strobe.npz")
    out = {"h": f["h_centi_d"].astype(float) / float(f["scale"]), "t": f["t"],
           "phase": int(f["phase"]), "spp": int(f["spp"])}
    if "h_robust_centi_d" in f:
        out["h_robust"] = f["h_robust_centi_d"].astype(float) / float(f["scale"])
        out["phase_robust"] = int(f["phase_robust"])
    return out


def resummarize(p: Point, cell_dir: str | Path, outdir: str | Path, old: dict | None = None) -> dict:
    """Rewrite a point's summary from its finished cell (result.json, surface.npz; no LAMMPS).

    The run's provenance (commit, predictions) is kept from ``old`` (the previous summary), the
    analysis is redone with this code (``analysis_commit``)."""
    from analysis.cells.quasi2d.runner import load_surface

    cell_dir, outdir = Path(cell_dir), Path(outdir)
    res = json.loads((cell_dir / "result.json").read_text())
    summary, blob = summarize_point(p, res, load_surface(cell_dir),
                                    (old or {}).get("predictions"))
    if old:
        summary["analysis_commit"], summary["commit"] = summary["commit"], old.get("commit")
    summary = stamped(summary, "quasi2d-point")  # the analysis's code (the run's may be older)
    write_bytes_atomic(outdir / "strobe.npz", blob)
    write_json_atomic(outdir / "summary.json", summary)
    return summary


# --------------------------------------------------------------------------- committed points


def _same_params(a: dict, b: dict) -> bool:
    """Equal point parameters, with floats compared after JSON round-trip."""
    return json.loads(json.dumps(a, default=str)) == json.loads(json.dumps(b, default=str))


def committed_summary(committed: str | Path, p: Point) -> Path | None:
    """The committed summary.json of ``p`` if one exists with exactly ``p``'s parameters."""
    path = Path(committed) / p.id / "summary.json"
    if not path.exists():
        return None
    try:
        old = json.loads(path.read_text())
    except ValueError:
        return None
    return path if _same_params(old.get("params") or {}, p.params()) else None


def copy_committed(committed: str | Path, p: Point, outdir: str | Path) -> bool:
    """Copy a committed point (summary.json, strobe.npz) into ``outdir``; False if there is none."""
    src = committed_summary(committed, p)
    if src is None:
        return False
    outdir = Path(outdir)
    strobe = src.parent / "strobe.npz"
    if strobe.exists():
        write_bytes_atomic(outdir / "strobe.npz", strobe.read_bytes())
    write_bytes_atomic(outdir / "summary.json", src.read_bytes())
    return True


def point_inputs(p: Point, committed: str | Path, results: str | Path) -> list[str]:
    """The inputs of a point's workflow job: its 1D predictions, or none when the point is
    collected from a committed summary (nothing to run)."""
    if committed_summary(committed, p) is not None:
        return []
    return [f"{results}/predictions/{p.prediction_id}.json"]
