#!/usr/bin/env bash
# Shows that a change left raps's outputs as they were: runs the same commands with two raps
# binaries (or two git revisions, each built in a temporary worktree) and compares every file
# they write, byte for byte — sweep CSVs and summaries, simulate --json, the case-study
# report (Markdown, HTML, SVG figures, CSV, JSON), a fleet run's report, a sharded fleet
# sweep and its merge, an uncertainty report, `fleet ingest` of a CSV log and a GPX track,
# a generator fit, a validation report and a calibration.
#
#   scripts/compare-outputs.sh BIN_A BIN_B [OUT]       two built binaries
#   scripts/compare-outputs.sh --rev REV_A REV_B [OUT] two revisions (REV_B may be `.`,
#                                                      the working tree)
#   scripts/compare-outputs.sh --compare OUT           compare OUT/a and OUT/b again
#
# OUT (default out/compare) receives a/ and b/ with each side's files (a.log and b.log with
# what the commands said) and `diff.txt`. Wall times and rates (the reports' "in 14.0 s",
# the summaries' elapsed_s) are the only things allowed to differ; diff.txt lists the files
# that differ only there.
# Exit status 0: identical; 1: something differs (diff.txt says what).
set -euo pipefail
cd "$(dirname "$0")/.."

build_rev() { # REV DIR → path of the built binary
    local rev=$1 dir=$2
    if [[ $rev == . ]]; then
        cargo build --release -q >&2
        echo "${CARGO_TARGET_DIR:-$PWD/target}/release/raps"
        return
    fi
    git worktree add -q --detach "$dir/src" "$rev" >&2
    # Reuse this checkout's compiled dependencies where there are any.
    local own=${CARGO_TARGET_DIR:-target}
    [[ -d $own/release ]] && mkdir -p "$dir/target" && cp -a "$own/release" "$dir/target/" 2>/dev/null || true
    (cd "$dir/src" && CARGO_TARGET_DIR="$dir/target" cargo build --release -q >&2)
    echo "$dir/target/release/raps"
}

if [[ ${1:-} == --compare ]]; then
    OUT=${2:?usage: $0 --compare OUT}
elif [[ ${1:-} == --rev ]]; then
    [[ $# -ge 3 ]] || { echo "usage: $0 --rev REV_A REV_B [OUT]" >&2; exit 2; }
    work=$(mktemp -d)
    trap 'git worktree remove --force "$work/a/src" 2>/dev/null || true; git worktree remove --force "$work/b/src" 2>/dev/null || true; rm -rf "$work"' EXIT
    mkdir -p "$work/a" "$work/b"
    A=$(build_rev "$2" "$work/a")
    B=$(build_rev "$3" "$work/b")
    OUT=${4:-out/compare}
else
    [[ $# -ge 2 ]] || { echo "usage: $0 BIN_A BIN_B [OUT]" >&2; exit 2; }
    A=$(realpath "$1")
    B=$(realpath "$2")
    OUT=${3:-out/compare}
fi
if [[ ${1:-} != --compare ]]; then
    [[ -x $A && -x $B ]] || { echo "not executables: $A $B" >&2; exit 2; }
fi

# Each side runs in its own folder so relative outputs land apart; inputs come from here.
run_side() { # BIN DIR
    local raps=$1 d=$2 repo=$PWD log
    rm -rf "$d" && mkdir -p "$d"
    log=$(realpath "$d").log
    : > "$log"
    if ! (
        set -e
        cd "$d"
        export RAPS_CPU_PATH=${RAPS_CPU_PATH:-}
        "$raps" simulate --cycle general --design EV12_8DA_A:2:0.70:0.75 --json > simulate.json 2>> "$log"
        "$raps" simulate --cycle industry_partner --json --trace trace.csv > simulate-conventional.json 2>> "$log"
        "$raps" sweep --cycle nycc --cycle industry_partner --soc-step 0.05 --backend cpu --out sweep.csv >> "$log" 2>&1
        for k in 0 1 2; do
            "$raps" sweep --cycle nycc --soc-step 0.05 --backend cpu --shard $k/3 --out shard$k.csv >> "$log" 2>&1
        done
        "$raps" merge --out merged.csv shard0.csv shard1.csv shard2.csv >> "$log" 2>&1
        "$raps" study --backend cpu --out study >> "$log" 2>&1
        "$raps" fleet run "$repo/fleets/example.toml" --backend cpu --out fleet >> "$log" 2>&1
        for k in 0 1; do
            "$raps" fleet sweep "$repo/fleets/example.toml" --backend cpu --shard $k/2 --out fleet$k.csv >> "$log" 2>&1
        done
        "$raps" fleet merge --out fleet-merged.csv fleet0.csv fleet1.csv >> "$log" 2>&1
        "$raps" uncertainty --distributions "$repo/tests/data/calib/distributions.toml" --cycle nycc \
            --scenarios 64 --grid-step 0.1 --backend cpu --out uncertainty >> "$log" 2>&1
        "$raps" fleet ingest "$repo/fleets/example/van01_telematics.csv" --out ingest >> "$log" 2>&1
        "$raps" fleet ingest "$repo/fleets/example/van02_track.gpx" --out ingest-gpx >> "$log" 2>&1
        "$raps" fit-generator "$repo/tests/data/calib/bench.csv" --out gen --vehicle-out van.toml >> "$log" 2>&1
        "$raps" validate "$repo/tests/data/calib/log.csv" --vehicle van.toml \
            --design EV12_8DA_A:2:0.70:0.80 --out val > validate.txt 2>> "$log"
        "$raps" validate "$repo/tests/data/calib/log.csv" --vehicle van.toml --json > validate.json 2>> "$log"
        "$raps" calibrate --observations "$repo/tests/data/calib/observations.toml" --vehicle van.toml \
            --fit vehicle.engine.resist_torque_nm=5..60 --fit vehicle.engine.willans_e=0.25..0.45 \
            --backend cpu --out calibrated.toml --json-out calibrated.json >> "$log" 2>&1
    ); then
        echo "a command failed with $raps; its output is in $log:" >&2
        tail -5 "$log" >&2
        exit 2
    fi
}

if [[ ${1:-} != --compare ]]; then
    mkdir -p "$OUT"
    echo "A: $A" >&2
    run_side "$A" "$OUT/a"
    echo "B: $B" >&2
    run_side "$B" "$OUT/b"
fi

# What carries wall time, not results: durations ("14.0 s", "in 1.5 s"), rates
# ("8.525e7 design-steps/s", "70.0 M design-steps/s") and the JSON fields that hold seconds are replaced by `N`
# on both sides before comparing; everything else must match byte for byte.
normalise() {
    sed -E \
        -e 's/[0-9]+(\.[0-9]+)? s([^A-Za-z]|$)/N s\2/g' \
        -e 's/[0-9.]+(e[0-9+-]+)?( [kMGT])? design-(steps|days)\/s/N design-\3\/s/g' \
        -e 's/"(elapsed_s|eval_seconds|seconds[a-z_]*)": [0-9.eE+-]+/"\1": N/g' "$1"
}
report="$OUT/diff.txt"
: > "$report"
status=0
while IFS= read -r -d '' f; do
    rel=${f#"$OUT/a/"}
    other="$OUT/b/$rel"
    if [[ ! -f $other ]]; then
        echo "only in A: $rel" >> "$report"; status=1; continue
    fi
    if ! cmp -s "$f" "$other"; then
        if cmp -s <(normalise "$f") <(normalise "$other"); then
            echo "same apart from timings: $rel" >> "$report"
        else
            echo "DIFFERS: $rel" >> "$report"
            diff <(normalise "$f") <(normalise "$other") | head -20 >> "$report" || true
            status=1
        fi
    fi
done < <(find "$OUT/a" -type f -print0 | sort -z)
while IFS= read -r -d '' f; do
    rel=${f#"$OUT/b/"}
    [[ -f $OUT/a/$rel ]] || { echo "only in B: $rel" >> "$report"; status=1; }
done < <(find "$OUT/b" -type f -print0 | sort -z)
files=$(find "$OUT/a" -type f | wc -l)
if [[ $status == 0 ]]; then
    echo "identical: $files files (apart from wall times; see $report)"
else
    echo "outputs differ: see $report"
fi
exit $status
