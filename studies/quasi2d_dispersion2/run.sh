#!/usr/bin/env bash
# The second quasi-2D dispersion study, point by point in the order of value (config section
# quasi2d_dispersion2): the first study's runner with STUDY=quasi2d_dispersion2 (see its header).
#   usage (from the root of a worktree):  studies/quasi2d_dispersion2/run.sh [PUBLISH]
STUDY=quasi2d_dispersion2 exec "$(dirname "$0")/../quasi2d_dispersion/run.sh" "$@"
