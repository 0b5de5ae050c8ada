"""examples/: every file is runnable as it stands.  The campaigns are valid and expand to the scenes
their comments promise; the LAMMPS input is what `python -m analysis lammps --print-input` composes
for its scene today (so it cannot drift from the driver); the quasi-2D cell is a valid scene; the
notebook is valid nbformat whose code cells compile.  No solver runs, no Snakemake."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import nbformat

from analysis.campaign.config import resolve_config
from analysis.campaign.grid import load_campaign
from analysis.scene import Scene, read_yaml_mapping

EX = Path(__file__).resolve().parents[1] / "examples"


def test_the_campaigns_expand_to_what_they_say():
    quick = load_campaign(resolve_config([EX / "quick.yaml"]))
    assert len(quick.rows) == 9 and len(quick.trajectories) == 0 and len(quick.map_slices()) == 1
    assert len((EX / "quick.yaml").read_text().splitlines()) <= 12  # "about 10 lines"
    small = load_campaign(resolve_config([EX / "small_campaign.yaml"]))
    assert len(small.rows) == 2 * 6 * 6 and len(small.trajectories) == 1 and len(small.map_slices()) == 2


def test_the_lammps_input_is_what_the_driver_composes_today():
    head = (EX / "lammps" / "column.in").read_text()
    cmd = re.search(r"analysis lammps (--N 10 [^`]*--print-input)", (EX / "README.md").read_text()).group(1).split()
    out = subprocess.run([sys.executable, "-m", "analysis", "lammps", *cmd],
                         capture_output=True, text=True, timeout=120, cwd=EX.parent)
    assert out.returncode == 0, out.stderr
    assert out.stdout == head, "examples/lammps/column.in is stale: rewrite it with the command in examples/README.md"
    log = (EX / "lammps" / "column.reference.log").read_text()
    assert "Loop time of" in log and "ERROR" not in log


def test_the_quasi2d_cell_is_a_valid_scene():
    s = Scene.from_dict({**read_yaml_mapping(EX / "quasi2d" / "cell.yaml", "scene"), "solver": "lammps"})
    assert s.geometry == "quasi2d" and s.width == 16 and s.N == 8
    assert "layers  7 layers" in (EX / "quasi2d" / "expected_output.txt").read_text()


def test_the_notebook_is_valid_and_its_cells_compile():
    nb = nbformat.read(EX / "campaign_records.ipynb", as_version=4)
    nbformat.validate(nb)
    code = [c for c in nb.cells if c.cell_type == "code"]
    assert len(code) >= 4 and all(not c.get("outputs") for c in code)
    for c in code:
        compile(c.source, "cell", "exec")
    assert any("result.json" in c.source for c in code) and any("campaign.csv" in c.source for c in code)
