"""The quasi-2D cost ladder (issue 23): every knob reaches the LAMMPS input and nothing else does,
bad knobs are refused before LAMMPS starts, a failed rung is a summary, the timer log parser, the
floor input and the accuracy rule."""

import json
import os
from dataclasses import replace

import pytest

from analysis import lammps_driver
from analysis import quasi2d as q
from analysis.errors import SceneError, SimulationError
from analysis.cells.quasi2d import cell, runner
from analysis.studies.quasi2d_cost import plan as cost, profile as cost_profile
from analysis.studies.dispersion1.plan import Point


def scene(**lammps):
    return q.default_scene(N=4, width=30.0, omega=1.0, a=3.0, e=0.7, e_wall=0.7, transient=2,
                           measure=2, samples_per_period=20, lammps=lammps)


def _diff(a: str, b: str) -> list[tuple[str, str]]:
    la, lb = a.splitlines(), b.splitlines()
    assert len(la) == len(lb)
    return [(x, y) for x, y in zip(la, lb) if x != y]


# ----------------------------------------------------------------------------- knobs → input


@pytest.mark.parametrize("knob, value, line", [
    ("dt_fraction", 20, "variable dt_fraction        index 20"),
    ("kn", 3000.0, "variable kn                 index 3000"),
    ("normal", "hertz", "variable normal             index hertz"),
])
def test_each_physics_knob_changes_exactly_its_line_of_the_input(knob, value, line):
    base = q.compose_input(scene())
    changed = q.compose_input(scene(**{knob: value}))
    d = _diff(base, changed)
    assert len(d) == 1 and d[0][1].startswith(line), d


@pytest.mark.parametrize("knob, value", [
    ("skin", 0.5), ("neigh_every", 5), ("sort_every", 0), ("sort_bin", 1.5), ("guard_per_tc", 3.0),
    ("thermo_per_period", 1),
])
def test_each_performance_knob_changes_exactly_its_line_of_the_input(knob, value):
    default = cell.PERFORMANCE[knob]
    other = {k: v for k, v in cell.PERFORMANCE.items() if k != knob}
    base = q.compose_input(scene(), performance={**other, knob: default})
    changed = q.compose_input(scene(), performance={**other, knob: value})
    d = _diff(base, changed)
    assert len(d) == 1, d
    assert d[0][1].startswith(f"variable {knob} ") and f"index {value:g}" in " ".join(
        d[0][1].split()), d


def test_threads_go_on_the_command_line_and_not_into_the_input(monkeypatch):
    monkeypatch.delenv(q.LAUNCHER_ENV, raising=False)
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    sc = scene()
    assert q.compose_input(sc, performance={"threads": 2}) == q.compose_input(sc)
    one = q.lmp_command(sc, "in.lmp", "log.lammps")
    two = q.lmp_command(sc, "in.lmp", "log.lammps", threads=2)
    assert two == one + ["-sf", "omp", "-pk", "omp", "2"]
    assert cell.child_env(2)["OMP_NUM_THREADS"] == "2" and cell.child_env()["OMP_NUM_THREADS"] == "1"


def test_defaults_of_the_input_are_the_performance_defaults():
    """quasi2d.lmp's index defaults and PERFORMANCE agree: a hand run is the driver's run."""
    text = cell.BASE.read_text()
    for k, v in cell.PERFORMANCE.items():
        if k == "threads":
            continue
        line = next(ln for ln in text.splitlines() if ln.startswith(f"variable {k} "))
        assert float(line.split()[3]) == pytest.approx(v), line


# ----------------------------------------------------------------------------- bad input


@pytest.mark.parametrize("perf, what", [
    ({"threads": 3}, "at most the machine's 2 cores"), ({"threads": 0}, "integer >= 1"),
    ({"skin": 0.0}, "> 0"), ({"neigh_every": 1.5}, "integer"), ({"guard_per_tc": -1}, "> 0"),
    ({"sort_bin": float("nan")}, ">= 0"), ({"bogus": 1}, "one of skin"),
])
def test_bad_performance_knobs_are_refused_naming_the_knob(monkeypatch, perf, what):
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    with pytest.raises(SceneError, match="performance") as ei:
        cell.performance_settings(perf)
    assert what in str(ei.value)


def test_a_thread_count_with_the_1d_solver_is_refused():
    sc1d = q.default_scene().replace(geometry="column1d", effects=None)
    with pytest.raises(SceneError, match="threads.*1D LAMMPS column"):
        lammps_driver.run(sc1d, threads=2)


_POPEN = runner.subprocess.Popen


def _no_lammps(cmd, *a, **k):
    if any("lmp" in os.path.basename(str(c)) for c in cmd):
        raise AssertionError("LAMMPS was started")
    return _POPEN(cmd, *a, **k)


def test_a_dt_fraction_at_the_stability_edge_is_refused_before_lammps_starts(monkeypatch, tmp_path):
    monkeypatch.setattr(runner.subprocess, "Popen", _no_lammps)
    with pytest.raises(SimulationError, match=r"stability edge.*refuses >= 1"):
        runner.simulate(scene(dt_fraction=2.5), workdir=tmp_path)
    from analysis.checks import check_runnable

    with pytest.raises(SceneError, match="lammps.dt_fraction"):
        check_runnable(scene(dt_fraction=2.5))


def test_a_kn_too_soft_for_the_plate_is_refused_before_lammps_starts(monkeypatch, tmp_path):
    monkeypatch.setattr(runner.subprocess, "Popen", _no_lammps)
    # 4 layers at the plate's peak acceleration g (1 + 3): load 16, overlap 16 / kn >= 0.2 at kn 80
    with pytest.raises(SceneError, match=r"lammps.kn.*kn > 80\b"):
        runner.simulate(scene(kn=50.0), workdir=tmp_path)
    cell.check_supported(scene(kn=81.0))


def tiny_point(**kw) -> Point:
    base = dict(row="f", omega=1.0, gamma=3.0, N=3, width=12.0, seed=1, kn=1e4, dt_fraction=50,
                mu=0.5, e=0.7, e_wall=0.7, transient=1, measure=1, samples_per_period=4)
    base.update(kw)
    return Point(**base)


def test_a_refused_or_blown_up_rung_is_a_failed_summary_and_the_ladder_goes_on(monkeypatch, tmp_path):
    monkeypatch.setattr(runner.subprocess, "Popen", _no_lammps)
    s = cost.run_rung(tiny_point(), {"dt_fraction": 2.5}, tmp_path / "a", tmp_path / "ca")
    assert s["status"] == "failed" and "stability edge" in s["reason"]
    assert s["settings"]["dt_fraction"] == 2.5 and s["rung"]["physics"] == {"dt_fraction": 2.5}
    on_disk = json.loads((tmp_path / "a" / "summary.json").read_text())
    assert on_disk["id"] == "N3_w1_G3_W12_s1_dt_fraction2.5" and on_disk["status"] == "failed"

    def blows_up(sc, workdir=None, progress=False, performance=None):
        raise SimulationError(sc.label, "step 1234 (plate running)", "Fix halt condition met")

    monkeypatch.setattr(runner, "run", blows_up)
    s2 = cost.run_rung(tiny_point(), {"kn": 3000.0}, tmp_path / "b", tmp_path / "cb")
    assert s2["status"] == "failed" and "step 1234" in s2["reason"] and "halt" in s2["reason"]
    assert (tmp_path / "b" / "summary.json").exists()


def test_rung_ids_and_points_change_only_the_named_knobs():
    p = tiny_point()
    r = cost.rung_point(p, {"dt_fraction": 15})
    assert r.dt_fraction == 15 and r.kn == p.kn and r.changed == ("dt_fraction",)
    assert cost.rung_id(p.id, {"kn": 3000.0, "dt_fraction": 15}) == p.id + "_dt_fraction15_kn3000"
    assert cost.rung_scene(r, {"normal": "hertz"}).lammps.normal == "hertz"
    with pytest.raises(SceneError, match="rung"):
        cost.rung_point(p, {"mu": 0.3})


# ----------------------------------------------------------------------------- profile parsing

LOG = """\
Loop time of 12.5 on 1 procs for 1000 steps with 200 atoms

50.0% CPU use with 1 MPI tasks x 1 OpenMP threads

MPI task timing breakdown:
Section |  min time  |  avg time  |  max time  |%varavg|  %CPU | %total
-----------------------------------------------------------------------
Pair    | 6          | 6          | 6          |   0.0 |  50.0 | 48.00
Neigh   | 0.5        | 0.5        | 0.5        |   0.0 | 100.0 |  4.00
Comm    | 1          | 1          | 1          |   0.0 |  50.0 |  8.00
Output  | 0.25       | 0.25       | 0.25       |   0.0 | 100.0 |  2.00
Modify  | 4          | 4          | 4          |   0.0 |  25.0 | 32.00
Other   |            | 0.75       |            |       |       |  6.00
"""


def test_timer_breakdown_is_parsed_per_section_with_its_cpu_share():
    runs = cost_profile.parse_timings("junk\n" + LOG + LOG.replace("12.5", "25.0"))
    assert [r["loop"] for r in runs] == [12.5, 25.0]
    r = runs[0]
    assert r["steps"] == 1000 and r["atoms"] == 200 and r["cpu_percent"] == 50.0
    assert r["sections"] == {"Pair": 6.0, "Neigh": 0.5, "Comm": 1.0, "Output": 0.25,
                             "Modify": 4.0, "Other": 0.75}
    assert r["section_cpu"]["Pair"] == 3.0 and r["section_cpu"]["Modify"] == 1.0
    assert r["section_cpu"]["Other"] == 0.375  # no %CPU column: the run's 50 %
    tot = cost_profile.plate_runs(runs, 2)
    assert tot["steps"] == 2000 and tot["loop"] == 37.5 and tot["sections"]["Pair"] == 12.0
    assert tot["per_bead_step"] == pytest.approx(37.5 / 2000 / 200)


def test_floor_input_keeps_only_the_pair_style_and_the_integration():
    text = cost_profile.floor_input(scene())
    body, _, floor = text.partition("# ---- the floor")
    unfixed = {ln.split()[1] for ln in floor.splitlines() if ln.startswith("unfix")}
    assert unfixed == {"gravity", "pair_guard", "side_walls"}
    assert "integrate" not in unfixed and "pair_style      granular" in body
    assert "dump" not in floor and "thermo          0" in floor
    assert f"run             {q.timing(scene()).steps}" in floor


# ----------------------------------------------------------------------------- accuracy


def _cell(lam, err, power, perr, pattern="disordered", band="f/2", status="ok"):
    return {"status": status, "reason": None if status == "ok" else "boom",
            "lambda_measured": lam, "lambda_measured_err": err, "mode": 6, "peak_power": power,
            "peak_power_err": perr, "peak_height": None, "pattern": pattern, "pattern_band": band}


@pytest.mark.parametrize("rung, accurate, why", [
    (_cell(31.0, 3.0, 1.0, 0.1), True, ""),
    (_cell(31.0 + 2 * 5.0 + 0.1, 4.0, 1.0, 0.1), False, "λ differs"),  # |Δλ| > 2 √(3² + 4²)
    (_cell(31.0, 3.0, 1.0 + 2 * 0.1 * 2 ** 0.5 + 0.01, 0.1), False, "peak power differs"),
    (_cell(31.0, 3.0, 1.0, 0.1, band="f/4"), False, "pattern"),
    (_cell(None, None, None, None, status="failed"), False, "failed: boom"),
])
def test_accuracy_is_the_studys_2_sigma_rule_and_the_same_pattern(rung, accurate, why):
    ref = _cell(31.0, 3.0, 1.0, 0.1)
    a = cost.accuracy(rung, ref)
    assert a["accurate"] is accurate and why in a["why"]


def test_settings_are_recorded_with_every_knob():
    s = cost.settings_of(replace(tiny_point(), kn=3000.0), {"normal": "hooke"}, {"skin": 0.5})
    assert s["kn"] == 3000.0 and s["dt_fraction"] == 50 and s["skin"] == 0.5
    assert set(cell.PERFORMANCE) <= set(s) and s["normal"] == "hooke"


# ----------------------------------------------------------------------------- the ladder table

REPO = __import__("pathlib").Path(__file__).resolve().parents[1]
REFS = str(REPO / cost.REFERENCES)


def _fake_rung(tmp_path, base: str, physics: dict, shift: float = 0.0, status="ok"):
    """A rung made of its committed reference cell (same strobe), λ shifted by ``shift``."""
    import shutil

    src = os.path.join(REFS, base)
    s = json.loads(open(os.path.join(src, "summary.json")).read())
    rid = cost.rung_id(base, physics)
    d = tmp_path / rid
    d.mkdir(parents=True)
    shutil.copy(os.path.join(src, "strobe.npz"), d / "strobe.npz")
    s.update(id=rid, rung={"base": base, "physics": physics, "performance": {}}, status=status,
             reason=None if status == "ok" else "SimulationError: Fix halt condition met")
    if s["lambda_measured"] is not None:
        s["lambda_measured"] += shift
    s["cost"] = {**s["cost"], "cpu_seconds": 100.0 + shift, "load_before": "1 1 1"}
    (d / "summary.json").write_text(json.dumps(s))
    return rid


def test_ladder_table_marks_a_copy_of_the_reference_accurate_and_a_shifted_one_not(tmp_path):
    from analysis.studies.quasi2d_cost import report as CR
    from figure_checks import assert_readable

    for base in cost.RIPPLE_POINTS:
        _fake_rung(tmp_path, base, {"dt_fraction": 15.0})
        _fake_rung(tmp_path, base, {"dt_fraction": 20.0}, shift=30.0 if "w1_" in base else 0.0)
    _fake_rung(tmp_path, cost.RIPPLE_POINTS[0], {"kn": 3000.0}, status="failed")
    _fake_rung(tmp_path, cost.CHECK_POINTS[2], {"dt_fraction": 15.0})  # Γ = 4: no ripple in either
    rows = CR.ladder_rows(tmp_path, REFS)
    by = {(r["base"], r["setting"]): r for r in rows}
    same = by[(cost.RIPPLE_POINTS[1], "dt_fraction 15")]
    assert same["accurate"] and same["lambda_rel_err"] == 0.0
    assert not by[(cost.RIPPLE_POINTS[1], "dt_fraction 20")]["accurate"]
    assert "λ differs" in by[(cost.RIPPLE_POINTS[1], "dt_fraction 20")]["why"]
    assert by[(cost.RIPPLE_POINTS[0], "dt_fraction 20")]["accurate"]
    v = CR.settings_verdicts(rows)
    assert v["dt_fraction 15"]["accurate"] and not v["dt_fraction 20"]["accurate"]
    assert not v["kn 3000"]["accurate"] and v["kn 3000"]["missing"] == [cost.RIPPLE_POINTS[1]]
    table = CR.table_markdown(rows)
    assert "**failed**: SimulationError: Fix halt" in table and "reference" in table
    assert "| kn 3000 | no |" in table
    assert "| dt_fraction 15 | yes |" in table
    nor = by[(cost.CHECK_POINTS[2], "dt_fraction 15")]
    assert nor["lambda"] is None and nor["accurate"] and nor["lambda_verdict"] == "agrees"
    assert table.index("on other cells") < table.index(f"| {cost.CHECK_POINTS[2]} | dt_fraction 15")
    assert_readable(CR.build_pareto(rows))


# ----------------------------------------------------------------------------- the new default


def test_the_new_default_is_the_cheap_contact_and_the_first_study_keeps_its_settings():
    from analysis.studies.dispersion1 import plan as D

    assert q.default_scene().lammps.dt_fraction == cell.DEFAULT_CONTACT["dt_fraction"] == 15
    assert D.PHYSICS["dt_fraction"] == 15 and D.PHYSICS["kn"] == cell.DEFAULT_CONTACT["kn"]
    assert D.plan({"rows": [{"omega": 1.0, "gamma": 3.0}]})[0].dt_fraction == 15
    # the committed first-study cells still match the config's plan: collected, never rerun
    import yaml

    section = yaml.safe_load(open(REPO / "config" / "quasi2d_dispersion.yaml"))["quasi2d_dispersion"]
    pts = D.plan(section)
    committed = [p for p in pts if os.path.exists(os.path.join(REFS, p.id, "summary.json"))]
    assert len(committed) >= 30
    assert all(D.committed_summary(REFS, p) is not None for p in committed)
    assert {p.dt_fraction for p in committed if not p.changed} == {50.0}


def test_fix_ladder_adds_the_fixes_back_one_per_segment():
    text = cost_profile.fix_ladder_input(scene(), 100)
    ladder = text.split("# ---- the fix ladder")[1]
    cmds = [ln.split()[:2] for ln in ladder.splitlines()
            if ln.startswith(("run ", "fix ", "unfix "))]
    assert [c for c in cmds if c[0] == "run"] == [["run", "100"]] * len(cost_profile.FIX_LADDER)
    order = [c[1] for c in cmds if c[0] == "fix"]
    assert order == ["side_walls", "plate", "gravity", "plate_guard", "pair_guard"]
    assert {c[1] for c in cmds if c[0] == "unfix"} == {"gravity", "pair_guard", "side_walls"}


def test_every_summary_records_its_settings_and_a_mixed_table_says_so():
    from analysis.studies.dispersion1 import rules as collect
    from analysis.studies.dispersion1.plan import summarize_point

    p = tiny_point(dt_fraction=15.0)
    s, _ = summarize_point(p, None, None, None, error="SimulationError: boom", wall=1.0)
    assert s["settings"]["dt_fraction"] == 15.0 and s["settings"]["kn"] == 1e4
    assert s["settings"]["guard_per_tc"] == cell.PERFORMANCE["guard_per_tc"]
    g = {"changed": "", "kn": 1e4, "dt_fraction": 50.0}
    assert collect.settings_note([g, dict(g)]) == []
    note = collect.settings_note([g, dict(g), {**g, "dt_fraction": 15.0},
                                  {**g, "changed": "kn", "kn": 1e5}])
    assert "mixes settings" in note[-1] and "dt_fraction = 50: 2 points" in note[-1]
    assert "dt_fraction = 15: 1 points" in note[-1] and "1e+05" not in note[-1]


def test_the_rung_command_refuses_a_bad_knob_in_one_line(monkeypatch, capsys, tmp_path):
    monkeypatch.setattr(os, "cpu_count", lambda: 2)
    rc = cost.main(["rung", "--point", cost.RIPPLE_POINTS[1], "--perf", "threads=8",
                    "--out", str(tmp_path), "--config", str(REPO / "config.yaml")])
    err = capsys.readouterr().err.strip()
    assert rc == 2 and "performance.threads" in err and "2 cores" in err and "\n" not in err
    assert not any(tmp_path.iterdir())


def test_seed_pooled_means_carry_the_seed_scatter():
    from analysis.studies.quasi2d_cost import report as CR

    def row(base, setting, lam, power, ref=False):
        return {"base": base, "setting": setting, "status": "ok", "is_reference": ref,
                "lambda": lam, "peak_power": power}

    rows = [row("N10_w1_G3_W190_s1", "x", 30.0, 4.0, True), row("N10_w1_G3_W190_s2", "x", 32.0, 5.0, True),
            row("N10_w1_G3_W190_s1", "dt_fraction 15", 31.0, 4.5),
            row("N10_w1_G3_W190_s2", "dt_fraction 15", 33.0, 9.0)]
    (p,) = CR.seed_pooled(rows, "dt_fraction 15")
    assert p["point"] == "N10_w1_G3_W190" and p["seeds"] == 2
    assert p["lambda"] == [(31.0, 1.0), (32.0, 1.0)] and p["lambda_verdict"] == "agrees"
    assert p["peak_power"][1] == (6.75, 2.25) and p["peak_power_verdict"] == "agrees"
    rows[2]["peak_power"], rows[3]["peak_power"] = 9.0, 9.1
    assert CR.seed_pooled(rows, "dt_fraction 15")[0]["peak_power_verdict"].startswith("differs")
