"""The one module of statistical rules (analysis.inference, issue 31): exact small cases, the
boundaries of every rule, and the coverage of each rule by simulation.

Coverage: an interval rule covers the truth in 68.27 % of trials (1σ).  The fast tests use
FAST_TRIALS trials per case, whose bounds (3 binomial sd) a 2× miscalibrated error fails (checked
in the same simulation: the error halved or doubled lands outside the bounds); the slow ones
SLOW_TRIALS.  Every simulation has a fixed seed.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats as st

from analysis import inference as I

NOMINAL = I.ONE_SIGMA
FAST_TRIALS, SLOW_TRIALS = 500, 6000
SEEDS_N = (2, 3, 5, 10)


def bounds(trials: int, p: float = NOMINAL) -> tuple[float, float]:
    sd = math.sqrt(p * (1 - p) / trials)
    return p - 3 * sd, p + 3 * sd


# --------------------------------------------------------------------------- Student's t


def test_t_factor_and_k_sigma_exact():
    assert I.t_factor(9) == pytest.approx(1.0587276657, rel=1e-9)
    assert I.t_factor(1) == pytest.approx(st.t.ppf(st.norm.cdf(1.0), 1), rel=1e-12)
    assert I.k_sigma(2, 9) == pytest.approx(st.t.ppf(st.norm.cdf(2.0), 9) / st.t.ppf(st.norm.cdf(1.0), 9))
    assert I.k_sigma(2, 9) == pytest.approx(2.191, abs=5e-4)
    assert I.k_sigma(2, math.inf) == 2.0 and I.t_factor(math.inf, 3.0) == 3.0
    assert I.k_sigma(-2, 9) == -I.k_sigma(2, 9) and I.k_sigma(0, 9) == 0.0
    for bad in (0, -1, math.nan):
        with pytest.raises(ValueError, match="degrees of freedom"):
            I.t_factor(bad)
        with pytest.raises(ValueError, match="degrees of freedom"):
            I.k_sigma(2, bad)


def test_beta_reimports_the_same_rules():
    from analysis import beta as B

    assert B.t_factor is I.t_factor and B.k_sigma is I.k_sigma and B.ONE_SIGMA == I.ONE_SIGMA


def test_welch_dof_exact():
    assert I.welch_dof([1.0, 1.0], [9, 9]) == pytest.approx(18.0)
    assert I.welch_dof([1.0, 3.0], [4, math.inf]) == pytest.approx(16.0 / (1.0 / 4))
    assert I.welch_dof([2.0, 0.0], [5, 1]) == pytest.approx(5.0)  # a zero variance adds nothing
    assert I.welch_dof([1.0, 1.0], [math.inf, math.inf]) == math.inf
    with pytest.raises(ValueError, match="degrees of freedom"):
        I.welch_dof([1.0], [0.0])
    with pytest.raises(ValueError, match="shape"):
        I.welch_dof([1.0, 2.0], [3.0])


# --------------------------------------------------------------------------- significance


@pytest.mark.parametrize("dof", [9, 3, math.inf])
def test_significant_boundary(dof):
    k = I.k_sigma(2, dof)
    assert not I.significant(k * 0.01, 0.01, dof)              # exactly 2σ: not significant
    assert I.significant(k * 0.01 * (1 + 1e-9), 0.01, dof)    # just above
    assert not I.significant(-k * 0.01 * 1.5, 0.01, dof)      # one-sided: negative is not
    assert I.significant(1.0 * (1 + 1e-9), 1.0 / I.k_sigma(1, dof), dof, n_sigma=1)
    assert not I.significant(1.0, 1.0 / I.k_sigma(1, dof), dof, n_sigma=1)


def test_significant_student_t_differs_from_plain_2():
    # 2.1 published errors: beyond a plain 2σ, not beyond Student-t's 2.19 at 9 dof
    assert I.significant(2.1, 1.0, math.inf) and not I.significant(2.1, 1.0, 9)


def test_significant_edge_values_and_arrays():
    assert not I.significant(math.nan, 1.0, 9) and not I.significant(1.0, math.nan, 9)
    assert I.significant(1e-30, 0.0, 9) and not I.significant(0.0, 0.0, 9)
    out = I.significant(np.array([1.0, 3.0, -3.0]), np.array([1.0, 1.0, 1.0]), 9)
    assert out.tolist() == [False, True, False]
    assert isinstance(I.significant(3.0, 1.0, 9), bool)


# --------------------------------------------------------------------------- agreement


def test_agreement_exact_gaussian():
    a = I.agreement(1.0, 0.3, math.inf, 0.0, 0.4)
    assert (a.diff, a.err, a.dof, a.t, a.limit) == (1.0, pytest.approx(0.5), math.inf, pytest.approx(2.0), 2.0)
    assert a.sigmas == pytest.approx(2.0) and a.n_sigma == 2.0


def test_agreement_boundary_gaussian():
    # |a - b| = 2 σ exactly (σ = 0.5 with errors 0.3, 0.4 in quadrature) agrees, just beyond differs
    assert I.agree(1.0, 0.3, math.inf, 0.0, 0.4)
    assert not I.agree(1.0 + 1e-9, 0.3, math.inf, 0.0, 0.4)
    assert not I.agree(-1.0 - 1e-9, 0.3, math.inf, 0.0, 0.4)


@pytest.mark.parametrize("dfa", [1, 4, 9])
def test_agreement_boundary_student_t(dfa):
    """One value of dfa dof against an exact one: agrees up to k_sigma(2, dfa) published errors."""
    k = I.k_sigma(2, dfa)
    r = I.agreement(k, 1.0, dfa, 0.0, 0.0)
    assert r.agrees and r.dof == dfa and r.err == pytest.approx(1.0)
    assert r.t == pytest.approx(r.limit)
    assert not I.agree(k * (1 + 1e-9), 1.0, dfa, 0.0, 0.0)
    assert I.agree(2.1, 1.0, dfa, 0.0, 0.0) != I.agree(2.1, 1.0, math.inf, 0.0, 0.0)


def test_agreement_welch_dof_and_err():
    ea, eb = I.t_factor(4) * 1.0, I.t_factor(6) * 2.0  # standard errors 1 and 2
    r = I.agreement(3.0, ea, 4, 0.0, eb, 6)
    nu = 25.0 / (1.0 / 4 + 16.0 / 6)
    assert r.dof == pytest.approx(nu) and r.t == pytest.approx(3.0 / math.sqrt(5.0))
    assert r.err == pytest.approx(I.t_factor(nu) * math.sqrt(5.0))
    assert r.limit == pytest.approx(st.t.ppf(st.norm.cdf(2.0), nu))


def test_agreement_exact_values_and_bad_input():
    assert I.agree(2.0, 0.0, math.inf, 2.0, 0.0) and not I.agree(2.0, 0.0, math.inf, 2.0 + 1e-12, 0.0)
    assert I.agreement(2.0, 0.0, math.inf, 1.0, 0.0).sigmas == math.inf
    with pytest.raises(ValueError, match="finite error"):
        I.agree(1.0, -0.1, 9, 0.0, 0.1)
    with pytest.raises(ValueError, match="finite error"):
        I.agree(1.0, math.nan, 9, 0.0, 0.1)
    with pytest.raises(ValueError, match="finite values"):
        I.agree(math.nan, 0.1, 9, 0.0, 0.1)


# --------------------------------------------------------------------------- pooling: exact cases


def test_pool_single_passes_through():
    p = I.pool([31.3], [3.3], [7.0])
    assert (p.value, p.err, p.dof, p.method, p.n) == (31.3, 3.3, 7.0, I.POOL_SINGLE, 1)
    assert math.isnan(p.heterogeneity_p)
    assert math.isnan(I.pool([31.3], [None], [9]).err)


def test_pool_fixed_exact():
    p = I.pool([1.0, 3.0], [1.0, 1.0], [math.inf, math.inf])
    assert p.method == I.POOL_FIXED and p.value == pytest.approx(2.0)
    assert p.err == pytest.approx(1 / math.sqrt(2)) and p.dof == math.inf and p.n == 2
    assert p.heterogeneity_p == pytest.approx(st.chi2.sf(2.0, 1))
    # unequal errors: inverse-variance weights 4 : 1
    q = I.pool([0.0, 1.0], [0.5, 1.0], [math.inf, math.inf])
    assert q.method == I.POOL_FIXED and q.value == pytest.approx(0.2) and q.err == pytest.approx(1 / math.sqrt(5.0))


def test_pool_fixed_with_dof_exact():
    """Seeds of 9 and 12 dof, standard errors 1: dof 9 (the smaller), Meier factor 1 + 4·¼·(1/9 + 1/12)."""
    p = I.pool([0.0, 1.0], [I.t_factor(9), I.t_factor(12)], [9, 12])
    meier = 1 + 4 * 0.25 * (1 / 9 + 1 / 12)
    assert p.method == I.POOL_FIXED and p.dof == 9.0 and p.value == pytest.approx(0.5)
    assert p.se == pytest.approx(math.sqrt(meier / 2))
    assert p.err == pytest.approx(I.t_factor(9) * math.sqrt(meier / 2))


def test_pool_random_effects_exact():
    """0 and 4 with unit Gaussian errors: Q = 8, τ² = (8 − 1)/(2 − 1) = 7, Hartung–Knapp se = 2
    with 1 dof."""
    p = I.pool([0.0, 4.0], [1.0, 1.0], [math.inf, math.inf])
    assert p.method == I.POOL_RANDOM and p.value == pytest.approx(2.0)
    assert p.heterogeneity_p == pytest.approx(st.chi2.sf(8.0, 1))
    assert p.tau == pytest.approx(math.sqrt(7.0)) and p.dof == 1.0
    assert p.se == pytest.approx(2.0) and p.err == pytest.approx(I.t_factor(1) * 2.0)


def test_pool_heterogeneity_boundary():
    """Two unit Gaussian errors: Q = d²/2, so the switch is at d = √(2 χ²_1(1 − α))."""
    d = math.sqrt(2 * st.chi2.isf(I.HETEROGENEITY_ALPHA, 1))
    below = I.pool([0.0, d * (1 - 1e-9)], [1.0, 1.0], [math.inf] * 2)
    above = I.pool([0.0, d * (1 + 1e-9)], [1.0, 1.0], [math.inf] * 2)
    assert below.method == I.POOL_FIXED and above.method == I.POOL_RANDOM
    assert I.pool([0.0, d * 0.99], [1.0, 1.0], [math.inf] * 2, alpha=0.5).method == I.POOL_RANDOM


def test_pool_spread_when_an_error_is_unknown():
    for unknown in (None, math.nan, 0.0):
        p = I.pool([1.0, 2.0, 6.0], [0.5, unknown, 0.5], [9, 9, 9])
        assert p.method == I.POOL_SPREAD and p.value == pytest.approx(3.0) and p.dof == 2.0
        assert p.err == pytest.approx(I.t_factor(2) * np.std([1, 2, 6], ddof=1) / math.sqrt(3))


def test_pool_issue_example():
    """The first study's N10_w1_G3_W190: 31.3 ± 3.3 and 28.2 ± 15.0 agree (Q test), and pool to the
    inverse-variance mean, close to the precise seed, not 29.8 ± 11.1 (the old rule)."""
    p = I.pool([31.3, 28.2], [3.3, 15.0], [math.inf, math.inf])
    w = np.array([1 / 3.3**2, 1 / 15.0**2])
    assert p.method == I.POOL_FIXED
    assert p.value == pytest.approx(float(np.sum(w * [31.3, 28.2]) / w.sum()))
    assert p.err == pytest.approx(1 / math.sqrt(w.sum())) and p.err < 3.3


@pytest.mark.parametrize("args, match", [
    (([], [], []), "at least one"),
    (([1.0, 2.0], [0.1], [9, 9]), "one error and one dof"),
    (([1.0, math.nan], [0.1, 0.1], [9, 9]), "finite values"),
    (([1.0, 2.0], [0.1, -0.1], [9, 9]), ">= 0"),
    (([1.0, 2.0], [0.1, 0.1], [9, 0]), "degrees of freedom"),
])
def test_pool_bad_input(args, match):
    with pytest.raises(ValueError, match=match):
        I.pool(*args)


# --------------------------------------------------------------------------- coverage by simulation


def _seeds(rng, n, dof, tau=0.0):
    """n seeds of true value 0: seed errors σ_i in [0.5, 2], values N(0, σ_i² + τ²), published
    errors from a χ² estimate of dof degrees of freedom (exact for dof = inf)."""
    sig = rng.uniform(0.5, 2.0, n)
    x = rng.normal(0.0, np.sqrt(sig**2 + tau**2))
    se = sig * np.sqrt(rng.chisquare(dof, n) / dof) if math.isfinite(dof) else sig
    return x, I.t_factor(dof) * se


def _coverage(rule, n, dof, trials, seed, tau=0.0):
    """Coverage of value ± f·err for f = 1, ½, 2 over ``trials`` simulated points."""
    rng = np.random.default_rng(seed)
    hits = np.zeros(3)
    for _ in range(trials):
        x, e = _seeds(rng, n, dof, tau)
        v, err = rule(x, e, [dof] * n)
        hits += np.abs(v) <= err * np.array([1.0, 0.5, 2.0])
    return hits / trials


def _pool(x, e, d):
    p = I.pool(x, e, d)
    return p.value, p.err


def _fixed(x, e, d):
    p = I.pool(x, e, d, alpha=0.0)  # every p >= 0: the inverse-variance rule alone
    assert p.method == I.POOL_FIXED
    return p.value, p.err


def _random(x, e, d):
    p = I.pool(x, e, d, alpha=1.1)  # every p < α: the random-effects rule alone
    assert p.method == I.POOL_RANDOM
    return p.value, p.err


def _old_rule(x, e, d):
    """The old quasi-2D pool: mean ± √(s² + ⟨σ²⟩)."""
    return float(np.mean(x)), math.sqrt(float(np.std(x, ddof=1)) ** 2 + float(np.mean(np.square(e))))


def _check(cov, trials):
    lo, hi = bounds(trials)
    assert lo <= cov[0] <= hi, f"coverage {cov[0]:.3f} outside [{lo:.3f}, {hi:.3f}]"
    # the bounds would catch a 2× miscalibrated error
    assert not lo <= cov[1] <= hi and not lo <= cov[2] <= hi, cov


#: (rule, between-seed sd τ, seeds' dof): each rule where it applies, the inverse-variance one on
#: agreeing seeds, the random-effects one on seeds that scatter 3× their errors.
CASES = [("fixed", _fixed, 0.0, math.inf), ("fixed", _fixed, 0.0, 9.0),
         ("random", _random, 3.0, math.inf), ("random", _random, 3.0, 9.0)]
IDS = [f"{c[0]}-tau{c[2]:g}-dof{c[3]:g}" for c in CASES]


@pytest.mark.parametrize("n", SEEDS_N)
@pytest.mark.parametrize("name, rule, tau, dof", CASES, ids=IDS)
def test_pool_coverage_fast(name, rule, tau, dof, n):
    _check(_coverage(rule, n, dof, FAST_TRIALS, seed=100 + n, tau=tau), FAST_TRIALS)


#: The slow cases check the random-effects rule on seeds of 20 dof: with 9 dof it covers 65.5 % at
#: n = 2 and 66–68 % above (measured in 6000 trials; analysis.inference's docstring), 2–3 points
#: short, outside a 6000-trial band (±1.8 points), inside the fast test's.
SLOW_CASES = CASES[:3] + [("random", _random, 3.0, 20.0)]
SLOW_IDS = [f"{c[0]}-tau{c[2]:g}-dof{c[3]:g}" for c in SLOW_CASES]


@pytest.mark.slow
@pytest.mark.parametrize("n", SEEDS_N)
@pytest.mark.parametrize("name, rule, tau, dof", SLOW_CASES, ids=SLOW_IDS)
def test_pool_coverage_slow(name, rule, tau, dof, n):
    _check(_coverage(rule, n, dof, SLOW_TRIALS, seed=1000 + n, tau=tau), SLOW_TRIALS)


def _check_pool_homogeneous(trials, seed, n, dof):
    """The whole rule (test, then one of the two) on agreeing seeds: never below nominal by more
    than 3 sd; above it by at most POOL_OVER (the wide random-effects interval of the points the Q
    test rejects, module docstring of analysis.inference); a 2× miscalibration outside."""
    cov = _coverage(_pool, n, dof, trials, seed=seed)
    lo, hi = bounds(trials)
    assert lo <= cov[0] <= hi + POOL_OVER, cov
    assert not lo <= cov[1] <= hi + POOL_OVER and not lo <= cov[2] <= hi + POOL_OVER, cov


#: How far the whole pooling rule may over-cover on agreeing seeds (measured: ≤ 3.5 points).
POOL_OVER = 0.05


@pytest.mark.parametrize("n", SEEDS_N)
@pytest.mark.parametrize("dof", [9.0, math.inf])
def test_pool_whole_rule_coverage_fast(dof, n):
    _check_pool_homogeneous(FAST_TRIALS, 700 + n, n, dof)


@pytest.mark.slow
@pytest.mark.parametrize("n", SEEDS_N)
@pytest.mark.parametrize("dof", [9.0, math.inf])
def test_pool_whole_rule_coverage_slow(dof, n):
    _check_pool_homogeneous(SLOW_TRIALS, 800 + n, n, dof)


@pytest.mark.parametrize("n", SEEDS_N)
def test_old_pooling_over_covers(n):
    """The old √(s² + ⟨σ²⟩) rule's "1σ" covers far more than 68.27 % (issue 31: 92 % at n = 2)."""
    cov = _coverage(_old_rule, n, math.inf, FAST_TRIALS, seed=300 + n)
    assert cov[0] > bounds(FAST_TRIALS)[1]


def _agree_coverage(n, trials, seed, n_sigma=1.0):
    """A mean of n seeds (its published error of n − 1 dof) against the exact truth, and against an
    independent measurement of 9 dof: how often do they agree within n_sigma?"""
    rng = np.random.default_rng(seed)
    hits = np.zeros(2)
    for _ in range(trials):
        x = rng.normal(0.0, 1.0, n)
        ea = I.t_factor(n - 1) * float(np.std(x, ddof=1)) / math.sqrt(n)
        y = rng.normal(0.0, 1.0, 10)
        eb = I.t_factor(9) * float(np.std(y, ddof=1)) / math.sqrt(10)
        hits += [I.agree(float(x.mean()), ea, n - 1, 0.0, 0.0, math.inf, n_sigma),
                 I.agree(float(x.mean()), ea, n - 1, float(y.mean()), eb, 9, n_sigma)]
    return hits / trials


@pytest.mark.parametrize("n", SEEDS_N)
def test_agree_coverage_fast(n):
    lo, hi = bounds(FAST_TRIALS)
    cov = _agree_coverage(n, FAST_TRIALS, seed=400 + n)
    assert np.all((lo <= cov) & (cov <= hi)), cov


@pytest.mark.parametrize("n", SEEDS_N)
def test_significant_false_positive_rate_fast(n):
    """A value of true 0 with a published error of n − 1 dof: significant at 1σ (one-sided) in
    1 − Φ(1) = 15.87 % of trials, significantly negative as often; neither in 68.27 %."""
    rng = np.random.default_rng(500 + n)
    x = rng.normal(0.0, 1.0, (FAST_TRIALS, n))
    v = x.mean(axis=1)
    e = I.t_factor(n - 1) * x.std(axis=1, ddof=1) / math.sqrt(n)
    up = I.significant(v, e, n - 1, n_sigma=1.0)
    down = I.significant(-v, e, n - 1, n_sigma=1.0)
    lo, hi = bounds(FAST_TRIALS)
    assert lo <= float(np.mean(~up & ~down)) <= hi
    lo1, hi1 = bounds(FAST_TRIALS, 1 - st.norm.cdf(1.0))
    assert lo1 <= float(np.mean(up)) <= hi1
    # a plain 1 (Gaussian) threshold on a t-distributed error is miscalibrated at n = 2
    if n == 2:
        plain = np.abs(v) <= e / I.t_factor(n - 1) * 1.0
        assert not lo <= float(np.mean(plain)) <= hi


@pytest.mark.slow
@pytest.mark.parametrize("n", SEEDS_N)
def test_agree_coverage_slow(n):
    """Against the exact truth the rule is exact Student-t; against a 9-dof measurement Welch's
    dof.  With a 1-dof side (n = 2) Welch's approximation is known to be liberal: measured 66.3 %
    in 6000 trials, so that case is checked against 3 sd plus 1 point (docstring of
    analysis.inference)."""
    lo, hi = bounds(SLOW_TRIALS)
    cov = _agree_coverage(n, SLOW_TRIALS, seed=600 + n)
    assert lo <= cov[0] <= hi, cov
    slack = 0.01 if n == 2 else 0.0
    assert lo - slack <= cov[1] <= hi, cov


# --------------------------------------------------------------------------- the 1D verdicts use these rules


def test_crosscheck_verdict_uses_the_welch_dof():
    """|z| = 2.15 published errors: beyond 2σ at 18 dof (2.09), within it at 9 (2.19)."""
    import pandas as pd

    from analysis import verdicts as V

    def row(z, dof):
        r = dict(N=10, e=0.95, e_wall=0.95, omega=0.9, a=2.0, reference_status="ok", lammps_status="ok",
                 reference_beta=0.03, reference_beta_err=0.003, lammps_beta=0.04, lammps_beta_err=0.003,
                 lammps_kn=1e5, z_score=z)
        if dof is not None:
            r["z_dof"] = dof
        return r

    def verdict(z, dof):
        return V.crosscheck_claims(pd.DataFrame([row(z, dof)]))[0]["verdict"]

    assert I.k_sigma(2, 18) < 2.15 < I.k_sigma(2, 9)
    assert verdict(2.15, 18.0) == "differs" and verdict(2.15, 9.0) == "agrees"
    assert verdict(2.15, None) == "differs"  # a table without z_dof: two 9-dof errors, 18 dof
    assert verdict(I.k_sigma(2, 18), 18.0) == "agrees"  # the boundary itself agrees


@pytest.mark.parametrize("weighted, chi2, dof", [(False, None, 3.0), (True, 0.5, math.inf), (True, 2.0, 3.0)])
def test_line_slope_rule_is_student_t_at_the_fits_dof(weighted, chi2, dof):
    from analysis import verdicts as V

    row = {"n": 5, "weighted": weighted, "chi2_red": chi2}
    k = I.t_factor(dof, 2.0)  # 2σ in standard errors
    assert not V._slope_significant(row, k * 1.0, 1.0) and V._slope_significant(row, k * (1 + 1e-9), 1.0)
    assert V._slope_significant(row, -k * (1 + 1e-9), 1.0)  # a falling line is a line too
    assert V._k2_line(row) == pytest.approx(k)
