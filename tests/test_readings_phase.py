"""Issue 35's phase-resolved β and two-part column (analysis.studies.readings.phase_resolved,
analysis.studies.readings.two_part): the rules on constructed signals, profiles and columns."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from analysis import maps as M
from analysis.studies.readings import two_part as TP


# --------------------------------------------------------------------------- the two-part test (fixed before the grid)


def test_threshold_rule_finds_the_cut_and_counts_its_misses():
    x = np.array([0.3, 0.5, 1.0, 1.5, 2.0, 3.0])
    assert TP.threshold_rule(x, x >= 1.5) == (0, 1.25, "≥")
    assert TP.threshold_rule(x, x <= 0.5) == (0, 0.75, "≤")
    f = x >= 1.5
    f[0] = True  # one stray yes at small x: one miss, whatever the cut
    assert TP.threshold_rule(x, f)[0] == 1
    with pytest.raises(ValueError, match="1-d arrays of one length"):
        TP.threshold_rule(x, f[:3])


def test_isotonic_is_the_pool_adjacent_violators_fit():
    x = np.array([4.0, 1.0, 2.0, 3.0])
    y = np.array([4.0, 1.0, 3.0, 2.0])
    np.testing.assert_allclose(TP.isotonic(x, y), [4.0, 1.0, 2.5, 2.5])
    np.testing.assert_allclose(TP.isotonic(x, -y, increasing=False), [-4.0, -1.0, -2.5, -2.5])
    # ties in x take one value: their mean
    np.testing.assert_allclose(TP.isotonic([1, 1, 2], [2.0, 0.0, 3.0]), [1.0, 1.0, 3.0])
    assert TP.monotone_rms([1, 2, 3], [0.0, 0.5, 1.0]) == 0.0
    assert TP.monotone_rms([1, 2, 3], [0.0, 1.0, 0.0]) == pytest.approx(math.sqrt(1 / 6))


def _profile(N, n_solid, solid_gap=0.1, upper_gap=0.9):
    """Mean heights of a constructed column: bead 1, n_solid beads packed (gap solid_gap) above it,
    the rest dilated (gap upper_gap)."""
    gaps = [0.5] + [solid_gap] * (n_solid - 1) + [upper_gap] * (N - n_solid - 1)
    return 0.5 + np.concatenate([[0.0], np.cumsum(1.0 + np.array(gaps[: N - 1]))])


def _rows(flag_of, e_wall_flip=False):
    rows = []
    for e in TP.E_VALUES:
        for ew in TP.E_WALL_VALUES:
            for N in TP.N_VALUES:
                x = N * (1 - e)
                yes = flag_of(e, N, x) != (e_wall_flip and ew == TP.E_WALL_VALUES[-1])
                ns = max(3, N // 2) if yes else 0
                tp = M.two_part_profile(_profile(N, ns) if yes else 0.5 + np.arange(N) * 1.8)
                rows.append(dict(point="P", N=N, e=e, e_wall=ew, x=x, status="ok", two_part=tp.two_part,
                                 solid_fraction=tp.solid_fraction))
    return pd.DataFrame(rows)


def test_the_constructed_columns_are_judged_by_the_projects_criterion():
    assert M.two_part_profile(_profile(10, 5)).two_part
    assert M.two_part_profile(_profile(10, 5)).n_solid == 5
    assert not M.two_part_profile(0.5 + np.arange(10) * 1.8).two_part


def test_a_two_part_column_set_by_n_1_minus_e_is_decided_by_it_alone():
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45))
    assert d["verdict"] == TP.DECIDES and d["n_x"] == 0 and d["direction"] == "≥"
    assert d["n_N"] > 0.1 * d["n"] and d["n_e"] > 0.1 * d["n"]
    assert not d["wall_matters"]


def test_a_two_part_column_set_by_n_alone_is_not_n_1_minus_e():
    d = TP.decide_point(_rows(lambda e, N, x: N in (8, 10)))  # no threshold in N(1-e) reproduces this
    assert d["verdict"] == TP.NOT_X and d["n_x"] > 0.1 * d["n"]


def test_a_factor_alone_that_decides_too_is_said():
    d = TP.decide_point(_rows(lambda e, N, x: e <= 0.8 and N >= 14))  # x >= 2.8: e = 0.8 at 14, 20; 0.7 at 14, 20
    assert d["verdict"] == TP.DECIDES and d["n_x"] == 3  # e = 0.7, N = 10 (x = 3.0) stays single: 3 runs
    d2 = TP.decide_point(_rows(lambda e, N, x: N >= 14))
    assert d2["verdict"] != TP.DECIDES  # N decides alone: never credited to N(1 - e) alone


def test_no_two_part_column_decides_nothing_and_e_wall_is_reported():
    assert TP.decide_point(_rows(lambda e, N, x: False))["verdict"] == TP.NONE
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45, e_wall_flip=True))
    assert d["wall_matters"] and d["wall_diff"] == d["wall_pairs"]
    assert d["verdict"] == TP.NOT_X  # a third of the runs flipped by e' alone


def test_the_solid_fraction_collapse_is_measured_about_a_monotone_curve():
    d = TP.decide_point(_rows(lambda e, N, x: x >= 1.45))
    assert d["collapses"] and d["rms_x"] <= TP.COLLAPSE_RMS
    d2 = TP.decide_point(_rows(lambda e, N, x: N in (8, 10)))
    assert d2["rms_x"] > d2["rms_N"]
