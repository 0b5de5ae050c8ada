r"""Running a 3D layer: LAMMPS in restartable segments, the surface of every sample, the record.

A layer of 60 000 beads runs for hours, so a run is cut into segments of ``segment_periods``
plate periods (:mod:`analysis.cells.layer3d.cell`, ``lammps_inputs/layer3d.lmp``).  After each segment LAMMPS writes
``layer3d.restart.<k+1>`` (positions, velocities, spins and the contact histories of the pair
style and of the walls) and the runner turns the segment's DCD dump into the surface h(x, y) of
every sampled frame, ``surface.seg.<k>.npz``, then deletes the dump.  A rerun in the same folder
finds the completed segments, starts LAMMPS at the first missing one from its restart file and
keeps the surfaces already taken: nothing is lost when a run is stopped, and no segment is run
twice.  The folder's ``cell.json`` names the cell; a folder of another cell is refused.

Resumed runs are the unbroken run to the last bit at the restart (the restart file holds the
state exactly) and differ afterwards only by the order of floating-point sums (the neighbour
lists are rebuilt), a difference that a granular flow amplifies like any other rounding
(``tests/test_layer3d.py`` measures it: ≤ 1e-6 d over the first period after the restart).

Progress: periods done of the total and an estimated end, on stderr.  Failures (a LAMMPS ERROR,
an overlap guard, a lost bead, a bead at the lid) raise :class:`~analysis.errors.SimulationError`
naming the scene and the step, with the completed segments kept.
"""

from __future__ import annotations

import io as _io
import json
import math
import re
import subprocess
import time
from collections import deque
from pathlib import Path

import numpy as np

from ...errors import SceneError, SimulationError
from ...codehash import stamped
from ...io import write_bytes_atomic, write_json_atomic, write_text_atomic
from ...scene import Scene, canon
from ...trajectory import Progress
from . import cell as c

CELL_FILE = "cell.json"
SEGMENT_SURFACE = "surface.seg.{k}.npz"
SURFACE_FILE = "surface.npz"
#: the stored surface's relief about each frame's mean is quantised to this step (units d)
HEIGHT_QUANTUM = 0.1

_ERROR = re.compile(r"^(ERROR.*|.*layer3d: ERROR.*|.*Fix halt condition.*|.*impact_law: ERROR.*)$")
_ON_STEP = re.compile(r"(?:on|at) step (\d+)")
_THERMO = re.compile(r"^\s*(\d+)\s+(-?[\d.eE+-]+)\s+([\d.eE+-]+|nan|inf|-nan)\s+(\d+)\s+"
                     r"(-?[\d.eE+-]+|nan|inf|-nan)\s*$")
_SEG_DONE = re.compile(r"layer3d: segment (\d+) done step (\d+)")
_SETTLED = re.compile(r"layer3d: settled at step (\d+) ke per bead (\S+) top (\S+)")


def _children_cpu() -> float:
    import resource

    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def grid_shape(scene: Scene) -> tuple[int, int]:
    """(n_y, n_x) of the stored surface grid (:func:`analysis.patterns.surface2d.grid_shape`)."""
    from ...patterns import surface2d

    return surface2d.grid_shape(scene.width, scene.length)


def segment_surface(scene: Scene, tm: c.Timing, dcd: Path, k: int) -> dict:
    """The surfaces of segment ``k``'s frames: h (n, n_y, n_x), their steps and the highest bead.

    A segment's dump holds the frames at seg_lo, seg_lo + every, ..., seg_hi; the frame at seg_hi
    is the next segment's first, so it is kept only for the last segment."""
    from MDAnalysis.lib.formats.libdcd import DCDFile

    from ...patterns import surface2d

    lo, hi = tm.segment_bounds(k)
    last = k == tm.n_segments - 1
    hs, steps, zmax, zmean = [], [], [], []
    zoff = math.ceil(scene.a) + 1.0
    with DCDFile(str(dcd)) as f:
        for i, frame in enumerate(f):
            step = lo + i * tm.sample_every
            if step > hi or (step == hi and not last):
                continue
            xyz = np.asarray(frame.xyz, dtype=np.float64)
            if not np.all(np.isfinite(xyz)):
                raise SimulationError(scene.label, f"step {step}", "non-finite bead positions in the dump")
            hs.append(surface2d.height_field(xyz[:, 0], xyz[:, 1], xyz[:, 2] - zoff, scene.width,
                                             scene.length, walls=scene.has("box_walls")))
            steps.append(step)
            zmax.append(float(xyz[:, 2].max() - zoff))
            zmean.append(float(xyz[:, 2].mean() - zoff))
    want = (hi - lo) // tm.sample_every + (1 if last else 0)
    if len(steps) != want:
        raise SimulationError(scene.label, f"step {hi}", f"segment {k}'s dump holds {len(steps)} "
                              f"frames, want {want}")
    return {"h": np.asarray(hs, dtype=np.float32), "step": np.asarray(steps, dtype=np.int64),
            "zmax": np.asarray(zmax), "zmean": np.asarray(zmean)}


def _save_npz(path: Path, **arrays) -> None:
    buf = _io.BytesIO()
    np.savez_compressed(buf, **arrays)
    write_bytes_atomic(path, buf.getvalue())


def _cell_identity(scene: Scene, lid: float, segment_periods: int, perf: dict, check_box: bool) -> dict:
    return {"scene": scene.to_dict(), "lid": lid, "segment_periods": segment_periods,
            "performance": perf, "check_box": check_box}


def _claim_folder(wd: Path, ident: dict) -> None:
    """Write cell.json, or check that the folder's cell.json names the same cell."""
    p = wd / CELL_FILE
    if p.exists():
        try:
            old = json.loads(p.read_text())
        except (OSError, ValueError):
            raise SceneError("workdir", str(wd), f"a folder whose {CELL_FILE} is readable JSON "
                             "(it is damaged: move the folder away)") from None
        if old != json.loads(json.dumps(ident)):
            raise SceneError("workdir", str(wd), "an empty folder or one of this same cell (it "
                             f"holds another cell's {CELL_FILE}: use another folder)")
        return
    write_json_atomic(p, ident)


def completed_segments(wd: Path, tm: c.Timing) -> int:
    """How many segments, from the first, have their surface file (and so need no rerun)."""
    k = 0
    while k < tm.n_segments and (wd / SEGMENT_SURFACE.format(k=k)).exists():
        k += 1
    return k


def _run_lammps(scene, tm, wd, infile, start, progress, threads, on_segment) -> dict:
    from ..quasi2d.cell import child_env, lmp_command

    log = wd / f"log.{start}.lammps"
    cmd = lmp_command(scene, infile.name, log.name, threads=threads)
    prog = Progress(f"layer3d {scene.label} np={scene.lammps.nprocs}", float(tm.periods),
                    enabled=progress, every=10.0)
    tail: deque[str] = deque(maxlen=60)
    errors: list[str] = []
    info = {"zmax_thermo": -math.inf, "settle": None, "version": None}
    last_step = None
    t0, cpu0 = time.perf_counter(), _children_cpu()
    proc = subprocess.Popen(cmd, cwd=wd, env=child_env(threads), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, bufsize=1)
    assert proc.stdout is not None
    try:
        for line in proc.stdout:
            line = line.rstrip("\n")
            tail.append(line)
            if info["version"] is None and line.startswith("LAMMPS ("):
                info["version"] = line.strip()
            if _ERROR.match(line):
                errors.append(line.strip())
            m = _SETTLED.search(line)
            if m:
                info["settle"] = {"step": int(m.group(1)), "ke": float(m.group(2)),
                                  "top": float(m.group(3)) - (math.ceil(scene.a) + 1.0)}
            m = _THERMO.match(line)
            if m:
                last_step = int(m.group(1))
                if last_step >= tm.origin:
                    info["zmax_thermo"] = max(info["zmax_thermo"], float(m.group(5)))
                    prog((last_step - tm.origin) / tm.M)
            m = _SEG_DONE.search(line)
            if m:
                on_segment(int(m.group(1)))
    finally:
        rc = proc.wait()
    info["seconds"], info["cpu_seconds"] = time.perf_counter() - t0, _children_cpu() - cpu0
    if rc != 0 or errors:
        what = errors[-1] if errors else f"lmp exited with code {rc}"
        m = _ON_STEP.search(" ".join(errors))
        step = int(m.group(1)) if m else last_step
        raise SimulationError(scene.label, f"step {step}", f"LAMMPS failed: {what} (log: {log}; "
                              f"last output: {' | '.join(list(tail)[-3:])})")
    return info


def run_cell(scene: Scene, workdir, progress: bool = True, performance: dict | None = None,
             segment_periods: int = 10, check_box: bool = True, lid: float | None = None,
             keep_dumps: bool = False) -> dict:
    """Run (or resume) the 3D layer ``scene`` in ``workdir``; return and write its record.

    The record (``summary.json``) holds the scene, the timing, the cost, the lid check, the
    settling, the stored surface file and the pattern analysis of :mod:`analysis.patterns`."""
    c.check_supported(scene, check_box=check_box)
    perf = c.performance_settings(performance)
    if isinstance(segment_periods, bool) or not isinstance(segment_periods, int) or segment_periods < 1:
        raise SceneError("segment_periods", segment_periods, "a whole number of periods ≥ 1")
    lid = c.lid_height(scene) if lid is None else c.check_lid(scene, lid)
    tm = c.timing(scene, segment_periods)
    wd = Path(workdir)
    wd.mkdir(parents=True, exist_ok=True)
    _claim_folder(wd, _cell_identity(scene, lid, segment_periods, perf, check_box))
    write_text_atomic(wd / "in.lmp", c.compose_input(scene, lid, segment_periods, 0, perf, check_box))
    start = completed_segments(wd, tm)
    runs = _load_runs(wd)
    if start < tm.n_segments:
        if start > 0 and not (wd / f"{c.RESTART_PREFIX}.{start}").exists():
            raise SimulationError(scene.label, f"segment {start}", f"{c.RESTART_PREFIX}.{start} is "
                                  f"missing: segments 0..{start - 1} are done but the run cannot "
                                  "continue from them; move the folder away to start over")
        infile = wd / f"in.run.{start}.lmp"
        write_text_atomic(infile, c.compose_input(scene, lid, segment_periods, start, perf, check_box))

        def on_segment(k: int) -> None:
            dcd = wd / f"{c.DUMP_PREFIX}.{k}.dcd"
            _save_npz(wd / SEGMENT_SURFACE.format(k=k), **segment_surface(scene, tm, dcd, k))
            if not keep_dumps:
                dcd.unlink(missing_ok=True)
            old = wd / f"{c.RESTART_PREFIX}.{k}"
            if k >= 1 and old.exists():
                old.unlink()  # the restart of the segment before the last one done

        info = _run_lammps(scene, tm, wd, infile, start, progress, perf["threads"], on_segment)
        runs.append({"from_segment": start, "seconds": info["seconds"],
                     "cpu_seconds": info["cpu_seconds"], "settle": info["settle"],
                     "zmax_thermo": info["zmax_thermo"], "lammps_version": info["version"]})
        write_json_atomic(wd / "runs.json", runs)
    return finish(scene, wd, tm, lid, perf, runs, check_box)


def _load_runs(wd: Path) -> list:
    p = wd / "runs.json"
    if not p.exists():
        return []
    try:
        out = json.loads(p.read_text())
    except (OSError, ValueError):
        return []
    return out if isinstance(out, list) else []


def assemble(wd: Path, tm: c.Timing) -> dict:
    """Every segment's surfaces in order: h (K, n_y, n_x), step (K,), zmax (K,), zmean (K,)."""
    parts = []
    for k in range(tm.n_segments):
        with np.load(wd / SEGMENT_SURFACE.format(k=k)) as f:
            parts.append({n: f[n] for n in f.files})
    return {n: np.concatenate([p[n] for p in parts]) for n in parts[0]}


def quantise(h: np.ndarray) -> dict:
    """h (K, n_y, n_x) as stored: each frame's mean (float32), the relief about it in steps of
    HEIGHT_QUANTUM as int8 (±127 steps: ±12.7 d), and the relief of the few columns beyond that
    range exactly (flat indices and float32 values: early transients throw a layer into heaps).

    The stored heights are within HEIGHT_QUANTUM / 2 of h (σ = 0.029 d, against the surface's own
    noise of ~0.2 d), and a 300-period 100 d cell at 8 phases stays below 5 MB compressed."""
    h = np.asarray(h, dtype=np.float64)
    mean = h.mean(axis=(1, 2)).astype(np.float32)
    relief = h - mean[:, None, None]
    steps = np.round(relief / HEIGHT_QUANTUM)
    over = np.abs(steps) > 127
    q = np.where(over, 0, steps).astype(np.int8)
    idx = np.flatnonzero(over)
    return {"mean": mean, "relief_q": q, "over_idx": idx.astype(np.int64),
            "over_val": relief.ravel()[idx].astype(np.float32), "quantum": HEIGHT_QUANTUM}


def load_surface(path) -> dict:
    """The stored surface of a cell: h (K, n_y, n_x) float32, t, phase, step, ... (:func:`quantise`)."""
    with np.load(Path(path)) as f:
        d = {n: f[n] for n in f.files}
    q, mean = d.pop("relief_q"), d.pop("mean")
    relief = q.astype(np.float32) * np.float32(d["quantum"])
    flat = relief.reshape(-1)
    flat[d.pop("over_idx")] = d.pop("over_val")
    d["h"] = relief + mean[:, None, None]
    d["frame_mean"] = mean
    return d


def finish(scene: Scene, wd: Path, tm: c.Timing, lid: float, perf: dict, runs: list,
           check_box: bool) -> dict:
    """Assemble the stored surface, analyse it and write summary.json."""
    from ...patterns import shells2d

    s = assemble(wd, tm)
    t = tm.scene_time(s["step"])
    phase = np.mod(scene.omega * t, 2.0 * math.pi)
    stored_h = quantise(s["h"])
    ny, nx = stored_h["relief_q"].shape[1:]
    _save_npz(wd / SURFACE_FILE, **stored_h, t=t, step=s["step"],
              phase=phase, zmax=s["zmax"].astype(np.float32), zmean=s["zmean"].astype(np.float32),
              Lx=scene.width, Ly=scene.length, samples_per_period=scene.samples_per_period,
              omega=scene.omega, plate_law=scene.plate_law)
    stored = load_surface(wd / SURFACE_FILE)
    spp = scene.samples_per_period
    first, last = int(scene.transient) * spp, tm.periods * spp  # the measured periods' frames
    try:
        detector = shells2d.detect(stored["h"][first:last], spp, scene.width, scene.length)
    except shells2d.DetectorError as exc:  # e.g. a run too short for two detector windows
        detector = {"pattern": None, "period": None, "lambda": None, "undetermined": str(exc)}
    zoff = math.ceil(scene.a) + 1.0
    zmax_run = float(np.max(s["zmax"]))
    cpu = sum(r["cpu_seconds"] for r in runs)
    wall = sum(r["seconds"] for r in runs)
    steps = tm.periods * tm.M
    rec = {
        "id": wd.name, "geometry": "layer3d", "scene": scene.to_dict(), "label": scene.label,
        "params": {"Gamma": scene.Gamma, "f_star": c.f_star(scene), "H": c.packed_height(scene),
                   "lambda_exp": c.experimental_wavelength(scene),
                   "box_wavelengths": min(scene.width, scene.length) / c.experimental_wavelength(scene),
                   "n_beads": scene.n_beads, "check_box": check_box},
        "timing": {"t_c": tm.tc, "steps_per_period": tm.M, "dt": tm.dt, "periods": tm.periods,
                   "segment_periods": tm.segment_periods, "segments": tm.n_segments,
                   "samples": int(len(t)), "sample_t0": float(t[0])},
        "cost": {"cpu_seconds": cpu, "wall_seconds": wall, "runs": len(runs),
                 "ns_per_bead_step_cpu": 1e9 * cpu / (scene.n_beads * steps) if steps else None,
                 "nprocs": scene.lammps.nprocs, "performance": perf},
        "lid": {"z_lid": lid - zoff, "zmax": zmax_run, "margin": lid - zoff - 0.5 - zmax_run,
                "touched": bool(zmax_run + 0.5 >= lid - zoff - 1e-9)},
        "settle": runs[0]["settle"] if runs else None,
        "surface_file": {"name": SURFACE_FILE, "bytes": (wd / SURFACE_FILE).stat().st_size,
                         "grid": [int(ny), int(nx)], "quantum": HEIGHT_QUANTUM},
        "runs": runs, "detector": detector,
        "detector_frames": {"first_period": int(scene.transient), "periods": tm.periods - int(scene.transient),
                            "phase_index_0": "plate phase ωt = −π/2 (sin) or 0 (one_minus_cos): the "
                                             "first plate minimum; index k is k/spp of a period later"},
    }
    rec = stamped(rec, "layer3d")
    write_json_atomic(wd / "summary.json", rec)
    return rec
