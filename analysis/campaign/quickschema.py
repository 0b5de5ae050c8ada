"""A quick, conservative JSON-schema check for the record schema: a yes that is always right, or
"ask jsonschema".

``jsonschema`` takes ~1.3 ms per record (it builds a validator per sub-schema), which is most of
reading one, and a campaign reads every record before each run and again when it aggregates.
:func:`compile_schema` turns a schema into a function that returns True only where jsonschema
would find no error, and False wherever it is not sure; :func:`analysis.campaign.records.inspect_record`
asks jsonschema itself (for the verdict and the message) whenever it says False.  So a record is
never taken as valid that jsonschema would reject; the quick check only saves time on the
records that are valid.

It knows the keywords the record schema uses and decides them more strictly than JSON Schema
(draft 2020-12) where that is simpler: ``integer`` is an int, not 1.0; ``const`` and ``enum``
want the same type; ``minimum`` refuses NaN.  ``if`` is the one place strictness would be
unsound (a stricter "if" would skip its "then"), so it takes only ``properties`` of string
``const``, decided exactly as jsonschema does.  A schema with any other keyword compiles to None:
jsonschema alone then.  ``tests/test_quickschema.py`` checks that every yes is jsonschema's.
"""

from __future__ import annotations

import re
from typing import Any, Callable, Mapping

#: Keywords that only annotate (no effect on validity).
ANNOTATIONS = frozenset({"$schema", "$id", "$comment", "$defs", "title", "description", "default", "examples"})
KEYWORDS = frozenset({"type", "const", "enum", "required", "properties", "additionalProperties", "items",
                      "minLength", "minimum", "pattern", "$ref", "allOf", "if", "then"}) | ANNOTATIONS

_TYPES: dict[str, Callable[[Any], bool]] = {
    "object": lambda x: type(x) is dict,
    "array": lambda x: type(x) is list,
    "string": lambda x: type(x) is str,
    "integer": lambda x: type(x) is int,
    "number": lambda x: type(x) in (int, float),
    "boolean": lambda x: type(x) is bool,
    "null": lambda x: x is None,
}


class Unsupported(Exception):
    """The schema uses something the quick check does not decide."""


def _same(x, c) -> bool:
    return type(x) is type(c) and x == c


def _if_holds(schema: Mapping) -> Callable[[Any], bool]:
    """Exactly jsonschema's verdict on an ``if`` of ``properties`` with string ``const`` values."""
    if set(schema) - ANNOTATIONS != {"properties"}:
        raise Unsupported(f"if: {sorted(schema)}")
    consts = {}
    for key, sub in schema["properties"].items():
        if set(sub) - ANNOTATIONS != {"const"} or type(sub["const"]) is not str:
            raise Unsupported(f"if: properties.{key}")
        consts[key] = sub["const"]

    def holds(x) -> bool:  # not an object, or a key absent: vacuously true
        return type(x) is not dict or all(x[k] == c for k, c in consts.items() if k in x)

    return holds


def _compile(schema, root: Mapping, refs: dict) -> Callable[[Any], bool]:
    if schema is True:
        return lambda x: True
    if not isinstance(schema, Mapping):
        raise Unsupported(repr(schema))
    extra = set(schema) - KEYWORDS
    if extra or ("then" in schema) != ("if" in schema):
        raise Unsupported(f"keywords {sorted(extra) or ['if/then']}")
    checks: list[Callable[[Any], bool]] = []
    if "$ref" in schema:
        ref = schema["$ref"]
        if not (isinstance(ref, str) and ref.startswith("#/$defs/") and ref[8:] in root.get("$defs", {})):
            raise Unsupported(f"$ref {ref!r}")
        if ref not in refs:
            refs[ref] = None  # a cycle would recurse: refused below
            refs[ref] = _compile(root["$defs"][ref[8:]], root, refs)
        elif refs[ref] is None:
            raise Unsupported(f"recursive $ref {ref!r}")
        checks.append(refs[ref])
    if "type" in schema:
        names = schema["type"] if isinstance(schema["type"], list) else [schema["type"]]
        if any(n not in _TYPES for n in names):
            raise Unsupported(f"type {names}")
        fns = [_TYPES[n] for n in names]
        checks.append(fns[0] if len(fns) == 1 else lambda x: any(f(x) for f in fns))
    if "const" in schema:
        c = schema["const"]
        checks.append(lambda x: _same(x, c))
    if "enum" in schema:
        values = list(schema["enum"])
        checks.append(lambda x: any(_same(x, v) for v in values))
    if "minimum" in schema:
        m = schema["minimum"]
        checks.append(lambda x: type(x) not in (int, float) or x >= m)  # NaN >= m is False
    if "minLength" in schema:
        n = schema["minLength"]
        checks.append(lambda x: type(x) is not str or len(x) >= n)
    if "pattern" in schema:
        rx = re.compile(schema["pattern"])
        checks.append(lambda x: type(x) is not str or rx.search(x) is not None)
    if "required" in schema:
        req = list(schema["required"])
        checks.append(lambda x: type(x) is not dict or all(k in x for k in req))
    if "properties" in schema or "additionalProperties" in schema:
        props = {k: _compile(v, root, refs) for k, v in (schema.get("properties") or {}).items()}
        extra_ok = schema.get("additionalProperties", True)
        if extra_ok not in (True, False):
            raise Unsupported("additionalProperties with a schema")

        def properties(x) -> bool:
            if type(x) is not dict:
                return True
            if not extra_ok and any(k not in props for k in x):
                return False
            return all(f(x[k]) for k, f in props.items() if k in x)

        checks.append(properties)
    if "items" in schema:
        item = _compile(schema["items"], root, refs)
        checks.append(lambda x: type(x) is not list or all(item(v) for v in x))
    for sub in schema.get("allOf", []):
        checks.append(_compile(sub, root, refs))
    if "if" in schema:
        cond, then = _if_holds(schema["if"]), _compile(schema["then"], root, refs)
        checks.append(lambda x: not cond(x) or then(x))
    if not checks:
        return lambda x: True
    if len(checks) == 1:
        return checks[0]
    return lambda x: all(f(x) for f in checks)


def compile_schema(schema: Mapping) -> Callable[[Any], bool] | None:
    """A function that says True only for instances jsonschema finds valid (False: not sure), or
    None if the schema uses anything it does not decide."""
    try:
        return _compile(schema, schema, {})
    except Unsupported:
        return None
