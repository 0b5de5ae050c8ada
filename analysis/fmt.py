"""Number and name formatting for figures, tables and pages: the one place for it.

Unicode throughout (± ω β σ λ e′, the minus sign −, superscript exponents).  Values with an error
follow the Particle Data Group rounding rule: the error keeps two significant digits when its three
leading digits are 100–354, one digit for 355–949, and 950–999 round up to 1000 (two digits); the
value is rounded to the same decimal place.  Very large or very small numbers get a common power
of ten, "(1.6 ± 0.7) × 10³²".  Missing numbers (None, NaN) print as "–", infinite ones as "∞".

No physics here and no I/O; every function is pure and returns a str.
"""
from __future__ import annotations

import math
import re

MINUS = "\u2212"
PM = "\u00b1"
DASH = "\u2013"
PRIME = "\u2032"
_SUP = str.maketrans("-0123456789", "\u207b\u2070\u00b9\u00b2\u00b3\u2074\u2075\u2076\u2077\u2078\u2079")

#: Outside [SCI_LOW, SCI_HIGH) in magnitude a number is printed with a power of ten.
SCI_LOW, SCI_HIGH = 1e-3, 1e5


def _finite(x) -> float | None:
    """float(x), or None for None, NaN, an empty string or a value that is not a number."""
    if x is None:
        return None
    try:
        v = float(x)
    except (TypeError, ValueError):
        return None
    return None if math.isnan(v) else v


def _minus(text: str) -> str:
    return text.replace("-", MINUS)


def superscript(n: int) -> str:
    """10 with exponent ``n`` as Unicode superscript digits: superscript(-3) == '⁻³'."""
    return str(int(n)).translate(_SUP)


def _exponent(x: float) -> int:
    return int(math.floor(math.log10(abs(x)))) if x else 0


def _with_unit(text: str, unit: str) -> str:
    if not unit:
        return text
    return f"{text} {unit}" if unit != "%" else f"{text} %"


def num(x, digits: int = 3, unit: str = "") -> str:
    """``x`` with ``digits`` significant digits, a Unicode minus and a power of ten when it is very
    large or very small: num(0.01432) == '0.0143', num(-2.5e-7) == '−2.50 × 10⁻⁷'."""
    v = _finite(x)
    if v is None:
        return DASH
    if math.isinf(v):
        return _with_unit(("" if v > 0 else MINUS) + "\u221e", unit)
    if v != 0 and not (SCI_LOW <= abs(v) < SCI_HIGH):
        ex = _exponent(v)
        mant = v / 10**ex
        if round(abs(mant), digits - 1) >= 10:  # 9.996 -> 10.0: carry into the exponent
            ex += 1
            mant = v / 10**ex
        return _with_unit(_minus(f"{mant:.{digits - 1}f}") + f" \u00d7 10{superscript(ex)}", unit)
    text = f"{v:.{digits}g}"
    if "e" in text:  # more integer digits than significant ones (100 at 2 digits): round, no exponent
        text = f"{round(v, digits - 1 - _exponent(v)):.0f}"
    return _with_unit(_minus(text), unit)


def _pdg_digits(err: float) -> tuple[float, int]:
    """(error rounded by the PDG rule, decimal places to keep); err > 0 and finite."""
    ex = _exponent(err)
    lead = int(round(err / 10 ** (ex - 2)))  # three leading digits, 100..1000
    if lead >= 1000:
        ex, lead = ex + 1, 100
    if lead <= 354:
        sig = 2
    elif lead <= 949:
        sig = 1
    else:
        sig, ex, lead = 2, ex + 1, 100
    places = sig - 1 - ex
    return round(err, places), places


def pm(x, err, unit: str = "", digits: int = 3) -> str:
    """'value ± error unit' with the digits the error warrants (PDG rule):
    pm(0.03803, 0.00031) == "0.03803 ± 0.00031", pm(170.3, 22.1, 'd') == '170 ± 22 d'.

    Without a usable error (None, NaN, inf, <= 0) it is ``num(x, digits)``; an infinite value
    prints as '∞'."""
    v, e = _finite(x), _finite(err)
    if v is None or math.isinf(v) or e is None or math.isinf(e) or e <= 0:
        return num(v, digits, unit) if v is not None else DASH
    scale = max(abs(v), e)
    if not (SCI_LOW <= scale < SCI_HIGH):
        ex = _exponent(scale)
        inner = pm(v / 10**ex, e / 10**ex)
        return _with_unit(f"({inner}) \u00d7 10{superscript(ex)}", unit)
    er, places = _pdg_digits(e)
    if places > 0:
        vt, et = f"{v:.{places}f}", f"{er:.{places}f}"
    else:
        q = 10 ** (-places)
        vt, et = f"{round(v / q) * q:.0f}", f"{round(er / q) * q:.0f}"
    if vt in ("-0", "-0.0") or re.fullmatch(r"-0\.0+", vt):
        vt = vt[1:]
    return _with_unit(f"{_minus(vt)} {PM} {et}", unit)


def signed(x, digits: int = 2) -> str:
    """A number with its sign always shown (z-scores): signed(0.47) == '+0.47'."""
    v = _finite(x)
    if v is None:
        return DASH
    return _minus(f"{v:+.{digits}f}")


def short(x) -> str:
    """A parameter value as a person writes it: at least one decimal ('2.0', '0.925', '10' for
    integers given as int)."""
    if isinstance(x, (int,)) and not isinstance(x, bool):
        return str(x)
    v = _finite(x)
    if v is None:
        return DASH
    text = repr(round(v, 10))
    return _minus(text)


def restitution(e, e_wall) -> str:
    """'e = e′ = 0.95', or 'e = 0.95, e′ = 0.9' when they differ."""
    if _finite(e) is not None and _finite(e_wall) is not None and float(e) == float(e_wall):
        return f"e = e{PRIME} = {short(float(e))}"
    return f"e = {short(e)}, e{PRIME} = {short(e_wall)}"


def scene_name(N=None, e=None, e_wall=None, omega=None, a=None) -> str:
    """A scene named by its physics: 'N = 10, e = e′ = 0.95, ω = 0.9, a = 2.0' (parts left out
    when None)."""
    parts = []
    if N is not None:
        parts.append(f"N = {int(N)}")
    if e is not None or e_wall is not None:
        parts.append(restitution(e, e_wall if e_wall is not None else e))
    if omega is not None:
        parts.append(f"\u03c9 = {short(omega)}")
    if a is not None:
        parts.append(f"a = {short(a)}")
    return ", ".join(parts)


_SLICE = re.compile(r"N~(?P<N>[^_]+)_e~(?P<e>[^_]+)_e_wall~(?P<e_wall>[^_]+)$")
_POINT = re.compile(r"omega~(?P<omega>[^_/]+)_a~(?P<a>[^_/]+)")


def slice_name(slice_id: str) -> str:
    """'N~10_e~0.95_e_wall~0.95' -> 'N = 10, e = e′ = 0.95' (the id itself if it does not parse)."""
    m = _SLICE.match(str(slice_id))
    if not m:
        return str(slice_id)
    return scene_name(int(m["N"]), float(m["e"]), float(m["e_wall"]))


def scene_id_name(scene_id: str) -> str:
    """A campaign scene id ('reference/N~10_e~0.95_e_wall~0.95/omega~0.9_a~2.0_seed~1') named by
    its physics and solver: 'N = 10, e = e′ = 0.95, ω = 0.9, a = 2.0 (reference)'."""
    text = str(scene_id)
    solver, _, rest = text.partition("/")
    sl, _, pt = rest.partition("/")
    m, p = _SLICE.match(sl), _POINT.match(pt)
    if not (m and p):
        return text
    extra = [x for x in pt.split("_") if "~" in x and not x.startswith(("omega~", "a~"))]
    name = scene_name(int(m["N"]), float(m["e"]), float(m["e_wall"]), float(p["omega"]), float(p["a"]))
    tail = ", ".join(x.replace("~", " = ") for x in extra)
    return f"{name}{', ' + tail if tail else ''} ({solver})"


def verdict_word(verdict: str) -> str:
    """'agrees' -> 'Agrees' (the words of analysis.verdicts)."""
    return str(verdict).capitalize()


#: the LAMMPS overlap guards (the ``fix halt`` ids of lammps_inputs/effects/) in words
GUARDS = {"plate_guard": "the bead–plate overlap guard", "pair_guard": "the bead–bead overlap guard"}
_HALT = re.compile(r"Fix halt condition for fix-id (\w+) met on step (\d+) with value ([-+0-9.eE]+)")


def failure(reason) -> str:
    """A failed run's reason as one plain line that fits a table cell: a LAMMPS overlap guard's
    halt reads "LAMMPS stopped by the bead–plate overlap guard at step 1153432 (overlap 0.20 d)"
    (the record keeps the raw message); any other reason is cut before its log pointer, with
    no "|" left to split a Markdown table."""
    text = " ".join(str(reason or "").split())
    m = _HALT.search(text)
    if m:
        guard = GUARDS.get(m.group(1), f"the guard {m.group(1)}")
        return f"LAMMPS stopped by {guard} at step {m.group(2)} (overlap {float(m.group(3)):.2f} d)"
    return text.split(" (log: ", 1)[0].replace("|", "/").strip() or "no reason recorded"


def pm_determined(x, err, max_rel: float, unit: str = "") -> str:
    """``pm(x, err)`` when the error is a measurement, else "x (error undetermined)": a peak fit
    that failed leaves an error of 10³–10⁵ times the value (or none), and that is no number to
    print.  ``max_rel``: the largest err/|x| that counts as determined (the study's rule)."""
    if x is None or not math.isfinite(float(x)):
        return DASH
    ok = err is not None and math.isfinite(float(err)) and float(err) < max_rel * abs(float(x))
    return pm(x, err, unit) if ok else _with_unit(num(x), unit) + " (error undetermined)"
