r"""The statistical rules of every verdict: significance, agreement, pooling over seeds (issue 31).

One module, used by every study, so that one "β > 2σ" or "agrees within 2σ" means one thing
everywhere.  A leaf: it imports nothing of the project.

What an error means here
------------------------
Every error passed in or handed back is a **published error** with its **degrees of freedom**:
a standard error s times :func:`t_factor` (dof), so that its 1σ interval covers 68.27 % (the
project's convention since issue 25, :mod:`analysis.stats`).  dof = inf is a Gaussian error (a
published error equal to the standard error).  Every result object carries its dof, so the next
rule that uses the error can use the right Student-t.

The rules
---------
* :func:`significant` — ``value > n_sigma σ``: above :func:`k_sigma` (n_sigma, dof) published
  errors (2.19 for n_sigma = 2 and 9 dof), a one-sided test whose false-positive rate is a
  Gaussian n_sigma's (2.28 % for 2σ).  Significantly negative is ``significant(-value, ...)``.
* :func:`agreement` / :func:`agree` — a and b agree within n_sigma when
  |a − b| ≤ t_{ν}(Φ(n_sigma)) √(s_a² + s_b²), s the standard errors and ν the Welch–Satterthwaite
  degrees of freedom (s_a² + s_b²)² / (s_a⁴/ν_a + s_b⁴/ν_b); the two-sided test covers what a
  Gaussian n_sigma interval covers (95.45 % for 2σ).  Welch's approximation is a little liberal
  where one side has a single dof (a mean of 2 seeds against a 9-dof value: 66.3 % for 1σ).
* :func:`pool` — one value from the seeds of one point:

  - **inverse-variance mean** (``method = "inverse-variance"``) where the seeds agree by Cochran's
    Q test at :data:`HETEROGENEITY_ALPHA` (p ≥ α): m = Σ a_i x_i, a_i = w_i / Σ w_j,
    w_i = 1/s_i²; standard error √(M / Σ w_i) with Meier's (1953) first-order factor for weights
    estimated from errors of ν_i dof, M = 1 + 4 Σ a_i (1 − a_i) / ν_i (1 for Gaussian errors:
    without it the "1σ" covered 60 % at n = 10 seeds of 9 dof) and the smallest of the seeds' dof
    (Hsu's bound; Welch–Satterthwaite assumes known weights and covered 65 % at n = 10, 9 dof).
    Simulated coverage of the 1σ interval at n = 2, 3, 5, 10 seeds of 9 dof: 68.1, 69.6, 68.3,
    66.8 % (4000 trials each); with seeds of only 4 dof it falls to 62 % at n = 10;
  - **random-effects mean** (``"random-effects"``) where they scatter more than their errors
    (p < α): DerSimonian–Laird between-seed variance τ², weights w*_i = 1/(s_i² + τ²), and the
    Hartung–Knapp standard error √(Σ w*_i (x_i − m)² / ((n − 1) Σ w*_i)) with Student-t of
    n − 1 dof (exact for known weights; with τ estimated it covers 67–69 % at τ = 3σ and
    66–67 % at τ = σ for Gaussian seed errors, 65.5–68 % and 65–66 % for seed errors of 9 dof);
  - **the seeds' spread** (``"spread"``) where a seed has no error (None, NaN or 0): the plain mean
    with std/√n and n − 1 dof;
  - one seed (``"single"``) passes through with its own error and dof.

  The choice between the first two by a test costs coverage where the test has little power:
  under homogeneous seeds the whole rule over-covers a little (≈ 70–72 % at n = 2–3: the
  random-effects interval of the few rejected points is wide), and at a between-seed scatter
  comparable to the seeds' errors it under-covers (≈ 59–63 % at τ = σ, n = 2–10), because Q
  rarely rejects there.  tests/test_inference.py states each number it checks.

  The old rule mean ± √(s² + ⟨σ²⟩) counted each seed's noise twice (s contains it) and did not
  shrink with the number of seeds: its "1σ" covered 92 % at n = 2 and ~100 % at n = 10
  (tests/test_inference.py measures both).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

#: The coverage of a Gaussian 1-sigma interval, 2 Phi(1) - 1 = 68.27 %.
ONE_SIGMA = math.erf(1.0 / math.sqrt(2.0))
#: Cochran's Q test: the seeds scatter more than their errors when p < HETEROGENEITY_ALPHA.
HETEROGENEITY_ALPHA = 0.05

POOL_SINGLE = "single"
POOL_FIXED = "inverse-variance"
POOL_RANDOM = "random-effects"
POOL_SPREAD = "spread"


# --------------------------------------------------------------------------- Student's t


def _check_dof(dof) -> float:
    d = float(dof)
    if not d > 0:  # also NaN
        raise ValueError(f"degrees of freedom must be positive, got {dof}")
    return d


@lru_cache(maxsize=4096)
def t_factor(dof: float, k: float = 1.0) -> float:
    """The multiple of a standard error with ``dof`` degrees of freedom whose interval covers what a
    Gaussian k-sigma interval covers: t_dof^-1(Phi(k)); k itself for dof = inf.

    A standard error s/sqrt(n) estimated from n batch means is Student-t with n - 1 degrees of
    freedom: its 1-sigma interval covers P(|t_9| < 1) = 65.7 % for 10 blocks, not 68.3 %.  Every
    published error bar (``zbar_err``, ``sigma_err``, ``beta_stat_err``, ``beta_total_err``,
    ``lambda_err``) is the standard error times t_factor(dof): its 1-sigma interval covers 68.27 %."""
    dof = _check_dof(dof)
    if math.isinf(dof):
        return float(k)
    from scipy import stats

    return float(stats.t.ppf(0.5 * (1.0 + math.erf(k / math.sqrt(2.0))), dof))


def k_sigma(k: float, dof: float) -> float:
    """How many published errors (1-sigma intervals of 68.27 %, :func:`t_factor`) make a "within k
    sigma" rule cover what a Gaussian k-sigma interval covers: t_factor(dof, k) / t_factor(dof, 1)
    (2.191 for k = 2 and 9 degrees of freedom; k for dof = inf)."""
    if k == 0 or math.isinf(_check_dof(dof)):
        return float(k)
    return t_factor(dof, abs(k)) / t_factor(dof, 1.0) * math.copysign(1.0, k)


def standard_error(err: float, dof: float) -> float:
    """The standard error behind a published error of ``dof`` degrees of freedom: err / t_factor(dof)."""
    return float(err) / t_factor(dof)


def welch_dof(variances, dofs) -> float:
    """Welch–Satterthwaite degrees of freedom of a sum of independent variance estimates:
    (Σ v_i)² / Σ v_i²/ν_i (terms with v_i = 0 or ν_i = inf add nothing to the denominator; inf when
    none is left)."""
    v = np.asarray(variances, dtype=float)
    d = np.asarray(dofs, dtype=float)
    if v.shape != d.shape:
        raise ValueError(f"variances and dofs differ in shape: {v.shape} and {d.shape}")
    if np.any(~(d > 0)):
        raise ValueError(f"degrees of freedom must be positive, got {d.tolist()}")
    fin = (v > 0) & np.isfinite(d)
    den = float(np.sum(v[fin] ** 2 / d[fin]))
    tot = float(np.sum(v))
    return tot * tot / den if den > 0 else math.inf


# --------------------------------------------------------------------------- significance


def significant(value, err, dof, n_sigma: float = 2.0):
    """value > n_sigma sigma: above k_sigma(n_sigma, dof) published errors (one-sided, Student-t at
    ``dof``; arrays allowed for value and err, one dof).  A NaN value or error is not significant;
    an error of 0 makes any positive value significant."""
    k = k_sigma(n_sigma, dof)
    out = np.asarray(value, dtype=float) > k * np.asarray(err, dtype=float)
    return bool(out) if out.ndim == 0 else out


# --------------------------------------------------------------------------- agreement


@dataclass(frozen=True)
class Agreement:
    """The comparison of a ± ea (dfa dof) with b ± eb (dfb dof).

    diff = a − b; err its published error (68.27 %) at ``dof`` (Welch–Satterthwaite); t = diff / se
    the statistic in standard errors; limit the |t| beyond which they differ at n_sigma;
    ``sigmas`` = |diff| / err in published errors (the number a text quotes)."""

    diff: float
    err: float
    dof: float
    t: float
    limit: float
    n_sigma: float
    agrees: bool

    @property
    def sigmas(self) -> float:
        if self.err > 0:
            return abs(self.diff) / self.err
        return 0.0 if self.diff == 0 else math.inf


def _check_err(e, name: str) -> float:
    e = float(e)
    if not (e >= 0 and math.isfinite(e)):
        raise ValueError(f"{name} must be a finite error >= 0, got {e}")
    return e


def agreement(a, ea, dfa, b, eb, dfb=math.inf, n_sigma: float = 2.0) -> Agreement:
    """a ± ea against b ± eb (published errors with their dof): the two-sided test of the module
    docstring.  Errors of 0 are exact values (a and b exact agree only when equal)."""
    a, b = float(a), float(b)
    if not (math.isfinite(a) and math.isfinite(b)):
        raise ValueError(f"agreement needs finite values, got {a} and {b}")
    sa = standard_error(_check_err(ea, "ea"), dfa)
    sb = standard_error(_check_err(eb, "eb"), dfb)
    var = sa * sa + sb * sb
    dof = welch_dof([sa * sa, sb * sb], [float(dfa), float(dfb)])
    se = math.sqrt(var)
    diff = a - b
    limit = t_factor(dof, n_sigma)
    t = diff / se if se > 0 else (0.0 if diff == 0 else math.copysign(math.inf, diff))
    return Agreement(diff, t_factor(dof) * se, dof, t, limit, float(n_sigma), bool(abs(t) <= limit))


def agree(a, ea, dfa, b, eb, dfb=math.inf, n_sigma: float = 2.0) -> bool:
    """Do a ± ea (dfa dof) and b ± eb (dfb dof) agree within n_sigma? (:func:`agreement`)."""
    return agreement(a, ea, dfa, b, eb, dfb, n_sigma).agrees


# --------------------------------------------------------------------------- pooling over seeds


@dataclass(frozen=True)
class Pooled:
    """One value from n seeds: value ± err (published, 68.27 %) at ``dof``; ``method`` which rule
    (module docstring); ``heterogeneity_p`` Cochran's Q p-value (NaN where not tested); ``tau`` the
    random-effects between-seed standard deviation (0 for the other rules)."""

    value: float
    err: float
    dof: float
    method: str
    heterogeneity_p: float
    n: int
    tau: float = 0.0

    @property
    def se(self) -> float:
        return standard_error(self.err, self.dof)


def _unknown(e) -> bool:
    return e is None or not math.isfinite(float(e)) or float(e) == 0.0


def cochran_q(x, s) -> tuple[float, float]:
    """(Q, p) of Cochran's heterogeneity test: Q = Σ w_i (x_i − m)², w_i = 1/s_i², against χ² of
    n − 1 dof."""
    from scipy import stats

    x, s = np.asarray(x, dtype=float), np.asarray(s, dtype=float)
    w = 1.0 / s**2
    m = float(np.sum(w * x) / np.sum(w))
    q = float(np.sum(w * (x - m) ** 2))
    return q, float(stats.chi2.sf(q, x.size - 1))


def dersimonian_laird(x, s) -> float:
    """DerSimonian–Laird between-seed variance τ² = max(0, (Q − (n − 1)) / (Σw − Σw²/Σw))."""
    s = np.asarray(s, dtype=float)
    w = 1.0 / s**2
    q, _ = cochran_q(x, s)
    den = float(np.sum(w) - np.sum(w**2) / np.sum(w))
    return max(0.0, (q - (len(s) - 1)) / den) if den > 0 else 0.0


def _pool_spread(x: np.ndarray) -> Pooled:
    n = x.size
    se = float(np.std(x, ddof=1) / math.sqrt(n))
    return Pooled(float(x.mean()), t_factor(n - 1) * se, float(n - 1), POOL_SPREAD, math.nan, n)


def _pool_fixed(x: np.ndarray, s: np.ndarray, d: np.ndarray, p: float) -> Pooled:
    w = 1.0 / s**2
    a = w / w.sum()
    dof = float(np.min(d))  # not Welch–Satterthwaite: the weights are estimated too (module docstring)
    meier = 1.0 + 4.0 * float(np.sum(a * (1.0 - a) / d))  # estimated weights (Meier 1953); 1 for dof = inf
    se = math.sqrt(meier / float(w.sum()))
    return Pooled(float(np.sum(a * x)), t_factor(dof) * se, dof, POOL_FIXED, p, x.size)


def _pool_random(x: np.ndarray, s: np.ndarray, p: float) -> Pooled:
    n = x.size
    tau2 = dersimonian_laird(x, s)
    w = 1.0 / (s**2 + tau2)
    m = float(np.sum(w * x) / np.sum(w))
    se = math.sqrt(float(np.sum(w * (x - m) ** 2) / ((n - 1) * np.sum(w))))  # Hartung–Knapp
    return Pooled(m, t_factor(n - 1) * se, float(n - 1), POOL_RANDOM, p, n, math.sqrt(tau2))


def pool(values, errors, dofs, alpha: float = HETEROGENEITY_ALPHA) -> Pooled:
    """The seeds' values ± published errors (each with its dof) pooled by the module docstring's
    rules.  An error None, NaN or 0 is unknown: then the seeds' spread decides."""
    x = np.asarray([float(v) for v in values], dtype=float)
    errs, dofs = list(errors), [float(d) for d in dofs]
    if not (x.size == len(errs) == len(dofs)):
        raise ValueError(f"pool needs one error and one dof per value: {x.size}, {len(errs)}, {len(dofs)}")
    if x.size == 0:
        raise ValueError("pool needs at least one value")
    if not np.all(np.isfinite(x)):
        raise ValueError(f"pool needs finite values, got {x.tolist()}")
    for d in dofs:
        _check_dof(d)
    if any(e is not None and float(e) < 0 for e in errs):
        raise ValueError(f"errors must be >= 0, got {errs}")
    if x.size == 1:
        e = errs[0]
        return Pooled(float(x[0]), math.nan if _unknown(e) else float(e), dofs[0], POOL_SINGLE, math.nan, 1)
    if any(_unknown(e) for e in errs):
        return _pool_spread(x)
    s = np.array([standard_error(e, d) for e, d in zip(errs, dofs)])
    _, p = cochran_q(x, s)
    if p >= alpha:
        return _pool_fixed(x, s, np.asarray(dofs), p)
    return _pool_random(x, s, p)
