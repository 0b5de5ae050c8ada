"""The Snakemake workflow end to end, with the real solvers.

* `snakemake --lint` passes;
* a dry run of the default campaign (config.yaml) lists the expected jobs;
* a tiny campaign (tests/configs/tiny.yaml: a few scenes, short windows, both
  solvers) runs end to end: the aggregated CSV, every figure and the CSV behind
  it, the comparison and the Snakemake report; a second start has nothing to do.
"""
from __future__ import annotations

import itertools
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent / "configs"))
from wfhelpers import CONFIGS, REPO, job_counts, run_snakemake  # noqa: E402

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_workflow")

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def test_lint_passes(tmp_path):
    proc = run_snakemake(tmp_path, REPO / "config.yaml", "--lint", profile=False, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "Lints for" not in proc.stdout + proc.stderr


# --------------------------------------------------------------------------- default campaign


def _values(spec):
    """An independent reading of a grid column (value, list or inclusive range)."""
    if isinstance(spec, dict):
        if "num" in spec:
            return list(np.round(np.linspace(spec["start"], spec["stop"], spec["num"]), 9))
        n = int(np.floor((spec["stop"] - spec["start"]) / spec["step"] + 1e-9)) + 1
        return list(np.round(spec["start"] + spec["step"] * np.arange(n), 9))
    return spec if isinstance(spec, list) else [spec]


ORACLE_COLUMNS = {"name", "use", "points", "N", "e", "e_wall", "omega", "a", "solver", "transient", "measure",
                  "seed", "initial", "where"}  # seeds and starts collapse in the oracle's set of tuples


def _in_band(band, omega, a):
    """An independent reading of a grid's where: {Gamma|a_omega: {min, max}} (inclusive, 1e-9)."""
    x = {"Gamma": a * omega * omega, "a_omega": a * omega}
    return all(b.get("min", -math.inf) - 1e-9 <= x[q] <= b.get("max", math.inf) + 1e-9 for q, b in (band or {}).items())


def expected_scenes(cfg):
    """(solver, N, e, e', omega, a, transient, measure) of every scene, by plain itertools."""
    base = cfg["base"]
    out = set()
    for g in cfg["grids"]:
        points = g.get("points") or [{}]
        for p in points:
            spec = {**g, **p}
            for solver, N, e, w, a, tr, me in itertools.product(
                    _values(spec.get("solver", base.get("solver", "reference"))),
                    _values(spec.get("N", base.get("N", 10))),
                    _values(spec.get("e", base.get("e", 0.95))),
                    _values(spec.get("omega", base.get("omega", 0.9))),
                    _values(spec.get("a", base.get("a", 2.0))),
                    _values(spec.get("transient", base.get("transient", 100))),
                    _values(spec.get("measure", base.get("measure", 400)))):
                ew = e if spec.get("e_wall") == "e" else spec.get("e_wall", base.get("e_wall", 0.95))
                if not _in_band(g.get("where"), float(w), float(a)):
                    continue
                out.add((solver, int(N), round(float(e), 9), round(float(ew), 9), round(float(w), 9),
                         round(float(a), 9), float(tr), float(me)))
    return out


def test_default_campaign_dry_run_lists_expected_jobs(tmp_path):
    cfg = yaml.safe_load((REPO / "config.yaml").read_text())
    for g in cfg["grids"]:  # the oracle below reads only these columns
        assert set(g) <= ORACLE_COLUMNS, g
    scenes = expected_scenes(cfg)
    proc = run_snakemake(tmp_path, REPO / "config.yaml", "--dry-run", "--cores", "2", timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    counts = job_counts(proc.stdout + proc.stderr)
    from analysis import campaign as C

    camp = C.load_campaign(C.resolve_config([REPO / "config.yaml"]))
    assert {(r.scene.solver, r.scene.N, r.scene.e, r.scene.e_wall, r.scene.omega, r.scene.a,
             r.scene.transient, r.scene.measure) for r in camp.rows} == scenes
    batches = C.plan_batches(camp.rows, camp.config["batching"], cores=2)
    # every scene in exactly one batch; LAMMPS one job per scene, reference scenes many per job
    assert sorted(i for b in batches for i in b.scene_ids) == sorted(camp.ids())
    assert counts.get("reference_batch") == sum(b.solver == "reference" for b in batches)
    assert counts["reference_batch"] < sum(s[0] == "reference" for s in scenes) / 10
    assert counts.get("lammps_batch") == sum(s[0] == "lammps" for s in scenes) >= 1
    assert counts.get("trajectory") == len(cfg["trajectories"])
    maps = [g for g in cfg["grids"] if "maps" in g.get("use", [])]
    n_slices = len({int(N) for g in maps for N in _values(g["N"])})  # seed grids share the map's slices
    assert n_slices == 3  # N = 10, 12, 14 at e = e' = 0.95, the paper's Figs. 4, 6, 8
    assert counts.get("fig_beta_map") == n_slices
    for rule in ("aggregate", "fig_trajectories", "fig_maxima", "fig_lambda", "fig_atlas",
                 "fig_crosscheck", "comparison", "all"):
        assert counts.get(rule) == 1, (rule, counts)
    assert not (tmp_path / "results").exists()  # a dry run writes nothing


# --------------------------------------------------------------------------- tiny campaign


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    wd = tmp_path_factory.mktemp("tiny")
    proc = run_snakemake(wd, CONFIGS / "tiny.yaml", "--cores", "2", timeout=900)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-6000:]
    return wd, proc


def test_tiny_campaign_csv(tiny):
    wd, _ = tiny
    cfg = yaml.safe_load((CONFIGS / "tiny.yaml").read_text())
    df = pd.read_csv(wd / "results" / "tiny" / "campaign.csv")
    expect = expected_scenes(cfg)
    assert len(df) == len(expect)
    got = {(r.solver, int(r.N), round(r.e, 9), round(r.e_wall, 9), round(r.omega, 9), round(r.a, 9),
            float(r.transient), float(r.measure)) for r in df.itertuples()}
    assert got == expect
    assert set(df["solver"]) == {"reference", "lammps"}
    assert (df["status"] == "ok").all(), df[["scene_id", "status", "error"]]
    for col in ("beta", "beta_err", "beta_total_err", "lambda", "regime", "wall_seconds", "cpu_seconds",
                "events", "git_revision", "versions", "seed", "scene", "solver", "method"):
        assert col in df.columns
    fitted = df[df["beta"].notna()]
    assert len(fitted) >= len(df) - 1
    # the total counts the sampling noise once: never below the block error (analysis.stats)
    blocks = fitted["beta_stat_err"].notna()
    assert (fitted.loc[blocks, "beta_total_err"] >= fitted.loc[blocks, "beta_stat_err"] * (1 - 1e-12)).all()
    # lambda = 2 pi / beta exactly where beta is significantly positive (beta > 2 sigma: above
    # k_sigma(2) = 2.19 published errors, Student's t of 9 dof); elsewhere no number, and a status
    # that says why (analysis.beta.wavelength)
    from scipy import stats as _st

    k2 = _st.t.ppf(_st.norm.cdf(2), 9) / _st.t.ppf(_st.norm.cdf(1), 9)
    ok = fitted["lambda_status"] == "ok"
    assert ok.any()
    assert np.allclose(fitted.loc[ok, "lambda"], 2 * np.pi / fitted.loc[ok, "beta"])
    assert (fitted.loc[ok, "beta"] > k2 * fitted.loc[ok, "beta_total_err"]).all()
    assert fitted.loc[~ok, "lambda"].isna().all()
    assert (fitted.loc[~ok, "beta"] <= k2 * fitted.loc[~ok, "beta_total_err"]).all()
    assert df["regime"].isin(["T", "2T", "4T", "irregular"]).all()
    assert df["git_revision"].str.fullmatch(r"[0-9a-f]{40}").all()
    assert (df["events"] > 0).all() and (df["wall_seconds"] > 0).all()
    lam = df[df["solver"] == "lammps"].iloc[0]
    assert json.loads(lam["versions"])["lammps"]
    # provenance: the CSV's scene is the scene of the record, and the numbers are the record's
    for r in df.itertuples():
        rec = json.loads((wd / "results" / "tiny" / r.scene_id / "result.json").read_text())
        assert rec["status"] == "ok"
        assert json.loads(r.scene) == json.loads(json.dumps(rec["scene"], sort_keys=True))
        assert rec["scene"]["seed"] == r.seed
        b = rec["result"]["beta"]
        assert (b is None and math.isnan(r.beta)) or b == pytest.approx(r.beta, rel=1e-12)
    prof = pd.read_csv(wd / "results" / "tiny" / "profiles.csv")
    assert set(prof["scene_id"]) == set(df["scene_id"])
    assert len(prof) == int(df["N"].sum())


def test_tiny_reference_result_is_reproducible(tiny):
    """The stored result equals a fresh run of the same scene and seed, bit for bit."""
    from analysis.run import run_scene
    from analysis.scene import Scene

    wd, _ = tiny
    df = pd.read_csv(wd / "results" / "tiny" / "campaign.csv")
    r = df[df["solver"] == "reference"].iloc[0]
    rec = json.loads((wd / "results" / "tiny" / r.scene_id / "result.json").read_text())
    fresh = run_scene(Scene.from_dict(rec["scene"]))
    assert fresh["sigma"] == rec["result"]["sigma"]
    assert fresh["zbar"] == rec["result"]["zbar"]


FIGURES = ["trajectories", "beta_map_N~8_e~0.95_e_wall~0.95", "beta_maxima", "lambda_vs_a",
           "lambda_vs_aomega", "regime_atlas", "crosscheck"]
FIGURE_CSV = {"lambda_vs_a": "lambda_fit", "lambda_vs_aomega": "lambda_fit"}


@pytest.mark.parametrize("name", FIGURES)
def test_tiny_figures_exist_with_their_csv(tiny, name):
    wd, _ = tiny
    fig = wd / "results" / "tiny" / "figures"
    png = fig / f"{name}.png"
    assert png.exists() and png.stat().st_size > 5000
    assert png.read_bytes()[:8] == PNG_MAGIC
    csv = fig / f"{FIGURE_CSV.get(name, name)}.csv"
    assert csv.exists() and csv.stat().st_size > 0
    if name in ("trajectories", "regime_atlas", "crosscheck") or name.startswith("beta_map"):
        assert len(pd.read_csv(csv, comment="#")) > 0


def test_tiny_figure_csvs_hold_the_numbers(tiny):
    wd, _ = tiny
    fig = wd / "results" / "tiny" / "figures"
    m = pd.read_csv(fig / "beta_map_N~8_e~0.95_e_wall~0.95.csv")
    assert len(m) == 9 and {"omega", "a", "beta", "beta_total_err", "regime", "is_max", "counted"} <= set(m)
    tr = pd.read_csv(fig / "trajectories.csv")
    assert set(tr["bead"]) == {f"z{i}" for i in range(1, 9)}
    period = 2 * np.pi / 1.0
    t = np.sort(tr["t"].unique())
    assert (t[-1] - t[0]) == pytest.approx(2 * period * (1 - 1 / 80), rel=1e-6)  # 2 periods, 40 per period
    cc = pd.read_csv(fig / "crosscheck.csv")
    assert len(cc) == 1 and np.isfinite(cc["reference_beta"].iloc[0]) and np.isfinite(cc["lammps_beta"].iloc[0])
    at = pd.read_csv(fig / "regime_atlas.csv")
    assert len(at) == 4 and at["two_part"].notna().all()
    assert np.allclose(at["N_1_minus_e"], at["N"] * (1 - at["e"]))


def test_tiny_comparison_and_report(tiny):
    wd, _ = tiny
    comp = pd.read_csv(wd / "results" / "tiny" / "comparison.csv")
    assert {"claim", "paper", "ours", "verdict", "rule"} <= set(comp)
    assert set(comp["verdict"]) <= {"agrees", "differs", "inconclusive"}
    assert comp["id"].str.startswith("lambda_line").any()
    html = (wd / "results" / "tiny" / "comparison.html").read_text()
    assert "point by point" in html and "<table" in html
    proc = run_snakemake(wd, CONFIGS / "tiny.yaml", "--report", "results/report.html", timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rep = wd / "results" / "report.html"
    assert rep.exists() and rep.stat().st_size > 100_000
    text = rep.read_text(errors="replace")
    for name in ("comparison.html", "beta_maxima.png", "regime_atlas.png", "crosscheck.png"):
        assert name in text


def test_tiny_second_start_has_nothing_to_do(tiny):
    wd, _ = tiny
    proc = run_snakemake(wd, CONFIGS / "tiny.yaml", "--cores", "2", "--dry-run", timeout=300)
    assert proc.returncode == 0
    assert "Nothing to be done" in proc.stdout + proc.stderr, proc.stdout[-3000:]


# --------------------------------------------------------------------------- batches at scale


def test_ten_thousand_scenes_are_at_most_a_hundred_slurm_jobs(tmp_path):
    """The SLURM profile's dry run of a 100 x 100 map (tests/configs/big.yaml): <= 100 batch jobs."""
    pytest.importorskip("snakemake_executor_plugin_slurm")
    from wfhelpers import SNAKEFILE
    import subprocess

    cmd = [sys.executable, "-m", "snakemake", "-s", str(SNAKEFILE), "--directory", str(tmp_path),
           "--executor", "slurm", "--profile", str(REPO / "workflow" / "profiles" / "slurm"),
           "--configfile", str(CONFIGS / "big.yaml"), "--dry-run"]
    proc = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    out = proc.stdout + proc.stderr
    assert "campaign big: 10000 scenes in" in out
    counts = job_counts(out)
    assert 1 <= counts.get("reference_batch", 0) <= 100, counts
    assert not (tmp_path / "results").exists()  # a dry run writes nothing


#: campaign.csv columns that measure time or cost, or name the run: masked when runs are compared
TIMING_COLUMNS = ["wall_seconds", "cpu_seconds", "events_per_second", "finished_at", "git_dirty"]


def _masked(rec):
    prov = rec.pop("provenance")
    rec["provenance_keys"] = sorted(prov)
    rec["timing_keys"] = sorted(prov["timing"])
    return rec


def test_batched_and_one_job_per_scene_give_the_same_records(tmp_path):
    """One small campaign (with a failing scene) batched and with one job per scene: the same
    result JSONs with timestamps, hosts and durations masked, and the same campaign.csv."""
    one, many = tmp_path / "one", tmp_path / "many"
    one.mkdir()
    many.mkdir()
    p1 = run_snakemake(one, CONFIGS / "fail.yaml", "--cores", "2",
                       "--config", "batching={reference: {max_scenes: 1}}", timeout=600)
    p2 = run_snakemake(many, CONFIGS / "fail.yaml", "--cores", "2", timeout=600)
    assert p1.returncode == 0 and p2.returncode == 0, p1.stderr[-2000:] + p2.stderr[-2000:]
    assert job_counts(p1.stdout + p1.stderr)["reference_batch"] == 3
    assert job_counts(p2.stdout + p2.stderr)["reference_batch"] == 1
    r1 = sorted((one / "results" / "fail").glob("reference/*/*/result.json"))
    r2 = sorted((many / "results" / "fail").glob("reference/*/*/result.json"))
    assert [p.relative_to(one) for p in r1] == [p.relative_to(many) for p in r2] and len(r1) == 3
    for a, b in zip(r1, r2):
        ja, jb = json.loads(a.read_text()), json.loads(b.read_text())
        assert ja["physics_sha256"] == jb["physics_sha256"]
        assert _masked(ja) == _masked(jb)
    c1 = pd.read_csv(one / "results" / "fail" / "campaign.csv").drop(columns=TIMING_COLUMNS)
    c2 = pd.read_csv(many / "results" / "fail" / "campaign.csv").drop(columns=TIMING_COLUMNS)
    pd.testing.assert_frame_equal(c1, c2)
    # one log line per finished scene with the count done / total
    log = next((many / "results" / "fail" / "batches").glob("*/batch.log")).read_text()
    assert [line.split("]")[0] for line in log.splitlines() if line.startswith("[") and "/3]" in line] == [
        "[1/3", "[2/3", "[3/3"]
