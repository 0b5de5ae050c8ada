#!/usr/bin/env bash
# Runs the quasi-2D dispersion study point by point through the workflow, in the order of value
# (`python -m analysis.quasi2d plan`), one cell at a time on one MPI rank, and after each point
# publishes it: results/quasi2d_dispersion/points/<id>/{summary.json,strobe.npz,heights.npz} are
# copied into PUBLISH/studies/quasi2d_dispersion/points/<id>/ and committed there alone (retried
# while another git process holds the index lock).  A point is published when its files are
# committed and intact (checked against the committed blobs), never because a file exists; an
# interrupted publish is finished or undone by the next run; a killed run loses only the cell in
# progress (rerun this script to continue).  Every failure ends the run with a non-zero exit and
# one line.  The logic is analysis/publish.py (`python -m analysis.publish --help`), tested in
# tests/test_reliability4.py.
#
#   usage (from the root of a worktree of this repository):
#     studies/quasi2d_dispersion/run.sh [PUBLISH]          # PUBLISH: a checkout to commit into
#   detached, so that it outlives the shell:
#     setsid nohup studies/quasi2d_dispersion/run.sh /work/main > results/q2d_runner.log 2>&1 &
# Environment: STUDY=quasi2d_dispersion2 runs the second study instead (its plan from
# `python -m analysis.quasi2d.study2 plan`, its files under results/STUDY and studies/STUDY);
# LOCK=FILE takes `flock FILE` around each publication (copy and commit); LAND=CHECKOUT (with
# PUBLISH your own worktree) then merges CHECKOUT's branch into yours and fast-forwards CHECKOUT
# (fast-forward only, never forced); STOP_AT=HH:MM (UTC) starts no cell after then; ONLY="ID ..."
# runs just these points, in this order; PY and SMK name the Python and the snakemake to use.
set -u
if [ $# -gt 1 ]; then
    echo "usage: $0 [PUBLISH]  (one checkout to publish into; got $# arguments)" >&2
    exit 2
fi
PY=${PY:-/work/main/.venv/bin/python}
# this worktree's code (the root you run from), else the code beside this script (which then says
# in one line that it must be run from a root)
export PYTHONPATH=$(pwd):$(cd "$(dirname "$0")/../.." && pwd)
args=(--study "${STUDY:-quasi2d_dispersion}")
[ -n "${1:-}" ] && args+=(--publish "$1")
[ -n "${LOCK:-}" ] && args+=(--lock "$LOCK")
[ -n "${LAND:-}" ] && args+=(--land "$LAND")
[ -n "${STOP_AT:-}" ] && args+=(--stop-at "$STOP_AT")
[ -n "${ONLY+x}" ] && args+=(--only "$ONLY")
[ -n "${SMK:-}" ] && args+=(--snakemake "$SMK")
exec "$PY" -m analysis.publish "${args[@]}"
