"""``python -m analysis.campaign`` called in process (``cli.main(argv)``): the listing, --csv,
--aggregate, --status, exit codes, and bad input as one line naming the key (no traceback)."""
from __future__ import annotations

import importlib
import json

import pandas as pd
import pytest
import yaml

from analysis.campaign import cli
from analysis.campaign.config import SCHEMA, resolve_config
from analysis.campaign.grid import load_campaign
from analysis.campaign.records import make_record
from analysis.io import write_json_atomic

A = importlib.import_module("analysis.campaign.aggregate")

CONFIG = {"campaign": "u", "base": {"transient": 1, "measure": 2, "samples_per_period": 10, "N": 6},
          "grids": [{"name": "maps1", "use": ["maps", "atlas"], "omega": [1.0, 1.1], "a": [2.0, 2.5]},
                    {"name": "lmp", "solver": "lammps", "omega": 1.0, "a": 2.0},
                    {"name": "plain", "omega": 1.0, "a": 2.0}]}


@pytest.fixture
def config(tmp_path):
    p = tmp_path / "u.yaml"
    p.write_text(yaml.safe_dump(CONFIG))
    return p


def run(capsys, *argv):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err


def record(row, status="ok"):
    n = row.scene.N
    res = {"beta": 0.5, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.03, "lambda": 12.5,
           "lambda_err": 0.4, "regime": "2T", "events": 100, "method": "exact", "solver": row.scene.solver,
           "n_samples": 20, "zbar": [0.5] * n, "sigma": [0.1] * n, "zbar_err": [0.01] * n, "sigma_err": [0.01] * n}
    prov = {"attempt": 1, "git_revision": None, "host": "h", "started_at": "a", "finished_at": "b",
            "wall_seconds": 1.0, "cpu_seconds": 1.0}
    err = None
    if status == "failed":
        res, err, prov["failure_id"] = None, {"type": "E", "message": "m"}, "1"
    return make_record(status=status, campaign="u", scene_id=row.scene_id, scene=row.scene, result=res,
                       error=err, provenance=prov)


def test_listing(config, capsys):
    code, out, err = run(capsys, config)
    assert code == 0 and err == ""
    lines = out.splitlines()
    camp = load_campaign(resolve_config([config]))
    assert len(lines) == 5
    assert lines[0].startswith("campaign u: 5 scenes 4 reference, 1 lammps; 0 trajectories; ")
    assert lines[0].endswith(" batches (local); map slices: N~6_e~0.95_e_wall~0.95")
    from analysis.campaign.batches import plan_batches

    nb = len(plan_batches(camp.rows, camp.config["batching"]))
    assert f"; {nb} batches (local);" in lines[0]
    assert lines[1] == f"  grid {'maps1':12s} use={'maps,atlas':12s} 4 scenes"
    assert lines[2] == f"  grid {'lmp':12s} use={'-':12s} 1 scenes"
    assert lines[3] == f"  grid {'plain':12s} use={'-':12s} 1 scenes"
    from analysis.campaign import cpu_estimate, duration_text

    assert lines[4] == f"  estimated CPU time of all its scenes: {duration_text(cpu_estimate(camp.rows))} (the batch model)"


def test_listing_without_map_slices(tmp_path, capsys):
    p = tmp_path / "v.yaml"
    p.write_text(yaml.safe_dump({**CONFIG, "campaign": "v", "grids": [CONFIG["grids"][2]],
                                 "trajectories": [{"omega": 1.2}]}))
    code, out, _ = run(capsys, p)
    assert code == 0
    assert out.splitlines()[0] == "campaign v: 1 scenes 1 reference; 1 trajectories; 1 batches (local); map slices: -"


def test_csv_is_the_scene_table(config, capsys):
    code, out, err = run(capsys, config, "--csv")
    assert code == 0 and err == ""
    camp = load_campaign(resolve_config([config]))
    assert out == camp.table().to_csv(index=False)
    assert out.splitlines()[0].startswith("scene_id,grids,")


def test_a_closed_pipe_is_not_an_error(config, monkeypatch):
    import sys

    class Closed:
        def write(self, text):
            raise BrokenPipeError()

        def flush(self):
            raise BrokenPipeError()

    monkeypatch.setattr(sys, "stdout", Closed())
    assert cli.main([str(config), "--csv"]) == 0
    assert sys.stdout is None
    monkeypatch.undo()


def test_bad_config_is_one_line_naming_the_key(tmp_path, capsys):
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump({**CONFIG, "grids": [{"name": "g", "omega": -1.0}]}))
    code, out, err = run(capsys, p)
    assert code == 2 and out == ""
    assert err.startswith(f"{p}: campaign config: grids[0].omega: got -1.0; allowed: a number in (0, ")
    assert err.count("\n") == 1 and err.endswith("\n")
    p.write_text(yaml.safe_dump({**CONFIG, "batching": {"target_seconds": "x"}}))
    code, _, err = run(capsys, p)
    assert code == 2 and err.startswith(f"{p}: campaign config: batching.target_seconds: got 'x'")


def test_missing_file_and_bad_yaml_are_one_line(tmp_path, capsys):
    code, out, err = run(capsys, tmp_path / "none.yaml")
    assert code == 2 and out == "" and err.startswith(f"{tmp_path / 'none.yaml'}: ") and "No such file" in err
    p = tmp_path / "y.yaml"
    p.write_text("campaign: [unclosed\n")
    code, _, err = run(capsys, p)
    assert code == 2 and err.startswith(f"{p}: ") and err.count("\n") >= 1


def test_schema_option(config, tmp_path, capsys):
    code, out, _ = run(capsys, config, "--schema", SCHEMA)
    assert code == 0 and out.startswith("campaign u: 5 scenes")
    # a schema file that does not exist: the project's schema
    code, out2, _ = run(capsys, config, "--schema", tmp_path / "nowhere.yaml")
    assert code == 0 and out2 == out
    # a stricter schema given by file is used
    strict = yaml.safe_load(SCHEMA.read_text())
    strict["properties"]["campaign"]["maxLength"] = 0
    sp = tmp_path / "strict.yaml"
    sp.write_text(yaml.safe_dump(strict))
    code, _, err = run(capsys, config, "--schema", sp)
    assert code == 2 and "campaign" in err


def test_aggregate_writes_both_tables_and_says_so(config, tmp_path, capsys):
    camp = load_campaign(resolve_config([config]))
    res = tmp_path / "res"
    write_json_atomic(A.result_path(res, "u", camp.rows[0].scene_id), record(camp.rows[0]))
    write_json_atomic(A.result_path(res, "u", camp.rows[1].scene_id), record(camp.rows[1], "failed"))
    code, out, err = run(capsys, config, "--aggregate", res)
    assert code == 0 and err == ""
    csv = res / "u" / "campaign.csv"
    assert out == f"{csv}: 5 scenes, 3 missing, 1 ok, 1 failed\n"
    scenes, profiles = A.aggregate(camp, res)
    got = pd.read_csv(csv)
    assert list(got.columns) == list(scenes.columns) and list(got["status"]) == list(scenes["status"])
    prof = pd.read_csv(res / "u" / "profiles.csv")
    assert len(prof) == 6 and list(prof["bead"]) == [1, 2, 3, 4, 5, 6]


def test_aggregate_default_results_folder(config, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    camp = load_campaign(resolve_config([config]))
    write_json_atomic(A.result_path("results", "u", camp.rows[0].scene_id), record(camp.rows[0]))
    code, out, _ = run(capsys, config, "--aggregate")
    assert code == 0 and out == "results/u/campaign.csv: 5 scenes, 4 missing, 1 ok\n"
    code, out, _ = run(capsys, config, "--status")
    assert code == 0 and out.startswith("campaign u: 1/5 scenes done (5 scenes, 4 missing, 1 ok); ")
    assert " of CPU time spent, " in out and out.count("\n") == 1  # and the estimate of the rest (issue 34)


def test_aggregate_without_records_is_an_error_and_writes_nothing(config, tmp_path, capsys):
    code, out, err = run(capsys, config, "--aggregate", tmp_path / "r")
    assert code == 2 and out == ""
    assert err == (f"--aggregate: no campaign 'u' under {tmp_path / 'r'}/ (no {tmp_path / 'r' / 'u'}/<solver>/<scene>/"
                   "result.json); nothing written\n")
    assert not (tmp_path / "r").exists()
    (tmp_path / "r" / "u").mkdir(parents=True)  # the folder without any record
    code, _, err = run(capsys, config, "--aggregate", tmp_path / "r")
    assert code == 2 and "no campaign 'u'" in err
    assert list((tmp_path / "r" / "u").iterdir()) == []


def test_aggregate_that_cannot_write_is_one_line(config, tmp_path, capsys, monkeypatch):
    import analysis.io as aio

    camp = load_campaign(resolve_config([config]))
    write_json_atomic(A.result_path(tmp_path, "u", camp.rows[0].scene_id), record(camp.rows[0]))

    def refuse(path, *a, **k):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(aio, "write_csv_atomic", refuse)
    code, out, err = run(capsys, config, "--aggregate", tmp_path)
    assert code == 2 and out == ""
    assert err == f"--aggregate: cannot write into {tmp_path / 'u'}: Permission denied\n"

    def refuse_plain(path, *a, **k):
        raise OSError("disk on fire")

    monkeypatch.setattr(aio, "write_csv_atomic", refuse_plain)
    code, _, err = run(capsys, config, "--aggregate", tmp_path)
    assert code == 2 and err == f"--aggregate: cannot write into {tmp_path / 'u'}: disk on fire\n"


def test_status_counts_ok_and_failed_as_done(config, tmp_path, capsys):
    camp = load_campaign(resolve_config([config]))
    for r, st in zip(camp.rows[:3], ["ok", "failed", "ok"]):
        write_json_atomic(A.result_path(tmp_path, "u", r.scene_id), record(r, st))
    p = A.result_path(tmp_path, "u", camp.rows[3].scene_id)
    p.parent.mkdir(parents=True)
    p.write_text("{")  # invalid: not done; the last scene is missing
    code, out, err = run(capsys, config, "--status", tmp_path)
    assert code == 0 and err == ""
    assert out.startswith("campaign u: 3/5 scenes done (5 scenes, 2 ok, ") and out.count("\n") == 1
    assert all(f", 1 {k}" in out for k in ("failed", "invalid", "missing"))
    assert not (tmp_path / "u" / "campaign.csv").exists()  # --status writes nothing
    json.loads(A.result_path(tmp_path, "u", camp.rows[0].scene_id).read_text())


def test_module_entry_point_exits_with_mains_code(config, monkeypatch, capsys):
    import runpy
    import sys

    monkeypatch.setattr(sys, "argv", ["analysis.campaign", str(config), "--status", str(config.parent)])
    with pytest.raises(SystemExit) as info:
        runpy.run_module("analysis.campaign", run_name="__main__")
    assert info.value.code == 0 and "0/5 scenes done" in capsys.readouterr().out


def test_help_names_every_option_and_what_it_does(capsys):
    with pytest.raises(SystemExit) as info:
        cli.main(["--help"])
    assert info.value.code == 0
    out = " ".join(capsys.readouterr().out.split())  # argparse wraps lines
    assert out.startswith("usage: python -m analysis.campaign [-h] [--schema SCHEMA] [--csv] [--aggregate [RESULTS]] "
                          "[--status [RESULTS]] config")
    assert " ".join(cli.main.__doc__.split()) in out
    for text in ("campaign YAML (e.g. config.yaml)", "--csv print the scene table as CSV",
                 "write RESULTS/<campaign>/campaign.csv and profiles.csv from whatever records exist "
                 "(unfinished scenes are marked missing); for a campaign whose jobs crashed hard",
                 "print how many scenes are done (valid records under RESULTS/<campaign>/), of how many",
                 f"--schema SCHEMA"):
        assert text in out, text
    with pytest.raises(SystemExit) as info:
        cli.main([])
    assert info.value.code == 2 and "the following arguments are required: config" in capsys.readouterr().err


def test_listing_names_every_map_slice_comma_separated(tmp_path, capsys):
    p = tmp_path / "w.yaml"
    grid = {**CONFIG["grids"][0], "N": [6, 8]}
    p.write_text(yaml.safe_dump({**CONFIG, "campaign": "w", "grids": [grid]}))
    code, out, _ = run(capsys, p)
    assert code == 0
    assert out.splitlines()[0].endswith("map slices: N~6_e~0.95_e_wall~0.95, N~8_e~0.95_e_wall~0.95")


def test_a_schema_given_by_file_is_the_one_that_decides(config, tmp_path, capsys):
    """A more lenient schema (one more top-level key allowed) accepts what the project's refuses:
    both the config's resolution and the campaign's expansion use the file given."""
    data = yaml.safe_load(config.read_text())
    data["notes"] = "free text the project schema does not know"
    p = tmp_path / "notes.yaml"
    p.write_text(yaml.safe_dump(data))
    code, _, err = run(capsys, p)
    assert code == 2 and "notes" in err  # the project's schema refuses the key
    lenient = yaml.safe_load(SCHEMA.read_text())
    lenient["properties"]["notes"] = {"type": "string"}
    sp = tmp_path / "lenient.yaml"
    sp.write_text(yaml.safe_dump(lenient))
    code, out, err = run(capsys, p, "--schema", sp)
    assert code == 0 and err == "" and out.startswith("campaign u: 5 scenes")
