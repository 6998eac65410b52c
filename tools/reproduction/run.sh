#!/bin/sh
# Part B of REPRODUCTION.md in one command: eight maps (500 and 1,000 niches, seeds 1-4, 60,000
# evaluations each), M-BOA on every map under the 22 cases of S0-S4 with both presets, the
# statistics and the figures. Every step skips what is already done, so running it again after a
# stop continues where it stopped; each step's start and end go to DIR/progress.log. About 8-10
# hours on 2 cores; the earlier reduced run was SIZES=100,200 BUDGET=10000 BATCH=12.
#
#   tools/reproduction/run.sh [DIR]          (default DIR: reproduction)
#
# BIN names the directory of the release binaries (default target/release); SIZES, REPEATS,
# BUDGET and BATCH change the scale (see REPRODUCTION.md for why these values); FLAGS adds
# flags to every map's `gaitmap-master run` (e.g. FLAGS="--duration 1" for a smoke test).
set -eu

DIR=${1:-reproduction}
BIN=${BIN:-target/release}
SIZES=${SIZES:-500,1000}
REPEATS=${REPEATS:-4}
BUDGET=${BUDGET:-60000}
BATCH=${BATCH:-60}
FLAGS=${FLAGS:-}
E="$BIN/gaitmap-experiments"

mkdir -p "$DIR"
LOG="$DIR/progress.log"

# Runs one step, its output appended to DIR/steps.log, its start, end and seconds to the log.
step() {
    start=$(date +%s)
    echo "$(date -u +%Y-%m-%dT%H:%M:%SZ) start $*" >>"$LOG"
    "$@" >>"$DIR/steps.log" 2>&1
    echo "$(date -u +%Y-%m-%dT%H:%M:%SZ) done  $* ($(($(date +%s) - start)) s)" >>"$LOG"
}

step "$E" maps "$DIR" --sizes "$SIZES" --repeats "$REPEATS" -- \
    --budget "$BUDGET" --batch-size "$BATCH" --scheduling pipelined $FLAGS
step "$E" adapt "$DIR" --preset mailer2021
step "$E" adapt "$DIR" --preset cully2015
step "$E" stats "$DIR"
step "$E" figures "$DIR"
echo "$(date -u +%Y-%m-%dT%H:%M:%SZ) finished" >>"$LOG"
