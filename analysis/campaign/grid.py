"""The scene table of a campaign: grids expanded to rows, each with its canonical identifier.

Pure Python, no Snakemake in here.  Configuration flows one way::

    config.yaml --(resolve_config: merge, schema defaults, JSON schema)--> checked dict
                --(grids expanded, floats canonical)--> rows
                --(Scene.from_dict per row)--> Scene --> solver

Any error on the way raises :class:`ConfigError` (a :class:`SceneError`) that
names the key, the value and what is allowed, before any simulation starts.

A campaign
----------
``base`` holds the scene fields every scene starts from.  ``grids`` is a list;
each grid lists *columns* with one value, a list of values, or a range, and
expands to the Cartesian product of its columns (times its optional explicit
``points``).  Columns are the scene's fields with identifier-safe names: the
top-level fields (``N``, ``omega``, ``a``, ``e``, ``e_wall``, ``solver``,
``seed``, ``measure`` ...) and the solver settings as ``reference_<key>`` and
``lammps_<key>`` (``reference_tc``, ``lammps_kn`` ...).  ``e_wall: e`` ties e'
to e.  Identical scenes from several grids are run once.

Scene identifiers (paths)
-------------------------
Every scene has one canonical identifier, also its folder under
``results/<campaign>/``::

    <solver>/N~<N>_e~<e>_e_wall~<e_wall>/omega~<omega>_a~<a>_seed~<seed>[_<col>~<value>...]

Numbers are formatted by :func:`analysis.scene.canon`.  The optional tail lists,
in a fixed order, every other column whose value differs from ``base``; the
settings of the solver a scene does not use are reset to ``base``.  So the
identifier determines the scene within a campaign, equal scenes share it, and
adding a grid never renames existing results.
"""

from __future__ import annotations

import copy
import dataclasses
import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from ..errors import SceneError
from ..scene import LAYER3D_FIELDS, LammpsSettings, ReferenceSettings, Scene, canon
from .config import CAMPAIGN_NAME, ConfigError, resolve_data

# --------------------------------------------------------------------------- columns

_SCENE_FIELDS = [f.name for f in dataclasses.fields(Scene)]
#: (a campaign runs the column and the quasi-2D cell; the 3D layer's own fields are no columns)
TOP_COLUMNS = tuple(n for n in _SCENE_FIELDS
                    if n not in ("reference", "lammps", "effects") and n not in LAYER3D_FIELDS)
REFERENCE_COLUMNS = tuple("reference_" + f.name for f in dataclasses.fields(ReferenceSettings))
LAMMPS_COLUMNS = tuple("lammps_" + f.name for f in dataclasses.fields(LammpsSettings))
#: Every column a grid may vary, in the canonical order used in identifiers.
COLUMNS = TOP_COLUMNS + REFERENCE_COLUMNS + LAMMPS_COLUMNS
#: Columns always spelled out in a scene identifier.
ID_COLUMNS = ("solver", "N", "e", "e_wall", "omega", "a", "seed")
#: What a grid can be used for (figures it feeds).
USES = ("maps", "atlas", "crosscheck")

#: Largest grid accepted (a guard against typos such as step: 1e-9).
MAX_SCENES_PER_GRID = 200_000
#: Most scenes of a whole campaign (its grids together), and most trajectories: bounded before
#: the next grid is expanded, so a config of many big grids is refused, never built.
MAX_SCENES = 1_000_000
MAX_TRAJECTORIES = 1_000

GRID_NAME = CAMPAIGN_NAME


def _default_of(column: str):
    d = Scene()
    if column.startswith("reference_"):
        return getattr(d.reference, column[len("reference_"):])
    if column.startswith("lammps_"):
        return getattr(d.lammps, column[len("lammps_"):])
    return getattr(d, column)


def _kind_of(column: str) -> type:
    v = _default_of(column)
    return type(v)


# --------------------------------------------------------------------------- grids


def _canonical_value(column: str, value):
    """Numbers of float columns pass through their canonical text, so paths and scenes agree (numeric
    text too: the scene reads it as a number)."""
    kind = _kind_of(column)
    if kind in (float, int) and isinstance(value, str):  # numeric text (YAML reads 1e-5 so), read as the scene reads it
        try:
            number = float(value)
        except ValueError:
            number = math.nan
        if math.isfinite(number):
            value = number
    if kind is float and isinstance(value, (int, float)) and not isinstance(value, bool):
        if math.isfinite(value):
            return float(canon(float(value)))
    if kind is int and isinstance(value, float) and value.is_integer():
        return int(value)
    return value


def _expand_values(where: str, column: str, spec) -> list:
    """The list of values a grid column stands for."""
    if isinstance(spec, Mapping):
        start, stop = spec.get("start"), spec.get("stop")
        for k in ("start", "stop", "step", "num"):
            v = spec.get(k)
            if k in spec and (isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v)):
                raise ConfigError(f"{where}.{k}", v, "a finite number")
        if spec.get("step") is not None and spec["step"] <= 0:
            raise ConfigError(f"{where}.step", spec["step"], "a number > 0")
        if "num" in spec and (spec["num"] < 1 or spec["num"] > MAX_SCENES_PER_GRID):
            raise ConfigError(f"{where}.num", spec["num"], f"an integer in [1, {MAX_SCENES_PER_GRID}]")
        if "step" in spec and (stop - start) / spec["step"] + 1 > MAX_SCENES_PER_GRID:  # values, not steps
            raise ConfigError(where, dict(spec), f"a range of at most {MAX_SCENES_PER_GRID} values")
        if "num" in spec:
            num = int(spec["num"])
            if num == 1:
                values = [float(start)]
            else:
                values = [start + (stop - start) * k / (num - 1) for k in range(num)]
        else:
            step = spec["step"]
            n = int(math.floor((stop - start) / step + 1e-9)) + 1
            if n < 1:
                raise ConfigError(where, dict(spec), "a range with start <= stop and step > 0")
            values = [start + k * step for k in range(n)]
        if _kind_of(column) is int:
            return [int(round(v)) for v in values]
        return [float(canon(float(v))) for v in values]
    if isinstance(spec, list):
        if not spec:
            raise ConfigError(where, spec, "a non-empty list")
        if len(set(map(repr, spec))) != len(spec):
            raise ConfigError(where, spec, "a list without repeated values")
        return list(spec)
    return [spec]


@dataclass(frozen=True)
class Row:
    """One scene of a campaign."""

    scene_id: str
    scene: Scene
    values: Mapping[str, Any]  # column -> value (after validation)
    grids: tuple[str, ...]

    def as_record(self) -> dict:
        return {"scene_id": self.scene_id, "grids": ";".join(self.grids), **dict(self.values)}


def _scene_values(scene: Scene) -> dict:
    vals = {c: getattr(scene, c) for c in TOP_COLUMNS}
    vals.update({c: getattr(scene.reference, c[len("reference_"):]) for c in REFERENCE_COLUMNS})
    vals.update({c: getattr(scene.lammps, c[len("lammps_"):]) for c in LAMMPS_COLUMNS})
    return vals


def _apply(base: Mapping, values: Mapping) -> dict:
    data = copy.deepcopy(dict(base))
    for col, v in values.items():
        if col.startswith("reference_"):
            data.setdefault("reference", {})
            data["reference"] = {**(data["reference"] or {}), col[len("reference_"):]: v}
        elif col.startswith("lammps_"):
            data.setdefault("lammps", {})
            data["lammps"] = {**(data["lammps"] or {}), col[len("lammps_"):]: v}
        else:
            data[col] = v
    return data


def scene_id(scene: Scene, base_scene: Scene) -> str:
    """The canonical identifier (relative folder) of ``scene`` in a campaign with ``base_scene``."""
    vals = _scene_values(scene)
    basev = _scene_values(base_scene)
    c = {k: canon(v) for k, v in vals.items()}
    head = (f"{c['solver']}/N~{c['N']}_e~{c['e']}_e_wall~{c['e_wall']}/"
            f"omega~{c['omega']}_a~{c['a']}_seed~{c['seed']}")
    tail = []
    for col in COLUMNS:
        if col in ID_COLUMNS:
            continue
        if c[col] != canon(basev[col]):
            tail.append(f"{col}~{_path_safe(c[col])}")
    if scene.effects != base_scene.effects:
        names = "+".join(e.name for e in scene.effects)
        tail.append(f"effects~{names}")
    return head + "".join("_" + t for t in tail)


def _path_safe(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9.+-]", "-", text)


def _irrelevant_reset(scene: Scene, base_scene: Scene) -> Scene:
    """Reset the settings of the solver this scene does not use to the base ones."""
    if scene.solver == "reference" and scene.lammps != base_scene.lammps:
        return dataclasses.replace(scene, lammps=base_scene.lammps)
    if scene.solver == "lammps" and scene.reference != base_scene.reference:
        return dataclasses.replace(scene, reference=base_scene.reference)
    return scene


class _FromSpec:
    """A value shown together with the grid entry it came from (a range or a list)."""

    def __init__(self, value, spec):
        self.value, self.spec = value, spec

    def __repr__(self):
        kind = "range" if isinstance(self.spec, Mapping) else "list"
        return f"{self.value!r} (from the {kind} {dict(self.spec) if kind == 'range' else self.spec!r})"


def _scene_or_error(where: str, data: Mapping, values: Mapping, specs: Mapping | None = None,
                    point_where: str = "", point: Mapping | None = None) -> Scene:
    try:
        return Scene.from_dict(data)
    except SceneError as exc:
        field = exc.field
        col = field.replace(".", "_", 1) if field.startswith(("reference.", "lammps.")) else field
        if point and col in point:
            key = f"{point_where}.{col}"
        else:
            key = f"{where}.{col}" if col in values else f"{where} -> scene.{field}"
        value = exc.value
        spec = (specs or {}).get(col)
        if isinstance(spec, (Mapping, list)):
            value = _FromSpec(value, spec)
        raise ConfigError(key, value, exc.allowed) from None


def expand_grid(index: int, grid: Mapping, base: Mapping, base_scene: Scene) -> list[tuple[Scene, dict]]:
    """Scenes of one grid (before deduplication), each with its column values."""
    where = f"grids[{index}]"
    cols = {k: v for k, v in grid.items() if k not in ("name", "use", "points", "description", "where")}
    band = _band(where, grid.get("where"))
    for k in cols:
        if k not in COLUMNS:
            raise ConfigError(f"{where}.{k}", cols[k], "a column: " + ", ".join(COLUMNS))
    tie_e_wall = cols.get("e_wall") == "e"
    if tie_e_wall:
        cols.pop("e_wall")
    axes = [(k, _expand_values(f"{where}.{k}", k, v)) for k, v in cols.items()]
    points = grid.get("points") or [{}]
    size = len(points) * math.prod(len(v) for _, v in axes)
    if size > MAX_SCENES_PER_GRID:
        raise ConfigError(where, f"{size} scenes", f"a grid of at most {MAX_SCENES_PER_GRID} scenes")
    out = []
    for pi, point in enumerate(points):
        for k in point:
            if k not in COLUMNS:
                raise ConfigError(f"{where}.points[{pi}].{k}", point[k], "a column: " + ", ".join(COLUMNS))
            if k in cols:
                raise ConfigError(f"{where}.points[{pi}].{k}", point[k],
                                  f"a column not already set by the grid itself ({k} is)")
        for combo in itertools.product(*[vals for _, vals in axes]):
            values = {k: _canonical_value(k, v) for (k, _), v in zip(axes, combo)}
            values.update({k: _canonical_value(k, v) for k, v in point.items()})
            if tie_e_wall:
                values["e_wall"] = values.get("e", base.get("e", base_scene.e))
            scene = _scene_or_error(where, _apply(base, values), values, cols,
                                    point_where=f"{where}.points[{pi}]", point=point)
            if band(scene):
                out.append((_irrelevant_reset(scene, base_scene), values))
    if not out:
        raise ConfigError(f"{where}.where", grid.get("where"), "a band that keeps at least one point of the grid")
    _check_seeds(where, grid, out)
    return out


#: Derived quantities a grid's ``where:`` band may restrict (scene -> value).
BAND_QUANTITIES: dict[str, Callable[[Scene], float]] = {
    "Gamma": lambda s: s.a * s.omega**2,  # peak plate acceleration / g
    "a_omega": lambda s: s.a * s.omega,   # peak plate velocity / sqrt(g d)
}


def _band(where: str, spec) -> Callable[[Scene], bool]:
    """The filter of a grid's ``where: {Gamma: {min: .., max: ..}, a_omega: {...}}`` (inclusive
    bounds, with a relative tolerance of 1e-9 so a bound written as a grid value keeps it)."""
    if spec is None:
        return lambda scene: True
    if not isinstance(spec, Mapping) or not spec:
        raise ConfigError(f"{where}.where", spec, "a mapping of " + ", ".join(BAND_QUANTITIES) + " to {min, max}")
    bounds = []
    for q, b in spec.items():
        key = f"{where}.where.{q}"
        if q not in BAND_QUANTITIES:
            raise ConfigError(key, b, "one of " + ", ".join(BAND_QUANTITIES))
        if not isinstance(b, Mapping) or not b or set(b) - {"min", "max"}:
            raise ConfigError(key, b, "a mapping {min: number, max: number} (either may be left out)")
        for k, v in b.items():
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ConfigError(f"{key}.{k}", v, "a finite number")
        lo, hi = float(b.get("min", -math.inf)), float(b.get("max", math.inf))
        if lo > hi:
            raise ConfigError(f"{key}", dict(b), "min <= max")
        bounds.append((BAND_QUANTITIES[q], lo, hi))

    def keep(scene: Scene) -> bool:
        for f, lo, hi in bounds:
            x = f(scene)
            tol = 1e-9 * max(abs(x), 1.0)
            if not (lo - tol <= x <= hi + tol):
                return False
        return True

    return keep


def _check_seeds(where: str, grid: Mapping, out: list) -> None:
    """A maps grid combines its seeds per cell (analysis.map_tables.combine_seeds), so they must be
    independent samples: several seeds of a touching reference column are copies (the seed only
    enters through a random initial state)."""
    if "maps" not in (grid.get("use") or []):
        return
    seeds: dict[tuple, set] = {}
    for scene, _ in out:
        if scene.solver == "reference" and scene.initial == "touching":
            seeds.setdefault((scene.N, scene.omega, scene.a), set()).add(scene.seed)
    if any(len(v) > 1 for v in seeds.values()):
        raise ConfigError(f"{where}.seed", grid.get("seed"),
                          "one seed per cell, or initial: random: the seed only enters through a random "
                          "initial state, so the seeds of a touching column are copies, not samples")


@dataclass
class Campaign:
    """A validated campaign: its name, settings and scene table."""

    name: str
    config: dict
    base_scene: Scene
    rows: list[Row]
    grids: dict[str, dict]  # name -> grid spec (with its 'use' list)
    trajectories: list[tuple[str, Scene, str]] = field(default_factory=list)  # (id, scene, label)

    @property
    def by_id(self) -> dict[str, Row]:
        return {r.scene_id: r for r in self.rows}

    def ids(self, solver: str | None = None) -> list[str]:
        return [r.scene_id for r in self.rows if solver is None or r.scene.solver == solver]

    def rows_of(self, grid: str) -> list[Row]:
        return [r for r in self.rows if grid in r.grids]

    def grids_using(self, use: str) -> list[str]:
        return [n for n, g in self.grids.items() if use in (g.get("use") or [])]

    def table(self):
        import pandas as pd

        return pd.DataFrame([r.as_record() for r in self.rows])

    def map_slices(self) -> list[str]:
        """Slices (N, e, e') of every grid used for maps that span at least 2 omegas and 2 amplitudes."""
        out = []
        for g in self.grids_using("maps"):
            groups: dict[str, set] = {}
            for r in self.rows_of(g):
                s = r.scene
                if s.solver != "reference":
                    continue
                key = map_slice_id(s)
                groups.setdefault(key, set()).add((s.omega, s.a))
            for key, pts in groups.items():
                if len({p[0] for p in pts}) >= 2 and len({p[1] for p in pts}) >= 2 and key not in out:
                    out.append(key)
        return out


def map_slice_id(scene: Scene) -> str:
    return f"N~{scene.N}_e~{canon(scene.e)}_e_wall~{canon(scene.e_wall)}"


def load_campaign(config: Mapping, schema: Mapping | str | Path | None = None, *,
                  check: Callable[[Scene], None] | None = None) -> Campaign:
    """Validate a campaign config and expand it to its scene table (raises ConfigError).

    ``config`` is resolved as every entry point resolves it (:func:`resolve_data`: the schema's
    defaults filled in, the schema checked; ``schema`` None means the project's schema).
    ``check`` (default :func:`runnable_check` of the config's limits) is called for every scene
    and trajectory before anything runs; its :class:`SceneError` comes back naming the scene.
    """
    from .config import SCHEMA

    config = resolve_data(config, schema=SCHEMA if schema is None else schema)
    name = config["campaign"]
    base = _canonical_base(config.get("base") or {})
    try:
        base_scene = Scene.from_dict(base)
    except SceneError as exc:
        raise ConfigError(f"base.{exc.field}", exc.value, exc.allowed) from None
    grids_cfg = config.get("grids") or []
    if not isinstance(grids_cfg, list) or not grids_cfg:
        raise ConfigError("grids", grids_cfg, "a non-empty list of grids")
    seen: dict[str, Row] = {}
    order: list[str] = []
    grids: dict[str, dict] = {}
    for i, grid in enumerate(grids_cfg):
        if not isinstance(grid, Mapping):
            raise ConfigError(f"grids[{i}]", grid, "a mapping of columns")
        gname = grid.get("name")
        if not isinstance(gname, str) or not GRID_NAME.fullmatch(gname):
            raise ConfigError(f"grids[{i}].name", gname, "a name of letters, digits, '_' and '-'")
        if gname in grids:
            raise ConfigError(f"grids[{i}].name", gname, "a grid name not used twice")
        for u in grid.get("use") or []:
            if u not in USES:
                raise ConfigError(f"grids[{i}].use", u, "one of " + ", ".join(USES))
        grids[gname] = dict(grid)
        if len(seen) > MAX_SCENES:
            raise ConfigError("grids", f"more than {len(seen)} scenes by grids[{i - 1}]",
                              f"a campaign of at most {MAX_SCENES} scenes")
        for scene, _values in expand_grid(i, grid, base, base_scene):
            sid = scene_id(scene, base_scene)
            if sid in seen:
                old = seen[sid]
                if old.scene != scene:  # pragma: no cover - identifiers are injective by construction
                    raise ConfigError(f"grids[{i}]", sid, "scenes with distinct identifiers")
                if gname not in old.grids:
                    seen[sid] = dataclasses.replace(old, grids=old.grids + (gname,))
                continue
            seen[sid] = Row(sid, scene, _scene_values(scene), (gname,))
            order.append(sid)
    rows = [seen[s] for s in order]
    if len(rows) > MAX_SCENES:
        raise ConfigError("grids", f"{len(rows)} scenes", f"a campaign of at most {MAX_SCENES} scenes")
    if len(config.get("trajectories") or []) > MAX_TRAJECTORIES:
        raise ConfigError("trajectories", f"{len(config['trajectories'])} trajectories",
                          f"at most {MAX_TRAJECTORIES}")
    camp = Campaign(name, config, base_scene, rows, grids)
    camp.trajectories = _trajectories(config, base, base_scene)
    check = runnable_check(config) if check is None else check
    for sid, scene in [(r.scene_id, r.scene) for r in rows] + [(f"trajectories/{t[0]}", t[1])
                                                                for t in camp.trajectories]:
        try:
            check(scene)
        except SceneError as exc:
            raise ConfigError(f"scene {sid}: {exc.field}", exc.value, exc.allowed) from None
    return camp


def _canonical_base(base: Mapping) -> dict:
    """The base with the numbers of its columns canonical, as a grid's values are: a scene taken
    from the base and the same scene set by a grid are one scene, with one identifier."""
    out = dict(base)
    for k, v in base.items():
        if k in TOP_COLUMNS:
            out[k] = _canonical_value(k, v)
        elif k in ("reference", "lammps") and isinstance(v, Mapping):
            out[k] = {s: _canonical_value(f"{k}_{s}", x) if f"{k}_{s}" in COLUMNS else x for s, x in v.items()}
    return out


def runnable_check(config: Mapping) -> Callable[[Scene], None]:
    """The solvers' own checks of one scene (:func:`analysis.checks.check_runnable`), with the
    memory limit of the config's ``limits.memory_gb`` (its default from the schema)."""
    from ..checks import check_runnable

    limit = float(config["limits"]["memory_gb"])
    return lambda scene: check_runnable(scene, memory_limit_gb=limit)


def _trajectories(config: Mapping, base: Mapping, base_scene: Scene) -> list[tuple[str, Scene, str]]:
    opts = config["figures"]["trajectories"]  # defaults from the schema
    periods = opts["periods"]
    spp = opts["samples_per_period"]
    out = []
    for i, point in enumerate(config.get("trajectories") or []):
        point = dict(point)
        label = str(point.pop("label", f"({i + 1})"))
        where = f"trajectories[{i}]"
        for k in point:
            if k not in COLUMNS:
                raise ConfigError(f"{where}.{k}", point[k], "a column: " + ", ".join(COLUMNS))
        values = {k: _canonical_value(k, v) for k, v in point.items()}
        values.update(measure=float(periods), samples_per_period=int(spp))
        scene = _irrelevant_reset(_scene_or_error(where, _apply(base, values), values), base_scene)
        tid = scene_id(scene, base_scene.replace(measure=float(periods), samples_per_period=int(spp)))
        if tid not in [t[0] for t in out]:
            out.append((tid, scene, label))
    return out


