"""The scene: an immutable, validated description of one simulation.

Configuration flows one way: YAML (or CLI flags, or a campaign row) ->
:func:`Scene.from_dict` (validation, one clear :class:`SceneError` naming the
field) -> a frozen :class:`Scene` -> the solvers.  No solver reads anything
else.

Units: bead mass m = 1, diameter d = 1, gravity g = 1.  Times are in units of
sqrt(d/g), so omega is the paper's dimensionless angular frequency and the
period is T = 2*pi/omega.

Plate law (the convention both solvers use)
-------------------------------------------
``plate_law = "sin"`` (default, the paper's):  z_p(t) = a*sin(omega*t).
``plate_law = "one_minus_cos"``:  z_p(t) = a*(1 - cos(omega*t)), which is what
LAMMPS ``wiggle`` gives natively.  The LAMMPS input realizes either one exactly
(see ``lammps_inputs/effects/plate.lmp``); the reference solver integrates
either one exactly.  Compare two solvers only at the same plate law.

The plate surface is at z_p(t); bead 1 touches it when z_1 = z_p + 1/2.  Beads i
and i+1 touch when z_{i+1} - z_i = 1.  The touching initial column therefore has
z_i = z_p(0) + i - 1/2.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from .effects import EFFECTS, Effect, make_effects
from .errors import SceneError

GEOMETRIES = ("column1d", "quasi2d", "layer3d")
#: fields of the 3D layer only: left out of other geometries' dicts (their records stay as they were)
LAYER3D_FIELDS = ("length", "depth", "polydispersity")
#: Longest plate period 2π/ω a scene may have (ω ≥ 6.3e-9), and longest simulated time
#: (transient + measure) × period: every time, step and sample count derived from them is finite.
MAX_PERIOD = 1e9
MAX_SIMULATED_TIME = 1e15
PLATE_LAWS = ("sin", "one_minus_cos")
INITIALS = ("touching", "random")
SOLVERS = ("reference", "lammps")


def canon(x) -> str:
    """Canonical text of a number, the one used in paths, labels and CSVs.

    Integers print as integers; floats with up to 10 significant digits, no
    trailing zeros (0.9 -> '0.9', 1e5 -> '100000', 1e-5 -> '1e-05').
    """
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, int):
        return str(x)
    if isinstance(x, float):
        if x.is_integer() and abs(x) < 1e15:
            return str(int(x))
        return format(x, ".10g")
    return str(x)


# --------------------------------------------------------------------------- checks


def _num(where, value, kind=float, lo=None, hi=None, lo_open=False, hi_open=False):
    rng = f"{'(' if lo_open else '['}{'-inf' if lo is None else canon(lo)}, " \
          f"{'inf' if hi is None else canon(hi)}{')' if hi_open else ']'}"
    allowed = f"{'an integer' if kind is int else 'a number'} in {rng}"
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        # YAML may hand us "1e5" as a string; accept numeric text, nothing else.
        if isinstance(value, str):
            try:
                value = float(value)
            except ValueError:
                raise SceneError(where, value, allowed) from None
        else:
            raise SceneError(where, value, allowed)
    if isinstance(value, int) and abs(value) > 10**18:  # math.isfinite would raise OverflowError
        raise SceneError(where, f"an integer of {len(str(abs(value)))} digits", allowed)
    if not math.isfinite(value):
        raise SceneError(where, value, allowed)
    if kind is int:
        if not float(value).is_integer():
            raise SceneError(where, value, allowed)
        value = int(value)
    else:
        value = float(value)
    if lo is not None and (value < lo or (lo_open and value == lo)):
        raise SceneError(where, value, allowed)
    if hi is not None and (value > hi or (hi_open and value == hi)):
        raise SceneError(where, value, allowed)
    return value


def _choice(where, value, choices):
    if value not in choices:
        raise SceneError(where, value, "one of " + ", ".join(choices))
    return value


def _check_keys(where, data: dict, cls):
    """Every key of ``data`` (a dict: each caller has refused a non-mapping already, naming what
    it wanted) is a field of ``cls``."""
    names = {f.name for f in dataclasses.fields(cls)}
    for key in data:
        if key not in names:
            prefix = f"{where}." if where else ""
            raise SceneError(f"{prefix}{key}", data[key],
                             f"a known key ({', '.join(sorted(names))})")


# --------------------------------------------------------------------------- settings


@dataclass(frozen=True)
class ReferenceSettings:
    """Settings of the event-driven hard-sphere reference solver.

    method          ``exact``: event-driven, exact between events.
                    ``stepped``: the paper's scheme, fixed dt, collisions found by
                    overlap, time interpolated, Eqs. (3)-(4) applied.
    regularization  what makes dense hard-sphere columns well-posed:
                    ``tc``: TC model -- a collision is elastic if either partner
                    collided less than ``tc`` ago;
                    ``cluster``: a contact whose normal approach speed is below
                    ``v_stick`` becomes enduring; the touching beads move as a
                    rigid cluster until its acceleration separates them;
                    ``none``: neither (only safe for dilute or elastic columns).
    tc              TC-model time (units sqrt(d/g)).

    The default is ``cluster``: the accuracy study (issue 5, ``snakemake accuracy_cost``) found it
    converged as v_stick -> 0 in every scene tried, and the answer stiff LAMMPS columns approach in
    the dense regime, while TC does not converge as tc -> 0 there and exhausts any event budget on
    a column resting on the plate.  TC stays available (and is cheaper for very long chains,
    N ~ 100, where a cluster impact cascade costs ~1e7 events).
    v_stick         cluster threshold speed (units sqrt(g d)).
    dt              time step of the stepped method.
    max_events_per_period  event (or step) budget; exceeding it is an error.
    """

    method: str = "exact"
    regularization: str = "cluster"
    tc: float = 1e-4
    v_stick: float = 1e-4
    dt: float = 1e-3
    max_events_per_period: int = 10_000_000

    @classmethod
    def from_dict(cls, data: Mapping | None) -> "ReferenceSettings":
        if data is not None and not isinstance(data, Mapping):
            raise SceneError("reference", data, "a mapping of reference settings")
        data = dict(data or {})
        _check_keys("reference", data, cls)
        d = cls()
        return cls(
            method=_choice("reference.method", data.get("method", d.method), ("exact", "stepped")),
            regularization=_choice("reference.regularization",
                                   data.get("regularization", d.regularization),
                                   ("tc", "cluster", "none")),
            tc=_num("reference.tc", data.get("tc", d.tc), lo=0.0, hi=1.0),
            v_stick=_num("reference.v_stick", data.get("v_stick", d.v_stick), lo=0.0, hi=1.0),
            dt=_num("reference.dt", data.get("dt", d.dt), lo=0.0, hi=0.1, lo_open=True),
            max_events_per_period=_num("reference.max_events_per_period",
                                       data.get("max_events_per_period", d.max_events_per_period),
                                       int, lo=1),
        )


@dataclass(frozen=True)
class LammpsSettings:
    """Settings of the soft-sphere LAMMPS solver.

    normal       normal contact model, ``hooke`` (linear) or ``hertz``.
    kn           normal stiffness (units m g / d).
    dt_fraction  dt = t_c / dt_fraction, t_c the two-body contact time of kn and e.
    max_overlap  largest allowed bead-bead or bead-plate overlap, fraction of d;
                 exceeding it aborts the run with an error naming the step.
    nprocs       MPI ranks (1 for the 1D column).
    """

    normal: str = "hooke"
    kn: float = 1e5
    dt_fraction: float = 50.0
    max_overlap: float = 0.2
    nprocs: int = 1

    @classmethod
    def from_dict(cls, data: Mapping | None) -> "LammpsSettings":
        if data is not None and not isinstance(data, Mapping):
            raise SceneError("lammps", data, "a mapping of lammps settings")
        data = dict(data or {})
        _check_keys("lammps", data, cls)
        d = cls()
        return cls(
            normal=_choice("lammps.normal", data.get("normal", d.normal), ("hooke", "hertz")),
            kn=_num("lammps.kn", data.get("kn", d.kn), lo=1.0, hi=1e10),
            dt_fraction=_num("lammps.dt_fraction", data.get("dt_fraction", d.dt_fraction),
                             lo=1.0, hi=1e5),
            max_overlap=_num("lammps.max_overlap", data.get("max_overlap", d.max_overlap),
                             lo=0.0, hi=1.0, lo_open=True),
            nprocs=_num("lammps.nprocs", data.get("nprocs", d.nprocs), int, lo=1, hi=4096),
        )


# --------------------------------------------------------------------------- scene


@dataclass(frozen=True)
class Scene:
    """One simulation.  Build it with :meth:`from_dict`; never mutate it."""

    geometry: str = "column1d"
    N: int = 10
    omega: float = 0.9
    a: float = 2.0
    e: float = 0.95
    e_wall: float = 0.95
    plate_law: str = "sin"
    transient: float = 100.0  # periods discarded before measuring
    measure: float = 400.0  # periods measured
    samples_per_period: int = 50
    seed: int = 1
    initial: str = "touching"
    initial_gap: float = 0.5  # largest random gap for initial = random (units d)
    width: float = 100.0  # quasi2d cell width W; layer3d box side L_x (units d)
    length: float = 100.0  # layer3d box side L_y (units d)
    depth: float = 6.0  # layer3d beads per unit plate area (units d^-2); Bizon et al. 1998: 6.0
    polydispersity: float = 0.0  # layer3d: relative standard deviation of the diameters (uniform)
    solver: str = "reference"
    reference: ReferenceSettings = field(default_factory=ReferenceSettings)
    lammps: LammpsSettings = field(default_factory=LammpsSettings)
    effects: tuple[Effect, ...] = ()

    # ---------------------------------------------------------------- derived
    @property
    def period(self) -> float:
        return 2.0 * math.pi / self.omega

    @property
    def g(self) -> float:
        eff = self.effect("gravity")
        return 0.0 if eff is None else float(eff["g"])

    @property
    def Gamma(self) -> float:
        """Dimensionless peak plate acceleration Γ = aω²/g (inf without gravity)."""
        return self.a * self.omega**2 / self.g if self.g > 0 else math.inf

    @property
    def effect_names(self) -> tuple[str, ...]:
        return tuple(e.name for e in self.effects)

    def effect(self, name: str) -> Effect | None:
        for e in self.effects:
            if e.name == name:
                return e
        return None

    def has(self, name: str) -> bool:
        return self.effect(name) is not None

    def plate(self, t):
        """Plate position and velocity at time(s) t, by the scene's plate law."""
        import numpy as np

        w = self.omega
        if self.plate_law == "sin":
            return self.a * np.sin(w * t), self.a * w * np.cos(w * t)
        return self.a * (1.0 - np.cos(w * t)), self.a * w * np.sin(w * t)

    @property
    def n_beads(self) -> int:
        """Beads of a 3D layer: round(depth * L_x * L_y)."""
        return round(self.depth * self.width * self.length)

    @property
    def label(self) -> str:
        """Short human label used in messages and file names."""
        if self.geometry == "layer3d":
            return (f"layer3d_n{canon(self.depth)}_L{canon(self.width)}x{canon(self.length)}"
                    f"_w{canon(self.omega)}_a{canon(self.a)}_e{canon(self.e)}"
                    f"_ew{canon(self.e_wall)}_{self.solver}_s{self.seed}")
        core = (f"{self.geometry}_N{self.N}_w{canon(self.omega)}_a{canon(self.a)}"
                f"_e{canon(self.e)}_ew{canon(self.e_wall)}_{self.solver}_s{self.seed}")
        return core

    # ---------------------------------------------------------------- (de)serialization
    @classmethod
    def from_dict(cls, data: Mapping | None = None, **overrides) -> "Scene":
        if data is not None and not isinstance(data, Mapping):
            raise SceneError("scene", data, "a mapping of scene fields")
        data = dict(data or {})
        data.update(overrides)
        _check_keys("", data, cls)
        d = cls()
        geometry = _choice("geometry", data.get("geometry", d.geometry), GEOMETRIES)
        if geometry != "layer3d":
            for key in LAYER3D_FIELDS:
                if key in data and data[key] != getattr(d, key):
                    raise SceneError(key, data[key], f"the default: {key} is a field of geometry "
                                     f"layer3d only (this scene is {geometry})")
        n_lo = 6 if geometry == "column1d" else 1
        N = _num("N", data.get("N", d.N), int, lo=n_lo, hi=100_000)
        effects = make_effects(data.get("effects"), geometry)
        kw: dict[str, Any] = dict(
            geometry=geometry,
            N=N,
            omega=_num("omega", data.get("omega", d.omega), lo=0.0, hi=1e4, lo_open=True),
            a=_num("a", data.get("a", d.a), lo=0.0, hi=1e4),
            e=_num("e", data.get("e", d.e), lo=0.0, hi=1.0),
            e_wall=_num("e_wall", data.get("e_wall", d.e_wall), lo=0.0, hi=1.0),
            plate_law=_choice("plate_law", data.get("plate_law", d.plate_law), PLATE_LAWS),
            transient=_num("transient", data.get("transient", d.transient), lo=0.0, hi=1e7),
            measure=_num("measure", data.get("measure", d.measure), lo=0.0, hi=1e7, lo_open=True),
            samples_per_period=_num("samples_per_period",
                                    data.get("samples_per_period", d.samples_per_period), int,
                                    lo=1, hi=100_000),
            seed=_num("seed", data.get("seed", d.seed), int, lo=0, hi=2**31 - 1),
            initial=_choice("initial", data.get("initial", d.initial), INITIALS),
            initial_gap=_num("initial_gap", data.get("initial_gap", d.initial_gap), lo=0.0, hi=100.0),
            width=_num("width", data.get("width", d.width), lo=2.0, hi=1e6),
            length=_num("length", data.get("length", d.length), lo=2.0, hi=1e6),
            depth=_num("depth", data.get("depth", d.depth), lo=0.0, hi=1e4, lo_open=True),
            polydispersity=_num("polydispersity", data.get("polydispersity", d.polydispersity),
                                lo=0.0, hi=0.2),
            solver=_choice("solver", data.get("solver", d.solver), SOLVERS),
            reference=data["reference"] if isinstance(data.get("reference"), ReferenceSettings)
            else ReferenceSettings.from_dict(data.get("reference")),
            lammps=data["lammps"] if isinstance(data.get("lammps"), LammpsSettings)
            else LammpsSettings.from_dict(data.get("lammps")),
            effects=effects,
        )
        # derived quantities: finite and bounded (omega = 1e-310 passes omega > 0, but its period
        # 2 pi / omega is infinite, and such a run would never end)
        period = 2.0 * math.pi / kw["omega"]
        if not (math.isfinite(period) and period <= MAX_PERIOD):
            raise SceneError("omega", kw["omega"], f"a number whose period 2π/ω is finite and at most "
                             f"{MAX_PERIOD:g} (ω ≥ {2 * math.pi / MAX_PERIOD:.3g})")
        total = (kw["transient"] + kw["measure"]) * period
        if not (math.isfinite(total) and total <= MAX_SIMULATED_TIME):
            raise SceneError("measure", kw["measure"], f"(transient + measure) × 2π/ω at most "
                             f"{MAX_SIMULATED_TIME:g} (units √(d/g)); it is {total:.3g}")
        n_samples = kw["measure"] * kw["samples_per_period"]
        if n_samples < 2:
            raise SceneError("measure", kw["measure"],
                             "measure * samples_per_period >= 2 (at least two samples)")
        return cls(**kw)

    def replace(self, **changes) -> "Scene":
        """A new validated scene with some fields changed (nested dicts merge)."""
        data = self.to_dict()
        for key, value in changes.items():
            if key in ("reference", "lammps") and isinstance(value, Mapping):
                data[key] = {**data[key], **value}
            else:
                data[key] = value
        return Scene.from_dict(data)

    def to_dict(self) -> dict:
        out = {}
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name == "effects":
                v = [e.as_dict() for e in v]
            elif dataclasses.is_dataclass(v):
                v = dataclasses.asdict(v)
            elif f.name in LAYER3D_FIELDS and self.geometry != "layer3d":
                continue
            out[f.name] = v
        return out

    @classmethod
    def from_yaml(cls, path_or_text) -> "Scene":
        """A scene from a YAML file (a path that exists) or from YAML text (read strictly:
        :mod:`analysis.yamlio`)."""
        from .yamlio import YamlError, load_yaml

        p = Path(str(path_or_text))
        if "\n" not in str(path_or_text) and p.exists():
            return cls.from_dict(read_yaml_mapping(p, "yaml"))
        try:
            data = load_yaml(str(path_or_text))
        except YamlError as exc:
            raise SceneError("yaml", str(path_or_text)[:60], f"valid YAML ({exc.problem_at})") from None
        return cls.from_dict(data)

    def to_yaml(self) -> str:
        import yaml

        return yaml.safe_dump(self.to_dict(), sort_keys=False)


#: What a refused scene file is said to need, by the kind of refusal (analysis.yamlio.YamlError).
_YAML_WANTED = {"missing": "an existing YAML file", "not_file": "a YAML file (this is a folder or a special file)",
                "unreadable": "a readable YAML file ({})", "not_utf8": "a YAML text file (this one is binary or not UTF-8)"}


def read_yaml_mapping(path, field: str) -> dict:
    """The mapping in the YAML file ``path`` (read strictly: :mod:`analysis.yamlio`); a one-line
    SceneError about ``field`` for anything else (missing, a folder or a FIFO, too big, binary,
    unreadable, invalid or ambiguous YAML, not a mapping).  Empty: {}."""
    from .yamlio import YamlError, read_yaml

    name = str(path)
    try:
        data = read_yaml(path)
    except YamlError as exc:
        if exc.kind == "too_big":
            from .yamlio import MAX_BYTES

            raise SceneError(field, name, f"a YAML file of at most {MAX_BYTES // 2**20} MB ({exc.problem})") from None
        wanted = _YAML_WANTED.get(exc.kind)
        if wanted is None:
            raise SceneError(field, name, f"valid YAML ({exc.problem_at})") from None
        raise SceneError(field, name, wanted.format(exc.problem_at)) from None
    if data is None:
        return {}
    if not isinstance(data, Mapping):
        raise SceneError(field, name, "a YAML mapping of scene fields")
    return dict(data)


def effect_doc() -> str:
    """A table of effects, for --help texts and the README."""
    return "\n".join(f"  {name:11s} {spec.doc}" for name, spec in EFFECTS.items())
