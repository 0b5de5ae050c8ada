"""The quasi-2D target of the workflow: one MPI cell job (2 ranks) per point, then the comparison."""

import csv
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_workflow_quasi2d")

REPO = Path(__file__).resolve().parents[1]
SNAKEMAKE = Path(sys.executable).with_name("snakemake")


@pytest.fixture(scope="module")
def tiny_q2d(tmp_path_factory):
    wd = tmp_path_factory.mktemp("q2d")
    cmd = [str(SNAKEMAKE), "quasi2d", "--snakefile", str(REPO / "Snakefile"), "--directory", str(wd),
           "--profile", str(REPO / "workflow/profiles/local"), "--cores", "2",
           "--configfile", str(REPO / "config.yaml"), str(REPO / "tests/overlays/quasi2d_tiny.yaml")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=600, cwd=REPO)
    assert out.returncode == 0, out.stderr[-4000:]
    return wd / "results" / "quasi2d_tiny"


def test_quasi2d_target_runs_the_cell_under_mpi_and_compares(tiny_q2d):
    rows = list(csv.DictReader(open(tiny_q2d / "comparison.csv")))
    assert len(rows) == 1
    row = rows[0]
    assert float(row["omega"]) == 1.0 and float(row["a"]) == 1.5 and int(row["N"]) == 6
    assert row["pattern"] in ("flat", "f/2", "f/4", "disordered")
    assert int(row["nprocs"]) == 2
    # the 1D partners ran and their beta gives the predicted wavelength
    assert row["beta_1d_reference"] != "" and row["lambda_paper_line"] != ""
    png = tiny_q2d / "lambda_measured_vs_predicted.png"
    assert png.stat().st_size > 1000
    assert any((tiny_q2d / "figures").glob("spacetime_*.png"))
    log = next((tiny_q2d / "q2d").rglob("log.lammps")).read_text()
    assert "2 by 1 by 1 MPI processor grid" in log or "on 2 procs" in log


def test_quasi2d_is_not_in_the_default_target():
    out = subprocess.run([str(SNAKEMAKE), "-n", "--snakefile", str(REPO / "Snakefile"), "--directory", str(REPO),
                          "--cores", "1", "--quiet", "rules"], capture_output=True, text=True, cwd=REPO)
    assert out.returncode == 0, out.stderr[-2000:]
    assert "quasi2d_cell" not in out.stdout
