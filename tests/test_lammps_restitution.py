"""Two-body restitution in LAMMPS: a bead on a static plate and a bead pair, no gravity.

At dt = t_c/100 (lammps.dt_fraction = 100) the realized e and e' must be the
configured ones within 1e-3.  Where a collision starts within a time step shifts
the realized e a little (a discretization jitter of order dt), so each case is
repeated for several impact phases: the mean must be within 1e-3, and every
single collision must agree to 1e-8 with the driver's own model of the
discrete collision (``discrete_restitution``, which the a-priori dt check uses).
"""

import math

import numpy as np
import pytest

from analysis.lammps_driver import (PAIR, WALL, discrete_collision, discrete_restitution,
                                    setup, timing)
from analysis.scene import Scene

PHASES = 8


def _scene(normal, e, e_wall):
    return Scene.from_dict(dict(solver="lammps", N=6, a=0.0, omega=1.0, e=e, e_wall=e_wall,
                                transient=1, measure=1, effects=["plate", "normal"],
                                lammps={"normal": normal, "kn": 1e5, "dt_fraction": 100}))


def lammps_collisions(scene, tmp_path, kind, v_in=1.0, phases=PHASES):
    """Realized restitution of `phases` head-on collisions in LAMMPS (one per impact phase)."""
    tm = timing(scene)
    lmp = setup(scene, tmp_path, tm)
    dt = tm.dt
    zoff = math.ceil(scene.a) + 1.0
    try:
        keep = 1 if kind == "wall" else 2
        lmp.command(f"group gone id {keep + 1}:{scene.N}")
        lmp.command("delete_atoms group gone")
        n_run = int(3 * max(tm.tc_pair, tm.tc_wall) / dt) + 10
        out = []
        for p in (np.arange(phases) + 0.5) / phases:
            gap = float(v_in * dt * p)
            if kind == "wall":
                z1 = zoff + 0.5 + gap  # plate surface at zoff (a = 0)
                lmp.command(f"set atom 1 z {z1!r} vz {-v_in!r}")
            else:
                z1 = 20.0
                lmp.command(f"set atom 1 z {z1!r} vz {0.5 * v_in!r}")
                lmp.command(f"set atom 2 z {z1 + 1.0 + gap!r} vz {-0.5 * v_in!r}")
            lmp.command(f"run {n_run} post no")
            ids = np.array(lmp.numpy.extract_atom("id"))
            v = np.array(lmp.numpy.extract_atom("v")[:, 2])[np.argsort(ids)]  # by atom id
            out.append(v[0] / v_in if kind == "wall" else (v[1] - v[0]) / v_in)
            lmp.command(f"set atom 1 z {zoff + 10.0!r}")  # separate before the next shot
        return np.array(out), tm
    finally:
        lmp.close()


@pytest.mark.parametrize("normal", ["hooke", "hertz"])
@pytest.mark.parametrize("e", [0.95, 0.7])
@pytest.mark.parametrize("kind", ["pair", "wall"])
def test_two_body_restitution_at_dt_tc_over_100(normal, e, kind, tmp_path):
    e_pair, e_wall = (e, 0.9) if kind == "pair" else (0.9, e)
    scene = _scene(normal, e_pair, e_wall)
    got, tm = lammps_collisions(scene, tmp_path, kind)
    assert tm.tc / tm.dt >= 100.0  # dt never larger than t_c/100
    assert abs(got.mean() - e) < 1e-3, (got.mean(), e)
    m_eff, r_eff = PAIR if kind == "pair" else WALL
    model = [discrete_collision(normal, scene.lammps.kn, e, m_eff, r_eff, tm.dt, 1.0, p)[0]
             for p in (np.arange(PHASES) + 0.5) / PHASES]
    np.testing.assert_allclose(got, model, rtol=0, atol=1e-8)
    summary = discrete_restitution(normal, scene.lammps.kn, e, m_eff, r_eff, tm.dt, phases=PHASES)
    assert abs(summary["mean"] - got.mean()) < 1e-8


def test_restitution_test_can_fail(tmp_path):
    """At dt = t_c/3 the same measurement misses e by more than 1e-3."""
    scene = Scene.from_dict(dict(solver="lammps", N=6, a=0.0, omega=1.0, e=0.7, e_wall=0.9,
                                 transient=1, measure=1, effects=["plate", "normal"],
                                 lammps={"kn": 1e5, "dt_fraction": 3}))
    got, _ = lammps_collisions(scene, tmp_path, "pair")
    assert abs(got.mean() - 0.7) > 1e-3
