"""The console command ``ripples`` (analysis/console.py) and the examples it points to: every
subcommand hands its arguments to the module that owns them; the β table is exact; the quick
campaign needs no ``base:``.  No solver runs beyond one short scene, no Snakemake."""
from __future__ import annotations

import pandas as pd
import pytest

from analysis import console as C
from analysis.campaign.config import ConfigError, resolve_config, resolve_data
from analysis.campaign.grid import load_campaign


def test_the_help_is_for_users(capsys):
    with pytest.raises(SystemExit) as ex:
        C.main(["--help"])
    out = capsys.readouterr().out
    assert ex.value.code == 0
    for cmd in ("ripples scene reference", "ripples campaign check", "ripples campaign run",
                "ripples campaign status", "ripples where"):
        assert cmd in out
    assert "``" not in out and ":func:" not in out  # no reST, no developer notes


def test_scene_is_python_m_analysis(capsys):
    assert C.main(["scene", "reference", "--N", "8", "--omega", "1", "--a", "2", "--transient", "5",
                   "--measure", "5", "--json"]) == 0
    assert '"beta"' in capsys.readouterr().out
    assert C.main(["scene", "reference", "--N", "3"]) == 2  # a bad scene: analysis.cli's one line, code 2
    assert "error: N: got 3" in capsys.readouterr().err


def test_campaign_check_and_a_missing_file(capsys):
    assert C.main(["campaign", "check", "examples/quick.yaml"]) == 0
    assert "campaign quick: 9 scenes 9 reference; 0 trajectories" in capsys.readouterr().out
    assert C.main(["campaign", "check", "no/such.yaml"]) == 2
    assert C.main(["campaign", "run", "no/such.yaml"]) == 2
    assert "no such file" in capsys.readouterr().err


def test_a_campaign_needs_no_base_and_runs_no_trajectories():
    camp = load_campaign(resolve_config(["examples/quick.yaml"]))
    assert len(camp.rows) == 9 and len(camp.trajectories) == 0
    assert resolve_data({"campaign": "x", "grids": [{"name": "g", "N": 10, "omega": 1, "a": 2}]})["base"] == {}
    with pytest.raises(ConfigError):
        resolve_data({"campaign": "x"})  # grids stay required


def test_map_text_is_exact():
    tab = pd.DataFrame(dict(omega=[1.0, 1.1, 1.0, 1.1], a=[2.0, 2.0, 3.0, 3.0],
                            beta=[0.02, 0.03, float("nan"), 0.05], beta_total_err=[0.001, 0.004, 0.0, 0.01],
                            regime=["T", "irregular", "irregular", "2T"]))
    assert C.map_text(tab).splitlines() == [
        "a \\ ω                1            1.1",
        "    3                –  0.050 ± 0.010",
        "             irregular             2T",
        "    2  0.0200 ± 0.0010  0.030 ± 0.004",
        "                     T      irregular",
    ]
