"""The quasi-2D cell: input composition, initial packing, the plate law, the layer analysis and a
tiny run through the whole pipeline (LAMMPS under mpirun -> DCD -> MDAnalysis -> surface, beta)."""

import json
import math

import numpy as np
import pytest

from analysis import quasi2d as q
from analysis.errors import SceneError, SimulationError, UnsupportedEffect
from analysis.cells.quasi2d.surface import surface_heights

# its module-scoped fixture is built once: under --dist loadgroup the file's tests share one worker
pytestmark = pytest.mark.xdist_group("test_quasi2d")


def tiny(**kw):
    """A few hundred beads, a few periods, soft contacts: seconds, not minutes."""
    base = dict(N=3, width=60.0, omega=1.0, a=2.5, transient=2, measure=4, samples_per_period=8,
                lammps={"kn": 1e4, "dt_fraction": 30, "nprocs": 1})
    base.update(kw)
    return q.default_scene(**base)


# ----------------------------------------------------------------------------- scene and input


def test_default_scene_declares_friction_rotation_and_side_walls():
    sc = q.default_scene()
    assert sc.geometry == "quasi2d" and sc.solver == "lammps"
    assert sc.effect("friction")["mu"] == 0.5 and sc.has("rotation")
    assert sc.effect("side_walls")["gap"] == pytest.approx(1.1)
    assert sc.width >= 100


def _commands(text):
    """The input without comments."""
    return "\n".join(line.split("#")[0] for line in text.splitlines())


def test_composed_input_has_exactly_the_listed_effects():
    thin = _commands(q.compose_input(tiny()))
    assert "fix             side_walls all wall/gran" in thin and "setforce" not in thin
    assert "nve/sphere" in thin and "linear_history" in thin
    flat_text = q.compose_input(tiny(effects=["gravity", "plate", "normal"]))
    flat = _commands(flat_text)
    assert "side_walls all wall/gran" not in flat
    assert "fix planar all setforce NULL 0.0 NULL" in flat  # without side walls: planar (2D) cell
    assert "# ==== effect friction" not in flat_text and "# ==== effect rotation" not in flat_text
    assert "nve/sphere" not in flat and "linear_history" not in flat
    assert "# ==== effect plate" in flat_text and "# ==== effect gravity" in flat_text
    assert "variable width              index 60" in flat


def test_unsupported_and_invalid_scenes_are_refused_before_running():
    with pytest.raises(UnsupportedEffect, match="cohesion"):
        q.compose_input(tiny(effects=["gravity", "plate", "normal", "cohesion"]))
    with pytest.raises(SceneError, match="transient"):
        q.check_supported(tiny(transient=2.05))
    with pytest.raises(SceneError, match="geometry"):
        q.check_supported(tiny(N=8).replace(geometry="column1d", effects=None))


def test_timing_is_the_1d_rule_and_samples_fall_on_steps():
    sc = tiny()
    tm = q.timing(sc)
    assert tm.M % sc.samples_per_period == 0 and tm.M % 4 == 0
    assert tm.dt * sc.lammps.dt_fraction <= tm.tc * (1 + 1e-12)
    t = tm.scene_time(tm.sample_steps())
    np.testing.assert_allclose(t, sc.transient * sc.period + np.arange(tm.n_samples) * sc.period / 8,
                               rtol=0, atol=1e-9)
    assert tm.sample_steps()[0] % tm.sample_every == 0  # fixed-interval DCD can hit them


# ----------------------------------------------------------------------------- initial packing


def _initial_packing(sc):
    """Positions right after create_atoms/displace_atoms (before any step), via the Python module."""
    from analysis.lammps_env import lammps

    text = q.compose_input(sc)
    setup = text.split("# ---- effects")[0]
    lmp = lammps()
    try:
        lmp.commands_string(setup)
        x = lmp.numpy.extract_atom("x")[: lmp.get_natoms()].copy()
    finally:
        lmp.close()
    return x


@pytest.mark.parametrize("N,width,walls", [(3, 60.0, True), (10, 37.3, True), (4, 25.0, False)])
def test_initial_packing_has_no_overlaps(N, width, walls):
    eff = None if walls else ["gravity", "plate", "normal"]
    sc = tiny(N=N, width=width, **({} if walls else {"effects": eff}))
    x = _initial_packing(sc)
    assert x.shape[0] == round(N * width)
    zoff = math.ceil(sc.a) + 1.0
    ov = q.packing_overlaps(x, width, plate_z=zoff - sc.a)  # sin law: plate starts at its lowest point
    assert ov["pair"] == 0.0 and ov["wall"] == 0.0
    gap = 1.1 if walls else 1.0
    assert np.all(x[:, 1] >= 0.5 - 1e-12) and np.all(x[:, 1] <= gap - 0.5 + 1e-12)
    assert np.all((x[:, 0] >= 0) & (x[:, 0] < width))


# ----------------------------------------------------------------------------- the layer analysis


def _universe(frames):
    import MDAnalysis as mda

    K, n, _ = frames.shape
    u = mda.Universe.empty(n, trajectory=True)
    u.load_new(frames.astype(np.float32), order="fac")
    return u


def test_slice_layers_recover_known_means_and_temporal_spreads():
    """Columns of beads in slices, layer i oscillating with amplitude A_i = 0.02 exp(0.4 i):
    sigma_i = A_i/sqrt(2) exactly (whole periods), beta = 0.4, and the surface = the top bead."""
    W, S, L, K, spp = 20.0, 20, 8, 64, 16
    amp = 0.02 * np.exp(0.4 * np.arange(L))
    rng = np.random.default_rng(0)
    phase = rng.uniform(0, 2 * np.pi, size=(S, L))
    t = np.arange(K) / spp
    xs = (np.arange(S) + 0.3)[:, None] + 0.0 * np.arange(L)[None, :]
    frames = np.zeros((K, S * L, 3))
    for k in range(K):
        z = 1.0 + np.arange(L)[None, :] * 1.0 + amp[None, :] * np.sin(2 * np.pi * t[k] + phase)
        frames[k, :, 0] = xs.ravel()
        frames[k, :, 1] = 0.55
        frames[k, :, 2] = z.ravel() + 4.0  # zoff 4
    u = _universe(frames)
    prof = q.SliceLayerProfile(u.atoms, spp, W, n_layers=L, z_offset=4.0)
    prof.run()
    r = prof.results
    assert r.layers_used == L and r.layer_coverage == 1.0
    np.testing.assert_allclose(r.zbar, 1.0 + np.arange(L), atol=2e-6)
    np.testing.assert_allclose(r.sigma, amp / np.sqrt(2), rtol=2e-4)
    assert r.summary["beta"] == pytest.approx(0.4, rel=1e-3)
    top = frames[:, :, 2].reshape(K, S, L)[:, :, -1] - 4.0
    np.testing.assert_allclose(r.surface, top, atol=1e-5)


def test_layer_count_is_reduced_until_slices_are_covered():
    # slice j holds 5 beads, except that every 4th slice holds 4 in every other frame
    W, S, K = 12.0, 12, 10
    frames = []
    for k in range(K):
        pts = []
        for j in range(S):
            n = 4 if (j % 4 == 0 and k % 2) else 5
            pts += [(j + 0.5, 0.55, 4.0 + i) for i in range(n)]
            pts += [(j + 0.5, 0.55, 100.0 + i) for i in range(5 - n)]  # parked far above, same slice
        frames.append(pts)
    frames = np.array(frames)
    prof = q.SliceLayerProfile(_universe(frames).atoms, 2, W, n_layers=5, z_offset=0.0)
    prof.run()
    assert prof.results.layers_used == 5  # the parked bead keeps 5 in the slice
    frames[1::2, ::15, 0] = 100.5 % W  # move some beads into another slice in odd frames
    prof = q.SliceLayerProfile(_universe(frames).atoms, 2, W, n_layers=5, z_offset=0.0)
    prof.run()
    assert prof.results.layers_used < 5
    assert prof.results.layer_coverage >= q.LAYER_COVERAGE


# ----------------------------------------------------------------------------- LAMMPS runs


@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    wd = tmp_path_factory.mktemp("q2d_tiny")
    sc = tiny()
    res = q.run(sc, workdir=wd)
    return sc, wd, res


def test_tiny_scene_runs_through_the_pipeline(tiny_run):
    sc, wd, res = tiny_run
    assert (wd / "quasi2d.dcd").exists() and not (wd / "quasi2d.dcd.part").exists()
    assert json.loads((wd / "result.json").read_text())["nbeads"] == 180
    s = res["surface"]
    assert s["n_slices"] == 60 and s["n_strobes"] == 4
    assert s["pattern"] in ("flat", "f/2", "f/4", "f", "disordered")
    assert s["lambda"] is None or 3.0 <= s["lambda"] <= 60.0
    assert res["steps"] == q.timing(sc).steps and res["geometry"] == "quasi2d"
    for key in ("beta", "lambda", "sigma", "zbar", "regime", "wall_seconds", "lammps_version"):
        assert key in res


def test_surface_is_the_topmost_bead_of_the_dumped_frames(tiny_run):
    sc, wd, res = tiny_run
    tm = q.timing(sc)
    u = q.open_dcd(wd / "quasi2d.dcd", tm.nbeads, sc.period / sc.samples_per_period)
    assert u.trajectory.n_frames == tm.n_samples
    zoff = math.ceil(sc.a) + 1.0
    h = q.load_surface(wd)["h"]
    for k in (0, tm.n_samples - 1):
        p = u.trajectory[k].positions.astype(float)
        direct = surface_heights(p[:, 0], p[:, 2] - zoff, sc.width, 60)
        ok = np.isfinite(direct)
        np.testing.assert_allclose(h[k][ok], direct[ok], atol=1e-5)


def test_settled_packing_has_no_overlaps_beyond_the_static_load(tiny_run):
    sc, wd, res = tiny_run
    ov = res["settled_overlap"]
    bound = 3.0 * (sc.N + 1) / sc.lammps.kn  # a column of N+1 beads' weight on one contact, x3
    assert 0.0 < ov["pair"] < bound and 0.0 <= ov["wall"] < bound
    assert ov["n_contacts"] >= sc.N * sc.width  # it is a packing, not a gas


@pytest.mark.parametrize("law", ["sin", "one_minus_cos"])
def test_a_resting_layer_follows_the_plate_law(tmp_path, law):
    """Gamma = 0.3 < 1: the bottom beads never leave the plate, so min z(t_k) = z_p(t_k) + 1/2 - overlap."""
    sc = tiny(N=2, width=12.0, a=0.3, transient=1, measure=2, samples_per_period=8, plate_law=law)
    q.simulate(sc, workdir=tmp_path)
    tm = q.timing(sc)
    u = q.open_dcd(tmp_path / "quasi2d.dcd", tm.nbeads, 1.0)
    zmin = np.array([ts.positions[:, 2].min() for ts in u.trajectory]) - (math.ceil(sc.a) + 1.0)
    zp, _ = sc.plate(tm.scene_time(tm.sample_steps()))
    dev = zmin - (zp + 0.5)
    assert np.all(dev < 0) and np.all(dev > -3.0 * (sc.N + 1) / sc.lammps.kn)


def test_failed_run_raises_naming_scene_and_step_and_leaves_no_result(tmp_path):
    # max_overlap above the static overlap at the peak plate push (refused before LAMMPS,
    # cell.check_stiffness) and far below the overlap of a collision at the plate speed
    sc = tiny(lammps={"kn": 1e4, "dt_fraction": 30, "max_overlap": 0.01})
    with pytest.raises(SimulationError) as ei:
        q.run(sc, workdir=tmp_path)
    msg = str(ei.value)
    assert sc.label in msg and "step" in msg and "halt" in msg.lower()
    assert not (tmp_path / "quasi2d.dcd").exists() and not (tmp_path / "result.json").exists()


# slow: 374 CPU s in a suite run under load (issue 37), the most of any test, against 13.6 CPU s
# alone: with more busy processes than cores its two MPICH ranks poll for each other.  The default suite still
# runs a cell on 2 ranks through the workflow (test_workflow_quasi2d.py); make test-slow runs this one.
@pytest.mark.slow
def test_two_mpi_ranks_run_the_same_cell(tmp_path):
    sc = tiny(transient=1, measure=1, lammps={"kn": 1e4, "dt_fraction": 30, "nprocs": 2})
    traj = q.simulate(sc, workdir=tmp_path)
    log = (tmp_path / "log.lammps").read_text()
    assert "2 MPI tasks" in log or "on 2 procs" in log
    assert traj.h.shape == (q.timing(sc).n_samples, 60)
    assert traj.extra["settled_overlap"]["pair"] < 3.0 * (sc.N + 1) / sc.lammps.kn


def test_mpi_launcher_default_and_override(monkeypatch):
    from analysis.lammps_env import lmp_executable, mpirun

    sc = tiny(lammps={"nprocs": 3})
    monkeypatch.delenv(q.LAUNCHER_ENV, raising=False)
    cmd = q.lmp_command(sc, "in.lmp", "log.lammps")
    assert cmd[:3] == [str(mpirun()), "-np", "3"] and cmd[3] == str(lmp_executable())
    monkeypatch.setenv(q.LAUNCHER_ENV, "srun --mpi=pmi2 -n {n}")
    assert q.lmp_command(sc, "in.lmp", "log.lammps")[:4] == ["srun", "--mpi=pmi2", "-n", "3"]


def test_roughness_at_rest_sets_the_flat_threshold_and_reanalysis_reproduces(tiny_run):
    sc, wd, res = tiny_run
    a_rest = res["rest_amplitude"]
    assert 0.0 < a_rest < 1.5  # grain-scale roughness of a settled packing, units d
    assert res["surface"]["flat_amplitude"] == pytest.approx(2.0 * a_rest)
    again = q.reanalyse(sc, wd)
    assert again["beta"] == res["beta"]
    assert json.dumps(again["surface"], sort_keys=True) == json.dumps(res["surface"], sort_keys=True)
    assert again["wall_seconds"] == res["wall_seconds"]


@pytest.mark.parametrize("s,ok", [
    ({"significant": True, "pattern": "f/2", "mode": 5}, True),
    ({"significant": True, "pattern": "disordered", "mode": 2}, True),
    ({"significant": False, "pattern": "f/2", "mode": 5}, False),
    ({"significant": True, "pattern": "flat", "mode": 5}, False),
    ({"significant": True, "pattern": "disordered", "mode": 1}, False),  # lambda = W: heap or tilt
])
def test_when_a_ripple_wavelength_counts_as_measured(s, ok):
    assert q.ripple_measured(s) is ok


def test_compare_reuses_a_result_only_for_the_same_scene(tmp_path, monkeypatch):
    calls = []

    def fake_run(scene, workdir=None, progress=False):
        calls.append(scene)
        return {"scene": scene.to_dict()}

    sc = tiny()
    path = tmp_path / "r.json"
    q._cached(path, lambda: fake_run(sc), sc)
    q._cached(path, lambda: fake_run(sc), sc)
    assert len(calls) == 1
    other_ref = sc.replace(reference={"regularization": "none"})  # not used by a LAMMPS scene
    q._cached(path, lambda: fake_run(other_ref), other_ref)
    assert len(calls) == 1
    hotter = sc.replace(e=0.7)
    q._cached(path, lambda: fake_run(hotter), hotter)
    assert len(calls) == 2
