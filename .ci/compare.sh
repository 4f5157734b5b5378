#!/usr/bin/env bash
# Run every paper scenario and compare the results with the committed references
# (tests/reference/, docs/compare.md). Exit 0 when everything matches, 1 on a mismatch,
# 2/3 when `fatcosim run` could not run (bad input / FMU build failed). A run that
# diverges (run exit 1) is judged by the comparison alone: its reference says whether
# it should. Evidence of a mismatch: RESULT_DIR/_compare/.
#
#   .ci/compare.sh [RESULT_DIR]      (default results-ci, relative to the repository root)
set -uo pipefail
cd "$(dirname "$0")/.."
out="${1:-results-ci}"
start=$(date +%s.%N)

rm -rf "$out"
fatcosim run scenarios/paper/*.toml --out "$out" --quiet > "$out.run.log" 2>&1
run_status=$?
mkdir -p "$out" && mv "$out.run.log" "$out/run.log"
if [ "$run_status" -ne 0 ]; then
    echo "compare.sh: fatcosim run exited $run_status; last lines of $out/run.log:" >&2
    tail -n 30 "$out/run.log" >&2
    # still compare what was written: it names the scenarios that differ
fi

# --all: every reference must have a result (a scenario that did not run is a mismatch)
fatcosim compare "$out" tests/reference --all
status=$?
elapsed=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { print b - a }')
if [ "$status" -ne 0 ]; then
    echo "compare.sh: results differ from tests/reference; evidence (expected/actual/diff figures," \
         "overlay plots) in $(pwd)/$out/_compare/" >&2
    echo "compare.sh: if the change is intended: fatcosim compare $out tests/reference --update" >&2
fi
printf 'compare.sh: %.1f s\n' "$elapsed"
if [ "$status" -eq 0 ] && [ "$run_status" -ge 2 ]; then
    exit "$run_status"
fi
exit "$status"
