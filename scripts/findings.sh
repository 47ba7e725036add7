#!/usr/bin/env bash
# Regenerates docs/findings.md: what redrock finds today, every figure copied verbatim from a
# report or a comparison that the command printed above its section reproduces.
#
#   scripts/findings.sh [WORK_DIR]        (default WORK_DIR: target/findings)
#
# Runs, with the release binary (cargo build --release first):
#   1. the quick experiment under both readings of section 8.2 (model.discovery), compared;
#   2. the medium slice (structures 1, 5, 9) under the default reading, reported;
#   3. the sensitivity sweep: the heuristic grid (27 groups x 10 structures x 5 runs) and
#      short NE runs (2 generations of 10 x 1000 iterations, 3 runs) at every point of
#      world.valued_rocks x model.discovery, then `analyze sensitivity`;
#   4. `analyze cycle` on one run of each method of the quick experiment (a heuristic one
#      recorded again with frames, for its detection times);
#   5. the calibration's predictions at its chosen point, today's defaults: the medium slice,
#      the quick experiment compared with the one on the old defaults, and the paper's 500
#      generations for structure 5 (P500=run|keep|skip; keep, the default, reports the runs
#      already there, finished or not; QUICK_CALIBRATED=skip leaves the quick one out);
#   6. scripts/findings-learning.sh: the readings of issue 29 swept, "Does evolution learn?"
#      (LEARNING=keep copies it from the page as it is, LEARNING=skip leaves it out);
#   7. scripts/findings-calibration-2.sh: the second calibration's section, from the tables
#      committed in docs/calibration-2/ (CALIBRATION2=skip leaves it out);
# then writes docs/findings.md. Finished runs are kept, so an interrupted call resumes.
# Time on this 2-core machine: see BENCHMARKS.md ("scripts/findings.sh", about two hours). QUICK_PRESET and MEDIUM_PRESET
# (e.g. smoke) try the script itself in seconds; their output is not findings. MEDIUM=skip
# leaves the medium slice out (its section then says so and how to add it); MEDIUM=keep
# copies that section from the page as it is, saying from which commit. SWEEP=skip leaves
# the sweep out; SWEEP=keep copies its section likewise. CALIBRATION=run|keep|skip: the
# calibration (scripts/calibration.sh; keep, the default, reports its outputs in
# CALIBRATION_DIR, default target/calibration, or copies its section from the page when they
# are not there) and the medium slice at its chosen point (CALIBRATED_MEDIUM=skip leaves that
# out). P500=keep copies the 500-generation section from the page when its runs are not here.
default_work=target/findings
# shellcheck source=scripts/setup.sh
. "$(dirname "$0")/setup.sh"
# shellcheck source=scripts/markdown.sh
. scripts/markdown.sh # setup.sh made the repository root the current directory

# Each section's command, run exactly as printed in docs/findings.md. Every section but the
# calibration's ran on the defaults before the calibration, pinned here as configs/uncalibrated.toml
# (the calibration made its chosen point the default).
uncal=configs/uncalibrated.toml
quick_algorithm="redrock sim experiment --preset ${QUICK_PRESET:-quick} --config $uncal --out $work/quick-algorithm --jobs 2 --resume"
quick_activities="redrock sim experiment --preset ${QUICK_PRESET:-quick} --config $uncal --out $work/quick-activities --jobs 2 --resume --set model.discovery=activities"
compare="redrock analyze compare $work/quick-algorithm $work/quick-activities --out $work/compare"
medium="redrock sim experiment --preset ${MEDIUM_PRESET:-medium} --structures 1,5,9 --config $uncal --out $work/medium --jobs 2 --resume"
medium_report="redrock analyze report $work/medium --out $work/medium-report"
quick_report="redrock analyze report $work/quick-algorithm --out $work/quick-report"
vary="--vary world.valued_rocks=1250,2500,5000,10000,20000,40000 --vary model.discovery=algorithm,activities"
sweep_heuristic="redrock sim experiment --preset ${QUICK_PRESET:-quick} --methods heuristic --runs 5 --heuristic-record summary --config $uncal $vary --out $work/sweep-heuristic --jobs 2 --resume"
sweep_ne="redrock sim experiment --preset ${QUICK_PRESET:-quick} --methods conventional,cone --runs 3 --record summary --set evolution.generations=2 --set evolution.epochs=10 --set evolution.epoch_iterations=1000 --set evolution.test_every=1 --config $uncal $vary --out $work/sweep-ne --jobs 2 --resume"
sensitivity="redrock analyze sensitivity $work/sweep-heuristic $work/sweep-ne --out $work/sensitivity"
cycle_run="redrock sim run --group U --structure 5 --seed 1 --record frames --config $uncal --out $work/cycle-U-s5.mcap"
cycle="redrock analyze cycle $work/cycle-U-s5.mcap $work/quick-algorithm/conventional-s5-r00.mcap $work/quick-algorithm/cone-s5-r00.mcap"

# The calibration (docs/calibration.md) runs as its own script, every step's values taken
# from the step before by the pre-registered rules; CALIBRATION=run runs it (about an hour
# and a half on 2 cores), keep (the default) reports the outputs already in $cal, skip
# leaves the section out.
cal=${CALIBRATION_DIR:-target/calibration}
if [ "${CALIBRATION:-keep}" = run ]; then
    REDROCK=$redrock scripts/calibration.sh "$cal" 2>"$work/calibration.log"
fi
calibrated_medium="redrock sim experiment --preset ${MEDIUM_PRESET:-medium} --structures 1,5,9 --config configs/calibrated-1.toml --out $work/medium-calibrated --jobs 2 --resume"
calibrated_medium_report="redrock analyze report $work/medium-calibrated --out $work/medium-calibrated-report"
# The quick experiment at today's (calibrated) defaults, beside the one on the old defaults.
quick_calibrated="redrock sim experiment --preset ${QUICK_PRESET:-quick} --out $work/quick-calibrated --jobs 2 --resume"
quick_calibrated_report="redrock analyze report $work/quick-calibrated --out $work/quick-calibrated-report"
compare_calibrated="redrock analyze compare $work/quick-algorithm $work/quick-calibrated --out $work/compare-calibrated"
# The paper's 500 generations for one structure, 3 runs per method: about 6 hours on 2
# cores, so P500=run runs it (resumable); keep (the default) reports the runs already in
# $work/paper500-calibrated, finished or not, with `experiment status`; skip leaves it out.
paper500="redrock sim experiment --preset paper --methods conventional,cone --structures 5 --runs 3 --config configs/calibrated-1.toml --out $work/paper500-calibrated --jobs 2 --resume"
paper500_report="redrock analyze report $work/paper500-calibrated --out $work/paper500-calibrated-report"
paper500_status="redrock sim experiment status $work/paper500-calibrated"

commands=("$quick_algorithm" "$quick_activities" "$compare" "$quick_report" "$cycle_run" "$cycle")
case "${MEDIUM:-run}" in skip | keep) ;; *) commands+=("$medium" "$medium_report") ;; esac
case "${SWEEP:-run}" in skip | keep) ;; *) commands+=("$sweep_heuristic" "$sweep_ne" "$sensitivity") ;; esac
if [ "${CALIBRATION:-keep}" != skip ] && [ -f configs/calibrated-1.toml ] && [ "${CALIBRATED_MEDIUM:-run}" = run ]; then
    commands+=("$calibrated_medium" "$calibrated_medium_report")
fi
if [ "${CALIBRATION:-keep}" != skip ] && [ -f configs/calibrated-1.toml ]; then
    [ "${QUICK_CALIBRATED:-run}" = skip ] || commands+=("$quick_calibrated" "$quick_calibrated_report" "$compare_calibrated")
    case "${P500:-keep}" in
        run) commands+=("$paper500" "$paper500_report" "$paper500_status") ;;
        keep) [ -f "$work/paper500-calibrated/experiment.toml" ] && commands+=("$paper500_report" "$paper500_status") ;;
    esac
fi

for c in "${commands[@]}"; do
    echo "+ $c" >&2
    status=0
    # shellcheck disable=SC2086 # the commands are split into words on purpose
    "$redrock" ${c#redrock } >"$work/last.out" || status=$?
    # An analysis of damaged or partial runs says so with exit 3 and is still reported.
    [ "$status" = 0 ] || [ "$status" = 3 ] || exit "$status"
    case "$c" in
        "$cycle") cp "$work/last.out" "$work/cycle.txt" ;;
        "$paper500_status") cp "$work/last.out" "$work/paper500-status.txt" ;;
        *) cat "$work/last.out" >&2 ;;
    esac
done
previous_commit=$(git log -1 --format=%h -- docs/findings.md)
previous_page=$(git show "$previous_commit:docs/findings.md")
# The commit the previous page was generated at (its header names it).
previous_generated=$(printf '%s\n' "$previous_page" | sed -n 's/^(commit \([0-9a-f]*\)).*/\1/p' | awk 'NR == 1')
previous_generated=${previous_generated:-$previous_commit}

# The previous page's lines after the first one starting with $1, up to (not including) the
# next line starting with any of the other arguments, a heading of $1's level or higher, or
# the learning section's marker: a section whose runs are not here is kept from it.
kept() {
    printf '%s\n' "$previous_page" | awk -v start="$1" -v stops="$(printf '%s\n' "${@:2}")" '
        BEGIN { n = split(stops, stop, "\n"); level = index(start, " ") }
        !on && index($0, start) == 1 { on = 1; next }
        !on { next }
        /^<!-- (learning|calibration-2):begin/ { exit }
        /^#/ && index($0, " ") <= level { exit }
        { for (i = 1; i <= n; i++) if (stop[i] != "" && index($0, stop[i]) == 1) exit; print }'
}
# A kept section without its verdicts: the body of each subsection titled "The paper's claims
# on this data" or "Verdicts" becomes a note. Those verdicts were decided by the tests of the
# commit that generated the section, and the tests have changed since (issue 31: a design too
# small to decide a claim said "not shown" or "contradicted" where it now says it cannot
# decide), so only figures are carried over. A second pass keeps the note as it is.
without_verdicts() {
    awk '
        skip && /^#/ && index($0, " ") <= skip { skip = 0 }
        skip { next }
        /^#+ (The paper.s claims on this data|Verdicts)$/ {
            print; print ""
            print "Not carried over: these verdicts were decided by the tests of the commit that"
            print "generated this section, which could not say when its design was too small to"
            print "decide a claim (issue 31). Running the section again decides them with today" "\047" "s tests."
            print ""
            skip = index($0, " "); next
        }
        { print }'
}
# Says where a kept section comes from, unless its text already names the commit it was kept from.
kept_note() { # $1: the kept text, $2: what was not run again, $3: the switch that keeps it
    if printf '%s\n' "$1" | grep -q '^Kept from the page of commit'; then return 0; fi
    cat <<EOF
Kept from the page of commit $previous_generated: $2 not run again for this version
(\`$3 scripts/findings.sh\`; its runs were not on the machine), so its tables are in that
commit's report format, and its verdicts are not carried over.

EOF
}

out=docs/findings.md
{
    cat <<EOF
# What redrock finds

Generated by \`scripts/findings.sh\` on $(date -u +%Y-%m-%d) with redrock $("$redrock" --version | cut -d' ' -f2)
(commit $(git rev-parse --short HEAD)). Nothing below is typed by hand: each section is copied
from the report or comparison that the command above it writes. The model and every reading
of the paper behind these figures are in [model.md](model.md); the paper's own figures are in
\`shared/spec/\`.

Each section names the configuration it ran at. The first six ran on the defaults before the
first calibration (\`configs/uncalibrated.toml\`: 10 000 valued rocks, the structure table as
written, the lander at the centre of the base, heuristic FOV 9), and their commands name that
file; the first calibration then made its chosen point the default (section "Calibration",
with its predictions). "Does evolution learn?" and "Calibration 2" ran at that point
(\`configs/calibrated-1.toml\`). Issue 40 made the second calibration's point the default
(\`configs/calibrated-2.toml\`, with burst mutation on); "Does evolution keep learning?" runs
at it.

## The paper's claims under the default reading (quick experiment)

\`$quick_algorithm\`, then \`$quick_report\`:

EOF
    section "$work/quick-report/report.md" "## The paper's claims on this data" |
        awk '/^#### /{stop = 1} !stop'
    cat <<EOF

## Which conclusions depend on the reading of section 8.2 (quick experiment, both readings)

\`$quick_activities\`, then \`$compare\`:

EOF
    section "$work/compare/compare.md" "## Claims"
    echo
    section "$work/compare/compare.md" "## Best heuristic group type per structure"
    echo
    section "$work/compare/compare.md" "## Best teams' castes" | grep -v '^!\['
    cat <<EOF

## Tables 8 and 9 under the default reading (quick experiment)

From \`$quick_report\`:

EOF
    section "$work/quick-report/report.md" "## Tables 8 and 9"
    cat <<EOF

## Neuro-evolution at the paper's evaluation budget (medium slice, structures 1, 5, 9)

\`$medium\`, then \`$medium_report\`:

EOF
    if [ "${MEDIUM:-run}" = keep ]; then
        # The section as the previous page has it, from its first table on; if that page
        # kept it too, the commit that generated it is the one it names.
        kept=$(git show "$previous_commit:docs/findings.md" |
            awk '/^## Neuro-evolution at the paper/ { on = 1; next } on && /^## / { on = 0 } on')
        generated=$(printf '%s\n' "$kept" | sed -n 's/^Kept from the page of commit \([0-9a-f]*\).*/\1/p' | awk 'NR == 1')
        generated=${generated:-$previous_commit}
        cat <<EOF
Kept from the page of commit $generated: the medium slice was not run again for this
version (\`MEDIUM=keep scripts/findings.sh\`), so its tables are in that commit's report
format (without the supply columns), and its verdicts are not carried over.

EOF
        printf '%s\n' "$kept" | awk '/^### / { on = 1 } on' | without_verdicts
    elif [ "${MEDIUM:-run}" = skip ]; then
        cat <<EOF
Not in this version of the page: the medium slice was not run when it was generated
(\`MEDIUM=skip scripts/findings.sh\`). \`scripts/findings.sh\` without \`MEDIUM=skip\` runs it
(about an hour on 2 cores, BENCHMARKS.md) and fills this section in.
EOF
    else
        section "$work/medium-report/report.md" "## Configuration"
        section "$work/medium-report/report.md" "## Learning curves" | grep -v '^!\['
        echo
        section "$work/medium-report/report.md" "## Tables 8 and 9"
        echo
        section "$work/medium-report/report.md" "## The paper's claims on this data" |
            awk '/^#### /{stop = 1} !stop'
    fi
    cat <<EOF

## Where a rock's time goes (one run of each method, structure 5)

\`$cycle_run\`, then \`$cycle\`:

\`\`\`
EOF
    cat "$work/cycle.txt"
    echo '```'
    if [ "${SWEEP:-run}" = keep ]; then
        text=$(kept "## Sensitivity: the valued supply")
        printf '\n%s\n\n' "$(printf '%s\n' "$previous_page" | grep -m1 '^## Sensitivity: the valued supply')"
        kept_note "$text" "the sensitivity sweep was" SWEEP=keep
        printf '%s\n' "$text" | sed '1{/^$/d}' | without_verdicts
    elif [ "${SWEEP:-run}" != skip ]; then
        cat <<EOF

## Sensitivity: the valued supply and the reading of section 8.2

\`$sweep_heuristic\` (wall time $(span "$work/sweep-heuristic"), from its run files), \`$sweep_ne\` (wall time $(span "$work/sweep-ne"), from its run files), then \`$sensitivity\`:

EOF
        section "$work/sensitivity/sensitivity.md" "## Results per point"
        echo
        section "$work/sensitivity/sensitivity.md" "## Verdicts"
        echo
        section "$work/sensitivity/sensitivity.md" "## What changes along each key"
    fi
    if [ "${CALIBRATION:-keep}" != skip ] && [ -f configs/calibrated-1.toml ]; then
    if [ -f "$cal/calibrate-replicates/calibration.md" ]; then
        prereg=$(git log --diff-filter=A --format=%h -- docs/calibration.md | tail -1)
        cat <<EOF

## Calibration: the heuristic tables fitted, the neuro-evolution results predicted

Pre-registered in [calibration.md](calibration.md), committed at $prereg before the first
calibration run. \`scripts/calibration.sh $cal\` ran these steps, each taking its values
from the tables of the step before:

EOF
        sed -n 's/^+ \(.*\)$/- `\1`/p' "$cal/script.log" 2>/dev/null || true
        cat <<EOF

Wall times, each from its run files: coarse $(span "$cal/coarse"), coarse at 40 000
valued rocks $(span "$cal/coarse-40000"), fine $(span "$cal/fine"), fine FOV
$(span "$cal/fine-fov"), replicates $(span "$cal/replicate-1"),
$(span "$cal/replicate-2") and $(span "$cal/replicate-3").

### The coarse sweep's ten first-ranked points, and today's defaults

EOF
        awk '/^## Ranking/ { on = 1; next } on && /^\| [0-9]+ \|/ { n++; if (n > 10) next } on && /^$/ && n { exit } on' \
            "$cal/calibrate-coarse/calibration.md"
        grep -F 'world.valued_rocks=10000, heuristic.fov_voxels=9, model.discovery=algorithm, detection.false_positives=true |' \
            "$cal/calibrate-coarse/calibration.md" || true
        cat <<EOF

### Both sweeps: the fifteen first-ranked points

EOF
        awk '/^## Ranking/ { on = 1; next } on && /^\| [0-9]+ \|/ { n++; if (n > 15) next } on && /^$/ && n { exit } on' \
            "$cal/calibrate/calibration.md"
        cat <<EOF

### The three first-ranked points again, with fresh seeds (experiment seed 2)

The chosen point is the first-ranked replicate.

EOF
        section "$cal/calibrate-replicates/calibration.md" "## Ranking"
        echo
        section "$cal/calibrate-replicates/calibration.md" "## Table 8 at the first-ranked point"
        if [ -f "$work/medium-calibrated-report/report.md" ]; then
            cat <<EOF

### Predictions at the chosen point: the medium slice (structures 1, 5, 9)

Never used to choose: \`$calibrated_medium\`, then \`$calibrated_medium_report\`.

EOF
            # One level further down: these sit under the predictions' heading.
            section "$work/medium-calibrated-report/report.md" "## Learning curves" |
                grep -v '^!\[' | sed 's/^#/##/'
            echo
            section "$work/medium-calibrated-report/report.md" "## Tables 8 and 9" | sed 's/^#/##/'
            echo
            section "$work/medium-calibrated-report/report.md" "## Table 10" | sed 's/^#/##/'
            echo
            # The default afterwards (docs/calibration.md): computed from the runs, not typed.
            conv_supply=$("$redrock" analyze summary "$work/medium-calibrated" --format csv 2>/dev/null |
                awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "supply_fraction") c = i; next }
                         $3 == "conventional" && $c != "" { s += $c; n++ }
                         END { if (n) printf "%.3f %d", s / n, n; else print "none 0" }')
            read -r conv_mean conv_n <<<"$conv_supply"
            if awk -v m="$conv_mean" 'BEGIN { exit !(m != "none" && m < 0.9) }'; then
                verdict="below 0.9: with the chosen point's objective below the old defaults' (above), the rule of docs/calibration.md makes the chosen point the default configuration, and \`configs/uncalibrated.toml\` keeps the values before"
            else
                verdict="not below 0.9: by the rule of docs/calibration.md the old defaults stay"
            fi
            cat <<EOF
**The default afterwards.** Conventional NE's mean supply fraction on this slice:
$conv_mean over $conv_n runs, $verdict.

EOF
            section "$work/medium-calibrated-report/report.md" "## The paper's claims on this data" |
                awk '/^#### /{stop = 1} !stop' | sed 's/^#/##/'
        else
            cat <<EOF

### Predictions at the chosen point: not in this version of the page

The medium slice at the chosen point (\`$calibrated_medium\`, then
\`$calibrated_medium_report\`) had not finished when this page was generated
(\`CALIBRATED_MEDIUM=skip\`): the held-out results (Tables 9 and 10, C2, C3, C5, C6, the
learning curves and the NE supply fractions) are not shown yet.
EOF
        fi
    elif [ "${CALIBRATION:-keep}" = keep ] &&
        printf '%s\n' "$previous_page" | grep -q '^## Calibration: the heuristic tables fitted'; then
        # The calibration's outputs are not here: its section, with the predictions whose runs
        # are not here either, as the previous page has it.
        text=$(kept "## Calibration: the heuristic tables fitted" \
            "### Predictions at the chosen point: the quick experiment" \
            "### Predictions at the chosen point: the paper's 500")
        printf '\n## Calibration: the heuristic tables fitted, the neuro-evolution results predicted\n\n'
        kept_note "$text" "the calibration (and the medium slice at its chosen point) were" CALIBRATION=keep
        printf '%s\n' "$text" | sed '1{/^$/d}' | without_verdicts
    fi
        if [ -f "$work/compare-calibrated/compare.md" ]; then
            cat <<EOF

### Predictions at the chosen point: the quick experiment (all ten structures), beside the old defaults

Never used to choose: \`$quick_calibrated\` (wall time $(span "$work/quick-calibrated"), from its run files),
then \`$quick_calibrated_report\` and \`$compare_calibrated\`. The quick experiment on the old
defaults is the one of the first sections.

EOF
            section "$work/compare-calibrated/compare.md" "## Claims" | sed 's/^#/##/'
            echo
            section "$work/compare-calibrated/compare.md" "## Mean RRVG and supply fraction per result set" | sed 's/^#/##/'
            echo
            section "$work/compare-calibrated/compare.md" "## Best heuristic group type per structure" | sed 's/^#/##/'
            echo
            section "$work/quick-calibrated-report/report.md" "## Learning curves" |
                grep -v '^!\[' | sed 's/^#/##/'
            echo
            section "$work/quick-calibrated-report/report.md" "## Tables 8 and 9" | sed 's/^#/##/'
        fi
        if [ -f "$work/paper500-status.txt" ]; then
            cat <<EOF

### Predictions at the chosen point: the paper's 500 generations (structure 5, 3 runs per method)

Never used to choose: \`$paper500\`, then \`$paper500_report\`. Where the runs stood when
this page was generated (\`$paper500_status\`; unfinished runs are reported as far as they
go, and \`P500=run scripts/findings.sh\` resumes them). A run resumed by a build before
\`.NAME.mcap.earlier\` existed counts only from its last resumption, so rates measured on it
are too fast (docs/usage.md, "How time is measured"):

\`\`\`
EOF
            cat "$work/paper500-status.txt"
            echo '```'
            echo
            section "$work/paper500-calibrated-report/report.md" "## Learning curves" |
                grep -v '^!\[' | sed 's/^#/##/'
            echo
            section "$work/paper500-calibrated-report/report.md" "## Tables 8 and 9" | sed 's/^#/##/'
            echo
            section "$work/paper500-calibrated-report/report.md" "## Table 10" | sed 's/^#/##/'
        elif [ "${P500:-keep}" = keep ] &&
            printf '%s\n' "$previous_page" | grep -q "^### Predictions at the chosen point: the paper's 500"; then
            heading=$(printf '%s\n' "$previous_page" | grep -m1 "^### Predictions at the chosen point: the paper's 500")
            text=$(kept "$heading")
            printf '\n%s\n\n' "$heading"
            kept_note "$text" "the 500-generation slice was" P500=keep
            printf '%s\n' "$text" | sed '1{/^$/d}' | without_verdicts
        fi
    fi
} >"$out"
# The section "Does evolution learn?" has a script of its own (it can be regenerated alone);
# LEARNING=keep copies it from the previous page as it is (it names the commit it was
# generated at), LEARNING=skip leaves it out of a full regeneration.
case ${LEARNING:-run} in
    run) REDROCK=$redrock scripts/findings-learning.sh "$work" ;;
    keep)
        printf '%s\n' "$previous_page" |
            awk '/^<!-- learning:begin -->/ { on = 1 } on { print } /^<!-- learning:end -->/ { exit }' >"$out.learning"
        if [ -s "$out.learning" ]; then
            { echo; cat "$out.learning"; } >>"$out"
        fi
        rm -f "$out.learning"
        ;;
esac
# The second calibration's section, from its committed tables (no runs): its own script too.
if [ "${CALIBRATION2:-run}" != skip ]; then
    REDROCK=$redrock scripts/findings-calibration-2.sh
fi
echo "$out" >&2
