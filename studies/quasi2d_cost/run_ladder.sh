#!/usr/bin/env bash
# Runs rungs of the quasi-2D accuracy–cost ladder (issue 23), JOBS at a time (default 2: one per
# core, one MPI rank each), one line of RUNGS per rung: the arguments of
#   python -m analysis.quasi2d.cost rung ...   (e.g. "--point N10_w1_G3_W190_s1 --dt-fraction 15")
# A rung whose summary.json exists under studies/quasi2d_cost/rungs/ is skipped (rerun: delete it).
#   usage (from the root of a worktree):  studies/quasi2d_cost/run_ladder.sh RUNGS [JOBS]
set -u
RUNGS=$1
JOBS=${2:-2}
PY=${PY:-.venv/bin/python}
export PYTHONPATH=$(pwd)
mkdir -p results/quasi2d_cost
grep -v '^\s*#' "$RUNGS" | grep -v '^\s*$' | \
    xargs -P "$JOBS" -I{} sh -c 'echo "$(date -u +%FT%TZ) start {}"; '"$PY"' -m analysis.quasi2d.cost rung {}; echo "$(date -u +%FT%TZ) end {}"'
echo "$(date -u +%FT%TZ) all rungs done"
