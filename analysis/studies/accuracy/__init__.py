r"""What accuracy costs in time: ladders of methods and settings against the best converged answer.

Pure Python, no Snakemake (the workflow calls it through ``workflow/scripts/accuracy_*.py``, one
script per rule; ``benchmarks/accuracy_cost.py`` uses it too).  One module per stage:

==================  ==========================================================================
``config``          the ``accuracy`` section: config.yaml's values, the schema, one mode resolved
``settings``        ladders and rungs (:class:`Setting`): scene changes, seeds, windows
``measure``         running a rung: an ensemble through a solver, pooled statistics, cost
``convergence``     errors against the best, ladder convergence, the reference, the Pareto front
``steps``           the pipeline steps: a ladder, the best answer (JSON-able documents)
``tables``          the CSV rows, the cheapest rung per method, the README table
``evidence``        the column-drop experiment
``verdict``         the verdict of one scene (markdown)
``summary``         the summary (markdown)
``pareto``          the Pareto figure
``text``            number and table formatting
==================  ==========================================================================

Imports go down this list's dependency order only (``text`` and ``settings`` are leaves); no
module reads or writes files except ``config`` (config.yaml and the schema) and ``pareto``
(:func:`pareto_plot` saves through :mod:`analysis.io`).

Vocabulary
==========
scene        one physical point (N, omega, a, e, e') with a name, e.g. ``dense_e07``.
method       a family of numerical treatments of that scene:
             ``tc``            reference solver, exact event-driven, TC model (setting: t_c);
             ``cluster``       reference solver, exact, rigid-cluster regularization (v_stick);
             ``stepped``       the paper's fixed-step scheme (dt);
             ``lammps_hooke``, ``lammps_hertz``  LAMMPS soft spheres (kn, dt_fraction);
             ``window``        the reference method at its finest setting with a shorter
                               measurement window (W): the statistical part of the error.
setting      one rung of a method's ladder (``tc=1e-4``, ``kn=1e6 df=50``, ``W=200T``).
measurement  one (scene, method, setting): an *ensemble* of R independent runs (seeds,
             random initial gaps), each with a transient and a window of W periods.

Statistics of a measurement (:func:`ensemble_stats`)
----------------------------------------------------
The samples of all R runs are pooled: zbar_i, sigma_i and beta come from
:func:`analysis.stats.summarize` on the pooled samples (the project's one
statistics path).  Their standard errors come from the seed-to-seed scatter,
by the jackknife over seeds (leave one run out, refit): runs are independent,
so this error bar is honest even where a chaotic run's block errors are not.
With one seed the block errors of :mod:`analysis.stats` are used.  The block
estimate is kept as ``beta_se_block`` so the two can be compared.

Cost of a measurement
---------------------
``cpu_seconds``: ``time.process_time()`` summed over the R runs, around the
solver's ``simulate`` (both solvers run in this process: numba kernels, the
LAMMPS library), after the kernels are compiled -- everything a user pays for
that answer, transient included.  ``events``: collisions, joins and take-offs
(exact method), collisions (stepped; ``steps`` holds the steps), time steps
(LAMMPS).

The best converged answer (:func:`choose_reference`, :func:`run_best`)
--------------------------------------------------------------------------
For each scene the reference-solver ladders (``tc``: t_c -> 0, ``cluster``:
v_stick -> 0) are measured first.  A ladder has *converged* when its two
finest rungs that ran agree: beta within max(rel_tol |beta|, n_sigma x the
combined statistical error) and the sigma profile within max(rel_tol, n_sigma x
its statistical floor) (:func:`agrees`).  The *reference method* of the scene
is the first converged ladder in ``reference_order`` (default ``cluster``,
then ``tc``): the cluster regularization's v_stick -> 0 limit is the
hard-sphere dynamics of the paper's Eqs. (3)-(4) continued through its Zeno
points by sticking, its cost grows only like ln(1/v_stick), while the TC model
changes the collision law inside enduring contacts at every t_c and its event
count grows like 1/t_c.  If no ladder converged, the first ladder's finest rung
is used and the verdict says so.  The *best converged answer* is then that
method at its finest rung, re-run with a long window and many seeds (disjoint
from every other measurement's seeds): ``best.window``, ``best.seeds``.  Every
row's error is measured against it.

Errors of a row against the best (:func:`compare`)
--------------------------------------------------
``sigma_rms``    sqrt(mean_i (sigma_i / sigma_best_i - 1)^2) over all N beads;
``sigma_floor``  sqrt(mean_i (se_i^2 + se_best_i^2) / sigma_best_i^2), what sigma_rms is
                 for two statistically identical answers;
``beta_diff``    beta - beta_best, ``beta_floor`` = hypot(beta_se, beta_se_best);
``beta_rel_err`` |beta_diff| / |beta_best| when beta_best is *resolved*
                 (|beta_best| > max(beta_zero, n_sigma se_best)), else NaN (a rigid or
                 resting column has sigma_i all equal and beta_best = 0; then a relative
                 beta error means nothing).
``reach``        the row reaches the best answer: beta within rel_tol (2 %) or within
                 n_sigma floors when beta_best is resolved; otherwise (beta_best = 0) the
                 sigma profile within rel_tol or n_sigma floors *and* |beta| within
                 max(rel_tol / H_fit, n_sigma floors) -- the same 2 % applied to the shape:
                 ln sigma may change by at most rel_tol over the fit range, whose height is
                 H_fit = zbar_{N-2} - zbar_3 of the best answer.  ``criterion`` says which
                 one applied.
"""

from __future__ import annotations

import copy
import io
import json
import math
import os
import re
import sys
import time

from analysis.studies.accuracy.config import (AccuracyConfig, check_section, default_section, fill_defaults, load_config,  # noqa: F401
                     merge_section, section_schema)
from analysis.studies.accuracy.convergence import (agrees, beta_tolerance_abs, choose_reference, compare, ladder_convergence,  # noqa: F401
                          ok_rows, pareto_front)
from analysis.studies.accuracy.evidence import column_drop, drop_evidence  # noqa: F401
from analysis.studies.accuracy.measure import ensemble_stats, jsonable, measure, measure_ladder, regime_summary, simulate, warm  # noqa: F401
from analysis.studies.accuracy.pareto import pareto_figure, pareto_plot  # noqa: F401
from analysis.studies.accuracy.settings import (BEST_SEED0, METHODS, REFERENCE_LADDERS, WINDOW_SEED0, Setting, best_setting,  # noqa: F401
                       ladder, reference_changes, sci, window_ladder)
from analysis.studies.accuracy.steps import read_json, run_best_step, run_ladder_step, run_scene_all  # noqa: F401
from analysis.studies.accuracy.summary import summary_markdown, verdict_headline  # noqa: F401
from analysis.studies.accuracy.tables import CSV_COLUMNS, build_tables, cheapest, flat_row, profile_rows, readme_table, scene_table  # noqa: F401
from analysis.studies.accuracy.verdict import lammps_convergence, regularization_answer, verdict  # noqa: F401

#: the modules other studies may import (the quasi-2D cost ladder draws its Pareto figure with
#: this study's front and axes)
FACES = ("convergence", "pareto")
