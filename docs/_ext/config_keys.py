"""Sphinx directive ``config-keys``: a table of every key of workflow/schemas/config.schema.yaml
(dotted path, what is allowed, the schema's default, its description), generated from the schema
itself so the page cannot drift from it."""

from __future__ import annotations

import json
from pathlib import Path

import yaml
from docutils import nodes
from sphinx.util.docutils import SphinxDirective

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


def _resolve(schema: dict, node: dict) -> dict:
    """``node`` with a local ``$ref`` followed (its own keys win over the referenced ones)."""
    seen = 0
    while isinstance(node, dict) and "$ref" in node and seen < 20:
        target = schema
        for part in node["$ref"].lstrip("#").strip("/").split("/"):  # a JSON pointer from the root
            target = target[part.replace("~1", "/").replace("~0", "~")]
        node = {**target, **{k: v for k, v in node.items() if k != "$ref"}}
        seen += 1
    return node


def _short(value) -> str:
    return json.dumps(value, ensure_ascii=False) if not isinstance(value, str) else value


def _allowed(schema: dict, node: dict) -> str:
    """What a value may be, in a few words (type, choices, bounds)."""
    node = _resolve(schema, node)
    if "enum" in node:
        return "one of " + ", ".join(_short(v) for v in node["enum"])
    if "const" in node:
        return _short(node["const"])
    if "oneOf" in node:
        return " or ".join(_allowed(schema, alt) for alt in node["oneOf"])
    kind = node.get("type", "")
    if kind == "array":
        inner = _allowed(schema, node.get("items", {})) if node.get("items") else "values"
        return f"list of {inner}"
    bounds = []
    for key, sign in (("minimum", "≥"), ("exclusiveMinimum", ">"), ("maximum", "≤"), ("exclusiveMaximum", "<")):
        if key in node:
            bounds.append(f"{sign} {node[key]:g}" if isinstance(node[key], (int, float)) else f"{sign} {node[key]}")
    text = {"number": "number", "integer": "integer", "string": "text", "boolean": "true or false",
            "object": "mapping"}.get(kind, kind or "any")
    return text + (" " + ", ".join(bounds) if bounds else "")


def walk(schema: dict, node: dict, prefix: str = "", depth: int = 0):
    """(dotted key, allowed, default, description) for every key under ``node``."""
    node = _resolve(schema, node)
    props = node.get("properties") or {}
    for name, sub in props.items():
        sub = _resolve(schema, sub)
        key = f"{prefix}{name}"
        default = _short(sub["default"]) if "default" in sub else ""
        yield key, _allowed(schema, sub), default, " ".join(str(sub.get("description", "")).split())
        if depth < 6:
            if sub.get("type") == "object" or "properties" in sub:
                yield from walk(schema, sub, key + ".", depth + 1)
            extra = sub.get("additionalProperties")
            if isinstance(extra, dict) and (extra.get("properties") or extra.get("additionalProperties")):
                yield from walk(schema, extra, key + ".<name>.", depth + 1)
            items = _resolve(schema, sub.get("items") or {})
            if sub.get("type") == "array" and items.get("properties"):
                yield from walk(schema, items, key + "[].", depth + 1)


def _row(cells, header=False):
    row = nodes.row()
    for i, text in enumerate(cells):
        entry = nodes.entry()
        para = nodes.paragraph()
        para += nodes.literal(text=text) if (i == 0 and not header and text) else nodes.Text(text)
        entry += para
        row += entry
    return row


class ConfigKeys(SphinxDirective):
    """``{config-keys}``: the table of every key of the campaign config schema."""

    has_content = False

    def run(self):
        self.env.note_dependency(str(SCHEMA))
        schema = yaml.safe_load(SCHEMA.read_text(encoding="utf-8"))
        rows = list(walk(schema, schema))
        table = nodes.table(classes=["config-keys"])
        group = nodes.tgroup(cols=4)
        for width in (28, 24, 14, 44):
            group += nodes.colspec(colwidth=width)
        head = nodes.thead()
        head += _row(["key", "allowed", "default", "what it is"], header=True)
        body = nodes.tbody()
        for r in rows:
            body += _row(list(r))
        group += head
        group += body
        table += group
        return [table]


def setup(app):
    app.add_directive("config-keys", ConfigKeys)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
