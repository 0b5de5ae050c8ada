"""A campaign config, resolved one way wherever it runs: files merged in order, command-line
overrides on top, the schema's defaults filled in, then validated against the JSON schema.

The defaults live in one place, ``workflow/schemas/config.schema.yaml`` (``default:``
keywords).  The Snakefile, ``python -m analysis.campaign`` and the tests all call
:func:`resolve_config`, so one config file means one scene table whether Snakemake runs in the
repository, with ``--directory`` elsewhere, or not at all.  No Snakemake in here.
"""

from __future__ import annotations

import copy
import math
import re
from pathlib import Path
from typing import Any, Iterable, Mapping

from ..errors import SceneError

#: The project's config schema (its defaults are the only defaults of a campaign config).
SCHEMA = Path(__file__).resolve().parents[2] / "workflow" / "schemas" / "config.schema.yaml"
#: The default campaign, used when no config file is given.
DEFAULT_CONFIG = Path(__file__).resolve().parents[2] / "config.yaml"

#: A campaign or grid name (used with fullmatch: "p3\n" is no name; Python's ``$`` would let it pass).
CAMPAIGN_NAME = re.compile(r"[A-Za-z0-9][A-Za-z0-9_-]*")
#: Folders under results/ that belong to other parts of the project: no campaign may use them.
RESERVED_NAMES = ("accuracy", "quasi2d", "quasi2d_wide", "benchmarks", "logs")


class ConfigError(SceneError):
    """The campaign config is invalid.  ``field`` is the dotted key path."""

    def __init__(self, field: str, value, allowed: str):
        super().__init__(field, value, allowed)
        self.args = (f"campaign config: {field}: got {_short(value)}; allowed: {allowed}",)

    def __str__(self):
        return self.args[0]


def _short(value, n: int = 80) -> str:
    text = repr(value)
    return text if len(text) <= n else text[: n - 3] + "..."


# --------------------------------------------------------------------------- schema


def load_schema(path: str | Path = SCHEMA) -> dict:
    """A JSON schema from a YAML file (read strictly): a mapping, or a one-line YamlError."""
    from ..yamlio import read_yaml_mapping

    data = read_yaml_mapping(path, "a mapping (a JSON schema)")
    if not data:
        from ..yamlio import YamlError

        raise YamlError(str(path), "not_mapping", "an empty file, not a JSON schema")
    return data


def _path_text(parts: Iterable) -> str:
    out = ""
    for p in parts:
        if isinstance(p, int):
            out += f"[{p}]"
        else:
            out += ("." if out else "") + str(p)
    return out or "(top level)"


def _describe(schema: Mapping | bool) -> str:
    if not isinstance(schema, Mapping):  # false: the one schema not a mapping that any value fails
        return "no value (the schema allows nothing here)"
    if "description" in schema:
        return schema["description"]
    if "enum" in schema:
        return "one of " + ", ".join(map(str, schema["enum"]))
    t = schema.get("type")
    return f"a value of type {t}" if t else "a value matching the schema"


def check_schema(config: Mapping, schema: Mapping) -> None:
    """Validate ``config`` against the JSON ``schema``; raise ConfigError naming the key."""
    import jsonschema

    validator_cls = jsonschema.validators.validator_for(schema)
    validator = validator_cls(schema)
    errors = sorted(validator.iter_errors(config), key=lambda e: (-len(e.path), list(map(str, e.path))))
    if not errors:
        return
    # Prefer the deepest error; among those, an unknown key over a type error.
    err = errors[0]
    path = list(err.absolute_path)
    if err.validator == "additionalProperties":
        known = err.schema.get("properties", {})
        patterns = list(err.schema.get("patternProperties", {}))
        # jsonschema reports this error only for an object with at least one such key
        key = sorted(k for k in err.instance if k not in known and not any(re.search(p, k) for p in patterns))[0]
        allowed = ", ".join(sorted(known) + [f"/{p}/" for p in patterns]) or "no keys"
        raise ConfigError(_path_text(path + [key]), err.instance[key], f"a known key ({allowed})")
    if err.validator == "required":
        missing = [k for k in err.validator_value if k not in err.instance]
        raise ConfigError(_path_text(path + missing[:1]), None,
                          f"this key is required ({_describe(err.schema.get('properties', {}).get(missing[0], {}))})")
    if err.validator in ("oneOf", "anyOf"):
        raise ConfigError(_path_text(path), err.instance, _describe(err.schema))
    # (an error of iter_errors has no parent: the failing schema itself is described)
    raise ConfigError(_path_text(path), err.instance, f"{_describe(err.schema)} ({err.message})")


def _resolve_ref(node: Mapping, root: Mapping) -> Mapping:
    while isinstance(node, Mapping) and "$ref" in node:
        ref = node["$ref"]
        if not ref.startswith("#/"):
            break
        target: Any = root
        for part in ref[2:].split("/"):
            target = target[part]
        node = target
    return node


def fill_defaults(data: Any, schema: Mapping, root: Mapping | None = None) -> Any:
    """``data`` with every ``default`` of the schema filled in where a key is absent (recursively
    into objects).  Only plain ``properties`` are followed (not oneOf branches)."""
    root = schema if root is None else root
    node = _resolve_ref(schema, root)
    if not isinstance(data, dict) or not isinstance(node, Mapping):
        return data
    for key, sub in (node.get("properties") or {}).items():
        sub_r = _resolve_ref(sub, root)
        default = sub.get("default", sub_r.get("default")) if isinstance(sub_r, Mapping) else None
        if key not in data and default is not None:
            data[key] = copy.deepcopy(default)
        elif isinstance(data.get(key), dict) and isinstance(default, Mapping):
            data[key] = {**copy.deepcopy(default), **data[key]}  # an object's default fills its absent keys
        if key in data:
            data[key] = fill_defaults(data[key], sub, root)
    return data


def coerce_scalars(data: Any, schema: Mapping, root: Mapping | None = None) -> Any:
    """Snakemake's ``--config key={a: 1}`` gives nested values as strings: a string where the
    schema wants a boolean, integer or number is read as YAML (and kept if it is not one)."""
    from ..yamlio import YamlError, load_yaml

    root = schema if root is None else root
    node = _resolve_ref(schema, root)
    if not isinstance(data, dict) or not isinstance(node, Mapping):
        return data
    for key, sub in (node.get("properties") or {}).items():
        if key not in data:
            continue
        sub_r = _resolve_ref(sub, root)
        want = sub_r.get("type") if isinstance(sub_r, Mapping) else None
        if isinstance(data[key], str) and want in ("boolean", "integer", "number"):
            try:
                value = load_yaml(data[key], f"--config {key}")
            except YamlError:
                continue
            ok = {"boolean": isinstance(value, bool),
                  "integer": isinstance(value, int) and not isinstance(value, bool),
                  "number": isinstance(value, (int, float)) and not isinstance(value, bool)}[want]
            if ok:
                data[key] = value
        else:
            data[key] = coerce_scalars(data[key], sub, root)
    return data


# --------------------------------------------------------------------------- one meaning


def merge(base: dict, extra: Mapping) -> dict:
    """Deep merge as Snakemake does for several --configfile / --config: mappings merge, the rest
    is replaced."""
    for k, v in extra.items():
        if isinstance(v, Mapping) and isinstance(base.get(k), dict):
            merge(base[k], v)
        else:
            base[k] = copy.deepcopy(v)
    return base


def read_config_file(path: str | Path) -> dict:
    """The mapping of a campaign config file, read strictly (:mod:`analysis.yamlio`: duplicate
    keys, YAML 1.1 octal and base-60 numbers, alias bombs, FIFOs, huge or non-UTF-8 files are
    refused in one line naming the file and the place)."""
    from ..yamlio import read_yaml

    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError("(top level)", data, f"a mapping of campaign keys in {path}")
    return data


def resolve_config(files: Iterable[str | Path] = (), overrides: Mapping | None = None, *,
                   schema: Mapping | str | Path | None = SCHEMA) -> dict:
    """The one meaning of a campaign config.

    ``files`` are merged in order (none given: the project's ``config.yaml``), then
    ``overrides`` (Snakemake's ``--config``); the schema's defaults fill every absent key and the
    result is validated.  Relative file names are taken relative to the current directory, as
    every command line does; nothing depends on where the workflow lives.
    """
    files = list(files) or [DEFAULT_CONFIG]
    data: dict = {}
    for f in files:
        merge(data, read_config_file(f))
    return resolve_data(merge(data, overrides or {}), schema=schema)


def resolve_data(data: Mapping, *, schema: Mapping | str | Path | None = SCHEMA) -> dict:
    """Defaults filled in and validated (a dict that is already merged)."""
    if not isinstance(data, Mapping):
        raise ConfigError("(top level)", data, "a mapping of campaign keys")
    data = copy.deepcopy(dict(data))
    _check_finite(data, [])
    if schema is not None:
        if not isinstance(schema, Mapping):
            schema = load_schema(schema)
        from ..study_config import with_studies

        with_studies(data, schema.get("properties") or {})  # a study section absent: config/<study>.yaml's
        coerce_scalars(data, schema)
        check_schema(data, schema)
        fill_defaults(data, schema)
    check_name(data)
    return data


#: Largest integer any key takes (a seed is below 2**31, a count far below): a 400-digit integer is
#: refused here, not by an OverflowError where it meets a float.
MAX_INTEGER = 10**18


def _check_finite(node, path: list) -> None:
    """NaN or infinity is no value of any key (JSON schema's bounds let NaN through), nor is an
    integer beyond :data:`MAX_INTEGER`."""
    if isinstance(node, float) and not math.isfinite(node):
        raise ConfigError(_path_text(path), node, "a finite number")
    if isinstance(node, int) and not isinstance(node, bool) and abs(node) > MAX_INTEGER:
        raise ConfigError(_path_text(path), f"an integer of {len(str(abs(node)))} digits",
                          f"an integer of at most {len(str(MAX_INTEGER)) - 1} digits")
    if isinstance(node, Mapping):
        for k, v in node.items():
            _check_finite(v, path + [k])
    elif isinstance(node, list):
        for i, v in enumerate(node):
            _check_finite(v, path + [i])


def check_name(config: Mapping) -> str:
    """The campaign name: identifier-safe and not a folder another part of the project writes."""
    name = config.get("campaign")
    if not isinstance(name, str) or not CAMPAIGN_NAME.fullmatch(name):
        raise ConfigError("campaign", name, "a name of letters, digits, '_' and '-'")
    q2d = (config.get("quasi2d") or {}).get("name", "quasi2d")
    reserved = set(RESERVED_NAMES) | {q2d}
    if name.lower() in {r.lower() for r in reserved}:
        raise ConfigError("campaign", name, "a name other than the reserved results folders "
                          + ", ".join(sorted(reserved)))
    return name
