#!/usr/bin/env bash
# The second calibration, as pre-registered in docs/calibration-2.md, one step per call, with
# no choice left to the person running it: each step takes its values from the tables the
# steps before it committed in docs/calibration-2/, so a step may run in a later session
# (on another machine) than the one before.
#
#   scripts/calibration-2.sh STEP [WORK_DIR]     (STEP: A B C D E F defaults P500; WORK_DIR:
#                                                 target/calibration-2)
#
#   A  headroom screen: generation-0 NE runs over valued rocks x discovery x sensor reach x
#      the four readings; `analyze calibrate --headroom`;
#   B  heuristic sweeps (heuristic FOV tied to the networks' initial FOV) at every (valued
#      rocks, discovery, reach) of A that meets the condition with some reading, x sigma
#      scale x lander;
#   C  the fine heuristic sweep around B's first-ranked point;
#   D  headroom runs at the five first-ranked points of B and C, with the four readings;
#   E  the three first-ranked eligible candidates again on experiment seed 2 (heuristic
#      sweep and headroom at each one's reading); the choice, written to
#      docs/calibration-2/chosen.toml;
#   F  the predictions at the chosen point: the medium slice (conventional NE, CONE and
#      random search, structures 1, 5, 9, 3 runs), reported;
#   P500  the 500-generation slice at the chosen point (structure 5, 3 runs per method);
#   defaults  today's defaults (configs/calibrated-1.toml) scored by the same heuristic
#      commands, with the heuristic FOV tied, on experiment seeds 1 and 2, for comparison
#      (never used to choose); their headroom is step A's row at the same mechanics.
#
# Every mechanics key is given to every sweep, held ones as a one-value --vary, so that each
# point's row in the tables names all of them. Each step prints `experiment status` of its
# experiments before it runs them, and copies its tables (calibration.md, points,
# headroom_points) to docs/calibration-2/STEP*. Finished runs are kept, so an interrupted
# step resumes. CALIBRATION_PRESET / HEADROOM_PRESET (e.g. smoke) try the script in minutes;
# their output is not the calibration.
default_work=target/calibration-2
step=${1:?"usage: scripts/calibration-2.sh STEP [WORK_DIR] (STEP: A B C D E F defaults P500)"}
shift
# shellcheck source=scripts/setup.sh
. "$(dirname "$0")/setup.sh"
tables=${CALIBRATION2_TABLES:-docs/calibration-2}
mkdir -p "$tables"
heuristic_preset=${CALIBRATION_PRESET:-quick}
headroom_preset=${HEADROOM_PRESET:-medium}

# Every step ran at the first calibration's defaults (configs/calibrated-1.toml), the defaults
# until issue 40 made this calibration's point the default: named, so that a step runs again
# as it ran; F and P500 ran before burst mutation existed (evolution.burst=off).
heuristic="redrock sim experiment --config configs/calibrated-1.toml --preset $heuristic_preset --methods heuristic --runs 5 --heuristic-record summary --set heuristic.fov_voxels=neural_initial --jobs 2 --resume"
headroom="redrock sim experiment --config configs/calibrated-1.toml --preset $headroom_preset --methods conventional,cone --structures 1,5,9 --runs 2 --set evolution.generations=1 --record summary --jobs 2 --resume"
readings="--vary evolution.motor_outputs=raw,normalized --vary evolution.initial_weight_limit=10,1"

run() { # a command as printed: "redrock ..."; exit 3 (partial) is reported, not fatal
    echo "+ $1" >&2
    local status=0
    # shellcheck disable=SC2086 # the commands are split into words on purpose
    "$redrock" ${1#redrock } >"$work/last.out" || status=$?
    [ "$status" = 0 ] || [ "$status" = 3 ] || exit "$status"
}
# Where an experiment stands (before it runs: its work in agent-steps), by `experiment
# status` on each of its experiment directories.
status() { # experiment command (its --out last but for flags without values)
    local out=${1##*--out }
    out=${out%% *}
    for d in "$out" "$out"/*/; do
        if [ -f "$d/experiment.toml" ]; then
            "$redrock" sim experiment status "$d" >&2 || true
        fi
    done
}
sweep() { # runs an experiment command, its cost printed first and its state after
    # The last of a million shards is empty: this lays the experiment out and runs nothing.
    # shellcheck disable=SC2086 # the commands are split into words on purpose
    "$redrock" ${1#redrock } --shard 1000000/1000000 >/dev/null 2>&1 || true
    status "$1"
    run "$1"
    status "$1"
}
# Copies a calibrate output's tables to $tables/NAME*.
keep() { # calibrate-dir name
    cp "$1/calibration.md" "$tables/$2.md"
    for t in points headroom_points; do
        [ -f "$1/tables/$t.csv" ] && cp "$1/tables/$t.csv" "$tables/$2-$t.csv"
    done
    return 0
}
# Copies a prediction step's report to $tables/NAME-report.md with the plots the findings
# page shows (the learning curves, the evaluated share, the gene spread and the
# repeatability) in $tables/NAME-plots/; the report's other plots stay with the run files.
keep_report() { # name (F, P500)
    cp "$work/$1-report/report.md" "$tables/$1-report.md"
    mkdir -p "$tables/$1-plots"
    for plot in evolution_test_rrvg evolution_test_evaluated evolution_gene_spread evolution_repeatability; do
        cp "$work/$1-report/plots/$plot.svg" "$tables/$1-plots/"
    done
}
# Python over the committed tables: prints what the next step needs, by the page's rules.
tables_py() {
    python3 - "$tables" "$@" <<'PYEOF'
import csv, math, sys
tables, what = sys.argv[1], sys.argv[2]
MECH = ["world.valued_rocks", "model.discovery", "detection.max_altitude_voxels",
        "world.structure_sigma_scale", "world.lander_voxels", "detection.false_positives"]
READINGS = [("raw", 10.0), ("raw", 1.0), ("normalized", 10.0), ("normalized", 1.0)]

def rows(name):
    with open(f"{tables}/{name}.csv") as f:
        return list(csv.DictReader(f))

def one_value(kv):  # "--vary key=value" for each held key
    return " ".join(f"--vary {k}={v}" for k, v in kv)

def sets(row):
    return [(k, row[k]) for k in MECH if row.get(k, "") != ""]

def name(kv):
    return "_".join(f"{k.split('.')[-1]}={v}" for k, v in kv).replace("[", "").replace("]", "").replace(",", "-")

if what == "B":
    # Every (valued rocks, discovery, reach) of A meeting the condition with some reading.
    seen = []
    for r in rows("A-headroom_points"):
        if r["headroom"] != "meets":
            continue
        t = tuple((k, r[k]) for k in MECH[:3])
        if t not in seen:
            seen.append(t)
    for t in seen:
        print(name(t), one_value(t), sep="\t")
elif what == "C":
    # The fine sweep around B's first-ranked point b.
    b = next(r for r in rows("B-points") if r["rank"] == "1")
    v = int(b["world.valued_rocks"])
    values = sorted({x for x in (round(v / math.sqrt(2)), v, round(v * math.sqrt(2))) if 1250 <= x <= 40000})
    reach = ["4096", "100", "50", "25"]
    k = reach.index(b["detection.max_altitude_voxels"])
    near = reach[max(k - 1, 0):k + 2]
    held = [(m, b[m]) for m in ("model.discovery", "world.structure_sigma_scale", "world.lander_voxels")]
    print(one_value(held),
          "--vary world.valued_rocks=" + ",".join(map(str, values)),
          "--vary detection.false_positives=true,false",
          "--vary detection.max_altitude_voxels=" + ",".join(near))
elif what in ("D", "E"):
    # D: the five complete points with the lowest objective over B and C.
    # E: the three eligible ones with the lowest objective (D's headroom column), each with
    #    the first reading, in the order of preference, that meets the condition.
    ranked = [r for r in rows("BC-points" if what == "D" else "D-points")
              if r["cells"] == "20" and r["objective"] not in ("", "inf")]
    ranked.sort(key=lambda r: (float(r["objective"]), int(r["rank"])))
    # One row per point: C's grid holds B's first point b itself, so the same task mechanics
    # come from both sweeps (the same runs, the same objective); the first row stands for it.
    distinct = []
    for r in ranked:
        if all(sets(r) != sets(q) for q in distinct):
            distinct.append(r)
    ranked = distinct
    if what == "D":
        pick = ranked[:5]
    else:
        pick = [r for r in ranked if r.get("headroom") == "meets"][:3]
    for r in pick:
        kv = sets(r)
        reading = r.get("headroom_reading", "")
        print(name(kv), one_value(kv),
              reading.replace("motor_outputs=", "").replace(" initial_weight_limit=", ""), sep="\t")
elif what == "chosen":
    # The point E's `analyze calibrate` chose (the `chosen` column: eligible on seed 2, the
    # lowest seed-2 objective, the tie-break on Table 7), as a config file.
    chosen = [r for r in rows("E-points") if r.get("chosen") == "true"]
    if not chosen:
        print("# no candidate meets the headroom condition on seed 2: nothing chosen")
        sys.exit(0)
    r = chosen[0]
    outputs, limit = r["headroom_reading"].replace("motor_outputs=", "").split(", initial_weight_limit=")
    lines = ["# The second calibration's chosen point (docs/calibration-2.md), chosen by",
             f"# scripts/calibration-2.sh from {tables}/E-points.csv: seed-2 objective "
             f"{float(r['objective']):.3f} ({r['fit']}), the headroom condition met with the reading below.",
             "# Settings not named here keep their defaults."]
    sections = {}
    for k, v in sets(r) + [("heuristic.fov_voxels", "neural_initial"),
                           ("evolution.motor_outputs", outputs),
                           ("evolution.initial_weight_limit", limit)]:
        s, f = k.split(".")
        quoted = not (v in ("true", "false") or v.startswith("[") or v.replace(".", "", 1).isdigit())
        sections.setdefault(s, []).append(f"{f} = " + (f'"{v}"' if quoted else v.replace(",", ", ")))
    for s, ls in sections.items():
        lines += ["", f"[{s}]"] + ls
    print("\n".join(lines))
PYEOF
}

case $step in
A)
    a="$headroom --vary world.valued_rocks=2500,5000,10000,14142,20000,40000 --vary model.discovery=algorithm,activities --vary detection.max_altitude_voxels=4096,50 --vary world.structure_sigma_scale=0.5 --vary world.lander_voxels=[0,0,0] --vary detection.false_positives=true $readings --out $work/A"
    sweep "$a"
    run "redrock analyze calibrate --headroom $work/A --out $work/calibrate-A"
    keep "$work/calibrate-A" A
    ;;
B)
    dirs=()
    while IFS=$'\t' read -r label held; do
        [ -n "$label" ] || continue
        sweep "$heuristic $held --vary world.structure_sigma_scale=0.5,1,2 --vary world.lander_voxels=[0,0,0],[100,100,0] --vary detection.false_positives=true --out $work/B/$label"
        dirs+=("$work/B/$label")
    done < <(tables_py B)
    [ ${#dirs[@]} -gt 0 ] || { echo "no point of step A meets the headroom condition: the calibration stops (docs/calibration-2.md)" >&2; exit 0; }
    run "redrock analyze calibrate ${dirs[*]} --out $work/calibrate-B"
    keep "$work/calibrate-B" B
    ;;
C)
    sweep "$heuristic $(tables_py C) --out $work/C"
    run "redrock analyze calibrate $work/B/* $work/C --out $work/calibrate-BC"
    keep "$work/calibrate-BC" BC
    ;;
D)
    ne=()
    while IFS=$'\t' read -r label held _; do
        [ -n "$label" ] || continue
        sweep "$headroom $held $readings --out $work/D/$label"
        ne+=("$work/D/$label")
    done < <(tables_py D)
    run "redrock analyze calibrate $work/B/* $work/C --headroom ${ne[*]} --out $work/calibrate-D"
    keep "$work/calibrate-D" D
    ;;
E)
    h=()
    ne=()
    while IFS=$'\t' read -r label held reading; do
        [ -n "$label" ] || continue
        outputs=${reading%,*}
        limit=${reading#*,}
        sweep "$heuristic --seed 2 $held --out $work/E/heuristic/$label"
        sweep "$headroom --seed 2 $held --vary evolution.motor_outputs=$outputs --vary evolution.initial_weight_limit=$limit --out $work/E/headroom/$label"
        h+=("$work/E/heuristic/$label")
        ne+=("$work/E/headroom/$label")
    done < <(tables_py E)
    [ ${#h[@]} -gt 0 ] || { echo "no candidate of step D meets the headroom condition: the defaults stay (docs/calibration-2.md)" >&2; exit 0; }
    run "redrock analyze calibrate ${h[*]} --headroom ${ne[*]} --out $work/calibrate-E"
    keep "$work/calibrate-E" E
    tables_py chosen >"$tables/chosen.toml"
    cat "$tables/chosen.toml" >&2
    ;;
F)
    grep -q '^\[' "$tables/chosen.toml" || { echo "no chosen point ($tables/chosen.toml)" >&2; exit 0; }
    f="redrock sim experiment --preset ${PREDICTION_PRESET:-medium} --structures 1,5,9 --runs 3 --methods conventional,cone,random-search --config $tables/chosen.toml --set evolution.burst=off --jobs 2 --resume --out $work/F"
    sweep "$f"
    run "redrock analyze report $work/F --out $work/F-report"
    keep_report F
    ;;
defaults)
    # calibrated-1's mechanics, each named as a one-value --vary as in the other steps.
    held="--config configs/calibrated-1.toml --vary world.valued_rocks=14142 --vary model.discovery=algorithm --vary detection.max_altitude_voxels=4096 --vary world.structure_sigma_scale=0.5 --vary world.lander_voxels=[0,0,0] --vary detection.false_positives=true"
    for seed in 1 2; do
        sweep "$heuristic --seed $seed $held --out $work/defaults/seed-$seed"
        run "redrock analyze calibrate $work/defaults/seed-$seed --out $work/calibrate-defaults-$seed"
        keep "$work/calibrate-defaults-$seed" "defaults-seed-$seed"
    done
    ;;
P500)
    # The 500-generation slice of docs/calibration-2.md ("F. The predictions"): structure 5,
    # 3 runs of each method at the chosen point; `experiment status` above gives its cost.
    grep -q '^\[' "$tables/chosen.toml" || { echo "no chosen point ($tables/chosen.toml)" >&2; exit 0; }
    sweep "redrock sim experiment --preset paper --structures 5 --runs 3 --methods conventional,cone,random-search --config $tables/chosen.toml --set evolution.burst=off --jobs 2 --resume --out $work/P500"
    run "redrock analyze report $work/P500 --out $work/P500-report"
    keep_report P500
    ;;
*)
    echo "unknown step $step (A B C D E F defaults P500)" >&2
    exit 2
    ;;
esac
echo "$tables" >&2
