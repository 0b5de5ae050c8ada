"""The soft-sphere solver: LAMMPS runs of the 1D column from ``lammps_inputs/``.

The input a LAMMPS user can run by hand is ``lammps_inputs/column1d.lmp``
(parameters as index variables) plus one fragment per effect in
``lammps_inputs/effects/``.  :func:`compose_input` turns a scene into one flat
input: the base with the scene's values filled in and only the fragments of the
effects the scene lists inlined (``python -m analysis lammps ... --print-input``).

:func:`simulate` runs it through the LAMMPS Python module
(:func:`analysis.lammps_env.lammps`): the setup part of the input, then the run
in chunks of about a second of work (:class:`ChunkedRunner`), with progress,
checks between chunks (NaN, lost atoms) and overlap guards inside LAMMPS
(``fix halt`` in the normal and plate fragments).  The log, the input and the
dump go in the run's own folder; the dump is written under a ``.part`` name and
renamed when the run is complete, and :func:`run` writes ``result.json`` through
:mod:`analysis.io`, so nothing half-written looks finished.  Every path handed to
LAMMPS goes through :func:`lmp_path` (quoted when it holds spaces).  A failed run raises
:class:`~analysis.errors.SimulationError` naming the scene and the step.

Time step and its two-body checks: :mod:`analysis.lammps_timing` (re-exported here).

The helpers (:func:`contact_time`, :func:`timing`, :func:`discrete_restitution`,
:func:`check_timestep`, :class:`ChunkedRunner`, :func:`compose`) are public so
the quasi-2D driver can reuse them.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import tempfile
import time
from pathlib import Path

import numpy as np

from .effects import EFFECTS
from .errors import SceneError, SimulationError, UnsupportedEffect
from .io import write_json_atomic, write_text_atomic
from .lammps_timing import (E_TOLERANCE, PAIR, STABILITY_LIMIT, WALL, Timing,  # noqa: F401
                            check_timestep, contact_time, damping_prefactor, discrete_collision,
                            discrete_restitution, hertz_reference_speed, lowest_column_frequency,
                            max_contact_frequency, static_overlaps, timing)
from .scene import Scene
from .trajectory import Progress, Trajectory

INPUTS = Path(__file__).resolve().parent.parent / "lammps_inputs"
BASE_INPUT = {"column1d": INPUTS / "column1d.lmp"}

#: effects this driver can simulate for the 1D column
SUPPORTED_EFFECTS = ("gravity", "plate", "normal", "friction", "rolling", "rotation", "drag")

RUN_MARKER = "# @run"
#: target wall time of one chunk of the run (progress is reported after each; results do not
#: depend on it)
CHUNK_SECONDS = 1.0


# =========================================================================== input


def lmp_value(v) -> str:
    """A value as LAMMPS input text: shortest exact float text, plain ints and strings."""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if v.is_integer() and abs(v) < 1e15:
            return str(int(v))
        return repr(v)
    return str(v)


def check_supported(scene: Scene) -> None:
    """Refuse, before anything runs, a scene this driver cannot simulate."""
    if scene.geometry != "column1d":
        raise SceneError("geometry", scene.geometry,
                         "column1d for analysis.lammps_driver (quasi2d runs through analysis.quasi2d)")
    for eff in scene.effects:
        if eff.name not in SUPPORTED_EFFECTS:
            raise UnsupportedEffect("lammps (column1d)", eff.name, SUPPORTED_EFFECTS)
    for field, e in (("e", scene.e), ("e_wall", scene.e_wall)):
        if not e > 0.0:
            raise SceneError(field, e, "e > 0 for LAMMPS: damping coeff_restitution needs ln(e) "
                             "(a soft contact cannot be perfectly plastic)")
    if scene.lammps.nprocs != 1:
        raise SceneError("lammps.nprocs", scene.lammps.nprocs,
                         "1 for the 1D column (N beads gain nothing from domain decomposition)")


#: characters that make a path more than one LAMMPS word: white space, comment, variable, quotes
_LMP_SPECIAL = re.compile(r"[\s#$'\"]")


def lmp_path(path) -> str:
    """A path as the value of a LAMMPS ``index`` variable that stays one word where it is used.

    A plain path is returned unchanged.  One with white space, ``#`` or ``$`` is wrapped as
    ``'"path"'``: the variable then holds ``"path"`` with its double quotes, and ``${var}``
    substituted into a command (``dump ... ${dumpfile} ...``) is one quoted argument.  Quote
    characters themselves cannot be passed that way and are refused.
    """
    text = str(path)
    if not _LMP_SPECIAL.search(text):
        return text
    if "'" in text or '"' in text:
        raise SceneError("workdir", text, "a path without quote characters (' or \") for LAMMPS")
    return "'\"" + text + "\"'"


def lammps_values(scene: Scene, dumpfile: str = "column1d.dump") -> dict[str, str]:
    """The LAMMPS index variables of ``scene`` (name -> input text)."""
    ls = scene.lammps
    vals = {
        "N": scene.N, "omega": scene.omega, "a": scene.a, "e": scene.e, "e_wall": scene.e_wall,
        "plate_law": scene.plate_law, "transient": scene.transient, "measure": scene.measure,
        "samples_per_period": scene.samples_per_period, "seed": scene.seed,
        "initial": scene.initial, "initial_gap": scene.initial_gap,
        "normal": ls.normal, "kn": ls.kn, "dt_fraction": ls.dt_fraction,
        "max_overlap": ls.max_overlap, "dumpfile": lmp_path(dumpfile), "inputs": lmp_path(INPUTS),
    }
    for name in EFFECTS:
        vals[f"use_{name}"] = 1 if scene.has(name) else 0
    for eff in scene.effects:
        for key, v in eff.params:
            vals[f"{eff.name}_{key}"] = v
    return {k: lmp_value(v) for k, v in vals.items()}


_VAR_INDEX = re.compile(r"^(\s*variable\s+)(\w+)(\s+index\s+)(\S+)(.*)$")
_EFFECT_LINE = re.compile(r"#\s*@effect\s+(\w+)")


def fill_index_defaults(lines, values: dict[str, str]) -> list[str]:
    out = []
    for line in lines:
        m = _VAR_INDEX.match(line)
        if m and m.group(2) in values and not m.group(4).startswith('"'):
            line = f"{m.group(1)}{m.group(2)}{m.group(3)}{values[m.group(2)]}{m.group(5)}"
        out.append(line)
    return out


def compose(base: Path, scene: Scene, values: dict[str, str], fragments: Path) -> str:
    """Flatten ``base``: fill in index defaults, inline the listed effects' fragments, drop switches."""
    out = []
    for line in base.read_text().splitlines():
        if "# @switch" in line:
            continue
        m = _EFFECT_LINE.search(line)
        if m:
            name = m.group(1)
            if scene.has(name):
                frag = fragments / f"{name}.lmp"
                out.append(f"# ==== effect {name} (lammps_inputs/effects/{name}.lmp) ====")
                out.extend(fill_index_defaults(frag.read_text().splitlines(), values))
                out.append(f"# ==== end of effect {name} ====")
            continue
        out.append(line)
    out = fill_index_defaults(out, values)
    return "\n".join(out) + "\n"


def compose_input(scene: Scene, dumpfile: str = "column1d.dump") -> str:
    """The complete LAMMPS input of ``scene``: base + only the listed effects, with its values."""
    check_supported(scene)
    text = compose(BASE_INPUT[scene.geometry], scene, lammps_values(scene, dumpfile),
                   INPUTS / "effects")
    head = (f"# composed by analysis.lammps_driver for scene {scene.label}\n"
            f"# effects: {', '.join(scene.effect_names)}\n"
            f"# run by hand: lmp -in <this file>\n")
    return head + text


def split_at_run(text: str) -> tuple[str, str]:
    """(setup part, the final run part) of a composed input, split at the ``# @run`` marker."""
    idx = text.find(RUN_MARKER)
    if idx < 0:
        raise ValueError("composed input has no '# @run' marker")
    return text[:idx], text[idx:]


# =========================================================================== running


_STEP_RE = re.compile(r"on step (\d+)")
_GUARD_RE = re.compile(r"Fix halt condition for fix-id (\w+) met on step (\d+) with value (\S+)")


class ChunkedRunner:
    """Runs an initialized LAMMPS instance to ``last_step`` in chunks, with checks and progress.

    Between chunks it checks that all atoms are there and that positions and
    velocities are finite; inside LAMMPS ``fix halt`` guards abort on excess
    overlap.  Any LAMMPS error becomes a SimulationError naming scene and step.

    Chunks are sized by wall time, not by periods: the first is 1/64 of a period
    (``unit`` steps), each next one about ``chunk_seconds`` of work at the rate
    measured so far (at most 4x the last one, at least one step), so progress is
    reported every few seconds even when one period costs minutes (N = 1e5, or
    N = 1000 at 17 s per period).  Where a run is cut does not change the
    trajectory (tests/test_progress.py).  ``clock`` (seconds) sizes the chunks;
    a test passes a fake one.
    """

    def __init__(self, lmp, label: str, n_atoms: int, unit: int, step0: int = 0,
                 progress: Progress | None = None, chunk_seconds: float = 1.0,
                 dt: float | None = None, clock=time.perf_counter):
        self.lmp, self.label, self.n_atoms, self.unit = lmp, label, n_atoms, int(unit)
        self.dt = dt
        self.step0, self.progress, self.chunk_seconds = step0, progress, chunk_seconds
        self.clock = clock
        self.first = True
        self.run_seconds = 0.0  # wall time inside LAMMPS run commands
        self.run_cpu_seconds = 0.0  # CPU time of this process inside them
        self.chunks = 0  # run commands issued

    def step(self) -> int:
        return int(self.lmp.extract_global("ntimestep"))

    def fail(self, what: str, step: int | None = None):
        step = self.step() if step is None else step
        where = f"step {step}"
        if self.dt is not None:
            where += f" (t = {(step - self.step0) * self.dt:.6g}, {(step - self.step0) / self.unit:.4g} periods)"
        raise SimulationError(self.label, where, what)

    def command(self, cmd: str):
        try:
            self.lmp.command(cmd)
        except Exception as exc:  # LAMMPS raises plain Exception with its ERROR text
            msg = " ".join(str(exc).split())
            m = _STEP_RE.search(msg)
            g = _GUARD_RE.search(msg)
            if g:
                what = {"pair_guard": "bead-bead overlap", "plate_guard": "bead-plate overlap"}.get(
                    g.group(1), f"fix {g.group(1)} condition")
                msg = (f"{what} {float(g.group(3)):.4g} d exceeds lammps.max_overlap "
                       f"(LAMMPS: {msg})")
            else:
                msg = f"LAMMPS error: {msg}"
            self.fail(msg, int(m.group(1)) if m else None)

    def check(self):
        natoms = int(self.lmp.get_natoms())
        if natoms != self.n_atoms:
            self.fail(f"lost atoms: {self.n_atoms - natoms} of {self.n_atoms}")
        x = self.lmp.numpy.extract_atom("x")
        v = self.lmp.numpy.extract_atom("v")
        if not (np.all(np.isfinite(x)) and np.all(np.isfinite(v))):
            self.fail("NaN or inf in positions or velocities")

    def next_chunk(self, k: int, spent: float) -> int:
        """Steps of the next chunk after one of ``k`` steps that took ``spent`` seconds."""
        if spent <= 0:
            return 4 * k
        return max(1, min(4 * k, int(self.chunk_seconds / spent * k)))

    def run_to(self, last_step: int):
        n = max(1, self.unit // 64)
        while True:
            now = self.step()
            left = last_step - now
            if left <= 0:
                break
            k = min(n, left)
            t0, c0, w0 = time.perf_counter(), time.process_time(), self.clock()
            self.command(f"run {k} post no" if self.first else f"run {k} pre no post no")
            self.first = False
            self.chunks += 1
            self.run_seconds += time.perf_counter() - t0
            self.run_cpu_seconds += time.process_time() - c0
            spent = self.clock() - w0
            self.check()
            if self.progress is not None:
                self.progress((self.step() - self.step0) / self.unit)
            n = self.next_chunk(k, spent)


def _overlap_stats(scene: Scene, t: np.ndarray, z: np.ndarray) -> dict:
    """Overlaps seen in the samples: bead-bead 1 - (z_{i+1} - z_i), bead-plate 1/2 - (z_1 - z_p)."""
    zp, _ = scene.plate(t)
    pair = 1.0 - np.diff(z, axis=1)
    wall = 0.5 - (z[:, 0] - zp)
    st = static_overlaps(scene)
    return {
        "max_pair_overlap": float(pair.max()),
        "max_wall_overlap": float(wall.max()),
        "mean_pair_overlap_in_contact": float(pair[pair > 0].mean()) if np.any(pair > 0) else 0.0,
        "fraction_pair_contacts": float(np.mean(pair > 0)),
        "static_wall_overlap": st["wall"],
        "static_pair_overlap_bottom": float(st["pair"][0]) if st["pair"].size else 0.0,
    }


def _lammps_version(lmp) -> str:
    import importlib.metadata as md

    try:
        pkg = md.version("lammps")
    except md.PackageNotFoundError:  # pragma: no cover
        pkg = "?"
    return f"{lmp.version()} (python package lammps {pkg})"


def setup(scene: Scene, workdir, tm: Timing | None = None, dumpfile: str = "samples.dump.part"):
    """A LAMMPS instance with the setup part of ``scene``'s input executed (ready for the run).

    Writes ``in.lmp`` (the complete input, runnable by hand in ``workdir``),
    ``in.setup.lmp`` (what is executed here) and ``log.lammps`` into
    ``workdir``; the dump goes to ``workdir/dumpfile``.  Checks that LAMMPS
    derived the same time step and sample steps as :func:`timing`.  The caller
    closes the instance.
    """
    from .lammps_env import lammps

    check_supported(scene)
    tm = tm or timing(scene)
    wd = Path(workdir)
    wd.mkdir(parents=True, exist_ok=True)
    for name in (dumpfile, "samples.dump", "result.json"):
        if (wd / name).exists():
            (wd / name).unlink()
    write_text_atomic(wd / "in.lmp", compose_input(scene, dumpfile="samples.dump"))
    setup_text, _ = split_at_run(compose_input(scene, dumpfile=str(wd / dumpfile)))
    setup_file = wd / "in.setup.lmp"
    write_text_atomic(setup_file, setup_text)
    lmp = lammps(cmdargs=["-screen", "none", "-log", str(wd / "log.lammps"), "-nocite"])
    try:
        try:
            lmp.file(str(setup_file))
        except Exception as exc:
            msg = " ".join(str(exc).split())
            raise SimulationError(scene.label, f"setup (step {int(lmp.extract_global('ntimestep'))})",
                                  f"LAMMPS error: {msg}") from None
        # LAMMPS derived dt and the step numbers itself; they must be ours
        got = {k: lmp.extract_variable(k) for k in
               ("M", "plate_step0", "first_sample", "last_sample", "sample_every")}
        want = {"M": tm.steps_per_period, "plate_step0": tm.plate_step0,
                "first_sample": tm.first_sample, "last_sample": tm.last_sample,
                "sample_every": tm.sample_every}
        if any(round(got[k]) != want[k] for k in want) or \
                abs(lmp.extract_global("dt") - tm.dt) > 1e-12 * tm.dt:
            raise RuntimeError(f"column1d.lmp and lammps_driver.timing disagree: {got} vs {want}, "
                               f"dt {lmp.extract_global('dt')} vs {tm.dt}")
    except BaseException:
        lmp.close()
        raise
    return lmp


def simulate(scene: Scene, workdir=None, progress: bool = False) -> Trajectory:
    """Run ``scene`` with LAMMPS and return the sampled heights (scene coordinates)."""
    from .dumps import read_column

    check_supported(scene)
    tm = timing(scene)
    stability = check_timestep(scene, tm)
    own_tmp = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="lammps_")) if own_tmp else Path(workdir)
    dump_part = wd / "samples.dump.part"
    dump_final = wd / "samples.dump"
    t_wall = time.perf_counter()
    try:
        lmp = setup(scene, wd, tm)
        try:
            version = _lammps_version(lmp)
            prog = Progress(f"lammps {scene.label}", scene.transient + scene.measure,
                            enabled=progress)
            runner = ChunkedRunner(lmp, scene.label, scene.N, tm.steps_per_period,
                                   step0=tm.plate_step0, progress=prog, dt=tm.dt,
                                   chunk_seconds=CHUNK_SECONDS)
            runner.run_to(tm.last_sample)
            steps = runner.step()
            run_seconds, run_cpu = runner.run_seconds, runner.run_cpu_seconds
            prog(scene.transient + scene.measure)
        finally:
            lmp.close()
    except SimulationError as exc:  # point at the log, which stays
        raise SimulationError(exc.scene_label, exc.where,
                              f"{exc.what} (log: {wd / 'log.lammps'})") from None
    seconds = time.perf_counter() - t_wall
    os.replace(dump_part, dump_final)

    zoff = math.ceil(scene.a) + 1.0
    prof = read_column(dump_final, tm.dt, scene.samples_per_period, z_offset=zoff)
    res = prof.results
    if res.z.shape != (tm.n_samples, scene.N) or not np.array_equal(res.steps, tm.sample_steps()):
        raise SimulationError(scene.label, f"step {steps}",
                              f"dump has {res.z.shape[0]} frames at unexpected steps "
                              f"(want {tm.n_samples} from step {tm.first_sample} every {tm.sample_every})")
    if res.order_violations:
        raise SimulationError(scene.label, f"step {steps}",
                              f"beads passed through each other in {res.order_violations} samples")
    t = tm.scene_time(res.steps)
    extra = {
        "kn": scene.lammps.kn, "dt": tm.dt, "steps": int(steps - tm.plate_step0),
        "lammps_version": version, "normal": scene.lammps.normal,
        "t_c": tm.tc, "t_c_pair": tm.tc_pair, "t_c_wall": tm.tc_wall,
        "dt_fraction_realized": tm.realized_fraction, "steps_per_period": tm.steps_per_period,
        "seconds_per_period": seconds / (scene.transient + scene.measure),
        "run_seconds_per_period": run_seconds / (scene.transient + scene.measure),
        "run_cpu_seconds_per_period": run_cpu / (scene.transient + scene.measure),
        "v_ref": tm.v_ref, "two_body": stability,
        "overlap": _overlap_stats(scene, t, res.z),
        "effects": list(scene.effect_names),
        "workdir": None if own_tmp else str(wd),
    }
    traj = Trajectory(t=t, z=res.z, events=int(steps - tm.plate_step0), wall_seconds=seconds,
                      method=scene.lammps.normal, extra=extra)
    if own_tmp:
        shutil.rmtree(wd, ignore_errors=True)
    return traj


def check_threads(threads) -> None:
    """Refuse an OpenMP thread count other than 1: the 1D column (a few tens of beads, one rank,
    no OpenMP styles loaded) would not run faster, only occupy more cores."""
    if threads != 1:
        raise SceneError("threads", threads, "1 for the 1D LAMMPS column (OpenMP threads do "
                         "nothing for a column of N beads; quasi-2D cells take "
                         "performance.threads)")


def run(scene: Scene, workdir=None, progress: bool = False, threads: int = 1) -> dict:
    """Run ``scene`` and return the common result dict (plus kn, dt, steps, lammps_version, ...).

    With a workdir, the result is also written there as ``result.json``
    (:func:`analysis.io.write_json_atomic`: complete or absent).  ``threads`` must be 1
    (:func:`check_threads`).
    """
    check_threads(threads)
    res = simulate(scene, workdir=workdir, progress=progress).result(scene)
    if workdir is not None:
        write_json_atomic(Path(workdir) / "result.json", res)
    return res


# =========================================================================== experiments
# Small LAMMPS experiments on the contact law itself (used by tests and benchmarks).


def exact_bounce_under_gravity(v_in: float, kn: float, e: float, g: float = 1.0,
                               m_eff: float = 1.0) -> float:
    """Exact realized restitution of a linear spring-dashpot impact under gravity.

    m delta'' = m g - kn delta - eta delta', delta(0) = 0, delta'(0) = v_in (> 0,
    moving into the contact), eta the coeff_restitution damping of e.  The contact
    ends when delta returns to 0; returns -delta'/v_in there, or 0 if it never
    does (the bead comes to rest on the plate: no detachment).
    """
    w0 = math.sqrt(kn / m_eff)
    zeta = damping_prefactor("hooke", e) / 2.0
    a = zeta * w0
    wd = w0 * math.sqrt(1.0 - zeta**2)
    d0 = m_eff * g / kn  # static overlap
    A, B = -d0, (v_in - a * d0) / wd  # x = delta - d0

    def x(t):
        return math.exp(-a * t) * (A * math.cos(wd * t) + B * math.sin(wd * t))

    def xdot(t):
        ea = math.exp(-a * t)
        return ea * ((-a * A + wd * B) * math.cos(wd * t) + (-a * B - wd * A) * math.sin(wd * t))

    # first return to x = -d0 from above: scan half-periods, then bisect
    T = math.pi / wd
    n = 400
    prev_t, prev_f = 1e-12, x(1e-12) + d0
    for k in range(1, 4 * n + 1):
        t = k * T / n
        f = x(t) + d0
        if prev_f > 0.0 >= f:
            lo, hi = prev_t, t
            for _ in range(200):
                mid = 0.5 * (lo + hi)
                if x(mid) + d0 > 0.0:
                    lo = mid
                else:
                    hi = mid
            return -xdot(hi) / v_in
        prev_t, prev_f = t, f
    return 0.0


def bounce_under_gravity(speeds, kn: float = 1e5, e_wall: float = 0.95, normal: str = "hooke",
                         dt_fraction: float = 100.0, workdir=None) -> list[float]:
    """Realized bead-plate restitution under gravity in LAMMPS, for impact speeds ``speeds``.

    One bead starts at the contact point (overlap 0) moving down at v_in onto a
    static plate (a = 0), g = 1.  The contact ends when the overlap returns to 0;
    the speed there comes from the free flight after it, v_out^2 = v_z^2 + 2 g
    (z - z_contact) (exact for velocity Verlet in a uniform field).  A bead still
    in contact after 40 t_c rests on the plate: realized e' = 0.
    """
    scene = Scene.from_dict(dict(solver="lammps", N=6, a=0.0, omega=1.0, e=0.95, e_wall=e_wall,
                                 transient=1, measure=1, effects=["gravity", "plate", "normal"],
                                 lammps={"kn": kn, "normal": normal, "dt_fraction": dt_fraction}))
    tm = timing(scene)
    own = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="lammps_bounce_")) if own else Path(workdir)
    lmp = setup(scene, wd, tm)
    out = []
    try:
        lmp.command("group others id 2:6")
        lmp.command("delete_atoms group others")
        zc = math.ceil(scene.a) + 1.0 + 0.5  # bead centre at contact with the plate
        chunk = max(1, int(tm.tc_wall / tm.dt / 10))
        for v in speeds:
            lmp.command(f"set atom 1 z {zc!r} vz {-float(v)!r}")
            done, n = False, 0
            while n * chunk * tm.dt < 40 * tm.tc_wall:
                lmp.command(f"run {chunk} post no")
                n += 1
                z = float(lmp.numpy.extract_atom("x")[0, 2])
                vz = float(lmp.numpy.extract_atom("v")[0, 2])
                if z > zc and vz > 0:
                    out.append(math.sqrt(vz**2 + 2.0 * scene.g * (z - zc)) / float(v))
                    done = True
                    break
            if not done:
                out.append(0.0)
    finally:
        lmp.close()
        if own:
            shutil.rmtree(wd, ignore_errors=True)
    return out


def hard_sphere_column_drop(N: int, e: float, e_wall: float, gap: float = 1e-9,
                            max_events: int = 200_000) -> np.ndarray | None:
    """Outgoing velocities of a hard-sphere column hitting a static plate at speed 1, no gravity.

    Beads with equal tiny gaps, all moving down at 1; binary collisions in time
    order (the paper's Eqs. 3-4, independent-collision model) until none is left.
    Returns None if the events do not end (inelastic collapse).
    """
    z = 0.5 + np.arange(N) * (1.0 + gap) + gap
    v = -np.ones(N)
    t = 0.0
    for _ in range(max_events):
        best, kind = math.inf, None
        if v[0] < 0:
            best, kind = (z[0] - 0.5) / -v[0], -1
        dv = v[:-1] - v[1:]
        with np.errstate(divide="ignore", invalid="ignore"):
            tt = np.where(dv > 0, (z[1:] - z[:-1] - 1.0) / dv, np.inf)
        j = int(np.argmin(tt)) if N > 1 else 0
        if N > 1 and tt[j] < best:
            best, kind = tt[j], j
        if kind is None:
            return v
        best = max(best, 0.0)
        z = z + v * best
        t += best
        if kind == -1:
            v[0] = -e_wall * v[0]
        else:
            a, b = v[kind], v[kind + 1]
            v[kind] = 0.5 * ((1 - e) * a + (1 + e) * b)
            v[kind + 1] = 0.5 * ((1 + e) * a + (1 - e) * b)
    return None  # inelastic collapse: infinitely many collisions


def column_drop(N: int = 10, e: float = 0.95, e_wall: float = 0.95, kn: float = 1e5,
                normal: str = "hooke", dt_fraction: float = 100.0, workdir=None) -> np.ndarray:
    """Outgoing velocities of a touching soft column hitting a static plate at speed 1 in LAMMPS.

    No gravity; all beads start touching (overlap 0), moving down at 1; run until
    no contact is left and no further collision can happen (velocities increase
    upward and bead 1 moves away from the plate).
    """
    scene = Scene.from_dict(dict(solver="lammps", N=max(N, 6), a=0.0, omega=1.0, e=e,
                                 e_wall=e_wall, transient=1, measure=1, effects=["plate", "normal"],
                                 lammps={"kn": kn, "normal": normal, "dt_fraction": dt_fraction}))
    tm = timing(scene)
    own = workdir is None
    wd = Path(tempfile.mkdtemp(prefix="lammps_drop_")) if own else Path(workdir)
    lmp = setup(scene, wd, tm)
    try:
        if N < scene.N:
            lmp.command(f"group extra id {N + 1}:{scene.N}")
            lmp.command("delete_atoms group extra")
        lmp.command("velocity all set 0.0 0.0 -1.0 units box")
        chunk = max(1, int(tm.tc / tm.dt))
        for _ in range(100 * N):
            lmp.command(f"run {chunk} post no")
            ids = np.array(lmp.numpy.extract_atom("id"))
            order = np.argsort(ids)
            z = np.array(lmp.numpy.extract_atom("x")[:, 2])[order]
            v = np.array(lmp.numpy.extract_atom("v")[:, 2])[order]
            zp = math.ceil(scene.a) + 1.0
            if (np.all(np.diff(z) > 1.0) and z[0] - zp > 0.5 and v[0] > 0
                    and np.all(np.diff(v) >= 0)):
                return v
    finally:
        lmp.close()
        if own:
            shutil.rmtree(wd, ignore_errors=True)
    raise SimulationError(scene.label, "column drop", "contacts did not end")


__all__ = ["compose_input", "simulate", "run", "timing", "Timing", "contact_time",
           "discrete_restitution", "discrete_collision", "check_timestep", "static_overlaps", "lowest_column_frequency", "ChunkedRunner", "setup",
           "compose", "lammps_values", "check_supported", "SUPPORTED_EFFECTS",
           "exact_bounce_under_gravity", "bounce_under_gravity", "hard_sphere_column_drop", "column_drop"]
