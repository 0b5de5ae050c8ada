r"""The verdict rules of the 3D benchmark and dispersion (issue 33), committed before the first
cell ran.  Every later change is labelled post hoc in its commit and on docs/layer3d/detector.md.

The surface and its detector are :mod:`analysis.patterns.surface2d` and
:mod:`analysis.patterns.shells2d`; significance and agreement are :mod:`analysis.inference`'s
(one meaning of "agrees within 2 sigma" in the whole project).

**Settled** (:func:`settle`).  The run's stroboscopes are cut into blocks of ``BLOCK`` = 32
periods (4 detector windows), counted back from the last period (the last block ends with the
run; a remainder at the start is transient by construction).  Each block is analysed alone.
Going back from the last block, the *stable run* is the blocks whose pattern and temporal
period are the last block's and whose lambda agrees with the last block's
(:func:`analysis.inference.agree` at ``N_SIGMA`` = 2; two flat blocks agree).  The cell is
**settled** when the stable run holds at least ``SETTLE_BLOCKS`` = 3 blocks (96 periods): a
pattern that held its class, period and wavelength for 96 periods; it is **measured** on the
stable run alone (the detector on all of its periods: more windows, a smaller error), from
period ``settled_from`` on.  A cell that is not settled has no verdict ("not settled"), only
what its last block shows.  *Why*: Bizon et al.'s squares and stripes needed several hundred
periods to form; a rule on the stored fields (not on the elapsed time) says when they have,
and measures only that part.

**The same pattern** (:func:`same_pattern`): the class and the temporal period both equal the
paper's (``"alternating hexagons", "f/2"`` for case c/d).

**The same lambda** (:func:`same_lambda`): lambda +- its error (the detector's, with its dof)
agrees within ``N_SIGMA`` = 2 with the paper's L / n, whose error is the bin of its box,
(L / n^2) / sqrt(12) (a wavelength read as n whole wavelengths across the box: 2.8 d at n = 3,
1.8 d at n = 4, 1.2 d at n = 5 in 100 d; infinite dof).  In a 100 d box both are quantised in
the same way, so a sharp pattern agrees when it has the paper's n, and a pattern one shell away
(33.3 against 25 d, 25 against 20 d) differs.

**Case verdict** (:func:`case_verdict`), over the seeds of a case: ``not settled`` if a seed is
not settled; ``seeds differ`` if the seeds' (class, period) differ, or if their lambdas
scatter beyond their errors (Cochran's Q test of :func:`analysis.inference.pool`: a random-effects
pool of two seeds one shell apart has an error so large that it would agree with anything); else
their lambdas are pooled (:func:`analysis.inference.pool`) and the case is ``reproduced`` (same
pattern and same lambda), ``pattern, not lambda``, ``lambda, not pattern`` or ``different``.

**Friction control** (:func:`friction_verdict`): at case a with mu = 0, frictionless layers are
reported to give stripes only: ``stripes, as reported`` when the settled class is stripes
(any period), else ``not stripes``.

**Dispersion** (:func:`dispersion_verdict`): at Gamma = 3, lambda against f* with the
experimental relation lambda / H = 1.0 + 1.1 f*^(-1.32) (H = 5.42 d,
:mod:`analysis.cells.quasi2d.experiment`'s coefficients; taken as exact).  A point counts when it is
settled, a ripple (f/2 or f/4), and resolved: its error at most ``RESOLUTION`` = 5 % of lambda
(a sharp pattern's error is the bin, lambda / (sqrt(12) n): 5 % needs n >= 6, a box of at
least :func:`min_box` = 5.8 lambda).  Per point: ``agrees`` or ``differs`` (``N_SIGMA``);
overall (at least ``MIN_POINTS`` = 4 points): the ratios lambda / lambda_exp pooled over the
points, and the verdict ``on the experimental relation`` when the pooled ratio agrees with 1,
else ``below`` or ``above`` it by the pooled ratio.
"""

from __future__ import annotations

import math

import numpy as np

from analysis import inference
from analysis.patterns import shells2d
from analysis.cells.quasi2d import experiment

from . import benchmark

BLOCK = 32
SETTLE_BLOCKS = 3
N_SIGMA = 2.0
RESOLUTION = 0.05
MIN_POINTS = 4
QUANT = 1.0 / math.sqrt(12.0)
CASE_VERDICTS = ("reproduced", "pattern, not lambda", "lambda, not pattern", "different",
                 "seeds differ", "not settled")


def _dof(d) -> float:
    return math.inf if d is None else float(d)


# --------------------------------------------------------------------------- settling


def _summary(r: dict) -> dict:
    return {"pattern": r["pattern"], "period": r["period"], "lambda": r["lambda"],
            "lambda_err": r["lambda_err"], "dof": r["dof"], "shell": r["shell"]}


def _same_block(a: dict, b: dict) -> bool:
    if (a["pattern"], a["period"]) != (b["pattern"], b["period"]):
        return False
    if a["lambda"] is None or b["lambda"] is None:
        return a["lambda"] is None and b["lambda"] is None
    return inference.agree(a["lambda"], a["lambda_err"], _dof(a["dof"]),
                           b["lambda"], b["lambda_err"], _dof(b["dof"]), n_sigma=N_SIGMA)


def settle(h, spp: int, Lx: float, Ly: float, block: int = BLOCK,
           params: shells2d.Params | None = None, phases=None) -> dict:
    """The settling rule on a run's surface h[frame, iy, ix] (module docstring): the blocks'
    summaries, whether it is settled, from which period, and the detector on the stable run."""
    h = np.asarray(h, dtype=float)
    if not (isinstance(block, (int, np.integer)) and block >= 8 and block % 4 == 0):
        raise ValueError(f"bizon3d: block = {block!r} periods must be a multiple of 4, >= 8")
    if h.ndim != 3 or spp < 1:
        raise ValueError(f"bizon3d: h of shape {h.shape} with spp = {spp}: (frames, ny, nx), spp >= 1")
    K = h.shape[0] // spp
    n_blocks = K // block
    if n_blocks < 1:
        raise ValueError(f"bizon3d: {K} periods hold no block of {block}")
    start0 = K - n_blocks * block
    params = params or shells2d.Params()
    blocks = []
    for b in range(n_blocks):
        p0 = start0 + b * block
        r = shells2d.detect(h[p0 * spp:(p0 + block) * spp], spp, Lx, Ly, params, phases)
        blocks.append(dict(_summary(r), start=p0, end=p0 + block))
    last = blocks[-1]
    run = 1
    for b in reversed(blocks[:-1]):
        if not _same_block(b, last):
            break
        run += 1
    settled = run >= SETTLE_BLOCKS
    out = {"blocks": blocks, "block": block, "stable_blocks": run, "settled": settled,
           "settled_from": blocks[-run]["start"] if settled else None, "n_periods": K,
           "last_block": _summary(last)}
    if settled:
        p0 = blocks[-run]["start"]
        out["measured"] = shells2d.detect(h[p0 * spp:], spp, Lx, Ly, params, phases)
    return out


# --------------------------------------------------------------------------- benchmark


def paper_lambda_err(c: benchmark.Case, box: float = benchmark.BOX) -> float:
    """The bin of a wavelength read as n whole wavelengths across the box: (L / n^2) / sqrt(12)."""
    return box / c.n ** 2 * QUANT


def same_pattern(rec: dict, c: benchmark.Case) -> bool:
    return (rec.get("pattern"), rec.get("period")) == (c.pattern, c.period)


def lambda_agreement(lam: float, err: float, dof, c: benchmark.Case) -> inference.Agreement:
    return inference.agreement(lam, err, _dof(dof), c.wavelength, paper_lambda_err(c), math.inf,
                               n_sigma=N_SIGMA)


def same_lambda(lam, err, dof, c: benchmark.Case) -> bool:
    if lam is None or err is None:
        return False
    return lambda_agreement(lam, err, dof, c).agrees


def _measured(s: dict) -> dict:
    m = s["measured"]
    return {"pattern": m["pattern"], "period": m["period"], "lambda": m["lambda"],
            "lambda_err": m["lambda_err"], "dof": m["dof"], "shell": m["shell"]}


def case_verdict(settles: list[dict], c: benchmark.Case) -> dict:
    """One case's verdict over its seeds' :func:`settle` results (module docstring)."""
    if not settles:
        raise ValueError(f"bizon3d: case {c.name} has no seed")
    out = {"case": c.name, "paper": c.as_dict(), "n_seeds": len(settles)}
    if not all(s["settled"] for s in settles):
        out.update(verdict="not settled", seeds=[s["last_block"] for s in settles])
        return out
    seeds = [_measured(s) for s in settles]
    out["seeds"] = seeds
    kinds = {(r["pattern"], r["period"]) for r in seeds}
    if len(kinds) > 1:
        out["verdict"] = "seeds differ"
        return out
    pattern, period = kinds.pop()
    pat_ok = same_pattern(seeds[0], c)
    lam_ok, pooled = False, None
    if all(r["lambda"] is not None for r in seeds):
        p = inference.pool([r["lambda"] for r in seeds], [r["lambda_err"] for r in seeds],
                           [_dof(r["dof"]) for r in seeds])
        pooled = {"lambda": p.value, "lambda_err": p.err, "dof": p.dof, "method": p.method}
        if p.method == inference.POOL_RANDOM:  # the seeds' lambdas scatter beyond their errors
            out.update(verdict="seeds differ", pattern=pattern, period=period, pooled=pooled)
            return out
        lam_ok = bool(math.isfinite(p.err)) and same_lambda(p.value, p.err, p.dof, c)
    verdict = {(True, True): "reproduced", (True, False): "pattern, not lambda",
               (False, True): "lambda, not pattern", (False, False): "different"}[(pat_ok, lam_ok)]
    out.update(verdict=verdict, pattern=pattern, period=period, pooled=pooled,
               same_pattern=pat_ok, same_lambda=lam_ok)
    return out


def friction_verdict(s: dict) -> str:
    """The mu = 0 control at case a: stripes only, as reported for frictionless layers?"""
    if not s["settled"]:
        return "not settled"
    return "stripes, as reported" if s["measured"]["pattern"] == "stripes" else "not stripes"


# --------------------------------------------------------------------------- dispersion


def experimental_lambda(fstar: float, H: float = benchmark.H) -> float:
    """lambda of the experimental relation lambda / H = 1.0 + 1.1 f*^(-1.32)."""
    omega = 2.0 * math.pi * fstar / math.sqrt(H)
    return experiment.experimental_lambda(omega, H)


def min_box(lam: float, resolution: float = RESOLUTION) -> float:
    """The smallest box whose bin, lambda / (sqrt(12) n), is within ``resolution`` of lambda."""
    return lam / (resolution * math.sqrt(12.0))


def dispersion_point(fstar: float, s: dict, H: float = benchmark.H) -> dict:
    """One dispersion point from its :func:`settle` result."""
    lam_exp = experimental_lambda(fstar, H)
    out = {"fstar": fstar, "lambda_exp": lam_exp, "counts": False}
    if not s["settled"]:
        out["verdict"] = "not settled"
        return out
    m = _measured(s)
    out.update(m)
    if m["period"] not in ("f/2", "f/4") or m["lambda"] is None:
        out["verdict"] = "no ripple"
        return out
    if m["lambda_err"] > RESOLUTION * m["lambda"]:
        out["verdict"] = (f"unresolved: error {100 * m['lambda_err'] / m['lambda']:.1f} % > "
                          f"{100 * RESOLUTION:g} % (a box of at least "
                          f"{min_box(m['lambda']):.0f} d is needed)")
        return out
    a = inference.agreement(m["lambda"], m["lambda_err"], _dof(m["dof"]), lam_exp, 0.0, math.inf,
                            n_sigma=N_SIGMA)
    out.update(counts=True, ratio=m["lambda"] / lam_exp, ratio_err=m["lambda_err"] / lam_exp,
               verdict="agrees" if a.agrees else "differs", sigmas=a.sigmas)
    return out


def dispersion_verdict(points: list[dict]) -> dict:
    """The 3D dispersion against the experimental relation from :func:`dispersion_point`s."""
    use = [p for p in points if p["counts"]]
    out = {"n_points": len(points), "n_counted": len(use)}
    if len(use) < MIN_POINTS:
        out["verdict"] = f"too few points: {len(use)} resolved of the {MIN_POINTS} needed"
        return out
    p = inference.pool([q["ratio"] for q in use], [q["ratio_err"] for q in use],
                       [_dof(q["dof"]) for q in use])
    a = inference.agreement(p.value, p.err, p.dof, 1.0, 0.0, math.inf, n_sigma=N_SIGMA)
    out.update(ratio=p.value, ratio_err=p.err, dof=p.dof, method=p.method)
    out["verdict"] = ("on the experimental relation" if a.agrees else
                      ("below" if p.value < 1 else "above") + " the experimental relation")
    return out
