"""The quick record-schema check (analysis.campaign.quickschema): every yes is jsonschema's.

Valid records pass it (so reading them never needs jsonschema), thousands of damaged variants of
them (keys deleted, added, values of every JSON type put anywhere, status flipped) are checked
against jsonschema itself, and schemas with keywords it does not decide compile to None.
"""
from __future__ import annotations

import copy
import json
import math
import random

import jsonschema
import pytest

from analysis.campaign import records as R
from analysis.io import dumps_json
from analysis.campaign.quickschema import compile_schema
from analysis.scene import Scene

SCHEMA = R._record_schema()
VALIDATOR = jsonschema.validators.validator_for(SCHEMA)(SCHEMA)


def _records():
    scene = Scene.from_dict({"N": 8, "transient": 1, "measure": 2, "samples_per_period": 10})
    prov = {"attempt": 1, "git_revision": "abc", "git_dirty": False, "host": "h", "pid": 1,
            "started_at": "then", "finished_at": "now", "wall_seconds": 0.6, "cpu_seconds": 0.5}
    result = {"beta": 0.5, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.0224,
              "lambda": 12.566, "lambda_err": 0.5, "lambda_status": "beta > 2 sigma", "regime": "irregular",
              "events": 100, "wall_seconds": 0.4, "method": "exact", "versions": {"numpy": "x"},
              "solver": "reference", "n_samples": 20, "fit_error": None,
              "zbar": [0.5] * 8, "sigma": [0.1] * 8, "zbar_err": [0.01] * 8, "sigma_err": [0.01] * 8}
    ok = R.make_record(status="ok", campaign="t", scene_id="reference/x", scene=scene, result=result,
                       error=None, provenance=prov)
    failed = R.make_record(status="failed", campaign="t", scene_id="reference/y", scene=scene, result=None,
                           error={"type": "SimulationError", "message": "budget", "traceback": "tb"},
                           provenance={**prov, "failure_id": "0001"})
    return [json.loads(dumps_json(ok)), json.loads(dumps_json(failed))]


POOL = [None, True, False, 0, -1, 1, 2, 1.0, 1.5, -0.5, math.nan, math.inf, "", "ok", "failed", "x",
        "a" * 64, "0" * 64, [], [1], [None], [1.5, "x"], {}, {"a": 1}, {"type": "T", "message": "m"}]


def _paths(node, here=()):
    yield here
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, here + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, here + (i,))


def _mutate(rec, rng):
    rec = copy.deepcopy(rec)
    for _ in range(rng.choice([1, 1, 2, 3])):
        paths = list(_paths(rec))
        path = rng.choice(paths[1:])
        parent = rec
        for k in path[:-1]:
            parent = parent[k]
        what = rng.random()
        if what < 0.2 and isinstance(parent, dict):
            del parent[path[-1]]
        elif what < 0.3 and isinstance(parent, dict):
            parent[rng.choice(["extra", "status", "result", "error", "zbar"])] = rng.choice(POOL)
        elif what < 0.4 and path[-1] == "status":
            parent["status"] = "failed" if parent["status"] == "ok" else "ok"
        else:
            parent[path[-1]] = copy.deepcopy(rng.choice(POOL))
    return rec


def test_the_record_schema_compiles_and_valid_records_pass_without_jsonschema(monkeypatch):
    quick = compile_schema(SCHEMA)
    assert quick is not None
    for rec in _records():
        assert not list(VALIDATOR.iter_errors(rec)) and quick(rec)
    # reading a valid record never asks jsonschema; a damaged one does, with its message
    def refuse():
        raise AssertionError("jsonschema asked for a valid record")

    monkeypatch.setattr(R, "_validator", refuse)
    assert R.schema_errors(_records()[0]) == []
    bad = _records()[0]
    bad["provenance"]["attempt"] = 0
    with pytest.raises(AssertionError):
        R.schema_errors(bad)


def test_every_yes_of_the_quick_check_is_a_yes_of_jsonschema():
    quick = compile_schema(SCHEMA)
    rng = random.Random(20261218)
    said_no = said_yes = 0
    for _ in range(4000):
        rec = _mutate(rng.choice(_records()), rng)
        valid = not list(VALIDATOR.iter_errors(rec))
        if quick(rec):
            assert valid, json.dumps(rec)[:2000]
            said_yes += 1
        else:
            said_no += 1
    assert said_yes > 200 and said_no > 1000  # both answers were exercised


def test_strict_where_json_schema_is_lenient_and_none_for_unknown_keywords():
    schema = {"type": "object", "properties": {"n": {"type": "integer", "minimum": 0},
                                               "x": {"type": "number", "minimum": 0}}}
    quick = compile_schema(schema)
    v = jsonschema.validators.validator_for(schema)(schema)
    for x, q in [({"n": 1}, True), ({"n": 1.0}, False), ({"x": math.nan}, False), ({"n": True}, False),
                 ({"n": -1}, False), ({"x": 0.5, "n": 0}, True), ({}, True), ([], False)]:
        assert quick(x) is q, x
        if q:
            assert v.is_valid(x)
    assert v.is_valid({"n": 1.0}) and v.is_valid({"x": math.nan})  # lenient: quick says "not sure"
    for bad in ({"maxItems": 3}, {"if": {"type": "object"}, "then": {}}, {"if": {"properties": {"a": {"const": 1}}},
                "then": {}}, {"if": {"properties": {}}}, {"additionalProperties": {"type": "string"}},
                {"$ref": "https://example.org/s"}, {"$ref": "#/$defs/nope"}, {"type": "decimal"},
                {"properties": {"a": {"oneOf": [{}]}}}, {"items": [{"type": "string"}], "uniqueItems": True},
                {"$defs": {"a": {"$ref": "#/$defs/a"}}, "$ref": "#/$defs/a"}):
        assert compile_schema(bad) is None, bad


def _agrees(schema, instances):
    """The quick check's verdict on each instance, asserted sound against jsonschema."""
    quick = compile_schema(schema)
    assert quick is not None, schema
    v = jsonschema.validators.validator_for(schema)(schema)
    out = []
    for x in instances:
        q = quick(x)
        assert q in (True, False), (schema, x, q)
        assert not q or v.is_valid(x), (schema, x)
        out.append(q)
    return out


def test_schemas_that_constrain_nothing_accept_everything():
    anything = [None, 0, 1.5, "s", [], {}, {"a": [1]}]
    for schema in ({}, {"description": "only annotations", "default": 3}, {"properties": {"a": True}},
                   {"items": True}, {"allOf": [True, {}]}):
        assert _agrees(schema, anything) == [True] * len(anything), schema


def test_keywords_about_one_type_say_nothing_about_the_others():
    # jsonschema: "properties", "minLength", "items" apply only to objects, strings, arrays
    assert _agrees({"properties": {"a": {"type": "integer"}}}, [5, "s", [1], {"a": 1}, {"a": "x"}]) == [
        True, True, True, True, False]
    assert _agrees({"additionalProperties": False, "properties": {"a": {}}}, [5, {"a": 1}, {"b": 1}]) == [
        True, True, False]


def test_min_length_counts_a_string_of_exactly_that_length():
    assert _agrees({"type": "string", "minLength": 3}, ["ab", "abc", "abcd", 7]) == [False, True, True, False]


def test_items_and_properties_may_refer_to_definitions():
    schema = {"$defs": {"pos": {"type": "integer", "minimum": 1}},
              "type": "object", "properties": {"n": {"$ref": "#/$defs/pos"},
                                               "list": {"type": "array", "items": {"$ref": "#/$defs/pos"}}}}
    assert _agrees(schema, [{"n": 2, "list": [1, 2]}, {"list": [1, 0]}, {"n": 0}, {"list": []}]) == [
        True, False, False, True]


def test_a_type_list_accepts_any_of_its_types():
    assert _agrees({"type": ["string", "null"]}, ["s", None, 0, []]) == [True, True, False, False]
    assert _agrees({"type": ["integer"]}, [1, 1.5]) == [True, False]
