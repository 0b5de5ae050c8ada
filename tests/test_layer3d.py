"""The 3D layer: its scene, its refusals, exact physics in tiny boxes, and a run that survives a kill.

Exact cases: a single bead on the plate leaves it at the phase arcsin(1/Γ) with the plate's
velocity and then flies ballistically (a test of the plate law and time origin the layer shares
with the 1D column and the quasi-2D cell).  A tiny layer (a few hundred beads, a few periods)
runs end to end; killed after its first segment and run again, it resumes from the restart file:
the surfaces taken before the kill are kept bit for bit, and the resumed part agrees with an
unbroken run to the rounding a granular flow amplifies (≤ 1e-3 d over the first resumed period).
"""

import json
import math
import os
import signal
import subprocess
import sys
import time
import warnings

import numpy as np
import pytest

from analysis.cells.layer3d import cell, runner
from analysis.errors import SceneError, SimulationError
from analysis.scene import Scene


def tiny(**changes):
    """A 10 d × 10 d layer of 2 beads per d² at a high frequency (λ_exp ≈ 4 d: 2.4 in the box)."""
    base = dict(width=10.0, length=10.0, depth=2.0, polydispersity=0.01, omega=4.0, a=0.15,
                transient=0, measure=4, samples_per_period=8)
    base.update(changes)
    return cell.default_scene(**base)


# ---------------------------------------------------------------- the scene


def test_layer3d_fields_stay_out_of_other_geometries():
    s = Scene.from_dict({})
    d = s.to_dict()
    assert not {"length", "depth", "polydispersity"} & set(d)
    assert Scene.from_dict(d) == s
    with pytest.raises(SceneError, match="depth"):
        Scene.from_dict(dict(depth=3.0))


def test_benchmark_scene():
    s = cell.default_scene()
    assert s.n_beads == 60000
    assert cell.packed_height(s) == pytest.approx(5.42, abs=0.01)  # Bizon: H = 5.42 d
    assert cell.f_star(s) == pytest.approx(0.27, abs=0.001)  # case a: f* = 0.27
    assert s.Gamma == pytest.approx(3.0, abs=0.01)
    assert cell.depth_for_height(cell.packed_height(s)) == pytest.approx(6.0)
    assert Scene.from_dict(s.to_dict()) == s


def test_experimental_wavelength():
    s = cell.default_scene()
    H, f = cell.packed_height(s), cell.f_star(s)
    assert cell.experimental_wavelength(s) == pytest.approx(H * (1 + 1.1 * f ** -1.32))


@pytest.mark.parametrize("change,field", [
    (dict(width=40.0, length=40.0), "width"),            # case a's λ_exp = 39 d: 1.0 wavelengths
    (dict(a=1.0), "a"),                                  # Γ = 0.53 < 1
    (dict(samples_per_period=10), "samples_per_period"),  # not a multiple of 4
    (dict(samples_per_period=4), "samples_per_period"),   # fewer than 8 phases
    (dict(e=0.0), "e"),
    (dict(lammps={"nprocs": 500}), "lammps.nprocs"),     # subdomains < 5 d
    (dict(measure=10.5), "measure"),
])
def test_refusals_name_the_field(change, field):
    with pytest.raises(SceneError) as exc:
        cell.check_supported(cell.default_scene(**change))
    assert exc.value.field == field


def test_depth_zero_is_refused_by_the_scene():
    with pytest.raises(SceneError, match="depth"):
        cell.default_scene(depth=0.0)


def test_small_box_warns_between_two_and_three_wavelengths():
    with pytest.warns(cell.SmallBoxWarning):
        cell.check_supported(cell.default_scene())  # case a: 2.57 wavelengths, as Bizon's box
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        cell.check_supported(cell.default_scene(width=120.0, length=120.0))  # 3.08: no warning


def test_lid_too_low_is_refused():
    s = cell.default_scene()
    with pytest.raises(SceneError, match="lid"):
        cell.check_lid(s, 12.0)
    assert cell.check_lid(s, cell.lid_height(s)) == cell.lid_height(s)


def test_processor_grid_follows_the_box():
    assert cell.processor_grid(cell.default_scene(lammps={"nprocs": 2})) in ((1, 2), (2, 1))
    assert cell.processor_grid(cell.default_scene(lammps={"nprocs": 4})) == (2, 2)
    long = cell.default_scene(width=200.0, length=50.0, lammps={"nprocs": 4})
    assert cell.processor_grid(long) == (4, 1)


def test_entry_keys():
    s = cell.scene_from_entry({"id": "x", "mu": 0, "impact_law": None, "box_walls": True},
                              {"nprocs": 2})
    assert s.effect_names == ("gravity", "plate", "normal", "box_walls")
    assert s.lammps.nprocs == 2
    with pytest.raises(SceneError, match="layer3d.colour"):
        cell.scene_from_entry({"colour": "red"})


def test_timing_matches_the_input():
    s = cell.default_scene()
    tm = cell.timing(s, 10)
    text = cell.compose_input(s, segment_periods=10)
    assert "variable segment_periods    index 10" in text
    assert tm.M % s.samples_per_period == 0 and tm.M % 4 == 0
    assert tm.origin == tm.M - tm.M // 4
    assert tm.n_segments == 20


def test_only_the_listed_effects_are_in_the_input():
    plain = cell.compose_input(cell.scene_from_entry({"mu": 0, "impact_law": None}, {}))
    assert "effects/friction.lmp ====" not in plain and "impact_law.lmp ====" not in plain
    full = cell.compose_input(cell.scene_from_entry({"box_walls": True, "Lx": 120, "Ly": 120}, {}))
    for name in ("friction", "rotation", "impact_law", "box_walls"):
        assert f"effect {name} (lammps_inputs/effects/{name}.lmp)" in full


# ---------------------------------------------------------------- exact physics: one bead


def _run_raw(scene, wd, segment_periods=100):
    """Run the composed input by hand (lmp -in), keep the dumps; return the timing."""
    from analysis.lammps_env import lmp_executable, mpi_env

    wd.mkdir(parents=True, exist_ok=True)
    (wd / "in.lmp").write_text(cell.compose_input(scene, segment_periods=segment_periods,
                                                  check_box=False))
    subprocess.run([str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-nocite",
                    "-screen", "none"], cwd=wd, env=mpi_env(), check=True)
    return cell.timing(scene, segment_periods)


def test_single_bead_takes_off_at_arcsin_one_over_gamma(tmp_path):
    """A bead resting on the plate z_p = a sin ωt leaves it when the plate's deceleration reaches
    g: z_p'' = −aω² sin ωt = −g, first at ωt = arcsin(1/Γ), and then flies ballistically with the
    plate's velocity at that instant."""
    from MDAnalysis.lib.formats.libdcd import DCDFile

    Gamma, omega = 2.0, 1.0
    # two beads (LAMMPS's DCD dump of a single atom crashes the wheel's lmp), far apart, no friction
    s = cell.default_scene(width=4.0, length=4.0, depth=2.0 / 16.0, polydispersity=0.0,
                           omega=omega, a=Gamma / omega ** 2, transient=0, measure=1,
                           samples_per_period=400, effects=["gravity", "plate", "normal"],
                           lammps={"kn": 1e6, "dt_fraction": 50})
    tm = _run_raw(s, tmp_path)
    with DCDFile(str(tmp_path / "layer3d_seg.0.dcd")) as f:
        z = np.array([fr.xyz[:, 2].copy() for fr in f], dtype=float) - (math.ceil(s.a) + 1.0)
    steps = tm.origin + tm.sample_every * np.arange(z.shape[0])
    t = tm.scene_time(steps)
    t0 = math.asin(1.0 / Gamma) / omega  # take-off: sin(ω t0) = 1/Γ
    zp0, vp0 = s.a * math.sin(omega * t0), s.a * omega * math.cos(omega * t0)
    # the ballistic flight from (t0, plate + 1/2, plate velocity), until it meets the plate again
    fly = (t > t0 + 0.05) & (t < t0 + 1.5)
    ballistic = zp0 + 0.5 + vp0 * (t[fly] - t0) - 0.5 * (t[fly] - t0) ** 2
    before = (t > -math.pi / 2 + 0.2) & (t < t0 - 0.05)
    for b in range(2):
        # soft contact: offsets of order g (1 + Γ)/kn; positions in the float32 dump
        assert np.max(np.abs(z[fly, b] - ballistic)) < 2e-3
        assert np.max(np.abs(z[before, b] - (s.a * np.sin(omega * t[before]) + 0.5))) < 2e-3


# ---------------------------------------------------------------- a tiny layer, end to end


def test_tiny_layer_record(tmp_path):
    # the detector searches λ ≥ 6 d and fits its continuum on shells 1..L/6: at least 36 d
    s = tiny(measure=16, width=36.0, length=36.0, depth=1.0)
    rec = runner.run_cell(s, tmp_path / "cell", progress=False, segment_periods=8, check_box=False)
    on_disk = json.loads((tmp_path / "cell" / "summary.json").read_text())
    assert on_disk == json.loads(json.dumps(rec))
    assert rec["params"]["n_beads"] == 1296
    assert rec["timing"]["segments"] == 2
    assert rec["timing"]["samples"] == 16 * 8 + 1
    assert not rec["lid"]["touched"] and rec["lid"]["margin"] > 0
    assert rec["surface_file"]["bytes"] < 5 * 2**20
    d = runner.load_surface(tmp_path / "cell" / runner.SURFACE_FILE)
    assert d["h"].shape == (129, 18, 18)
    assert np.all(np.isfinite(d["h"]))
    # the surface of a layer of 1 bead per d² (H = 0.9 d) lies within a few d of the plate
    assert -3.0 < float(np.median(d["h"])) < 4.0
    assert "undetermined" not in rec["detector"] and "pattern" in rec["detector"]
    short = runner.run_cell(tiny(measure=2), tmp_path / "short", progress=False, segment_periods=2,
                            check_box=False)
    assert short["detector"]["pattern"] is None and "window" in short["detector"]["undetermined"]
    assert not any((tmp_path / "cell").glob("*.dcd"))  # dumps are turned into surfaces and deleted
    from analysis.plots.layer3d import cell_pictures

    for png in cell_pictures(tmp_path / "cell"):
        assert png.stat().st_size > 10_000


def test_a_folder_of_another_cell_is_refused(tmp_path):
    runner.run_cell(tiny(measure=2), tmp_path / "c", progress=False, segment_periods=2, check_box=False)
    with pytest.raises(SceneError, match="workdir"):
        runner.run_cell(tiny(measure=2, seed=2), tmp_path / "c", progress=False, segment_periods=2,
                        check_box=False)


def test_killed_run_resumes_from_its_restart(tmp_path):
    s = tiny(measure=20)  # 10 segments of 2 periods: the kill falls well before the end, even under load
    whole = runner.run_cell(s, tmp_path / "whole", progress=False, segment_periods=2,
                            check_box=False, keep_dumps=True)
    # the same cell in a child process, killed once its first segment's surface is on disk
    wd = tmp_path / "killed"
    code = ("import sys; from analysis.cells.layer3d import cell, runner; "
            f"s = cell.Scene.from_dict({s.to_dict()!r}); "
            f"runner.run_cell(s, {str(wd)!r}, progress=False, segment_periods=2, check_box=False)")
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    child = subprocess.Popen([sys.executable, "-c", code], env=env, start_new_session=True)
    deadline = time.time() + 120
    while not (wd / "surface.seg.0.npz").exists() and time.time() < deadline and child.poll() is None:
        time.sleep(0.05)
    assert (wd / "surface.seg.0.npz").exists()
    os.killpg(child.pid, signal.SIGKILL)
    child.wait()
    assert not (wd / "summary.json").exists()
    done = runner.completed_segments(wd, cell.timing(s, 2))
    assert 1 <= done < 10
    kept = {k: np.load(wd / f"surface.seg.{k}.npz")["h"] for k in range(done)}
    rec = runner.run_cell(s, wd, progress=False, segment_periods=2, check_box=False)
    assert rec["runs"][-1]["from_segment"] == done
    for k, h in kept.items():  # kept, not recomputed
        assert np.array_equal(np.load(wd / f"surface.seg.{k}.npz")["h"], h)
    a = runner.load_surface(tmp_path / "whole" / runner.SURFACE_FILE)["h"]
    b = runner.load_surface(wd / runner.SURFACE_FILE)["h"]
    n0 = done * 2 * 8  # frames before the resumed segment: identical
    assert np.array_equal(a[:n0], b[:n0])
    assert np.max(np.abs(a[n0:n0 + 8] - b[n0:n0 + 8])) <= 1e-3  # the first resumed period
    assert rec["timing"] == whole["timing"]


def test_missing_restart_is_a_clear_error(tmp_path):
    s = tiny(measure=4)
    wd = tmp_path / "c"
    runner.run_cell(s, wd, progress=False, segment_periods=2, check_box=False)
    (wd / "surface.seg.1.npz").unlink()
    (wd / "layer3d.restart.1").unlink(missing_ok=True)
    with pytest.raises(SimulationError, match="restart.1 is missing"):
        runner.run_cell(s, wd, progress=False, segment_periods=2, check_box=False)


def test_study_plan_block_is_the_computed_one():
    from pathlib import Path

    from analysis.studies.bizon3d import plan

    page = (Path(__file__).resolve().parents[1] / "docs" / "layer3d" / "study.md").read_text()
    block = page.split("<!-- bizon3d-plan:begin -->\n")[1].split("\n<!-- bizon3d-plan:end -->")[0]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cell.SmallBoxWarning)
        assert block == plan.table_markdown()


def test_study_plan_cells_are_valid_scenes():
    from analysis.studies.bizon3d import benchmark, plan

    cells = plan.layer_cells()
    assert len({c["id"] for c in cells}) == len(cells)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", cell.SmallBoxWarning)
        for c in cells:
            s = cell.scene_from_entry(c)
            cell.check_supported(s)
            assert s.Gamma == pytest.approx(c["a"] * c["omega"] ** 2, rel=1e-9)
    a = [c for c in cells if c["id"] == "a_s1"][0]
    assert a["omega"] == pytest.approx(benchmark.case("a").omega, abs=1e-6)


def test_stored_surface_round_trip(tmp_path):
    rng = np.random.default_rng(3)
    h = 5.0 + rng.normal(0.0, 1.0, (6, 8, 8))
    h[2, 3, 4] += 20.0  # a heap beyond the int8 range: kept exactly
    np.savez_compressed(tmp_path / "s.npz", **runner.quantise(h))
    back = runner.load_surface(tmp_path / "s.npz")["h"]
    assert back.shape == h.shape
    assert np.max(np.abs(back - h)) <= runner.HEIGHT_QUANTUM / 2 + 1e-5
    assert abs(back[2, 3, 4] - h[2, 3, 4]) < 1e-4


@pytest.mark.parametrize("perf,field", [({"skin": 1e3}, "performance.skin"),
                                        ({"skin": 0.0}, "performance.skin"),
                                        ({"sort_bin": 0.5}, "performance"),
                                        ({"neigh_every": 0}, "performance.neigh_every")])
def test_performance_knobs_are_checked(perf, field):
    with pytest.raises(SceneError) as exc:
        cell.performance_settings(perf)
    assert exc.value.field == field
    assert cell.performance_settings({"skin": 999.0})["skin"] == 999.0
