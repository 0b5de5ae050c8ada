"""The LAMMPS plate moves exactly by the scene's plate law (position and velocity, to 1e-6).

LAMMPS has no output of a wall's position, so a probe measures it: bead 1 is
held still (no integrator) just inside the plate's expected position at a chosen
step (``run 0`` evaluates the forces there), the other beads are deleted, gravity is off, and the force the plate
exerts on it is read.  For hooke with damping coeff_restitution the bead-plate
force is F = kn*delta + eta*v_plate with delta = 1/2 - (z_bead - z_plate) and
eta = damp(e')*sqrt(m*kn) (m_eff = m = 1 for a wall).  With e' = 1 (eta = 0)
F gives the plate position; with e' < 1 and the position known, it gives the
plate velocity.  Both are compared with ``scene.plate(t)`` at t = (step -
plate_step0)*dt.
"""

import math

import numpy as np
import pytest

from analysis.lammps_driver import damping_prefactor, setup, timing
from analysis.scene import Scene

FRACTIONS = [0.0, 0.13, 0.25, 0.4, 0.5, 0.75, 0.9, 1.0, 2.37, 5.0]


def probe_plate(scene, tmp_path, fractions, expected_overlap=0.1, guard_overlaps=None):
    """Plate position and velocity as LAMMPS has them at t = f*T for f in fractions.

    With a list ``guard_overlaps``, the plate guard's overlap variable
    (effects/plate.lmp) at each probe is appended to it."""
    guard_overlaps = [] if guard_overlaps is None else guard_overlaps
    tm = timing(scene)
    lmp = setup(scene, tmp_path, tm)
    try:
        assert int(lmp.extract_global("ntimestep")) == tm.plate_step0  # beads start at t = 0
        lmp.command("unfix integrate")
        lmp.command(f"group others id 2:{scene.N}")
        lmp.command("delete_atoms group others")
        zoff = math.ceil(scene.a) + 1.0
        kn = scene.lammps.kn
        eta = damping_prefactor("hooke", scene.e_wall) * math.sqrt(kn)
        park = f"set atom 1 z {zoff + scene.a + 5.0!r}"  # above the plate's reach
        lmp.command(park)
        out = []
        for f in fractions:
            target = tm.plate_step0 + round(f * tm.steps_per_period)
            now = int(lmp.extract_global("ntimestep"))
            if target > now:
                lmp.command(f"run {target - now} post no")
            zp_expect, _ = scene.plate((target - tm.plate_step0) * tm.dt)
            zb = float(zoff + zp_expect + 0.5 - expected_overlap)  # probe centre, LAMMPS coordinates
            lmp.command(f"set atom 1 z {zb!r}")
            lmp.command("run 0 post no")  # forces of this step, with the probe in place
            assert int(lmp.extract_global("ntimestep")) == target
            fz = float(lmp.numpy.extract_atom("f")[0, 2])
            x = lmp.numpy.extract_atom("x")
            assert x[0, 2] == zb  # the probe did not move
            t = (target - tm.plate_step0) * tm.dt
            guard_overlaps.append(float(lmp.extract_variable("plate_overlap")))
            out.append((t, fz, zb - zoff, kn, eta))
            lmp.command(park)
        return out
    finally:
        lmp.close()


def _scene(plate_law, a=2.0, omega=0.9, e_wall=1.0):
    return Scene.from_dict(dict(solver="lammps", plate_law=plate_law, a=a, omega=omega,
                                e_wall=e_wall, N=6, transient=1, measure=1,
                                effects=["plate", "normal"],
                                lammps={"kn": 1e5, "max_overlap": 0.9}))


@pytest.mark.parametrize("plate_law", ["sin", "one_minus_cos"])
@pytest.mark.parametrize("a,omega", [(2.0, 0.9), (0.7, 1.3)])
def test_plate_position_is_the_plate_law(plate_law, a, omega, tmp_path):
    scene = _scene(plate_law, a, omega, e_wall=1.0)  # eta = 0: force = kn * overlap
    for t, fz, zb, kn, eta in probe_plate(scene, tmp_path, FRACTIONS):
        assert eta == 0.0
        delta = fz / kn
        z_lammps = zb - 0.5 + delta
        z_law, _ = scene.plate(t)
        assert abs(z_lammps - z_law) < 1e-6, (plate_law, t, z_lammps, z_law)


@pytest.mark.parametrize("plate_law", ["sin", "one_minus_cos"])
def test_plate_velocity_is_the_plate_law(plate_law, tmp_path):
    scene = _scene(plate_law, e_wall=0.5)
    for t, fz, zb, kn, eta in probe_plate(scene, tmp_path, FRACTIONS):
        z_law, v_law = scene.plate(t)
        delta = 0.5 - (zb - z_law)
        v_lammps = (fz - kn * delta) / eta
        assert abs(v_lammps - v_law) < 1e-6, (plate_law, t, v_lammps, v_law)


@pytest.mark.parametrize("plate_law", ["sin", "one_minus_cos"])
def test_plate_guard_measures_the_true_overlap(plate_law, tmp_path):
    """The guard's own formula (plate position from the step number) gives the probe's overlap."""
    scene = _scene(plate_law, a=2.0, omega=0.9, e_wall=1.0)
    seen = []
    for overlap in (0.1, 0.003):
        got = []
        probe_plate(scene, tmp_path, FRACTIONS, expected_overlap=overlap, guard_overlaps=got)
        assert len(got) == len(FRACTIONS)
        np.testing.assert_allclose(got, overlap, atol=1e-9, rtol=0)
        seen.append(got)
    assert not np.allclose(seen[0], seen[1])  # it follows the probe, not a constant


def test_the_probe_can_fail_a_wrong_law(tmp_path):
    """The same probe tells the two laws apart (the test above can fail)."""
    scene = _scene("sin", e_wall=1.0)
    other = _scene("one_minus_cos", e_wall=1.0)
    worst = 0.0
    for t, fz, zb, kn, _ in probe_plate(scene, tmp_path, [0.13, 0.4]):
        worst = max(worst, abs((zb - 0.5 + fz / kn) - other.plate(t)[0]))
    assert worst > 0.1


def test_beads_start_touching_the_plate_at_scene_time_zero(tmp_path):
    scene = _scene("sin")
    tm = timing(scene)
    lmp = setup(scene, tmp_path, tm)
    try:
        z = np.array(lmp.numpy.extract_atom("x")[:, 2]) - (math.ceil(scene.a) + 1.0)
        np.testing.assert_allclose(np.sort(z), np.arange(scene.N) + 0.5, atol=1e-12)
        v = lmp.numpy.extract_atom("v")
        assert np.all(v == 0.0)
    finally:
        lmp.close()
