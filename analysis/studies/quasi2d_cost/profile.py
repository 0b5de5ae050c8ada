r"""Where the quasi-2D cell's time goes (issue 23): LAMMPS timer profiles, the floor, short runs.

**Profile** (:func:`profile_cell`): the cell of a scene with a short window (``periods`` plate
periods after settling: half transient, half samples with the DCD dump) and ``timer full``; the
sections Pair, Neigh, Comm, Modify, Output and Other of LAMMPS's timing breakdown summed over the
plate-running runs (the settling runs are left out), with the loop time per step and per
bead-step.  LAMMPS does not split Modify per fix, so the overlap guards' share is measured by a
second profile with the guards evaluated (almost) never (``guard_per_tc`` = 1e-3: one evaluation
per 1000 contact times, about one per 3 periods): Modify(guards) = Modify − Modify(no guards).

**Floor** (:func:`floor_input`): the same cell, the same settled packing, with only the pair style
and the time integration: every other fix removed after settling (gravity, plate, side walls,
guards), thermo and dumps off, run for the same number of steps.  The packing is at rest, so the
neighbour list is almost never rebuilt: the floor is Pair + integration of a dense packing, the
least a step of this cell can cost with this pair style.

**Short runs** (:func:`short_run`): a cell of ``periods`` periods (half transient, half samples)
with given performance knobs, its loop times and, for the physics check, the dumped trajectory.
"""

from __future__ import annotations

import math
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

from analysis.scene import Scene
from analysis.cells.quasi2d.cell import child_env, compose_input, lmp_command, performance_settings, timing

SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")
_LOOP = re.compile(r"^Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
_SECTION = re.compile(r"^(Pair|Bond|Kspace|Neigh|Comm|Output|Modify|Other)\s*\|(.*)$")
_CPU = re.compile(r"^([\d.]+)% CPU use with (\d+) MPI tasks x (\d+) OpenMP threads")
NO_GUARDS = 1e-3  # guard_per_tc of a profile without overlap guards (one check per 1000 t_c)


def loadavg() -> str:
    """The 1, 5 and 15 minute load averages of the machine (``/proc/loadavg``)."""
    try:
        return " ".join(Path("/proc/loadavg").read_text().split()[:3])
    except OSError:
        return "unknown"


def parse_timings(log_text: str) -> list[dict]:
    """Every run's timing block of a LAMMPS log: loop seconds, steps, atoms, sections (avg s)."""
    runs, cur = [], None
    for line in log_text.splitlines():
        m = _LOOP.match(line)
        if m:
            cur = {"loop": float(m.group(1)), "procs": int(m.group(2)), "steps": int(m.group(3)),
                   "atoms": int(m.group(4)), "sections": {}, "section_cpu": {},
                   "cpu_percent": None}
            runs.append(cur)
            continue
        if cur is None:
            continue
        c = _CPU.match(line)
        if c:
            cur["cpu_percent"] = float(c.group(1))
            cur["threads"] = int(c.group(3))
        s = _SECTION.match(line)
        if s:
            cols = [x.strip() for x in s.group(2).split("|")]
            # Section | min | avg | max | %varavg [| %CPU with timer full] | %total
            try:
                cur["sections"][s.group(1)] = float(cols[1])
            except (ValueError, IndexError):
                continue
            cpu = cols[4] if len(cols) == 6 else ""
            # CPU seconds of the section: its wall time times its %CPU (timer full); Other has
            # no %CPU column: the run's overall CPU use
            frac = float(cpu) / 100.0 if cpu else (cur["cpu_percent"] or 100.0) / 100.0
            cur["section_cpu"][s.group(1)] = float(cols[1]) * frac
    return runs


def plate_runs(runs: list[dict], n: int = 2) -> dict:
    """The last ``n`` runs (the plate-running ones of quasi2d.lmp) summed."""
    sel = runs[-n:]
    out = {"loop": sum(r["loop"] for r in sel), "steps": sum(r["steps"] for r in sel),
           "atoms": sel[-1]["atoms"] if sel else 0,
           "sections": {k: sum(r["sections"].get(k, 0.0) for r in sel) for k in SECTIONS},
           "section_cpu": {k: sum(r["section_cpu"].get(k, 0.0) for r in sel) for k in SECTIONS}}
    # timer full: the sections' CPU; timer loop (no sections): the loop time × its CPU use
    out["cpu_loop"] = (sum(out["section_cpu"].values()) if any(out["section_cpu"].values()) else
                       sum(r["loop"] * (r["cpu_percent"] or 100.0) / 100.0 for r in sel))
    out["per_step"] = out["loop"] / out["steps"] if out["steps"] else None
    out["per_bead_step"] = out["per_step"] / out["atoms"] if out["steps"] else None
    # the same per CPU second (what a step costs on a core of its own)
    out["cpu_per_bead_step"] = (out["cpu_loop"] / out["steps"] / out["atoms"]
                                if out["steps"] else None)
    return out


def short_scene(scene: Scene, periods: float) -> Scene:
    """``scene`` with a window of ``periods`` periods: half transient, half measured."""
    spp = scene.samples_per_period
    tr = round(periods / 2 * spp) / spp
    data = scene.to_dict()
    data.update(transient=tr, measure=max(periods - tr, 1.0 / spp * 2))
    return Scene.from_dict(data)


#: profiles settle to a kinetic energy per bead of 1e-4 (the cells: 1e-6): the settling runs are
#: not profiled, and the packing is at rest either way (speeds ~0.01 against the plate's ~3)
PROFILE_SETTLE = {"ke_settle": 1e-4}


def floor_input(scene: Scene, performance: dict | None = None) -> str:
    """The floor input (module docstring): settle, then only pair + integration for the steps of
    the scene's plate-running window, no thermo, no dump, ``timer full``."""
    tm = timing(scene)
    text = compose_input(scene, performance=performance,
                         overrides={"timer": "full", **PROFILE_SETTLE})
    head, sep, _ = text.partition("# ---- the vibrating plate")
    if not sep:
        raise ValueError("quasi2d.lmp has no '# ---- the vibrating plate' section")
    fixes = [m.group(1) for m in re.finditer(r"^fix\s+(\S+)", head, re.M)]
    gone = set(re.findall(r"^unfix\s+(\S+)", head, re.M))
    drop = [f for f in dict.fromkeys(fixes) if f not in gone and f != "integrate"]
    lines = ["# ---- the floor: only the pair style and the time integration ----",
             *(f"unfix           {f}" for f in drop),
             "thermo_modify   lost ignore",
             "thermo          0",
             f"run             {tm.steps}",
             'print           "quasi2d: floor done"']
    return head + "\n".join(lines) + "\n"


#: the segments of :func:`fix_ladder_input`, in order: each adds one fix to the one before
FIX_LADDER = ("pair + integration", "+ side walls", "+ plate", "+ gravity", "+ plate guard",
              "+ pair guard")


def fix_ladder_input(scene: Scene, steps: int, performance: dict | None = None) -> str:
    """Modify per fix: after settling, the floor, then the fixes added back one at a time
    (:data:`FIX_LADDER`: the plate before gravity, so that no bead falls out of the cell), each
    segment a run of ``steps`` steps; thermo off, no dump.  The difference of Modify between two
    segments is the added fix's cost (per atom and step, whatever the beads do meanwhile)."""
    text = compose_input(scene, performance=performance,
                         overrides={"timer": "full", **PROFILE_SETTLE})
    head, sep, rest = text.partition("# ---- the vibrating plate")
    plate = sep + rest.split("# @run")[0]

    def line(where: str, name: str) -> str:
        m = re.search(rf"^fix\s+{name}\s.*$", where, re.M)
        if not m:
            raise ValueError(f"the composed input has no fix {name}")
        return m.group(0)

    guard = line(plate, "plate_guard")
    plate = plate.replace(guard, "")
    fixes = [m.group(1) for m in re.finditer(r"^fix\s+(\S+)", head, re.M)]
    gone = set(re.findall(r"^unfix\s+(\S+)", head, re.M))
    drop = [f for f in dict.fromkeys(fixes) if f not in gone and f != "integrate"]
    seg = [f"run             {int(steps)}"]
    out = [*(f"unfix           {f}" for f in drop), "thermo_modify   lost ignore", "thermo 0",
           *seg, line(head, "side_walls"), *seg,
           plate, "thermo_modify   lost ignore", "thermo 0", *seg, line(head, "gravity"), *seg,
           guard, *seg,
           line(head, "pair_guard"), *seg, 'print           "quasi2d: fix ladder done"']
    return head + "# ---- the fix ladder (Modify per fix) ----\n" + "\n".join(out) + "\n"


def fix_ladder(scene: Scene, steps: int | None = None, workdir: str | Path | None = None,
               performance: dict | None = None) -> dict:
    """Run :func:`fix_ladder_input` (``steps`` per segment; default one period): the CPU of
    Modify per segment and per added fix."""

    steps = steps or timing(scene).M
    own = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="q2d_fixes_")) if own else Path(workdir)
    wd.mkdir(parents=True, exist_ok=True)
    load0 = loadavg()
    try:
        out = _run(scene, fix_ladder_input(scene, steps, performance), wd)
    finally:
        if own:
            shutil.rmtree(wd, ignore_errors=True)
    segs = out["runs"][-len(FIX_LADDER):]
    rows, prev = [], None
    for name, r in zip(FIX_LADDER, segs):
        mod = r["section_cpu"].get("Modify", 0.0)
        rows.append({"segment": name, "steps": r["steps"], "modify_cpu": mod,
                     "pair_cpu": r["section_cpu"].get("Pair", 0.0),
                     "loop_cpu": sum(r["section_cpu"].values()),
                     "added_modify_cpu": None if prev is None else mod - prev})
        prev = mod
    return {"steps": steps, "nbeads": timing(scene).nbeads, "segments": rows,
            "wall_seconds": out["wall_seconds"], "cpu_seconds": out["cpu_seconds"],
            "load_before": load0, "load_after": loadavg()}


def _run(scene: Scene, text: str, wd: Path, threads: int = 1) -> dict:
    """Run an input text in ``wd``; return wall and CPU seconds and the parsed timings."""
    from analysis.cells.quasi2d.runner import ERROR_LINE, children_cpu

    (wd / "in.lmp").write_text(text)
    cmd = lmp_command(scene, "in.lmp", "log.lammps", threads=threads)
    t0, c0 = time.perf_counter(), children_cpu()
    proc = subprocess.run(cmd, cwd=wd, env=child_env(threads), capture_output=True, text=True)
    wall, cpu = time.perf_counter() - t0, children_cpu() - c0
    log = (wd / "log.lammps").read_text() if (wd / "log.lammps").exists() else ""
    err = [ln for ln in proc.stdout.splitlines() if ERROR_LINE.match(ln)]  # screen: no input echo
    if proc.returncode != 0 or err:
        err = err or [proc.stdout[-300:] + proc.stderr[-300:]]
        raise RuntimeError(f"LAMMPS failed in {wd}: {err[-1]}")
    return {"wall_seconds": wall, "cpu_seconds": cpu, "runs": parse_timings(log)}


def profile_cell(scene: Scene, periods: float = 4.0, performance: dict | None = None,
                 floor: bool = False, workdir: str | Path | None = None) -> dict:
    """Profile (or, with ``floor``, the floor of) ``scene`` over ``periods`` periods."""

    sc = short_scene(scene, periods)
    perf = performance_settings(performance)
    own = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="q2d_profile_")) if own else Path(workdir)
    wd.mkdir(parents=True, exist_ok=True)
    text = floor_input(sc, perf) if floor else compose_input(
        sc, performance=perf, overrides={"timer": "full", **PROFILE_SETTLE})
    load0 = loadavg()
    try:
        out = _run(sc, text, wd, perf["threads"])
    finally:
        if own:
            shutil.rmtree(wd, ignore_errors=True)
    runs = out.pop("runs")
    out.update(plate_runs(runs, 1 if floor else 2), periods=periods, floor=floor,
               nbeads=timing(sc).nbeads, width=sc.width, performance=perf,
               load_before=load0, load_after=loadavg(),
               kn=sc.lammps.kn, dt_fraction=sc.lammps.dt_fraction)
    return out


def profile_suite(scene: Scene, widths=(95.0, 190.0, 380.0), periods: float = 4.0,
                  out: str | Path | None = None, progress=print,
                  workdir: str | Path | None = None, performance: dict | None = None) -> dict:
    """The profile of ``scene``, without guards, its floor, Modify per fix, and the profile at
    each width, all with the performance knobs ``performance``; written as JSON to ``out``
    after every run (a killed suite keeps what it measured)."""
    import json

    from analysis.io import write_json_atomic

    res: dict = {"scene": scene.to_dict(), "periods": periods, "runs": {}}
    if out and Path(out).exists():  # resume: keep what an earlier suite measured
        old = json.loads(Path(out).read_text())
        if old.get("scene") == res["scene"] and old.get("periods") == periods:
            res = old

    def one(key, sc, **kw):
        if key in res["runs"]:
            return res["runs"][key]
        wd = None if workdir is None else Path(workdir) / key
        kw["performance"] = {**(performance or {}), **kw.get("performance", {})}
        t = profile_cell(sc, periods, workdir=wd, **kw)
        res["runs"][key] = t
        if out:
            write_json_atomic(Path(out), res)
        progress(f"{key}: loop {t['loop']:.3g} s over {t['steps']} steps, "
                 f"{t['per_bead_step'] * 1e9:.1f} ns per bead-step (wall; "
                 f"{t['cpu_per_bead_step'] * 1e9:.1f} ns CPU), CPU {t['cpu_seconds']:.3g} s, "
                 f"load {t['load_before']}")
        return t

    one("cell", scene)
    one("no_guards", scene, performance={"guard_per_tc": NO_GUARDS})
    one("floor", scene, floor=True)
    if "fix_ladder" not in res:
        res["fix_ladder"] = fix_ladder(scene, workdir=None if workdir is None
                                       else Path(workdir) / "fix_ladder", performance=performance)
        if out:
            write_json_atomic(Path(out), res)
        progress("fix ladder: " + ", ".join(f"{r['segment']} {r['added_modify_cpu']:.3g} s"
                                            for r in res["fix_ladder"]["segments"][1:]))
    for w in widths:
        if w != scene.width:
            data = scene.to_dict()
            data["width"] = w
            one(f"width_{w:g}", Scene.from_dict(data))
    json.dumps(res)
    return res


# --------------------------------------------------------------------------- short timing runs


def short_run(scene: Scene, periods: float = 10.0, performance: dict | None = None,
              workdir: str | Path | None = None) -> dict:
    """A cell of ``periods`` periods through the driver (dump, analysis) with the given knobs
    (settled to :data:`PROFILE_SETTLE`): wall and CPU seconds, the plate runs' loop time and CPU
    split, and the dumped surface."""
    from analysis.cells.quasi2d.runner import simulate

    sc = short_scene(scene, periods)
    own = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="q2d_short_")) if own else Path(workdir)
    load0, t0 = loadavg(), time.perf_counter()
    try:
        traj = simulate(sc, workdir=wd, performance=performance, overrides=PROFILE_SETTLE)
        runs = parse_timings((wd / "log.lammps").read_text())
    finally:
        if own:
            shutil.rmtree(wd, ignore_errors=True)
    tm = timing(sc)
    plate = plate_runs(runs, 2)
    return {"periods": periods, "performance": traj.extra["performance"],
            "nprocs": sc.lammps.nprocs, "nbeads": tm.nbeads, "steps": tm.steps,
            "settle_step": traj.extra["settle_step"],
            "wall_seconds": time.perf_counter() - t0, "lammps_seconds": traj.wall_seconds,
            "cpu_seconds": traj.extra["cpu_seconds"], "loop": plate["loop"],
            "cpu_loop": plate["cpu_loop"],
            "section_cpu": plate["section_cpu"], "load_before": load0, "load_after": loadavg(),
            "h": traj.h, "z": traj.z}


def _block_stat(x, block: int):
    import numpy as np

    x = np.asarray(x, dtype=float)
    nb = x.size // block
    b = x[:nb * block].reshape(nb, block).mean(axis=1)
    return float(x.mean()), float(b.std(ddof=1) / math.sqrt(nb)) if nb > 1 else math.inf


def physics_check(a: dict, b: dict, spp: int) -> dict:
    """Is ``b``'s trajectory ``a``'s?  ``identical`` when the dumped surfaces are equal to the bit;
    otherwise ``same statistics`` when the mean surface height and the relief's rms (per frame,
    averaged) agree within 2 sqrt(se_a² + se_b²), se from block means of one period."""
    import numpy as np

    ha, hb = np.asarray(a["h"]), np.asarray(b["h"])
    if ha.shape == hb.shape and np.array_equal(ha, hb, equal_nan=True):
        return {"verdict": "identical"}
    out = {}
    ok = True
    for name, f in (("mean height", lambda h: np.nanmean(h, axis=1)),
                    ("relief rms", lambda h: np.nanstd(h, axis=1))):
        (ma, ea), (mb, eb) = _block_stat(f(ha), spp), _block_stat(f(hb), spp)
        agree = abs(ma - mb) <= 2.0 * math.hypot(ea, eb)
        ok &= agree
        out[name] = {"a": ma, "a_err": ea, "b": mb, "b_err": eb, "agree": bool(agree)}
    first = int(np.argmax(np.any(ha != hb, axis=1))) if ha.shape == hb.shape else 0
    out.update(verdict="same statistics" if ok else "DIFFERENT statistics",
               first_different_frame=first)
    return out


#: the performance-only variants of :func:`perf_suite`: name -> (performance knobs, nprocs)
PERF_VARIANTS = {
    "guard_per_tc 1": ({"guard_per_tc": 1.0}, 1),
    "thermo_per_period 1": ({"thermo_per_period": 1}, 1),
    "skin 0.5": ({"skin": 0.5}, 1),
    "neigh_every 2": ({"neigh_every": 2}, 1),
    "sort_every 0 (off)": ({"sort_every": 0}, 1),
    "2 MPI ranks": ({}, 2),
    "2 OpenMP threads": ({"threads": 2}, 1),
}


def _with_nprocs(scene: Scene, nprocs: int) -> Scene:
    data = scene.to_dict()
    data["lammps"] = {**data["lammps"], "nprocs": nprocs}
    return Scene.from_dict(data)


def side_by_side(scenes: list[Scene], periods: float, performance: dict | None = None) -> dict:
    """Independent cells at the same time, one process each: wall and CPU of the batch."""
    import concurrent.futures as cf

    from analysis.cells.quasi2d.runner import children_cpu

    t0, c0 = time.perf_counter(), children_cpu()
    with cf.ThreadPoolExecutor(len(scenes)) as ex:
        res = list(ex.map(lambda s: short_run(s, periods, performance), scenes))
    return {"cells": len(scenes), "wall_seconds": time.perf_counter() - t0,
            "cpu_seconds": children_cpu() - c0, "runs": res}


def _public(r: dict) -> dict:
    return {k: v for k, v in r.items() if k not in ("h", "z")}


def perf_suite(scene: Scene, periods: float = 10.0, base: dict | None = None,
               variants: dict | None = None, out: str | Path | None = None,
               progress=print) -> dict:
    """Each performance variant against the baseline (``base`` knobs): timings and the physics
    check (:func:`physics_check`); a second baseline at the end shows the timing noise; then two
    baseline cells side by side.  JSON to ``out`` after every run."""
    from analysis.io import write_json_atomic

    variants = PERF_VARIANTS if variants is None else variants
    res: dict = {"scene": scene.to_dict(), "periods": periods, "base": dict(base or {}),
                 "runs": {}}

    def save():
        if out:
            write_json_atomic(Path(out), res)

    def show(name, r):
        progress(f"{name}: CPU {r['cpu_seconds']:.3g} s, loop {r['loop']:.3g} s, wall "
                 f"{r['wall_seconds']:.3g} s, load {r['load_before']}"
                 + (f", {r['check']['verdict']}" if "check" in r else ""))

    ref = short_run(scene, periods, base)
    res["runs"]["baseline"] = _public(ref)
    show("baseline", ref)
    save()
    for name, (perf, nprocs) in variants.items():
        try:
            r = short_run(_with_nprocs(scene, nprocs), periods, {**(base or {}), **perf})
        except Exception as exc:  # a variant that fails is a result, the suite goes on
            res["runs"][name] = {"status": "failed", "reason": f"{type(exc).__name__}: {exc}"}
            progress(f"{name}: failed: {exc}")
            save()
            continue
        r["check"] = physics_check(ref, r, scene.samples_per_period)
        res["runs"][name] = _public(r)
        show(name, r)
        save()
    again = short_run(scene, periods, base)
    again["check"] = physics_check(ref, again, scene.samples_per_period)
    res["runs"]["baseline again"] = _public(again)
    show("baseline again", again)
    save()
    data = scene.to_dict()
    data["seed"] = scene.seed + 1
    sbs = side_by_side([scene, Scene.from_dict(data)], periods, base)
    res["runs"]["2 cells side by side"] = {**_public(sbs), "runs": [_public(r) for r in sbs["runs"]]}
    progress(f"2 cells side by side: wall {sbs['wall_seconds']:.3g} s, CPU {sbs['cpu_seconds']:.3g} s")
    save()
    return res
