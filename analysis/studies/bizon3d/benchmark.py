r"""Bizon, Shattuck, Swift, McCormick & Swinney, PRL 80, 57 (1998), Fig. 1, in project units.

The benchmark of issue 33: a 100 d x 100 d box of 60 000 beads, N/L^2 = 6.0 d^-2, so
H = 5.42 d (the packed depth at volume fraction 0.58: 6 pi/6 d^3 per d^2 / 0.58); polydispersity
1 %; e = 0.7 above sqrt(g d), rising to 1 below; mu = 0.5, the same at the walls.  The reduced
frequency is f* = f sqrt(H / g); in units m = d = g = 1, omega = 2 pi f* / sqrt(H) and the plate
amplitude a = Gamma / omega^2.  lambda is read from the published panels in a 100 d box, where
only 100 d / n can appear: ``n`` wavelengths across the box.

:func:`case` computes omega and a from (Gamma, f*, H); tests/test_bizon3d_rules.py checks them
against the table typed in issue 33.  :func:`table_markdown` is the table the docs page shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

BOX = 100.0
N_BEADS = 60_000
BEADS_PER_AREA = 6.0
PACKING = 0.58
POLYDISPERSITY = 0.01
E_HIGH = 0.7
MU = 0.5
#: the packed depth as issue 33 quotes it (BEADS_PER_AREA beads of volume pi/6 per d^2 at volume
#: fraction PACKING is 5.417 d: the same to the digits quoted); f*, omega and a use this value
H = 5.42


@dataclass(frozen=True)
class Case:
    """One panel of Bizon et al.'s Fig. 1: drive, pattern, temporal period, n wavelengths in
    the 100 d box."""

    name: str
    gamma: float
    fstar: float
    pattern: str
    period: str
    n: int

    @property
    def omega(self) -> float:
        return 2.0 * math.pi * self.fstar / math.sqrt(H)

    @property
    def amplitude(self) -> float:
        return self.gamma / self.omega ** 2

    @property
    def wavelength(self) -> float:
        return BOX / self.n

    def as_dict(self) -> dict:
        return {"case": self.name, "gamma": self.gamma, "fstar": self.fstar, "omega": self.omega,
                "a": self.amplitude, "pattern": self.pattern, "period": self.period,
                "n": self.n, "lambda": self.wavelength}


CASES = (
    Case("a", 3.0, 0.27, "squares", "f/2", 3),
    Case("b", 3.0, 0.44, "stripes", "f/2", 5),
    Case("c/d", 4.0, 0.38, "alternating hexagons", "f/2", 4),
    Case("f", 5.79, 0.47, "squares", "f/4", 3),
    Case("g", 6.0, 0.84, "stripes", "f/4", 5),
)


def case(name: str) -> Case:
    for c in CASES:
        if c.name == name:
            return c
    raise KeyError(f"bizon3d: no benchmark case {name!r}; the cases are "
                   f"{', '.join(c.name for c in CASES)}")


def table_markdown() -> str:
    """The benchmark's table in project units (the docs page shows exactly this)."""
    rows = ["| case | Γ | f* | ω | a (d) | pattern | λ (d) |", "|---|---|---|---|---|---|---|"]
    for c in CASES:
        rows.append(f"| {c.name} | {c.gamma:g} | {c.fstar:.2f} | {c.omega:.4f} | "
                    f"{c.amplitude:.3f} | {c.pattern}, {c.period} | {c.wavelength:.3g} |")
    return "\n".join(rows)
