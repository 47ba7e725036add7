#!/usr/bin/env bash
# What a newcomer waits for: clones the repository into a scratch folder, runs the README's
# two commands there with a cold target folder, and prints each step's time.
#
#   scripts/newcomer.sh [SCRATCH_DIR]     (default: a new temporary folder, removed after)
#
# The crates are taken from cargo's local registry cache (a first download adds its own
# time, not counted here); nothing else is shared with this checkout. Steps: the build
# (`cargo build` of the quickstart's binary, the first half of `cargo run -- quickstart`), the
# quickstart itself, the test build (`cargo test --no-run`) and the tests. Run it on an idle
# machine: the figures go into the README and BENCHMARKS.md.
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
scratch=${1:-}
if [ -z "$scratch" ]; then
    scratch=$(mktemp -d)
    trap 'rm -rf "$scratch"' EXIT
fi
clone=$scratch/redrock
rm -rf "$clone"
git clone --quiet "$repo" "$clone"
cd "$clone"
export CARGO_TARGET_DIR=$clone/target
unset CARGO_INCREMENTAL
commit=$(git rev-parse --short HEAD)
now() { date +%s.%N; }
declare -a names times
step() { # name, then the command
    local name=$1 start end
    shift
    start=$(now)
    "$@" >"$scratch/$name.log" 2>&1 || { echo "$name failed; see $scratch/$name.log" >&2; tail -20 "$scratch/$name.log" >&2; exit 1; }
    end=$(now)
    names+=("$name")
    times+=("$(echo "$end - $start" | bc)")
    printf '%-12s %7.1f s\n' "$name" "${times[-1]}" >&2
}
fmt() { # seconds -> "M min S s"
    local s=${1%.*}
    printf '%d min %02d s' $((s / 60)) $((s % 60))
}
step build cargo build --locked --bin redrock
step quickstart cargo run --locked -- quickstart
step test-build cargo test --workspace --locked --no-run
step tests cargo test --workspace --locked
total=0
for t in "${times[@]}"; do total=$(echo "$total + $t" | bc); done
first=$(echo "${times[0]} + ${times[1]}" | bc)
second=$(echo "${times[2]} + ${times[3]}" | bc)
echo "commit $commit on $(date -u +%Y-%m-%d), $(nproc) cores"
for i in "${!names[@]}"; do
    printf '%-12s %s\n' "${names[$i]}" "$(fmt "${times[$i]}")"
done
echo "first command (cargo run -- quickstart): $(fmt "$first")"
echo "second command (cargo test --workspace --locked): $(fmt "$second")"
echo "both: $(fmt "$total")"
grep -E '^(runs|report|replay):' "$scratch/quickstart.log" || true
grep -E 'test result:' "$scratch/tests.log" | awk '{p += $4; f += $6; i += $8} END {print p " tests passed, " f " failed, " i " ignored"}'
