r"""The contact law of the 3D layer, and how close it comes to the benchmark's.

Bizon, Shattuck, Swift, McCormick & Swinney (PRL 80, 57, 1998) used an event-driven model with
a normal restitution that depends on the normal impact speed v (units √(g d)):

    e_B(v) = 1 - 0.3 v^(3/4)   for v < 1,        e_B(v) = 0.7   for v ≥ 1,

Coulomb friction μ = 0.5 and a tangential restitution of 0.35 for rolling (sticking) contacts,
the same at the walls.  LAMMPS has no such law.  Two stand-ins are available here:

* ``constant``: ``damping coeff_restitution``, e = e_ref at every speed (the project's default
  elsewhere);
* ``impact_law`` (the effect of that name): the linear spring with LAMMPS's ``damping
  viscoelastic``, F = -k_n δ - η₀ m_eff a δ̇ with a = √(R_eff δ) the contact radius.  Scaled by the
  contact's frequency ω₀ = √(k_n/m_eff), δ = (v/ω₀) X, t = τ/ω₀, it reads

      X'' = -X - c √X X',     c = η₀ √(R_eff v) ω₀^(-3/2),

  so e depends on c alone, 1 - e ∝ c ∝ v^(1/2) for weak damping: e rises towards 1 at small
  speeds, as the benchmark's does (there with v^(3/4)).  :func:`c_for` solves e(c) = e_ref at
  v = 1; :func:`eta0` turns c into the η₀ of a pair (m_eff = 1/2, R_eff = 1/4) or of the plate
  (m_eff = 1, R_eff = 1/2) at a given k_n: one law for every stiffness.

:func:`e_of_v` integrates the two-body equation exactly (it is the force LAMMPS applies);
``tests/test_layer3d_contact.py`` checks it against LAMMPS two-body collisions, and
:func:`comparison_table` is the table on docs/layer3d/cell.md: e(v) of both stand-ins against
e_B(v).
"""

from __future__ import annotations

import math
from functools import lru_cache

import numpy as np

#: the benchmark law's parameters (Bizon et al. 1998)
BIZON_E_FAST = 0.7
BIZON_SLOPE = 0.3
BIZON_EXPONENT = 0.75
#: the speeds at which the stand-ins are compared with the benchmark law (units √(g d))
SPEEDS = (0.03, 0.1, 0.3, 1.0, 2.0, 4.0)

PAIR = {"m_eff": 0.5, "r_eff": 0.25}
WALL = {"m_eff": 1.0, "r_eff": 0.5}


def e_bizon(v: float) -> float:
    """The benchmark's normal restitution at normal impact speed v (units √(g d))."""
    v = abs(float(v))
    return BIZON_E_FAST if v >= 1.0 else 1.0 - BIZON_SLOPE * v ** BIZON_EXPONENT


@lru_cache(maxsize=256)
def e_of_c(c: float) -> float:
    """Restitution of the scaled viscoelastic contact X'' = -X - c √X X' (X(0) = 0, X'(0) = 1)."""
    from scipy.integrate import solve_ivp

    if c == 0.0:
        return 1.0

    def rhs(_t, y):
        x, u = y
        return [u, -x - c * math.sqrt(max(x, 0.0)) * u]

    def out(_t, y):
        return y[0]

    out.terminal, out.direction = True, -1
    sol = solve_ivp(rhs, (0.0, 20.0), [1e-12, 1.0], events=out, rtol=1e-11, atol=1e-13,
                    max_step=1e-2)
    if not sol.t_events[0].size:
        return 0.0  # overdamped: the beads never separate with a positive speed
    return float(-sol.y_events[0][0][1])


def c_for(e_ref: float) -> float:
    """The scaled damping c with e(c) = e_ref (bisection; e falls monotonically with c)."""
    if not 0.0 < e_ref < 1.0:
        raise ValueError(f"e_ref must be in (0, 1), got {e_ref}")
    lo, hi = 0.0, 1.0
    while e_of_c(hi) > e_ref:
        hi *= 2.0
        if hi > 1e4:
            raise ValueError(f"no damping gives e = {e_ref}")
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if e_of_c(round(mid, 15)) > e_ref:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi)


def eta0(c: float, kn: float, m_eff: float, r_eff: float, v_ref: float = 1.0) -> float:
    """LAMMPS's η₀ of ``damping viscoelastic`` for scaled damping c at stiffness kn."""
    w0 = math.sqrt(kn / m_eff)
    return c * w0 ** 1.5 / math.sqrt(r_eff * v_ref)


def e_of_v(v: float, c: float) -> float:
    """Restitution at impact speed v of the law calibrated to scaled damping c at v = 1."""
    return e_of_c(round(c * math.sqrt(abs(v)), 15))


def comparison_table(e_ref: float = BIZON_E_FAST, speeds=SPEEDS) -> list[dict]:
    """e(v) of the two stand-ins against the benchmark law, one row per speed."""
    c = c_for(e_ref)
    rows = []
    for v in speeds:
        eb = e_bizon(v)
        ev = e_of_v(v, c)
        rows.append({"v": v, "e_bizon": eb, "e_impact_law": ev, "e_constant": e_ref,
                     "diff_impact_law": ev - eb, "diff_constant": e_ref - eb})
    return rows


def lammps_coefficients(e_ref: float, kn: float) -> dict[str, float]:
    """The index variables of effects/impact_law.lmp for e_ref at stiffness kn."""
    c = c_for(e_ref)
    return {"impact_law_c": c, "pair_eta0": eta0(c, kn, **PAIR), "wall_eta0": eta0(c, kn, **WALL)}


def max_abs_difference(rows: list[dict], key: str) -> float:
    return float(np.max(np.abs([r[key] for r in rows])))


def table_markdown(e_ref: float = BIZON_E_FAST) -> str:
    """The e(v) table of docs/layer3d/cell.md (its block is checked against this by the tests)."""
    lines = ["| v / √(g d) | Bizon et al. | impact_law (this project) | constant e |",
             "|---:|---:|---:|---:|"]
    for r in comparison_table(e_ref):
        lines.append(f"| {r['v']:.2f} | {r['e_bizon']:.3f} | {r['e_impact_law']:.3f} | "
                     f"{r['e_constant']:.3f} |")
    return "\n".join(lines)
