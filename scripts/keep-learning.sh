#!/usr/bin/env bash
# Issue 40, part 5: can CONE learn past random search, and past conventional NE, once burst
# mutation and the best evaluated controller exist? One step per call; finished runs are
# kept, so an interrupted step resumes.
#
#   scripts/keep-learning.sh STEP [WORK_DIR]     (STEP: medium P500 P500-cone; WORK_DIR:
#                                                 target/keep-learning)
#
#   medium    the medium preset at the default (calibrated (2), burst on), structure 5,
#             3 runs at experiment seed 1 (the seeds of calibration 2's step F, so the runs
#             pair with F's): CONE over burst off/stagnation x deploy_from
#             elite/best_controller x cone_selection slot/subpopulation (8 points),
#             conventional NE over burst off/stagnation, random search once; the sensitivity
#             analysis of each sweep with random search joining every point, and the report
#             of each point (its own runs);
#   P500      the 500-generation slice at the default: structure 5, 3 runs each of
#             conventional NE, CONE and random search (the paper preset);
#   P500-cone CONE on the same slice at the medium sweep's best CONE reading, named in
#             $WORK/medium/best-cone.txt (written by the medium step: the point whose final
#             teams' mean test RRVG is highest, ties to the earlier point). Skipped when that
#             reading is the default (and then writes P500-cone-skipped.txt for the findings
#             page).
#
# Each step prints `experiment status` before and after, and copies its tables and four
# plots to docs/keep-learning/ (the runs are too large to keep); scripts/findings-keep-learning.sh
# turns them into the section "Does evolution keep learning?" of docs/findings.md.
default_work=target/keep-learning
step=${1:?"usage: scripts/keep-learning.sh STEP [WORK_DIR] (STEP: medium P500 P500-cone)"}
shift
# shellcheck source=scripts/setup.sh
. "$(dirname "$0")/setup.sh"
tables=${KEEP_LEARNING_TABLES:-docs/keep-learning}
mkdir -p "$tables"
preset=${KEEP_LEARNING_PRESET:-medium}
long_preset=${KEEP_LEARNING_LONG_PRESET:-paper}
jobs=${JOBS:-2}

run() { # a command as printed: "redrock ..."; exit 3 (partial) is reported, not fatal
    echo "+ $1" >&2
    local status=0
    # shellcheck disable=SC2086 # the commands are split into words on purpose
    "$redrock" ${1#redrock } >"$work/last.out" || status=$?
    [ "$status" = 0 ] || [ "$status" = 3 ] || exit "$status"
}
status() { # an experiment or sweep directory
    for d in "$1" "$1"/*/; do
        if [ -f "$d/experiment.toml" ]; then
            "$redrock" sim experiment status "$d" >&2 || true
        fi
    done
}
experiment() { # out-dir, then the rest of the experiment command
    local out=$1
    shift
    # The last of a million shards is empty: this lays the experiment out and runs nothing.
    # shellcheck disable=SC2086
    "$redrock" sim experiment "$@" --out "$out" --shard 1000000/1000000 >/dev/null 2>&1 || true
    status "$out"
    run "redrock sim experiment $* --jobs $jobs --resume --out $out"
    status "$out"
}
keep_plots() { # report-dir name
    mkdir -p "$tables/$2-plots"
    for plot in evolution_test_rrvg evolution_test_evaluated evolution_gene_spread \
        evolution_repeatability evolution_bursts; do
        [ -f "$1/plots/$plot.svg" ] && cp "$1/plots/$plot.svg" "$tables/$2-plots/"
    done
    return 0
}

slice="--structures 5 --runs 3 --seed 1"
case $step in
medium)
    m=$work/medium
    experiment "$m/cone" --preset "$preset" $slice --methods cone \
        --vary evolution.burst=off,stagnation --vary evolution.deploy_from=elite,best_controller \
        --vary evolution.cone_selection=slot,subpopulation
    experiment "$m/conventional" --preset "$preset" $slice --methods conventional \
        --vary evolution.burst=off,stagnation
    experiment "$m/random-search" --preset "$preset" $slice --methods random-search
    for sweep in cone conventional; do
        run "redrock analyze sensitivity $m/$sweep --baseline $m/random-search --out $m/$sweep-sensitivity"
        cp "$m/$sweep-sensitivity/sensitivity.md" "$tables/medium-$sweep-sensitivity.md"
        cp "$m/$sweep-sensitivity/tables/points.csv" "$tables/medium-$sweep-points.csv"
    done
    # The report of each point. Random search is beside every point in the sensitivity
    # tables above; a report keeps runs of different configs apart (one report each, never
    # pooled), and a point's config differs from random search's wherever it sets a reading
    # other than the default, so the point's report is of its own runs.
    for p in "$m"/cone/*/ "$m"/conventional/*/; do
        [ -f "$p/experiment.toml" ] || continue
        name=$(basename "$(dirname "$p")")-$(basename "$p")
        rm -rf "$m/reports/$name"
        run "redrock analyze report $p --out $m/reports/$name"
        cp "$m/reports/$name/report.md" "$tables/medium-$name-report.md"
        keep_plots "$m/reports/$name" "medium-$name"
    done
    # The best CONE reading: the point with the highest mean final test RRVG (the sweep's
    # points table; ties to the earlier point).
    python3 - "$m/cone-sensitivity/tables/points.csv" >"$m/best-cone.txt" <<'PYEOF'
import csv, sys
best = None
with open(sys.argv[1]) as f:
    rows = csv.DictReader(f)
    keys = [k for k in rows.fieldnames if k.startswith("evolution.")]
    for row in rows:
        if row["set"] == "CONE" and row["mean_rrvg"]:
            mean = float(row["mean_rrvg"])
            if best is None or mean > best[0]:
                best = (mean, [f"{k}={row[k]}" for k in keys])
print(" ".join("--set " + s for s in best[1]))
PYEOF
    echo "best CONE reading: $(cat "$m/best-cone.txt")" >&2
    cp "$m/best-cone.txt" "$tables/medium-best-cone.txt"
    ;;
P500)
    p=$work/P500
    experiment "$p" --preset "$long_preset" $slice --methods conventional,cone,random-search
    run "redrock analyze report $p --out $p-report"
    cp "$p-report/report.md" "$tables/P500-report.md"
    keep_plots "$p-report" P500
    ;;
P500-cone)
    best=$(cat "$work/medium/best-cone.txt")
    default_reading="--set evolution.burst=stagnation --set evolution.deploy_from=elite --set evolution.cone_selection=slot"
    if [ "$best" = "$default_reading" ]; then
        echo "the medium sweep's best CONE reading is the default: nothing to run" >&2
        # The findings page says so from this file (it runs nothing itself).
        echo "$best" >"$tables/P500-cone-skipped.txt"
        exit 0
    fi
    rm -f "$tables/P500-cone-skipped.txt"
    p=$work/P500-cone
    # shellcheck disable=SC2086
    experiment "$p" --preset "$long_preset" $slice --methods cone $best
    # Beside the default slice's conventional NE and random search (not its CONE runs, which
    # would pool with these as one method).
    run "redrock analyze report $p $(echo "$work"/P500/conventional-*.mcap "$work"/P500/random-search-*.mcap) --out $p-report"
    cp "$p-report/report.md" "$tables/P500-cone-report.md"
    keep_plots "$p-report" P500-cone
    echo "$best" >"$tables/P500-cone-reading.txt"
    ;;
*)
    echo "unknown step $step (medium P500 P500-cone)" >&2
    exit 2
    ;;
esac
