"""analysis.campaign.grid in process: value expansion (lists, ranges, canonical floats), scene
identifiers (the documented layout, Paramspace-safe columns), the resets of settings a solver does
not use, the Campaign helpers, and every error of load_campaign naming its key."""
from __future__ import annotations

import pytest

from analysis.campaign import grid as G
from analysis.campaign.config import SCHEMA, ConfigError
from analysis.errors import SceneError
from analysis.scene import Scene

BASE = {"transient": 1, "measure": 2, "samples_per_period": 10}


def cfg(*grids, **more):
    out = {"campaign": "t", "base": dict(BASE), "grids": list(grids) or [{"name": "g", "N": 8}]}
    out.update(more)
    return out


def load(*grids, **more):
    return G.load_campaign(cfg(*grids, **more), SCHEMA)


def error(*grids, **more) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        load(*grids, **more)
    return info.value


# --------------------------------------------------------------------------- columns and values


def test_columns_are_the_scene_fields_with_solver_prefixes():
    assert G.TOP_COLUMNS[:4] == ("geometry", "N", "omega", "a")
    assert "reference" not in G.TOP_COLUMNS and "lammps" not in G.TOP_COLUMNS and "effects" not in G.TOP_COLUMNS
    assert G.REFERENCE_COLUMNS[0] == "reference_method" and "reference_tc" in G.REFERENCE_COLUMNS
    assert G.LAMMPS_COLUMNS[0] == "lammps_normal" and "lammps_kn" in G.LAMMPS_COLUMNS
    assert G.COLUMNS == G.TOP_COLUMNS + G.REFERENCE_COLUMNS + G.LAMMPS_COLUMNS
    assert G._default_of("reference_tc") == 1e-4 and G._default_of("lammps_kn") == 1e5 and G._default_of("N") == 10
    assert G._kind_of("omega") is float and G._kind_of("N") is int and G._kind_of("lammps_normal") is str


def test_canonical_values():
    assert G._canonical_value("omega", 1) == 1.0 and type(G._canonical_value("omega", 1)) is float
    assert G._canonical_value("omega", 0.1 + 0.2) == 0.3
    assert G._canonical_value("omega", 1.00000000001) == 1.0
    assert G._canonical_value("omega", 1.0000004) == 1.0000004
    assert G._canonical_value("omega", True) is True  # left for the scene to refuse
    assert G._canonical_value("omega", "x") == "x"
    inf = float("inf")
    assert G._canonical_value("omega", inf) == inf
    assert G._canonical_value("N", 8.0) == 8 and type(G._canonical_value("N", 8.0)) is int
    assert G._canonical_value("N", 8.5) == 8.5
    assert G._canonical_value("N", 8) == 8
    assert G._canonical_value("lammps_kn", 2e4) == 2e4


def test_expand_lists_scalars_and_ranges():
    assert G._expand_values("w", "omega", 0.9) == [0.9]
    assert G._expand_values("w", "omega", [1.0, 0.9]) == [1.0, 0.9]
    assert G._expand_values("w", "omega", {"start": 0.8, "stop": 1.0, "step": 0.1}) == [0.8, 0.9, 1.0]
    assert G._expand_values("w", "omega", {"start": 0.8, "stop": 1.05, "step": 0.1}) == [0.8, 0.9, 1.0]
    assert G._expand_values("w", "omega", {"start": 1.0, "stop": 2.0, "num": 3}) == [1.0, 1.5, 2.0]
    assert G._expand_values("w", "omega", {"start": 1.0, "stop": 2.0, "num": 1}) == [1.0]
    assert G._expand_values("w", "omega", {"start": 1, "stop": 3, "num": 1}) == [1.0]
    assert G._expand_values("w", "omega", {"start": 0.1, "stop": 0.3, "num": 3}) == [0.1, 0.2, 0.3]
    assert G._expand_values("w", "N", {"start": 6, "stop": 10, "step": 2}) == [6, 8, 10]
    assert G._expand_values("w", "N", {"start": 6, "stop": 7, "num": 3}) == [6, 6, 7]
    assert all(type(v) is int for v in G._expand_values("w", "N", {"start": 6, "stop": 7, "num": 3}))
    assert G._expand_values("w", "omega", {"start": 1, "stop": 1, "step": 1}) == [1.0]


@pytest.mark.parametrize("spec, key, allowed", [
    ({"start": 0, "stop": 1, "step": 0}, "w.step", "a number > 0"),
    ({"start": 0, "stop": 1, "step": -1}, "w.step", "a number > 0"),
    ({"start": 0, "stop": 1, "num": 0}, "w.num", "an integer in [1, 200000]"),
    ({"start": 0, "stop": 1, "num": 200001}, "w.num", "an integer in [1, 200000]"),
    ({"start": "a", "stop": 1, "num": 2}, "w.start", "a finite number"),
    ({"start": 0, "stop": True, "num": 2}, "w.stop", "a finite number"),
    ({"start": 0, "stop": float("nan"), "num": 2}, "w.stop", "a finite number"),
    ({"start": 0, "stop": 1, "step": None}, "w.step", "a finite number"),
    ({"start": 0, "stop": 1, "num": "2"}, "w.num", "a finite number"),
    ({"start": 0, "stop": 1, "step": 2e-6}, "w", "a range of at most 200000 values"),  # 500001 values
    ({"start": 2, "stop": 1, "step": 0.1}, "w", "a range with start <= stop and step > 0"),
    ([], "w", "a non-empty list"),
    ([1.0, 2.0, 1.0], "w", "a list without repeated values"),
])
def test_bad_values_are_named(spec, key, allowed):
    with pytest.raises(ConfigError) as info:
        G._expand_values("w", "omega", spec)
    assert info.value.field == key and info.value.allowed == allowed


def test_range_of_exactly_the_limit_is_accepted():
    assert len(G._expand_values("w", "seed", {"start": 1, "stop": 200000, "num": 200000})) == 200000
    # a stepped range counts its values (stop - start) / step + 1, as the message says
    assert len(G._expand_values("w", "seed", {"start": 1, "stop": 200000, "step": 1})) == 200000
    for stop in (200001, 200002):
        with pytest.raises(ConfigError) as info:
            G._expand_values("w", "seed", {"start": 1, "stop": stop, "step": 1})
        assert info.value.allowed == "a range of at most 200000 values"


# --------------------------------------------------------------------------- identifiers


def test_scene_id_of_the_base_and_of_a_scene_that_differs():
    base = Scene.from_dict(BASE)
    assert G.scene_id(base, base) == "reference/N~10_e~0.95_e_wall~0.95/omega~0.9_a~2_seed~1"
    s = base.replace(N=8, omega=1.25, a=2.5, seed=3, measure=4, reference={"tc": 2e-5}, solver="lammps",
                     lammps={"kn": 2e4})
    assert G.scene_id(s, base) == ("lammps/N~8_e~0.95_e_wall~0.95/omega~1.25_a~2.5_seed~3"
                                   "_measure~4_reference_tc~2e-05_lammps_kn~20000")
    assert G.scene_id(base.replace(plate_law="one_minus_cos"), base).endswith("_seed~1_plate_law~one-minus-cos")
    fx = base.replace(effects=["gravity", "plate", "normal", "rotation"])
    assert G.scene_id(fx, base) == G.scene_id(base, base) + "_effects~gravity+plate+normal+rotation"
    assert G.scene_id(base, fx) == G.scene_id(base, base) + "_effects~gravity+plate+normal"


def test_path_safe_keeps_letters_digits_dot_plus_minus():
    assert G._path_safe("a-1.5e+05") == "a-1.5e+05"
    assert G._path_safe("a b/c~d_e") == "a-b-c-d-e"


def test_irrelevant_settings_are_reset_to_the_base():
    base = Scene.from_dict(BASE)
    ref = base.replace(lammps={"kn": 2e4})
    assert G._irrelevant_reset(ref, base) == base
    lmp = base.replace(solver="lammps", reference={"tc": 2e-5}, lammps={"kn": 2e4})
    assert G._irrelevant_reset(lmp, base) == base.replace(solver="lammps", lammps={"kn": 2e4})
    keep = base.replace(reference={"tc": 2e-5})
    assert G._irrelevant_reset(keep, base) is keep
    same = base.replace(solver="lammps")
    assert G._irrelevant_reset(same, base) is same


def test_apply_sets_columns_into_the_scene_dict_without_touching_the_base():
    base = {"N": 8, "reference": {"tc": 1e-3}, "lammps": None}
    out = G._apply(base, {"omega": 1.0, "reference_dt": 0.01, "lammps_kn": 2e4})
    assert out == {"N": 8, "omega": 1.0, "reference": {"tc": 1e-3, "dt": 0.01}, "lammps": {"kn": 2e4}}
    assert base == {"N": 8, "reference": {"tc": 1e-3}, "lammps": None}
    assert G._apply({}, {"reference_dt": 0.01}) == {"reference": {"dt": 0.01}}


# --------------------------------------------------------------------------- campaigns


def test_expansion_order_ids_rows_and_tables():
    camp = load({"name": "g", "N": [8, 10], "omega": [1.0, 1.1]},
                {"name": "h", "use": ["maps"], "N": 8, "omega": [1.1, 1.2], "a": 2.0})
    ids = camp.ids()
    assert ids == [
        "reference/N~8_e~0.95_e_wall~0.95/omega~1_a~2_seed~1",
        "reference/N~8_e~0.95_e_wall~0.95/omega~1.1_a~2_seed~1",
        "reference/N~10_e~0.95_e_wall~0.95/omega~1_a~2_seed~1",
        "reference/N~10_e~0.95_e_wall~0.95/omega~1.1_a~2_seed~1",
        "reference/N~8_e~0.95_e_wall~0.95/omega~1.2_a~2_seed~1",
    ]
    shared = camp.by_id[ids[1]]
    assert shared.grids == ("g", "h") and camp.by_id[ids[4]].grids == ("h",)
    assert [r.scene_id for r in camp.rows_of("h")] == [ids[1], ids[4]]
    assert camp.grids_using("maps") == ["h"] and camp.grids_using("atlas") == []
    assert camp.ids("lammps") == [] and camp.ids("reference") == ids
    rec = shared.as_record()
    assert rec["scene_id"] == ids[1] and rec["grids"] == "g;h" and rec["omega"] == 1.1 and rec["N"] == 8
    assert list(rec)[:2] == ["scene_id", "grids"] and set(rec) == {"scene_id", "grids", *G.COLUMNS}
    table = camp.table()
    assert list(table["scene_id"]) == ids and list(table.columns) == list(rec)
    assert camp.name == "t" and camp.base_scene == Scene.from_dict(BASE)
    assert set(camp.grids) == {"g", "h"} and camp.grids["h"]["use"] == ["maps"]


def test_a_grid_listed_twice_in_the_same_scene_is_not_repeated():
    camp = load({"name": "g", "N": 8, "points": [{"omega": 1.0}, {"omega": 1.0, "seed": 1}]})
    assert len(camp.rows) == 1 and camp.rows[0].grids == ("g",)


def test_points_e_wall_tie_and_solver_columns():
    camp = load({"name": "g", "N": 8, "e": [0.7, 0.8], "e_wall": "e", "points": [{"omega": 1.0}, {"omega": 1.2}]})
    assert [(r.scene.e, r.scene.e_wall, r.scene.omega) for r in camp.rows] == [
        (0.7, 0.7, 1.0), (0.8, 0.8, 1.0), (0.7, 0.7, 1.2), (0.8, 0.8, 1.2)]
    tied = load({"name": "g", "N": 8, "e_wall": "e"}, base={**BASE, "e": 0.6, "e_wall": 0.9})
    assert tied.rows[0].scene.e_wall == 0.6
    tied = load({"name": "g", "N": 8, "e_wall": "e"})
    assert tied.rows[0].scene.e_wall == Scene().e
    lmp = load({"name": "g", "N": 8, "solver": ["reference", "lammps"], "lammps_kn": 2e4, "reference_tc": 2e-5})
    ref, lam = lmp.rows
    assert ref.scene.lammps == Scene().lammps and ref.scene.reference.tc == 2e-5
    assert lam.scene.reference == Scene().reference and lam.scene.lammps.kn == 2e4
    assert ref.values["lammps_kn"] == 1e5 and lam.values["lammps_kn"] == 2e4


def test_map_slices_and_their_ids():
    camp = load({"name": "m", "use": ["maps"], "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5]},
                {"name": "thin", "use": ["maps"], "N": 10, "omega": [1.0, 1.1], "a": 2.0},
                {"name": "other", "N": 12, "omega": [1.0, 1.1], "a": [2.0, 2.5]},
                {"name": "lmp", "use": ["maps"], "N": 14, "solver": "lammps", "omega": [1.0, 1.1], "a": [2.0, 2.5]},
                {"name": "m2", "use": ["maps", "atlas"], "N": 8, "omega": [1.2, 1.3], "a": [2.0, 3.0]})
    assert camp.map_slices() == ["N~8_e~0.95_e_wall~0.95"]
    assert G.map_slice_id(Scene.from_dict({"N": 9, "e": 0.5, "e_wall": 0.25})) == "N~9_e~0.5_e_wall~0.25"


def test_trajectories_take_the_figure_settings_and_default_labels():
    camp = load(trajectories=[{"omega": 1.0}, {"omega": 1.1, "label": "(b)"}, {"omega": 1.0, "label": "dup"}],
                figures={"trajectories": {"periods": 3, "samples_per_period": 40}})
    assert [t[2] for t in camp.trajectories] == ["(1)", "(b)"]
    tid, scene, _ = camp.trajectories[0]
    assert scene.measure == 3.0 and scene.samples_per_period == 40 and scene.omega == 1.0
    assert tid == "reference/N~10_e~0.95_e_wall~0.95/omega~1_a~2_seed~1"
    assert load().trajectories == []


# --------------------------------------------------------------------------- errors name their key


@pytest.mark.parametrize("grids, more, key", [
    ([{"name": "g", "N": 8, "colour": 1}], {}, "grids[0]"),  # the schema refuses unknown grid keys
    ([{"name": "g", "N": 8}, {"name": "g", "N": 10}], {}, "grids[1].name"),
    ([{"name": "g", "N": 8, "points": [{"omega": 1.0, "N": 9}]}], {}, "grids[0].points[0].N"),
    ([{"name": "g", "N": 8, "omega": -1.0}], {}, "grids[0].omega"),
    ([{"name": "g", "N": 8, "points": [{"omega": -1.0}]}], {}, "grids[0].points[0].omega"),
    ([{"name": "g", "N": 8, "lammps_kn": 0.5, "solver": "lammps"}], {}, "grids[0].lammps_kn"),
    ([{"name": "g", "N": 8, "omega": {"start": -1, "stop": 1, "num": 3}}], {}, "grids[0].omega"),
    ([{"name": "g", "N": 8}], {"base": {**BASE, "omega": -2}}, "base.omega"),
    ([{"name": "g", "N": 8}], {"trajectories": [{"omega": -1}]}, "trajectories[0].omega"),
])
def test_load_campaign_errors_name_the_key(grids, more, key):
    e = error(*grids, **more)
    assert e.field == key or e.field.startswith(key), (e.field, str(e))
    assert str(e).startswith(f"campaign config: {e.field}: got ")


def test_errors_found_after_the_schema_name_their_key():
    c = cfg({"name": "g", "N": 8})
    # a schema with only the defaults load_campaign needs: load_campaign's own checks
    nos = {"properties": {"figures": {"default": {"trajectories": {"periods": 4, "samples_per_period": 100}}},
                          "limits": {"default": {"memory_gb": 16}}}}
    for grids, key, allowed in [
        ([], "grids", "a non-empty list of grids"),
        ("g", "grids", "a non-empty list of grids"),
        ([5], "grids[0]", "a mapping of columns"),
        ([{"N": 8}], "grids[0].name", "a name of letters, digits, '_' and '-'"),
        ([{"name": "a b"}], "grids[0].name", "a name of letters, digits, '_' and '-'"),
        ([{"name": "g"}, {"name": "g"}], "grids[1].name", "a grid name not used twice"),
        ([{"name": "g", "use": ["maps", "movies"]}], "grids[0].use", "one of maps, atlas, crosscheck"),
        ([{"name": "g", "colour": 1}], "grids[0].colour", "a column: " + ", ".join(G.COLUMNS)),
        ([{"name": "g", "points": [{"colour": 1}]}], "grids[0].points[0].colour", "a column: " + ", ".join(G.COLUMNS)),
        ([{"name": "g", "omega": 1.0, "points": [{"omega": 1.1}]}], "grids[0].points[0].omega",
         "a column not already set by the grid itself (omega is)"),
        ([{"name": "g", "seed": {"start": 1, "stop": 1000, "num": 1000}, "N": {"start": 6, "stop": 1000, "num": 300}}],
         "grids[0]", "a grid of at most 200000 scenes"),
    ]:
        with pytest.raises(ConfigError) as info:
            G.load_campaign({**c, "grids": grids}, schema=nos)
        assert (info.value.field, info.value.allowed) == (key, allowed), grids
    with pytest.raises(ConfigError) as info:
        G.load_campaign({**c, "trajectories": [{"colour": 1}]}, schema=nos)
    assert info.value.field == "trajectories[0].colour"
    with pytest.raises(ConfigError) as info:
        G.load_campaign({**c, "base": {"omega": -1}}, schema=nos)
    assert info.value.field == "base.omega"


def test_scene_errors_point_at_the_grid_and_show_the_range():
    e = error({"name": "g", "N": 8, "omega": {"start": -1, "stop": 1, "num": 3}})
    assert e.field == "grids[0].omega" and "(from the range {'start': -1, 'stop': 1, 'num': 3})" in str(e)
    e = error({"name": "g", "N": 8, "omega": [1.0, -1.0]})
    assert "-1.0 (from the list [1.0, -1.0])" in str(e)
    e = error({"name": "g", "N": 8, "omega": -1.0})
    assert "got -1.0;" in str(e)
    e = error({"name": "g", "N": 8, "reference_dt": [0.01, 5.0]})
    assert e.field == "grids[0].reference_dt"
    e = error({"name": "g", "N": 8, "omega": [0.5, 1.0], "samples_per_period": 1},
              base={**BASE, "measure": 1})  # an error of a field the grid does not set
    assert e.field.startswith("grids[0] -> scene.")


def test_the_runnable_check_runs_on_every_scene_and_trajectory():
    seen = []
    camp = G.load_campaign(cfg({"name": "g", "N": 8, "omega": [1.0, 1.1]}, trajectories=[{"omega": 1.2}]),
                           SCHEMA, check=lambda s: seen.append(s.omega))
    assert seen == [1.0, 1.1, 1.2] and len(camp.rows) == 2

    def refuse(s):
        if s.omega == 1.2:
            raise SceneError("omega", s.omega, "something runnable")

    with pytest.raises(ConfigError) as info:
        G.load_campaign(cfg({"name": "g", "N": 8, "omega": [1.0, 1.1]}, trajectories=[{"omega": 1.2}]),
                        SCHEMA, check=refuse)
    assert info.value.field == "scene trajectories/reference/N~10_e~0.95_e_wall~0.95/omega~1.2_a~2_seed~1: omega"
    assert info.value.allowed == "something runnable"
    with pytest.raises(ConfigError) as info:
        G.load_campaign(cfg({"name": "g", "N": 8, "omega": [1.2]}), SCHEMA, check=refuse)
    assert info.value.field == "scene reference/N~8_e~0.95_e_wall~0.95/omega~1.2_a~2_seed~1: omega"


def test_the_default_check_uses_the_memory_limit_of_the_config():
    grid = {"name": "g", "N": 8, "measure": 1.0e5, "samples_per_period": 10000}
    with pytest.raises(ConfigError) as info:
        load(grid)
    assert "memory" in str(info.value)
    assert len(load(grid, limits={"memory_gb": 1e6}).rows) == 1


# --------------------------------------------------------------------------- mutation survivors (issue 18)

# a schema with only the defaults load_campaign needs, so load_campaign's own checks are reached
NO_SCHEMA = {"properties": {"figures": {"default": {"trajectories": {"periods": 4, "samples_per_period": 100}}},
                            "limits": {"default": {"memory_gb": 16}}}}


def own_error(config) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        G.load_campaign(config, schema=NO_SCHEMA)
    return info.value


def test_a_grid_description_is_not_a_column():
    plain = load({"name": "g", "N": 8, "omega": [1.0, 1.1]})
    described = load({"name": "g", "description": "two omegas", "N": 8, "omega": [1.0, 1.1]})
    assert described.ids() == plain.ids() == [
        "reference/N~8_e~0.95_e_wall~0.95/omega~1_a~2_seed~1",
        "reference/N~8_e~0.95_e_wall~0.95/omega~1.1_a~2_seed~1"]


def test_errors_of_load_campaign_show_the_value_that_was_refused():
    base = cfg()
    e = own_error({**base, "grids": [{"name": "g", "colour": "red"}]})
    assert (e.field, e.value) == ("grids[0].colour", "red") and "got 'red';" in str(e)
    e = own_error({**base, "grids": [{"name": "g", "points": [{"colour": "red"}]}]})
    assert (e.field, e.value) == ("grids[0].points[0].colour", "red")
    e = own_error({**base, "grids": [{"name": "g", "omega": 1.0, "points": [{"omega": 1.1}]}]})
    assert (e.field, e.value) == ("grids[0].points[0].omega", 1.1)
    e = own_error({**base, "grids": [{"name": "g", "seed": {"start": 1, "stop": 1000, "num": 1000},
                                      "N": {"start": 6, "stop": 1000, "num": 300}}]})
    assert (e.field, e.value) == ("grids[0]", f"{1000 * 300} scenes")
    assert str(e) == ("campaign config: grids[0]: got '300000 scenes'; "
                      "allowed: a grid of at most 200000 scenes")
    e = own_error({**base, "trajectories": [{"colour": "red"}]})
    assert (e.field, e.value, e.allowed) == ("trajectories[0].colour", "red", "a column: " + ", ".join(G.COLUMNS))
    assert e.allowed.startswith("a column: geometry, N, omega, a, e, e_wall, ")


def test_a_bad_range_in_a_grid_names_the_grid_column():
    e = own_error({**cfg(), "grids": [{"name": "g", "omega": {"start": 0.5, "stop": 1.0, "step": 0}}]})
    assert (e.field, e.value, e.allowed) == ("grids[0].omega.step", 0, "a number > 0")


def test_a_grid_of_exactly_the_scene_limit_is_accepted(monkeypatch):
    monkeypatch.setattr(G, "MAX_SCENES_PER_GRID", 4)
    assert len(load({"name": "g", "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5]}).rows) == 4
    e = error({"name": "g", "N": 8, "omega": [1.0, 1.1], "a": [2.0, 2.5], "points": [{"seed": 1}, {"seed": 2}]})
    assert (e.field, e.value, e.allowed) == ("grids[0]", "8 scenes", "a grid of at most 4 scenes")


def test_a_band_that_keeps_nothing_is_named_with_its_bounds():
    band = {"Gamma": {"min": 100.0}}
    e = error({"name": "g", "N": 8, "omega": [1.0, 1.1], "where": band})
    assert (e.field, e.value, e.allowed) == ("grids[0].where", band,
                                             "a band that keeps at least one point of the grid")


def test_bad_bands_are_named():
    for spec in ({}, [1], "Gamma"):
        with pytest.raises(ConfigError) as info:
            G._band("grids[2]", spec)
        assert (info.value.field, info.value.value, info.value.allowed) == (
            "grids[2].where", spec, "a mapping of Gamma, a_omega to {min, max}"), spec
    with pytest.raises(ConfigError) as info:
        G._band("grids[2]", {"gamma": {"min": 1.0}})
    assert (info.value.field, info.value.value, info.value.allowed) == (
        "grids[2].where.gamma", {"min": 1.0}, "one of Gamma, a_omega")
    assert str(info.value) == ("campaign config: grids[2].where.gamma: got {'min': 1.0}; "
                               "allowed: one of Gamma, a_omega")


def test_maps_seeds_are_per_cell():
    # one seed in each cell (N, omega, a): accepted although the grid holds two seeds
    camp = load({"name": "m", "use": ["maps"], "N": 8, "points": [{"omega": 1.0, "seed": 1}, {"omega": 1.1, "seed": 2}]})
    assert [(r.scene.omega, r.scene.seed) for r in camp.rows] == [(1.0, 1), (1.1, 2)]
    e = error({"name": "m", "use": ["maps"], "N": 8, "omega": 1.0, "seed": [1, 2]})
    assert (e.field, e.value) == ("grids[0].seed", [1, 2])
    assert e.allowed == ("one seed per cell, or initial: random: the seed only enters through a random "
                         "initial state, so the seeds of a touching column are copies, not samples")


def test_map_slices_skip_lammps_rows_before_reference_rows():
    camp = G.load_campaign(cfg({"name": "m", "use": ["maps"], "N": 8, "solver": ["lammps", "reference"],
                                "omega": [1.0, 1.1], "a": [2.0, 2.5]}), SCHEMA, check=lambda s: None)
    assert [r.scene.solver for r in camp.rows][:4] == ["lammps"] * 4
    assert camp.map_slices() == ["N~8_e~0.95_e_wall~0.95"]


def test_a_range_from_any_mapping_is_shown_as_a_plain_dict():
    from collections import OrderedDict

    e = error({"name": "g", "N": 8, "omega": OrderedDict(start=-1, stop=1, num=3)})
    assert e.field == "grids[0].omega"
    assert repr(e.value) == "-1.0 (from the range {'start': -1, 'stop': 1, 'num': 3})"
    assert repr(G._FromSpec(5.0, [1.0, 5.0])) == "5.0 (from the list [1.0, 5.0])"


def test_base_numbers_are_canonical_like_the_grid_values():
    # omega 0.1 + 0.2 in the base and omega 0.3 in a grid are one scene, one identifier, one row
    base = {**BASE, "omega": 0.1 + 0.2, "reference": {"tc": 0.1 + 0.2}}
    camp = load({"name": "g", "N": 8}, {"name": "h", "N": 8, "omega": 0.3, "reference_tc": 0.3}, base=base)
    assert [(r.scene_id, r.grids) for r in camp.rows] == [
        ("reference/N~8_e~0.95_e_wall~0.95/omega~0.3_a~2_seed~1", ("g", "h"))]
    assert camp.rows[0].scene.omega == 0.3 and camp.rows[0].scene.reference.tc == 0.3
    assert camp.base_scene.omega == 0.3 and camp.base_scene.reference.tc == 0.3
    assert camp.rows[0].values["omega"] == 0.3


# --------------------------------------------------------------------------- mutation survivors, second round


def expand_error(spec, column="omega") -> ConfigError:
    with pytest.raises(ConfigError) as info:
        G._expand_values("grids[0].omega", column, spec)
    return info.value


def test_bad_values_show_the_refused_value():
    e = expand_error({"start": "a", "stop": 1, "num": 2})
    assert (e.field, e.value, e.allowed) == ("grids[0].omega.start", "a", "a finite number")
    assert str(e) == "campaign config: grids[0].omega.start: got 'a'; allowed: a finite number"
    e = expand_error({"start": 0, "stop": 1, "num": 0})
    assert (e.field, e.value) == ("grids[0].omega.num", 0)
    assert str(e) == f"campaign config: grids[0].omega.num: got 0; allowed: an integer in [1, {G.MAX_SCENES_PER_GRID}]"
    big = {"start": 0, "stop": 1, "step": 2e-6}
    e = expand_error(big)
    assert (e.field, e.value, e.allowed) == ("grids[0].omega", big, f"a range of at most {G.MAX_SCENES_PER_GRID} values")
    backwards = {"start": 2, "stop": 1, "step": 0.1}
    e = expand_error(backwards)
    assert (e.field, e.value, e.allowed) == ("grids[0].omega", backwards, "a range with start <= stop and step > 0")
    assert str(e) == ("campaign config: grids[0].omega: got {'start': 2, 'stop': 1, 'step': 0.1}; "
                      "allowed: a range with start <= stop and step > 0")
    e = expand_error([])
    assert (e.field, e.value, e.allowed) == ("grids[0].omega", [], "a non-empty list")
    assert str(e) == "campaign config: grids[0].omega: got []; allowed: a non-empty list"
    e = expand_error([1.0, 2.0, 1.0])
    assert (e.field, e.value, e.allowed) == ("grids[0].omega", [1.0, 2.0, 1.0], "a list without repeated values")


def test_the_range_limit_counts_values_not_the_span_times_the_step():
    # span / step = 1 (two values), span * step = 1e6: accepted
    assert G._expand_values("w", "omega", {"start": 0, "stop": 1000, "step": 1000}) == [0.0, 1000.0]
    # span / step = 300000 > the limit, span * step = 0.3: refused, before any value is made
    with pytest.raises(ConfigError) as info:
        G._expand_values("w", "omega", {"start": 0, "stop": 300, "step": 0.001})
    assert info.value.allowed == f"a range of at most {G.MAX_SCENES_PER_GRID} values"
    # span / step one over the limit with step 1: refused by the range check itself
    with pytest.raises(ConfigError) as info:
        G._expand_values("w", "seed", {"start": 0, "stop": G.MAX_SCENES_PER_GRID + 1, "step": 1})
    assert info.value.allowed == f"a range of at most {G.MAX_SCENES_PER_GRID} values"


BAND_SHAPE = "a mapping {min: number, max: number} (either may be left out)"


def band_error(spec) -> ConfigError:
    with pytest.raises(ConfigError) as info:
        G._band("grids[1]", spec)
    return info.value


def test_a_band_of_the_wrong_shape_is_named_with_its_value():
    for b in ({}, {"min": 1.0, "mid": 2.0}, 5, [1.0, 2.0]):
        e = band_error({"Gamma": b})
        assert (e.field, e.value, e.allowed) == ("grids[1].where.Gamma", b, BAND_SHAPE), b
        assert str(e) == f"campaign config: grids[1].where.Gamma: got {b!r}; allowed: {BAND_SHAPE}"


def test_a_band_bound_that_is_no_finite_number_is_named_with_its_value():
    for v in (True, "x", float("nan"), float("inf"), None):
        e = band_error({"a_omega": {"min": 0.5, "max": v}})
        assert e.field == "grids[1].where.a_omega.max" and e.allowed == "a finite number", v
        assert e.value is v
        assert str(e) == f"campaign config: grids[1].where.a_omega.max: got {v!r}; allowed: a finite number"


def test_a_band_with_min_above_max_is_named_with_both():
    b = {"min": 3.0, "max": 1.5}
    e = band_error({"Gamma": b})
    assert (e.field, e.value, e.allowed) == ("grids[1].where.Gamma", b, "min <= max")
    assert str(e) == "campaign config: grids[1].where.Gamma: got {'min': 3.0, 'max': 1.5}; allowed: min <= max"


def test_band_bounds_are_inclusive_within_a_relative_tolerance():
    def kept(a, lo=None, hi=None):
        b = {k: v for k, v in (("min", lo), ("max", hi)) if v is not None}
        return G._band("g", {"Gamma": b})(Scene.from_dict({"a": a, "omega": 1.0}))  # Gamma = a exactly

    # Gamma = 2: the tolerance is 1e-9 * 2 = 2e-9; the bounds 2 +- 2e-9 (exactly 2 - tol and 2 + tol in floats) keep it
    lo, hi = 2.000000002, 1.999999998
    assert lo - 2e-9 == 2.0 and hi + 2e-9 == 2.0
    assert kept(2.0, lo=lo) and kept(2.0, hi=hi)
    assert not kept(2.0, lo=2.000000003) and not kept(2.0, hi=1.999999997)
    # Gamma = 10: the tolerance is relative (1e-8), not 1e-9 / 10
    assert kept(10.0, hi=10.0 - 5e-9) and kept(10.0, lo=10.0 + 5e-9)
    assert not kept(10.0, hi=10.0 - 2e-8)
    # Gamma = 1: the tolerance is 1e-9 (the floor of |x| is 1, not 2)
    assert kept(1.0, hi=1.0 - 0.5e-9) and not kept(1.0, hi=1.0 - 1.5e-9) and not kept(1.0, lo=1.0 + 1.5e-9)


def test_errors_of_load_campaign_show_the_refused_value_and_what_is_allowed():
    base = cfg()
    with pytest.raises(SceneError) as scene_info:  # what the scene itself says of omega -1
        Scene.from_dict({"omega": -1})
    e = own_error({**base, "base": {**BASE, "omega": -1}})
    assert (e.field, e.value, e.allowed) == ("base.omega", -1, scene_info.value.allowed)
    assert str(e) == f"campaign config: base.omega: got -1.0; allowed: {scene_info.value.allowed}"
    for grids in ([], "g", {"name": "g"}):
        e = own_error({**base, "grids": grids})
        assert (e.field, e.value, e.allowed) == ("grids", grids, "a non-empty list of grids"), grids
    e = own_error({**base, "grids": [{"name": "g"}, 5]})
    assert (e.field, e.value, e.allowed) == ("grids[1]", 5, "a mapping of columns")
    for name in ("a b", None, 7):
        grid = {"N": 8} if name is None else {"name": name}
        e = own_error({**base, "grids": [grid]})
        assert (e.field, e.value) == ("grids[0].name", name), name
    e = own_error({**base, "grids": [{"name": "g"}, {"name": "h"}, {"name": "g"}]})
    assert (e.field, e.value, e.allowed) == ("grids[2].name", "g", "a grid name not used twice")
    e = own_error({**base, "grids": [{"name": "g", "use": ["maps", "movies"]}]})
    assert (e.field, e.value) == ("grids[0].use", "movies")
    assert str(e) == "campaign config: grids[0].use: got 'movies'; allowed: one of maps, atlas, crosscheck"


def test_a_scene_refused_by_the_runnable_check_shows_the_value():
    def refuse(s):
        if s.omega == 1.1:
            raise SceneError("omega", s.omega, "something runnable")

    with pytest.raises(ConfigError) as info:
        G.load_campaign(cfg({"name": "g", "N": 8, "omega": [1.0, 1.1]}), SCHEMA, check=refuse)
    e = info.value
    assert (e.field, e.value, e.allowed) == (
        "scene reference/N~8_e~0.95_e_wall~0.95/omega~1.1_a~2_seed~1: omega", 1.1, "something runnable")


def test_base_solver_settings_are_canonical_and_other_keys_are_left_to_the_scene():
    # the lammps block of the base is canonical too (the reference block: test_base_numbers_are_canonical...)
    kn = (0.1 + 0.2) * 1e5  # 30000.000000000004
    assert kn != 30000.0
    camp = load({"name": "g", "N": 8}, base={**BASE, "lammps": {"kn": kn}})
    assert camp.base_scene.lammps.kn == 30000.0
    # an unknown settings key is refused by the scene, naming it and showing its value as written
    e = own_error({**cfg(), "base": {**BASE, "reference": {"colour": 1}}})
    assert (e.field, e.value) == ("base.reference.colour", 1)
    # an unknown base key whose name and sub-key happen to spell a column (lammps_dt + fraction) is not
    # a settings block: its value is shown as written, not made canonical
    odd = {"fraction": 0.1 + 0.2}
    e = own_error({**cfg(), "base": {**BASE, "lammps_dt": odd}})
    assert e.field == "base.lammps_dt" and e.value == {"fraction": 0.1 + 0.2} and e.value["fraction"] != 0.3


def test_numbers_written_as_text_in_points_are_canonical_too():
    # YAML 1.1 reads 1.0000000001e0 and 1e-5 as text; the schema leaves points and trajectories
    # untyped and the scene reads numeric text as numbers, so a point's text must become the same
    # canonical number a grid value does: omega 1.0000000001 (11 digits) is omega 1, one scene, one row
    import yaml

    point = yaml.safe_load("{omega: 1.0000000001e0, reference_tc: 100000000001e-15}")
    assert point == {"omega": "1.0000000001e0", "reference_tc": "100000000001e-15"}
    camp = load({"name": "g", "N": 8, "points": [point]}, {"name": "h", "N": 8, "omega": 1.0})
    assert [(r.scene_id, r.grids) for r in camp.rows] == [
        ("reference/N~8_e~0.95_e_wall~0.95/omega~1_a~2_seed~1", ("g", "h"))]
    assert camp.rows[0].scene.omega == 1.0 and camp.rows[0].scene.reference.tc == 1e-4
    camp = load(trajectories=[point])
    assert camp.trajectories[0][1].omega == 1.0 and camp.trajectories[0][1].reference.tc == 1e-4
    assert G._canonical_value("omega", "0.30000000000000004") == 0.3
    assert G._canonical_value("N", "8.0") == 8 and type(G._canonical_value("N", "8.0")) is int
    for text in ("x", "nan", "inf", ""):  # left for the scene to refuse, as written
        assert G._canonical_value("omega", text) == text
    assert G._canonical_value("plate_law", "1.5") == "1.5"
