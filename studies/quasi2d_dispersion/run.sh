#!/usr/bin/env bash
# Runs the quasi-2D dispersion study point by point through the workflow, in the order of value
# (`python -m analysis.quasi2d plan`), one cell at a time on one MPI rank, and after each point
# publishes its summary: copies results/quasi2d_dispersion/points/<id>/{summary.json,strobe.npz}
# into PUBLISH/studies/quasi2d_dispersion/points/<id>/ and commits it there (retrying while another
# git process holds the index lock).  A point already published is skipped; a killed run loses only
# the cell in progress (rerun this script to continue).
#
#   usage (from the root of a worktree of this repository):
#     studies/quasi2d_dispersion/run.sh [PUBLISH]          # PUBLISH: a checkout to commit into
#   detached, so that it outlives the shell:
#     setsid nohup studies/quasi2d_dispersion/run.sh /work/main > results/q2d_runner.log 2>&1 &
# Environment: STUDY=quasi2d_dispersion2 runs the second study instead (its plan from
# `python -m analysis.quasi2d.study2 plan`, its files under results/STUDY and studies/STUDY);
# LOCK=FILE takes `flock FILE` around each publication (copy and commit); LAND=CHECKOUT (with
# PUBLISH your own worktree) then merges CHECKOUT's branch into yours and fast-forwards CHECKOUT
# (fast-forward only, never forced); STOP_AT=HH:MM (UTC) starts no cell after then.
set -u
PUBLISH=${1:-}
PY=${PY:-/work/main/.venv/bin/python}
SMK=${SMK:-$(dirname "$PY")/snakemake}
STUDY=${STUDY:-quasi2d_dispersion}
LOCK=${LOCK:-}
LAND=${LAND:-}
STOP_AT=${STOP_AT:-}
export PYTHONPATH=$(pwd)
DEST=studies/$STUDY/points
mkdir -p results
if [ "$STUDY" = quasi2d_dispersion ]; then PLAN=analysis.quasi2d; else PLAN=analysis.quasi2d.study2; fi
ids=$("$PY" -m $PLAN plan --config config.yaml) || exit 2
[ -n "${ONLY:-}" ] && ids=$ONLY  # ONLY="ID ...": just these points, in this order

publish() {  # $1 = point id
    local id=$1 src=results/$STUDY/points/$1
    [ -n "$PUBLISH" ] && [ -e "$src/summary.json" ] || return 0
    mkdir -p "$PUBLISH/$DEST/$id"
    cp "$src/summary.json" "$PUBLISH/$DEST/$id/"
    for f in strobe.npz heights.npz; do [ -e "$src/$f" ] && cp "$src/$f" "$PUBLISH/$DEST/$id/"; done
    for attempt in $(seq 1 60); do
        if git -C "$PUBLISH" add "$DEST/$id" && \
           git -C "$PUBLISH" commit -q -m "${STUDY//_/ }: point $id" -- "$DEST/$id"; then
            echo "$(date -u +%FT%TZ) published $id"
            return 0
        fi
        sleep 5
    done
    echo "$(date -u +%FT%TZ) could not commit $id into $PUBLISH" >&2
}

land() {  # LAND=CHECKOUT: merge its branch into PUBLISH's, then fast-forward it to PUBLISH's
    [ -n "$LAND" ] || return 0
    local mine theirs
    mine=$(git -C "$PUBLISH" rev-parse --abbrev-ref HEAD) theirs=$(git -C "$LAND" rev-parse --abbrev-ref HEAD)
    if git -C "$PUBLISH" merge -q --no-edit "$theirs" && git -C "$LAND" merge -q --ff-only "$mine"; then
        echo "$(date -u +%FT%TZ) landed $1 on $LAND"
    else
        git -C "$PUBLISH" merge --abort 2>/dev/null
        echo "$(date -u +%FT%TZ) could not land $1 on $LAND (retried after the next cell)" >&2
    fi
}

publish_locked() {  # publish (copy, commit, land) under `flock $LOCK` when LOCK is set
    if [ -n "$LOCK" ]; then ( flock 9 && publish "$1" && land "$1" ) 9>>"$LOCK"
    else publish "$1" && land "$1"; fi
}

for id in $ids; do
    if [ -n "$STOP_AT" ] && [ "$(date -u +%H%M)" -ge "${STOP_AT/:/}" ]; then
        echo "$(date -u +%FT%TZ) $STOP_AT UTC passed: no new cell started"
        break
    fi
    if [ -n "$PUBLISH" ] && [ -e "$PUBLISH/$DEST/$id/summary.json" ]; then
        echo "$(date -u +%FT%TZ) $id already published"
        continue
    fi
    echo "$(date -u +%FT%TZ) running $id"
    "$SMK" --profile workflow/profiles/local --cores 1 \
        "results/$STUDY/points/$id/summary.json" > "results/${STUDY}_point_$id.log" 2>&1
    echo "$(date -u +%FT%TZ) $id: snakemake exit $?"
    publish_locked "$id"
done
echo "$(date -u +%FT%TZ) all points done"
