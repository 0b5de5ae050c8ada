"""The soft contact under gravity and in a multi-contact column (measured, compared with exact results).

* A bead hitting a static plate under gravity: LAMMPS's realized e' equals the
  exact solution of the linear spring-dashpot under gravity (not the two-body e'):
  e'_eff = e' only for impact speeds v >> g t_c, it falls as v approaches g t_c,
  and a bead slower than ~0.15 g t_c never detaches (it rests).
* A touching column hitting the plate: with all contacts active at once the soft
  column loses far less energy than hard spheres colliding one pair at a time
  (the "detachment effect", Luding et al. 1994).  Physics to measure, not to hide.
"""

import math

import numpy as np
import pytest

from analysis.lammps_driver import (bounce_under_gravity, column_drop, exact_bounce_under_gravity,
                                    hard_sphere_column_drop)

KN = 1e5
TC_WALL = math.sqrt(math.pi**2 + math.log(0.95) ** 2) / math.sqrt(KN)


def test_restitution_under_gravity_is_the_exact_dashpot_one():
    speeds = np.array([1.0, 0.1, 0.03, 0.01, 0.004, 0.002, 0.001])  # v/(g t_c) = 101 .. 0.1
    got = bounce_under_gravity(speeds, kn=KN, e_wall=0.95)
    exact = [exact_bounce_under_gravity(v, KN, 0.95) for v in speeds]
    np.testing.assert_allclose(got, exact, atol=2e-3)  # O(dt) at dt = t_c/100
    assert got[0] == pytest.approx(0.95, abs=2e-3)  # fast impact: the two-body e'
    assert got[4] < 0.9  # v = 0.4 g t_c: far below e'
    assert got[-1] == 0.0 and exact[-1] == 0.0  # v = 0.1 g t_c: it rests on the plate


def test_exact_solution_limits():
    # no gravity effect at high speed, and the model is not trivially e
    assert exact_bounce_under_gravity(1e3, KN, 0.95) == pytest.approx(0.95, abs=1e-6)
    assert 0.5 < exact_bounce_under_gravity(0.2 * TC_WALL * 10, KN, 0.95) < 0.95


def test_single_bead_drop_is_two_body():
    v = column_drop(1, e=0.95, e_wall=0.9, kn=KN)
    assert v[0] == pytest.approx(0.9, abs=1e-3)
    assert hard_sphere_column_drop(1, 0.95, 0.9)[0] == pytest.approx(0.9)


@pytest.mark.parametrize("N", [2, 3, 5])
def test_detachment_effect(N):
    soft = column_drop(N, e=0.95, e_wall=0.95, kn=KN)
    hard = hard_sphere_column_drop(N, 0.95, 0.95)
    e_soft, e_hard = np.sum(soft**2) / N, np.sum(hard**2) / N
    # hard spheres one pair at a time dissipate much more than the soft column
    assert e_soft > e_hard + 0.1
    assert e_soft > 0.9  # the soft column leaves almost elastically
