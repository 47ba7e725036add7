#!/usr/bin/env bash
# The calibration of docs/calibration.md, as pre-registered there (commit 1caca0e), run end to
# end with no choice left to the person running it: every step after the coarse sweep takes
# its values from the previous step's `analyze calibrate` tables by the page's rules.
#
#   scripts/calibration.sh [WORK_DIR]        (default WORK_DIR: target/calibration)
#
#   1. coarse sweep: world.valued_rocks 2500..20000 x heuristic.fov_voxels 1, 9, 49 x
#      model.discovery x detection.false_positives (48 points), and 40000 x FOV x reading
#      with false positives on (6 points); `analyze calibrate` ranks them;
#   2. fine sweep around the first-ranked coarse point b = (v, fov, reading, fp):
#      valued_rocks round(v/sqrt2), v, round(v*sqrt2) (within 1250..40000) x
#      structure_sigma_scale 0.5, 1, 2 x lander centre, corner (18 points), and b at each
#      FOV adjacent to b's in 1, 9, 25, 49; the keys held fixed are given as one-value
#      --vary, so every point's label names all of them;
#   3. the three first-ranked points of both sweeps run again with experiment seed 2;
#   4. `analyze calibrate` on the replicates: the first-ranked replicate is the chosen point,
#      written as a config file to WORK_DIR/chosen.toml.
# CHOSEN_ONLY=1 writes chosen.toml from the replicates' tables already there, and stops.
#
# Finished runs are kept, so an interrupted call resumes. Each sweep is 1350 heuristic runs
# per point (27 groups x 10 structures x 5 runs). Prints the chosen point's settings last.
default_work=target/calibration
# shellcheck source=scripts/setup.sh
. "$(dirname "$0")/setup.sh"
preset=${CALIBRATION_PRESET:-quick}

# The chosen point (the first-ranked replicate) as a config file for `--config`, in
# $1/chosen.toml: the calibrated keys only, every other setting at its default.
chosen_config() {
    python3 - "$1/calibrate-replicates/tables/points.csv" "$1/chosen.toml" <<'PYEOF'
import csv, sys
row = next(r for r in csv.DictReader(open(sys.argv[1])) if r["rank"] == "1")
keys = ["world.valued_rocks", "world.structure_sigma_scale", "world.lander_voxels",
        "heuristic.fov_voxels", "model.discovery", "detection.false_positives"]
sections = {}
for k in keys:
    section, field = k.split(".")
    v = row[k]
    quoted = not (v in ("true", "false") or v.startswith("[") or v.replace(".", "", 1).isdigit())
    sections.setdefault(section, []).append(f"{field} = " + (f'"{v}"' if quoted else v.replace(",", ", ")))
with open(sys.argv[2], "w") as f:
    f.write("# The calibrated point of docs/calibration.md, chosen by scripts/calibration.sh: the\n")
    f.write(f"# first-ranked replicate, objective {float(row['objective']):.3f} on fresh seeds. Settings not\n")
    f.write("# named here keep their defaults.\n")
    for section, lines in sections.items():
        f.write(f"\n[{section}]\n" + "\n".join(lines) + "\n")
print("chosen point (first-ranked replicate):", row["point_dir"], "objective", row["objective"], file=sys.stderr)
PYEOF
}

run() { # a command as printed: "redrock ..."; exit 3 (partial) is reported, not fatal
    echo "+ $1" >&2
    local status=0
    # shellcheck disable=SC2086 # the commands are split into words on purpose
    "$redrock" ${1#redrock } >"$work/last.out" || status=$?
    [ "$status" = 0 ] || [ "$status" = 3 ] || exit "$status"
}

if [ -n "${CHOSEN_ONLY:-}" ]; then
    chosen_config "$work"
    exit 0
fi

# The defaults before the calibration, pinned: this script ran on them, and they are no
# longer the defaults (the calibration made its chosen point the default).
base="redrock sim experiment --preset $preset --methods heuristic --runs 5 --heuristic-record summary --config configs/uncalibrated.toml --jobs 2 --resume"
coarse="$base --vary world.valued_rocks=2500,5000,10000,20000 --vary heuristic.fov_voxels=1,9,49 --vary model.discovery=algorithm,activities --vary detection.false_positives=true,false --out $work/coarse"
coarse40="$base --vary world.valued_rocks=40000 --vary heuristic.fov_voxels=1,9,49 --vary model.discovery=algorithm,activities --out $work/coarse-40000"
calibrate_coarse="redrock analyze calibrate $work/coarse $work/coarse-40000 --out $work/calibrate-coarse"
run "$coarse"
run "$coarse40"
run "$calibrate_coarse"

# The value of KEY at rank R of a calibrate output's tables/points.csv ("" when the point's
# sweep does not vary it: the default then applies).
at_rank() { # points.csv rank key
    python3 - "$@" <<'PYEOF'
import csv, sys
path, rank, key = sys.argv[1], sys.argv[2], sys.argv[3]
for row in csv.DictReader(open(path)):
    if row["rank"] == rank:
        print(row.get(key, "") or "")
        break
else:
    sys.exit(f"{path}: no rank {rank}")
PYEOF
}
points=$work/calibrate-coarse/tables/points.csv
v=$(at_rank "$points" 1 world.valued_rocks)
fov=$(at_rank "$points" 1 heuristic.fov_voxels)
reading=$(at_rank "$points" 1 model.discovery)
fp=$(at_rank "$points" 1 detection.false_positives)
fp=${fp:-true} # the 40000 points run with the default, false positives on
echo "first-ranked coarse point: valued_rocks=$v fov=$fov discovery=$reading false_positives=$fp" >&2
values=$(python3 -c "
import math
v = $v
print(','.join(str(x) for x in sorted({min(40000, max(1250, round(v / math.sqrt(2)))), v,
                                        min(40000, max(1250, round(v * math.sqrt(2))))})))")
neighbours=$(python3 -c "
f = [1, 9, 25, 49]; k = f.index($fov)
print(','.join(str(f[j]) for j in (k - 1, k + 1) if 0 <= j < len(f)))")
fine="$base --vary world.valued_rocks=$values --vary world.structure_sigma_scale=0.5,1,2 --vary world.lander_voxels=[100,100,0],[0,0,0] --vary heuristic.fov_voxels=$fov --vary model.discovery=$reading --vary detection.false_positives=$fp --out $work/fine"
fine_fov="$base --vary world.valued_rocks=$v --vary heuristic.fov_voxels=$neighbours --vary model.discovery=$reading --vary detection.false_positives=$fp --out $work/fine-fov"
calibrate_all="redrock analyze calibrate $work/coarse $work/coarse-40000 $work/fine $work/fine-fov --out $work/calibrate"
run "$fine"
run "$fine_fov"
run "$calibrate_all"

# The three first-ranked points, each again with seed 2, every calibrated key named.
points=$work/calibrate/tables/points.csv
replicates=()
for r in 1 2 3; do
    args=""
    for key in world.valued_rocks world.structure_sigma_scale world.lander_voxels heuristic.fov_voxels model.discovery detection.false_positives; do
        val=$(at_rank "$points" "$r" "$key")
        if [ -z "$val" ]; then # not varied by the point's sweep: its default
            val=$("$redrock" sim config | python3 -c "
import sys, tomllib
section, field = '$key'.split('.')
v = tomllib.loads(sys.stdin.read())[section][field]
print(str(v).lower() if isinstance(v, bool) else str(v).replace(' ', ''))")
        fi
        args="$args --vary $key=$val"
    done
    replicate="$base --seed 2$args --out $work/replicate-$r"
    run "$replicate"
    replicates+=("$work/replicate-$r")
done
calibrate_replicates="redrock analyze calibrate ${replicates[*]} --out $work/calibrate-replicates"
run "$calibrate_replicates"
cat "$work/last.out"
chosen_config "$work"
