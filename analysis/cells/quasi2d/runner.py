r"""Running a quasi-2D cell: LAMMPS under MPI, the dump's analysis, the result dict.

``mpirun -np K lmp -in in.lmp`` with the wheel's ``lmp`` and the ``mpirun`` of
the same MPICH (:mod:`analysis.lammps_env`), K = ``scene.lammps.nprocs``; the
cell is cut into K slabs along x (``processors * 1 1``).  The Python module is
not used here because MPI through it needs mpi4py, which this installation does
not have; the binary is the reliable path.  LAMMPS runs the transient and the
samples itself (thermo every quarter period gives progress and lost-atom
checks); overlap guards (``fix halt`` in the normal and plate fragments) abort
inside LAMMPS.  Failure (non-zero exit, a LAMMPS ERROR, a missing or non-finite
frame) raises :class:`~analysis.errors.SimulationError` naming the scene and the
step.  The dump is written by LAMMPS as ``quasi2d.dcd.part`` and renamed only
when the run is complete; ``result.json`` and ``surface.npz`` go through
:mod:`analysis.io`.

Samples: the DCD dump (float32 x y z of every bead, sorted by id) at the steps
of the sampling contract; the fragments' box origin 0 means DCD needs no shift.
The free surface h(x, t), its wavelength and pattern: :mod:`analysis.cells.quasi2d.surface`.
"""

from __future__ import annotations

import io as _io
import json
import math
import os
import re
import shutil
import subprocess
import tempfile
import time
from collections import deque
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from analysis.cells.quasi2d import surface as surf
from analysis.errors import SimulationError
from analysis.codehash import stamped
from analysis.io import write_bytes_atomic, write_json_atomic, write_text_atomic
from analysis.scene import Scene, canon
from analysis.stats import classify_regime
from analysis.trajectory import Progress, Trajectory, make_result
from analysis.cells.quasi2d.cell import (DUMP, SETTLED, SURFACE_RANK, Q2DTiming, check_supported, child_env,
                   compose_input, lmp_command, paper_lambda, performance_settings, timing)
from analysis.cells.quasi2d.layers import analyse_dcd, packing_overlaps, read_text_dump, rest_surfaces


# =========================================================================== running

ERROR_LINE = re.compile(r"^(ERROR.*|.*quasi2d: ERROR.*|.*Fix halt condition.*)$")
_ON_STEP = re.compile(r"(?:on|at) step (\d+)")
_THERMO = re.compile(r"^\s*(\d+)\s+(-?[\d.eE+-]+)\s+([\d.eE+-]+|nan|inf|-nan)\s+(\d+)\s*$")


def children_cpu() -> float:
    """CPU seconds (user + system) of the finished children of this process (mpirun and lmp)."""
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _run_lammps(scene: Scene, tm: Q2DTiming, wd: Path, infile: Path, progress: bool,
                threads: int = 1) -> dict:
    """Run the composed input; return {seconds, cpu_seconds, settle_step, version}; raise
    SimulationError on failure.  cpu_seconds: the CPU time of the finished child processes
    (all ranks and threads), measured as the difference of this process's RUSAGE_CHILDREN."""
    log = wd / "log.lammps"
    cmd = lmp_command(scene, infile.name, log.name, threads=threads)
    prog = Progress(f"quasi2d {scene.label} W={canon(scene.width)} np={scene.lammps.nprocs}",
                    scene.transient + scene.measure, enabled=progress)
    tail: deque[str] = deque(maxlen=60)
    errors: list[str] = []
    last_step = None
    settle_step = None
    version = None
    dangerous = 0
    t0, cpu0 = time.perf_counter(), children_cpu()
    proc = subprocess.Popen(cmd, cwd=wd, env=child_env(threads), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1)
    assert proc.stdout is not None
    for line in proc.stdout:
        line = line.rstrip("\n")
        tail.append(line)
        if version is None and line.startswith("LAMMPS ("):
            version = line.strip()
        if ERROR_LINE.match(line):
            errors.append(line.strip())
        if line.startswith("Dangerous builds ="):
            dangerous += int(line.split("=")[1])
        if "quasi2d: settled at step" in line:
            settle_step = int(line.split("step")[1].split()[0])
        m = _THERMO.match(line)
        if m:
            last_step = int(m.group(1))
            if last_step >= tm.origin and settle_step is not None:
                prog(max(0.0, (last_step - tm.M) / tm.M))
    rc = proc.wait()
    seconds, cpu_seconds = time.perf_counter() - t0, children_cpu() - cpu0
    if rc != 0 or errors:
        what = errors[-1] if errors else f"lmp exited with code {rc}"
        m = _ON_STEP.search(" ".join(errors))
        step = int(m.group(1)) if m else last_step
        phase = "settling" if settle_step is None else "plate running"
        raise SimulationError(scene.label, f"step {step} ({phase})",
                              f"LAMMPS failed: {what} (log: {log}; last output: "
                              f"{' | '.join(list(tail)[-3:])})")
    if dangerous:
        raise SimulationError(scene.label, f"step {last_step}",
                              f"{dangerous} dangerous neighbour-list builds (a bead moved more than "
                              f"half the skin between checks: contacts may have been missed); "
                              f"lower neigh_every (log: {log})")
    return {"seconds": seconds, "cpu_seconds": cpu_seconds, "settle_step": settle_step,
            "version": version}


@dataclass
class Quasi2DTrajectory(Trajectory):
    """A quasi-2D run: ``z`` = slice-averaged layer heights (K, L); plus the surface and layers."""

    x_slices: np.ndarray = None
    h: np.ndarray = None  # (K, n_slices) free surface: topmost bead of each slice
    h_robust: np.ndarray = None  # (K, n_slices) the SURFACE_RANK-th highest bead of each slice
    stacked: np.ndarray = None  # pooled slice-centred layer samples
    layers_used: int = 0
    layer_coverage: float = 0.0
    empty_slices: int = 0

    def result(self, scene: Scene) -> dict:
        return quasi2d_result(scene, self)


def simulate(scene: Scene, workdir=None, progress: bool = False,
             performance: dict | None = None, overrides: dict | None = None,
             ramp: dict | None = None) -> Quasi2DTrajectory:
    """Run the quasi-2D ``scene`` with LAMMPS (under MPI) and analyse its dump.

    ``performance``: the performance knobs (:data:`~analysis.cells.quasi2d.cell.PERFORMANCE`, e.g.
    ``{"skin": 0.5, "threads": 2}``); the rest keep their defaults.  They change the cost of
    the run, not its physics; the ones used are recorded in the result (``performance``).
    ``overrides``: other index variables of quasi2d.lmp (:func:`~analysis.cells.quasi2d.cell.compose_input`),
    e.g. a looser ``ke_settle`` for short timing runs.  ``ramp``: the hysteresis ramp
    (:func:`~analysis.cells.quasi2d.cell.check_ramp`)."""
    from analysis.lammps_driver import check_timestep

    check_supported(scene)
    perf = performance_settings(performance)
    tm = timing(scene)
    two_body = check_timestep(scene, tm.base)
    own_tmp = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="quasi2d_")) if own_tmp else Path(workdir)
    wd.mkdir(parents=True, exist_ok=True)
    part, final = wd / (DUMP + ".part"), wd / DUMP
    for p in (part, final, wd / "result.json", wd / "surface.npz"):
        if p.exists():
            p.unlink()
    write_text_atomic(wd / "in.lmp", compose_input(scene, performance=perf, overrides=overrides,
                                                   ramp=ramp))  # runnable by hand
    infile = wd / "in.run.lmp"
    write_text_atomic(infile, compose_input(scene, dumpfile=part.name, performance=perf,
                                            overrides=overrides, ramp=ramp))
    try:
        info = _run_lammps(scene, tm, wd, infile, progress, threads=perf["threads"])
        if not part.exists():
            raise SimulationError(scene.label, f"step {tm.last_sample}", "LAMMPS wrote no dump")
        t1 = time.perf_counter()
        prof = analyse_dcd(scene, part, tm)
        if prof.n_frames != tm.n_samples:
            raise SimulationError(scene.label, f"step {tm.last_sample}",
                                  f"dump has {prof.n_frames} frames, want {tm.n_samples}")
        if prof.results.nonfinite_frames:
            raise SimulationError(scene.label, f"step {tm.last_sample}",
                                  f"non-finite positions in {prof.results.nonfinite_frames} frames")
        analysis_seconds = time.perf_counter() - t1
        os.replace(part, final)
        settled = _settled_overlap(wd / SETTLED, scene)
    except SimulationError:
        if own_tmp:
            shutil.rmtree(wd, ignore_errors=True)
        raise
    extra = {
        "geometry": "quasi2d", "kn": scene.lammps.kn, "dt": tm.dt, "steps": tm.steps,
        "steps_per_period": tm.M, "t_c": tm.tc, "nprocs": scene.lammps.nprocs,
        "lammps_version": info["version"], "normal": scene.lammps.normal,
        "nbeads": tm.nbeads, "width": scene.width, "n_slices": prof.n_slices,
        "bead_steps": tm.nbeads * tm.steps,
        "seconds_per_period": info["seconds"] / (scene.transient + scene.measure),
        "seconds_per_bead_step": info["seconds"] / (tm.nbeads * tm.steps) if tm.steps else None,
        "cpu_seconds": info["cpu_seconds"], "performance": perf,
        "analysis_seconds": analysis_seconds, "settle_step": info["settle_step"],
        "settled_overlap": settled, "two_body": two_body, "effects": list(scene.effect_names),
        "workdir": None if own_tmp else str(wd),
    }
    traj = _trajectory(scene, tm, prof, wd, extra, info["seconds"])
    if own_tmp:
        shutil.rmtree(wd, ignore_errors=True)
    return traj


def _trajectory(scene: Scene, tm: Q2DTiming, prof, wd: Path, extra: dict,
                seconds: float) -> Quasi2DTrajectory:
    """The trajectory of a finished analysis; writes wd/surface.npz (surfaces and the rest one)."""
    r = prof.results
    h, n_empty = surf.fill_empty(r.surface)
    h_robust, _ = surf.fill_empty(r.surface_k)
    t = tm.scene_time(tm.sample_steps())
    rest_top, rest_k = rest_surfaces(read_text_dump(wd / SETTLED), scene.width, prof.n_slices)
    extra = dict(extra, rest_amplitude=surf.rest_amplitude(rest_top),
                 rest_amplitude_robust=surf.rest_amplitude(rest_k))
    buf = _io.BytesIO()
    np.savez_compressed(buf, h=h.astype(np.float32),
                        h_robust=h_robust.astype(np.float32), surface_rank=SURFACE_RANK, t=t,
                        x=surf.slice_centres(scene.width, prof.n_slices),
                        h_rest=rest_top.astype(np.float32), h_rest_robust=rest_k.astype(np.float32),
                        samples_per_period=scene.samples_per_period, width=scene.width)
    write_bytes_atomic(wd / "surface.npz", buf.getvalue())
    return Quasi2DTrajectory(t=t, z=r.layer_mean, events=tm.steps, wall_seconds=seconds,
                             method=f"lammps-quasi2d/{scene.lammps.normal}", extra=extra,
                             x_slices=surf.slice_centres(scene.width, prof.n_slices), h=h,
                             h_robust=h_robust, stacked=r.stacked, layers_used=r.layers_used,
                             layer_coverage=r.layer_coverage, empty_slices=n_empty)


def reanalyse(scene: Scene, workdir: str | Path) -> dict:
    """Redo the analysis of a finished run from its dump (no LAMMPS); rewrite result.json.

    Use it when an analysis definition changed: the simulation is not repeated.
    The cost keys (wall_seconds, ...) are kept from the existing result.json.
    """
    wd = Path(workdir)
    old = json.loads((wd / "result.json").read_text())
    tm = timing(scene)
    prof = analyse_dcd(scene, wd / DUMP, tm)
    keys = ("geometry", "kn", "dt", "steps", "steps_per_period", "t_c", "nprocs", "lammps_version",
            "normal", "nbeads", "width", "n_slices", "bead_steps", "seconds_per_period",
            "seconds_per_bead_step", "cpu_seconds", "performance", "analysis_seconds", "settle_step", "settled_overlap",
            "two_body", "effects", "workdir")
    extra = {k: old.get(k) for k in keys}
    res = _trajectory(scene, tm, prof, wd, extra, old["wall_seconds"]).result(scene)
    write_json_atomic(wd / "result.json", stamped(res, "quasi2d-cell"))  # the file says which code
    return res


def _settled_overlap(path: Path, scene: Scene) -> dict:
    """Largest bead-bead and bead-plate overlaps (units d) of the settled packing."""
    xyz = read_text_dump(path)
    return packing_overlaps(xyz, scene.width, math.ceil(scene.a) + 1.0 +
                            (-scene.a if scene.plate_law == "sin" else 0.0))


def ripple_measured(s: dict) -> bool:
    """Does the surface analysis ``s`` measure a ripple wavelength?

    Only if the structure-factor peak is significant (prominence >= 3), the
    surface is not flat, and the peak is not the cell's longest mode n = 1 (a
    peak at lambda = W cannot tell a ripple from a heap or tilt of the whole
    layer: it says only lambda >= W).  Otherwise ``lambda_measured`` is empty and
    ``lambda_peak`` still reports where the maximum of S was.
    """
    return bool(s.get("significant")) and s.get("pattern") != "flat" and (s.get("mode") or 0) >= 2


def quasi2d_result(scene: Scene, traj: Quasi2DTrajectory) -> dict:
    """The result dict of a quasi-2D run: the common keys (beta of the layers) + the surface."""
    if traj.stacked is None or traj.stacked.size == 0:
        raise SimulationError(scene.label, "analysis", "no slice holds even one layer: no layers")
    res = make_result(scene, traj.stacked, events=traj.events, wall_seconds=traj.wall_seconds,
                      method=traj.method, **traj.extra)
    lm = traj.z
    ok = np.all(np.isfinite(lm), axis=1)
    res["regime"] = classify_regime(lm[ok][::scene.samples_per_period]) if ok.sum() > 1 else "irregular"
    res["regime_basis"] = "slice-averaged layer heights, stroboscopic"
    s = surf.analyse_surface(traj.h, scene.width, scene.samples_per_period,
                             rest_amplitude=traj.extra.get("rest_amplitude"))
    res["surface"] = s
    res["surface_robust"] = None
    if traj.h_robust is not None and np.all(np.isfinite(traj.h_robust)):
        res["surface_robust"] = surf.analyse_surface(
            traj.h_robust, scene.width, scene.samples_per_period,
            rest_amplitude=traj.extra.get("rest_amplitude_robust"))
        res["surface_robust"]["rank_from_top"] = SURFACE_RANK
    measured = s["lambda"] if ripple_measured(s) else None
    res.update(
        layers_used=traj.layers_used, layer_coverage=traj.layer_coverage,
        layer_definition="height rank within slices of width W/round(W)",
        empty_slice_samples=traj.empty_slices,
        lambda_peak=s["lambda"], lambda_measured=measured,
        lambda_measured_err=s["lambda_err"] if measured is not None else None, pattern=s["pattern"],
        lambda_layers=res["lambda"], lambda_layers_err=res["lambda_err"],
        lambda_paper_line=paper_lambda(scene.a, scene.omega),
    )
    return res


def run(scene: Scene, workdir=None, progress: bool = False, performance: dict | None = None,
        ramp: dict | None = None) -> dict:
    """Run ``scene`` and return its result dict; with a workdir also write result.json there
    (``ramp``: the hysteresis ramp, :func:`~analysis.cells.quasi2d.cell.check_ramp`)."""
    res = simulate(scene, workdir=workdir, progress=progress, performance=performance,
                   ramp=ramp).result(scene)
    if workdir is not None:
        write_json_atomic(Path(workdir) / "result.json", stamped(res, "quasi2d-cell"))  # not in res: a record's physics
    return res


def load_surface(workdir: str | Path) -> dict:
    """h (K, n_slices), t (K,), x (n_slices,), samples_per_period, width from a run's surface.npz."""
    with np.load(Path(workdir) / "surface.npz") as f:
        return {k: f[k] for k in f.files}


