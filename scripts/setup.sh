# Sourced by the scripts that run redrock on a work directory: strict mode, the repository
# root as the current directory, `work` (the caller's $1, else its `default_work`) and
# `redrock` (REDROCK, else the release build), which must exist.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
work=${1:-$default_work}
redrock=${REDROCK:-target/release/redrock}
test -x "$redrock" || { echo "build first: cargo build --release (or set REDROCK)" >&2; exit 2; }
mkdir -p "$work"
