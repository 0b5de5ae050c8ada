# Everything on a fresh machine (Python >= 3.11, Linux) is one of these:
#   make quick  -- venv + pinned dependencies, then a 3 x 3 map of beta (examples/quick.yaml), under a minute
#   make run    -- the same set-up, then the default campaign, the paper-readings study, the report and the
#                  checks that every generated block of the README and the docs matches these results
#                  (exits non-zero when one differs)
#   make test   -- the same set-up, then the test suite (both cores: pytest-xdist)
#   make docs   -- the documentation site, docs/_build/html/index.html (warnings are errors)
# The README's "Quick start" shows the first; docs/getting_started.md how long each takes.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed-stamp
CORES  ?= 2

.PHONY: quick run checks combos test test-slow docs bench lint dryrun clean-results mutants

$(STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e '.[test,docs]'  # the lock pins the extras too
	@touch $(STAMP)

quick: $(STAMP)
	@echo "make quick: 9 scenes (examples/quick.yaml) on the reference solver, then their map of β"
	$(VENV)/bin/snakemake maps --profile workflow/profiles/local --cores $(CORES) --quiet rules host \
		--configfile examples/quick.yaml
	@$(PY) -m analysis.console campaign table examples/quick.yaml

run: $(STAMP)
	@echo "make run: 1. the default campaign (config.yaml: 7548 reference scenes, 2 LAMMPS cross-checks, figures),"
	@echo "          2. its report, 3. the paper-readings study (config/paper_readings.yaml: 2506 scenes, the longest step)"
	@echo "          and its phase-resolved β (readings_phase: 1432 + 300 runs, about 3.5 CPU minutes),"
	@echo "          4. the checks of every generated block of the README and the docs against these results."
	@echo "          Times: docs/getting_started.md (measured by tools/timings.py)."
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES)
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES) --report results/report.html report_all
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES) paper_readings
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES) readings_phase
	@$(PY) -m analysis where
	@echo "results/default/comparison.html  (our results against the paper's claims)"
	@$(MAKE) --no-print-directory checks

# The paper's readings in combination (issue 35; not in `make run`: its runs take several CPU minutes, see
# docs/paper/readings.md): the runs, then the page's second block against them.  `make checks` checks that
# block against the committed tables in studies/paper_combos/ instead, which the write mode of
# `python -m analysis.readings_doc --combos results/paper_readings/combos` refreshes.
combos: $(STAMP)
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES) paper_combos
	$(PY) -m analysis.readings_doc --combos results/paper_readings/combos --check

# The generated blocks of the README and the docs against the results (each check exits 1 on a
# difference, and so does make); the write mode of each command refreshes them.
checks: $(STAMP)
	@echo "checks 1/4: the campaign's blocks (README.md, docs/paper/findings.md)"
	@$(PY) -m analysis.report readme --check
	@echo "checks 2/4: the paper-readings page (docs/paper/readings.md; its combinations from studies/paper_combos/)"
	@$(PY) -m analysis.readings_doc --check
	@echo "checks 3/4: the first quasi-2D study (README.md, docs/quasi2d/first_study.md), from its committed cells"
	@$(PY) -m analysis.quasi2d dispersion-report --out results/quasi2d_dispersion_check \
		--readme README.md docs/quasi2d/first_study.md --check
	@echo "checks 4/4: the second quasi-2D study (README.md)"
	@$(PY) -m analysis.quasi2d.verdicts2_report --readme README.md --check
	@echo "checks: the 3D study (docs/layer3d/patterns.md, docs/layer3d/study.md), from its committed cells"
	@$(PY) -m analysis.studies.bizon3d report --check
	@echo "checks: the geometry question (docs/layer3d/geometry.md), from its committed cells" && $(PY) -m analysis.studies.bizon3d.geometry docs --check
	@echo "checks: the phase-resolved block of the readings page (docs/paper/readings.md, issue 35)"
	@$(PY) -m analysis.studies.readings.phase_report --check
	@echo "checks: the code of the kept records (results/default, studies/): records of other code are named"
	@$(PY) -m analysis.codehash check results/default studies

# --dist loadgroup: tests spread one by one over the workers, except the files whose tests share a
# module-scoped fixture (a campaign, a study, a cluster), which mark themselves xdist_group and stay
# on one worker (docs/testing.md).  test-slow: the long coverage, false-positive and cross-check
# simulations (pytest -m slow), on both cores too.
test: $(STAMP)
	$(PY) -m pytest -q -n $(CORES) --dist loadgroup

test-slow: $(STAMP)
	$(PY) -m pytest -q -m slow -n $(CORES) --dist loadgroup

docs: $(STAMP)
	$(PY) -m sphinx -W --keep-going -q -b html docs docs/_build/html -d docs/_build/doctrees
	@echo "docs/_build/html/index.html"

bench: $(STAMP)
	for b in benchmarks/*.py; do $(PY) $$b || exit 1; done

# Mutation testing by hand (docs/testing.md, "Mutation testing"); not part of `make test` or .ci/run.
# `make mutants MODULES="stats beta"` runs some modules only.
MUTMUT_VERSION := 3.8.1
mutants: $(STAMP)
	@$(PY) -c "import importlib.metadata as m; assert m.version('mutmut') == '$(MUTMUT_VERSION)'" 2>/dev/null \
		|| $(PY) -m pip install --quiet mutmut==$(MUTMUT_VERSION)
	nice -n 10 $(PY) tests/mutants/mutmut_modules.py $(MODULES)
	@if [ -f tests/mutants/kernels.py ]; then nice -n 10 $(PY) tests/mutants/kernels.py; fi

lint: $(STAMP)
	$(VENV)/bin/snakemake --lint

dryrun: $(STAMP)
	$(VENV)/bin/snakemake --profile workflow/profiles/local --cores $(CORES) -n

clean-results:
	rm -rf results .snakemake
