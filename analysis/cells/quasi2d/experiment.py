r"""What experiments on vibrated granular layers say, in this project's units (m = d = g = 1).

**Dispersion relation** (Umbanhowar & Swinney, *Physica A* 288 (2000) 344-362, "Wavelength
scaling and square/stripe and grain mobility transitions in vertically oscillated granular
layers", cited by Sano 2014 as Ref. [26]): for f/2 waves over a wide range of depths and
frequencies,

    lambda / H = EXP_A + EXP_B * (f sqrt(H / g)) ** (-EXP_EXPONENT),  EXP_A = 1.0, EXP_B = 1.1,
    EXP_EXPONENT = 1.32,

with f = omega / (2 pi) the drive frequency.  **H is N d** here (the layer depth as a number of
layers times the bead diameter, the "H ~ N d" of the issue), not the measured rest height of the
packing; :func:`experimental_lambda` takes H explicitly.  The coefficients are as issue 14 quotes
them: the project's search tools found neither the paper's text nor a review that prints them
(they found Melo, Umbanhowar & Swinney, PRL 72 (1994) 172, and Eggers & Riecke, PRE 59 (1999)
4476, which confirm the form lambda/H against f sqrt(H/g) but not the numbers), so they are
unverified here.  The relation was fitted to 3D layers of bronze or lead spheres in evacuated
containers; this cell is quasi-2D and in no gas.

**Onsets** (Melo, Umbanhowar & Swinney 1994-95; Shattuck et al. 1998): flat layers below
Gamma ~ 2.4-2.5, f/2 patterns (stripes or squares) above, f/4 patterns near Gamma ~ 5.7-6.
"""

from __future__ import annotations

import math

EXP_A = 1.0
EXP_B = 1.1
EXP_EXPONENT = 1.32
#: f/2 onset: flat below, f/2 above (range of Gamma quoted by experiments)
ONSET_F2 = (2.4, 2.5)
#: f/4 onset
ONSET_F4 = (5.7, 6.0)
#: a cell must hold at least this many experimental wavelengths to be called wide enough
MIN_WAVELENGTHS = 5


def drive_frequency(omega: float) -> float:
    """f = omega / (2 pi), in units sqrt(g/d)."""
    return omega / (2.0 * math.pi)


def reduced_frequency(omega: float, H: float) -> float:
    """f sqrt(H/g) with H in d (units m = d = g = 1)."""
    return drive_frequency(omega) * math.sqrt(H)


def experimental_lambda(omega: float, H: float) -> float:
    """lambda (units d) of the experimental relation at angular frequency omega and depth H (d).

    Raises ValueError naming the parameter for omega <= 0 or H <= 0.
    """
    if not omega > 0:
        raise ValueError(f"omega must be > 0 for the experimental relation, got {omega}")
    if not H > 0:
        raise ValueError(f"H (layer depth) must be > 0 for the experimental relation, got {H}")
    return H * (EXP_A + EXP_B * reduced_frequency(omega, H) ** (-EXP_EXPONENT))


def min_width(omega: float, H: float, wavelengths: int = MIN_WAVELENGTHS) -> float:
    """The narrowest cell (units d) that holds ``wavelengths`` experimental wavelengths."""
    return wavelengths * experimental_lambda(omega, H)
