"""Bad input is rejected before any simulation, with a message naming the key.

* Snakemake with an invalid campaign config stops before any job, names the key,
  shows no Python traceback and writes nothing under results/.
* Property-based (hypothesis): many malformed scenes and campaign configs.  Each
  is either valid -- and then builds a Scene, and a small one runs -- or is
  rejected with a SceneError naming the key; never another exception, never a
  traceback from inside a solver.
"""
from __future__ import annotations

import copy
import math
import os
import sys
from pathlib import Path

import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from wfhelpers import CONFIGS, REPO, run_snakemake, write_config  # noqa: E402

from analysis.campaign import load_campaign, load_schema  # noqa: E402
from analysis.errors import SceneError, SimulationError  # noqa: E402
from analysis.scene import Scene  # noqa: E402

SCHEMA = load_schema(REPO / "workflow" / "schemas" / "config.schema.yaml")
TINY = yaml.safe_load((CONFIGS / "tiny.yaml").read_text())


# --------------------------------------------------------------------------- through Snakemake


BAD_CONFIGS = [
    ("unknown top-level key", lambda c: c.update(camapign="x"), "camapign"),
    ("wrong type in base", lambda c: c["base"].update(measure="long"), "base.measure"),
    ("out of range in a grid", lambda c: c["grids"][0].update(e=[0.9, 1.2]), "grids[0].e"),
    ("unknown grid column", lambda c: c["grids"][1].update(restitution=0.9), "grids[1].restitution"),
    ("missing key", lambda c: c.pop("grids"), "grids"),  # base may be left out (issue 36): Scene defaults
    ("bad solver setting", lambda c: c["base"]["lammps"].update(kn=0.5), "base.lammps.kn"),
    ("too few beads", lambda c: c["grids"][0].update(N=4), "grids[0].N"),
    # scenes that validate but that no solver can run (analysis.checks.check_runnable)
    ("friction on the reference solver",
     lambda c: c["base"].update(effects=["gravity", "plate", "normal", {"name": "friction", "mu": 0.5},
                                         "rotation"]), "friction"),
    ("e = 0 for LAMMPS", lambda c: c["grids"][2].update(e=0.0), "damping coeff_restitution"),
    ("3 MPI ranks for a 1D column", lambda c: c["grids"][2].update(lammps_nprocs=3), "lammps.nprocs"),
    ("272 TB of samples", lambda c: c["base"].update(measure=1e7, samples_per_period=100000),
     "measure * samples_per_period"),
]


@pytest.mark.parametrize("what, mutate, key", BAD_CONFIGS, ids=[b[0] for b in BAD_CONFIGS])
def test_invalid_config_stops_before_any_job(tmp_path, what, mutate, key):
    cfg = copy.deepcopy(TINY)
    mutate(cfg)
    path = write_config(tmp_path / "bad.yaml", cfg)
    proc = run_snakemake(tmp_path, path, "--cores", "1", timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0
    assert key in out, out[-2000:]
    assert "allowed" in out
    assert "Traceback (most recent call last)" not in out
    assert not (tmp_path / "results").exists()


def test_cli_lists_a_valid_campaign_and_rejects_a_bad_one(tmp_path):
    import subprocess

    ok = subprocess.run([sys.executable, "-m", "analysis.campaign", str(REPO / "config.yaml")],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and "campaign default" in ok.stdout
    cfg = copy.deepcopy(TINY)
    cfg["grids"][0]["omega"] = [0.9, -1.0]
    bad = subprocess.run([sys.executable, "-m", "analysis.campaign", str(write_config(tmp_path / "b.yaml", cfg))],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "grids[0].omega" in bad.stderr and "Traceback" not in bad.stderr


# --------------------------------------------------------------------------- property-based


def _paths(obj, prefix=()):
    """Every (path, value) in a nested structure of dicts and lists."""
    yield prefix, obj
    if isinstance(obj, dict):
        for k, v in obj.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(obj, list):
        for i, v in enumerate(obj):
            yield from _paths(v, prefix + (i,))


def _get(obj, path):
    for p in path:
        obj = obj[p]
    return obj


BAD_VALUES = st.one_of(
    st.text(max_size=6), st.none(), st.booleans(), st.lists(st.integers(), max_size=2),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    st.sampled_from([-1, 0, 1e12, -1e-9, 3.5, 7, float("nan"), float("inf"), -float("inf"), "1e5", "e"]),
)


@st.composite
def mutated(draw, base):
    """A copy of ``base`` with one key deleted, one value replaced, or one unknown key added.
    Returns (data, name) where ``name`` is the key a rejection must mention."""
    data = copy.deepcopy(base)
    paths = [p for p, _ in _paths(data) if p]
    path = draw(st.sampled_from(paths))
    parent = _get(data, path[:-1])
    leaf = path[-1]
    op = draw(st.sampled_from(["replace", "replace", "delete", "unknown"]))
    name = str(leaf) if isinstance(leaf, str) else next((str(p) for p in reversed(path) if isinstance(p, str)), "")
    if op == "replace":
        parent[leaf] = draw(BAD_VALUES)
    elif op == "delete" and isinstance(parent, dict):
        del parent[leaf]
    else:
        target = _get(data, path) if isinstance(_get(data, path), dict) else parent
        if isinstance(target, dict):
            key = draw(st.sampled_from(["bogus", "Omega", "e_walls", "tc_", "n"]))
            target[key] = 1
            name = key
        else:
            parent[leaf] = draw(BAD_VALUES)
    return data, name


SCENE_BASE = {
    "N": 8, "omega": 1.0, "a": 2.0, "e": 0.9, "e_wall": 0.9, "transient": 1, "measure": 2,
    "samples_per_period": 5, "seed": 3, "solver": "reference", "plate_law": "sin", "initial": "touching",
    "reference": {"method": "exact", "regularization": "tc", "tc": 1e-4, "max_events_per_period": 200000},
    "lammps": {"kn": 1e5, "normal": "hooke"},
    "effects": ["gravity", "plate", "normal"],
}


def _small(scene: Scene) -> bool:
    return (scene.geometry == "column1d" and scene.N <= 20 and scene.transient + scene.measure <= 6
            and scene.samples_per_period <= 50 and 0.2 <= scene.omega <= 5 and scene.a * scene.omega**2 <= 30
            and scene.reference.max_events_per_period <= 10**6 and scene.reference.dt >= 1e-4
            and (scene.reference.regularization != "tc" or scene.reference.tc >= 1e-6)
            and scene.initial_gap <= 5)


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(SCENE_BASE))
def test_malformed_scenes_are_rejected_naming_the_key_or_run(case):
    data, name = case
    try:
        scene = Scene.from_dict(data)
    except SceneError as exc:
        msg = str(exc)
        assert name in msg, (data, msg)
        assert "allowed" in msg or "supports only" in msg, msg
        return
    # valid: it is a Scene; a small reference scene runs (or refuses cleanly)
    assert isinstance(scene, Scene)
    if scene.solver == "reference" and _small(scene):
        from analysis.run import run_scene

        try:
            res = run_scene(scene)
        except (SceneError, SimulationError):
            return
        assert res["events"] >= 0 and len(res["sigma"]) == scene.N
        assert all(math.isfinite(s) for s in res["sigma"])


CONFIG_BASE = {
    "campaign": "h",
    "base": {"N": 8, "transient": 1, "measure": 2, "samples_per_period": 5,
             "reference": {"tc": 1e-4}, "lammps": {"kn": 1e5}},
    "grids": [
        {"name": "g", "use": ["maps"], "N": [8, 10], "e": 0.9, "e_wall": "e",
         "omega": {"start": 0.9, "stop": 1.1, "num": 3}, "a": [2.0, 2.5]},
        {"name": "p", "solver": ["reference", "lammps"], "points": [{"omega": 1.0, "a": 2.0}],
         "reference_tc": [1e-4, 1e-3]},
    ],
    "trajectories": [{"label": "x", "N": 8, "omega": 1.0, "a": 2.0}],
    "figures": {"maxima": {"size": 3, "n_sigma": 1.0}, "atlas": {"solid_gap": 0.35}},
    "retry_failed": True,
    "resources": {"reference": {"mem_mb": 500, "runtime": 5}},
}


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mutated(CONFIG_BASE))
def test_malformed_configs_are_rejected_naming_the_key(case):
    data, name = case
    try:
        camp = load_campaign(data, SCHEMA)
    except SceneError as exc:
        msg = str(exc)
        assert name in msg, (data, msg)
        assert "allowed" in msg, msg
        return
    assert camp.rows  # valid: every row is a validated Scene
    for r in camp.rows:
        assert isinstance(r.scene, Scene) and Scene.from_dict(r.scene.to_dict()) == r.scene


# --------------------------------------------------------------------------- issue 26: strict YAML,
# names and numbers, ignored options, the quasi-2D command line (each refused in one line, in process)

from analysis.campaign import cli as campaign_cli  # noqa: E402

FAIL_YAML = (CONFIGS / "fail.yaml").read_text()


def _bomb(indent: str) -> str:
    """9 levels of 9 aliases (9**9 leaves once expanded)."""
    lines = [f"{indent}l0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    lines += [f"{indent}l{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 9)}]" for i in range(1, 10)]
    return "\n".join(lines) + "\n"


#: (case, the config file's bytes, what the one line must say)
BAD_CONFIG_FILES = [
    ("campaign given twice", FAIL_YAML.replace("campaign: fail", "campaign: p3\ncampaign: fail").encode(),
     "duplicate key 'campaign'"),
    ("measure given twice", FAIL_YAML.replace("  measure: 10", "  measure: 10\n  measure: 20").encode(),
     "duplicate key 'measure'"),
    ("N: 010 (YAML 1.1 octal)", FAIL_YAML.replace("  N: 8", "  N: 010").encode(), "octal"),
    ("seed: 010 (YAML 1.1 octal)", FAIL_YAML.replace("  N: 8", "  N: 8\n  seed: 010").encode(), "octal"),
    ("omega: 1:30 (sexagesimal)", FAIL_YAML.replace("omega: 1.1", "omega: 1:30").encode(), "sexagesimal"),
    ("alias bomb under an unknown key", (FAIL_YAML + "junk:\n" + _bomb("  ")).encode(), "alias bomb"),
    ("alias bomb in a grid column", (FAIL_YAML + "  - name: boom\n    a: 2.0\n    omega:\n" + _bomb("      ")).encode(),
     "alias bomb"),
    ("UTF-16", FAIL_YAML.encode("utf-16"), "not UTF-8"),
    ("a non-UTF-8 byte in description", FAIL_YAML.encode().replace(b"campaign: fail", b"campaign: fail\ndescription: caf\xe9"),
     "not UTF-8"),
    ("an integer of 400 digits", FAIL_YAML.replace("  N: 8", "  N: 1" + "0" * 399).encode(), "400 digits"),
    ("campaign name with a trailing newline", FAIL_YAML.replace("campaign: fail", 'campaign: "p3\\n"').encode(),
     "campaign"),
    ("omega of 1e-310 in the base", FAIL_YAML.replace("  N: 8", "  N: 8\n  omega: 1.0e-310").encode(), "period"),
    ("omega of 1e-310 in a grid", FAIL_YAML.replace("omega: 1.1", "omega: 1.0e-310").encode(), "period"),
]


def _campaign_cli(capsys, *argv):
    return _in_process(campaign_cli.main, capsys, *argv)


@pytest.mark.parametrize("what, content, says", BAD_CONFIG_FILES, ids=[c[0] for c in BAD_CONFIG_FILES])
def test_bad_config_file_is_refused_in_one_line_naming_the_place(tmp_path, capsys, what, content, says):
    path = tmp_path / "c.yaml"
    path.write_bytes(content)
    code, out, err = _campaign_cli(capsys, path)
    assert code == 2 and out == "" and "\n" not in err, err
    assert says in err and str(path) in err, err
    if "period" not in says and "campaign" != says:  # a YAML refusal says where in the file
        assert " at line " in err and ", column " in err, err


def test_special_config_files_are_refused_without_reading_them(tmp_path, capsys):
    """/dev/zero (would be a MemoryError), a FIFO (would hang), a sparse 3 GB file: refused from
    their fstat, before a byte is read."""
    fifo = tmp_path / "fifo.yaml"
    os.mkfifo(fifo)
    sparse = tmp_path / "sparse.yaml"
    with open(sparse, "wb") as fh:
        fh.truncate(3 * 10**9)
    for path, says in (("/dev/zero", "a character device"), (fifo, "FIFO"), (sparse, "3 GB, over the limit")):
        code, _, err = _campaign_cli(capsys, path)
        assert code == 2 and "\n" not in err and says in err and str(path) in err, err


def test_bad_schema_file_is_refused(tmp_path, capsys):
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n- 2\n")
    for schema, says in ((listed, "a list, not a mapping"), ("/dev/null", "not a regular file")):
        code, _, err = _campaign_cli(capsys, REPO / "config.yaml", "--schema", schema)
        assert code == 2 and "\n" not in err and says in err, err
    code, _, err = _campaign_cli(capsys, REPO / "config.yaml", "--sch", "/dev/null")  # no abbreviations
    assert code == 2 and "unrecognized arguments: --sch" in err.splitlines()[-1]


def test_duplicate_key_in_a_configfile_is_refused_by_the_workflow(tmp_path):
    """Snakemake reads --configfile leniently itself; the workflow reads it again strictly."""
    path = tmp_path / "dup.yaml"
    path.write_text(FAIL_YAML.replace("campaign: fail", "campaign: p3\ncampaign: fail"))
    proc = run_snakemake(tmp_path, path, "--cores", "1", "-n", timeout=300)
    out = proc.stdout + proc.stderr
    assert proc.returncode != 0 and "duplicate key 'campaign'" in out and "line 4, column 1" in out, out[-2000:]
    assert not (tmp_path / "results").exists()


def test_strict_loader_reads_what_it_accepts_as_yaml_does():
    from analysis.yamlio import load_yaml

    text = "a: 10\nb: 0x1f\nc: 1.5e-3\nd: [&x {k: 1}, *x]\ne: '010'\nf: 0\ng: -0.0\n"
    assert load_yaml(text) == yaml.safe_load(text)
    schema_text = (REPO / "workflow" / "schemas" / "config.schema.yaml").read_text()
    assert load_yaml(schema_text) == yaml.safe_load(schema_text)  # its 4 aliases are within the budget


@pytest.mark.parametrize("text, says", [
    ("a: &x [*x]\n", "recursive alias"), ("a: 0b101\n", "binary"), ("a: -012\n", "octal"),
    ("a: 1:30.5\n", "sexagesimal"), ("{[1]: 2}\n", "not a scalar"), ("a: [1, 2\n", "syntax error at line"),
], ids=["recursive", "binary", "negative octal", "sexagesimal float", "list key", "syntax"])
def test_strict_loader_refuses_bad_yaml_text(text, says):
    from analysis.yamlio import YamlError, load_yaml

    with pytest.raises(YamlError) as exc:
        load_yaml(text, "t.yaml")
    assert says in str(exc.value) and str(exc.value).startswith("t.yaml: ") and "\n" not in str(exc.value)


def _in_process(main, capsys, *argv):
    """(exit code, stdout, stderr) of a command line's ``main(argv)`` called in this process."""
    try:
        code = main([str(a) for a in argv])
    except SystemExit as exc:  # argparse
        code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    return code, out, err.strip()


def _analysis_cli(capsys, *argv):
    from analysis import cli

    return _in_process(cli.main, capsys, *argv)


BAD_SCENE_TEXT = [("omega given twice", "omega: 0.9\nomega: 1.0\n", "duplicate key 'omega'"),
                  ("omega: 1:30", "omega: 1:30\n", "sexagesimal"),
                  ("reference: [1, 2]", "reference: [1, 2]\n", "a mapping of reference settings"),
                  ("omega: 1.0e-310", "omega: 1.0e-310\n", "period")]


@pytest.mark.parametrize("what, text, says", BAD_SCENE_TEXT, ids=[c[0] for c in BAD_SCENE_TEXT])
def test_bad_scene_file_content_is_refused(tmp_path, capsys, what, text, says):
    (tmp_path / "s.yaml").write_text(text)
    code, out, err = _analysis_cli(capsys, "reference", "--scene", tmp_path / "s.yaml")
    assert code == 2 and out == "" and "\n" not in err and says in err, err


IGNORED = [(["reference", "--regularization", "cluster", "--tc", "0.5"], "--tc"),
           (["reference", "--regularization", "tc", "--v-stick", "1e-3"], "--v-stick"),
           (["reference", "--dt", "1e-3"], "--dt"),
           (["reference", "--method", "stepped", "--regularization", "tc"], "--regularization"),
           (["reference", "--width", "50"], "--width"), (["lammps", "--width", "50"], "--width"),
           (["lammps", "--dt", "60"], "unrecognized arguments: --dt"),
           (["reference", "--meas", "5"], "unrecognized arguments: --meas")]


@pytest.mark.parametrize("args, says", IGNORED, ids=[" ".join(a) for a, _ in IGNORED])
def test_ignored_or_abbreviated_option_is_refused(tmp_path, capsys, args, says):
    code, out, err = _analysis_cli(capsys, *args, "--N", "8", "--measure", "1", "--transient", "0")
    assert code == 2 and out == "" and "\n" not in err and says in err, err
    assert os.listdir(tmp_path) == []


def test_non_ascii_lammps_workdir_is_refused_up_front(tmp_path, capsys):
    wd = tmp_path / "caf\u00e9 \u00a9"
    code, _, err = _analysis_cli(capsys, "lammps", "--N", "8", "--measure", "1", "--transient", "0",
                                 "--workdir", wd)
    assert code == 2 and "\n" not in err and "ASCII" in err and not wd.exists(), err


def _q2d(capsys, *argv):
    from analysis.quasi2d.cli import main

    return _in_process(main, capsys, *argv)


def test_quasi2d_compare_out_that_is_no_folder_is_refused(tmp_path, capsys):
    fifo, plain = tmp_path / "fifo", tmp_path / "plain"
    os.mkfifo(fifo)
    plain.write_text("x")
    for out in ("/dev/full", fifo, plain, plain / "below", tmp_path / "caf\u00e9"):
        code, _, err = _q2d(capsys, "compare", "--points", "1.0:3.0", "--out", out, "--no-1d")
        assert code == 2 and "\n" not in err and "--out" in err, err
    assert sorted(os.listdir(tmp_path)) == ["fifo", "plain"] and plain.read_text() == "x"


def test_quasi2d_bad_config_is_refused(tmp_path, capsys):
    listed, dup = tmp_path / "list.yaml", tmp_path / "dup.yaml"
    listed.write_text("- 1\n")
    dup.write_text("quasi2d_dispersion: {}\nquasi2d_dispersion: {}\n")
    for cfg, says in ((listed, "a list"), (dup, "duplicate key"), (tmp_path / "none.yaml", "No such file")):
        code, _, err = _q2d(capsys, "plan", "--config", cfg)
        assert code == 2 and "\n" not in err and says in err, err
        code, _, err = _q2d(capsys, "dispersion-report", "--config", cfg, "--out", tmp_path / "rep",
                            "--readme", REPO / "README.md", "--points", tmp_path)
        assert code == 2 and "\n" not in err and says in err, err
    assert not (tmp_path / "rep").exists()


def test_quasi2d_dispersion_report_with_a_bad_readme_is_refused_before_writing(tmp_path, capsys):
    (tmp_path / "no_marker.md").write_text("# a README without the marker\n")
    for readme, says in (("nope.md", "No such file"), (tmp_path / "no_marker.md", "marker"), ("/dev/zero", "device")):
        code, _, err = _q2d(capsys, "dispersion-report", "--config", REPO / "config.yaml", "--readme", readme,
                            "--out", tmp_path / "rep", "--points", REPO / "studies" / "quasi2d_dispersion" / "points")
        assert code == 2 and "\n" not in err and says in err and "--readme" in err, err
        assert not (tmp_path / "rep").exists()  # no dispersion.csv, no figures


def test_quasi2d_resummarize_with_a_missing_cell_or_a_garbled_summary_is_refused(tmp_path, capsys):
    from analysis.quasi2d.cli import _section
    from analysis.studies.dispersion1.plan import plan

    point = plan(_section(str(REPO / "config.yaml")))[0].id
    out = tmp_path / "out"
    args = ["resummarize", "--point", point, "--config", REPO / "config.yaml", "--out", out]
    code, _, err = _q2d(capsys, *args, "--cell", tmp_path / "no_cell")
    assert code == 2 and "\n" not in err and "--cell" in err and "result.json" in err, err
    cell = tmp_path / "cell"
    cell.mkdir()
    (cell / "result.json").write_text("{}")
    (cell / "surface.npz").write_bytes(b"")
    out.mkdir()
    (out / "summary.json").write_text('{"commit": "abc", "predic')
    code, _, err = _q2d(capsys, *args, "--cell", cell)
    assert code == 2 and "\n" not in err and "summary.json" in err, err
    assert (out / "summary.json").read_text() == '{"commit": "abc", "predic'  # left as it was
