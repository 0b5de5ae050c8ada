"""The canonical text of numbers (analysis.scene.canon): it names scenes, folders and CSV cells,
so two different scenes must never share it, and one scene must always get the same one."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from analysis.campaign import load_campaign
from analysis.scene import LammpsSettings, ReferenceSettings, Scene, canon


@pytest.mark.parametrize("x,text", [
    (1.0000004, "1.0000004"),      # 8 significant digits: distinct from 1
    (1.000000001, "1.000000001"),  # 10 significant digits are kept
    (1.0000000001, "1"),           # the 11th is not (documented: up to 10 significant digits)
    (0.9, "0.9"), (0.1 + 0.2, "0.3"), (2.5e-7, "2.5e-07"), (1e-5, "1e-05"),
    (123456.7891, "123456.7891"), (-0.95, "-0.95"),
    (2.0, "2"), (-3.0, "-3"), (0.0, "0"), (1e5, "100000"),
    (999999999999999.0, "999999999999999"),  # integral floats below 1e15 print as integers
    (1e15, "1e+15"), (-1e15, "-1e+15"), (1.5e20, "1.5e+20"),
    (3, "3"), (-7, "-7"), (10**20, "100000000000000000000"),
    (True, "True"), (False, "False"),
    ("hooke", "hooke"), (None, "None"),
])
def test_canonical_text(x, text):
    assert canon(x) == text


def test_canonical_text_of_numpy_floats_and_non_finite():
    assert canon(np.float64(0.925)) == "0.925"
    assert canon(math.inf) == "inf" and canon(-math.inf) == "-inf" and canon(math.nan) == "nan"


def test_canonical_text_is_injective_at_the_campaign_resolution():
    """Floats that differ in the first 10 significant digits get different texts, and the text
    reads back as the float it names (to 10 digits)."""
    rng = np.random.default_rng(0)
    xs = rng.uniform(0.5, 5.0, 2000).round(7)
    texts = {canon(float(x)) for x in xs}
    assert len(texts) == len(set(xs))
    for x in xs[:200]:
        assert float(canon(float(x))) == pytest.approx(float(x), rel=1e-10)


def test_near_equal_omegas_are_two_scenes_with_two_ids():
    """The bug a 6-digit canon would bring: omega = 1 and 1.0000004 merged into one scene and one
    results folder.  They are two rows, two ids, and each scene keeps its own omega."""
    cfg = {"campaign": "t", "base": {"transient": 1, "measure": 2, "samples_per_period": 10},
           "grids": [{"name": "g", "N": 8, "omega": [1.0, 1.0000004], "a": 2.0}]}
    camp = load_campaign(cfg)
    assert len(camp.rows) == 2
    ids = [r.scene_id for r in camp.rows]
    assert len(set(ids)) == 2
    assert any("omega~1_" in i for i in ids) and any("omega~1.0000004_" in i for i in ids)
    assert sorted(r.scene.omega for r in camp.rows) == [1.0, 1.0000004]


def test_scene_label_spells_canonical_numbers():
    s = Scene.from_dict({"omega": 1.0000004, "a": 2.0, "e": 0.9, "e_wall": 0.85, "N": 12, "seed": 3})
    assert s.label == "column1d_N12_w1.0000004_a2_e0.9_ew0.85_reference_s3"


# --------------------------------------------------------------------------- validation limits
#
# The error names the field, the value and the exact interval allowed, whose bounds print through
# canon; every bound is checked on both sides (open bounds refuse the bound itself).

from analysis.errors import SceneError  # noqa: E402

# path, kind, lo, hi, lo_open, hi_open  (hi None: unbounded above)
LIMITS = [
    ("N", int, 6, 100_000, False, False),
    ("omega", float, 0.0, 1e4, True, False),
    ("a", float, 0.0, 1e4, False, False),
    ("e", float, 0.0, 1.0, False, False),
    ("e_wall", float, 0.0, 1.0, False, False),
    ("transient", float, 0.0, 1e7, False, False),
    ("measure", float, 0.0, 1e7, True, False),
    ("samples_per_period", int, 1, 100_000, False, False),
    ("seed", int, 0, 2**31 - 1, False, False),
    ("initial_gap", float, 0.0, 100.0, False, False),
    ("width", float, 2.0, 1e6, False, False),
    ("reference.tc", float, 0.0, 1.0, False, False),
    ("reference.v_stick", float, 0.0, 1.0, False, False),
    ("reference.dt", float, 0.0, 0.1, True, False),
    ("reference.max_events_per_period", int, 1, None, False, False),
    ("lammps.kn", float, 1.0, 1e10, False, False),
    ("lammps.dt_fraction", float, 1.0, 1e5, False, False),
    ("lammps.max_overlap", float, 0.0, 1.0, True, False),
    ("lammps.nprocs", int, 1, 4096, False, False),
]


def scene_with(path, value):
    if "." in path:
        group, key = path.split(".")
        return Scene.from_dict({group: {key: value}})
    return Scene.from_dict({path: value})


def read_back(scene, path):
    if "." in path:
        group, key = path.split(".")
        return getattr(getattr(scene, group), key)
    return getattr(scene, path)


def allowed_text(kind, lo, hi, lo_open, hi_open):
    what = "an integer" if kind is int else "a number"
    return (f"{what} in {'(' if lo_open else '['}{canon(lo)}, {'inf' if hi is None else canon(hi)}"
            f"{')' if hi_open else ']'}")


def refused(path, value, shown, allowed):
    with pytest.raises(SceneError) as exc:
        scene_with(path, value)
    assert (exc.value.field, exc.value.allowed) == (path, allowed)
    assert str(exc.value) == f"{path}: got {shown!r}; allowed: {allowed}"


@pytest.mark.parametrize("path,kind,lo,hi,lo_open,hi_open", LIMITS, ids=[r[0] for r in LIMITS])
def test_each_bound_on_both_sides(path, kind, lo, hi, lo_open, hi_open):
    allowed = allowed_text(kind, lo, hi, lo_open, hi_open)
    step = (lambda x, d: x + d) if kind is int else (lambda x, d: float(np.nextafter(x, d * math.inf)))
    below = step(lo, -1)
    # measure * samples_per_period >= 2 needs at least two samples: keep that out of the way
    extra = {"measure": {"samples_per_period": 100_000}, "samples_per_period": {"measure": 10.0}}
    def build(value):
        base = dict(extra.get(path, {}))
        if "." in path:
            group, key = path.split(".")
            return Scene.from_dict({**base, group: {key: value}})
        return Scene.from_dict({**base, path: value})
    if lo_open:
        refused(path, lo, lo, allowed)
    else:
        assert read_back(build(lo), path) == lo
    refused(path, below, below, allowed)
    if hi is not None:
        got = read_back(build(hi), path)
        assert got == hi and type(got) is kind
        refused(path, step(hi, +1), step(hi, +1), allowed)
    inside = build(step(lo, +1) if kind is int else (lo + (hi if hi is not None else 2 * lo + 2)) / 2)
    assert type(read_back(inside, path)) is kind


@pytest.mark.parametrize("path,kind", [(r[0], r[1]) for r in LIMITS], ids=[r[0] for r in LIMITS])
def test_what_is_not_a_number(path, kind):
    lo, hi, lo_open, hi_open = next(r[2:] for r in LIMITS if r[0] == path)
    allowed = allowed_text(kind, lo, hi, lo_open, hi_open)
    for bad in (True, None, [1.0], "fast", math.nan, math.inf):
        shown = bad if not isinstance(bad, float) else bad
        refused(path, bad, shown, allowed)
    if kind is int:
        refused(path, 7.5, 7.5, allowed)
        got = read_back(scene_with(path, 7.0 if path != "lammps.nprocs" else 2.0), path)
        assert type(got) is int
    text = "7" if kind is int else repr((lo + hi) / 2 if hi is not None else lo + 1.0)
    got = read_back(scene_with(path, text), path)
    assert type(got) is kind and got == kind(float(text))  # numeric text, as YAML may hand it over


def test_quasi2d_column_may_be_one_layer():
    assert Scene.from_dict({"geometry": "quasi2d", "N": 1}).N == 1
    with pytest.raises(SceneError) as exc:
        Scene.from_dict({"geometry": "quasi2d", "N": 0})
    assert exc.value.allowed == "an integer in [1, 100000]"


@pytest.mark.parametrize("path,choices", [
    ("geometry", "column1d, quasi2d, layer3d"), ("plate_law", "sin, one_minus_cos"),
    ("initial", "touching, random"), ("solver", "reference, lammps"),
    ("reference.method", "exact, stepped"), ("reference.regularization", "tc, cluster, none"),
    ("lammps.normal", "hooke, hertz"),
])
def test_choices_list_what_is_allowed(path, choices):
    refused(path, "other", "other", "one of " + choices)
    for c in choices.split(", "):
        assert read_back(scene_with(path, c), path) == c


def test_every_default():
    s = Scene.from_dict({})
    assert s.reference == ReferenceSettings() and s.lammps == LammpsSettings()
    assert s.effect_names == ("gravity", "plate", "normal")
    assert (s.geometry, s.N, s.omega, s.a, s.e, s.e_wall, s.plate_law, s.transient, s.measure,
            s.samples_per_period, s.seed, s.initial, s.initial_gap, s.width, s.solver) == \
        ("column1d", 10, 0.9, 2.0, 0.95, 0.95, "sin", 100.0, 400.0, 50, 1, "touching", 0.5, 100.0,
         "reference")
    r, m = s.reference, s.lammps
    assert (r.method, r.regularization, r.tc, r.v_stick, r.dt, r.max_events_per_period) == \
        ("exact", "cluster", 1e-4, 1e-4, 1e-3, 10_000_000)
    assert (m.normal, m.kn, m.dt_fraction, m.max_overlap, m.nprocs) == ("hooke", 1e5, 50.0, 0.2, 1)
    assert ReferenceSettings.from_dict(None) == ReferenceSettings.from_dict({}) == ReferenceSettings()
    assert LammpsSettings.from_dict(None) == LammpsSettings.from_dict({}) == LammpsSettings()


def test_settings_must_be_mappings():
    for path, bad in (("reference", 3), ("lammps", "fast"), ("scene", [1])):
        with pytest.raises(SceneError) as exc:
            if path == "scene":
                Scene.from_dict(bad)
            else:
                Scene.from_dict({path: bad})
        assert exc.value.field == path


def test_two_samples_are_enough_one_is_not():
    assert Scene.from_dict({"measure": 2.0, "samples_per_period": 1}).measure == 2.0
    with pytest.raises(SceneError) as exc:
        Scene.from_dict({"measure": 1.5, "samples_per_period": 1})
    assert str(exc.value) == ("measure: got 1.5; allowed: measure * samples_per_period >= 2 "
                              "(at least two samples)")


def test_settings_objects_pass_through_and_overrides_win():
    ref = ReferenceSettings(method="stepped", dt=1e-4)
    lmp = LammpsSettings(kn=1e6)
    s = Scene.from_dict({"reference": ref, "lammps": lmp, "N": 8}, N=12, omega=1.1)
    assert s.reference is ref and s.lammps is lmp and (s.N, s.omega) == (12, 1.1)


def test_derived_quantities():
    s = Scene.from_dict({"omega": 1.25, "a": 3.0})
    assert s.period == 2 * math.pi / 1.25 and s.Gamma == 3.0 * 1.25**2
    assert s.has("plate") and not s.has("friction") and s.effect("friction") is None
    assert s.effect("gravity")["g"] == 1.0
    weightless = Scene.from_dict({"effects": ["plate", "normal"]})
    assert weightless.g == 0.0 and weightless.Gamma == math.inf


def test_to_dict_yaml_and_replace_round_trip_every_field():
    s = Scene.from_dict({"N": 9, "omega": 1.0000004, "initial": "random", "initial_gap": 0.25,
                         "plate_law": "one_minus_cos", "solver": "lammps", "seed": 77,
                         "reference": {"regularization": "tc", "tc": 3e-5},
                         "lammps": {"normal": "hertz", "nprocs": 2},
                         "effects": ["plate", "normal", {"name": "gravity", "g": 0.5}]})
    d = s.to_dict()
    assert d["reference"] == {"method": "exact", "regularization": "tc", "tc": 3e-5, "v_stick": 1e-4,
                              "dt": 1e-3, "max_events_per_period": 10_000_000}
    assert d["lammps"]["normal"] == "hertz" and d["lammps"]["nprocs"] == 2
    assert [e["name"] for e in d["effects"]] == [e.name for e in s.effects]
    # every field in order; the 3D layer's own fields only in layer3d scenes
    from analysis.scene import LAYER3D_FIELDS

    assert list(d) == [f.name for f in dataclasses.fields(Scene) if f.name not in LAYER3D_FIELDS]
    l3 = Scene.from_dict({"geometry": "layer3d", "solver": "lammps", "length": 50.0, "depth": 3.5,
                          "polydispersity": 0.01, "effects": ["gravity", "plate", "normal"]})
    assert list(l3.to_dict()) == [f.name for f in dataclasses.fields(Scene)]
    assert Scene.from_dict(l3.to_dict()) == l3 and Scene.from_yaml(l3.to_yaml()) == l3
    assert Scene.from_dict(d) == s and Scene.from_yaml(s.to_yaml()) == s
    assert s.to_yaml().startswith("geometry: column1d\nN: 9\n")  # field order kept
    t = s.replace(lammps={"kn": 2e6}, omega=1.5)
    assert t.lammps.normal == "hertz" and t.lammps.kn == 2e6 and t.omega == 1.5 and t.seed == 77
    u = s.replace(reference=ReferenceSettings())
    assert u.reference == ReferenceSettings()


def test_messages_for_what_is_not_a_mapping():
    cases = [({"reference": 3}, "reference", 3, "a mapping of reference settings"),
             ({"lammps": "fast"}, "lammps", "fast", "a mapping of lammps settings")]
    for data, field, value, allowed in cases:
        with pytest.raises(SceneError) as exc:
            Scene.from_dict(data)
        assert (exc.value.field, exc.value.value, exc.value.allowed) == (field, value, allowed)
    with pytest.raises(SceneError) as exc:
        Scene.from_dict([("N", 8)])
    assert (exc.value.field, exc.value.value, exc.value.allowed) == \
        ("scene", [("N", 8)], "a mapping of scene fields")


def test_unknown_key_message_lists_the_known_keys():
    with pytest.raises(SceneError) as exc:
        Scene.from_dict({"omegaa": 1.0})
    names = ", ".join(sorted(f.name for f in dataclasses.fields(Scene)))
    assert str(exc.value) == f"omegaa: got 1.0; allowed: a known key ({names})"
    with pytest.raises(SceneError) as exc:
        Scene.from_dict({"lammps": {"k_n": 2}})
    assert str(exc.value) == ("lammps.k_n: got 2; allowed: a known key "
                              "(dt_fraction, kn, max_overlap, normal, nprocs)")


def test_number_check_without_a_lower_bound_and_with_an_open_upper_one():
    from analysis.scene import _num

    assert _num("x", 0.5, lo=0.0, hi=1.0, hi_open=True) == 0.5
    with pytest.raises(SceneError) as exc:
        _num("x", 1.0, lo=0.0, hi=1.0, hi_open=True)
    assert exc.value.allowed == "a number in [0, 1)"
    with pytest.raises(SceneError) as exc:
        _num("x", 2, int, hi=1)
    assert exc.value.allowed == "an integer in [-inf, 1]"
    assert _num("x", -1e300, hi=1.0) == -1e300


def test_replace_merges_reference_settings_too():
    s = Scene.from_dict({"reference": {"method": "stepped", "dt": 1e-3}, "lammps": {"kn": 1e6}})
    t = s.replace(reference={"dt": 1e-4})
    assert (t.reference.method, t.reference.dt, t.lammps.kn) == ("stepped", 1e-4, 1e6)
    t = s.replace(lammps={"normal": "hertz"})
    assert (t.lammps.kn, t.lammps.normal, t.reference.method) == (1e6, "hertz", "stepped")


def test_bad_yaml_names_yaml_and_the_start_of_the_text():
    text = "N: [1, 2\n" + "# " + "x" * 100
    with pytest.raises(SceneError) as exc:
        Scene.from_yaml(text)
    assert exc.value.field == "yaml" and exc.value.value == text[:60]
    assert exc.value.allowed.startswith("valid YAML (") and exc.value.allowed.endswith(")")


def test_effect_doc_has_one_line_per_effect():
    from analysis.effects import EFFECTS
    from analysis.scene import effect_doc

    lines = effect_doc().split("\n")
    assert len(lines) == len(EFFECTS)
    for line, (name, spec) in zip(lines, EFFECTS.items()):
        assert line.startswith(f"  {name} ") and line.endswith(spec.doc)
        assert line.index(spec.doc) == 2 + max(11, len(name)) + 1  # names padded to 11 columns


# --------------------------------------------------------------------------- scene YAML files


def test_read_yaml_mapping_of_each_kind_of_file(tmp_path):
    from analysis.scene import read_yaml_mapping

    good = tmp_path / "s.yaml"
    good.write_text("N: 12\nomega: 1.05\n")
    assert read_yaml_mapping(good, "scene") == {"N": 12, "omega": 1.05}
    assert Scene.from_yaml(good).N == 12 and Scene.from_yaml(str(good)).omega == 1.05
    empty = tmp_path / "e.yaml"
    empty.write_text("# nothing\n")
    assert read_yaml_mapping(empty, "scene") == {}
    cases = [
        (tmp_path / "missing.yaml", None, "an existing YAML file"),
        (tmp_path, None, "a YAML file (this is a folder or a special file)"),
        (tmp_path / "b.yaml", b"\xff\xfe\x00\x81binary", "a YAML text file (this one is binary or not UTF-8)"),
        (tmp_path / "l.yaml", b"- 1\n- 2\n", "a YAML mapping of scene fields"),
        (tmp_path / "x.yaml", b"N: 12\nomega: [1, 2\n", None),
    ]
    for path, content, allowed in cases:
        if content is not None:
            path.write_bytes(content)
        with pytest.raises(SceneError) as exc:
            read_yaml_mapping(path, "--scene")
        assert exc.value.field == "--scene" and exc.value.value == str(path)
        if allowed is not None:
            assert exc.value.allowed == allowed
        else:
            assert exc.value.allowed.startswith("valid YAML (syntax error at line ")
            assert ", column " in exc.value.allowed and "\n" not in str(exc.value)


def test_unreadable_yaml_file_names_the_reason(tmp_path, monkeypatch):
    import analysis.yamlio
    from analysis.scene import read_yaml_mapping

    p = tmp_path / "s.yaml"
    p.write_text("N: 12\n")

    def denied(*a, **k):  # the one reader of YAML files (analysis.io.read_bytes_bounded) is refused
        raise PermissionError(13, "Permission denied")
    monkeypatch.setattr(analysis.yamlio, "read_bytes_bounded", denied)
    with pytest.raises(SceneError) as exc:
        read_yaml_mapping(p, "scene")
    assert exc.value.allowed == "a readable YAML file (Permission denied)"
    assert (exc.value.field, exc.value.value) == ("scene", str(p))


def test_yaml_text_error_gives_line_and_column():
    import yaml

    text = "N: 12\nomega: [1, 2\n"
    with pytest.raises(yaml.YAMLError) as raw:
        yaml.safe_load(text)
    with pytest.raises(SceneError) as exc:
        Scene.from_yaml(text)
    assert exc.value.field == "yaml"
    assert exc.value.allowed == f"valid YAML (syntax error at line 3, column 1: {raw.value.problem})"
    assert raw.value.problem  # what YAML found wrong, in its words
