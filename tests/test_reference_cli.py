"""The fixed command line of the reference solver (issue 2), run as other tools run it."""

import json
import subprocess
import sys

import pytest

CONTRACT = ["--N", "10", "--omega", "0.9", "--a", "2.0", "--e", "0.95", "--e-wall", "0.95",
            "--transient", "100", "--measure", "400", "--samples-per-period", "50", "--seed", "1"]


def cli(*args):
    return subprocess.run([sys.executable, "-m", "analysis", "reference", *args],
                          capture_output=True, text=True, timeout=300)


def test_the_contract_command_prints_one_json_object():
    p = cli(*CONTRACT, "--json")
    assert p.returncode == 0, p.stderr
    res = json.loads(p.stdout)
    for key in ("beta", "beta_err", "lambda", "zbar", "sigma", "regime", "events", "wall_seconds",
                "events_per_second", "scene", "min_gap", "max_energy", "events_per_period"):
        assert key in res, key
    assert len(res["zbar"]) == len(res["sigma"]) == 10
    sc = res["scene"]
    assert (sc["N"], sc["omega"], sc["a"], sc["e"], sc["e_wall"], sc["transient"], sc["measure"],
            sc["samples_per_period"], sc["seed"]) == (10, 0.9, 2.0, 0.95, 0.95, 100, 400, 50, 1)
    assert res["n_samples"] == 400 * 50
    assert res["events"] > 0 and res["min_gap"] > -1e-9
    assert p.stdout.count("\n") == 1


def test_optional_flags_and_the_readable_table():
    p = cli("--N", "8", "--transient", "2", "--measure", "5", "--method", "stepped", "--dt", "2e-3",
            "--initial", "random")
    assert p.returncode == 0, p.stderr
    assert "reference/stepped" in p.stdout and "beta" in p.stdout and "bead" in p.stdout
    p = cli("--N", "8", "--transient", "2", "--measure", "5", "--regularization", "cluster",
            "--v-stick", "1e-5", "--json")
    res = json.loads(p.stdout)
    assert res["regularization"] == "cluster" and res["v_stick"] == 1e-5


@pytest.mark.parametrize("args", [["--N", "3"], ["--e", "1.5"], ["--omega", "x"], ["--method", "rk4"],
                                  ["--dt", "0"], ["--bogus"]])
def test_bad_arguments_exit_2_with_one_line(args):
    p = cli(*args)
    assert p.returncode == 2
    assert p.stderr.strip().count("\n") == 0 and p.stderr.strip()
    assert p.stdout == ""
