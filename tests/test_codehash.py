"""analysis.codehash: the code hash every new record carries, and the check that names records of
other code (a record with another hash is reported as stale, one with this checkout's hash is
not, one without a hash is of unknown code and no error)."""
from __future__ import annotations

import importlib
import json
import textwrap

import pytest

from analysis import codehash as H
from analysis.campaign import execute as E
from analysis.campaign import records as R
from analysis.io import write_json_atomic
from analysis.scene import Scene

A = importlib.import_module("analysis.campaign.aggregate")


def _package(root, files: dict[str, str]):
    for rel, text in files.items():
        p = root / rel
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(textwrap.dedent(text))
    return root


TINY = {
    "analysis/__init__.py": '"""pkg"""\nfrom .a import f\n',
    "analysis/a.py": '"""a"""\n\ndef f(x):\n    from .sub import g  # inside a function\n    return g(x) + 1\n',
    "analysis/sub/__init__.py": "",
    "analysis/sub/g.py": "def g(x):\n    return 2 * x\n",
    "analysis/unused.py": "def h():\n    return 3\n",
}


def test_the_closure_follows_imports_inside_functions_and_parent_packages(tmp_path):
    root = _package(tmp_path, TINY)
    got = H.closure(["analysis.a"], root)
    assert sorted(got) == ["analysis", "analysis.a", "analysis.sub", "analysis.sub.g"]  # not analysis.unused


def test_the_hash_changes_with_the_code_not_with_docstrings_or_comments(tmp_path, monkeypatch):
    monkeypatch.setitem(H.SCOPES, "tiny", H.Scope(("analysis.a",), False, "rerun it"))
    roots = {}
    for name, edit in (("same", {}), ("docstring", {"analysis/a.py": TINY["analysis/a.py"].replace('"""a"""', '"""A longer docstring."""')}),
                       ("comment", {"analysis/sub/g.py": "def g(x):  # doubles\n    return 2 * x\n"}),
                       ("code", {"analysis/sub/g.py": "def g(x):\n    return 3 * x\n"}),
                       ("unused", {"analysis/unused.py": "def h():\n    return 4\n"})):
        roots[name] = H.code_hash("tiny", _package(tmp_path / name, {**TINY, **edit}))
    assert len(roots["same"]) == H.HASH_DIGITS
    assert roots["docstring"] == roots["comment"] == roots["unused"] == roots["same"]
    assert roots["code"] != roots["same"]


def test_every_scope_hashes_this_checkout_within_bounds():
    for scope in H.SCOPES:
        assert len(H.code_hash(scope)) == H.HASH_DIGITS
        assert len(H.closure(H.SCOPES[scope].roots)) <= H.MAX_FILES
    ref = H.closure(H.SCOPES["column-reference"].roots)
    assert "analysis.reference.engine" in ref and "analysis.stats" in ref
    assert not any(m.startswith(("analysis.plots", "analysis.campaign")) for m in ref)  # not the bookkeeping


def test_a_closure_past_the_bound_is_refused_and_stamp_never_raises(tmp_path, monkeypatch):
    root = _package(tmp_path, TINY)
    monkeypatch.setattr(H, "MAX_FILES", 2)
    with pytest.raises(H.CodeHashError, match="more than 2 modules"):
        H.closure(["analysis.a"], root)
    monkeypatch.setitem(H.SCOPES, "big", H.Scope(("analysis.campaign",), False, "x"))
    H.code_hash.cache_clear()
    try:
        s = H.stamp("big")
    finally:
        H.code_hash.cache_clear()
    assert s["hash"] is None and "more than 2" in s["error"] and H.judge(s) == "unknown"


def test_judge_current_other_unknown():
    cur = H.stamp("column-reference")
    assert H.judge(cur) == "current"
    assert H.judge({"scope": "column-reference", "hash": "0" * 12}) == "other"
    assert H.judge(None) == H.judge({}) == H.judge({"scope": "no-such", "hash": "x"}) == "unknown"
    assert H.record_code({"provenance": {"code": cur}}) == cur and H.record_code({"code": cur}) == cur
    assert H.record_code({"provenance": {}}) is None and H.record_code([1]) is None


def _stub(monkeypatch):
    from analysis import run as RUN

    def solve(scene, workdir=None, progress=False):
        n = scene.N
        return {"beta": 0.1, "beta_err": 0.01, "beta_stat_err": 0.01, "beta_total_err": 0.01, "lambda": 60.0,
                "lambda_err": 1.0, "regime": "T", "events": 1, "method": "exact", "solver": scene.solver,
                "n_samples": 20, "zbar": [0.5 + i for i in range(n)], "sigma": [0.1] * n,
                "zbar_err": [0.01] * n, "sigma_err": [0.01] * n}

    monkeypatch.setitem(RUN.SOLVERS, "reference", solve)


def test_a_new_record_carries_the_code_hash_outside_its_physics(tmp_path, monkeypatch):
    _stub(monkeypatch)
    sd = Scene.from_dict({"N": 6, "transient": 1, "measure": 2, "samples_per_period": 10}).to_dict()
    rec = E.execute_scene(sd, tmp_path / "r" / "result.json", scene_id="reference/s", repo=tmp_path, progress=False)
    assert rec["provenance"]["code"] == {"scope": "column-reference", "hash": H.code_hash("column-reference")}
    assert "code" not in R.physics_of(rec) and R.physics_checksum(rec) == rec["physics_sha256"]
    assert R.inspect_record(tmp_path / "r" / "result.json")[1] is None  # the schema takes it


def _record(path, code):
    rec = {"id": path.parent.name, "status": "ok"}
    if code is not None:
        rec["code"] = code
    write_json_atomic(path, rec)


def test_check_reports_a_record_of_other_code_and_not_one_of_this_code(tmp_path, capsys):
    cur = H.stamp("quasi2d-point")
    _record(tmp_path / "fresh" / "a" / "summary.json", cur)
    _record(tmp_path / "fresh" / "b" / "summary.json", None)  # from before the hashes
    _record(tmp_path / "fresh" / "quarantine" / "summary.json", {"scope": "quasi2d-point", "hash": "f" * 12})
    assert H.main(["check", str(tmp_path / "fresh")]) == 0
    out = capsys.readouterr().out
    assert out.strip() == (f"{tmp_path / 'fresh'}: 2 records: 1 from this checkout's code, 1 of unknown code "
                           "(written before records carried a code hash)")
    _record(tmp_path / "old" / "c" / "summary.json", {"scope": "quasi2d-point", "hash": "0" * 12})
    _record(tmp_path / "old" / "d" / "summary.json", cur)
    assert H.main(["check", str(tmp_path / "fresh"), str(tmp_path / "old")]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert len(lines) == 2 and "STALE" not in lines[0]
    assert lines[1].startswith(f"{tmp_path / 'old'}: STALE: 1 of 2 records are from other code (e.g. ")
    assert f"quasi2d-point {'0' * 12}, this checkout's {cur['hash']}" in lines[1]
    assert H.SCOPES["quasi2d-point"].rerun in lines[1]
    assert H.main(["check", str(tmp_path / "nowhere")]) == 2


def test_campaign_status_names_records_of_other_code(tmp_path, monkeypatch):
    from analysis.campaign.cli import code_line
    from analysis.campaign.config import SCHEMA
    from analysis.campaign.grid import load_campaign

    camp = load_campaign({"campaign": "t", "base": {"transient": 1, "measure": 2, "samples_per_period": 10, "N": 6},
                          "grids": [{"name": "g", "omega": [1.0, 1.1, 1.2], "a": 2.0}]}, SCHEMA)
    n = 6
    res = {"beta": 0.5, "beta_err": 0.01, "beta_stat_err": 0.02, "beta_total_err": 0.03, "lambda": 12.5,
           "lambda_err": 0.4, "regime": "T", "events": 1, "method": "exact", "solver": "reference", "n_samples": 20,
           "zbar": [0.5 + i for i in range(n)], "sigma": [0.1] * n, "zbar_err": [0.01] * n, "sigma_err": [0.01] * n}
    prov = {"attempt": 1, "git_revision": None, "host": "h", "started_at": "a", "finished_at": "b",
            "wall_seconds": 0.1, "cpu_seconds": 0.1}
    cur = H.stamp("column-reference")
    codes = [cur, {"scope": "column-reference", "hash": "1" * 12}, None]
    for row, code in zip(camp.rows, codes):
        p = {**prov, **({"code": code} if code else {})}
        rec = R.make_record(status="ok", campaign="t", scene_id=row.scene_id, scene=row.scene, result=res,
                            error=None, provenance=p)
        write_json_atomic(A.result_path(tmp_path, "t", row.scene_id), rec)
    scenes, _ = A.aggregate(camp, tmp_path)
    assert list(scenes["code_hash"].fillna("-")) == [cur["hash"], "1" * 12, "-"]
    line = code_line(scenes, tmp_path / "t")
    assert line.startswith(f"code of the records: {tmp_path / 't'}: STALE: 1 of 3 records are from other code")
    assert "1 from this checkout's code, 1 of unknown code" in line
    assert code_line(scenes[scenes["code_hash"] == cur["hash"]], tmp_path / "t") == ""
    assert code_line(scenes[scenes["code_hash"].isna()], tmp_path / "t") == ""  # unknown code: no line
    assert json.loads(A.result_path(tmp_path, "t", camp.rows[0].scene_id).read_text())["provenance"]["code"] == cur
