r"""The quasi-2D cell: its default scene, the checks, the step timing and the LAMMPS input.

Model (``lammps_inputs/quasi2d.lmp``)
-------------------------------------
A vertical cell, periodic in x with width W (``scene.width``), holding
round(N W) beads ("N layers": N close-packed rows of W beads), on the same
vibrating plate as the 1D column (``effects/plate.lmp``, exact plate law) with
the same gravity, contact, friction and rotation fragments.

*Why a thin 3D cell and not ``dimension 2``.*  With the effect ``side_walls``
the beads are spheres between frictionless front and back walls at a gap
~1.1 d (the Hele-Shaw-like cells of Sano's experiments).  z stays the vertical
axis, exactly as in the 1D column, so the plate, gravity and contact fragments,
the dump layout (box origin 0, LAMMPS z = scene z + zoff) and the MDAnalysis
reader are shared with the 1D path.  Without ``side_walls`` the beads are held
in the plane y = 1/2 (zero y force and velocity), which is exactly the dynamics
of ``dimension 2`` + ``fix enforce2d`` with z still vertical; the only
difference from LAMMPS disks is the moment of inertia (sphere 2/5 m r^2).

*Default scene* (:func:`default_scene`): friction mu = 0.5 and rotation
declared explicitly, side walls at gap 1.1, the 1D column's e and e'.

*Initial packing and the seed.*  A grid of spacing >= 1.05 d with a jitter
smaller than the gaps (``displace_atoms random ... ${seed}``: the scene's
``seed`` draws the jitter, hence the packing; overlap-free by construction,
tested), settled under gravity on the plate resting at its starting position,
with a temporary viscous damping, until the kinetic energy per bead is below
``ke_settle``; the initial velocities are those of the settled packing (all
below sqrt(2 ke_settle)).  The settled packing is written
(``quasi2d_settled.dump``) and checked for overlaps.  Then the plate moves.
"""

from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from analysis import paper as _paper
from analysis.errors import SceneError, UnsupportedEffect
from analysis.scene import Scene, canon


INPUTS = Path(__file__).resolve().parents[3] / "lammps_inputs"
BASE = INPUTS / "quasi2d.lmp"
FRAGMENTS = INPUTS / "effects"
DUMP = "quasi2d.dcd"
SETTLED = "quasi2d_settled.dump"

#: effects the quasi-2D driver simulates
SUPPORTED_EFFECTS = ("gravity", "plate", "normal", "friction", "rolling", "rotation", "drag",
                     "side_walls")

#: a (frame, slice) pair must hold L beads in at least this fraction of pairs for L layers
LAYER_COVERAGE = 0.95

#: the robust surface is the SURFACE_RANK-th highest bead of a slice (ignores saltating beads)
SURFACE_RANK = 3

#: the default quasi-2D effect set: friction and rotation declared explicitly, side walls
DEFAULT_EFFECTS = ("gravity", "plate", "normal", {"name": "friction", "mu": 0.5}, "rotation",
                   {"name": "side_walls", "gap": 1.1})


#: the default contact of a quasi-2D cell (issue 23: dt = t_c/15, the cheapest setting of the cost
#: ladder whose λ, S(q) peak power and pattern agree with the first study's cells at both ripple
#: points; docs/quasi2d/cost.md).  The first study's cells ran at kn = 1e4, dt_fraction = 50 and
#: keep those settings (config.yaml's quasi2d_dispersion section says so explicitly).
DEFAULT_CONTACT = {"kn": 1.0e4, "dt_fraction": 15.0}


def paper_lambda(a: float, omega: float) -> float:
    """lambda of the paper's f/2 line, -30.418 + 17.378 a omega (units d)."""
    return _paper.paper_lambda(a * omega)


def default_scene(**changes) -> Scene:
    """A quasi-2D LAMMPS scene with this project's defaults (override any field)."""
    data = dict(geometry="quasi2d", solver="lammps", N=10, width=100.0, omega=1.0, a=3.0,
                e=0.95, e_wall=0.95, transient=50, measure=100, samples_per_period=20,
                effects=list(DEFAULT_EFFECTS), lammps={**DEFAULT_CONTACT, "nprocs": 1})
    for k, v in changes.items():
        if k == "lammps" and isinstance(v, dict):
            data["lammps"] = {**data["lammps"], **v}
        else:
            data[k] = v
    return Scene.from_dict(data)


# =========================================================================== scene checks and timing


def check_supported(scene: Scene) -> None:
    """Refuse, before anything runs, a scene the quasi-2D driver cannot simulate."""
    if scene.geometry != "quasi2d":
        raise SceneError("geometry", scene.geometry, "quasi2d for analysis.quasi2d")
    if scene.N < 2:
        raise SceneError("N", scene.N, "N >= 2 layers for a quasi-2D cell")
    if not scene.a > 0:
        raise SceneError("a", scene.a, "a > 0 (Gamma = a omega^2 > 0: a vibrating plate)")
    for eff in scene.effects:
        if eff.name not in SUPPORTED_EFFECTS:
            raise UnsupportedEffect("lammps (quasi2d)", eff.name, SUPPORTED_EFFECTS)
    for fld, e in (("e", scene.e), ("e_wall", scene.e_wall)):
        if not e > 0.0:
            raise SceneError(fld, e, "e > 0 for LAMMPS (damping coeff_restitution needs ln e)")
    spp = scene.samples_per_period
    if abs(scene.transient * spp - round(scene.transient * spp)) > 1e-9:
        raise SceneError("transient", scene.transient,
                         f"a multiple of 1/samples_per_period = 1/{spp} (sample 0 must fall on "
                         "a sample instant of the fixed-interval dump)")
    nb = round(scene.N * scene.width)
    if nb < 2:
        raise SceneError("N", scene.N, "N*width >= 2 beads")
    check_stiffness(scene)


def check_stiffness(scene: Scene) -> None:
    """Refuse a kn so soft that the overlap guard would stop the cell at the plate's first push.

    The bottom bead of a slice carries the N layers above it; at the plate's largest upward
    acceleration g (1 + Gamma) its static plate overlap (lammps_timing.static_overlaps with that
    effective gravity) must stay below lammps.max_overlap.  The message names the smallest kn."""
    from analysis.lammps_timing import static_overlaps

    ls = scene.lammps
    g_eff = scene.g * (1.0 + scene.a * scene.omega ** 2)
    ov = static_overlaps(scene, g_eff)["wall"]
    if ov >= ls.max_overlap:
        ratio = ov / ls.max_overlap
        kn_min = ls.kn * (ratio if ls.normal == "hooke" else ratio ** 1.5)
        raise SceneError("lammps.kn", ls.kn,
                         f"kn > {kn_min:.3g}: the static plate overlap of {scene.N} layers at the "
                         f"plate's peak acceleration g (1 + Γ) would be {ov:.3g} d, at or above "
                         f"lammps.max_overlap = {canon(ls.max_overlap)} d")


@dataclass(frozen=True)
class Q2DTiming:
    """Step bookkeeping of a quasi-2D run (LAMMPS steps; scene time t = (step - M) dt)."""

    tc: float
    M: int  # steps per period
    dt: float
    plate_step0: int  # steps the plate runs before t = 0 (M/4 for sin)
    origin: int  # step at which the plate fix is defined (= M - plate_step0)
    first_sample: int
    sample_every: int
    n_samples: int
    nbeads: int
    base: object = field(repr=False, default=None)  # lammps_driver.Timing

    @property
    def last_sample(self) -> int:
        return self.first_sample + (self.n_samples - 1) * self.sample_every

    @property
    def steps(self) -> int:
        """Steps integrated with the plate moving."""
        return self.last_sample - self.origin

    def sample_steps(self) -> np.ndarray:
        return self.first_sample + self.sample_every * np.arange(self.n_samples, dtype=np.int64)

    def scene_time(self, steps) -> np.ndarray:
        return (np.asarray(steps, dtype=np.int64) - self.M) * self.dt


def timing(scene: Scene) -> Q2DTiming:
    """dt, steps per period and sample steps (mirrors quasi2d.lmp; dt as lammps_driver.timing)."""
    from analysis.lammps_driver import timing as timing1d

    tm = timing1d(scene)  # same t_c, dt_fraction and quantization rules as the 1D column
    M = tm.steps_per_period
    first = M + round(scene.transient * M)
    return Q2DTiming(tc=tm.tc, M=M, dt=tm.dt, plate_step0=tm.plate_step0,
                     origin=M - tm.plate_step0, first_sample=first, sample_every=tm.sample_every,
                     n_samples=tm.n_samples, nbeads=round(scene.N * scene.width), base=tm)


# =========================================================================== the input


def _value(v) -> str:
    """A value as LAMMPS input text, exactly as the 1D driver writes it."""
    from analysis.lammps_driver import lmp_value

    return lmp_value(v)


def lammps_values(scene: Scene, dumpfile: str = DUMP, settledfile: str = SETTLED) -> dict[str, str]:
    """The index variables of quasi2d.lmp for ``scene`` (name -> input text)."""
    from analysis.lammps_driver import lammps_values as values1d

    vals = values1d(scene, dumpfile=dumpfile)  # scene fields, use_<effect>, <effect>_<param>
    vals.update(width=_value(scene.width), settledfile=settledfile)
    return vals


_EFFECT = re.compile(r"#\s*@effect\s+(\w+)")
_RAMP = re.compile(r"#\s*@ramp\s*$")
RAMP = INPUTS / "plate_ramp.lmp"
_WITHOUT = re.compile(r'^if\s+".*"\s+then\s+"(.*)"\s*#\s*@without\s+(\w+)\s*$')


#: the performance knobs of a cell (they change the cost, not the physics): name -> default.
#: ``skin`` (d) and ``neigh_every`` (steps) of the neighbour list, ``sort_every`` (steps; 0: never)
#: and ``sort_bin`` (d; 0: LAMMPS's half the neighbour cutoff) of the atom sorting,
#: ``guard_per_tc`` evaluations of the overlap guards per contact time, ``thermo_per_period``
#: thermo lines per period, ``threads`` OpenMP threads per MPI rank (``-sf omp -pk omp K``;
#: 1: no OpenMP styles at all).
#: Defaults (issue 23): as the first study's, but the guards once per contact time (they were
#: five times: the trajectory is the same to the bit, docs/quasi2d/cost.md).
PERFORMANCE = {"skin": 0.3, "neigh_every": 1, "sort_every": 1000, "sort_bin": 0.0,
               "guard_per_tc": 1.0, "thermo_per_period": 4, "threads": 1}


def performance_settings(performance: dict | None = None, defaults: dict | None = None) -> dict:
    """The full set of performance knobs: ``performance`` over ``defaults`` (:data:`PERFORMANCE`
    unless given: the 3D layer has its own table, without ``sort_bin``), checked.

    Raises SceneError naming the knob for an unknown knob, a value out of range or an OpenMP
    thread count above the machine's cores (``os.cpu_count()``)."""
    table = PERFORMANCE if defaults is None else defaults
    given = dict(performance or {})
    unknown = sorted(set(given) - set(table))
    if unknown:
        raise SceneError("performance", unknown[0], f"one of {', '.join(table)}")
    out = {**table, **given}
    ints = {"neigh_every": 1, "sort_every": 0, "thermo_per_period": 1, "threads": 1}
    for k, lo in ints.items():
        if k not in out:
            continue
        v = out[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not float(v).is_integer() \
                or v < lo:
            raise SceneError(f"performance.{k}", v, f"an integer >= {lo}")
        out[k] = int(v)
    for k, lo in (("skin", 0.0), ("sort_bin", 0.0), ("guard_per_tc", 0.0)):
        if k not in out:
            continue
        v = out[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not v >= lo \
                or v != v or v == float("inf") or (k != "sort_bin" and v == lo):
            raise SceneError(f"performance.{k}", v, f"a finite number {'>=' if k == 'sort_bin' else '>'} {lo}")
        out[k] = float(v)
    cores = os.cpu_count() or 1
    if out["threads"] > cores:
        raise SceneError("performance.threads", out["threads"],
                         f"at most the machine's {cores} cores (OpenMP threads per rank)")
    return out


class RampError(ValueError):
    """A bad ramp; the message names the parameter."""


#: Most steps of a Γ ramp (checked before a value is built: a step of 2**-30 is refused, never expanded).
MAX_RAMP_STEPS = 1000


def ramp_gammas(lo: float, hi: float, step: float) -> list[float]:
    """Γ of every segment: lo .. hi by step, then back down to lo (hi appears once); at most
    :data:`MAX_RAMP_STEPS` steps up."""
    for name, v in (("gamma_ramp[0]", lo), ("gamma_ramp[1]", hi), ("gamma_ramp[2]", step)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) \
                or not v > 0:
            raise RampError(f"{name} must be a number > 0, got {v!r}")
    if not hi > lo:
        raise RampError(f"gamma_ramp: the top {hi!r} must be above the start {lo!r}")
    n = (hi - lo) / step
    if not n <= MAX_RAMP_STEPS:
        raise RampError(f"gamma_ramp: (top - start)/step = {n:.3g} steps, at most {MAX_RAMP_STEPS}")
    if abs(n - round(n)) > 1e-9:
        raise RampError(f"gamma_ramp: (top - start)/step = {n:.6g} must be a whole number")
    up = [round(lo + i * step, 10) for i in range(int(round(n)) + 1)]
    return up + up[-2::-1]


def check_ramp(scene: Scene, ramp: dict) -> dict:
    """The hysteresis ramp ``{"a": [amplitude per segment], "periods": periods per segment}``,
    checked against ``scene`` (docs/quasi2d/hysteresis.md); returns its index variables.

    Raises SceneError naming the parameter: the plate law must be ``one_minus_cos`` (its
    lowest points fall on the sample periods' starts), the transient a whole number of periods,
    every amplitude in (0, a], and measure = (number of amplitudes) x periods."""
    amps, periods = list(ramp.get("a") or []), ramp.get("periods")
    if isinstance(periods, bool) or not isinstance(periods, int) or periods < 1:
        raise SceneError("ramp.periods", periods, "a whole number of periods >= 1")
    if not amps:
        raise SceneError("ramp.a", amps, "one amplitude per segment, at least one")
    for v in amps:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not 0 < v <= scene.a:
            raise SceneError("ramp.a", v, f"amplitudes in (0, a = {canon(scene.a)}] (the cell's a "
                             "sets the box and the stiffness check)")
    if scene.plate_law != "one_minus_cos":
        raise SceneError("plate_law", scene.plate_law, "one_minus_cos for a ramp (the amplitude "
                         "steps at the plate's lowest points, the starts of the sample periods)")
    if not float(scene.transient).is_integer():
        raise SceneError("transient", scene.transient, "a whole number of periods for a ramp")
    if abs(scene.measure - len(amps) * periods) > 1e-9:
        raise SceneError("measure", scene.measure, f"{len(amps)} amplitudes x {periods} periods "
                         f"= {len(amps) * periods} periods for this ramp")
    return {"use_ramp": "1", "ramp_a": " ".join(_value(float(v)) for v in amps),
            "ramp_periods": str(periods)}


def compose_input(scene: Scene, dumpfile: str = DUMP, settledfile: str = SETTLED,
                  overrides: dict | None = None, performance: dict | None = None,
                  ramp: dict | None = None) -> str:
    """The complete LAMMPS input of ``scene``: quasi2d.lmp with its values and only its effects.

    ``# @effect NAME`` lines become the fragment's text when the scene lists
    NAME and vanish otherwise; ``# @without NAME`` lines become their command
    when the scene does *not* list NAME; index defaults take the scene's values.
    The result runs by hand: ``lmp -in <file>`` (or under ``mpirun``).
    ``overrides`` sets other index variables of quasi2d.lmp (e.g. ``ke_settle``);
    ``performance`` the performance knobs (:data:`PERFORMANCE`; ``threads`` goes on the command
    line, :func:`lmp_command`).  ``ramp`` (:func:`check_ramp`): the hysteresis ramp, the
    ``# @ramp`` lines and ``plate_ramp.lmp`` inlined; without it those lines vanish and the input
    is exactly the one of a cell without ramp.
    """
    check_supported(scene)
    ramp_values = check_ramp(scene, ramp) if ramp is not None else None
    values = lammps_values(scene, dumpfile, settledfile)
    values.update(ramp_values or {})
    perf = performance_settings(performance)
    values.update({k: _value(v) for k, v in perf.items() if k != "threads"})
    values.update({k: _value(v) for k, v in (overrides or {}).items()})
    out = []
    for line in BASE.read_text().splitlines():
        if _RAMP.search(line):
            if ramp_values is None:
                continue
            if "include ${inputs}/plate_ramp.lmp" in line:
                out.append("# ==== the hysteresis ramp (lammps_inputs/plate_ramp.lmp) ====")
                out.extend(RAMP.read_text().splitlines())
                out.append("jump            SELF q2d_samples_done")
                out.append("# ==== end of the hysteresis ramp ====")
                continue
        m = _EFFECT.search(line)
        if m:
            name = m.group(1)
            if scene.has(name):
                frag = FRAGMENTS / f"{name}.lmp"
                out.append(f"# ==== effect {name} (lammps_inputs/effects/{name}.lmp) ====")
                out.extend(frag.read_text().splitlines())
                out.append(f"# ==== end of effect {name} ====")
            continue
        w = _WITHOUT.match(line.strip())
        if w:
            if not scene.has(w.group(2)):
                out.append(f"{w.group(1)}    # without {w.group(2)}")
            continue
        out.append(line)
    head = [f"# composed by analysis.quasi2d for scene {scene.label} (width {canon(scene.width)})",
            f"# effects: {', '.join(scene.effect_names)}",
            f"# run by hand: [mpirun -np K] lmp -in <this file>"]
    from analysis.lammps_driver import fill_index_defaults  # the one filler of `variable X index` defaults

    return "\n".join(head + fill_index_defaults(out, values)) + "\n"


#: environment variable with another MPI launcher, a template with {n} for the ranks,
#: e.g. "srun --mpi=pmi2 -n {n}" inside a SLURM job; default: the mpich package's mpirun -np {n}
LAUNCHER_ENV = "ANALYSIS_MPI_LAUNCHER"


def lmp_command(scene: Scene, infile: str | Path, logfile: str | Path,
                threads: int = 1) -> list[str]:
    """The command line that runs ``infile`` with ``scene.lammps.nprocs`` MPI ranks.

    ``mpirun -np K lmp -in infile -log logfile -nocite`` with the ``mpirun`` and
    ``lmp`` of the installed wheels (:mod:`analysis.lammps_env`), unless the
    environment variable ``ANALYSIS_MPI_LAUNCHER`` names another launcher.
    ``threads`` > 1 adds ``-sf omp -pk omp <threads>`` (the OPENMP package's styles where
    they exist: nve/sphere/omp, gravity/omp; pair granular and wall/gran have none).
    """
    import shlex

    from analysis.lammps_env import lmp_executable, mpirun

    n = scene.lammps.nprocs
    template = os.environ.get(LAUNCHER_ENV)
    launcher = shlex.split(template.format(n=n)) if template else [str(mpirun()), "-np", str(n)]
    omp = ["-sf", "omp", "-pk", "omp", str(int(threads))] if threads > 1 else []
    return launcher + [str(lmp_executable()), "-in", str(infile), "-log", str(logfile),
                       "-nocite"] + omp


def child_env(threads: int = 1) -> dict:
    from analysis.lammps_env import mpi_env

    env = mpi_env()
    env["OMP_NUM_THREADS"] = str(int(threads))  # 1 per MPI rank unless asked: never oversubscribe
    return env


