"""The physical effects a scene can ask for.

A scene lists the effects it needs, by name, each with its parameters.  Both
solvers simulate exactly those and nothing else: the LAMMPS driver emits one
input fragment per listed effect (``lammps_inputs/effects/<name>.lmp``), and
the reference solver refuses a scene that lists an effect it cannot simulate.

Every effect is described once, here: its physical meaning, its parameters
with type, range and default, and which effects it needs.  The campaign schema
checks only the shape of an effect entry (a name, or a mapping with a name); the
names and parameters are validated here, when the Scene is built, before any job.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Any, Mapping

from .errors import SceneError


@dataclass(frozen=True)
class Param:
    """One parameter of an effect."""

    kind: type  # float, int or str
    default: Any
    lo: float | None = None  # inclusive lower bound (numbers)
    hi: float | None = None  # inclusive upper bound (numbers)
    choices: tuple[str, ...] = ()  # allowed values (strings)
    doc: str = ""

    def allowed(self) -> str:
        if self.kind is str:
            return "one of " + ", ".join(self.choices)
        lo = "-inf" if self.lo is None else repr(self.lo)
        hi = "inf" if self.hi is None else repr(self.hi)
        return f"a {self.kind.__name__} in [{lo}, {hi}]"

    def check(self, where: str, value):
        if self.kind is str:
            if not isinstance(value, str) or value not in self.choices:
                raise SceneError(where, value, self.allowed())
            return value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SceneError(where, value, self.allowed())
        if self.kind is int and (not float(value).is_integer()):
            raise SceneError(where, value, self.allowed())
        value = self.kind(value)
        if not math.isfinite(value):
            raise SceneError(where, value, self.allowed())
        if (self.lo is not None and value < self.lo) or (self.hi is not None and value > self.hi):
            raise SceneError(where, value, self.allowed())
        return value


@dataclass(frozen=True)
class EffectSpec:
    name: str
    doc: str
    params: Mapping[str, Param] = field(default_factory=dict)
    requires: tuple[str, ...] = ()
    geometries: tuple[str, ...] = ("column1d", "quasi2d", "layer3d")


EFFECTS: Mapping[str, EffectSpec] = MappingProxyType(
    {
        s.name: s
        for s in [
            EffectSpec(
                "gravity",
                "Uniform gravity -g along z.  Units: g = 1, so only g = 1 is the paper's.",
                {"g": Param(float, 1.0, 0.0, None, doc="gravitational acceleration (units of g)")},
            ),
            EffectSpec(
                "plate",
                "The vibrating bottom plate, moving by the scene's plate law "
                "(a*sin(omega*t) by default), with restitution e_wall.",
            ),
            EffectSpec(
                "normal",
                "Inelastic, frictionless normal contact between beads with restitution e. "
                "Hard spheres in the reference solver; a soft contact (hooke or hertz, set "
                "in the lammps solver settings) with damping coeff_restitution in LAMMPS.",
            ),
            EffectSpec(
                "friction",
                "Tangential (Coulomb) friction at contacts with coefficient mu.  Needs rotation.",
                {
                    "mu": Param(float, 0.5, 0.0, 10.0, doc="Coulomb friction coefficient"),
                    "model": Param(str, "linear_history", choices=("linear_history", "mindlin"),
                                   doc="LAMMPS tangential model"),
                    "kt_ratio": Param(float, 2.0 / 7.0, 0.0, 10.0,
                                      doc="tangential stiffness as a fraction of kn"),
                },
                requires=("rotation",),
            ),
            EffectSpec(
                "rolling",
                "Rolling resistance (SDS model) with coefficient mu_roll.  Needs friction.",
                {
                    "mu_roll": Param(float, 0.05, 0.0, 10.0, doc="rolling friction coefficient"),
                    "k_roll_ratio": Param(float, 0.1, 0.0, 10.0,
                                          doc="rolling stiffness as a fraction of kn"),
                },
                requires=("friction", "rotation"),
            ),
            EffectSpec(
                "rotation",
                "Rotational degrees of freedom (fix nve/sphere).  Only needed with friction.",
            ),
            EffectSpec(
                "side_walls",
                "Frictionless front and back walls of a thin quasi-2D cell, gap in units of d.",
                {"gap": Param(float, 1.1, 1.0, 10.0, doc="wall-to-wall gap (units of d)")},
                geometries=("quasi2d",),
            ),
            EffectSpec(
                "box_walls",
                "Side walls of a 3D layer at x = 0, Lx and y = 0, Ly (instead of periodic sides, as "
                "in Bizon et al. 1998), with the beads' own contact law, friction included.",
                geometries=("layer3d",),
            ),
            EffectSpec(
                "impact_law",
                "A normal damping whose restitution depends on the impact speed and rises towards 1 "
                "at small speeds (LAMMPS damping viscoelastic with a linear spring: 1 - e grows as "
                "v^(1/2)), calibrated so that e = e_ref at the impact speed sqrt(g d); bead-bead and "
                "bead-plate alike.  Replaces the constant e and e_wall of the normal contact.",
                {"e_ref": Param(float, 0.7, 0.05, 0.999,
                                doc="restitution at the normal impact speed sqrt(g d)")},
                geometries=("quasi2d", "layer3d"),
            ),
            EffectSpec(
                "drag",
                "Linear air drag F = -gamma*v on every bead.",
                {"gamma": Param(float, 0.0, 0.0, 100.0, doc="drag coefficient (units m*sqrt(g/d))")},
            ),
            EffectSpec(
                "cohesion",
                "Adhesive contacts (DMT normal model with surface energy); LAMMPS only.",
                {"surface_energy": Param(float, 0.0, 0.0, 100.0, doc="DMT work of adhesion")},
                geometries=("column1d", "quasi2d"),
            ),
        ]
    }
)

#: What the paper's 1D column needs, and nothing more.
DEFAULT_EFFECTS: dict[str, tuple[str, ...]] = {
    "column1d": ("gravity", "plate", "normal"),
    "quasi2d": ("gravity", "plate", "normal", "friction", "rotation", "side_walls"),
    "layer3d": ("gravity", "plate", "normal", "friction", "rotation"),
}

#: The effects without which no scene of this project makes sense.
MANDATORY = ("plate", "normal")


@dataclass(frozen=True)
class Effect:
    """One effect of a scene, with its fully resolved parameters."""

    name: str
    params: tuple[tuple[str, Any], ...] = ()

    def __getitem__(self, key):
        return dict(self.params)[key]

    def as_dict(self) -> dict:
        return {"name": self.name, **dict(self.params)}


def make_effect(spec, geometry: str, index: int = 0) -> Effect:
    """Validate one effect given as a name or a mapping ``{name: ..., param: ...}``."""
    where = f"effects[{index}]"
    if isinstance(spec, Effect):
        spec = spec.as_dict()
    if isinstance(spec, str):
        spec = {"name": spec}
    if not isinstance(spec, Mapping) or "name" not in spec:
        raise SceneError(where, spec, "an effect name or a mapping with a 'name' key")
    name = spec["name"]
    if name not in EFFECTS:
        raise SceneError(f"{where}.name", name, "one of " + ", ".join(EFFECTS))
    es = EFFECTS[name]
    if geometry not in es.geometries:
        raise SceneError(f"{where}.name", name, f"an effect of geometry {', '.join(es.geometries)} "
                         f"(this scene is {geometry})")
    params = {}
    for key, value in spec.items():
        if key == "name":
            continue
        if key not in es.params:
            allowed = ", ".join(es.params) or "no parameters"
            raise SceneError(f"{where}.{key}", value, f"a parameter of {name}: {allowed}")
        params[key] = es.params[key].check(f"{where}.{key}", value)
    for key, p in es.params.items():
        params.setdefault(key, p.default)
    return Effect(name, tuple(sorted(params.items())))


def make_effects(specs, geometry: str) -> tuple[Effect, ...]:
    """Validate an effect list, check dependencies, return it in canonical order."""
    if specs is None:
        specs = DEFAULT_EFFECTS[geometry]
    if isinstance(specs, str):
        specs = [s for s in specs.split(",") if s]
    if not isinstance(specs, (list, tuple)):
        raise SceneError("effects", specs, "a list of effect names or mappings")
    out = {}
    for i, s in enumerate(specs):
        eff = make_effect(s, geometry, i)
        if eff.name in out:
            raise SceneError("effects", eff.name, "each effect at most once")
        out[eff.name] = eff
    for name in MANDATORY:
        if name not in out:
            raise SceneError("effects", sorted(out), f"a list that includes {name!r}")
    for eff in out.values():
        for req in EFFECTS[eff.name].requires:
            if req not in out:
                raise SceneError("effects", eff.name, f"{eff.name} only together with {req!r}")
    order = list(EFFECTS)
    return tuple(sorted(out.values(), key=lambda e: order.index(e.name)))
