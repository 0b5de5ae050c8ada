r"""The second quasi-2D dispersion study (issue 24): its plan, its cost estimate, one cell's run
and the data each cell stores.

**Plan** (:func:`plan`): the config section ``quasi2d_dispersion2`` (same row syntax as the first
study's, :func:`analysis.studies.dispersion1.plan.plan`, plus a per-row ``wavelengths``: the cell
holds at least that many experimental wavelengths, default the section's).  The points are run
in the order of the rows (the rows are written in the order of value), seed by seed inside a row;
a point already planned by an earlier row is not repeated.  A *hysteresis* row gives
``gamma_ramp: [start, top, step]`` and ``periods_per_step`` instead of ``gamma``: one cell that
steps Γ up from start to top and back down in one run (:func:`_ramp_points`,
:mod:`analysis.studies.dispersion2.hysteresis`, docs/quasi2d/hysteresis.md).

**Cost** (:func:`estimate_seconds`): nbeads x steps x (seconds per bead-step), the steps from the
cell's own timing (:func:`analysis.cells.quasi2d.cell.timing`), the seconds per bead-step the median
measured over the committed cells of the first study (:func:`seconds_per_bead_step`), unless the
section gives ``seconds_per_bead_step``.

**Stored data** (:func:`heights_npz`): ``heights.npz`` beside each summary: the heights of the
``STORE_RANKS`` = 6 highest beads of every 1-d slice, at ``STORE_PHASES`` = 4 plate phases per
period (a quarter period apart, the first at phase index 0), in every frame of the measuring
window, int16 in units of 0.05 d (missing = -32768).  From it a later detector rebuilds any of
the surfaces of :mod:`analysis.quasi2d.detector` (topmost bead, k-th bead, half density) at any
of the 4 phases, once per period and once per 2 periods: no rerun.  About 0.5-2 MB per cell.

**One cell** (:func:`run_point`): the first study's run and summary
(:func:`analysis.studies.dispersion1.plan.run_point`: summary.json, strobe.npz), then heights.npz from
the cell's dump, then the detector (:func:`analysis.quasi2d.detector.detect_phases` on the
half-density surface of the 4 stored phases) added to summary.json under ``detector`` with the
commit of the detector's code, then the dump is deleted.  A failed cell keeps its reason.  A
ramp cell also stores ``gamma`` (Γ of every stored frame) in heights.npz; its detector block is
``not analysable`` (no point of the dispersion table) and its summary holds the per-segment
analysis under ``hysteresis`` (:func:`detect_ramp`).
"""

from __future__ import annotations

import argparse
import io as _io
import json
import math
import subprocess
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from analysis.io import write_bytes_atomic, write_json_atomic
from analysis.patterns import modes1d as det
from analysis.studies.dispersion1 import plan as disp
from analysis.studyfiles import read_summary
from analysis.studies.dispersion2 import hysteresis as hy
from analysis.cells.quasi2d.experiment import MIN_WAVELENGTHS

SECTION = "quasi2d_dispersion2"
STORE_RANKS = 6
STORE_PHASES = 4
SCALE = 20.0
MISSING = -32768
DETECTOR = Path(det.__file__).resolve()
RAMP_REASON = ("a hysteresis ramp: Γ changes during the run, so the cell is no point of the "
               "dispersion table; read per segment under 'hysteresis' (docs/quasi2d/hysteresis.md)")


# --------------------------------------------------------------------------- plan and cost


def plan(section: dict) -> list[disp.Point]:
    """The study's points in the order of value (module docstring); validated."""
    if not isinstance(section, dict):
        raise disp.StudyError(f"{SECTION} must be a mapping, got {section!r}")
    base = {k: v for k, v in section.items() if k != "rows"}
    default_wl = section.get("wavelengths", MIN_WAVELENGTHS)
    out, seen = [], {}
    for k, row in enumerate(section.get("rows") or []):
        if not isinstance(row, dict):
            raise disp.StudyError(f"{SECTION}: rows[{k}] must be a mapping, got {row!r}")
        try:
            if "gamma_ramp" in row:
                pts = _ramp_points(base, row, default_wl)
            else:
                pts = disp.plan(dict(base, wavelengths=row.get("wavelengths", default_wl),
                                     rows=[row]))
        except (disp.StudyError, hy.RampError) as exc:
            raise disp.StudyError(f"{SECTION}: rows[{k}]: {exc}") from exc
        for p in pts:
            if p.id not in seen:
                seen[p.id] = (k, p)
                out.append(p)
                continue
            j, q = seen[p.id]
            diff = _differs(p, q)
            if diff:  # the same id for another cell: it would be dropped silently
                raise disp.StudyError(
                    f"{SECTION}: rows[{k}]: point {p.id} has the id of rows[{j}]'s point but "
                    f"differs in {', '.join(diff)}, which the id does not name: change a knob "
                    "that the id carries (kn, dt_fraction, mu, e, e_wall, width), or drop the row")
    return out


def _differs(p: disp.Point, q: disp.Point) -> list[str]:
    """The fields (other than the row's name) in which two points differ."""
    import dataclasses

    a, b = dataclasses.asdict(p), dataclasses.asdict(q)
    return sorted(f for f in a if f != "row" and a[f] != b[f])


def _ramp_points(base: dict, row: dict, default_wl) -> list[disp.Point]:
    """The cells of a hysteresis row (docs/quasi2d/hysteresis.md): ``gamma_ramp: [start, top,
    step]`` and ``periods_per_step`` (>= hysteresis.MIN_PERIODS_PER_STEP); one cell per seed
    (and omega, N), its scene at the top of the ramp, measure = segments x periods_per_step."""
    for bad in ("gamma", "measure"):
        if bad in row:
            raise disp.StudyError(f"{bad} is set by gamma_ramp in a hysteresis row: give one")
    spec = row["gamma_ramp"]
    if not isinstance(spec, (list, tuple)) or len(spec) != 3:
        raise disp.StudyError(f"gamma_ramp must be [start, top, step], got {spec!r}")
    gammas = hy.ramp_gammas(*spec)
    pps = row.get("periods_per_step")
    if isinstance(pps, bool) or not isinstance(pps, int) or not hy.MIN_PERIODS_PER_STEP <= pps <= disp.MAX_PERIODS:
        raise disp.StudyError(f"periods_per_step must be a whole number in [{hy.MIN_PERIODS_PER_STEP}, "
                              f"{disp.MAX_PERIODS}] ({hy.SKIP} transient periods + 2 "
                              f"detector windows of {hy.WINDOW} at least), got {pps!r}")
    sub = {k: v for k, v in row.items() if k not in ("gamma_ramp", "periods_per_step")}
    sub.update(gamma=max(gammas), measure=len(gammas) * pps)
    pts = disp.plan(dict(base, wavelengths=row.get("wavelengths", default_wl), rows=[sub]))
    for p in pts:
        if not float(p.transient).is_integer():
            raise disp.StudyError(f"transient must be a whole number of periods in a hysteresis "
                                  f"row, got {p.transient!r}")
    return [replace(p, gamma_ramp=tuple(float(v) for v in spec), periods_per_step=pps)
            for p in pts]


def seconds_per_bead_step(committed: str | Path) -> float:
    """The median seconds per bead-step over the committed cells that ran (NaN if none)."""
    vals = []
    for d in sorted(Path(committed).glob("*/summary.json")):
        try:
            c = json.loads(d.read_text()).get("cost") or {}
        except ValueError:
            continue
        v = c.get("seconds_per_bead_step")
        if isinstance(v, (int, float)) and v > 0:
            vals.append(float(v))
    return float(np.median(vals)) if vals else math.nan


def estimate_seconds(p: disp.Point, spbs: float) -> float:
    """Estimated CPU seconds of one cell: nbeads x plate steps x seconds per bead-step."""
    from analysis.cells.quasi2d.cell import timing

    tm = timing(p.scene())
    return tm.nbeads * tm.steps * spbs


def plan_rows(section: dict, committed: str | Path) -> list[dict]:
    spbs = section.get("seconds_per_bead_step") or seconds_per_bead_step(committed)
    rows, total = [], 0.0
    for i, p in enumerate(plan(section), 1):
        sec = estimate_seconds(p, spbs)
        total += sec
        rows.append({"order": i, "id": p.id, "row": p.row, "omega": p.omega, "gamma": p.gamma,
                     "N": p.N, "width": p.width, "seed": p.seed, "kn": p.kn,
                     "wavelengths": p.width / p.lambda_exp, "lambda_exp": p.lambda_exp,
                     "mode_exp": p.width / p.lambda_exp, "cpu_minutes": sec / 60,
                     "cumulative_hours": total / 3600, "seconds_per_bead_step": spbs})
    return rows


def plan_table(rows: list[dict]) -> str:
    """The plan as a Markdown table."""
    head = ["#", "point", "row", "ω", "Γ", "N", "W (d)", "W/λₑₓₚ", "kn", "seed",
            "est. CPU (min)", "cumulative (h)"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        out.append(f"| {r['order']} | `{r['id']}` | {r['row']} | {r['omega']:g} | {r['gamma']:g} | "
                   f"{r['N']} | {r['width']:g} | {r['wavelengths']:.1f} | {r['kn']:g} | "
                   f"{r['seed']} | {r['cpu_minutes']:.0f} | {r['cumulative_hours']:.1f} |")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- stored heights


def top_heights(x: np.ndarray, z: np.ndarray, width: float, n: int, ranks: int = STORE_RANKS
                ) -> np.ndarray:
    """(n, ranks): the heights of the ``ranks`` highest beads of each slice, descending, NaN
    where a slice holds fewer (one frame: x, z of every bead)."""
    from analysis.cells.quasi2d.surface import slice_index

    j = slice_index(x, width, n)
    order = np.lexsort((-z, j))
    js, zs = j[order], z[order]
    counts = np.bincount(js, minlength=n)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    out = np.full((n, ranks), np.nan)
    for r in range(ranks):
        ok = counts > r
        out[ok, r] = zs[starts[ok] + r]
    return out


def heights_npz(frames, width: float, spp: int, t: np.ndarray, ranks: int = STORE_RANKS,
                phases: int = STORE_PHASES, gamma: np.ndarray | None = None) -> bytes:
    """heights.npz bytes from ``frames``: a sequence of (x, z) per sample (spp per period);
    ``gamma`` (one per sample, a ramp cell's) is stored as ``gamma[phase, k]``."""
    from analysis.cells.quasi2d.surface import n_slices

    n = n_slices(width)
    idx = [(spp * q) // phases for q in range(phases)]
    K = len(t) // spp
    arr = np.full((phases, K, n, ranks), MISSING, dtype=np.int16)
    for f, (x, z) in enumerate(frames):
        k, ph = divmod(f, spp)
        if k >= K or ph not in idx:
            continue
        h = top_heights(np.asarray(x), np.asarray(z), width, n, ranks)
        q = np.where(np.isfinite(h), np.clip(np.round(h * SCALE), -32767, 32767), MISSING)
        arr[idx.index(ph), k] = q.astype(np.int16)
    extra = {}
    if gamma is not None:
        g = np.asarray(gamma, dtype=float)
        extra["gamma"] = np.stack([g[i::spp][:K] for i in idx])
    buf = _io.BytesIO()
    np.savez_compressed(buf, z_centi_d=arr, scale=SCALE, missing=MISSING, phases=np.array(idx),
                        spp=spp, width=float(width), t=np.asarray(t)[idx[0]::spp][:K], **extra)
    return buf.getvalue()


def load_heights(path: str | Path) -> dict:
    """heights.npz -> {phase index: zs[k, j, r] in d (NaN where missing)}, width, spp (read
    bounded and checked: analysis.studyfiles; StudyFileError, a ValueError, for a damaged file)."""
    from analysis.studyfiles import read_heights

    f = read_heights(path)
    z = f["z_centi_d"].astype(float)
    z[f["z_centi_d"] == int(f["missing"])] = np.nan
    z /= float(f["scale"])
    if len(f["phases"]) != z.shape[0]:
        from analysis.studyfiles import StudyFileError

        raise StudyFileError(path, f"{len(f['phases'])} phases for {z.shape[0]} stored phases of heights")
    return {"zs": {int(ph): z[i] for i, ph in enumerate(f["phases"])},
            "width": float(f["width"]), "spp": int(f["spp"]), "gamma": f.get("gamma")}


def dcd_frames(scene, dcd: str | Path):
    """(x, z) of every frame of a quasi-2D run's DCD dump, z in scene units."""
    from analysis.cells.quasi2d.cell import timing
    from analysis.cells.quasi2d.layers import open_dcd

    tm = timing(scene)
    zoff = math.ceil(scene.a) + 1.0
    u = open_dcd(dcd, tm.nbeads, scene.period / scene.samples_per_period)
    for ts in u.trajectory:
        pos = ts.positions.astype(float)
        yield pos[:, 0], pos[:, 2] - zoff


# --------------------------------------------------------------------------- one cell


def detector_commit() -> str:
    """The last commit that changed the detector's code."""
    try:
        out = subprocess.run(["git", "-C", str(DETECTOR.parent), "log", "-1", "--format=%H", "--",
                              str(DETECTOR)], capture_output=True, text=True, timeout=20)
        return out.stdout.strip() or "unknown"
    except (OSError, subprocess.SubprocessError):
        return "unknown"


def half_density_strobes(H: dict) -> dict:
    """phase -> the half-density surface h[k, j] of loaded heights (empty slices filled)."""
    strobes = {}
    for ph, zs in H["zs"].items():
        h = det.half_density_surface(zs, H["width"])
        if not np.all(np.isfinite(h)):
            from analysis.cells.quasi2d.surface import fill_empty

            h, _ = fill_empty(h)
        strobes[ph] = h
    return strobes


def detect_heights(path: str | Path, params: det.Params | None = None) -> dict:
    """The detector on the half-density surface of every stored phase of heights.npz."""
    H = load_heights(path)
    res = det.detect_phases(half_density_strobes(H), H["width"], params)
    res.pop("spectra", None)
    res["surface"] = "half_density"
    return res


def detect_ramp(path: str | Path) -> dict:
    """The hysteresis analysis (analysis.studies.dispersion2.hysteresis.analyse_ramp) of a ramp cell's
    heights.npz: the detector per segment on the half-density surface of every stored phase."""
    H = load_heights(path)
    if H["gamma"] is None:
        raise ValueError(f"{path}: no gamma stored (not a ramp cell)")
    res = hy.analyse_ramp(half_density_strobes(H), H["gamma"], H["width"])
    res["surface"] = "half_density"
    return res


def frame_gammas(p: disp.Point, n_frames: int) -> np.ndarray:
    """Γ of every sample frame of a ramp cell: frame f is in period f // spp of the measuring
    window, segment (f // spp) // periods_per_step (the plate_law one_minus_cos switches fall
    on period starts, analysis.cells.quasi2d.cell.check_ramp)."""
    g = np.asarray(p.ramp_gammas(), dtype=float)
    seg = (np.arange(n_frames) // p.samples_per_period) // p.periods_per_step
    return g[np.minimum(seg, g.size - 1)]


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and of its finished children (LAMMPS)."""
    import resource

    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def run_point(p: disp.Point, outdir: str | Path, cell_dir: str | Path,
              predictions: dict | None = None, progress: bool = False) -> dict:
    """One cell: the first study's run and summary, heights.npz, the detector (module
    docstring); a failure at any stage is the summary's status and reason."""
    outdir, cell_dir = Path(outdir), Path(cell_dir)
    t0 = time.perf_counter()
    cpu0 = _cpu_seconds()
    summary = disp.run_point(p, outdir, cell_dir, predictions=predictions, progress=progress,
                             keep_cell=True)
    dcd = cell_dir / "quasi2d.dcd"
    if summary["status"] == "ok":
        try:
            from analysis.cells.quasi2d.runner import load_surface

            t = load_surface(cell_dir)["t"]
            gam = frame_gammas(p, len(t)) if p.gamma_ramp else None
            blob = heights_npz(dcd_frames(p.scene(), dcd), p.width, p.samples_per_period, t,
                               gamma=gam)
            write_bytes_atomic(outdir / "heights.npz", blob)
            if p.gamma_ramp:
                summary["detector"] = {"status": "not analysable", "reason": RAMP_REASON}
                summary["hysteresis"] = detect_ramp(outdir / "heights.npz")
            else:
                summary["detector"] = detect_heights(outdir / "heights.npz")
        except (OSError, ValueError, det.DetectorError) as exc:
            summary["detector"] = {"status": "not analysable",
                                   "reason": f"{type(exc).__name__}: {exc}"}
        summary["stored"] = {"heights.npz": {"ranks": STORE_RANKS, "phases": STORE_PHASES,
                                             "scale": SCALE}}
    summary["detector_commit"] = detector_commit()
    summary["total_wall_seconds"] = time.perf_counter() - t0
    summary["cpu_seconds"] = _cpu_seconds() - cpu0  # this process and LAMMPS (its children)
    summary["command"] = rerun_command(p)
    write_json_atomic(outdir / "summary.json", summary)
    if dcd.exists():
        dcd.unlink()
    return summary


# --------------------------------------------------------------------------- collected cells


def collect_rows(points: str | Path, section: dict | None = None) -> list[dict]:
    """One row per published cell: status, the detector's verdict, lambda +- error, resolution,
    lambda / lambda_exp, measured and estimated cost (estimate from the plan, when planned)."""
    planned = {p.id: p for p in plan(section)} if section and section.get("rows") else {}
    spbs = (section or {}).get("seconds_per_bead_step") or seconds_per_bead_step(
        "studies/quasi2d_dispersion/points")
    out = []
    for f in sorted(Path(points).glob("*/summary.json")):
        try:
            s = read_summary(f, f.parent.name)
        except ValueError as exc:  # a damaged or copied cell (analysis.studyfiles): left out, with why
            out.append({"id": f.parent.name, "status": "not analysable", "reason": str(exc)})
            continue
        d = s.get("detector") or {}
        prm = s.get("params") or {}
        lam = d.get("lambda")
        cost = s.get("cost") or {}
        p = planned.get(s.get("id"))
        out.append({"id": s.get("id"), "status": s.get("status"), "reason": s.get("reason"),
                    "verdict": d.get("verdict", d.get("status")), "mode": d.get("mode"),
                    "lambda": lam, "lambda_err": d.get("lambda_err"),
                    "resolution": d.get("resolution"), "lambda_exp": prm.get("lambda_exp"),
                    "ratio": lam / prm["lambda_exp"] if lam and prm.get("lambda_exp") else None,
                    "phase": d.get("phase"), "wall_seconds": cost.get("wall_seconds"),
                    "total_wall_seconds": s.get("total_wall_seconds"),
                    "cpu_seconds": s.get("cpu_seconds"),
                    "estimated_seconds": estimate_seconds(p, spbs) if p else None,
                    "seconds_per_bead_step": cost.get("seconds_per_bead_step"),
                    "detector_commit": s.get("detector_commit")})
    return out


def _f(v, fmt: str) -> str:
    return "–" if v is None else format(v, fmt)


def collect_table(rows: list[dict]) -> str:
    """The published cells as a Markdown table."""
    head = ["cell", "status", "detector verdict (phase)", "λ (d)", "mode", "resolution",
            "λ/λₑₓₚ", "wall (min)", "CPU (min), measured / estimated"]
    out = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in rows:
        st = r["status"] if r["status"] == "ok" else f"{r['status']}: {r.get('reason')}"
        lam = (f"{r['lambda']:.3g} ± {r['lambda_err']:.2g}" if r.get("lambda") is not None
               else "–")
        res = None if r.get("resolution") is None else 100 * r["resolution"]
        wall = r.get("total_wall_seconds") or r.get("wall_seconds")
        est = r.get("estimated_seconds")
        cpu = r.get("cpu_seconds")
        cells = [f"`{r['id']}`", st, f"{r.get('verdict')} ({r.get('phase')})", lam,
                 _f(r.get("mode"), "d"), _f(res, ".1f") + (" %" if res is not None else ""),
                 _f(r.get("ratio"), ".2f"), _f(wall and wall / 60, ".1f"),
                 f"{_f(cpu and cpu / 60, '.1f')} / {_f(est and est / 60, '.1f')}"]
        out.append("| " + " | ".join(cells) + " |")
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- command line


def study_section(config: str) -> dict:
    """The study's section: the config file's own laid over config/quasi2d_dispersion2.yaml's
    (analysis.study_config; read strictly: duplicate keys, YAML 1.1 numbers, alias bombs refused)."""
    from analysis.study_config import read_section

    return read_section(config, SECTION)


def rerun_command(p: disp.Point) -> str:
    return (f"PYTHONPATH=. python -m analysis.quasi2d.study2 run {p.id} --config config.yaml "
            f"--results results/{SECTION}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(allow_abbrev=False, prog="python -m analysis.quasi2d.study2",
                                 description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    a = sub.add_parser("plan", help="print the point ids in the order of value")
    a.add_argument("--config", default="config.yaml")
    a = sub.add_parser("table", help="print the plan table with estimated CPU time")
    a.add_argument("--config", default="config.yaml")
    a = sub.add_parser("collect", help="print the table of the published cells")
    a.add_argument("--config", default="config.yaml")
    a.add_argument("--points", default=f"studies/{SECTION}/points")
    a = sub.add_parser("run", help="run one point and write its summary")
    a.add_argument("id")
    a.add_argument("--config", default="config.yaml")
    a.add_argument("--results", default=f"results/{SECTION}")
    args = ap.parse_args(argv)
    try:  # everything checked before any work: the config, the section, every point (one line)
        if not Path(args.config).is_file():
            raise disp.StudyError(f"--config: {args.config} is not a file (run from the repository root?)")
        section = study_section(args.config)
        planned = plan(section)
        if args.cmd == "collect" and not Path(args.points).is_dir():
            raise disp.StudyError(f"--points: {args.points} is not a folder")
        if args.cmd == "run" and args.id not in {p.id for p in planned}:
            raise disp.StudyError(f"id: {args.id!r} is not a point of {SECTION}")
        if args.cmd == "run" and Path(args.results).exists() and not Path(args.results).is_dir():
            raise disp.StudyError(f"--results: {args.results} exists and is not a folder")
        return _command(args, section, planned)
    except (disp.StudyError, ValueError, OSError) as exc:  # SceneError and YamlError are ValueErrors
        import sys

        text = f"{exc.filename}: {exc.strerror}" if isinstance(exc, OSError) and exc.strerror else exc
        print(f"python -m analysis.quasi2d.study2: error: {' '.join(str(text).split())}", file=sys.stderr)
        return 2


def _command(args, section: dict, planned: list) -> int:
    from analysis.studyfiles import read_json_object

    if args.cmd == "plan":
        print("\n".join(p.id for p in planned))
    elif args.cmd == "collect":
        print(collect_table(collect_rows(args.points, section)))
    elif args.cmd == "table":
        print(plan_table(plan_rows(section, section.get("committed_first",
                                                        "studies/quasi2d_dispersion/points"))))
    else:
        p = {q.id: q for q in planned}[args.id]
        res = Path(args.results)
        pred_path = res / "predictions" / f"{p.prediction_id}.json"
        if pred_path.exists():
            pred = read_json_object(pred_path, "a prediction")
        else:
            pred = disp.predict(p)
            write_json_atomic(pred_path, pred)
        s = run_point(p, res / "points" / p.id, res / "cells" / p.id, predictions=pred,
                      progress=True)
        d = s.get("detector") or {}
        print(f"point {p.id}: {s['status']} {s.get('reason') or ''} detector: "
              f"{d.get('verdict')} λ = {d.get('lambda')} ± {d.get('lambda_err')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
