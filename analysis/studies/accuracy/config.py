"""The ``accuracy`` section of the config, resolved for one mode and checked.

The defaults live in two places only: ``config.yaml``'s ``accuracy`` section (every key of the
section) and ``workflow/schemas/config.schema.yaml`` (its structure, its types and ranges, and the
``default`` of the optional keys inside a mode).  :func:`load_config` lays the given section over
config.yaml's, validates the result against the schema (a bad key or value raises a
:class:`~analysis.campaign.ConfigError` naming ``accuracy.<key>``), fills the schema's defaults,
and checks what a schema cannot: every scene through :meth:`analysis.scene.Scene.from_dict`, the
mode's name, the scene names of a mode.
"""

from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping

from analysis.campaign import check_schema
from analysis.errors import SceneError
from analysis.scene import Scene
from analysis.studies.accuracy.settings import METHODS, ladder

REPO = Path(__file__).resolve().parents[3]
#: the file whose ``accuracy`` section holds the defaults (analysis.study_config)
CONFIG_PATH = REPO / "config" / "accuracy.yaml"
#: the schema of the whole config; ``properties.accuracy`` is the accuracy section's
SCHEMA_PATH = REPO / "workflow" / "schemas" / "config.schema.yaml"
#: the criteria the code reads (the schema documents each; config.yaml gives each a value)
CRITERIA = ("rel_tol", "n_sigma", "beta_zero")
#: the top-level keys a resolved section must have (config.yaml gives each a value)
SECTION_KEYS = ("mode", "base", "scenes", "reference_order", "criteria", "modes")


def _err(path, value, allowed):
    return SceneError(f"accuracy.{path}" if path else "accuracy", value, allowed)


@functools.lru_cache(maxsize=None)
def _full_schema() -> dict:
    from analysis.yamlio import read_yaml

    return read_yaml(SCHEMA_PATH)


def section_schema() -> dict:
    """The JSON schema of the ``accuracy`` section (a copy)."""
    return copy.deepcopy(_full_schema()["properties"]["accuracy"])


def check_section(section: Mapping) -> None:
    """Validate an ``accuracy`` section against the schema; raise ConfigError naming ``accuracy.<key>``."""
    full = _full_schema()
    wrapper = {"$schema": full.get("$schema"), "$defs": full.get("$defs", {}), "type": "object",
               "properties": {"accuracy": full["properties"]["accuracy"]}}
    check_schema({"accuracy": section}, wrapper)


@functools.lru_cache(maxsize=None)
def _config_yaml_section() -> dict:
    from analysis.yamlio import read_yaml

    data = read_yaml(CONFIG_PATH) or {}
    sec = data.get("accuracy") if isinstance(data, Mapping) else None
    if not isinstance(sec, Mapping):
        raise _err("", sec, f"an accuracy section in {CONFIG_PATH}")
    check_section(sec)
    return sec


def default_section() -> dict:
    """config.yaml's ``accuracy`` section, validated against the schema (a copy): the defaults."""
    return copy.deepcopy(_config_yaml_section())


def fill_defaults(data, schema: Mapping):
    """Set, in place, every key the schema gives a ``default`` and ``data`` leaves out (recursively)."""
    if not isinstance(data, dict) or not isinstance(schema, Mapping):
        return data
    props = schema.get("properties", {})
    for k, sub in props.items():
        if k not in data and isinstance(sub, Mapping) and "default" in sub:
            data[k] = copy.deepcopy(sub["default"])
    for k, v in data.items():
        fill_defaults(v, props[k] if k in props else schema.get("additionalProperties"))
    return data


def merge_section(defaults: Mapping, section: Mapping) -> dict:
    """``section`` laid over ``defaults``: a top-level key replaces the default's (``scenes`` the
    whole scene list), ``modes.<name>`` replaces that mode, ``criteria.<key>`` that criterion."""
    out = copy.deepcopy(dict(defaults))
    for k, v in section.items():
        if k == "modes" and isinstance(v, Mapping) and isinstance(out.get("modes"), Mapping):
            out["modes"] = {**out["modes"], **copy.deepcopy(dict(v))}
        elif k == "criteria" and isinstance(v, Mapping) and isinstance(out.get("criteria"), Mapping):
            out["criteria"] = {**out["criteria"], **copy.deepcopy(dict(v))}
        else:
            out[k] = copy.deepcopy(v)
    return out


@dataclass
class AccuracyConfig:
    """The ``accuracy`` section of the config, resolved for one mode and validated."""

    mode: str
    scenes: dict  # name -> Scene (validated)
    dense: dict  # name -> bool
    descriptions: dict
    reference_order: list
    criteria: dict
    spec: dict  # the mode's settings

    @property
    def scene_names(self) -> list[str]:
        return list(self.scenes)

    def methods(self) -> list[str]:
        return [m for m in METHODS if m in self.spec["ladders"]]

    def settings(self, scene_name: str, method: str):
        """The rungs (:class:`~analysis.studies.accuracy.settings.Setting`) of a method for a scene."""
        return ladder(self, scene_name, method)


def load_config(section: Mapping | None = None, mode: str | None = None) -> AccuracyConfig:
    """Resolve and check an ``accuracy`` section (config.yaml's for what it leaves out).

    ``section`` is laid over config.yaml's section (:func:`merge_section`); ``mode`` (or the
    section's ``mode``) picks the mode.  Raises SceneError (ConfigError) naming the key.
    """
    if section is not None and not isinstance(section, Mapping):
        raise _err("", section, "a mapping")
    cfg = merge_section(default_section(), section or {})
    check_section(cfg)
    for k in SECTION_KEYS:
        if k not in cfg:
            raise _err(k, None, "a value (required; config.yaml gives one)")
    mode = mode or cfg["mode"]
    if mode not in cfg["modes"]:
        raise _err("mode", mode, "one of " + ", ".join(cfg["modes"]))
    mode_schema = section_schema()["properties"]["modes"]["additionalProperties"]
    spec = _resolve_mode(mode, fill_defaults(copy.deepcopy(cfg["modes"][mode]), mode_schema))
    scenes, dense, desc = _scenes(cfg, spec)
    only = spec.get("scenes")
    if only is not None:
        missing = [s for s in only if s not in cfg["scenes"]]
        if missing:
            raise _err(f"modes.{mode}.scenes", missing, "names of accuracy.scenes")
    crit = {}
    for k in CRITERIA:
        if k not in cfg["criteria"]:
            raise _err(f"criteria.{k}", None, "a value (required; config.yaml gives one)")
        crit[k] = float(cfg["criteria"][k])
    return AccuracyConfig(mode=mode, scenes=scenes, dense=dense, descriptions=desc,
                          reference_order=list(cfg["reference_order"]), criteria=crit, spec=spec)


def _scenes(cfg: Mapping, spec: Mapping) -> tuple[dict, dict, dict]:
    """(name -> Scene, name -> dense, name -> description) of the scenes the mode runs."""
    scenes, dense, desc = {}, {}, {}
    only = spec.get("scenes")
    for name, sd in cfg["scenes"].items():
        sd = dict(sd)
        dense[name] = bool(sd.pop("dense", False))
        desc[name] = str(sd.pop("description", ""))
        try:
            sc = Scene.from_dict({**cfg["base"], **sd, "solver": "reference",
                                  "transient": spec["transient"], "measure": spec["window"]})
        except SceneError as exc:
            raise _err(f"scenes.{name}.{exc.field}", exc.value, exc.allowed) from None
        if sc.geometry != "column1d":
            raise _err(f"scenes.{name}.geometry", sc.geometry, "column1d")
        if only is None or name in only:
            scenes[name] = sc
    return scenes, dense, desc


def _resolve_mode(mode: str, spec: Mapping) -> dict:
    """A mode's settings (validated by the schema, defaults filled) with numbers as int / float.

    What the schema cannot say: ``best`` defaults to 4 x the window and 2 x the seeds; no
    ``max_cpu_seconds`` means no cap; a LAMMPS ladder needs at least one kn.
    """
    p = f"modes.{mode}"
    out = dict(spec)
    for k in ("transient", "window"):
        out[k] = float(out[k])
    out["seeds"] = int(out["seeds"])
    out["max_events_per_period"] = int(out["max_events_per_period"])
    out["max_cpu_seconds"] = float(out["max_cpu_seconds"]) if "max_cpu_seconds" in out else math.inf
    best = dict(out.get("best") or {})
    out["best"] = {"window": float(best.get("window", 4 * out["window"])),
                   "seeds": int(best.get("seeds", 2 * out["seeds"]))}
    out["windows"] = [float(w) for w in out["windows"]]
    if not out["ladders"]:
        raise _err(f"{p}.ladders", out["ladders"], "a mapping method -> ladder (at least one)")
    checked = {}
    for m, ls in out["ladders"].items():
        ls = dict(ls)
        for k, kind in (("seeds", int), ("window", float), ("transient", float)):
            if k in ls:
                ls[k] = kind(ls[k])
        if m.startswith("lammps"):
            ls["kn"] = [float(x) for x in ls["kn"]]
            ls["dt_fraction"] = [float(x) for x in ls["dt_fraction"]]
            ls["extra"] = [[float(a), float(b)] for a, b in ls["extra"]]
            if not ls["kn"] and not ls["extra"]:
                raise _err(f"{p}.ladders.{m}", ls, "at least one kn")
        else:
            ls["values"] = [float(x) for x in ls["values"]]
        checked[m] = ls
    out["ladders"] = checked
    return out
