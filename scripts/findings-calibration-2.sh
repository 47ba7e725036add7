#!/usr/bin/env bash
# Regenerates the section "Calibration 2" of docs/findings.md (between its markers; appended
# if the page has none), leaving the rest of the page as it is:
#
#   scripts/findings-calibration-2.sh
#
# It runs nothing: every figure is copied from the tables that scripts/calibration-2.sh
# committed in docs/calibration-2/ (the runs themselves are too large to keep), and the
# default decision is computed here from those tables by the rule of docs/calibration-2.md.
# Step F's predictions appear when docs/calibration-2/F-report.md exists; until then the
# section says they have not run, with the cost `experiment status` projects for them
# (REDROCK, default the release binary, lays the experiment out in a temporary directory
# and runs nothing).
default_work=target/findings
# shellcheck source=scripts/setup.sh
. "$(dirname "$0")/setup.sh"
# shellcheck source=scripts/markdown.sh
. scripts/markdown.sh # setup.sh made the repository root the current directory

tables=docs/calibration-2
out=${FINDINGS_PAGE:-docs/findings.md}
new=$(mktemp)
scratch=$(mktemp -d)
trap 'rm -rf "$new" "$scratch"' EXIT

# A prediction step's report ($tables/NAME-report.md): each of its sections on the predictions
# (and any further ones named) under its own heading, two levels down; the plots the step
# copied beside the report (NAME-plots/) are shown, the others left out.
prediction() { # name [further section]...
    local name=$1 h
    shift
    for h in "Tables 8 and 9: mean RRVG (sd) per structure" "Baselines: what no selection made" \
        "Table 10: composition of each NE method's best run" "Learning curves" \
        "What the populations are doing" "Does evolution learn? (our question, not the paper's)" \
        "$@"; do
        section "$tables/$name-report.md" "## $h" | sed 's/^#/##/' |
            sed "s#^\\(!\\[[^]]*\\]\\)(plots/\\([^)]*\\))#\\1(calibration-2/$name-plots/\\2)#" |
            awk -v dir="$tables/$name-plots" -v name="$name" '/^!\[/ { f = $0; sub("^.*\\(calibration-2/" name "-plots/", "", f); sub(/\).*$/, "", f);
                if ((getline line < (dir "/" f)) <= 0) next } { print }'
        echo
    done
}

# The first $2 rows of the ranking table of a table page, with its header.
top() {
    awk -v n="$2" '/^## Ranking/ { on = 1; next }
        on && /^\| [0-9]+ \|/ { k++; if (k > n) exit }
        on && /^$/ && k { exit }
        on' "$1"
}
# One line of a step's page: the sentence that opens its headroom section.
headroom_count() {
    awk '/^## Headroom/ { on = 1; next } on && NF { print; exit }' "$1" |
        sed 's/: for conventional NE.*/./'
}

prereg=$(git log --diff-filter=A --format=%h -- docs/calibration-2.md | tail -1)
first_run=$(git log --diff-filter=A --format=%h -- "$tables/A.md" | tail -1)

# The decision by the rule of docs/calibration-2.md ("The default afterwards"), from the
# chosen row of E and the headroom rows of D (seed 1) and E (seed 2) at its reading.
decision=$(python3 - "$tables" <<'PYEOF'
import csv, sys
t = sys.argv[1]
keys = ["world.valued_rocks", "model.discovery", "detection.max_altitude_voxels",
        "world.structure_sigma_scale", "world.lander_voxels", "detection.false_positives"]
rows = [r for r in csv.DictReader(open(f"{t}/E-points.csv")) if r["chosen"] == "true"]
if not rows:
    print("none")
    sys.exit()
c = rows[0]
def headroom(path):
    for r in csv.DictReader(open(path)):
        reading = (f"motor_outputs={r['evolution.motor_outputs']}, "
                   f"initial_weight_limit={r['evolution.initial_weight_limit']}")
        if all(r[k] == c[k] for k in keys) and reading == c["headroom_reading"]:
            return r["headroom"], float(r["max_share"])
    return "not measured", float("nan")
h1, s1 = headroom(f"{t}/D-headroom_points.csv")
h2, s2 = headroom(f"{t}/E-headroom_points.csv")
objective = float(c["objective"])
point = ", ".join(f"{k}={c[k]}" for k in keys)
failed = []
if h1 != "meets" or h2 != "meets":
    failed.append("the headroom condition on both seeds")
if objective > 0.25:
    failed.append(f"a seed-2 objective within the fair band (<= 0.25): it is {objective:.3f} ({c['fit']})")
print(f"**The chosen point**: {point}, with {c['headroom_reading']} and the heuristic FOV tied "
      f"to the networks' initial FOV (`configs/calibrated-2.toml`). Seed-2 objective "
      f"{objective:.3f} ({c['fit']}), Table 7 {c['table7_matches']} of 10, C1 {c['c1_verdict']}; "
      f"headroom {h1} on seed 1 (generation 0's largest evaluated share {s1:.2f}) and {h2} on "
      f"seed 2 ({s2:.2f}).")
print()
if failed:
    print("**The default afterwards**: by the rule of docs/calibration-2.md the defaults stay "
          "(`configs/calibrated-1.toml`, the first calibration's point). The chosen point does not "
          "have " + " and ".join(failed) + ".")
else:
    print("**The default afterwards**: the chosen point meets both conditions of "
          "docs/calibration-2.md and becomes the default.")
PYEOF
)

{
    cat <<EOF
<!-- calibration-2:begin -->
## Calibration 2: the heuristic tables fitted with headroom for evolution

Generated by \`scripts/findings-calibration-2.sh\` on $(date -u +%Y-%m-%d) (commit
$(git rev-parse --short HEAD)) from the tables \`scripts/calibration-2.sh\` committed in
[calibration-2/](calibration-2/); it runs nothing. Pre-registered in
[calibration-2.md](calibration-2.md), committed at $prereg before the first step's tables
($first_run); rules change only below its dated line, and the observations there give each
step's wall time. Every step ran on the defaults of the time (\`configs/calibrated-1.toml\`)
with the mechanics it names set by \`--vary\` and the heuristic FOV tied to the networks'
initial FOV (\`heuristic.fov_voxels=neural_initial\`); only heuristic runs were fitted, and
the headroom condition uses no paper data.

$decision

### A. Headroom screen (generation 0 only, seed 1)

$(headroom_count "$tables/A.md")

### B. The coarse heuristic fit: its ten first-ranked points

EOF
    top "$tables/B.md" 10
    cat <<EOF

### B and C: the ten first-ranked points of both sweeps

EOF
    top "$tables/BC.md" 10
    cat <<EOF

### D. Headroom at the five first-ranked distinct points, with the four readings

EOF
    section "$tables/D.md" "## Headroom: generation 0's evaluated share" | tail -n +2
    cat <<EOF

### E. The three eligible candidates on fresh seeds (experiment seed 2)

EOF
    for h in "Ranking" "Eligible points: the objective among those with headroom" \
        "Headroom: generation 0's evaluated share" "Table 8 at the first-ranked point"; do
        section "$tables/E.md" "## $h" | sed 's/^#/##/'
        echo
    done
    for seed in 1 2; do
        f="$tables/defaults-seed-$seed.md"
        [ -f "$f" ] || continue
        cat <<EOF

### Today's defaults scored by the same commands (experiment seed $seed), for comparison

Never used to choose (\`scripts/calibration-2.sh defaults\`). Their headroom is step A's row at
the same mechanics.

EOF
        top "$f" 1
    done
    if [ -f "$tables/F-report.md" ]; then
        cat <<EOF

### F. Predictions at the chosen point: the medium slice (structures 1, 5, 9)

Never used to choose (\`scripts/calibration-2.sh F\`, its report copied to
\`docs/calibration-2/F-report.md\`).

EOF
        prediction F "The paper's claims on this data"
    else
        # Its cost as `experiment status` projects it, from an experiment laid out and not run.
        layout="--preset medium --structures 1,5,9 --runs 3 --methods conventional,cone,random-search --config $tables/chosen.toml --out $scratch/F"
        # shellcheck disable=SC2086 # the flags are split into words on purpose
        "$redrock" sim experiment $layout --shard 1000000/1000000 >/dev/null 2>&1 || true
        cat <<EOF

### F. Predictions at the chosen point: not run yet

The medium slice at the chosen point (\`scripts/calibration-2.sh F\`: conventional NE, CONE
and random search at structures 1, 5 and 9, 3 runs each) has not run, so none of the
held-out results (Tables 9 and 10, C2, C3, the learning verdict and curves, every NE share)
is shown. Its cost, as \`redrock sim experiment status\` projects it:

\`\`\`
EOF
        { "$redrock" sim experiment status "$scratch/F" 2>&1 || true; } | sed "s#$scratch/##g"
        echo '```'
    fi
    if [ -f "$tables/P500-report.md" ]; then
        cat <<EOF

### F. Predictions at the chosen point: the paper's 500 generations (structure 5, 3 runs per method)

Never used to choose (\`scripts/calibration-2.sh P500\`, its report copied to
\`docs/calibration-2/P500-report.md\`).

EOF
        prediction P500
    fi
    echo "<!-- calibration-2:end -->"
} >"$new"
if grep -q '^<!-- calibration-2:begin -->' "$out"; then
    awk -v f="$new" '
        /^<!-- calibration-2:begin -->/ { while ((getline line < f) > 0) print line; skip = 1; next }
        /^<!-- calibration-2:end -->/ { skip = 0; next }
        !skip' "$out" >"$out.tmp"
    mv "$out.tmp" "$out"
else
    { echo; cat "$new"; } >>"$out"
fi
echo "$out" >&2
