"""The 3D layer's contact law against exact two-body results, through the real effect fragments.

* constant e (``damping coeff_restitution``) and the speed-dependent ``impact_law``
  (``damping viscoelastic`` with the calibration of :mod:`analysis.cells.layer3d.contact`):
  LAMMPS's realized restitution of head-on bead-bead and bead-plate collisions against the exact
  solution of the same force law (``contact.e_of_v``), at several impact speeds;
* the calibration itself: e(v = 1) = e_ref, e rising towards 1 as v → 0, and the one-parameter
  scaling (the same e(v) at every stiffness);
* friction: a sphere on an incline rolls without slipping with acceleration (5/7) g sin θ while
  tan θ < (7/2) μ, and slides with g (sin θ − μ cos θ) beyond (Coulomb friction + rotation).
"""

import math

import numpy as np
import pytest

from analysis.cells.layer3d import contact
from analysis.lammps_env import lammps

FRAGMENTS = __import__("pathlib").Path(__file__).resolve().parents[1] / "lammps_inputs" / "effects"


def _instance(kn, e, e_wall, impact_c=None, friction_mu=None):
    lmp = lammps()
    cmds = ["units lj", "atom_style sphere", "atom_modify map array", "boundary f f f",
            "region box block -20 20 -20 20 0 40 units box", "create_box 1 box",
            f"variable kn index {kn!r}", f"variable e index {e!r}", f"variable e_wall index {e_wall!r}",
            "variable normal index hooke", "variable check_every index 1",
            "variable max_overlap index 0.5", "comm_modify vel yes"]
    if friction_mu is not None:
        cmds += [f"variable friction_mu index {friction_mu!r}", f"include {FRAGMENTS}/friction.lmp"]
    if impact_c is not None:
        cmds += [f"variable impact_law_c index {impact_c!r}", f"include {FRAGMENTS}/impact_law.lmp"]
    cmds += [f"include {FRAGMENTS}/normal.lmp"]
    for cmd in cmds:
        lmp.command(cmd)
    return lmp


def _dt(kn):
    return (math.pi / math.sqrt(kn / 0.5)) / 200.0


def pair_restitution(v, kn=1e4, e=0.7, impact_c=None):
    lmp = _instance(kn, e, e, impact_c)
    try:
        lmp.command("create_atoms 1 single 0 0 10 units box")
        lmp.command("create_atoms 1 single 0 0 11.0001 units box")
        lmp.command(f"set group all diameter 1.0")
        lmp.command(f"set group all density {6 / math.pi!r}")
        lmp.command(f"velocity all set 0 0 0 units box")
        lmp.command(f"set atom 1 vz {0.5 * v!r}")
        lmp.command(f"set atom 2 vz {-0.5 * v!r}")
        lmp.command("fix integrate all nve/sphere")
        lmp.command(f"timestep {_dt(kn)!r}")
        lmp.command(f"run {int((0.0001 / v + 3 * math.pi / math.sqrt(kn / 0.5)) / _dt(kn)) + 20} post no")
        vz = np.array(lmp.numpy.extract_atom("v")[:, 2])
        return float((vz[1] - vz[0]) / v)
    finally:
        lmp.close()


def wall_restitution(v, kn=1e4, e_wall=0.7, impact_c=None):
    lmp = _instance(kn, e_wall, e_wall, impact_c)
    try:
        lmp.command("create_atoms 1 single 0 0 10.5001 units box")
        lmp.command("set group all diameter 1.0")
        lmp.command(f"set group all density {6 / math.pi!r}")
        lmp.command(f"velocity all set 0 0 {-v!r} units box")
        lmp.command("fix plate all wall/gran granular ${normal} ${kn} ${contact_coeff_wall} tangential "
                    "${contact_tangential} ${contact_rolling} damping ${contact_damping} zplane 10.0 NULL")
        lmp.command("fix integrate all nve/sphere")
        lmp.command(f"timestep {_dt(kn)!r}")
        lmp.command(f"run {int((0.0001 / v + 3 * math.pi / math.sqrt(kn)) / _dt(kn)) + 20} post no")
        return float(np.array(lmp.numpy.extract_atom("v")[:, 2])[0] / v)
    finally:
        lmp.close()


# ---------------------------------------------------------------- calibration (no LAMMPS)


def test_calibration_hits_e_ref_and_rises_to_one():
    c = contact.c_for(0.7)
    assert contact.e_of_v(1.0, c) == pytest.approx(0.7, abs=1e-9)
    es = [contact.e_of_v(v, c) for v in (1e-4, 0.1, 0.3, 1.0, 3.0)]
    assert all(a > b for a, b in zip(es, es[1:]))  # falls with speed
    assert es[0] > 0.99  # and tends to 1 as v -> 0 (1 - e ∝ v^(1/2))
    # weak damping: 1 - e ∝ c, so ∝ v^(1/2)
    r = (1 - contact.e_of_v(1e-6, c)) / (1 - contact.e_of_v(1e-4, c))
    assert r == pytest.approx(0.1, rel=0.01)


@pytest.mark.parametrize("e_ref", [0.5, 0.7, 0.9])
def test_c_for_inverts_e_of_c(e_ref):
    assert contact.e_of_c(contact.c_for(e_ref)) == pytest.approx(e_ref, abs=1e-10)


def test_c_for_refuses_impossible_e():
    for bad in (0.0, 1.0, 1.5, -0.1):
        with pytest.raises(ValueError):
            contact.c_for(bad)


def test_benchmark_law():
    assert contact.e_bizon(1.0) == 0.7 and contact.e_bizon(3.0) == 0.7
    assert contact.e_bizon(0.0) == 1.0
    assert contact.e_bizon(0.5) == pytest.approx(1 - 0.3 * 0.5 ** 0.75)
    assert contact.e_bizon(0.999999) == pytest.approx(0.7, abs=1e-6)  # continuous at v = 1


def test_comparison_table_is_the_two_laws():
    rows = contact.comparison_table()
    one = [r for r in rows if r["v"] == 1.0][0]
    assert one["diff_impact_law"] == pytest.approx(0.0, abs=1e-9)
    slow = rows[0]
    # below sqrt(g d) the speed-dependent law is far closer to the benchmark than a constant e
    assert abs(slow["diff_impact_law"]) < 0.5 * abs(slow["diff_constant"])


def test_eta0_scales_so_that_e_of_v_is_stiffness_free():
    c = contact.c_for(0.7)
    for kn in (1e3, 1e4, 1e6):
        assert contact.eta0(c, kn, **contact.PAIR) == pytest.approx(
            contact.eta0(c, 1e4, **contact.PAIR) * (kn / 1e4) ** 0.75)


# ---------------------------------------------------------------- LAMMPS two-body collisions


@pytest.mark.parametrize("v", [0.1, 1.0, 3.0])
def test_lammps_pair_impact_law_is_the_exact_law(v):
    c = contact.c_for(0.7)
    assert pair_restitution(v, impact_c=c) == pytest.approx(contact.e_of_v(v, c), abs=3e-3)


@pytest.mark.parametrize("v", [0.1, 1.0, 3.0])
def test_lammps_wall_impact_law_is_the_exact_law(v):
    c = contact.c_for(0.7)
    assert wall_restitution(v, impact_c=c) == pytest.approx(contact.e_of_v(v, c), abs=3e-3)


@pytest.mark.parametrize("v", [0.1, 3.0])
def test_lammps_constant_e_stays_constant(v):
    assert pair_restitution(v) == pytest.approx(0.7, abs=3e-3)
    assert wall_restitution(v) == pytest.approx(0.7, abs=3e-3)


def test_lammps_impact_law_at_other_stiffness():
    c = contact.c_for(0.7)
    assert pair_restitution(1.0, kn=1e5, impact_c=c) == pytest.approx(0.7, abs=3e-3)


# ---------------------------------------------------------------- friction: the incline


def incline_acceleration(theta_deg, mu, kn=1e4):
    """Acceleration along an incline of a sphere released at rest on it (gravity tilted)."""
    lmp = _instance(kn, 0.7, 0.7, friction_mu=mu)
    th = math.radians(theta_deg)
    try:
        lmp.command("create_atoms 1 single 0 0 10.4999 units box")
        lmp.command("set group all diameter 1.0")
        lmp.command(f"set group all density {6 / math.pi!r}")
        lmp.command("velocity all set 0 0 0 units box")
        lmp.command("fix plane all wall/gran granular ${normal} ${kn} ${contact_coeff_wall} tangential "
                    "${contact_tangential} ${contact_rolling} damping ${contact_damping} zplane 10.0 NULL")
        lmp.command(f"fix g all gravity 1.0 vector {math.sin(th)!r} 0.0 {-math.cos(th)!r}")
        lmp.command("fix integrate all nve/sphere")
        lmp.command(f"timestep {_dt(kn)!r}")
        lmp.command("run 2000 post no")  # the normal contact settles, the tangential spring loads
        v1 = float(lmp.numpy.extract_atom("v")[0, 0])
        t = 4000 * _dt(kn)
        lmp.command("run 4000 post no")
        v2 = float(lmp.numpy.extract_atom("v")[0, 0])
        return (v2 - v1) / t
    finally:
        lmp.close()


@pytest.mark.parametrize("theta,mu", [(10.0, 0.5), (25.0, 0.5)])
def test_rolls_without_slipping_below_the_friction_limit(theta, mu):
    assert math.tan(math.radians(theta)) < 3.5 * mu
    assert incline_acceleration(theta, mu) == pytest.approx(5 / 7 * math.sin(math.radians(theta)),
                                                            rel=0.01)


@pytest.mark.parametrize("theta,mu", [(30.0, 0.1), (45.0, 0.2)])
def test_slides_with_coulomb_friction_above_it(theta, mu):
    th = math.radians(theta)
    assert math.tan(th) > 3.5 * mu
    assert incline_acceleration(theta, mu) == pytest.approx(math.sin(th) - mu * math.cos(th), rel=0.01)


# ---------------------------------------------------------------- friction: oblique impacts


def oblique_wall_impact(vn, vt, mu=0.5, kn=1e4, impact_c=None):
    """(Δv_t, u_t after / u_t before): a sphere hits the plate with normal speed vn and tangential
    speed vt (no spin); u_t = v_x − R ω_y is the contact point's tangential velocity."""
    lmp = _instance(kn, 0.7, 0.7, impact_c, friction_mu=mu)
    try:
        lmp.command("create_atoms 1 single 0 0 10.5001 units box")
        lmp.command("set group all diameter 1.0")
        lmp.command(f"set group all density {6 / math.pi!r}")
        lmp.command(f"velocity all set {vt!r} 0 {-vn!r} units box")
        lmp.command("fix plate all wall/gran granular ${normal} ${kn} ${contact_coeff_wall} tangential "
                    "${contact_tangential} ${contact_rolling} damping ${contact_damping} zplane 10.0 NULL")
        lmp.command("fix integrate all nve/sphere")
        lmp.command(f"timestep {_dt(kn)!r}")
        lmp.command(f"run {int((0.0001 / vn + 3 * math.pi / math.sqrt(kn)) / _dt(kn)) + 20} post no")
        v = np.array(lmp.numpy.extract_atom("v")[0])
        w = np.array(lmp.numpy.extract_atom("omega")[0])
        return float(v[0] - vt), float((v[0] - 0.5 * w[1]) / vt), float(v[2] / vn)
    finally:
        lmp.close()


def normal_force_impulse(vn, e=0.7, kn=1e4, m=1.0):
    """∫|F_n| dt of the linear spring-dashpot with LAMMPS's coeff_restitution damping (exact ODE).

    The hard-sphere value is (1 + e) m v_n; the soft contact's is larger by the dashpot's
    attractive tail at the end of the contact, which LAMMPS's Coulomb limit μ|F_n| counts."""
    from scipy.integrate import solve_ivp

    from analysis.lammps_timing import damping_prefactor

    eta = damping_prefactor("hooke", e) * math.sqrt(m * kn)

    def rhs(_t, y):
        x, u, imp = y
        return [u, (-kn * x - eta * u) / m, abs(kn * x + eta * u)]

    def out(_t, y):
        return y[0]

    out.terminal, out.direction = True, -1
    sol = solve_ivp(rhs, (0, 1.0), [1e-12, vn, 0.0], events=out, rtol=1e-10, atol=1e-14,
                    max_step=1e-4)
    return float(sol.y_events[0][0][2])


def test_sliding_impact_is_coulomb():
    """Sliding throughout: the tangential impulse is μ times the normal force's, ∫μ|F_n| dt
    ((1 + e) m v_n for hard spheres; 2 % more for this soft contact: its dashpot's tail)."""
    dvt, _, e = oblique_wall_impact(vn=1.0, vt=5.0, mu=0.2)
    assert e == pytest.approx(0.7, abs=3e-3)
    assert dvt == pytest.approx(-0.2 * normal_force_impulse(1.0), rel=3e-3)
    assert normal_force_impulse(1.0) == pytest.approx(1.7, rel=0.03)


def test_sticking_impact_reverses_less_than_elastically():
    """A nearly normal impact sticks; the contact point's tangential velocity comes back reduced
    (Bizon's model: reversed with factor 0.35; measured here and stated on docs/layer3d/cell.md)."""
    _, beta_t, _ = oblique_wall_impact(vn=1.0, vt=0.05, mu=0.5)
    assert -1.0 < beta_t < 0.0  # reversed (rolling back), and by less than an elastic contact


def test_docs_table_is_the_computed_one():
    page = (FRAGMENTS.parents[1] / "docs" / "layer3d" / "cell.md").read_text()
    block = page.split("<!-- layer3d-contact:begin -->\n")[1].split("\n<!-- layer3d-contact:end -->")[0]
    assert block == contact.table_markdown()
