"""analysis.campaign.config in process: every validation error names its key (small hand-made
schemas, so the expected message follows from the rule), defaults from the schema, the scalar
coercion of command-line values, merging, and the campaign name rules."""
from __future__ import annotations

import copy

import pytest
import yaml

from analysis.campaign import config as K
from analysis.errors import SceneError

SMALL = {
    "type": "object", "additionalProperties": False, "required": ["campaign", "n"],
    "$defs": {"opt": {"type": "object", "properties": {"k": {"type": "integer", "default": 3},
                                                       "f": {"type": "boolean", "default": False}}}},
    "properties": {
        "campaign": {"type": "string"},
        "n": {"type": "integer", "minimum": 1, "description": "a count, an integer >= 1"},
        "x": {"type": "number"},
        "mode": {"enum": ["a", "b"]},
        "flag": {"type": "boolean", "default": True},
        "opt": {"$ref": "#/$defs/opt", "default": {"k": 5}},
        "deep": {"type": "object", "additionalProperties": False,
                 "properties": {"m": {"type": "number", "minimum": 0}, "z": {"default": "zz"}}},
        "either": {"description": "a number or a list", "oneOf": [{"type": "number"}, {"type": "array"}]},
        "items": {"type": "array", "items": {"type": "object", "required": ["name"],
                                             "properties": {"name": {"type": "string", "description": "its name"}}}},
    },
}


def err(config, schema=SMALL) -> K.ConfigError:
    with pytest.raises(K.ConfigError) as info:
        K.check_schema(config, schema)
    return info.value


# --------------------------------------------------------------------------- the error


def test_config_error_message_names_field_value_and_allowed():
    e = K.ConfigError("grids[0].omega", -1, "a number > 0")
    assert str(e) == "campaign config: grids[0].omega: got -1; allowed: a number > 0"
    assert isinstance(e, SceneError) and e.field == "grids[0].omega" and e.value == -1 and e.allowed == "a number > 0"
    assert e.args == (str(e),)
    assert K._short("x" * 10) == repr("x" * 10)
    assert K._short("x" * 78) == repr("x" * 78)  # 80 characters with the quotes: kept whole
    assert K._short("x" * 79) == repr("x" * 79)[:77] + "..." and len(K._short("x" * 79)) == 80
    assert K._short([1, 2], n=3) == "..."


def test_path_text():
    assert K._path_text([]) == "(top level)"
    assert K._path_text(["a"]) == "a"
    assert K._path_text(["grids", 0, "name"]) == "grids[0].name"
    assert K._path_text([0, "a", 1, 2]) == "[0].a[1][2]"


def test_describe():
    assert K._describe({"description": "d", "enum": [1]}) == "d"
    assert K._describe({"enum": ["a", 2]}) == "one of a, 2"
    assert K._describe({"type": "integer"}) == "a value of type integer"
    assert K._describe({}) == "a value matching the schema"


# --------------------------------------------------------------------------- check_schema


def test_a_valid_config_passes():
    assert K.check_schema({"campaign": "c", "n": 2, "mode": "a", "items": [{"name": "q"}]}, SMALL) is None


def test_unknown_key_is_named_with_the_known_ones():
    e = err({"campaign": "c", "n": 1, "zeta": 4, "alpha": 5})
    assert e.field == "alpha" and e.value == 5  # the first unknown key in sorted order
    assert e.allowed == "a known key (" + ", ".join(sorted(SMALL["properties"])) + ")"
    e = err({"campaign": "c", "n": 1, "deep": {"q": 1}})
    assert e.field == "deep.q" and e.value == 1 and e.allowed == "a known key (m, z)"


def test_missing_required_key_is_named_with_its_description():
    e = err({"campaign": "c"})
    assert e.field == "n" and e.value is None
    assert e.allowed == "this key is required (a count, an integer >= 1)"
    e = err({"campaign": "c", "n": 1, "items": [{"name": "a"}, {}]})
    assert e.field == "items[1].name" and e.allowed == "this key is required (its name)"
    e = err({"n": 1})
    assert e.field == "campaign" and e.allowed == "this key is required (a value of type string)"


def test_type_errors_name_the_deepest_key():
    e = err({"campaign": "c", "n": 0})
    assert e.field == "n" and e.value == 0
    assert e.allowed.startswith("a count, an integer >= 1 (") and "minimum" in e.allowed
    e = err({"campaign": "c", "n": 1, "mode": "z"})
    assert e.field == "mode" and e.allowed.startswith("one of a, b (")
    e = err({"campaign": "c", "n": 1, "deep": {"m": -1}})
    assert e.field == "deep.m" and e.allowed.startswith("a value of type number (")
    e = err({"campaign": 5, "n": "x", "deep": {"m": -1}})  # three errors: the deepest wins
    assert e.field == "deep.m"
    e = err({"campaign": 5, "n": "x"})  # same depth: the first in key order
    assert e.field == "campaign"
    e = err({"campaign": "c", "n": 1, "either": "s"})
    assert e.field == "either" and e.value == "s" and e.allowed == "a number or a list"


def test_a_type_error_inside_an_item_describes_the_item_schema():
    # not the list's description: an error from iter_errors has no parent (err.parent is None)
    schema = {"type": "object", "properties": {"v": {"description": "a list of numbers", "type": "array",
                                                     "items": {"type": "number"}}}}
    e = err({"v": [1, "x"]}, schema)
    assert e.field == "v[1]" and e.value == "x" and e.allowed.startswith("a value of type number (")


def test_the_project_schema_names_keys():
    schema = K.load_schema()
    e = err({"campaign": "c", "base": {}, "grids": [{"name": "g"}], "batching": {"target_seconds": 0}}, schema)
    assert e.field == "batching.target_seconds" and e.value == 0
    e = err({"campaign": "c", "base": {}, "grids": [{"name": "g"}], "colour": 1}, schema)
    assert e.field == "colour"


# --------------------------------------------------------------------------- defaults, coercion


def test_fill_defaults_fills_only_absent_keys_through_refs_and_into_objects():
    out = K.fill_defaults({"campaign": "c", "flag": False, "opt": {"f": True}}, SMALL)
    assert out == {"campaign": "c", "flag": False, "opt": {"k": 5, "f": True}}
    out = K.fill_defaults({}, SMALL)
    assert out == {"flag": True, "opt": {"k": 5, "f": False}}
    assert K.fill_defaults({"deep": {}}, SMALL)["deep"] == {"z": "zz"}
    assert K.fill_defaults(3, SMALL) == 3 and K.fill_defaults({"a": 1}, {"$ref": "#/nowhere"}, {"nowhere": 5}) == {"a": 1}
    # the defaults are copies: changing the result does not change the schema
    schema = copy.deepcopy(SMALL)
    a = K.fill_defaults({}, schema)
    a["opt"]["k"] = 99
    assert K.fill_defaults({}, schema)["opt"]["k"] == 5 and schema == SMALL


def test_fill_defaults_of_a_ref_without_its_own_default():
    schema = {"$defs": {"o": {"type": "object", "default": {"q": 1}, "properties": {"q": {"default": 1}}}},
              "properties": {"o": {"$ref": "#/$defs/o"}, "p": {"$ref": "#/$defs/o", "default": {"q": 2}}}}
    assert K.fill_defaults({}, schema) == {"o": {"q": 1}, "p": {"q": 2}}


def test_resolve_ref_follows_chains_and_stops_at_external_refs():
    root = {"$defs": {"a": {"$ref": "#/$defs/b"}, "b": {"type": "integer"}}}
    assert K._resolve_ref({"$ref": "#/$defs/a"}, root) == {"type": "integer"}
    assert K._resolve_ref({"$ref": "other.yaml#/x"}, root) == {"$ref": "other.yaml#/x"}
    assert K._resolve_ref({"type": "number"}, root) == {"type": "number"}


@pytest.mark.parametrize("value, want, got", [
    ("true", "flag", True), ("7", "n", 7), ("2.5", "x", 2.5), ("3", "x", 3),
    ("2.5", "n", "2.5"), ("true", "n", "true"), ("true", "x", "true"), ("1", "flag", "1"),
    ("[", "n", "["), ("a: b", "x", "a: b"),
])
def test_coerce_scalars_reads_strings_as_yaml_where_a_scalar_is_wanted(value, want, got):
    out = K.coerce_scalars({want: value}, SMALL)
    assert out[want] == got and type(out[want]) is type(got)


def test_coerce_scalars_recurses_through_refs_and_leaves_other_strings():
    out = K.coerce_scalars({"opt": {"k": "4", "f": "false"}, "deep": {"m": "0.5"}, "campaign": "5",
                            "mode": "a"}, SMALL)
    assert out == {"opt": {"k": 4, "f": False}, "deep": {"m": 0.5}, "campaign": "5", "mode": "a"}
    assert K.coerce_scalars("s", SMALL) == "s"


# --------------------------------------------------------------------------- merge and resolve


def test_merge_is_deep_for_mappings_and_replaces_the_rest():
    base = {"a": {"x": 1, "y": {"p": 1}}, "l": [1, 2], "s": 1}
    extra = {"a": {"y": {"q": 2}, "z": 3}, "l": [3], "s": {"now": "a mapping"}}
    out = K.merge(base, extra)
    assert out is base
    assert out == {"a": {"x": 1, "y": {"p": 1, "q": 2}, "z": 3}, "l": [3], "s": {"now": "a mapping"}}
    extra["l"].append(4)
    assert out["l"] == [3]  # copied, not shared


def test_read_config_file_wants_a_mapping(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text("- 1\n- 2\n")
    with pytest.raises(K.ConfigError) as info:
        K.read_config_file(p)
    assert info.value.field == "(top level)" and info.value.value == [1, 2]
    assert info.value.allowed == f"a mapping of campaign keys in {p}"
    p.write_text("campaign: x\n")
    assert K.read_config_file(str(p)) == {"campaign": "x"}


def test_resolve_config_merges_files_in_order_then_overrides(tmp_path):
    one, two = tmp_path / "1.yaml", tmp_path / "2.yaml"
    one.write_text(yaml.safe_dump({"campaign": "first", "base": {"N": 8, "e": 0.9}, "grids": [{"name": "g"}]}))
    two.write_text(yaml.safe_dump({"campaign": "second", "base": {"e": 0.8}}))
    out = K.resolve_config([one, two], schema=None)
    assert out == {"campaign": "second", "base": {"N": 8, "e": 0.8}, "grids": [{"name": "g"}]}
    out = K.resolve_config([one, two], {"base": {"N": 9}}, schema=None)
    assert out["base"] == {"N": 9, "e": 0.8}
    full = K.resolve_config([one])
    assert full["retry_failed"] is True and full["batching"]["target_seconds"] == 30
    assert full["batching"]["lammps"] == {"max_scenes": 1} and full["limits"]["memory_gb"] == 16
    assert K.resolve_config([]) == K.resolve_config([K.DEFAULT_CONFIG])


def test_resolve_data_copies_checks_finiteness_and_names_the_key():
    data = {"campaign": "c", "base": {"N": 8}, "grids": [{"name": "g", "omega": [1.0, float("inf")]}]}
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data(data)
    assert info.value.field == "grids[0].omega[1]" and info.value.allowed == "a finite number"
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data({"campaign": "c", "base": {"a": float("nan")}, "grids": []}, schema=None)
    assert info.value.field == "base.a"
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data([1], schema=None)
    assert info.value.field == "(top level)" and info.value.allowed == "a mapping of campaign keys"
    good = {"campaign": "c", "base": {"N": 8}, "grids": [{"name": "g"}]}
    snapshot = copy.deepcopy(good)
    out = K.resolve_data(good, schema=K.SCHEMA)
    assert good == snapshot and out["batching"]["reference"] == {"max_scenes": 2000}
    assert K.resolve_data(good, schema=K.load_schema()) == out
    assert K.resolve_data(good, schema=None) == snapshot  # no schema: no defaults
    coerced = K.resolve_data({**good, "retry_failed": "false"})
    assert coerced["retry_failed"] is False


@pytest.mark.parametrize("name", ["", "-x", "a b", "a/b", "é", None, 5, "_x"])
def test_campaign_names_are_identifiers(name):
    with pytest.raises(K.ConfigError) as info:
        K.check_name({"campaign": name})
    assert info.value.field == "campaign" and info.value.allowed == "a name of letters, digits, '_' and '-'"


def test_reserved_names_case_insensitive_and_the_quasi2d_name():
    assert K.check_name({"campaign": "a-1_B"}) == "a-1_B"
    for name in ("accuracy", "QUASI2D", "quasi2d_wide", "Benchmarks", "logs"):
        with pytest.raises(K.ConfigError) as info:
            K.check_name({"campaign": name})
        assert info.value.allowed == ("a name other than the reserved results folders "
                                      "accuracy, benchmarks, logs, quasi2d, quasi2d_wide")
    with pytest.raises(K.ConfigError) as info:
        K.check_name({"campaign": "Cells", "quasi2d": {"name": "cells"}})
    assert info.value.allowed == ("a name other than the reserved results folders "
                                  "accuracy, benchmarks, cells, logs, quasi2d, quasi2d_wide")
    assert K.check_name({"campaign": "x", "quasi2d": None}) == "x"


# --------------------------------------------------------------------------- the holes mutation testing found


def test_unknown_key_where_the_object_names_no_keys():
    schema = {"type": "object", "properties": {"o": {"type": "object", "additionalProperties": False}}}
    e = err({"o": {"b": 2, "a": 1}}, schema)
    assert e.field == "o.a" and e.value == 1 and e.allowed == "a known key (no keys)"
    assert str(e) == "campaign config: o.a: got 1; allowed: a known key (no keys)"


def test_missing_keys_name_the_first_one_even_without_its_property():
    e = err({})  # both required keys of SMALL missing: the first in the schema's order is named
    assert e.field == SMALL["required"][0] and e.value is None
    assert e.allowed == "this key is required (a value of type string)"
    assert str(e) == "campaign config: campaign: got None; allowed: this key is required (a value of type string)"
    e = err({"a": 1}, {"type": "object", "properties": {"a": {"type": "integer"}}, "required": ["b"]})
    assert e.field == "b" and e.value is None and e.allowed == "this key is required (a value matching the schema)"
    e = err({}, {"type": "object", "required": ["b", "c"]})  # no properties at all
    assert e.field == "b" and e.value is None and e.allowed == "this key is required (a value matching the schema)"


def test_any_of_gives_its_description_alone():
    schema = {"type": "object", "properties": {"v": {"description": "a number or a string",
                                                     "anyOf": [{"type": "number"}, {"type": "string"}]}}}
    e = err({"v": [1]}, schema)
    assert e.field == "v" and e.value == [1] and e.allowed == "a number or a string"
    assert str(e) == "campaign config: v: got [1]; allowed: a number or a string"
    e = err({"campaign": "c", "n": 1, "either": {"a": 1}})  # oneOf alike
    assert e.field == "either" and e.value == {"a": 1} and e.allowed == SMALL["properties"]["either"]["description"]


def test_boolean_property_schemas_are_passed_over_by_defaults_and_coercion():
    schema = {"$defs": {"any": True}, "properties": {"x": True, "r": {"$ref": "#/$defs/any"},
                                                     "y": {"default": 2}, "n": {"type": "integer"}}}
    assert K.fill_defaults({"x": 1, "r": {"a": 1}}, schema) == {"x": 1, "r": {"a": 1}, "y": 2}
    assert K.coerce_scalars({"x": "1", "r": "2", "n": "3"}, schema) == {"x": "1", "r": "2", "n": 3}


def test_object_defaults_are_deep_copies():
    schema = {"properties": {"o": {"type": "object", "default": {"inner": {"q": 1}, "l": [1]}}}}
    snapshot = copy.deepcopy(schema)
    a = K.fill_defaults({}, schema)
    assert a == {"o": {"inner": {"q": 1}, "l": [1]}}
    a["o"]["inner"]["q"] = 99
    a["o"]["l"].append(2)
    b = K.fill_defaults({"o": {"l": [7]}}, schema)  # an object's default under keys that are given
    assert b == {"o": {"inner": {"q": 1}, "l": [7]}}
    b["o"]["inner"]["q"] = 98
    assert schema == snapshot


def test_coerce_scalars_leaves_a_scalar_where_an_object_is_wanted_and_goes_on_after_bad_yaml():
    assert K.coerce_scalars({"opt": 5, "deep": "m"}, SMALL) == {"opt": 5, "deep": "m"}
    with pytest.raises(K.ConfigError) as info:  # the schema names it, no TypeError on the way
        K.resolve_data({"campaign": "c", "n": 1, "opt": 5}, schema=SMALL)
    assert info.value.field == "opt" and info.value.value == 5
    assert info.value.allowed.startswith("a value of type object (")
    out = K.coerce_scalars({"n": "[", "x": "2.5", "flag": "false"}, SMALL)  # "[" is no YAML: kept, and the rest read
    assert out == {"n": "[", "x": 2.5, "flag": False} and type(out["x"]) is float


def test_merge_copies_nested_values():
    extra = {"new": {"a": {"b": 1}}, "s": [[1]]}
    base = K.merge({"s": 1}, extra)
    extra["new"]["a"]["b"] = 2
    extra["s"][0].append(2)
    assert base == {"new": {"a": {"b": 1}}, "s": [[1]]}


def test_resolve_data_names_the_refused_value_and_leaves_its_input_alone():
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data([1], schema=None)
    assert info.value.value == [1]
    assert str(info.value) == "campaign config: (top level): got [1]; allowed: a mapping of campaign keys"
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data({"campaign": "c", "g": [0.5, {"w": float("-inf")}]}, schema=None)
    assert info.value.field == "g[1].w" and info.value.value == float("-inf")
    assert str(info.value) == "campaign config: g[1].w: got -inf; allowed: a finite number"
    with pytest.raises(K.ConfigError) as info:
        K.resolve_data({"campaign": "c", "x": float("nan")}, schema=None)
    assert info.value.field == "x" and info.value.value != info.value.value  # the NaN itself
    given = {"campaign": "c", "n": 1, "opt": {"k": "4"}}
    snapshot = copy.deepcopy(given)
    out = K.resolve_data(given, schema=SMALL)
    assert out["opt"] == {"k": 4, "f": False} and given == snapshot


@pytest.mark.parametrize("name", ["", "-x", "a b", "é", 5])
def test_a_bad_campaign_name_is_shown(name):
    with pytest.raises(K.ConfigError) as info:
        K.check_name({"campaign": name})
    assert info.value.value == name
    assert str(info.value) == f"campaign config: campaign: got {name!r}; allowed: a name of letters, digits, '_' and '-'"


def test_a_reserved_campaign_name_is_named_and_shown():
    reserved = ", ".join(sorted(K.RESERVED_NAMES))
    for name in ("logs", "Accuracy"):
        with pytest.raises(K.ConfigError) as info:
            K.check_name({"campaign": name})
        assert info.value.field == "campaign" and info.value.value == name
        assert str(info.value) == (f"campaign config: campaign: got {name!r}; "
                                   f"allowed: a name other than the reserved results folders {reserved}")


def test_keys_allowed_by_a_pattern_are_not_the_unknown_one():
    schema = {"type": "object", "properties": {"name": {"type": "string"}},
              "patternProperties": {"^x_": {"type": "number"}}, "additionalProperties": False}
    with pytest.raises(K.ConfigError) as info:
        K.check_schema({"name": "n", "x_1": 1, "y": 2}, schema)
    assert (info.value.field, info.value.value, info.value.allowed) == ("y", 2, "a known key (name, /^x_/)")


def test_a_false_subschema_is_named_not_a_crash():
    with pytest.raises(K.ConfigError) as info:
        K.check_schema({"x": 1}, {"type": "object", "properties": {"x": False}})
    # (jsonschema 4 reports a false subschema's error without the instance path, so no key to name)
    assert info.value.value == 1
    assert info.value.allowed.startswith("no value (the schema allows nothing here) (")
