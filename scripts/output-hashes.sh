#!/usr/bin/env bash
# Hashes the outputs of a fixed set of runs: every method, two structures, each record
# level, both discovery readings. An optimization must leave every hash unchanged; run this
# before and after and diff the two lists:
#   scripts/output-hashes.sh target/release/redrock > before.txt   (then after.txt; diff)
# The binary defaults to target/release/redrock. Takes about a minute in a release build.
set -euo pipefail
redrock=${1:-target/release/redrock}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
run() {
    local name=$1
    shift
    "$redrock" sim run "$@" --out "$dir/$name.mcap" >/dev/null
    printf '%s  %s\n' "$(sha256sum "$dir/$name.mcap" | cut -d' ' -f1)" "$name"
}
for structure in 2 8; do
    for level in summary events frames; do
        run "heuristic-Q-s$structure-$level" --method heuristic --group Q \
            --structure "$structure" --seed 3 --record "$level"
        run "heuristic-F-s$structure-$level-activities" --method heuristic --group F \
            --structure "$structure" --seed 3 --record "$level" \
            --set model.discovery=activities
    done
    for method in conventional cone; do
        for level in summary frames; do
            run "$method-s$structure-$level" --method "$method" --structure "$structure" \
                --seed 3 --preset smoke --record "$level"
        done
        run "$method-s$structure-activities" --method "$method" --structure "$structure" \
            --seed 3 --preset smoke --set model.discovery=activities
    done
done
