r"""The 3D vibrated layer: its default scene, the checks, the step timing and the LAMMPS input.

Model (``lammps_inputs/layer3d.lmp``)
-------------------------------------
A box L_x × L_y (``scene.width`` × ``scene.length``), periodic in x and y unless the scene lists
the effect ``box_walls``, holding round(depth L_x L_y) beads (``scene.depth``: beads per unit
plate area; Bizon et al. 1998: 6.0 d⁻², which is H = 5.42 d of packing at volume fraction 0.58),
diameters uniform with relative standard deviation ``scene.polydispersity`` (Bizon: 1 %) and mass
∝ d³ (a bead of diameter 1 has mass 1).  The plate moves by the scene's plate law, exactly as in
the 1D column and the quasi-2D cell (``effects/plate.lmp``, the same time origin rules).  A lid,
a frictionless wall, closes the box at :func:`lid_height`; the runner reports the highest bead of
the run and how far it stayed below the lid.

Contacts: ``effects/normal.lmp`` (hooke or hertz, restitution e and e_wall), friction and rotation
as everywhere else (k_t = 2/7 k_n by default), or with the effect ``impact_law`` a restitution that
rises towards 1 at small impact speeds (:mod:`analysis.cells.layer3d.contact`: the stand-in for the benchmark's law).

The box is judged against the pattern it should hold: :func:`experimental_wavelength` is the
experimental f/2 relation λ/H = 1.0 + 1.1 f*^(−1.32) (Umbanhowar & Swinney 2000 as quoted by
issue 33; f* = f √(H/g)); :func:`check_supported` refuses a box that holds fewer than
:data:`MIN_WAVELENGTHS` of it and warns below :data:`WARN_WAVELENGTHS` (Bizon's own box holds 3
squares).  Tests of exact physics in tiny boxes pass ``check_box=False``; the record says so.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from pathlib import Path

from ...errors import SceneError, UnsupportedEffect
from ...scene import Scene, canon

INPUTS = Path(__file__).resolve().parents[3] / "lammps_inputs"
BASE = INPUTS / "layer3d.lmp"
FRAGMENTS = INPUTS / "effects"
DUMP_PREFIX = "layer3d_seg"
RESTART_PREFIX = "layer3d.restart"

#: effects the 3D layer simulates
SUPPORTED_EFFECTS = ("gravity", "plate", "normal", "friction", "rolling", "rotation", "drag",
                     "box_walls", "impact_law")

#: the benchmark's effects: friction μ = 0.5 with rotation, the speed-dependent restitution
BIZON_EFFECTS = ("gravity", "plate", "normal", {"name": "friction", "mu": 0.5}, "rotation",
                 {"name": "impact_law", "e_ref": 0.7})

#: the default contact of a 3D layer: the quasi-2D cell's (kn = 1e4, dt = t_c/15)
DEFAULT_CONTACT = {"kn": 1.0e4, "dt_fraction": 15.0}

#: volume fraction of the packed layer that defines H from the beads per area (Bizon et al.)
PACKING_FRACTION = 0.58

#: a box must hold this many experimental wavelengths (refused below), and should hold this many
MIN_WAVELENGTHS = 2.0
WARN_WAVELENGTHS = 3.0

#: the smallest side (d) of one MPI rank's subdomain: below it the ghost shells dominate the work
MIN_SUBDOMAIN = 5.0

#: the lid's clearance above the packed layer: a bead leaving the plate at LID_SPEED_FACTOR
#: times its peak speed a ω rises (LID_SPEED_FACTOR a ω)² / 2; never less than LID_MIN_CLEARANCE.
#: 4, not 2: in the 60 000-bead probe of case a (aω = 4.1) one surface bead rose 41 d above the
#: plate in the second period (a stack of inelastic beads hands its momentum to the lightest,
#: topmost ones), which a lid at (2 aω)²/2 = 34 d would have stopped.
LID_SPEED_FACTOR = 4.0
LID_MIN_CLEARANCE = 20.0


class SmallBoxWarning(UserWarning):
    """The box holds fewer than WARN_WAVELENGTHS experimental wavelengths."""


def packed_height(scene: Scene) -> float:
    """H: the depth of the packed layer, beads per area × (π/6) / PACKING_FRACTION (units d)."""
    return scene.depth * (math.pi / 6.0) / PACKING_FRACTION


def depth_for_height(H: float) -> float:
    """Beads per unit area of a packed layer of depth H (the inverse of :func:`packed_height`)."""
    return H * PACKING_FRACTION / (math.pi / 6.0)


def f_star(scene: Scene) -> float:
    """The benchmark's dimensionless frequency f* = f √(H/g), f = ω/2π."""
    return scene.omega / (2.0 * math.pi) * math.sqrt(packed_height(scene) / max(scene.g, 1e-300))


def experimental_wavelength(scene: Scene) -> float:
    """λ of the experimental f/2 relation λ/H = 1.0 + 1.1 f*^(−1.32) at the scene's f* and H."""
    H = packed_height(scene)
    return H * (1.0 + 1.1 * f_star(scene) ** -1.32)


def lid_height(scene: Scene) -> float:
    """LAMMPS z of the lid: the plate's top, the packed layer and the clearance above it."""
    zoff = math.ceil(scene.a) + 1.0
    plate_top = zoff + (scene.a if scene.plate_law == "sin" else 2.0 * scene.a)
    rise = 0.5 * (LID_SPEED_FACTOR * scene.a * scene.omega) ** 2
    return plate_top + 1.2 * packed_height(scene) + max(LID_MIN_CLEARANCE, rise) + 1.0


def processor_grid(scene: Scene) -> tuple[int, int]:
    """(p_x, p_y) with p_x p_y = lammps.nprocs, the subdomains as square as the box allows.

    Raises SceneError naming ``lammps.nprocs`` when no grid keeps every subdomain at least
    MIN_SUBDOMAIN wide (the box cannot be split that finely)."""
    n = scene.lammps.nprocs
    if n == 1:
        return 1, 1
    best = None
    for px in range(1, n + 1):
        if n % px:
            continue
        py = n // px
        sx, sy = scene.width / px, scene.length / py
        if min(sx, sy) < MIN_SUBDOMAIN:
            continue
        score = abs(math.log(sx / sy))
        if best is None or score < best[0]:
            best = (score, px, py)
    if best is None:
        most = max(1, int(scene.width // MIN_SUBDOMAIN) * int(scene.length // MIN_SUBDOMAIN))
        raise SceneError("lammps.nprocs", n, f"a rank count this {canon(scene.width)} × "
                         f"{canon(scene.length)} d box can split into subdomains at least "
                         f"{canon(MIN_SUBDOMAIN)} d wide (at most {most}, as p_x × p_y)")
    return best[1], best[2]


def default_scene(**changes) -> Scene:
    """The benchmark's 3D layer (Bizon et al. 1998, case a) with this project's contact defaults."""
    data = dict(geometry="layer3d", solver="lammps", width=100.0, length=100.0, depth=6.0,
                polydispersity=0.01, omega=0.7287, a=5.65, e=0.7, e_wall=0.7, transient=0,
                measure=200, samples_per_period=8, effects=list(BIZON_EFFECTS),
                lammps={**DEFAULT_CONTACT, "nprocs": 1})
    for k, v in changes.items():
        if k == "lammps" and isinstance(v, dict):
            data["lammps"] = {**data["lammps"], **v}
        else:
            data[k] = v
    return Scene.from_dict(data)


def check_supported(scene: Scene, check_box: bool = True) -> None:
    """Refuse, before anything runs, a layer the driver cannot or should not simulate.

    One SceneError naming the field: geometry and solver, effects, e > 0, Γ ≥ 1 (below it the
    layer never leaves the plate), samples_per_period a multiple of 4 and at least 8 (the
    segments start at plate minima, and the f/4 analysis needs ≥ 8 phases per period), a box of
    at least MIN_WAVELENGTHS experimental wavelengths (``check_box``), a rank count the box can
    split (:func:`processor_grid`).  A box below WARN_WAVELENGTHS wavelengths warns."""
    if scene.geometry != "layer3d":
        raise SceneError("geometry", scene.geometry, "layer3d for analysis.cells.layer3d")
    if scene.solver != "lammps":
        raise SceneError("solver", scene.solver, "lammps (the 3D layer has no reference solver)")
    for eff in scene.effects:
        if eff.name not in SUPPORTED_EFFECTS:
            raise UnsupportedEffect("lammps (layer3d)", eff.name, SUPPORTED_EFFECTS)
    for fld, e in (("e", scene.e), ("e_wall", scene.e_wall)):
        if not e > 0.0:
            raise SceneError(fld, e, "e > 0 for LAMMPS (damping coeff_restitution needs ln e)")
    if scene.has("impact_law") and scene.lammps.normal != "hooke":
        raise SceneError("lammps.normal", scene.lammps.normal,
                         "hooke with the effect impact_law (its calibration is for the linear spring)")
    if scene.has("gravity") and not scene.Gamma >= 1.0:
        raise SceneError("a", scene.a, f"Γ = a ω²/g ≥ 1 (it is {scene.Gamma:.3g}: the layer would "
                         "never leave the plate)")
    spp = scene.samples_per_period
    if spp < 8 or spp % 4:
        raise SceneError("samples_per_period", spp, "a multiple of 4, at least 8 (plate phases per "
                         "period for A₂ and A₄; segments start at plate minima)")
    if not float(scene.transient).is_integer() or not float(scene.measure).is_integer():
        raise SceneError("measure" if float(scene.transient).is_integer() else "transient",
                         scene.measure if float(scene.transient).is_integer() else scene.transient,
                         "a whole number of periods for a 3D layer")
    if scene.n_beads < 1:
        raise SceneError("depth", scene.depth, "at least one bead in the box (depth × L_x × L_y ≥ 1)")
    if check_box and scene.has("gravity"):
        lam = experimental_wavelength(scene)
        held = min(scene.width, scene.length) / lam
        if held < MIN_WAVELENGTHS:
            raise SceneError("width" if scene.width <= scene.length else "length",
                             min(scene.width, scene.length),
                             f"a box side of at least {canon(MIN_WAVELENGTHS)} experimental "
                             f"wavelengths, {MIN_WAVELENGTHS * lam:.1f} d (λ_exp = {lam:.1f} d at "
                             f"f* = {f_star(scene):.3g}, H = {packed_height(scene):.2f} d)")
        if held < WARN_WAVELENGTHS:
            warnings.warn(f"{scene.label}: the box holds {held:.2f} experimental wavelengths "
                          f"(λ_exp = {lam:.1f} d); fewer than {canon(WARN_WAVELENGTHS)} quantise λ "
                          "coarsely", SmallBoxWarning, stacklevel=2)
    processor_grid(scene)


def check_lid(scene: Scene, lid: float) -> float:
    """Refuse a lid below the packed layer plus the plate's own throw height (a ω)²/2 + 2 d."""
    zoff = math.ceil(scene.a) + 1.0
    plate_top = zoff + (scene.a if scene.plate_law == "sin" else 2.0 * scene.a)
    low = plate_top + 1.2 * packed_height(scene) + 0.5 * (scene.a * scene.omega) ** 2 + 2.0
    if not (isinstance(lid, (int, float)) and math.isfinite(lid) and lid >= low):
        raise SceneError("lid", lid, f"a lid at LAMMPS z ≥ {low:.2f} (the plate's top, the packed "
                         "layer and the throw height of a bead leaving at the plate's peak speed)")
    return float(lid)


@dataclass(frozen=True)
class Timing:
    """Step bookkeeping of a 3D layer (scene time t = (step − M) dt; samples from t = −T/4 for sin)."""

    tc: float
    M: int
    dt: float
    origin: int  # step of the first plate minimum, where the plate fix starts
    sample_every: int
    periods: int
    segment_periods: int

    @property
    def n_segments(self) -> int:
        return -(-self.periods // self.segment_periods)

    @property
    def end_step(self) -> int:
        return self.origin + self.periods * self.M

    def segment_bounds(self, k: int) -> tuple[int, int]:
        lo = self.origin + k * self.segment_periods * self.M
        return lo, min(lo + self.segment_periods * self.M, self.end_step)

    def scene_time(self, steps):
        import numpy as np

        return (np.asarray(steps, dtype=np.int64) - self.M) * self.dt


def timing(scene: Scene, segment_periods: int = 10) -> Timing:
    """dt and steps per period exactly as layer3d.lmp computes them."""
    kn = scene.lammps.kn
    ln_e = 0.0 if scene.has("impact_law") else math.log(scene.e)
    ln_ew = 0.0 if scene.has("impact_law") else math.log(scene.e_wall)
    tc = min(math.sqrt(math.pi ** 2 + ln_e ** 2) / math.sqrt(kn / 0.5),
             math.sqrt(math.pi ** 2 + ln_ew ** 2) / math.sqrt(kn / 1.0))
    T = scene.period
    spp = scene.samples_per_period
    M = math.ceil(T / (tc / scene.lammps.dt_fraction) / spp) * spp
    step0 = M // 4 if scene.plate_law == "sin" else 0
    return Timing(tc=tc, M=M, dt=T / M, origin=M - step0, sample_every=M // spp,
                  periods=int(scene.transient + scene.measure), segment_periods=int(segment_periods))


#: the performance knobs of a layer (cost, not physics): name -> default
PERFORMANCE = {"skin": 0.3, "neigh_every": 1, "sort_every": 1000, "guard_per_tc": 1.0,
               "thermo_per_period": 4, "threads": 1}


#: the 3D layer's bound on the skin and the guard rate (a larger skin makes neighbour lists of
#: the whole box)
PERFORMANCE_MAX = 1e3


def performance_settings(performance: dict | None = None) -> dict:
    """The performance knobs over :data:`PERFORMANCE`, checked as the quasi-2D cell's are
    (:func:`analysis.cells.quasi2d.cell.performance_settings`), and skin and guard_per_tc below
    PERFORMANCE_MAX (one SceneError naming the knob)."""
    from ..quasi2d.cell import performance_settings as checked

    out = checked(performance, PERFORMANCE)
    for k in ("skin", "guard_per_tc"):
        if not out[k] < PERFORMANCE_MAX:
            raise SceneError(f"performance.{k}", out[k], f"a finite number > 0 and < {PERFORMANCE_MAX:g}")
    return out


def lammps_values(scene: Scene, lid: float, segment_periods: int, resume_segment: int = 0,
                  performance: dict | None = None) -> dict[str, str]:
    """The index variables of layer3d.lmp for ``scene`` (name -> input text)."""
    from ...lammps_driver import lmp_value, lammps_values as values1d, lmp_path
    from .contact import c_for

    vals = values1d(scene)  # scene fields, use_<effect>, <effect>_<param>
    px, py = processor_grid(scene)
    perf = performance_settings(performance)
    extra = {"Lx": scene.width, "Ly": scene.length, "depth": scene.depth,
             "polydispersity": scene.polydispersity, "lid_z": float(lid),
             "segment_periods": int(segment_periods), "resume_segment": int(resume_segment),
             "nprocs": scene.lammps.nprocs, "px": px, "py": py, "inputs": lmp_path(INPUTS),
             "dumpprefix": DUMP_PREFIX, "restartprefix": RESTART_PREFIX}
    extra.update({k: v for k, v in perf.items() if k != "threads"})
    if scene.has("impact_law"):
        extra["impact_law_c"] = round(c_for(scene.effect("impact_law")["e_ref"]), 12)
    vals.update({k: lmp_value(v) for k, v in extra.items()})
    return vals


#: index variables of layer3d.lmp that :func:`compose_input` may override (not physics of the
#: driven layer: how long and how still the settling is, the timer)
OVERRIDABLE = ("ke_settle", "settle_max", "timer")


def compose_input(scene: Scene, lid: float | None = None, segment_periods: int = 10,
                  resume_segment: int = 0, performance: dict | None = None,
                  check_box: bool = True, overrides: dict | None = None) -> str:
    """The complete LAMMPS input of ``scene``: layer3d.lmp with its values and only its effects.

    Runs by hand: ``[mpirun -np K] lmp -in <file>``.  ``resume_segment`` K > 0 continues from
    ``layer3d.restart.K`` in the working directory.  ``overrides``: :data:`OVERRIDABLE` variables
    (e.g. a looser ``ke_settle`` for timing runs)."""
    from ...lammps_driver import lmp_value, compose

    check_supported(scene, check_box=check_box)
    lid = lid_height(scene) if lid is None else check_lid(scene, lid)
    values = lammps_values(scene, lid, segment_periods, resume_segment, performance)
    for k, v in (overrides or {}).items():
        if k not in OVERRIDABLE:
            raise SceneError(f"overrides.{k}", v, f"one of {', '.join(OVERRIDABLE)}")
        values[k] = lmp_value(v)
    head = (f"# composed by analysis.cells.layer3d for scene {scene.label}\n"
            f"# effects: {', '.join(scene.effect_names)}\n"
            f"# run by hand: [mpirun -np {scene.lammps.nprocs}] lmp -in <this file>\n")
    return head + compose(BASE, scene, values, FRAGMENTS)


#: the keys of a cell entry (config's layer3d.cells[], a study's plan) -> Scene fields
ENTRY_FIELDS = {"Lx": "width", "Ly": "length", "depth": "depth", "polydispersity": "polydispersity",
                "omega": "omega", "a": "a", "e": "e", "e_wall": "e_wall", "transient": "transient",
                "measure": "measure", "samples_per_period": "samples_per_period", "seed": "seed"}
ENTRY_LAMMPS = ("kn", "dt_fraction", "nprocs")
ENTRY_EFFECTS = ("mu", "impact_law", "box_walls")


def scene_from_entry(entry: dict, defaults: dict | None = None) -> Scene:
    """The Scene of a cell entry: the benchmark's layer, then ``defaults``, then the entry.

    Entry keys: Lx, Ly, depth, polydispersity, omega, a, e, e_wall, transient, measure,
    samples_per_period, seed; kn, dt_fraction, nprocs (LAMMPS); mu (0: no friction and no
    rotation), impact_law (its e_ref, or None for constant e and e_wall), box_walls (bool).
    ``id`` is ignored here.  An unknown key is refused by name."""
    merged = {**(defaults or {}), **entry}
    known = set(ENTRY_FIELDS) | set(ENTRY_LAMMPS) | set(ENTRY_EFFECTS) | {"id"}
    for k in merged:
        if k not in known:
            raise SceneError(f"layer3d.{k}", merged[k], f"a cell key ({', '.join(sorted(known))})")
    fields = {ENTRY_FIELDS[k]: v for k, v in merged.items() if k in ENTRY_FIELDS}
    lmp = {k: merged[k] for k in ENTRY_LAMMPS if k in merged}
    mu = merged.get("mu", 0.5)
    law = merged.get("impact_law", 0.7)
    effects = ["gravity", "plate", "normal"]
    if mu is not None and mu > 0:
        effects += [{"name": "friction", "mu": mu}, "rotation"]
    if law is not None:
        effects.append({"name": "impact_law", "e_ref": law})
    if merged.get("box_walls", False):
        effects.append("box_walls")
    return default_scene(effects=effects, lammps=lmp, **fields)


def set_entry(sets: dict, set_name: str, cell_id: str) -> dict:
    """A cell entry of workflow/rules/layer3d.smk's cell sets: {set: (cells by id, defaults)}."""
    cells, defaults = sets[set_name]
    return {**defaults, **cells[cell_id]}


def entry_nprocs(entry: dict) -> int:
    """MPI ranks of a cell entry (1 unless it says otherwise)."""
    return int(entry.get("nprocs", 1))


def with_nprocs(entry: dict, nprocs: int | None) -> dict:
    """The entry with ``nprocs`` MPI ranks (unchanged when None): ranks are a resource of the
    machine that runs a cell, not its physics (the summary records them)."""
    if nprocs is None:
        return entry
    if isinstance(nprocs, bool) or not isinstance(nprocs, int) or nprocs < 1:
        raise SceneError("layer3d.study_nprocs", nprocs, "a whole number of MPI ranks ≥ 1")
    return {**entry, "nprocs": nprocs}
